//! Uncertainty of the fitted fields from the Jacobian at the optimum
//! (docs/calibration.md; Bates & Watts, *Nonlinear Regression Analysis*, 1988, §2.3).
//!
//! With J the Jacobian ∂r/∂q (q = ln p, central differences), W the diagonal of the
//! band weights, n residuals and m identifiable fields, the residuals are taken as
//! independent with a common variance estimated by s² = Σ r²/(n − m). The weighted
//! estimate's covariance is then the sandwich
//!
//! $$ \mathrm{Cov}(\hat q) = s^2\,(J^\top W J)^{-1}(J^\top W^2 J)(J^\top W J)^{-1}, $$
//!
//! which is s²(JᵀJ)⁻¹ when every weight is one. The standard error of p is
//! p·√Cov_qq (relative error √Cov_qq) and the correlations Cov_ij/√(Cov_ii Cov_jj).
//!
//! Identifiability: with D = diag(JᵀWJ)^{1/2}, a field whose column norm D_i is below
//! [`FLAT`]·max D does not change the response; the others' scaled matrix
//! D⁻¹(JᵀWJ)D⁻¹ (unit diagonal) is decomposed, and each eigenvalue below
//! [`RCOND`]·λ_max marks a direction the data cannot see: the fields with a component
//! above [`COMPONENT`] in it are not identifiable (only a combination of them is). The
//! covariance is computed for the identifiable fields alone.

use faer::{Mat, Side};

use crate::{Error, Result};

/// A column norm below this fraction of the largest: the response does not depend on it.
pub const FLAT: f64 = 1e-6;
/// Eigenvalue ratio below which a direction is not determined.
pub const RCOND: f64 = 1e-8;
/// Component of a field in such a direction above which the field is not identifiable.
pub const COMPONENT: f64 = 0.1;

/// What the Jacobian says about each field.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    /// Whether each field is identifiable.
    pub identifiable: Vec<bool>,
    /// Why a field is not ("" when it is).
    pub why_not: Vec<String>,
    /// Covariance of q = ln p (NaN rows and columns for fields not identifiable).
    pub covariance: Vec<Vec<f64>>,
    /// s² (dB²).
    pub s2: f64,
    /// Residuals n and identifiable fields m.
    pub n: usize,
    pub m: usize,
}

impl Uncertainty {
    /// Relative standard error √Cov_ii (NaN when not identifiable).
    pub fn relative_se(&self, i: usize) -> f64 {
        self.covariance[i][i].sqrt()
    }

    /// Correlation of fields i and j.
    pub fn correlation(&self, i: usize, j: usize) -> f64 {
        let c = &self.covariance;
        c[i][j] / (c[i][i] * c[j][j]).sqrt()
    }
}

fn sym_eigen(a: &[Vec<f64>]) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let n = a.len();
    let m = Mat::<f64>::from_fn(n, n, |i, j| a[i][j]);
    let e = m
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| Error::Numerical(format!("eigen-decomposition of JᵀWJ: {e:?}")))?;
    let s = e.S().column_vector();
    let u = e.U();
    let vals = (0..n).map(|i| s[i]).collect();
    let vecs = (0..n)
        .map(|k| (0..n).map(|i| u[(i, k)]).collect())
        .collect();
    Ok((vals, vecs))
}

/// The uncertainty from the Jacobian columns `j` (∂r/∂q_i), the weights and the
/// residuals at the optimum; `names` name the fields in the reasons.
pub fn uncertainty(j: &[Vec<f64>], w: &[f64], r: &[f64], names: &[&str]) -> Result<Uncertainty> {
    let p = j.len();
    let n = r.len();
    let a = super::problem::gram(j, w);
    let w2: Vec<f64> = w.iter().map(|w| w * w).collect();
    let b = super::problem::gram(j, &w2);
    let d: Vec<f64> = (0..p).map(|i| a[i][i].sqrt()).collect();
    let dmax = d.iter().copied().fold(0.0, f64::max);
    let mut identifiable = vec![true; p];
    let mut why_not = vec![String::new(); p];
    for i in 0..p {
        if d[i].is_nan() || d[i] <= FLAT * dmax {
            identifiable[i] = false;
            why_not[i] = "the response does not depend on it".into();
        }
    }
    let mut keep: Vec<usize> = (0..p).filter(|&i| identifiable[i]).collect();
    if !keep.is_empty() {
        let scaled: Vec<Vec<f64>> = keep
            .iter()
            .map(|&i| keep.iter().map(|&k| a[i][k] / (d[i] * d[k])).collect())
            .collect();
        let (vals, vecs) = sym_eigen(&scaled)?;
        let lmax = vals.iter().copied().fold(0.0, f64::max);
        for (lam, v) in vals.iter().zip(&vecs) {
            if *lam < RCOND * lmax {
                let group: Vec<usize> = (0..keep.len())
                    .filter(|&k| v[k].abs() > COMPONENT)
                    .collect();
                let names_of: Vec<&str> = group.iter().map(|&k| names[keep[k]]).collect();
                for &k in &group {
                    identifiable[keep[k]] = false;
                    why_not[keep[k]] = format!(
                        "only a combination of {} is determined (eigenvalue {:.1e} of the \
                         scaled JᵀWJ)",
                        names_of.join(", "),
                        lam / lmax
                    );
                }
            }
        }
        keep.retain(|&i| identifiable[i]);
    }
    let m = keep.len();
    let s2 = if n > m {
        r.iter().map(|r| r * r).sum::<f64>() / (n - m) as f64
    } else {
        f64::NAN
    };
    let mut covariance = vec![vec![f64::NAN; p]; p];
    if m > 0 {
        // A⁻¹ of the identifiable block through its (scaled) eigen-decomposition.
        let scaled: Vec<Vec<f64>> = keep
            .iter()
            .map(|&i| keep.iter().map(|&k| a[i][k] / (d[i] * d[k])).collect())
            .collect();
        let (vals, vecs) = sym_eigen(&scaled)?;
        let inv = |x: usize, y: usize| -> f64 {
            vals.iter()
                .zip(&vecs)
                .map(|(l, v)| v[x] * v[y] / l)
                .sum::<f64>()
                / (d[keep[x]] * d[keep[y]])
        };
        let ai: Vec<Vec<f64>> = (0..m)
            .map(|x| (0..m).map(|y| inv(x, y)).collect())
            .collect();
        let bk: Vec<Vec<f64>> = keep
            .iter()
            .map(|&i| keep.iter().map(|&k| b[i][k]).collect())
            .collect();
        let mul = |x: &[Vec<f64>], y: &[Vec<f64>]| -> Vec<Vec<f64>> {
            (0..m)
                .map(|i| {
                    (0..m)
                        .map(|k| (0..m).map(|l| x[i][l] * y[l][k]).sum())
                        .collect()
                })
                .collect()
        };
        let c = mul(&mul(&ai, &bk), &ai);
        for (x, &i) in keep.iter().enumerate() {
            for (y, &k) in keep.iter().enumerate() {
                covariance[i][k] = s2 * c[x][y];
            }
        }
    }
    Ok(Uncertainty {
        identifiable,
        why_not,
        covariance,
        s2,
        n,
        m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_weights_give_the_classical_covariance_and_flat_columns_are_flagged() {
        // r = J δ + e for a 2-parameter line fit y = a + b x; third column zero.
        let x: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let j = vec![vec![1.0; 10], x.clone(), vec![0.0; 10]];
        let r: Vec<f64> = (0..10)
            .map(|i| if i % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let w = vec![1.0; 10];
        let u = uncertainty(&j, &w, &r, &["a", "b", "c"]).unwrap();
        assert_eq!(u.identifiable, vec![true, true, false]);
        assert!(u.why_not[2].contains("does not depend"));
        // s²(JᵀJ)⁻¹: Var(b) = s²/Σ(x − x̄)².
        let s2 = 0.1f64 * 0.1 * 10.0 / 8.0;
        let sxx: f64 = x.iter().map(|v| (v - 4.5).powi(2)).sum();
        assert!(
            (u.covariance[1][1] - s2 / sxx).abs() < 1e-12,
            "{:?}",
            u.covariance
        );
        assert!(u.covariance[2][2].is_nan());
        // Two equal columns: only their sum is determined.
        let j = vec![x.clone(), x.clone(), vec![1.0; 10]];
        let u = uncertainty(&j, &w, &r, &["a", "b", "c"]).unwrap();
        assert_eq!(u.identifiable, vec![false, false, true]);
        assert!(
            u.why_not[0].contains("combination of a, b"),
            "{}",
            u.why_not[0]
        );
    }
}
