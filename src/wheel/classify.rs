//! The family and the nodal circles of a wheel mode, from its FE shape (docs/model.md §4).
//!
//! **Type.** A mode is *axial*, *radial* or *circumferential* after the displacement
//! component carrying most of its kinetic energy, Σ w_a U_c,a² with nodal weights w_a
//! (each element's r·area shared equally by its 8 nodes) — the usual wheel-mode families
//! (Thompson, *Railway Noise and Vibration*, §5: axial modes (n, m), radial and
//! circumferential modes).
//!
//! **Nodal circles.** The dominant component is averaged (same weights) over radial bands
//! from the bore to the tread; the sign changes between runs of bands of one sign whose
//! peak reaches 5 % of the largest mean are the nodal circles m.

use serde::{Deserialize, Serialize};

use super::mesh::Mesh;

/// Family of a wheel mode: the displacement component (axial, radial, circumferential)
/// carrying most of its kinetic energy (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModeFamily {
    Axial,
    Radial,
    Circumferential,
}

impl ModeFamily {
    pub fn as_str(self) -> &'static str {
        match self {
            ModeFamily::Axial => "axial",
            ModeFamily::Radial => "radial",
            ModeFamily::Circumferential => "circumferential",
        }
    }
}

/// Nodal weights: r·area of each element shared equally by its nodes.
pub fn nodal_weights(mesh: &Mesh) -> Vec<f64> {
    let mut w = vec![0.0; mesh.nodes.len()];
    for e in &mesh.elements {
        let c: Vec<[f64; 2]> = (0..4).map(|k| mesh.nodes[e[k]]).collect();
        let area = 0.5
            * ((c[2][0] - c[0][0]) * (c[3][1] - c[1][1])
                - (c[3][0] - c[1][0]) * (c[2][1] - c[0][1]));
        let r = c.iter().map(|p| p[0]).sum::<f64>() / 4.0;
        for &a in e {
            w[a] += area.abs() * r / 8.0;
        }
    }
    w
}

/// Type and number of nodal circles of a mode shape (per node U_r, U_z, U_θ).
pub fn classify(mesh: &Mesh, weights: &[f64], shape: &[[f64; 3]]) -> (ModeFamily, u32) {
    let mut e = [0.0; 3];
    for (w, u) in weights.iter().zip(shape) {
        for c in 0..3 {
            e[c] += w * u[c] * u[c];
        }
    }
    let (c, kind) = if e[1] >= e[0] && e[1] >= e[2] {
        (1, ModeFamily::Axial)
    } else if e[0] >= e[2] {
        (0, ModeFamily::Radial)
    } else {
        (2, ModeFamily::Circumferential)
    };
    const BANDS: usize = 16;
    let r_min = mesh
        .nodes
        .iter()
        .map(|p| p[0])
        .fold(f64::INFINITY, f64::min);
    let r_max = mesh
        .nodes
        .iter()
        .map(|p| p[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let mut sum = [0.0; BANDS];
    let mut wsum = [0.0; BANDS];
    for ((p, w), u) in mesh.nodes.iter().zip(weights).zip(shape) {
        let b = (((p[0] - r_min) / (r_max - r_min) * BANDS as f64) as usize).min(BANDS - 1);
        sum[b] += w * u[c];
        wsum[b] += w;
    }
    let mean: Vec<f64> = (0..BANDS)
        .filter(|&b| wsum[b] > 0.0)
        .map(|b| sum[b] / wsum[b])
        .collect();
    // Runs of one sign; a run counts if its peak reaches 5 % of the largest mean.
    let big = mean.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut runs: Vec<(bool, f64)> = Vec::new();
    for &v in mean.iter().filter(|v| **v != 0.0) {
        match runs.last_mut() {
            Some((sign, peak)) if *sign == (v > 0.0) => *peak = peak.max(v.abs()),
            _ => runs.push((v > 0.0, v.abs())),
        }
    }
    let signs: Vec<bool> = runs
        .iter()
        .filter(|r| r.1 >= 0.05 * big)
        .map(|r| r.0)
        .collect();
    let circles = signs.windows(2).filter(|s| s[0] != s[1]).count() as u32;
    (kind, circles)
}

/// The label of a mode, e.g. "axial, 0 nodal circles", "radial, 1 nodal circle".
pub fn label(kind: ModeFamily, circles: u32) -> String {
    format!(
        "{}, {circles} nodal circle{}",
        kind.as_str(),
        if circles == 1 { "" } else { "s" }
    )
}
