//! Radiation efficiencies of the rail, the sleepers and the wheel (docs/model.md §9; Thompson,
//! "Railway Noise and Vibration", 2009, ch. 5–6). Every efficiency σ is defined by
//! $W = \rho_0 c_0\,\sigma\,S\,\langle \overline{v^2}\rangle$ (W the radiated power, S the radiating
//! area or, for a line source, perimeter, $\langle\overline{v^2}\rangle$ the mean-square velocity
//! named with each formula). Air: [`RHO_AIR`], [`C_AIR`] (20 °C).
//!
//! **Rail, vertical motion** ([`cylinder_dipole_efficiency`]): the rail section moving
//! rigidly up and down is replaced by an *equivalent circular cylinder* of radius $a_R$
//! oscillating transversely, a 2-D line dipole, whose exact efficiency (Morse & Ingard,
//! *Theoretical Acoustics*, 1968, §7.3; the n = 1 cylinder harmonic) is
//! $$ \sigma_R(ka_R) = \frac{2}{\pi\,ka_R\,|H_1^{(2)\prime}(ka_R)|^2},\qquad
//!    H_1' = \big(J_0 - J_1/z\big) - j\big(Y_0 - Y_1/z\big), $$
//! ≈ $\tfrac{\pi}{2}(ka_R)^3$ for $ka_R \ll 1$ and → 1 above $ka_R ≈ 2$ (≈ 1.8 kHz for
//! $a_R$ = 0.06 m; 0.80 at 1 kHz). It multiplies the radiating perimeter
//! $P_R = \oint n_z^2\,ds$ of the real section (the perimeter weighted by the squared vertical
//! normal: ≈ 0.40 m for 60E1: foot underside 0.150, foot top 0.129, head top 0.070, head
//! underside 0.054 m) and the rail's vertical mean-square velocity:
//! $W'_R = \rho_0 c_0 \sigma_R P_R \overline{v^2}$ per metre, so that σ_R → 1 is the
//! high-frequency plane-wave limit of each surface element. $a_R$ (A) = 0.06 m sets the
//! low-frequency dipole strength, $(\pi/2)(ka_R)^3 P_R = k^3 A_e^2/8$ with an entrained area
//! $A_e ≈ 0.033$ m² (section 0.0077 m² plus the added-mass area of the 0.15 m foot,
//! π·0.075² = 0.018 m²). This is the equivalent-cylinder option; a 2-D BEM curve of the
//! section (Thompson 2009, ch. 6) is not used. Free field: the ground enters only through Q
//! in [`super::propagation`].
//!
//! **Sleeper** ([`baffled_rectangle_efficiency`]): a rigid rectangular piston $l_x \times
//! l_y$ in an infinite rigid baffle (the ballast surface), exactly (Rayleigh integral,
//! e.g. Fahy & Gardonio, *Sound and Structural Vibration*, 2007, §2.10):
//! $$ \sigma_S = \frac{k}{2\pi S}\iint_S\iint_S \frac{\sin kR}{R}\,dS\,dS'
//!   = \frac{2k}{\pi S}\int_0^{l_x}\!\!\int_0^{l_y} (l_x - x)(l_y - y)\frac{\sin kr}{r}\,dx\,dy, $$
//! (the second form by the rectangle's autocorrelation), evaluated in polar coordinates:
//! the radial integral $\int_0^{R(\phi)} (l_x - r\cos\phi)(l_y - r\sin\phi)\sin kr\,dr$ in closed
//! form, the angle by Gauss–Legendre on both sides of the corner angle. Limits:
//! $\sigma_S → k^2 S/(2\pi)$ ($∝ (ka)^2$) at low frequency, → 1 at high frequency. Half sleeper
//! (A): 1.25 × 0.25 m, upper face only, $\overline{v^2}$ of the rigid sleeper.
//!
//! **Wheel** ([`wheel_mode_efficiency`]): for a mode with n nodal diameters,
//! $$ \sigma_n = \frac{1}{1 + (\kappa_n/ka)^{p_n}}, $$
//! a the wheel radius, the form (a low-frequency multipole slope, unity at high frequency)
//! of the simple formulae of Thompson & Jones (JSV 253, 2002). Their fitted constants were
//! not available to this implementation; the ones here are derived (A):
//! - axial modes (out of plane, area $S = 2\pi(a^2 - a_h^2)$, both faces): the n-th
//!   harmonic of a disc is a multipole of order n + 1, $p = 2n + 4$; κ_0 from the exact
//!   low-frequency limit of the rigid unbaffled disc, $\sigma = \frac{8}{27\pi^2}(ka)^4$
//!   relative to both faces (Lamb's added mass 8ρa³/3), so $\kappa_0 = (27\pi^2/8)^{1/4}
//!   = 2.40$; $\kappa_n = \sqrt{\kappa_0^2 + n^2}$ (the trace wavenumber n/a of the
//!   circumferential pattern must be exceeded by k before the faces radiate efficiently);
//! - radial modes (in plane, area $S = 2\pi a b$ of the tread band, width b): multipole of
//!   order n, $p = 2n + 2$ (n = 0 breathing monopole, n = 1 the rigid vertical motion, a
//!   dipole). For n = 1 the low-frequency dipole of a rigid body translating with velocity
//!   U is $W = \rho_0 c_0 k^4 V_e^2 \overline{U^2}/(12\pi)$; with the envelope volume
//!   $V_e = \pi a^2 b$ (no added mass edgewise, A) this gives $\kappa_1^4 = 24 a/b$
//!   (κ_1 = 3.0 for a = 0.46, b = 0.135 m). $\kappa_n = \sqrt{\kappa_1^2 + (n - 1)^2}$ for
//!   n ≥ 1, $\kappa_0 = 1$ (A).
//!
//! The rigid wheel radiates only its rigid vertical motion: radial n = 1 with
//! $\overline{v^2}$ its vertical mean-square velocity.

use super::bessel::{j0, j1, y0, y1};
use std::f64::consts::PI;

pub use crate::study::noise::{C_AIR, RHO_AIR};

/// Wavenumber k = 2πf/c₀ (rad/m).
pub fn wavenumber(f_hz: f64, c: f64) -> f64 {
    2.0 * PI * f_hz / c
}

/// Efficiency of a rigid circular cylinder oscillating transversely (2-D line dipole),
/// $2/(\pi z |H_1^{(2)\prime}(z)|^2)$ at z = ka.
pub fn cylinder_dipole_efficiency(ka: f64) -> f64 {
    if ka <= 0.0 {
        return 0.0;
    }
    let dj = j0(ka) - j1(ka) / ka;
    let dy = y0(ka) - y1(ka) / ka;
    2.0 / (PI * ka * (dj * dj + dy * dy))
}

/// $\int_0^R r^n \sin(kr)\,dr$ for n = 0, 1, 2 (series below kR = 1, closed form above).
fn radial_moments(k: f64, r: f64) -> [f64; 3] {
    let x = k * r;
    if x < 1.0 {
        // sin(kr) = Σ_m (−1)^m (kr)^{2m+1}/(2m+1)!  ⇒  ∫ r^n sin = Σ (−1)^m k^{2m+1} R^{n+2m+2}/((2m+1)!(n+2m+2)).
        let mut out = [0.0; 3];
        for (n, o) in out.iter_mut().enumerate() {
            let (mut term_fact, mut sum) = (1.0, 0.0);
            for m in 0..12 {
                let p = 2 * m + 1;
                if m > 0 {
                    term_fact *= -(((p - 1) * p) as f64);
                }
                let e = (n + 2 * m + 2) as f64;
                sum += x.powi(p as i32) * r.powi(n as i32 + 1) / (term_fact * e);
            }
            *o = sum;
        }
        out
    } else {
        let (s, c) = x.sin_cos();
        [
            (1.0 - c) / k,
            s / (k * k) - r * c / k,
            -r * r * c / k + 2.0 * r * s / (k * k) + 2.0 * (c - 1.0) / (k * k * k),
        ]
    }
}

/// 8-point Gauss–Legendre nodes and weights on [−1, 1].
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

/// Composite 8-point Gauss–Legendre of f over [a, b] in `panels` panels.
pub(crate) fn gauss_legendre(a: f64, b: f64, panels: usize, f: impl Fn(f64) -> f64) -> f64 {
    let h = (b - a) / panels as f64;
    (0..panels)
        .map(|p| {
            let mid = a + (p as f64 + 0.5) * h;
            GL8.iter()
                .map(|(x, w)| w * f(mid + 0.5 * h * x))
                .sum::<f64>()
                * 0.5
                * h
        })
        .sum()
}

/// Efficiency of a rigid rectangular piston $l_x \times l_y$ (m) in an infinite baffle at
/// wavenumber k (rad/m).
pub fn baffled_rectangle_efficiency(k: f64, lx: f64, ly: f64) -> f64 {
    if k <= 0.0 {
        return 0.0;
    }
    let corner = (ly / lx).atan();
    let panels = 4 + (k * lx.max(ly) / 1.5).ceil() as usize;
    let integrand = |phi: f64| {
        let (s, c) = phi.sin_cos();
        let r = if phi < corner { lx / c } else { ly / s };
        let [i0, i1, i2] = radial_moments(k, r);
        lx * ly * i0 - (lx * s + ly * c) * i1 + c * s * i2
    };
    let i = gauss_legendre(0.0, corner, panels, integrand)
        + gauss_legendre(corner, PI / 2.0, panels, integrand);
    2.0 * k * i / (PI * lx * ly)
}

/// How a wheel mode radiates: the family of its radiation efficiency and radiating area
/// (the FE wheel's circumferential modes radiate as radial ones, `wheel_modes.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RadiationFamily {
    /// Out of plane (web bending): radiates from both faces.
    Axial,
    /// In plane (tread/rim): radiates from the tread band.
    Radial,
}

/// Radiation constants (κ_n, p_n) of a wheel mode with n nodal diameters; `aspect` = a/b
/// (radius over rim width) enters the radial family.
pub fn wheel_mode_constants(kind: RadiationFamily, n: u32, aspect: f64) -> (f64, f64) {
    let nf = n as f64;
    match kind {
        RadiationFamily::Axial => {
            let k0 = (27.0 * PI * PI / 8.0).powf(0.25);
            ((k0 * k0 + nf * nf).sqrt(), 2.0 * nf + 4.0)
        }
        RadiationFamily::Radial => {
            if n == 0 {
                (1.0, 2.0)
            } else {
                let k1 = (24.0 * aspect).powf(0.25);
                ((k1 * k1 + (nf - 1.0).powi(2)).sqrt(), 2.0 * nf + 2.0)
            }
        }
    }
}

/// $\sigma_n = 1/(1 + (\kappa_n/ka)^{p_n})$ for a wheel of radius a and rim width b.
pub fn wheel_mode_efficiency(
    kind: RadiationFamily,
    n: u32,
    ka: f64,
    radius: f64,
    rim_width: f64,
) -> f64 {
    if ka <= 0.0 {
        return 0.0;
    }
    let (kappa, p) = wheel_mode_constants(kind, n, radius / rim_width);
    1.0 / (1.0 + (kappa / ka).powf(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radial_moments_series_matches_closed_form_at_the_switch() {
        let k = 3.0;
        let below = radial_moments(k, 0.999_999 / k);
        let (s, c) = (0.999_999f64).sin_cos();
        let r = 0.999_999 / k;
        let closed = [
            (1.0 - c) / k,
            s / (k * k) - r * c / k,
            -r * r * c / k + 2.0 * r * s / (k * k) + 2.0 * (c - 1.0) / (k * k * k),
        ];
        for i in 0..3 {
            assert!((below[i] - closed[i]).abs() < 1e-9 * closed[i].abs(), "{i}");
        }
    }
}
