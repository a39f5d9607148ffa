//! Rigid wheel on its primary suspension (docs/model.md §4), discretised exactly for a
//! piecewise-linear contact force.
//!
//! The unsprung mass m_w hangs in the primary suspension k_ps, c_ps, whose top point is
//! preloaded so that the static contact force is F0. With z_w the wheel's displacement
//! from its static position, positive **upwards**, and F the compressive contact force
//! (it pushes the wheel up), the dynamic equation is
//!
//! $$ m_w\,\ddot z_w + c_{ps}\,\dot z_w + k_{ps}\,z_w = F(t) - F_0 =: f(t). $$
//!
//! State space, s = [z_w, ż_w]ᵀ: ṡ = A s + B f with
//! A = [[0, 1], [−k_ps/m_w, −c_ps/m_w]], B = [0, 1/m_w]ᵀ.
//!
//! **First-order hold (FOH).** The contact force is linear between samples,
//! f(t_n + τ) = f_n + (f_{n+1} − f_n)·τ/h (the convention of the discrete Green's
//! functions, which are responses to unit triangular force pulses). Then exactly
//!
//! $$ s_{n+1} = \Phi s_n + (\Gamma - \Lambda) f_n + \Lambda f_{n+1}, $$
//!
//! with Φ = e^{Ah}, Γ = ∫₀ʰ e^{Aσ} dσ·B, Λ = ∫₀ʰ e^{Aσ}(h − σ)/h dσ·B. The three come
//! from one matrix exponential of the 4×4 augmented system (state, force, force slope):
//!
//! $$ \exp\left(h\begin{bmatrix} A & B & 0\\ 0 & 0 & 1/h\\ 0 & 0 & 0\end{bmatrix}\right)
//!    = \begin{bmatrix} \Phi & \Gamma & \Lambda\\ 0 & 1 & 1\\ 0 & 0 & 1\end{bmatrix}, $$
//!
//! computed by scaling and squaring with a Taylor series of order 20 on the scaled
//! matrix (‖·‖₁ ≤ 1/2, truncation error below 10⁻²⁵, i.e. exact to rounding).
//!
//! The time loop uses the split z_w(n+1) = known(n) + β·f_{n+1}, with
//! known(n) = [1 0]·(Φ s_n + (Γ − Λ) f_n) and β = [1 0]·Λ > 0: the wheel's coupling to the
//! current force. β is also the wheel's discrete Green's function at lag 0; the whole
//! function (response to a unit triangular pulse) is [`WheelDiscrete::pulse_response`],
//! whose sum is the static compliance 1/k_ps.

use num_complex::Complex64;

use crate::study::VehicleConfig;
use crate::{Error, Result};

/// Physical parameters of the rigid wheel (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidWheel {
    /// Unsprung mass per wheel m_w (kg).
    pub mass: f64,
    /// Primary suspension stiffness k_ps (N/m).
    pub stiffness: f64,
    /// Primary suspension damping c_ps (N·s/m).
    pub damping: f64,
}

impl RigidWheel {
    /// The rigid wheel of a study's `[vehicle]` table in SI: m_w = `unsprung_mass_kg`,
    /// k_ps = `primary_stiffness_mn_per_m`·10⁶, c_ps = `primary_damping_kns_per_m`·10³.
    pub fn from_config(v: &VehicleConfig) -> Self {
        Self {
            mass: v.unsprung_mass_kg,
            stiffness: v.primary_stiffness_mn_per_m * 1e6,
            damping: v.primary_damping_kns_per_m * 1e3,
        }
    }

    /// Vertical receptance at the contact, upward displacement per upward force:
    /// 1 / (k_ps + jω c_ps − ω² m_w) (m/N).
    pub fn receptance(&self, omega: f64) -> Complex64 {
        1.0 / Complex64::new(
            self.stiffness - omega * omega * self.mass,
            omega * self.damping,
        )
    }

    fn check(&self) -> Result<()> {
        let bad = |field: &str, v: f64| {
            Err(Error::input(
                "wheel",
                field,
                format!("must be a finite positive number, found {v}"),
            ))
        };
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return bad("vehicle.unsprung_mass_kg", self.mass);
        }
        if !(self.stiffness.is_finite() && self.stiffness > 0.0) {
            return bad("vehicle.primary_stiffness_mn_per_m", self.stiffness);
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(Error::input(
                "wheel",
                "vehicle.primary_damping_kns_per_m",
                format!("must be finite and non-negative, found {}", self.damping),
            ));
        }
        Ok(())
    }
}

/// The exact FOH discretisation of a [`RigidWheel`] at time step `dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelDiscrete {
    /// Time step h (s).
    pub dt: f64,
    /// Φ = e^{Ah}.
    pub phi: [[f64; 2]; 2],
    /// Γ − Λ: coefficient of f_n.
    pub gamma0: [f64; 2],
    /// Λ: coefficient of f_{n+1}.
    pub gamma1: [f64; 2],
}

/// Wheel state s = [z_w (m, up), ż_w (m/s)].
pub type WheelState = [f64; 2];

impl WheelDiscrete {
    pub fn new(wheel: &RigidWheel, dt: f64) -> Result<Self> {
        wheel.check()?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::input(
                "wheel",
                "simulation.time_step_us",
                format!("must be positive, found {dt} s"),
            ));
        }
        let (m, k, c) = (wheel.mass, wheel.stiffness, wheel.damping);
        let mut a = [[0.0; 4]; 4];
        a[0][1] = dt;
        a[1][0] = -k / m * dt;
        a[1][1] = -c / m * dt;
        a[1][2] = dt / m;
        a[2][3] = 1.0;
        let e = expm4(&a);
        let phi = [[e[0][0], e[0][1]], [e[1][0], e[1][1]]];
        let gamma = [e[0][2], e[1][2]];
        let lambda = [e[0][3], e[1][3]];
        let out = Self {
            dt,
            phi,
            gamma0: [gamma[0] - lambda[0], gamma[1] - lambda[1]],
            gamma1: lambda,
        };
        if !out
            .phi
            .iter()
            .flatten()
            .chain(&out.gamma0)
            .chain(&out.gamma1)
            .all(|v| v.is_finite())
        {
            return Err(Error::Numerical(format!(
                "wheel discretisation is not finite for {wheel:?}, dt = {dt}"
            )));
        }
        Ok(out)
    }

    /// β: the displacement at step n+1 per unit f_{n+1} (m/N).
    #[inline]
    pub fn beta(&self) -> f64 {
        self.gamma1[0]
    }

    /// Φ s_n + (Γ − Λ) f_n: the state at n+1 before the current force is added.
    #[inline]
    pub fn known(&self, s: &WheelState, f_n: f64) -> WheelState {
        [
            self.phi[0][0] * s[0] + self.phi[0][1] * s[1] + self.gamma0[0] * f_n,
            self.phi[1][0] * s[0] + self.phi[1][1] * s[1] + self.gamma0[1] * f_n,
        ]
    }

    /// s_{n+1} = known + Λ f_{n+1}.
    #[inline]
    pub fn advance(&self, s: &WheelState, f_n: f64, f_next: f64) -> WheelState {
        let k = self.known(s, f_n);
        [
            k[0] + self.gamma1[0] * f_next,
            k[1] + self.gamma1[1] * f_next,
        ]
    }

    /// Discrete Green's function of the wheel: displacement at lags 0…n−1 due to a unit
    /// triangular force pulse at lag 0 (m/N). Its sum tends to 1/k_ps.
    pub fn pulse_response(&self, n: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity(n);
        let mut s = [0.0; 2];
        let mut f_prev = 0.0;
        for i in 0..n {
            let f = if i == 0 { 1.0 } else { 0.0 };
            s = self.advance(&s, f_prev, f);
            f_prev = f;
            out.push(s[0]);
        }
        out
    }
}

/// e^M for a 4×4 matrix: scaling and squaring with an order-20 Taylor series.
fn expm4(m: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let norm1 = (0..4)
        .map(|j| (0..4).map(|i| m[i][j].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm1 * scale > 0.5 {
        scale *= 0.5;
        squarings += 1;
    }
    let mut a = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            a[i][j] = m[i][j] * scale;
        }
    }
    // Horner: I + A(I + A/2(I + A/3(… (I + A/20))))
    let mut r = identity4();
    for k in (1..=20).rev() {
        let mut t = matmul4(&a, &r);
        for (i, row) in t.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = *v / k as f64 + if i == j { 1.0 } else { 0.0 };
            }
        }
        r = t;
    }
    for _ in 0..squarings {
        r = matmul4(&r, &r);
    }
    r
}

fn identity4() -> [[f64; 4]; 4] {
    let mut r = [[0.0; 4]; 4];
    for (i, row) in r.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    r
}

fn matmul4(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut r = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            r[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHEEL: RigidWheel = RigidWheel {
        mass: 350.0,
        stiffness: 1.0e6,
        damping: 1.0e4,
    };

    /// Closed-form response of m z'' + c z' + k z = t·H(t) (unit-slope ramp, at rest),
    /// underdamped: z = [t − 2ζ/ω_n + e^{−ζω_n t}(2ζ/ω_n cos ω_d t + (2ζ² − 1)/ω_d sin ω_d t)]/k.
    fn ramp(w: &RigidWheel, t: f64) -> f64 {
        if t <= 0.0 {
            return 0.0;
        }
        let wn = (w.stiffness / w.mass).sqrt();
        let z = w.damping / (2.0 * (w.stiffness * w.mass).sqrt());
        let wd = wn * (1.0 - z * z).sqrt();
        let e = (-z * wn * t).exp();
        (t - 2.0 * z / wn
            + e * (2.0 * z / wn * (wd * t).cos() + (2.0 * z * z - 1.0) / wd * (wd * t).sin()))
            / w.stiffness
    }

    #[test]
    fn pulse_response_matches_closed_form_ramp_superposition() {
        // Unit triangular pulse over [−h, h] = (ramp(t+h) − 2 ramp(t) + ramp(t−h))/h.
        for &(w, h) in &[
            (WHEEL, 20e-6),
            (WHEEL, 1e-3),
            (
                RigidWheel {
                    mass: 245.0,
                    stiffness: 150e6,
                    damping: 55.4e3,
                },
                2e-5,
            ),
        ] {
            let d = WheelDiscrete::new(&w, h).unwrap();
            let g = d.pulse_response(400);
            let peak = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (n, &gn) in g.iter().enumerate() {
                let t = n as f64 * h;
                let exact = (ramp(&w, t + h) - 2.0 * ramp(&w, t) + ramp(&w, t - h)) / h;
                assert!(
                    (gn - exact).abs() < 1e-7 * peak,
                    "h = {h}, n = {n}: {gn} vs {exact}"
                );
            }
            assert_eq!(d.beta(), g[0]);
            // Series of the ramp response:
            // β = ramp(h)/h = h²/(6m)·(1 − c h/(4m) + (c²/m − k) h²/(20 m) + O(h³)).
            let (m, k, c) = (w.mass, w.stiffness, w.damping);
            let series = h * h / (6.0 * m)
                * (1.0 - c * h / (4.0 * m) + (c * c / m - k) * h * h / (20.0 * m));
            assert!(
                h > 1e-4 || (d.beta() / series - 1.0).abs() < 1e-6,
                "β = {} vs {series}",
                d.beta()
            );
            assert!(d.beta() > 0.0);
        }
    }

    #[test]
    fn pulse_response_sums_to_static_compliance() {
        let d = WheelDiscrete::new(&WHEEL, 1e-3).unwrap();
        // ζω_n = 14.3 /s: 4 s of lags leaves e^{−57} of the tail.
        let sum: f64 = d.pulse_response(4000).iter().sum();
        assert!(
            (sum * WHEEL.stiffness - 1.0).abs() < 1e-10,
            "sum·k = {}",
            sum * WHEEL.stiffness
        );
    }

    #[test]
    fn constant_force_is_a_fixed_point_with_the_static_deflection() {
        let d = WheelDiscrete::new(&WHEEL, 2e-5).unwrap();
        let f = 1234.0;
        let s = [f / WHEEL.stiffness, 0.0];
        let n = d.advance(&s, f, f);
        assert!((n[0] - s[0]).abs() < 1e-14 && n[1].abs() < 1e-12, "{n:?}");
    }

    #[test]
    fn overdamped_and_undamped_are_stable_and_exact_in_energy() {
        // Undamped: |eigenvalues of Φ| = 1, det Φ = e^{tr(A)h} = 1.
        let w = RigidWheel {
            damping: 0.0,
            ..WHEEL
        };
        let d = WheelDiscrete::new(&w, 1e-3).unwrap();
        let det = d.phi[0][0] * d.phi[1][1] - d.phi[0][1] * d.phi[1][0];
        assert!((det - 1.0).abs() < 1e-13);
        // Heavily overdamped: det Φ = e^{−c h / m}.
        let w = RigidWheel {
            damping: 1e6,
            ..WHEEL
        };
        let d = WheelDiscrete::new(&w, 1e-3).unwrap();
        let det = d.phi[0][0] * d.phi[1][1] - d.phi[0][1] * d.phi[1][0];
        assert!((det / (-1e6 * 1e-3 / 350.0f64).exp() - 1.0).abs() < 1e-10);
    }

    #[test]
    fn receptance_static_limit() {
        assert!((WHEEL.receptance(0.0).re * WHEEL.stiffness - 1.0).abs() < 1e-15);
        let wn = (WHEEL.stiffness / WHEEL.mass).sqrt();
        // At resonance the receptance is −j/(ω c).
        let r = WHEEL.receptance(wn);
        assert!(
            r.re.abs() < 1e-12 * r.norm()
                && (r.im + 1.0 / (wn * WHEEL.damping)).abs() < 1e-12 * r.norm()
        );
    }
}
