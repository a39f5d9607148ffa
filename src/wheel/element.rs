//! The 8-node serendipity axisymmetric element for circumferential harmonic n.
//!
//! Displacements of harmonic n (the set symmetric about θ = 0, which the radial contact
//! force at θ = 0 excites):
//!
//! $$ u_r = U_r(r,z)\cos n\theta,\quad u_z = U_z(r,z)\cos n\theta,\quad
//!    u_\theta = U_\theta(r,z)\sin n\theta, $$
//!
//! each of U_r, U_z, U_θ interpolated by the shape functions N_a. Engineering strains
//! (cylindrical coordinates) per node a:
//!
//! | strain | U_r | U_z | U_θ |
//! |---|---|---|---|
//! | ε_r  = ∂u_r/∂r | N,r | 0 | 0 |
//! | ε_z  = ∂u_z/∂z | 0 | N,z | 0 |
//! | ε_θ  = (u_r + ∂u_θ/∂θ)/r | N/r | 0 | nN/r |
//! | γ_rz = ∂u_r/∂z + ∂u_z/∂r | N,z | N,r | 0 |
//! | γ_rθ = ∂u_θ/∂r − u_θ/r + ∂u_r/(r∂θ) | −nN/r | 0 | N,r − N/r |
//! | γ_zθ = ∂u_θ/∂z + ∂u_z/(r∂θ) | 0 | −nN/r | N,z |
//!
//! (rows 1–4 carry cos nθ, rows 5–6 sin nθ). The θ-integrals ∫cos² = ∫sin² = π (n ≥ 1)
//! are a common factor c_n = π of the strain and kinetic energies; for n = 0 the set has
//! no U_θ (sin 0θ = 0) and c_0 = 2π. The element matrices here **omit** c_n:
//!
//! $$ K_e = \int B^\top D B\, r\,dr\,dz, \qquad M_e = \rho\int N^\top N\, r\,dr\,dz, $$
//!
//! so that the cross-section matrices are the same for every n but for the n-terms of B.
//! D is isotropic elasticity (Lamé λ, μ). 3 × 3 Gauss quadrature (exact for the mass
//! matrix of straight-sided elements, the usual full integration for the stiffness).
//! Source: e.g. Zienkiewicz & Taylor, *The Finite Element Method*, vol. 1, axisymmetric
//! solids under non-symmetric loading; Thompson (2009) §5 for its use on wheels.

/// Isotropic linear-elastic material.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Material {
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν.
    pub poisson_ratio: f64,
    /// Density ρ (kg/m³).
    pub density: f64,
}

/// Wheel steel: E 210 GPa, ν 0.3, ρ 7850 kg/m³ (docs/model.md §4).
pub const STEEL: Material = Material {
    youngs_modulus: 210e9,
    poisson_ratio: 0.3,
    density: super::section::STEEL_DENSITY,
};

/// Shape functions and their derivatives (∂/∂ξ, ∂/∂η) at (ξ, η).
pub fn shape(xi: f64, eta: f64) -> ([f64; 8], [[f64; 2]; 8]) {
    const C: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let mut n = [0.0; 8];
    let mut d = [[0.0; 2]; 8];
    for (k, c) in C.iter().enumerate() {
        let (a, b) = (1.0 + xi * c[0], 1.0 + eta * c[1]);
        let s = xi * c[0] + eta * c[1] - 1.0;
        n[k] = 0.25 * a * b * s;
        d[k] = [0.25 * c[0] * b * (s + a), 0.25 * c[1] * a * (s + b)];
    }
    // Mid-sides: 4 (η = −1), 5 (ξ = 1), 6 (η = 1), 7 (ξ = −1).
    for (k, &(axis, sign)) in [(1usize, -1.0), (0, 1.0), (1, 1.0), (0, -1.0)]
        .iter()
        .enumerate()
    {
        let (u, v) = if axis == 1 { (xi, eta) } else { (eta, xi) }; // u along the edge
        let val = 0.5 * (1.0 - u * u) * (1.0 + sign * v);
        let du = -u * (1.0 + sign * v);
        let dv = 0.5 * (1.0 - u * u) * sign;
        n[4 + k] = val;
        d[4 + k] = if axis == 1 { [du, dv] } else { [dv, du] };
    }
    (n, d)
}

/// 3-point Gauss–Legendre rule on [−1, 1].
const GAUSS: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// Element stiffness and mass for harmonic `n` (without the factor c_n), dof order
/// node-major: (U_r, U_z, U_θ) per node for n ≥ 1, (U_r, U_z) for n = 0.
/// Returns (K, M) as row-major dense matrices of size 8·dpn.
pub fn matrices(xy: &[[f64; 2]; 8], n: u32, mat: &Material) -> (Vec<f64>, Vec<f64>) {
    let dpn = if n == 0 { 2 } else { 3 };
    let size = 8 * dpn;
    let mut k = vec![0.0; size * size];
    let mut m = vec![0.0; size * size];
    let (e, nu) = (mat.youngs_modulus, mat.poisson_ratio);
    let lam = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let mu = e / (2.0 * (1.0 + nu));
    let nf = n as f64;
    let mut b = vec![[0.0f64; 6]; size]; // B columns: strain vector per dof
    for &(xi, wx) in &GAUSS {
        for &(eta, wy) in &GAUSS {
            let (nn, d) = shape(xi, eta);
            let mut jac = [[0.0; 2]; 2]; // [∂r/∂ξ ∂z/∂ξ; ∂r/∂η ∂z/∂η]
            let mut r = 0.0;
            for a in 0..8 {
                r += nn[a] * xy[a][0];
                for p in 0..2 {
                    for q in 0..2 {
                        jac[p][q] += d[a][p] * xy[a][q];
                    }
                }
            }
            let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
            let w = wx * wy * det * r;
            for a in 0..8 {
                // [N,r; N,z] = J⁻¹ [N,ξ; N,η]
                let nr = (jac[1][1] * d[a][0] - jac[0][1] * d[a][1]) / det;
                let nz = (-jac[1][0] * d[a][0] + jac[0][0] * d[a][1]) / det;
                let nr_over = nn[a] / r;
                b[dpn * a] = [nr, 0.0, nr_over, nz, -nf * nr_over, 0.0];
                b[dpn * a + 1] = [0.0, nz, 0.0, nr, 0.0, -nf * nr_over];
                if dpn == 3 {
                    b[dpn * a + 2] = [0.0, 0.0, nf * nr_over, 0.0, nr - nr_over, nz];
                }
            }
            // D·b for each column.
            let db: Vec<[f64; 6]> = b
                .iter()
                .map(|s| {
                    let tr = lam * (s[0] + s[1] + s[2]);
                    [
                        tr + 2.0 * mu * s[0],
                        tr + 2.0 * mu * s[1],
                        tr + 2.0 * mu * s[2],
                        mu * s[3],
                        mu * s[4],
                        mu * s[5],
                    ]
                })
                .collect();
            for i in 0..size {
                for j in i..size {
                    let v: f64 = (0..6).map(|q| b[i][q] * db[j][q]).sum();
                    k[i * size + j] += w * v;
                }
            }
            for a in 0..8 {
                for c in a..8 {
                    let v = w * mat.density * nn[a] * nn[c];
                    for comp in 0..dpn {
                        m[(dpn * a + comp) * size + dpn * c + comp] += v;
                    }
                }
            }
        }
    }
    for i in 0..size {
        for j in 0..i {
            k[i * size + j] = k[j * size + i];
            m[i * size + j] = m[j * size + i];
        }
    }
    (k, m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_functions_partition_unity_interpolate_nodes_and_match_differences() {
        let nodes = [
            [-1.0, -1.0],
            [1.0, -1.0],
            [1.0, 1.0],
            [-1.0, 1.0],
            [0.0, -1.0],
            [1.0, 0.0],
            [0.0, 1.0],
            [-1.0, 0.0],
        ];
        for (i, p) in nodes.iter().enumerate() {
            let (n, _) = shape(p[0], p[1]);
            for (j, v) in n.iter().enumerate() {
                assert!((v - if i == j { 1.0 } else { 0.0 }).abs() < 1e-15);
            }
        }
        for &(x, y) in &[(0.3, -0.7), (-0.2, 0.45), (0.9, 0.1)] {
            let (n, d) = shape(x, y);
            assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            let hs = 1e-6;
            let (nx, _) = shape(x + hs, y);
            let (ny, _) = shape(x, y + hs);
            let (mx, _) = shape(x - hs, y);
            let (my, _) = shape(x, y - hs);
            for a in 0..8 {
                assert!(((nx[a] - mx[a]) / (2.0 * hs) - d[a][0]).abs() < 1e-8);
                assert!(((ny[a] - my[a]) / (2.0 * hs) - d[a][1]).abs() < 1e-8);
            }
        }
    }

    fn element() -> [[f64; 2]; 8] {
        let c = [[0.30, -0.02], [0.34, -0.01], [0.35, 0.03], [0.29, 0.02]];
        let m = |a: [f64; 2], b: [f64; 2]| [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        [
            c[0],
            c[1],
            c[2],
            c[3],
            m(c[0], c[1]),
            m(c[1], c[2]),
            m(c[2], c[3]),
            m(c[3], c[0]),
        ]
    }

    /// Rigid motions give no strain: axial translation (n = 0); for n = 1 the in-plane
    /// translation (U_r = 1, U_θ = −1) and the tilt about a diameter
    /// (U_r = z, U_z = −r, U_θ = −z).
    #[test]
    fn rigid_body_modes_have_zero_strain_energy() {
        let xy = element();
        let (k0, _) = matrices(&xy, 0, &STEEL);
        let u: Vec<f64> = (0..8).flat_map(|_| [0.0, 1.0]).collect();
        assert!(energy(&k0, &u) < 1e-6 * diag_scale(&k0));
        let (k1, _) = matrices(&xy, 1, &STEEL);
        for f in [
            |_p: [f64; 2]| [1.0, 0.0, -1.0],
            |p: [f64; 2]| [p[1], -p[0], -p[1]],
        ] {
            let u: Vec<f64> = xy.iter().flat_map(|&p| f(p)).collect();
            assert!(
                energy(&k1, &u) < 1e-6 * diag_scale(&k1),
                "{}",
                energy(&k1, &u)
            );
        }
        // A non-rigid field (uniform radial expansion, n = 0) has energy.
        let u: Vec<f64> = xy.iter().flat_map(|p| [p[0], 0.0]).collect();
        assert!(energy(&k0, &u) > 1e-3 * diag_scale(&k0));
    }

    #[test]
    fn mass_matrix_integrates_the_first_moment() {
        let xy = element();
        let (_, m) = matrices(&xy, 2, &STEEL);
        let size = 24;
        // Σ over one component's block = ρ ∫ r dA.
        let s: f64 = (0..8)
            .flat_map(|a| (0..8).map(move |c| (a, c)))
            .map(|(a, c)| m[(3 * a) * size + 3 * c])
            .sum();
        let c = [xy[0], xy[1], xy[2], xy[3]];
        let tri = |a: [f64; 2], b: [f64; 2], d: [f64; 2]| {
            0.5 * ((b[0] - a[0]) * (d[1] - a[1]) - (d[0] - a[0]) * (b[1] - a[1]))
                * (a[0] + b[0] + d[0])
                / 3.0
        };
        let exact = STEEL.density * (tri(c[0], c[1], c[2]) + tri(c[0], c[2], c[3]));
        assert!((s / exact - 1.0).abs() < 1e-13, "{s} vs {exact}");
    }

    fn energy(k: &[f64], u: &[f64]) -> f64 {
        let n = u.len();
        (0..n)
            .map(|i| u[i] * (0..n).map(|j| k[i * n + j] * u[j]).sum::<f64>())
            .sum()
    }

    fn diag_scale(k: &[f64]) -> f64 {
        let n = (k.len() as f64).sqrt() as usize;
        (0..n).map(|i| k[i * n + i]).sum::<f64>() * 0.05 * 0.05
    }
}
