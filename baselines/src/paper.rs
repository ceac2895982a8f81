//! The paper's two height controllers, literal including their approximations (the 2-D
//! one in one of the two literal angle readings; docs/baselines.md, Angle convention).

use hopper_env::{Observation, PlantParams};

use crate::angles::paper_angle_from_spec;
use crate::model::{
    stance_setting_1d, stance_setting_2d, ModelError, ModelParams, ThetadotRule, Tolerance,
};
use crate::policy::Policy;

/// `Err(NonFinite)` unless every value is finite (`f64::max` would swallow a NaN under
/// a square root, so inputs are checked up front).
pub(crate) fn require_finite(vals: &[f64]) -> Result<(), ModelError> {
    if vals.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ModelError::NonFinite)
    }
}

/// The paper's reduced 1-D model (Section III-B, Eqs. 4-5), name `"paper_1d"`.
///
/// At each apex, for the coming hop k+1:
/// * lift-off: `y_lo = L_max + d_hip` (Eq. 5),
///   `ydot_lo+ = sqrt(2 g (y_d^{k+1} - y_lo))`, `ydot_lo- = (m_s + m_u) / m_s ydot_lo+`;
/// * the current flight's apex is *not* the measured one: as in the paper it is
///   recomputed from the previous lift-off, `y_max^k = y_lo + (ydot_lo+^k)^2 / (2 g)`
///   with `ydot_lo+^k = m_s / (m_s + m_u) ydot_lo-^k` (`obs.ydot_lo_minus`);
/// * touch-down: `y_td^{k+1} ~ L_td^k + d_hip` (the previous hop's touch-down leg
///   length `obs.l_td`, not the setting being chosen),
///   `ydot_td = -sqrt(2 g (y_max^k - y_td))`;
/// * Eq. 4, `dL/dydot = ydot / (K_s / (m_s L) - mu_k ydot / m_s - g)`, integrated by
///   Dormand-Prince at 0.01 % relative tolerance from `(ydot_lo-, L_max)` back to
///   `ydot_td`; `L(ydot_td)` is the setting.
///
/// Fallbacks (never NaN, never a panic): a negative radicand (target below the lift-off
/// height, or apex below the touch-down height) is clamped to zero speed; the result is
/// clamped to `[0.15, L_max]` (a setting found to exceed the range,
/// [`ModelError::AboveRange`], gives `L_max`); a non-finite input or a failed
/// integration gives the fallback `L_max` ([`ModelParams::fallback`]).
#[derive(Clone, Debug)]
pub struct Paper1d {
    pub model: ModelParams,
    pub tol: Tolerance,
}

impl Paper1d {
    pub const NAME: &'static str = "paper_1d";

    pub fn new(plant: &PlantParams) -> Self {
        Self::with_model(ModelParams::from_plant(plant), Tolerance::PAPER)
    }

    pub fn with_model(model: ModelParams, tol: Tolerance) -> Self {
        Self { model, tol }
    }

    /// The model's setting, unclamped, or why there is none
    /// ([`ModelError::AboveRange`] if it would exceed `l_set_max`).
    pub fn solve(&self, obs: &Observation) -> Result<f64, ModelError> {
        require_finite(&[obs.y_d_next, obs.ydot_lo_minus, obs.l_td])?;
        let p = &self.model;
        let y_lo = p.y_lo_1d();
        let ydot_lo = p.lift_off_speed_minus(obs.y_d_next, y_lo);
        let y_max_k = p.apex_from_lift_off(obs.ydot_lo_minus, y_lo);
        let y_td = obs.l_td + p.d_hip;
        let ydot_td = p.touch_down_speed(y_max_k, y_td);
        stance_setting_1d(p, ydot_lo, ydot_td, self.tol)
    }
}

impl Policy for Paper1d {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn act(&mut self, obs: &Observation) -> f64 {
        self.model.setting_from(self.solve(obs))
    }
}

/// The paper's 2-D model (Section III-A, Eqs. 2-3), name `"paper_2d_theta_behind"`.
///
/// As [`Paper1d`] but with the leg angle, in the paper's angle convention
/// (`theta_paper = pi - theta_spec`, see [`crate::angles`]):
/// * symmetry assumptions of the paper: `theta_lo^{k+1} = theta_lo^k` (`obs.theta_lo`)
///   and `xdot_lo-^{k+1} = xdot_lo-^k` (`obs.xdot_lo_minus`);
/// * `y_lo = (L_max + d_hip) sin theta_lo` for both hop k and k+1, and
///   `y_td^{k+1} ~ (L_td^k + d_hip) sin theta_td^k`;
/// * `thetadot_lo = (xdot_lo- sin(pi - theta_lo) + ydot_lo-^{k+1} cos(pi - theta_lo)) /
///   L_max` exactly as printed, theta from the ground behind the foot (then not exact
///   kinematics; the other literal reading is `paper_2d_theta_ahead`, see [`crate::angles`]);
/// * Eqs. 2-3 for `(L, theta)` integrated over `ydot` from `(L_max, theta_lo)` at
///   `ydot_lo-` back to `ydot_td`, Dormand-Prince at 0.01 % relative tolerance per
///   component; `L(ydot_td)` is the setting.
///
/// With `theta_lo = theta_td = pi/2` and `xdot_lo- = 0` this is [`Paper1d`] exactly.
/// Fallbacks as [`Paper1d`]; a leg angle with `sin theta <= 0` also gives `L_max`.
#[derive(Clone, Debug)]
pub struct Paper2d {
    pub model: ModelParams,
    pub tol: Tolerance,
    /// Lift-off angular rate: the paper's printed formula by default.
    pub thetadot: ThetadotRule,
}

impl Paper2d {
    pub const NAME: &'static str = "paper_2d_theta_behind";

    pub fn new(plant: &PlantParams) -> Self {
        Self::with_model(ModelParams::from_plant(plant), Tolerance::PAPER)
    }

    pub fn with_model(model: ModelParams, tol: Tolerance) -> Self {
        Self {
            model,
            tol,
            thetadot: ThetadotRule::Paper,
        }
    }

    /// The model's touch-down leg length (the setting, unclamped) and touch-down angle
    /// (paper convention), or why there is none.
    pub fn solve(&self, obs: &Observation) -> Result<(f64, f64), ModelError> {
        require_finite(&[
            obs.y_d_next,
            obs.ydot_lo_minus,
            obs.xdot_lo_minus,
            obs.l_td,
            obs.theta_lo,
            obs.theta_td,
        ])?;
        let p = &self.model;
        let theta_lo = paper_angle_from_spec(obs.theta_lo);
        let theta_td_prev = paper_angle_from_spec(obs.theta_td);
        let sin_td = theta_td_prev.sin();
        if !(theta_lo.sin() > 0.0 && sin_td > 0.0) {
            return Err(ModelError::Geometry);
        }
        let y_lo = p.y_lo_2d(theta_lo);
        let ydot_lo = p.lift_off_speed_minus(obs.y_d_next, y_lo);
        let y_max_k = p.apex_from_lift_off(obs.ydot_lo_minus, y_lo);
        let y_td = (obs.l_td + p.d_hip) * sin_td;
        let ydot_td = p.touch_down_speed(y_max_k, y_td);
        let thetadot = self
            .thetadot
            .thetadot_lo(p, obs.xdot_lo_minus, ydot_lo, theta_lo);
        stance_setting_2d(p, ydot_lo, ydot_td, theta_lo, thetadot, self.tol)
    }
}

impl Policy for Paper2d {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn act(&mut self, obs: &Observation) -> f64 {
        self.model.setting_from(self.solve(obs).map(|(l, _)| l))
    }
}
