//! Assembly of the track model: Rayleigh–Timoshenko rail on discrete supports
//! (rail pad – half sleeper – ballast), clamped at both ends (docs/model.md §2).
//!
//! Rail nodes sit every $h = L/n_e$ along $x \in [-k_{TCP} L,\ (N_b - k_{TCP}) L]$; sleeper
//! $k$ (1…N_b−1) is under the node at $x_k = (k - k_{TCP})L$. Each support adds one degree of
//! freedom (the half-sleeper's vertical displacement $w_s$):
//! pad $k_p + j\omega c_p$ between rail and sleeper, sleeper mass $M_s$, ballast
//! $(k_b + j\omega c_b)\,M_s/M_{s,ref}$ to ground. Degrees of freedom are numbered along x
//! (rail $w, \theta$ of each node, then the sleeper under it), which keeps the matrices
//! banded with half-bandwidth ≤ 4; the clamped end nodes carry none.
//!
//! $D(\omega) = K + j\omega C - \omega^2 M$, receptance column $j$: $D(\omega)u = e_j$ (m/N).

use super::banded::{dynamic_stiffness, dynamic_stiffness_complex, BandLu, BandMatrix};
use super::element::RayleighTimoshenkoBeam;
use super::section::{sleeper_mass_kg, SectionShape};
use crate::study::{TrackConfig, TrackKind};
use crate::{Error, Result};
use num_complex::Complex64 as C64;
use std::path::Path;

/// One discrete support (rail seat).
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteSupport {
    /// Sleeper number (1-based).
    pub number: usize,
    /// Position (m from the TCP).
    pub x: f64,
    /// Rail node above it.
    pub node: usize,
    /// Degree of freedom of the half sleeper.
    pub dof: usize,
    /// Half-sleeper mass (kg).
    pub mass: f64,
    /// Pad stiffness (N/m) and damping (N s/m).
    pub pad_k: f64,
    pub pad_c: f64,
    /// Ballast stiffness (N/m) and damping (N s/m), scaled with the sleeper.
    pub ballast_k: f64,
    pub ballast_c: f64,
}

/// The finite-element track.
#[derive(Debug, Clone)]
pub struct FeTrack {
    /// Rail node positions (m from the TCP).
    pub nodes_x: Vec<f64>,
    /// Vertical degree of freedom of each rail node (`None` at the clamped ends).
    pub w_dof: Vec<Option<usize>>,
    /// Rotation degree of freedom of each rail node.
    pub theta_dof: Vec<Option<usize>>,
    pub supports: Vec<DiscreteSupport>,
    /// Element length h (m).
    pub element_length: f64,
    /// Sleeper spacing L (m).
    pub spacing: f64,
    /// Section factor a(x) at each element's middle.
    pub element_factor: Vec<f64>,
    /// Rail mass per metre of the nominal section (kg/m).
    pub nominal_mass_per_m: f64,
    k: BandMatrix<f64>,
    c: BandMatrix<f64>,
    m: BandMatrix<f64>,
}

/// One mass on a spring and damper under the contact (P2 force model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LumpedTrack {
    pub mass: f64,
    pub stiffness: f64,
    pub damping: f64,
}

impl LumpedTrack {
    /// $\alpha(\omega) = 1/(K + j\omega C - \omega^2 M)$.
    pub fn receptance(&self, omega: f64) -> C64 {
        self.receptance_complex(C64::new(omega, 0.0))
    }

    /// The same at a complex frequency.
    pub fn receptance_complex(&self, omega: C64) -> C64 {
        (self.stiffness + C64::new(0.0, 1.0) * omega * self.damping - omega * omega * self.mass)
            .inv()
    }
}

/// A track: finite elements or lumped.
#[derive(Debug, Clone)]
pub enum TrackModel {
    Fe(Box<FeTrack>),
    Lumped(LumpedTrack),
}

impl TrackModel {
    /// Builds the track a study asks for (`study_dir` resolves `track.section_table`).
    pub fn from_config(cfg: &TrackConfig, study_dir: &Path, origin: &str) -> Result<Self> {
        match cfg.kind {
            TrackKind::Lumped => Ok(TrackModel::Lumped(LumpedTrack {
                mass: cfg.lumped_mass_kg,
                stiffness: cfg.lumped_stiffness_mn_per_m * 1e6,
                damping: cfg.lumped_damping_kns_per_m * 1e3,
            })),
            TrackKind::Fe => {
                let shape = SectionShape::from_config(cfg, study_dir, origin)?;
                Ok(TrackModel::Fe(Box::new(FeTrack::build(cfg, &shape)?)))
            }
        }
    }

    /// Receptance between the rail nodes nearest `x_response` and `x_excitation` at ω.
    pub fn receptance(&self, omega: f64, x_excitation: f64, x_response: f64) -> Result<C64> {
        match self {
            TrackModel::Lumped(l) => Ok(l.receptance(omega)),
            TrackModel::Fe(t) => {
                let (j, i) = (t.nearest_node(x_excitation), t.nearest_node(x_response));
                let lu = t.factor(omega)?;
                let u = lu.solve_unit(t.w_dof[j].expect("interior node"));
                Ok(u[t.w_dof[i].expect("interior node")])
            }
        }
    }

    /// Receptances on a frequency grid (Hz), in parallel over frequencies.
    pub fn receptance_sweep(
        &self,
        freqs_hz: &[f64],
        x_excitation: f64,
        x_response: f64,
    ) -> Result<Vec<C64>> {
        use rayon::prelude::*;
        freqs_hz
            .par_iter()
            .map(|&f| self.receptance(2.0 * std::f64::consts::PI * f, x_excitation, x_response))
            .collect()
    }
}

impl FeTrack {
    /// A fingerprint of everything the track's dynamics depend on (node positions, degrees
    /// of freedom, supports, sections, the mass, damping and stiffness matrices, every
    /// number by its bits): equal for equal tracks, different otherwise. For in-process
    /// memos only, not stored.
    pub fn fingerprint(&self) -> String {
        let mut h = blake3::Hasher::new();
        let mut f = |v: f64| {
            h.update(&v.to_bits().to_le_bytes());
        };
        for &x in self.nodes_x.iter().chain(&self.element_factor) {
            f(x);
        }
        for s in &self.supports {
            for v in [s.x, s.mass, s.pad_k, s.pad_c, s.ballast_k, s.ballast_c] {
                f(v);
            }
            f(s.number as f64);
            f(s.node as f64);
            f(s.dof as f64);
        }
        for v in [self.element_length, self.spacing, self.nominal_mass_per_m] {
            f(v);
        }
        for d in self.w_dof.iter().chain(&self.theta_dof) {
            f(d.map_or(-1.0, |d| d as f64));
        }
        for m in [&self.k, &self.c, &self.m] {
            for v in [m.n, m.kl, m.ku] {
                f(v as f64);
            }
            for &v in m.entries() {
                f(v);
            }
        }
        h.finalize().to_hex().to_string()
    }

    /// Assembles K, C and M.
    pub fn build(cfg: &TrackConfig, shape: &SectionShape) -> Result<Self> {
        let spacing = cfg.sleeper_spacing_m;
        let ne = cfg.elements_per_bay;
        let h = spacing / ne as f64;
        let n_el = cfg.bays * ne;
        let x_start = -(cfg.tcp_sleeper as f64) * spacing;
        let nodes_x: Vec<f64> = (0..=n_el).map(|i| x_start + i as f64 * h).collect();
        // Degrees of freedom along x.
        let mut w_dof = vec![None; n_el + 1];
        let mut theta_dof = vec![None; n_el + 1];
        let mut supports = Vec::new();
        let mut ndof = 0;
        let e = cfg.rail_youngs_modulus_gpa * 1e9;
        let g = e / (2.0 * (1.0 + cfg.rail_poisson_ratio));
        let ms_ref = cfg.sleeper_mass_kg;
        for i in 0..=n_el {
            if i == 0 || i == n_el {
                continue;
            }
            w_dof[i] = Some(ndof);
            theta_dof[i] = Some(ndof + 1);
            ndof += 2;
            if i % ne == 0 {
                let number = i / ne;
                let mass = sleeper_mass_kg(cfg, number);
                let scale = mass / ms_ref;
                supports.push(DiscreteSupport {
                    number,
                    x: nodes_x[i],
                    node: i,
                    dof: ndof,
                    mass,
                    pad_k: cfg.pad_stiffness_kn_per_mm * 1e6,
                    pad_c: cfg.pad_damping_ns_per_mm * 1e3,
                    ballast_k: cfg.ballast_stiffness_kn_per_mm * 1e6 * scale,
                    ballast_c: cfg.ballast_damping_ns_per_mm * 1e3 * scale,
                });
                ndof += 1;
            }
        }
        if ndof == 0 {
            return Err(Error::input(
                "",
                "track.bays",
                "the track has no free degrees of freedom",
            ));
        }
        // Half-bandwidth from the element connectivity.
        let mut bw = 0;
        let elem_dofs = |i: usize| [w_dof[i], theta_dof[i], w_dof[i + 1], theta_dof[i + 1]];
        for i in 0..n_el {
            let d: Vec<usize> = elem_dofs(i).iter().flatten().copied().collect();
            for &a in &d {
                for &b in &d {
                    bw = bw.max(a.abs_diff(b));
                }
            }
        }
        for s in &supports {
            bw = bw.max(s.dof.abs_diff(w_dof[s.node].unwrap()));
        }
        let mut k = BandMatrix::<f64>::zeros(ndof, bw, bw);
        let mut c = BandMatrix::<f64>::zeros(ndof, bw, bw);
        let mut m = BandMatrix::<f64>::zeros(ndof, bw, bw);
        let mut element_factor = Vec::with_capacity(n_el);
        for i in 0..n_el {
            let a = shape.mean_factor(nodes_x[i], nodes_x[i + 1]);
            element_factor.push(a);
            let beam = RayleighTimoshenkoBeam {
                e,
                g,
                rho: cfg.rail_density_kg_per_m3,
                area: a * cfg.rail_area_m2,
                inertia: a * cfg.rail_second_moment_m4,
                kappa: cfg.rail_shear_coefficient,
                length: h,
            };
            let (ke, me) = (beam.stiffness(), beam.mass());
            let d = elem_dofs(i);
            for (p, dp) in d.iter().enumerate() {
                let Some(dp) = dp else { continue };
                for (q, dq) in d.iter().enumerate() {
                    let Some(dq) = dq else { continue };
                    k.add(*dp, *dq, ke[p][q]);
                    m.add(*dp, *dq, me[p][q]);
                }
            }
        }
        for s in &supports {
            let (r, sd) = (w_dof[s.node].unwrap(), s.dof);
            for (mat, v, g) in [
                (&mut k, s.pad_k, s.ballast_k),
                (&mut c, s.pad_c, s.ballast_c),
            ] {
                mat.add(r, r, v);
                mat.add(sd, sd, v + g);
                mat.add(r, sd, -v);
                mat.add(sd, r, -v);
            }
            m.add(sd, sd, s.mass);
        }
        Ok(Self {
            nodes_x,
            w_dof,
            theta_dof,
            supports,
            element_length: h,
            spacing,
            element_factor,
            nominal_mass_per_m: cfg.rail_density_kg_per_m3 * cfg.rail_area_m2,
            k,
            c,
            m,
        })
    }

    /// Number of degrees of freedom.
    pub fn ndof(&self) -> usize {
        self.k.n
    }

    /// The rail node nearest x (clamped ends excluded).
    pub fn nearest_node(&self, x: f64) -> usize {
        let i = ((x - self.nodes_x[0]) / self.element_length).round();
        (i.max(1.0) as usize).min(self.nodes_x.len() - 2)
    }

    /// The LU factors of $D(\omega)$.
    pub fn factor(&self, omega: f64) -> Result<BandLu> {
        BandLu::factor(dynamic_stiffness(&self.k, &self.c, &self.m, omega)).map_err(|e| {
            Error::Numerical(format!("track dynamic stiffness at ω = {omega} rad/s: {e}"))
        })
    }

    /// The LU factors of $D(\omega)$ at a complex frequency.
    pub fn factor_complex(&self, omega: C64) -> Result<BandLu> {
        BandLu::factor(dynamic_stiffness_complex(&self.k, &self.c, &self.m, omega)).map_err(|e| {
            Error::Numerical(format!("track dynamic stiffness at ω = {omega} rad/s: {e}"))
        })
    }

    /// K, C and M.
    pub(crate) fn matrices(&self) -> (&BandMatrix<f64>, &BandMatrix<f64>, &BandMatrix<f64>) {
        (&self.k, &self.c, &self.m)
    }

    /// The static stiffness matrix K (for tests and the static compliance).
    pub fn stiffness_matrix(&self) -> &BandMatrix<f64> {
        &self.k
    }

    /// Total rail mass of the model (kg), from the mass matrix's rigid translation.
    pub fn rail_mass(&self) -> f64 {
        let mut u = vec![0.0; self.ndof()];
        for d in self.w_dof.iter().flatten() {
            u[*d] = 1.0;
        }
        let mu = self.m.mul_vec(&u);
        u.iter().zip(&mu).map(|(a, b)| a * b).sum::<f64>()
    }
}
