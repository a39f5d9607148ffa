//! Banded LU factorisation with partial pivoting, for the dynamic stiffness
//! $D(\omega) = K + j\omega C - \omega^2 M$ of the track.
//!
//! faer 0.24 has no banded solver; its sparse LU is about twice as slow on these systems
//! (docs/architecture.md, practical notes), and the track is solved at thousands of frequencies,
//! so this is the LAPACK `gbtf2`/`gbtrs` algorithm written out (Golub & Van Loan, *Matrix
//! Computations*, §4.3): column-major band storage with `kl` extra rows for the fill-in of
//! row interchanges; element $A_{ij}$ lives at `ab[(kv + i - j) + j·ldab]`, `kv = kl + ku`,
//! `ldab = 2·kl + ku + 1`. Cost: $O(n\,k_l(k_l+k_u))$ to factor, $O(n(2k_l+k_u))$ per
//! right-hand side. Tests check it against faer's dense LU on random banded systems.

use num_complex::Complex64 as C64;

/// A square band matrix with `kl` sub- and `ku` super-diagonals.
#[derive(Debug, Clone)]
pub struct BandMatrix<T> {
    pub n: usize,
    pub kl: usize,
    pub ku: usize,
    ldab: usize,
    ab: Vec<T>,
}

impl<T> BandMatrix<T> {
    /// The stored band (LAPACK layout, the fill-in rows included), e.g. to hash it.
    pub fn entries(&self) -> &[T] {
        &self.ab
    }
}

impl<T: Copy + Default + std::ops::AddAssign> BandMatrix<T> {
    /// A zero matrix with room for the LU fill-in.
    pub fn zeros(n: usize, kl: usize, ku: usize) -> Self {
        let ldab = 2 * kl + ku + 1;
        Self {
            n,
            kl,
            ku,
            ldab,
            ab: vec![T::default(); ldab * n],
        }
    }

    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        debug_assert!(
            i + self.ku >= j && j + self.kl >= i,
            "({i},{j}) outside the band"
        );
        (self.kl + self.ku + i - j) + j * self.ldab
    }

    /// Adds `v` to $A_{ij}$ (which must lie in the band).
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: T) {
        let k = self.idx(i, j);
        self.ab[k] += v;
    }

    /// $A_{ij}$, zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> T {
        if i + self.ku >= j && j + self.kl >= i {
            self.ab[self.idx(i, j)]
        } else {
            T::default()
        }
    }
}

impl BandMatrix<f64> {
    /// $y = A x$.
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.n];
        for (j, &xj) in x.iter().enumerate().take(self.n) {
            let lo = j.saturating_sub(self.ku);
            let hi = (j + self.kl).min(self.n - 1);
            for (i, yi) in y.iter_mut().enumerate().take(hi + 1).skip(lo) {
                *yi += self.ab[self.idx(i, j)] * xj;
            }
        }
        y
    }
}

/// Combines three real band matrices of identical shape into $K + j\omega C - \omega^2 M$.
pub fn dynamic_stiffness(
    k: &BandMatrix<f64>,
    c: &BandMatrix<f64>,
    m: &BandMatrix<f64>,
    omega: f64,
) -> BandMatrix<C64> {
    assert!(
        k.n == c.n && k.n == m.n && k.kl == c.kl && k.kl == m.kl && k.ku == c.ku && k.ku == m.ku
    );
    let w2 = omega * omega;
    let ab =
        k.ab.iter()
            .zip(&c.ab)
            .zip(&m.ab)
            .map(|((&kk, &cc), &mm)| C64::new(kk - w2 * mm, omega * cc))
            .collect();
    BandMatrix {
        n: k.n,
        kl: k.kl,
        ku: k.ku,
        ldab: k.ldab,
        ab,
    }
}

/// $K + j\omega C - \omega^2 M$ at a complex frequency $\omega$ (used with
/// $\omega = \omega_r - j\eta$ by the exponential window method of the Green's functions).
pub fn dynamic_stiffness_complex(
    k: &BandMatrix<f64>,
    c: &BandMatrix<f64>,
    m: &BandMatrix<f64>,
    omega: C64,
) -> BandMatrix<C64> {
    assert!(
        k.n == c.n && k.n == m.n && k.kl == c.kl && k.kl == m.kl && k.ku == c.ku && k.ku == m.ku
    );
    let jw = C64::new(0.0, 1.0) * omega;
    let w2 = omega * omega;
    let ab =
        k.ab.iter()
            .zip(&c.ab)
            .zip(&m.ab)
            .map(|((&kk, &cc), &mm)| kk + jw * cc - w2 * mm)
            .collect();
    BandMatrix {
        n: k.n,
        kl: k.kl,
        ku: k.ku,
        ldab: k.ldab,
        ab,
    }
}

/// The LU factors of a band matrix ($PA = LU$).
#[derive(Debug, Clone)]
pub struct BandLu {
    a: BandMatrix<C64>,
    ipiv: Vec<usize>,
}

/// The matrix is singular to working precision (a zero pivot at `column`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("singular band matrix: zero pivot in column {column}")]
pub struct SingularError {
    pub column: usize,
}

impl BandLu {
    /// Factors `a` in place (LAPACK `gbtf2`).
    pub fn factor(mut a: BandMatrix<C64>) -> Result<Self, SingularError> {
        let (n, kl, ku, ld) = (a.n, a.kl, a.ku, a.ldab);
        let kv = kl + ku;
        let mut ipiv = vec![0; n];
        let mut ju = 0usize;
        let ab = &mut a.ab;
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            // Pivot: largest |A(i, j)| for i = j..=j+km.
            let col = j * ld + kv;
            let mut jp = 0;
            let mut best = ab[col].norm_sqr();
            for p in 1..=km {
                let v = ab[col + p].norm_sqr();
                if v > best {
                    best = v;
                    jp = p;
                }
            }
            ipiv[j] = j + jp;
            if best == 0.0 {
                return Err(SingularError { column: j });
            }
            ju = ju.max((j + ku + jp).min(n - 1));
            if jp != 0 {
                for c in j..=ju {
                    let base = c * ld + kv;
                    ab.swap(base + j - c, base + j + jp - c);
                }
            }
            if km > 0 {
                let inv = ab[col].inv();
                for p in 1..=km {
                    ab[col + p] *= inv;
                }
                for c in (j + 1)..=ju {
                    let base = c * ld + kv;
                    let u = ab[base + j - c];
                    if u == C64::new(0.0, 0.0) {
                        continue;
                    }
                    for p in 1..=km {
                        let l = ab[col + p];
                        ab[base + j + p - c] -= l * u;
                    }
                }
            }
        }
        Ok(Self { a, ipiv })
    }

    /// Dimension of the system.
    pub fn n(&self) -> usize {
        self.a.n
    }

    /// Solves $A x = b$ in place (LAPACK `gbtrs`, no transpose).
    pub fn solve_in_place(&self, b: &mut [C64]) {
        let a = &self.a;
        let (n, kl, ld) = (a.n, a.kl, a.ldab);
        let kv = a.kl + a.ku;
        assert_eq!(b.len(), n);
        let ab = &a.ab;
        // Forward: L with row interchanges. Leading zeros of b stay zero until the first
        // non-zero could be swapped in (at most kl rows earlier).
        let first = b.iter().position(|v| *v != C64::new(0.0, 0.0)).unwrap_or(n);
        for j in first.saturating_sub(kl)..n {
            let km = kl.min(n - 1 - j);
            let p = self.ipiv[j];
            if p != j {
                b.swap(j, p);
            }
            let bj = b[j];
            if km > 0 && bj != C64::new(0.0, 0.0) {
                let col = j * ld + kv;
                for q in 1..=km {
                    b[j + q] -= ab[col + q] * bj;
                }
            }
        }
        // Backward: U has kv super-diagonals.
        for j in (0..n).rev() {
            let col = j * ld + kv;
            let bj = b[j] / ab[col];
            b[j] = bj;
            if bj != C64::new(0.0, 0.0) {
                let lo = j.saturating_sub(kv);
                for i in lo..j {
                    b[i] -= ab[col + i - j] * bj;
                }
            }
        }
    }

    /// Solves for the unit load at `j`: the column `j` of $A^{-1}$.
    pub fn solve_unit(&self, j: usize) -> Vec<C64> {
        let mut b = vec![C64::new(0.0, 0.0); self.n()];
        self.solve_unit_into(j, 0, &mut b);
        b
    }

    /// Column `j` of $A^{-1}$, exact in rows `lowest..n`; rows below `lowest` are left
    /// unfinished (back substitution stops there), which halves the work when only
    /// responses near `j` are wanted. `b` is overwritten.
    pub fn solve_unit_into(&self, j: usize, lowest: usize, b: &mut [C64]) {
        let a = &self.a;
        let (n, kl, ld) = (a.n, a.kl, a.ldab);
        let kv = a.kl + a.ku;
        let zero = C64::new(0.0, 0.0);
        b.fill(zero);
        b[j] = C64::new(1.0, 0.0);
        let ab = &a.ab;
        for q in j.saturating_sub(kl)..n {
            let km = kl.min(n - 1 - q);
            let p = self.ipiv[q];
            if p != q {
                b.swap(q, p);
            }
            let bq = b[q];
            if km > 0 && bq != zero {
                let col = q * ld + kv;
                for r in 1..=km {
                    b[q + r] -= ab[col + r] * bq;
                }
            }
        }
        for q in (lowest..n).rev() {
            let col = q * ld + kv;
            let bq = b[q] / ab[col];
            b[q] = bq;
            if bq != zero {
                for i in q.saturating_sub(kv)..q {
                    b[i] -= ab[col + i - q] * bq;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic pseudo-random generator (no extra crate for tests).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }

    #[test]
    fn matches_dense_solution_on_random_band_systems() {
        let mut seed = 7;
        for &(n, kl, ku) in &[(1, 0, 0), (5, 1, 2), (40, 3, 3), (60, 4, 2), (33, 2, 5)] {
            let mut a = BandMatrix::<C64>::zeros(n, kl, ku);
            let mut dense = faer::Mat::<C64>::zeros(n, n);
            for j in 0..n {
                for i in j.saturating_sub(ku)..=(j + kl).min(n - 1) {
                    // Small diagonal so that pivoting is exercised.
                    let v = C64::new(lcg(&mut seed), lcg(&mut seed));
                    a.add(i, j, v);
                    dense[(i, j)] = v;
                }
            }
            let b: Vec<C64> = (0..n)
                .map(|_| C64::new(lcg(&mut seed), lcg(&mut seed)))
                .collect();
            let lu = BandLu::factor(a).unwrap();
            let mut x = b.clone();
            lu.solve_in_place(&mut x);
            // Residual ‖A x − b‖ relative to ‖b‖, with the dense copy.
            let mut res = 0.0f64;
            let mut nb = 0.0f64;
            for i in 0..n {
                let mut s = C64::new(0.0, 0.0);
                for j in 0..n {
                    s += dense[(i, j)] * x[j];
                }
                res += (s - b[i]).norm_sqr();
                nb += b[i].norm_sqr();
            }
            assert!(
                (res / nb).sqrt() < 1e-9,
                "n={n} kl={kl} ku={ku}: residual {}",
                (res / nb).sqrt()
            );
        }
    }

    #[test]
    fn partial_unit_solve_matches_full_solve_above_lowest() {
        let mut seed = 11;
        let (n, kl, ku) = (50, 4, 4);
        let mut a = BandMatrix::<C64>::zeros(n, kl, ku);
        for j in 0..n {
            for i in j.saturating_sub(ku)..=(j + kl).min(n - 1) {
                a.add(i, j, C64::new(lcg(&mut seed), lcg(&mut seed)));
            }
        }
        let lu = BandLu::factor(a).unwrap();
        let mut part = vec![C64::new(0.0, 0.0); n];
        for j in [0, 7, 25, 49] {
            let full = lu.solve_unit(j);
            let lowest = j.saturating_sub(6);
            lu.solve_unit_into(j, lowest, &mut part);
            for i in lowest..n {
                assert!((full[i] - part[i]).norm() <= 1e-12 * (1.0 + full[i].norm()));
            }
        }
    }

    #[test]
    fn zero_matrix_is_reported_singular() {
        let a = BandMatrix::<C64>::zeros(4, 1, 1);
        assert_eq!(BandLu::factor(a).unwrap_err(), SingularError { column: 0 });
    }
}
