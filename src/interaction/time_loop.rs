//! Time-domain wheel–rail interaction over the crossing (docs/model.md §7).
//!
//! **Kinematics.** The wheel runs at constant speed V in the move's direction s (+1
//! facing, −1 trailing) from `x_start` to `x_end`: x_n = x_start + s·V·n·Δt,
//! n = 0 … N, N = ⌊|x_end − x_start| / (VΔt)⌋, t_n = n·Δt.
//!
//! **Displacements** (each exact for a force linear between samples, see
//! [`crate::wheel::rigid`] and [`MovingGreen`]):
//! - rail under the wheel, positive *down*: z_r(n) = P_n + G0_n·F_n, with the past
//!   P_n = Σ_{m≥1} F_{n−m} G(x_{n−m}, m) and G0_n = G(x_n, 0) (see `convolution.rs`);
//! - wheel from its static position, positive *up*: z_w(n) = K_n + β·(F_n − F0), with K_n
//!   the wheel's response to the forces before n; rigid, or flexible (rigid body plus
//!   modes, [`crate::wheel::FlexibleDiscrete`]: β and K_n summed over the parts).
//!
//! **Approach.** Rail i (wing or nose) has its running surface at g_i(x) (up) on the
//! undeformed track, at g_i(x_n) − z_r(n) under load (z_r is down); the wheel's lowest
//! point is at z_w(n) + c (z_w is up), with c a constant fixed by the static start. The
//! interpenetration, rail top minus wheel bottom, > 0 in compression, is
//!
//! $$ \delta_i(n) = g_i(x_n) - z_r(n) - z_w(n) - c , $$
//!
//! as docs/model.md §7 writes it (z_w up, z_r down, g_i the rail's rigid-touch height,
//! up).
//!
//! Both contacts load the same equivalent rail at the same point and the same wheel, so
//! with the total S = F_wing + F_nose:
//!
//! $$ \delta_i = a_i - k\,S,\qquad a_i = g_i(x_n) - c - P_n - K_n + \beta F_0,\qquad
//!    k = G0_n + \beta > 0 . $$
//!
//! **Contact.** A [`ContactLaw`] gives the patch forces from the approach to the envelope
//! δ = a_env − kS (a_env = max_i a_i): tier 1 F_i = C_H·max(δ_i, 0)^{3/2} on every rail
//! present at x_n ([`HertzLaw`]), or a NORM contact table per rail ([`PerRailLaw`]), or
//! NORM solved at every step. The equations F_i = F_i(a_i − kS) reduce exactly to one
//! scalar equation for S,
//!
//! $$ h(S) = S - T(x_n, a_{env} - kS) = 0,\qquad T = \sum_i F_i , $$
//!
//! h increasing (h′ = 1 + k·dT/dδ ≥ 1, T monotone), so the root is unique: S = 0 when
//! a_env ≤ 0 (loss of contact), else in the bracket [0, min(T(a_env), a_env / k)]. It is
//! found by Newton's method safeguarded by bisection on that bracket, started from the
//! previous step's force, to |ΔS| ≤ 10⁻¹⁰·max(S, 10⁻³F0); failure to converge is an
//! [`Error::Numerical`]. The recorded total is the sum of the patch forces at the root.
//! Where both rails are present the lower one carries load once it is within the approach
//! of the upper one: at a crossing with dip angle α the load moves from wing to nose over
//! |x − x_t| ≲ δ/α (≈ 9 mm at 12 mrad), a time ≈ 2δ0/(αV) that smooths the kink.
//!
//! **Static start.** Before step 0 the force was F0 for all M − 1 lags, applied at the
//! lead-in positions x_j = x_start + s·V·j·Δt (j < 0), the wheel at rest at z_w = 0, so
//! K_0 = 0, and if step 0 carries F0 too, z_r(0) = Σ_{m≥0} F0·G(x_{−m}, m) =: z_r⁰.
//! Lead-in positions beyond the Green's function's rows use its end rows (the clamping of
//! [`MovingGreen::locate`]); the section itself must lie within the rows. Choosing
//!
//! $$ c = g_{env}(x_0) - z_r^0 - \delta_0,\qquad T(x_0, \delta_0) = F_0 $$
//!
//! (g_env the higher rail at x_0; δ0 = (F0/C_H)^{2/3} for Hertz, else found by bisection on
//! the law, [`approach_for_force`]) makes the carrying rail's approach at step 0 exactly δ0,
//! so step 0, solved like every other step, returns F0: the run starts in equilibrium.
//!
//! **Output** ([`SimulationResult`]): z positive up for both bodies (docs/model.md §0):
//! `wheel_z_m` = z_w, `rail_z_m` = −z_r (the rail under the contact, static deflection
//! included).

use crate::green::MovingGreen;
use crate::study::{Move, SimulationConfig, VehicleConfig};
use crate::{Error, Result};

use super::contact_law::{
    approach_for_force, envelope, ContactLaw, HertzLaw, PerRailLaw, RailForce,
};
use super::convolution::MovingConvolution;
use crate::contact::HertzContact;
use crate::geometry::crossing::{RailHeights, NOSE, WING};
use crate::wheel::FlexibleWheel;
use crate::wheel::RigidWheel;

/// Everything one run needs, in SI units.
#[derive(Clone, Copy)]
pub struct SimulationInput<'a> {
    /// Rail side: the moving Green's function for this speed and move.
    pub green: &'a MovingGreen,
    pub wheel: RigidWheel,
    /// `Some`: the flexible wheel (the same rigid body plus its modes) replaces `wheel`.
    pub flexible: Option<&'a FlexibleWheel>,
    /// Tier 1 contact; also the linearised stiffness of the noise stage.
    pub contact: HertzContact,
    /// `Some`: per-rail force–approach curves (a NORM contact table) replace the Hertz
    /// springs ([`PerRailLaw`]); see also [`simulate_with_law`].
    pub rails: Option<&'a dyn RailForce>,
    pub geometry: &'a dyn RailHeights,
    /// Speed V (m/s).
    pub speed: f64,
    pub r#move: Move,
    /// Where the wheel starts and stops (m from the TCP); `x_end − x_start` has the sign
    /// of the move.
    pub x_start: f64,
    pub x_end: f64,
    /// Time step Δt (s); must be the Green's function's.
    pub dt: f64,
}

impl std::fmt::Debug for SimulationInput<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimulationInput")
            .field(
                "green",
                &format_args!(
                    "{} rows × {} lags, dt = {} s",
                    self.green.n_rows, self.green.n_lags, self.green.dt
                ),
            )
            .field("wheel", &self.wheel)
            .field("flexible_modes", &self.flexible.map(|w| w.modes.len()))
            .field("contact", &self.contact)
            .field("rails", &self.rails.is_some())
            .field("speed", &self.speed)
            .field("move", &self.r#move)
            .field("x_start", &self.x_start)
            .field("x_end", &self.x_end)
            .field("dt", &self.dt)
            .finish_non_exhaustive()
    }
}

/// Start and end of a section of `length` centred on `center` for a move: facing runs
/// from center − length/2 to center + length/2, trailing the other way.
pub fn section_ends(center: f64, length: f64, mv: Move) -> (f64, f64) {
    let h = 0.5 * length * mv.sign();
    (center - h, center + h)
}

/// The wheel's run in SI, resolved once per job: speed and direction, the section it runs
/// over, the time step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Speed V (m/s).
    pub speed_m_per_s: f64,
    pub r#move: Move,
    /// Where the wheel starts and stops (m from the TCP), [`section_ends`].
    pub x_start_m: f64,
    pub x_end_m: f64,
    /// Time step Δt (s).
    pub dt_s: f64,
}

impl Motion {
    /// The run of a study's `[vehicle]` and `[simulation]` tables: V = `speed_kmh`/3.6,
    /// Δt = `time_step_us`·10⁻⁶, the section of `section_length_m` centred on
    /// `section_center_m` in the direction of `move`.
    pub fn from_config(v: &VehicleConfig, s: &SimulationConfig) -> Self {
        let (x_start_m, x_end_m) = section_ends(s.section_center_m, s.section_length_m, v.r#move);
        Self {
            speed_m_per_s: v.speed_kmh / 3.6,
            r#move: v.r#move,
            x_start_m,
            x_end_m,
            dt_s: s.time_step_us * 1e-6,
        }
    }
}

impl<'a> SimulationInput<'a> {
    /// The run of one job with the rigid wheel and the Hertz contact; the caller sets
    /// [`Self::flexible`] and [`Self::rails`] for the other models. Refuses a moving
    /// Green's function sampled at another time step, speed or direction; errors name
    /// `file`.
    pub fn new(
        green: &'a MovingGreen,
        geometry: &'a dyn RailHeights,
        wheel: RigidWheel,
        contact: HertzContact,
        motion: &Motion,
        file: &str,
    ) -> Result<Self> {
        let input = Self {
            green,
            wheel,
            flexible: None,
            contact,
            rails: None,
            geometry,
            speed: motion.speed_m_per_s,
            r#move: motion.r#move,
            x_start: motion.x_start_m,
            x_end: motion.x_end_m,
            dt: motion.dt_s,
        };
        input.check_green().map_err(|e| e.in_file(file))?;
        Ok(input)
    }

    /// The moving Green's function belongs to this run: sampled at its time step, and
    /// for its speed and direction ([`MovingGreen::sampled_for`]).
    fn check_green(&self) -> Result<()> {
        let (g, dt) = (self.green, self.dt);
        if !(dt > 0.0 && (g.dt - dt).abs() <= 1e-9 * dt) {
            return Err(Error::input(
                "simulation input",
                "simulation.time_step_us",
                format!(
                    "the moving Green's function was sampled at {} µs, the study asks for {} µs",
                    g.dt * 1e6,
                    dt * 1e6
                ),
            ));
        }
        let Some(s) = g.sampled_for else {
            return Ok(());
        };
        let sign = self.r#move.sign();
        if (s.speed_m_per_s - self.speed).abs() <= 1e-12 * self.speed.abs() && s.sign == sign {
            return Ok(());
        }
        let dir = |x: f64| if x > 0.0 { "facing" } else { "trailing" };
        Err(Error::input(
            "simulation input",
            "vehicle.speed_kmh",
            format!(
                "the moving Green's function was sampled for {} km/h {}, the run is at {} km/h {}",
                s.speed_m_per_s * 3.6,
                dir(s.sign),
                self.speed * 3.6,
                dir(sign)
            ),
        ))
    }
}

/// Time histories of one run, one entry per step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimulationResult {
    /// Time from the start (s).
    pub t_s: Vec<f64>,
    /// Wheel position (m from the TCP).
    pub x_m: Vec<f64>,
    /// Total contact force (N, compression).
    pub force_n: Vec<f64>,
    /// Wing-rail contact force (N); NaN where the wing rail is absent.
    pub force_wing_n: Vec<f64>,
    /// Crossing-nose contact force (N); NaN where the nose is absent.
    pub force_nose_n: Vec<f64>,
    /// Wheel displacement from its static position (m, up).
    pub wheel_z_m: Vec<f64>,
    /// Rail displacement under the contact, static deflection included (m, up).
    pub rail_z_m: Vec<f64>,
    /// Time step Δt (s).
    pub dt_s: f64,
    /// Static load F0 (N).
    pub static_load_n: f64,
    pub info: LoopInfo,
}

/// How the contact solves went.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LoopInfo {
    pub steps: usize,
    /// Newton iterations over the run, and the most in one step.
    pub newton_iterations: usize,
    pub max_newton_iterations: usize,
}

/// Iteration limit of the per-step contact solve.
const MAX_NEWTON: usize = 200;
/// Relative tolerance of the per-step contact solve.
const NEWTON_TOL: f64 = 1e-10;

/// Runs the time loop (see the module doc) with the input's contact law: the per-rail
/// curves when [`SimulationInput::rails`] is set, else the Hertz springs.
pub fn simulate(input: &SimulationInput) -> Result<SimulationResult> {
    match input.rails {
        Some(r) => simulate_with_law(input, &mut PerRailLaw(r)),
        None => simulate_with_law(input, &mut HertzLaw(input.contact)),
    }
}

/// Runs the time loop with any contact law (e.g. NORM at every step).
pub fn simulate_with_law(
    input: &SimulationInput,
    law: &mut dyn ContactLaw,
) -> Result<SimulationResult> {
    let g = input.green;
    let bad = |field: &str, reason: String| Err(Error::input("simulation input", field, reason));
    if g.n_lags == 0 || g.rows.len() != g.n_rows * g.n_lags || g.n_rows == 0 {
        return Err(Error::Numerical(format!(
            "moving Green's function has {} rows × {} lags but {} values",
            g.n_rows,
            g.n_lags,
            g.rows.len()
        )));
    }
    let dt = input.dt;
    let v = input.speed;
    if !(v.is_finite() && v > 0.0) {
        return bad(
            "vehicle.speed_kmh",
            format!("must be positive, found {v} m/s"),
        );
    }
    input.check_green()?;
    let sign = input.r#move.sign();
    let length = (input.x_end - input.x_start) * sign;
    if !(length.is_finite() && length > 0.0) {
        return bad(
            "simulation.section_length_m",
            format!(
                "a {} move from x = {} m must end beyond it in its direction, not at x = {} m",
                input.r#move.as_str(),
                input.x_start,
                input.x_end
            ),
        );
    }
    if g.n_rows > 1 {
        let (lo, hi) = (g.x0, g.x0 + (g.n_rows - 1) as f64 * g.dx);
        let tol = 1e-9 * g.dx;
        for x in [input.x_start, input.x_end] {
            if x < lo - tol || x > hi + tol {
                return Err(Error::Numerical(format!(
                    "the section runs to x = {x} m, outside the moving Green's function's rows, {lo} … {hi} m"
                )));
            }
        }
    }
    let n_last = (length / (v * dt) + 1e-9).floor() as usize;
    let step_dx = sign * v * dt;
    let x_of = |j: i64| input.x_start + step_dx * j as f64;

    let hertz = input.contact;
    let f0 = hertz.static_load;
    let rigid_only;
    let flexible = match input.flexible {
        Some(w) => w,
        None => {
            rigid_only = FlexibleWheel::rigid_only(input.wheel);
            &rigid_only
        }
    };
    let wheel = flexible.discretise(dt)?;
    let beta = wheel.beta();

    let mut conv = MovingConvolution::new(g, n_last, x_of);
    conv.set_lead_in(f0);
    let heights0 = input.geometry.heights(input.x_start);
    let Some(g_env0) = envelope(&heights0) else {
        return bad(
            "crossing",
            format!(
                "no rail carries the wheel at the start of the section, x = {} m",
                input.x_start
            ),
        );
    };
    let z_r0 = conv.past(0) + conv.g0(0) * f0;
    let delta0 = approach_for_force(law, input.x_start, &heights0, f0, hertz.static_approach())
        .map_err(|e| Error::Numerical(format!("static start at x = {} m: {e}", input.x_start)))?;
    let offset = g_env0 - z_r0 - delta0;

    let n = n_last + 1;
    let mut out = SimulationResult {
        t_s: Vec::with_capacity(n),
        x_m: Vec::with_capacity(n),
        force_n: Vec::with_capacity(n),
        force_wing_n: Vec::with_capacity(n),
        force_nose_n: Vec::with_capacity(n),
        wheel_z_m: Vec::with_capacity(n),
        rail_z_m: Vec::with_capacity(n),
        dt_s: dt,
        static_load_n: f0,
        info: LoopInfo {
            steps: n,
            ..LoopInfo::default()
        },
    };
    let mut state = wheel.rest();
    let mut f_prev = 0.0; // F − F0 at the previous step
    let mut s_prev = f0;
    for step in 0..n {
        let x = x_of(step as i64);
        let heights = input.geometry.heights(x);
        let past = conv.past(step);
        let g0 = conv.g0(step);
        let known = wheel.known(&state, f_prev);
        let k = g0 + beta;
        if !(k > 0.0 && k.is_finite() && past.is_finite()) {
            return Err(Error::Numerical(format!("step {step}, x = {x} m: coupling G(x,0) + β = {k} m/N must be positive, past = {past} m")));
        }
        let base = -offset - past - known + beta * f0;
        let a_env = envelope(&heights).map(|e| e + base);
        let step_err = |e: String| Error::Numerical(format!("step {step}, x = {x} m: {e}"));
        let (total, iters) =
            solve_total(law, x, &heights, a_env, k, s_prev, f0).map_err(step_err)?;
        let patch = match a_env {
            Some(a) => {
                law.evaluate(x, &heights, a - k * total)
                    .map_err(|e| step_err(e.to_string()))?
                    .patch
            }
            None => [f64::NAN; 2],
        };
        let total = patch.iter().filter(|f| !f.is_nan()).sum::<f64>();
        let f = total - f0;
        wheel.advance(&mut state, f_prev, f);
        conv.set_force(step as i64, total);
        out.t_s.push(step as f64 * dt);
        out.x_m.push(x);
        out.force_n.push(total);
        out.force_wing_n.push(patch[WING]);
        out.force_nose_n.push(patch[NOSE]);
        out.wheel_z_m
            .push(crate::wheel::FlexibleDiscrete::displacement(&state));
        out.rail_z_m.push(-(past + g0 * total));
        out.info.newton_iterations += iters;
        out.info.max_newton_iterations = out.info.max_newton_iterations.max(iters);
        f_prev = f;
        s_prev = total;
    }
    Ok(out)
}

/// Root S ≥ 0 of h(S) = S − T(x, a_env − kS) (module docs); `a_env` = the free approach
/// to the envelope, `None` when no rail is present. Returns the root and the iterations.
fn solve_total(
    law: &mut dyn ContactLaw,
    x: f64,
    heights: &[Option<f64>; 2],
    a_env: Option<f64>,
    k: f64,
    guess: f64,
    f0: f64,
) -> std::result::Result<(f64, usize), String> {
    let Some(a) = a_env else { return Ok((0.0, 0)) };
    if !a.is_finite() {
        return Err(format!("non-finite free approach {a}"));
    }
    if a <= 0.0 {
        return Ok((0.0, 0));
    }
    let mut eval = |d: f64| law.evaluate(x, heights, d).map_err(|e| e.to_string());
    let f_free = eval(a)?.total;
    let (mut lo, mut hi) = (0.0, f_free.min(a / k));
    let floor = 1e-3 * f0;
    let mut s = guess.clamp(lo, hi);
    for it in 1..=MAX_NEWTON {
        let e = eval(a - k * s)?;
        let h = s - e.total;
        let dh = 1.0 + k * e.slope;
        if h == 0.0 {
            return Ok((s, it));
        }
        if h < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
        let mut next = s - h / dh;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        let tol = NEWTON_TOL * next.max(floor);
        if (next - s).abs() <= tol || hi - lo <= tol {
            return Ok((next, it));
        }
        s = next;
    }
    Err(format!(
        "contact force did not converge in {MAX_NEWTON} iterations (bracket {lo} … {hi} N)"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_solve_matches_the_closed_form_root() {
        let h = HertzContact::from_linear_stiffness(1e5, 1.44e9).unwrap();
        let mut law = HertzLaw(h);
        let mut solve = |heights: [Option<f64>; 2], k: f64, guess: f64| {
            solve_total(&mut law, 0.0, &heights, envelope(&heights), k, guess, 1e5)
        };
        // One rail: S = C_H (a − kS)^{3/2}; pick S, build a, solve back.
        for &(s_true, k) in &[(1e5, 2e-9), (3.5e5, 7e-10), (12.0, 1e-8), (2e4, 1e-12)] {
            let a = h.approach(s_true) + k * s_true;
            for guess in [0.0, 1e5, 1e7] {
                let (s, _) = solve([Some(a), None], k, guess).unwrap();
                assert!(
                    (s - s_true).abs() < 1e-9 * s_true.max(100.0),
                    "{s} vs {s_true}"
                );
            }
        }
        // Two rails: the patch forces sum to the total and follow their own approaches.
        let k = 1.5e-9;
        let (s, _) = solve([Some(2.1e-4), Some(1.6e-4)], k, 1e5).unwrap();
        let f1 = h.force(2.1e-4 - k * s);
        let f2 = h.force(1.6e-4 - k * s);
        assert!(f2 > 0.0 && f1 > f2);
        assert!((f1 + f2 - s).abs() < 1e-9 * s);
        // No approach anywhere: no force.
        assert_eq!(solve([Some(-1e-5), None], k, 1e5).unwrap().0, 0.0);
        assert_eq!(solve([None, None], k, 1e5).unwrap().0, 0.0);
        assert!(solve([Some(f64::NAN), None], k, 1e5).is_err());
    }

    #[test]
    fn section_ends_follow_the_move() {
        assert_eq!(section_ends(0.0, 10.0, Move::Facing), (-5.0, 5.0));
        assert_eq!(section_ends(1.0, 4.0, Move::Trailing), (3.0, -1.0));
    }
}
