//! Columns of the FE track's receptance near the load by the recursive Green's function
//! method: the dynamic stiffness as a block-tridiagonal matrix by rail node.
//!
//! The degrees of freedom are numbered along the rail node by node ($w_i, \theta_i$, then the
//! half sleeper under node i if there is one, [`super::FeTrack`]) and an element couples only
//! two neighbouring nodes, so $D(\omega) = K + j\omega C - \omega^2 M$ is block tridiagonal with
//! blocks $A_{ii}$ (2×2, or 3×3 at a support) and $A_{i,i\pm1}$. With the Schur complements of
//! the track to the left and to the right of node i,
//!
//! $$ S^L_i = A_{ii} + A_{i,i-1}P_{i-1},\quad P_i = -(S^L_i)^{-1}A_{i,i+1},\qquad
//!    S^R_i = A_{ii} + A_{i,i+1}Q_{i+1},\quad Q_i = -(S^R_i)^{-1}A_{i,i-1}, $$
//!
//! the column of $D^{-1}$ for a unit force $e$ at node j is, block by block,
//!
//! $$ x_j = (S^L_j + A_{j,j+1}Q_{j+1})^{-1}e,\qquad x_{i} = P_i\,x_{i+1}\ (i<j),\qquad
//!    x_{i} = Q_i\,x_{i-1}\ (i>j) $$
//!
//! (block LU from both ends, the "twisted" factorisation; Golub & Van Loan, *Matrix
//! Computations*, §4.5; in structural dynamics the transfer of a substructure's dynamic
//! stiffness). The two sweeps cost as much as one banded LU and are shared by every load
//! position; a column's responses within R nodes of the load then cost O(R) small
//! products, where a banded LU solve costs O(n) for every load (it sweeps the whole track).
//! No pivoting across blocks: $S^{L,R}_i$ are the dynamic stiffnesses of the passive, damped
//! substructures on either side, non-singular for $\mathrm{Im}\,\omega \le 0$ with damping
//! (the Green's functions use $\omega - j\eta$); within a block the solves pivot. Tests
//! compare the columns with the banded LU's.

use super::FeTrack;
use crate::{Error, Result};
use num_complex::Complex64 as C64;

/// Largest block: w, θ and the half sleeper.
const B: usize = 3;
type Real = [[f64; B]; B];
type Blk = [[C64; B]; B];
type Vec3 = [C64; B];

const ZERO: C64 = C64::new(0.0, 0.0);

/// The real blocks of K, C and M at one position of the block-tridiagonal structure.
#[derive(Debug, Clone, Copy, Default)]
struct KcmBlock {
    k: Real,
    c: Real,
    m: Real,
}

impl KcmBlock {
    /// $K + j\omega C - \omega^2 M$ at a complex frequency.
    #[inline]
    fn at(&self, jw: C64, w2: C64) -> Blk {
        std::array::from_fn(|r| {
            std::array::from_fn(|c| self.k[r][c] + jw * self.c[r][c] - w2 * self.m[r][c])
        })
    }
}

/// D(ω) of an FE track as blocks by rail node: block b is rail node b + 1 (the clamped end
/// nodes carry no degree of freedom).
#[derive(Debug, Clone)]
pub struct NodeBlocks {
    size: Vec<usize>,
    /// $A_{bb}$; a 2-dof block has 1 on the unused diagonal (padding that changes nothing).
    diag: Vec<KcmBlock>,
    /// $A_{b,b+1}$ and $A_{b+1,b}$ (b < n − 1).
    up: Vec<KcmBlock>,
    low: Vec<KcmBlock>,
}

impl NodeBlocks {
    /// The blocks of a track's K, C and M.
    pub fn new(t: &FeTrack) -> Result<Self> {
        let n_nodes = t.nodes_x.len();
        let nb = n_nodes.saturating_sub(2);
        let mut first = Vec::with_capacity(nb);
        let mut size = Vec::with_capacity(nb);
        for node in 1..=nb {
            let w = t.w_dof[node].ok_or_else(|| {
                Error::Numerical(format!(
                    "track node {node} has no vertical degree of freedom"
                ))
            })?;
            let next = if node < nb {
                t.w_dof[node + 1].expect("interior node")
            } else {
                t.ndof()
            };
            let b = next
                .checked_sub(w)
                .filter(|b| (2..=B).contains(b))
                .ok_or_else(|| {
                    Error::Numerical(format!(
                    "track node {node}: degrees of freedom {w}…{next} are not one block of 2 or 3"
                ))
                })?;
            first.push(w);
            size.push(b);
        }
        let (k, c, m) = t.matrices();
        let block = |bi: usize, bj: usize, pad: bool| {
            let mut out = KcmBlock::default();
            for r in 0..size[bi] {
                for col in 0..size[bj] {
                    let (i, j) = (first[bi] + r, first[bj] + col);
                    out.k[r][col] = k.get(i, j);
                    out.c[r][col] = c.get(i, j);
                    out.m[r][col] = m.get(i, j);
                }
            }
            if pad {
                for r in size[bi]..B {
                    out.k[r][r] = 1.0;
                }
            }
            out
        };
        // Nothing couples blocks further apart than neighbours (checked, not assumed).
        for bi in 0..nb {
            for bj in bi + 2..nb.min(bi + 1 + 2 * B) {
                let coupled = (0..size[bi]).any(|r| {
                    (0..size[bj]).any(|col| {
                        let (i, j) = (first[bi] + r, first[bj] + col);
                        k.get(i, j) != 0.0 || c.get(i, j) != 0.0 || m.get(i, j) != 0.0
                    })
                });
                if coupled {
                    return Err(Error::Numerical(format!(
                        "track nodes {} and {} are coupled: not block tridiagonal",
                        bi + 1,
                        bj + 1
                    )));
                }
            }
        }
        Ok(Self {
            diag: (0..nb).map(|b| block(b, b, true)).collect(),
            up: (0..nb.saturating_sub(1))
                .map(|b| block(b, b + 1, false))
                .collect(),
            low: (0..nb.saturating_sub(1))
                .map(|b| block(b + 1, b, false))
                .collect(),
            size,
        })
    }

    /// Number of blocks (interior rail nodes).
    pub fn len(&self) -> usize {
        self.size.len()
    }

    /// No interior node.
    pub fn is_empty(&self) -> bool {
        self.size.is_empty()
    }

    /// Where the transfer matrices of blocks `lo ..= hi` are kept in a [`Transfers`].
    pub fn layout(&self, lo: usize, hi: usize) -> Layout {
        let nb = self.len();
        let hi = hi.min(nb.saturating_sub(1));
        let mut offset = Vec::with_capacity(hi + 1 - lo);
        let mut len = 0;
        for b in lo..=hi {
            offset.push(len);
            let sb = self.size[b];
            let p = if b + 1 < nb { sb * self.size[b + 1] } else { 0 };
            let q = if b > 0 { sb * self.size[b - 1] } else { 0 };
            len += p + q + sb;
        }
        Layout {
            lo,
            hi,
            offset,
            len,
            size: self.size.clone(),
        }
    }

    /// The transfer matrices $P_b, Q_b$ and the load responses $x_b$ for a unit force on
    /// w at b, for the blocks of `layout`, at the complex frequency ω: two sweeps over the
    /// whole track (module docs).
    pub fn transfers(&self, omega: C64, layout: &Layout) -> Result<Transfers> {
        let nb = self.len();
        let (lo, hi) = (layout.lo, layout.hi);
        let jw = C64::new(0.0, 1.0) * omega;
        let w2 = omega * omega;
        let singular = |b: usize| {
            Error::Numerical(format!(
                "track dynamic stiffness at ω = {omega} rad/s: singular block at node {}",
                b + 1
            ))
        };
        let mut data = vec![ZERO; layout.len];
        // Right sweep: Q_b for b ≥ lo, kept for lo ..= hi + 1.
        let keep_hi = (hi + 1).min(nb - 1);
        let mut q_keep = vec![[[ZERO; B]; B]; keep_hi + 1 - lo];
        let mut q_next = [[ZERO; B]; B];
        for b in (lo.max(1)..nb).rev() {
            let mut s = self.diag[b].at(jw, w2);
            if b + 1 < nb {
                add_mul(&mut s, &self.up[b].at(jw, w2), &q_next);
            }
            let mut q = self.low[b - 1].at(jw, w2);
            solve_in_place(&s, &mut q).ok_or_else(|| singular(b))?;
            neg(&mut q);
            if b <= keep_hi {
                q_keep[b - lo] = q;
            }
            q_next = q;
        }
        // Left sweep: S^L_b and P_b up to hi; x_b = (S^L_b + A_{b,b+1} Q_{b+1})⁻¹ e_w.
        let mut p_prev = [[ZERO; B]; B];
        for b in 0..=hi {
            let mut s = self.diag[b].at(jw, w2);
            if b > 0 {
                add_mul(&mut s, &self.low[b - 1].at(jw, w2), &p_prev);
            }
            let up = (b + 1 < nb).then(|| self.up[b].at(jw, w2));
            if b >= lo {
                let mut t = s;
                if let Some(up) = &up {
                    add_mul(&mut t, up, &q_keep[b + 1 - lo]);
                }
                let mut x = [[ZERO; B]; B];
                x[0][0] = C64::new(1.0, 0.0);
                solve_in_place(&t, &mut x).ok_or_else(|| singular(b))?;
                let o = layout.offset[b - lo];
                let sb = self.size[b];
                let mut at = o;
                if let Some(up) = &up {
                    let mut p = *up;
                    solve_in_place(&s, &mut p).ok_or_else(|| singular(b))?;
                    neg(&mut p);
                    put(&mut data[at..], &p, sb, self.size[b + 1]);
                    at += sb * self.size[b + 1];
                    p_prev = p;
                }
                if b > 0 {
                    put(&mut data[at..], &q_keep[b - lo], sb, self.size[b - 1]);
                    at += sb * self.size[b - 1];
                }
                for r in 0..sb {
                    data[at + r] = x[r][0];
                }
            } else if let Some(up) = up {
                let mut p = up;
                solve_in_place(&s, &mut p).ok_or_else(|| singular(b))?;
                neg(&mut p);
                p_prev = p;
            }
        }
        Ok(Transfers { data })
    }
}

/// Where each block's $P_b$ ($s_b \times s_{b+1}$), $Q_b$ ($s_b \times s_{b-1}$) and $x_b$
/// ($s_b$) sit in a [`Transfers`], for blocks `lo ..= hi`.
#[derive(Debug, Clone)]
pub struct Layout {
    lo: usize,
    hi: usize,
    offset: Vec<usize>,
    len: usize,
    size: Vec<usize>,
}

impl Layout {
    /// Complex numbers stored per frequency.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Nothing stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// The transfer matrices of one frequency ([`NodeBlocks::transfers`]).
#[derive(Debug, Clone)]
pub struct Transfers {
    data: Vec<C64>,
}

/// Frequencies propagated together by [`Transfers::columns`].
pub const LANES: usize = 8;

impl Transfers {
    /// The vertical responses at blocks `j − r ..= j + r` to a unit vertical force at block
    /// j: `out[r + d]` for block j + d, zero outside the track; every block from j − r to
    /// j + r that lies on the track must be in the layout.
    pub fn column(&self, layout: &Layout, j: usize, r: usize, out: &mut [C64]) {
        let mut all = vec![ZERO; LANES * (2 * r + 1)];
        Self::columns(&[self; LANES], layout, j, r, &mut all);
        out.copy_from_slice(&all[..2 * r + 1]);
    }

    /// [`Transfers::column`] of [`LANES`] frequencies at once, `out[g·(2r + 1) + r + d]` for
    /// frequency g: the propagations of different frequencies are independent chains of
    /// products, interleaved here (each chain alone waits for its previous product).
    pub fn columns(
        trs: &[&Transfers; LANES],
        layout: &Layout,
        j: usize,
        r: usize,
        out: &mut [C64],
    ) {
        let width = 2 * r + 1;
        debug_assert_eq!(out.len(), LANES * width);
        out.fill(ZERO);
        let nb = layout.size.len();
        let size = &layout.size;
        let at = |b: usize| layout.offset[b - layout.lo];
        let p_len = |b: usize| if b + 1 < nb { size[b] * size[b + 1] } else { 0 };
        let q_len = |b: usize| if b > 0 { size[b] * size[b - 1] } else { 0 };
        let xo = at(j) + p_len(j) + q_len(j);
        let mut x0 = [[ZERO; B]; LANES];
        for (g, x) in x0.iter_mut().enumerate() {
            x[..size[j]].copy_from_slice(&trs[g].data[xo..xo + size[j]]);
            out[g * width + r] = x[0];
        }
        // Towards −x: x_b = P_b x_{b+1}.
        let mut x = x0;
        for b in (j.saturating_sub(r)..j).rev() {
            let (o, rows, cols) = (at(b), size[b], size[b + 1]);
            for g in 0..LANES {
                x[g] = mat_vec(&trs[g].data[o..], rows, cols, &x[g]);
                out[g * width + r + b - j] = x[g][0];
            }
        }
        // Towards +x: x_b = Q_b x_{b−1}.
        let mut x = x0;
        for b in j + 1..=(j + r).min(nb - 1) {
            let (o, rows, cols) = (at(b) + p_len(b), size[b], size[b - 1]);
            for g in 0..LANES {
                x[g] = mat_vec(&trs[g].data[o..], rows, cols, &x[g]);
                out[g * width + r + b - j] = x[g][0];
            }
        }
    }
}

/// `rows × cols` matrix stored row-major at the start of `m`, times `x` (the 2 × 2 case of
/// the rail between supports written out: it is most of the propagation).
#[inline(always)]
fn mat_vec(m: &[C64], rows: usize, cols: usize, x: &Vec3) -> Vec3 {
    if rows == 2 && cols == 2 {
        let m: &[C64; 4] = m[..4].try_into().expect("2 × 2 block");
        return [m[0] * x[0] + m[1] * x[1], m[2] * x[0] + m[3] * x[1], ZERO];
    }
    let mut y = [ZERO; B];
    for (r, yr) in y.iter_mut().enumerate().take(rows) {
        let row = &m[r * cols..(r + 1) * cols];
        let mut s = ZERO;
        for (a, b) in row.iter().zip(x) {
            s += a * b;
        }
        *yr = s;
    }
    y
}

/// Stores the `rows × cols` corner of `a` row-major.
fn put(out: &mut [C64], a: &Blk, rows: usize, cols: usize) {
    for r in 0..rows {
        out[r * cols..(r + 1) * cols].copy_from_slice(&a[r][..cols]);
    }
}

/// `s += a · b`.
#[inline]
fn add_mul(s: &mut Blk, a: &Blk, b: &Blk) {
    for r in 0..B {
        for c in 0..B {
            let mut v = s[r][c];
            for k in 0..B {
                v += a[r][k] * b[k][c];
            }
            s[r][c] = v;
        }
    }
}

#[inline]
fn neg(a: &mut Blk) {
    for row in a.iter_mut() {
        for v in row.iter_mut() {
            *v = -*v;
        }
    }
}

/// `x ← s⁻¹ x` by Gaussian elimination with partial pivoting; `None` for a zero pivot.
/// (Index loops: the textbook algorithm, row and column indices on two matrices.)
#[allow(clippy::needless_range_loop)]
fn solve_in_place(s: &Blk, x: &mut Blk) -> Option<()> {
    let mut a = *s;
    for k in 0..B {
        let p = (k..B)
            .max_by(|&i, &j| a[i][k].norm_sqr().total_cmp(&a[j][k].norm_sqr()))
            .unwrap_or(k);
        if a[p][k] == ZERO {
            return None;
        }
        a.swap(k, p);
        x.swap(k, p);
        let inv = a[k][k].inv();
        for i in k + 1..B {
            let l = a[i][k] * inv;
            if l == ZERO {
                continue;
            }
            for c in k..B {
                let v = a[k][c];
                a[i][c] -= l * v;
            }
            for c in 0..B {
                let v = x[k][c];
                x[i][c] -= l * v;
            }
        }
    }
    for k in (0..B).rev() {
        let inv = a[k][k].inv();
        for c in 0..B {
            let mut v = x[k][c];
            for j in k + 1..B {
                v -= a[k][j] * x[j][c];
            }
            x[k][c] = v * inv;
        }
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::StudyFile;
    use crate::track::{SectionShape, TrackModel};

    fn track(bays: usize, per_bay: usize) -> FeTrack {
        let mut cfg = StudyFile::default().track;
        cfg.bays = bays;
        cfg.tcp_sleeper = bays / 2;
        cfg.elements_per_bay = per_bay;
        let shape = SectionShape::from_config(&cfg, std::path::Path::new("."), "test").unwrap();
        match TrackModel::Fe(Box::new(FeTrack::build(&cfg, &shape).unwrap())) {
            TrackModel::Fe(t) => *t,
            _ => unreachable!(),
        }
    }

    /// Every response within R nodes of every load equals the banded LU's column (with
    /// pivoting) to 1e-11 of the point receptance, at frequencies from the static limit to
    /// above the pinned-pinned resonance, with and without the exponential window's shift.
    #[test]
    fn columns_match_the_banded_lu() {
        let t = track(12, 6);
        let blocks = NodeBlocks::new(&t).unwrap();
        let nb = blocks.len();
        assert_eq!(nb, t.nodes_x.len() - 2);
        let r = 9;
        let layout = blocks.layout(0, nb - 1);
        let mut col = vec![ZERO; 2 * r + 1];
        let mut worst = 0.0f64;
        for &(f, eta) in &[
            (0.0, 0.0),
            (0.0, 20.0),
            (80.0, 20.0),
            (1070.0, 20.0),
            (4900.0, 5.0),
        ] {
            let omega = C64::new(2.0 * std::f64::consts::PI * f, -eta);
            let tr = blocks.transfers(omega, &layout).unwrap();
            let lu = t.factor_complex(omega).unwrap();
            for j in [0, 1, 5, nb / 2, nb - 3, nb - 1] {
                let full = lu.solve_unit(t.w_dof[j + 1].unwrap());
                tr.column(&layout, j, r, &mut col);
                let point = full[t.w_dof[j + 1].unwrap()].norm();
                for (d, v) in col.iter().enumerate() {
                    let b = j as isize + d as isize - r as isize;
                    let want = if b >= 0 && (b as usize) < nb {
                        full[t.w_dof[b as usize + 1].unwrap()]
                    } else {
                        ZERO
                    };
                    worst = worst.max((v - want).norm() / point);
                }
            }
        }
        assert!(
            worst < 1e-11,
            "largest difference {worst:e} of the point receptance"
        );
    }

    /// A layout covering only part of the track gives the same columns as the whole one.
    #[test]
    fn partial_layout_gives_the_same_columns() {
        let t = track(10, 4);
        let blocks = NodeBlocks::new(&t).unwrap();
        let nb = blocks.len();
        let (r, lo, hi) = (5, 8, 30);
        let omega = C64::new(2.0 * std::f64::consts::PI * 600.0, -20.0);
        let whole = blocks.layout(0, nb - 1);
        let part = blocks.layout(lo, hi);
        assert!(part.len() < whole.len());
        let (tw, tp) = (
            blocks.transfers(omega, &whole).unwrap(),
            blocks.transfers(omega, &part).unwrap(),
        );
        let (mut a, mut b) = (vec![ZERO; 2 * r + 1], vec![ZERO; 2 * r + 1]);
        for j in lo + r..=hi - r {
            tw.column(&whole, j, r, &mut a);
            tp.column(&part, j, r, &mut b);
            assert_eq!(a, b, "load at block {j}");
        }
    }
}
