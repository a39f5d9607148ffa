//! FFT of real records with physical scaling, over realfft/rustfft with shared plans.
//!
//! $X_k = \Delta t\,\sum_{n=0}^{N-1} x_n e^{-j2\pi kn/N}$, $k = 0\dots\lfloor N/2\rfloor$,
//! approximates $X(\omega_k) = \int x(t) e^{-j\omega_k t}\,dt$ (units·s). Derived spectra:
//! - one-sided energy spectral density $G_k = 2|X_k|^2$ (units²·s/Hz), with bin widths
//!   $w_k$ ($\Delta f$, or $\Delta f/2$ at DC and at the Nyquist bin of an even N) so that
//!   $\sum_k G_k w_k = \Delta t \sum_n x_n^2$ (Parseval);
//! - one-sided amplitude $A_k = c_k|X_k|/T$ with $T = N\Delta t$, $c_k = 2$ (1 at DC and
//!   Nyquist): a tone $a\cos(2\pi f_k t + \phi)$ on a bin gives $A_k = a$, DC gives the mean;
//! - the inverse $x_n = \Delta f \sum_{k=0}^{N-1} X_k e^{+j2\pi kn/N}$ (rustfft does not
//!   normalise; the factor Δf = 1/(NΔt) is applied here).
//!
//! Plans are made once per length by one process-wide planner and shared (`Arc`) between
//! threads; making a plan takes the planner's lock, running it does not.

use crate::{Error, Result};
use num_complex::Complex64 as C64;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use std::f64::consts::PI;
use std::sync::{Arc, Mutex, OnceLock};

fn planner() -> &'static Mutex<RealFftPlanner<f64>> {
    static PLANNER: OnceLock<Mutex<RealFftPlanner<f64>>> = OnceLock::new();
    PLANNER.get_or_init(|| Mutex::new(RealFftPlanner::new()))
}

/// The shared forward real FFT plan of length n.
pub fn forward_plan(n: usize) -> Arc<dyn RealToComplex<f64>> {
    planner()
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .plan_fft_forward(n)
}

/// The shared inverse real FFT plan of length n.
pub fn inverse_plan(n: usize) -> Arc<dyn ComplexToReal<f64>> {
    planner()
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .plan_fft_inverse(n)
}

/// One-sided spectrum of a real record of `n` samples at step `dt`.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Sampling step (s).
    pub dt: f64,
    /// Transform length N (padded record length).
    pub n: usize,
    /// $X_k$ for k = 0 ..= N/2 (units·s).
    pub values: Vec<C64>,
}

impl Spectrum {
    /// The spectrum of the record as given (prepare it first: [`super::Preparation`]).
    pub fn of_record(x: &[f64], dt: f64) -> Result<Spectrum> {
        let n = x.len();
        if n == 0 || dt.is_nan() || dt <= 0.0 {
            return Err(Error::Numerical(format!(
                "spectrum of a record of {n} samples at dt = {dt} s"
            )));
        }
        let plan = forward_plan(n);
        let mut input = x.to_vec();
        let mut values = plan.make_output_vec();
        plan.process(&mut input, &mut values)
            .map_err(|e| Error::Numerical(format!("forward FFT: {e}")))?;
        values.iter_mut().for_each(|v| *v *= dt);
        Ok(Spectrum { dt, n, values })
    }

    /// Frequency resolution Δf = 1/(NΔt) (Hz).
    pub fn df(&self) -> f64 {
        1.0 / (self.n as f64 * self.dt)
    }

    /// Record duration T = NΔt (s).
    pub fn duration_s(&self) -> f64 {
        self.n as f64 * self.dt
    }

    /// Frequency of bin k (Hz).
    pub fn frequency_hz(&self, k: usize) -> f64 {
        k as f64 * self.df()
    }

    /// Angular frequency of bin k (rad/s).
    pub fn omega(&self, k: usize) -> f64 {
        2.0 * PI * self.frequency_hz(k)
    }

    /// Whether bin k is DC or the Nyquist bin of an even N (counted once, half width).
    fn is_edge_bin(&self, k: usize) -> bool {
        k == 0 || (self.n % 2 == 0 && k == self.n / 2)
    }

    /// Frequency interval [lo, hi] (Hz) that bin k stands for.
    pub fn bin_interval_hz(&self, k: usize) -> (f64, f64) {
        let (df, f) = (self.df(), self.frequency_hz(k));
        let nyquist = 0.5 / self.dt;
        ((f - 0.5 * df).max(0.0), (f + 0.5 * df).min(nyquist))
    }

    /// One-sided amplitude spectrum $A_k$ (units): the amplitude of a tone on bin k.
    pub fn amplitude(&self) -> Vec<f64> {
        let t = self.duration_s();
        (0..self.values.len())
            .map(|k| {
                let c = if self.is_edge_bin(k) { 1.0 } else { 2.0 };
                c * self.values[k].norm() / t
            })
            .collect()
    }

    /// Total energy $\sum_k G_k w_k = \Delta t \sum x_n^2$ (units²·s).
    pub fn energy(&self) -> f64 {
        let df = self.df();
        self.values
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let w = if self.is_edge_bin(k) { 0.5 * df } else { df };
                2.0 * v.norm_sqr() * w
            })
            .sum()
    }

    /// The same grid with every value replaced by `f(k, ω_k, X_k)` (e.g. a transfer function).
    pub fn map(&self, mut f: impl FnMut(usize, f64, C64) -> C64) -> Spectrum {
        let values = self
            .values
            .iter()
            .enumerate()
            .map(|(k, v)| f(k, self.omega(k), *v))
            .collect();
        Spectrum {
            dt: self.dt,
            n: self.n,
            values,
        }
    }

    /// The real record $x_n$ (n = 0 … N−1) whose spectrum this is.
    pub fn inverse(&self) -> Result<Vec<f64>> {
        let plan = inverse_plan(self.n);
        let mut spec = self.values.clone();
        spec[0].im = 0.0;
        if self.n % 2 == 0 {
            let last = spec.len() - 1;
            spec[last].im = 0.0;
        }
        let mut out = plan.make_output_vec();
        plan.process(&mut spec, &mut out)
            .map_err(|e| Error::Numerical(format!("inverse FFT: {e}")))?;
        let df = self.df();
        out.iter_mut().for_each(|v| *v *= df);
        Ok(out)
    }
}
