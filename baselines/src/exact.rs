//! Improved variants of the paper's models: measured apex and an exact touch-down
//! height (a fixed point in the setting instead of the previous hop's leg length).

use hopper_env::roots::illinois;
use hopper_env::{Observation, PlantParams};

use crate::angles::paper_angle_from_spec;
use crate::model::{
    stance_setting_1d, stance_setting_2d, ModelError, ModelParams, ThetadotRule, Tolerance,
};
use crate::paper::require_finite;
use crate::policy::Policy;

/// The fixed point is accepted when the setting used for the touch-down height and the
/// one the integration returns differ by at most this, m.
pub const FIXED_POINT_TOL: f64 = 1e-10;
/// Most model evaluations of one fixed-point solve (after the two bracket ends).
pub const FIXED_POINT_MAX_ITER: u32 = 50;
/// The fixed-point bracket is closed when narrower than this, m.
pub const FIXED_POINT_BRACKET_TOL: f64 = 1e-14;

/// Solves `L = phi(L)` for the map clamped to `[lo, hi]`: returns `lo` if
/// `phi(lo) <= lo`, `hi` if `phi(hi) >= hi`, else the root of `phi(L) - L` in between by
/// the Illinois variant of regula falsi (bracketing, superlinear; bisection where a
/// value is infinite). `phi` is decreasing in `L` for these models (a longer setting
/// touches down higher and slower, which needs a shorter leg), so the root is unique.
/// `Err(AboveRange)` and `Err(SingularOnDescent)` from `phi` count as `phi = +inf`
/// (above the range); other errors are passed on. After [`FIXED_POINT_MAX_ITER`] evaluations the best iterate is
/// returned.
pub fn solve_fixed_point<F>(phi: F, lo: f64, hi: f64) -> Result<f64, ModelError>
where
    F: Fn(f64) -> Result<f64, ModelError>,
{
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return Err(ModelError::NonFinite);
    }
    let resid = |l: f64| {
        crate::stats::record_map_eval();
        match phi(l) {
            Ok(v) => Ok(v - l),
            Err(ModelError::AboveRange { .. } | ModelError::SingularOnDescent { .. }) => {
                Ok(f64::INFINITY)
            }
            Err(e) => Err(e),
        }
    };
    let fa = resid(lo)?;
    if fa <= 0.0 {
        return Ok(lo);
    }
    let fb = resid(hi)?;
    if fb >= 0.0 {
        return Ok(hi);
    }
    let root = illinois(
        resid,
        (lo, hi),
        (fa, fb),
        FIXED_POINT_BRACKET_TOL,
        FIXED_POINT_TOL,
        FIXED_POINT_MAX_ITER,
    )?;
    Ok(root.best)
}

/// The 1-D model with an exact touch-down, name `"exact_td_1d"`.
///
/// Differences from [`crate::Paper1d`] (everything else is Eq. 4-5 as there):
/// * `y_max^k` is the measured apex `obs.y_max`, not recomputed from the previous
///   lift-off speed;
/// * the touch-down height is `y_td = L_set + d_hip` with `L_set` the setting being
///   chosen (it is the touch-down leg length), not the previous hop's `L_td^k + d_hip`:
///   `L_set` is the fixed point of `L -> phi(L)` ([`ExactTd1d::map`]), solved to
///   [`FIXED_POINT_TOL`] by [`solve_fixed_point`] within `[L_SET_MIN, L_max]`;
/// * the integration runs at relative tolerance 1e-10 ([`Tolerance::TIGHT`]).
///
/// As a reading of the paper ([`crate::readings`]): the 1-D fixed point with the
/// measured apex (at the tight tolerance; docs/baselines.md, Readings).
///
/// Fallbacks as [`crate::Paper1d`] (`L_max` on a non-finite input or a failed model).
#[derive(Clone, Debug)]
pub struct ExactTd1d {
    pub model: ModelParams,
    pub tol: Tolerance,
}

impl ExactTd1d {
    pub const NAME: &'static str = "exact_td_1d";

    pub fn new(plant: &PlantParams) -> Self {
        Self::with_model(ModelParams::from_plant(plant), Tolerance::TIGHT)
    }

    pub fn with_model(model: ModelParams, tol: Tolerance) -> Self {
        Self { model, tol }
    }

    /// `phi(L)`: the setting the model returns when the touch-down height is computed
    /// from the setting `l_set`.
    pub fn map(&self, obs: &Observation, l_set: f64) -> Result<f64, ModelError> {
        require_finite(&[obs.y_d_next, obs.y_max, l_set])?;
        let p = &self.model;
        let y_lo = p.y_lo_1d();
        let ydot_lo = p.lift_off_speed_minus(obs.y_d_next, y_lo);
        let ydot_td = p.touch_down_speed(obs.y_max, l_set + p.d_hip);
        stance_setting_1d(p, ydot_lo, ydot_td, self.tol)
    }

    /// The fixed-point setting in `[l_set_min, l_set_max]`.
    pub fn solve(&self, obs: &Observation) -> Result<f64, ModelError> {
        solve_fixed_point(
            |l| self.map(obs, l),
            self.model.l_set_min,
            self.model.l_set_max,
        )
    }
}

impl Policy for ExactTd1d {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn act(&mut self, obs: &Observation) -> f64 {
        self.model.setting_from(self.solve(obs))
    }
}

/// The 2-D model with an exact touch-down, name `"exact_td_2d"`.
///
/// Differences from [`crate::Paper2d`] (lift-off symmetry assumptions, the paper's
/// `thetadot_lo` formula and Eqs. 2-3 are kept):
/// * `y_max^k` is the measured apex `obs.y_max`;
/// * `y_td = (L_set + d_hip) sin theta_td^k` with `L_set` the setting being chosen, the
///   fixed point of [`ExactTd2d::map`] (the touch-down angle is still the previous
///   hop's);
/// * relative tolerance 1e-10 per component.
///
/// As a reading of the paper ([`crate::readings`]): the 2-D fixed point with the
/// measured apex and the printed rate (at the tight tolerance).
#[derive(Clone, Debug)]
pub struct ExactTd2d {
    pub model: ModelParams,
    pub tol: Tolerance,
    /// Lift-off angular rate: the paper's printed formula by default.
    pub thetadot: ThetadotRule,
}

impl ExactTd2d {
    pub const NAME: &'static str = "exact_td_2d";

    pub fn new(plant: &PlantParams) -> Self {
        Self::with_model(ModelParams::from_plant(plant), Tolerance::TIGHT)
    }

    pub fn with_model(model: ModelParams, tol: Tolerance) -> Self {
        Self {
            model,
            tol,
            thetadot: ThetadotRule::Paper,
        }
    }

    /// `phi(L)` for the 2-D model.
    pub fn map(&self, obs: &Observation, l_set: f64) -> Result<f64, ModelError> {
        require_finite(&[
            obs.y_d_next,
            obs.y_max,
            obs.xdot_lo_minus,
            obs.theta_lo,
            obs.theta_td,
            l_set,
        ])?;
        let p = &self.model;
        let theta_lo = paper_angle_from_spec(obs.theta_lo);
        let sin_td = paper_angle_from_spec(obs.theta_td).sin();
        if !(theta_lo.sin() > 0.0 && sin_td > 0.0) {
            return Err(ModelError::Geometry);
        }
        let y_lo = p.y_lo_2d(theta_lo);
        let ydot_lo = p.lift_off_speed_minus(obs.y_d_next, y_lo);
        let ydot_td = p.touch_down_speed(obs.y_max, (l_set + p.d_hip) * sin_td);
        let thetadot = self
            .thetadot
            .thetadot_lo(p, obs.xdot_lo_minus, ydot_lo, theta_lo);
        stance_setting_2d(p, ydot_lo, ydot_td, theta_lo, thetadot, self.tol).map(|(l, _)| l)
    }

    /// The fixed-point setting in `[l_set_min, l_set_max]`.
    pub fn solve(&self, obs: &Observation) -> Result<f64, ModelError> {
        solve_fixed_point(
            |l| self.map(obs, l),
            self.model.l_set_min,
            self.model.l_set_max,
        )
    }
}

impl Policy for ExactTd2d {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn act(&mut self, obs: &Observation) -> f64 {
        self.model.setting_from(self.solve(obs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_point_solver_handles_bracket_ends_and_interior() {
        let phi = |l: f64| Ok(0.5 - l); // root at 0.25
        let r = solve_fixed_point(phi, 0.15, 0.285).unwrap();
        assert!((r - 0.25).abs() < 1e-10);
        assert_eq!(solve_fixed_point(|_| Ok(0.1), 0.15, 0.285), Ok(0.15));
        assert_eq!(solve_fixed_point(|_| Ok(0.4), 0.15, 0.285), Ok(0.285));
        // A strongly curved map still converges within the iteration limit.
        let r = solve_fixed_point(|l| Ok(0.15 + 1e-3 / (l - 0.149)), 0.15, 0.285).unwrap();
        assert!(((0.15 + 1e-3 / (r - 0.149)) - r).abs() < 1e-10, "{r}");
        assert!(solve_fixed_point(|_| Err(ModelError::Singular), 0.15, 0.285).is_err());
        // Above-range values below some length: bisection, then regula falsi.
        let phi = |l: f64| {
            if l < 0.2 {
                Err(ModelError::AboveRange { l: 0.3 })
            } else {
                Ok(0.5 - l)
            }
        };
        let r = solve_fixed_point(phi, 0.15, 0.285).unwrap();
        assert!((r - 0.25).abs() < 1e-10, "{r}");
        assert_eq!(
            solve_fixed_point(|_| Err(ModelError::AboveRange { l: 0.3 }), 0.15, 0.285),
            Ok(0.285)
        );
        assert!(solve_fixed_point(|_| Ok(0.2), f64::NAN, 0.285).is_err());
    }
}
