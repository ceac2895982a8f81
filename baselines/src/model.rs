//! The paper's stance models (Eqs. 1-5 of Harbick & Sukhatme, ICRA 2002) as pure
//! functions, and the Dormand-Prince driver that integrates them over `ydot`.
//!
//! Sign convention: `g` is the magnitude (9.81, acting along -y). The paper writes
//! `g = -9.81` and puts `+ g` in its denominators and `sqrt(2 g (y_lo - y_max))` under
//! its roots; here those read `- g` and `sqrt(2 g (y_max - y_lo))`. The stance equation
//! behind Eq. 4 is `m_s yddot = K_s / L - mu_k Ldot - m_s g` with `ydot = Ldot` in the
//! 1-D model, so `dL/dydot = Ldot / yddot = ydot / (K_s / (m_s L) - mu_k ydot / m_s - g)`.
//!
//! The integrations run from lift-off (`ydot = ydot_lo- > 0`, `L = L_max`) backwards in
//! time to touch-down (`ydot = ydot_td <= 0`). In stance `yddot > 0` (the spring force at
//! `L_max`, `A_p P_0 = 196 N`, is 2.4 times the body weight), so `ydot` is monotone and a
//! valid independent variable. A state where `yddot (sin theta)` falls below
//! [`STALL_ACCEL`] (or `L <= 0`, or `sin theta <= 0`) is outside the model and ends the
//! integration with [`ModelError::Singular`] (before the bottom of stance) or
//! [`ModelError::SingularOnDescent`] (after it).
//!
//! The integrator steps forward in `s = -ydot` (from `-ydot_lo-` up to `-ydot_td`),
//! because `hopper_env`'s `Dopri5` takes positive steps only.

use std::cell::Cell;

use hopper_env::integrator::span::{self, SpanError, SpanOptions};
use hopper_env::integrator::StepError;
use hopper_env::params::L_MAX_DEFAULT;
use hopper_env::PlantParams;
use nalgebra::{SVector, Vector1, Vector2};
use serde::{Deserialize, Serialize};

use crate::stats;

/// Lower end of the leg-setting range the policies return (the env's default action
/// box is `[L_SET_MIN, L_MAX_DEFAULT]`); one constant with the core's.
pub use hopper_env::params::L_SET_MIN;

/// Why a model evaluation gave no setting. Policies turn every one of these into their
/// documented fallback; they never panic.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// An input (or a quantity derived from it) is NaN or infinite.
    #[error("non-finite input or intermediate quantity")]
    NonFinite,
    /// The leg geometry is impossible (`sin theta <= 0`).
    #[error("leg angle outside (0, pi): sin(theta) <= 0")]
    Geometry,
    /// The stance model left its domain (`yddot <= 0`, `L <= 0` or `sin theta <= 0`).
    #[error("stance model singular (yddot <= 0, L <= 0 or sin(theta) <= 0)")]
    Singular,
    /// The step size fell below its floor.
    #[error("integrator step size underflow at s = {s}")]
    Underflow { s: f64 },
    /// More steps than the limit.
    #[error("integrator step limit reached")]
    StepLimit,
    /// Integrated back past the bottom of stance, the leg grew longer than
    /// `l_set_max` (at length `l`): the setting would exceed the range (too much energy
    /// to absorb). The integration stops there, which also keeps it out of the singular
    /// region where the weak long spring no longer carries the body (`yddot -> 0`).
    #[error("setting above the range: leg length {l} m > l_set_max on the way to touch-down")]
    AboveRange { l: f64 },
    /// The model broke down after the bottom of stance (at `ydot < 0`, leg length `l`):
    /// going back towards touch-down, `yddot -> 0` (the spring, weakened by a long leg
    /// or a leaning `sin theta`, no longer decelerates the body) or `sin theta -> 0`, and
    /// `dL/dydot` grows without bound. No setting in the model reaches this touch-down
    /// speed; the fixed-point solver treats it like [`ModelError::AboveRange`].
    #[error("stance model singular after the bottom of stance (ydot = {ydot} m/s, L = {l} m)")]
    SingularOnDescent { ydot: f64, l: f64 },
}

impl From<StepError> for ModelError {
    fn from(e: StepError) -> Self {
        match e {
            StepError::Underflow { t, .. } => ModelError::Underflow { s: t },
            StepError::NonFinite { .. } => ModelError::NonFinite,
        }
    }
}

/// Integration tolerances (relative and absolute, on the leg length and leg angle).
///
/// `rtol` is a per-component bound: the 2-state (2-D) integration passes
/// `rtol / sqrt(2)` to `Dopri5`, whose error norm is the RMS over components, so that
/// each component is held to `rtol` and the 2-D model with `thetadot = 0` takes exactly
/// the steps of the 1-state 1-D model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
    /// Upper limit on accepted + rejected steps of one integration.
    pub max_steps: u32,
}

impl Tolerance {
    /// The paper's "0.01 % relative error tolerance".
    pub const PAPER: Tolerance = Tolerance {
        rtol: 1e-4,
        atol: 1e-8,
        max_steps: 2_000,
    };
    /// For the exact touch-down variants and for tests.
    pub const TIGHT: Tolerance = Tolerance {
        rtol: 1e-10,
        atol: 1e-13,
        max_steps: 20_000,
    };
}

/// The plant constants the models use (from [`PlantParams`]) and the setting range.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelParams {
    /// Gravity magnitude, m/s^2 (positive; acts along -y).
    pub g: f64,
    pub m_s: f64,
    pub m_u: f64,
    pub d_hip: f64,
    pub l_max: f64,
    /// K_s = A_p P_0 L_max (Eq. 1), N m. The models assume the isothermal spring
    /// `F = K_s / L` whatever the plant's `n_poly` (that mismatch is deliberate).
    pub k_s: f64,
    pub mu_k: f64,
    /// Settings are clamped to `[l_set_min, l_set_max]`.
    pub l_set_min: f64,
    pub l_set_max: f64,
}

impl ModelParams {
    pub fn from_plant(p: &PlantParams) -> Self {
        Self {
            g: p.g,
            m_s: p.m_s,
            m_u: p.m_u,
            d_hip: p.d_hip,
            l_max: p.l_max,
            k_s: p.k_s(),
            mu_k: p.mu_k,
            l_set_min: L_SET_MIN,
            l_set_max: p.l_max,
        }
    }

    /// The setting a policy returns when the model gives none: `l_set_max` (`L_max`:
    /// the softest spring, the least energy injected), or [`L_MAX_DEFAULT`] if that is
    /// not finite.
    pub fn fallback(&self) -> f64 {
        if self.l_set_max.is_finite() {
            self.l_set_max
        } else {
            L_MAX_DEFAULT
        }
    }

    /// `l` clamped to `[l_set_min, l_set_max]`; the fallback if `l` is not finite.
    pub fn clamp_setting(&self, l: f64) -> f64 {
        if !l.is_finite() || !self.l_set_min.is_finite() || !self.l_set_max.is_finite() {
            return self.fallback();
        }
        l.max(self.l_set_min).min(self.l_set_max)
    }

    /// The setting a policy returns for a model result: the result clamped, L_max when
    /// the model needs a leg longer than the range, the fallback on any other error.
    pub fn setting_from(&self, result: Result<f64, ModelError>) -> f64 {
        match result {
            Ok(l) => self.clamp_setting(l),
            Err(ModelError::AboveRange { .. }) => self.clamp_setting(f64::MAX),
            Err(_) => self.fallback(),
        }
    }

    /// Lift-off height of the 1-D model, Eq. 5: `y_lo = L_max + d_hip`.
    pub fn y_lo_1d(&self) -> f64 {
        self.l_max + self.d_hip
    }

    /// Lift-off height of the 2-D model: `y_lo = (L_max + d_hip) sin theta_lo`.
    pub fn y_lo_2d(&self, theta_lo_paper: f64) -> f64 {
        (self.l_max + self.d_hip) * theta_lo_paper.sin()
    }

    /// `ydot_lo-^{k+1} = (m_s + m_u) / m_s * sqrt(2 g (y_target - y_lo))`, the speed
    /// just before the lift-off impact that reaches the apex `y_target`. A target below
    /// the lift-off height (negative radicand) is clamped to zero speed.
    pub fn lift_off_speed_minus(&self, y_target: f64, y_lo: f64) -> f64 {
        let plus = (2.0 * self.g * (y_target - y_lo)).max(0.0).sqrt();
        (self.m_s + self.m_u) / self.m_s * plus
    }

    /// `y_max^k = y_lo + (ydot_lo+^k)^2 / (2 g)` with
    /// `ydot_lo+^k = m_s / (m_s + m_u) * ydot_lo-^k`: the apex implied by the previous
    /// lift-off (the paper's way, not the measured apex).
    pub fn apex_from_lift_off(&self, ydot_lo_minus: f64, y_lo: f64) -> f64 {
        let plus = self.m_s / (self.m_s + self.m_u) * ydot_lo_minus;
        y_lo + plus * plus / (2.0 * self.g)
    }

    /// `ydot_td^{k+1} = -sqrt(2 g (y_max^k - y_td^{k+1}))`; an apex below the touch-down
    /// height (negative radicand) is clamped to zero speed.
    pub fn touch_down_speed(&self, y_max: f64, y_td: f64) -> f64 {
        -(2.0 * self.g * (y_max - y_td)).max(0.0).sqrt()
    }
}

/// The paper's vertical stance acceleration (the common denominator of Eqs. 2-4) in
/// terms of `s = -ydot`: `K_s sin(theta) / (m_s L) - mu_k ydot / m_s - g`.
#[inline(always)]
fn stance_accel(ks_over_ms: f64, mu_over_ms: f64, g: f64, sin_t: f64, l: f64, s: f64) -> f64 {
    ks_over_ms * sin_t / l + mu_over_ms * s - g
}

/// How far past `l_set_max` the leg may grow on the way back to touch-down before the
/// integration stops with [`ModelError::AboveRange`], m.
pub const L_STOP_MARGIN: f64 = 1e-6;

/// Integrates Eq. 4 from lift-off (`ydot = ydot_lo_minus`, `L = L_max`) back to
/// `ydot = ydot_td` and returns `L(ydot_td)`: the leg length at touch-down, the setting.
///
/// Requires `ydot_td <= ydot_lo_minus` (true whenever both come from the square roots
/// of [`ModelParams`]). Past the bottom of stance (`ydot < 0`) `L` grows monotonically
/// towards touch-down, so once it exceeds `l_set_max + L_STOP_MARGIN` the setting is
/// known to be above the range and the function returns [`ModelError::AboveRange`].
pub fn stance_setting_1d(
    p: &ModelParams,
    ydot_lo_minus: f64,
    ydot_td: f64,
    tol: Tolerance,
) -> Result<f64, ModelError> {
    let a = p.k_s / p.m_s;
    let b = p.mu_k / p.m_s;
    let g = p.g;
    // dL/ds = -dL/dydot = s / yddot, s = -ydot.
    let f = move |s: f64, y: &Vector1<f64>| {
        let l = y[0];
        let acc = stance_accel(a, b, g, 1.0, l, s);
        if !(acc > 0.0 && l > 0.0) {
            return Vector1::new(f64::NAN);
        }
        Vector1::new(s / acc)
    };
    let l_stop = p.l_set_max + L_STOP_MARGIN;
    let y = integrate(
        &f,
        -ydot_lo_minus,
        -ydot_td,
        Vector1::new(p.l_max),
        tol.rtol,
        tol.atol,
        tol,
        |s, y| stance_check(s, y[0], stance_accel(a, b, g, 1.0, y[0], s), l_stop),
    )?;
    Ok(y[0])
}

/// Integrates Eqs. 2-3 from lift-off (`ydot = ydot_lo_minus`, `L = L_max`,
/// `theta = theta_lo_paper`) back to `ydot = ydot_td`; returns `(L, theta_paper)` there.
/// `thetadot_lo` is the lift-off angular rate of the paper's angle (see
/// [`paper_thetadot_lo`]). Angles are in the paper's convention
/// ([`crate::angles::paper_angle_from_spec`]).
///
/// With `theta_lo_paper = pi/2` and `thetadot_lo = 0` this is Eq. 4 step for step.
/// Stops with [`ModelError::AboveRange`] as [`stance_setting_1d`] does.
pub fn stance_setting_2d(
    p: &ModelParams,
    ydot_lo_minus: f64,
    ydot_td: f64,
    theta_lo_paper: f64,
    thetadot_lo: f64,
    tol: Tolerance,
) -> Result<(f64, f64), ModelError> {
    let a = p.k_s / p.m_s;
    let b = p.mu_k / p.m_s;
    let g = p.g;
    let w = thetadot_lo * p.l_max * p.l_max; // L^2 thetadot, conserved in the model
    let f = move |s: f64, y: &Vector2<f64>| {
        let (l, th) = (y[0], y[1]);
        let sin_t = th.sin();
        let acc = stance_accel(a, b, g, sin_t, l, s);
        if !(acc > 0.0 && l > 0.0 && sin_t > 0.0) {
            return Vector2::new(f64::NAN, f64::NAN);
        }
        // Eq. 2: dL/dydot = ydot / (acc sin theta); Eq. 3: dtheta/dydot =
        // thetadot_lo L_max^2 / (acc L^2). d/ds = -d/dydot.
        Vector2::new(s / (acc * sin_t), -w / (acc * l * l))
    };
    let k = std::f64::consts::FRAC_1_SQRT_2;
    let l_stop = p.l_set_max + L_STOP_MARGIN;
    let y = integrate(
        &f,
        -ydot_lo_minus,
        -ydot_td,
        Vector2::new(p.l_max, theta_lo_paper),
        tol.rtol * k,
        tol.atol * k,
        tol,
        |s, y| {
            let sin_t = y[1].sin();
            let acc = stance_accel(a, b, g, sin_t, y[0], s) * sin_t;
            stance_check(s, y[0], acc, l_stop)
        },
    )?;
    Ok((y[0], y[1]))
}

/// Which lift-off angular rate the 2-D models use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ThetadotRule {
    /// The formula as printed in the paper ([`paper_thetadot_lo`]) with theta from the ground
    /// behind the foot (`paper_2d_theta_behind`; docs/baselines.md, Angle convention).
    #[default]
    Paper,
    /// Exact kinematics of a hip moving at `(xdot_lo-, ydot_lo-)` about the pinned foot
    /// ([`exact_thetadot`] at `L_max`): the printed formula read with theta from the ground
    /// ahead of the foot (`paper_2d_theta_ahead`; docs/baselines.md, Angle convention).
    Kinematic,
}

impl ThetadotRule {
    /// Lift-off rate of the paper's angle under this rule.
    pub fn thetadot_lo(self, p: &ModelParams, xdot: f64, ydot: f64, theta_lo_paper: f64) -> f64 {
        match self {
            ThetadotRule::Paper => paper_thetadot_lo(p, xdot, ydot, theta_lo_paper),
            ThetadotRule::Kinematic => exact_thetadot(xdot, ydot, theta_lo_paper, p.l_max),
        }
    }
}

/// The paper's lift-off angular rate (the formula below Eq. 3), in the paper's angle
/// convention: `(xdot sin(pi - theta_lo) + ydot cos(pi - theta_lo)) / L_max`.
///
/// Kept as the paper writes it. With theta from the ground behind the foot it is not exact
/// kinematics; with theta from the ground ahead it is: see the module docs of
/// [`crate::angles`] and [`exact_thetadot`].
pub fn paper_thetadot_lo(p: &ModelParams, xdot: f64, ydot: f64, theta_lo_paper: f64) -> f64 {
    let c = std::f64::consts::PI - theta_lo_paper;
    (xdot * c.sin() + ydot * c.cos()) / p.l_max
}

/// Exact rate of the paper's leg angle for a hip moving at `(xdot, ydot)` relative to a
/// pinned foot, leg length `l`: `(xdot sin theta_paper + ydot cos theta_paper) / l`
/// (from hip = foot + l (-cos theta_paper, sin theta_paper)). Not used by the policies;
/// for tests and comparison.
pub fn exact_thetadot(xdot: f64, ydot: f64, theta_paper: f64, l: f64) -> f64 {
    (xdot * theta_paper.sin() + ydot * theta_paper.cos()) / l
}

/// Vertical acceleration (`yddot sin theta` in the 2-D model), m/s^2, below which an
/// accepted step counts as the model stalling: the integrand `1 / yddot` is blowing up.
/// Normal stance values are 10-30 m/s^2 (at `L_max` the spring alone gives
/// `A_p P_0 / m_s - g = 13.6`); 1 m/s^2 needs a leg near 0.6 m or leaning below about
/// 25 degrees from the ground, states the models have already left behind. With a
/// smaller floor the integration creeps towards the singularity with ever smaller steps
/// (tens of microseconds) for the same outcome. The integration then ends with
/// [`ModelError::SingularOnDescent`] (after the bottom of stance) or
/// [`ModelError::Singular`] (before it) instead of creeping up to the singularity with
/// ever smaller steps.
pub const STALL_ACCEL: f64 = 1.0;

/// Stops the stance integration when the model stalls, or once the setting is known to
/// be above the range.
#[inline]
fn stance_check(s: f64, l: f64, accel: f64, l_stop: f64) -> Option<ModelError> {
    if accel.is_nan() || accel <= STALL_ACCEL {
        Some(if s > 0.0 {
            ModelError::SingularOnDescent { ydot: -s, l }
        } else {
            ModelError::Singular
        })
    } else if s > 0.0 && l > l_stop {
        Some(ModelError::AboveRange { l })
    } else {
        None
    }
}

/// Integrates `dy/ds = f(s, y)` from `s0` to `s1 >= s0` with
/// [`hopper_env::integrator::span::integrate`]. `rtol`/`atol` go to `Dopri5`; the initial step
/// is chosen from the first component with the caller's unscaled `tol` (Hairer's
/// heuristic), so that the 1-state and 2-state models start alike. `check(s, y)`
/// returning an error ends the integration with it. Only for the stance models
/// (`s = -ydot`): a step failure at `s > 0` is reported as
/// [`ModelError::SingularOnDescent`].
#[allow(clippy::too_many_arguments)]
fn integrate<const N: usize, F, S>(
    f: &F,
    s0: f64,
    s1: f64,
    y0: SVector<f64, N>,
    rtol: f64,
    atol: f64,
    tol: Tolerance,
    check: S,
) -> Result<SVector<f64, N>, ModelError>
where
    F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    S: Fn(f64, &SVector<f64, N>) -> Option<ModelError>,
{
    let opts = SpanOptions {
        rtol,
        atol,
        first_step_rtol: tol.rtol,
        first_step_atol: tol.atol,
        max_steps: tol.max_steps,
    };
    // Counted for results/paper/convergence.md (crate::stats); counting leaves every
    // value the integration computes unchanged.
    let (steps, evals) = (Cell::new(0u32), Cell::new(0u32));
    let counted_f = |s: f64, y: &SVector<f64, N>| {
        evals.set(evals.get() + 1);
        f(s, y)
    };
    let counted_check = |s: f64, y: &SVector<f64, N>| {
        steps.set(steps.get() + 1);
        check(s, y)
    };
    let out = span::integrate(&counted_f, (s0, s1), y0, &opts, counted_check);
    stats::record_integration(steps.get(), evals.get());
    out.map_err(|e| match e {
        SpanError::BadSpan => ModelError::NonFinite,
        SpanError::NonFiniteStart => ModelError::Singular,
        SpanError::Step { error, s, y } => on_descent(s, &y).unwrap_or(error.into()),
        SpanError::StepLimit { s, y } => on_descent(s, &y).unwrap_or(ModelError::StepLimit),
        SpanError::Stopped(e) => e,
    })
}

/// A failure after the bottom of stance (`s = -ydot > 0`) is
/// [`ModelError::SingularOnDescent`].
fn on_descent<const N: usize>(s: f64, y: &SVector<f64, N>) -> Option<ModelError> {
    (s > 0.0).then(|| ModelError::SingularOnDescent { ydot: -s, l: y[0] })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frictionless() -> ModelParams {
        let mut p = ModelParams::from_plant(&PlantParams::default());
        p.mu_k = 0.0;
        p
    }

    /// Frictionless energy balance over stance (checked to ~1e-6 relative):
    /// 1/2 m_s (ydot_lo^2 - ydot_td^2) = K_s ln(L_max / L_td) - m_s g (L_max - L_td).
    fn energy_residual(p: &ModelParams, v_lo: f64, v_td: f64, l_td: f64) -> f64 {
        let lhs = 0.5 * p.m_s * (v_lo * v_lo - v_td * v_td);
        let rhs = p.k_s * (p.l_max / l_td).ln() - p.m_s * p.g * (p.l_max - l_td);
        (lhs - rhs) / lhs.abs()
    }

    /// Root of the closed form in L (bisection on the compressed branch).
    fn closed_form_l_td(p: &ModelParams, v_lo: f64, v_td: f64) -> f64 {
        let e = 0.5 * p.m_s * (v_lo * v_lo - v_td * v_td);
        let r = |l: f64| p.k_s * (p.l_max / l).ln() - p.m_s * p.g * (p.l_max - l) - e;
        let (mut lo, mut hi) = (0.05, p.l_max); // r(lo) > 0 > r(hi) when e > 0
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if r(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn one_d_matches_frictionless_closed_form() {
        let p = frictionless();
        for &(v_lo, v_td) in &[(2.5, -2.0), (1.9, -1.8), (3.2, -1.0), (1.0, -0.3)] {
            let l = stance_setting_1d(&p, v_lo, v_td, Tolerance::TIGHT).unwrap();
            let res = energy_residual(&p, v_lo, v_td, l);
            eprintln!("closed form: energy residual {res:.1e}");
            assert!(res.abs() < 1e-6, "energy residual {res} at {v_lo}, {v_td}");
            let l_cf = closed_form_l_td(&p, v_lo, v_td);
            assert!(
                ((l - l_cf) / l_cf).abs() < 1e-8,
                "tight: L = {l}, closed form {l_cf}"
            );
            // The paper's 0.01 % tolerance gives the setting to about that accuracy.
            let l_paper = stance_setting_1d(&p, v_lo, v_td, Tolerance::PAPER).unwrap();
            assert!(
                ((l_paper - l_cf) / l_cf).abs() < 1e-4,
                "paper tol: L = {l_paper}, closed form {l_cf}"
            );
        }
    }

    #[test]
    fn symmetric_frictionless_stance_returns_to_l_max() {
        let p = frictionless();
        let l = stance_setting_1d(&p, 2.0, -2.0, Tolerance::TIGHT).unwrap();
        assert!((l - p.l_max).abs() < 1e-10, "{l}");
    }

    #[test]
    fn two_d_with_fixed_angle_matches_its_closed_form() {
        // thetadot = 0 keeps theta fixed; frictionless Eq. 2 integrates to
        // 1/2 (v_lo^2 - v_td^2) = K_s sin^2 / m_s ln(L_max / L) - g sin (L_max - L).
        let p = frictionless();
        let th: f64 = 1.2;
        let sn = th.sin();
        let (v_lo, v_td) = (2.4, -2.1);
        let (l, th_end) = stance_setting_2d(&p, v_lo, v_td, th, 0.0, Tolerance::TIGHT).unwrap();
        assert_eq!(th_end, th);
        let lhs = 0.5 * (v_lo * v_lo - v_td * v_td);
        let rhs = p.k_s * sn * sn / p.m_s * (p.l_max / l).ln() - p.g * sn * (p.l_max - l);
        assert!(((lhs - rhs) / lhs).abs() < 1e-6, "{lhs} vs {rhs}");
    }

    #[test]
    fn friction_needs_a_shorter_leg() {
        let p = ModelParams::from_plant(&PlantParams::default());
        let l_f = stance_setting_1d(&p, 2.0, -2.0, Tolerance::TIGHT).unwrap();
        assert!(l_f < p.l_max - 1e-3, "{l_f}");
    }

    #[test]
    fn singular_inputs_are_errors_not_panics() {
        let p = ModelParams::from_plant(&PlantParams::default());
        // yddot < 0 at lift-off (friction beats the spring at 1e4 m/s).
        assert!(stance_setting_1d(&p, 1e4, -1.0, Tolerance::PAPER).is_err());
        assert_eq!(
            stance_setting_1d(&p, f64::NAN, -1.0, Tolerance::PAPER),
            Err(ModelError::NonFinite)
        );
        assert!(stance_setting_2d(&p, 2.0, -2.0, 0.0, 0.0, Tolerance::PAPER).is_err());
        // Zero span: nothing to integrate.
        assert_eq!(
            stance_setting_1d(&p, 0.0, 0.0, Tolerance::PAPER),
            Ok(p.l_max)
        );
    }

    #[test]
    fn paper_tolerance_takes_few_steps() {
        // "converges in six or seven steps": count the RHS calls of one integration.
        use std::cell::Cell;
        let p = ModelParams::from_plant(&PlantParams::default());
        let calls = Cell::new(0u32);
        let a = p.k_s / p.m_s;
        let b = p.mu_k / p.m_s;
        let f = |s: f64, y: &Vector1<f64>| {
            calls.set(calls.get() + 1);
            Vector1::new(s / stance_accel(a, b, p.g, 1.0, y[0], s))
        };
        let tol = Tolerance::PAPER;
        integrate(
            &f,
            -2.0,
            1.8,
            Vector1::new(p.l_max),
            tol.rtol,
            tol.atol,
            tol,
            |_, _| None,
        )
        .unwrap();
        // 1 (f0) + 1 (hinit) + 6 per step.
        let steps = (calls.get() - 2) / 6;
        eprintln!("paper tolerance: {steps} steps");
        assert!(steps <= 12, "{steps} steps");
    }
}
