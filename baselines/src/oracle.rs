//! `oracle`: root-finds the setting on a copy of the true simulator (through the
//! environment's preview, i.e. snapshot and restore) so that the next apex hits the
//! target. Not a controller one could build: an upper bound on what any policy can do.

use hopper_env::env::Status;
use hopper_env::plant3d::HopperEnv3d;
use hopper_env::roots::illinois;
use hopper_env::{HopperEnv, Planner};

use crate::policy::BaselineError;
use std::convert::Infallible;

/// Registry name of the oracle (it acts on the environment, not on an observation).
pub const ORACLE_NAME: &str = "oracle";

/// The oracle's search stops when its setting bracket is narrower than this, m.
pub const ORACLE_BRACKET_TOL: f64 = 1e-12;
/// Most previews (whole simulated hops) of one oracle search.
pub const ORACLE_MAX_PREVIEWS: u32 = 100;

/// [`oracle_setting`] on a running episode only: an environment never reset, or whose
/// episode has ended, has no coming hop to search for.
pub fn try_oracle_setting(env: &HopperEnv, tol: f64) -> Result<f64, BaselineError> {
    let state = match env.status() {
        Status::Running => return Ok(oracle_setting(env, tol)),
        Status::NotReset => "was never reset".to_string(),
        Status::Terminated(reason) => format!("has ended ({reason})"),
        Status::Truncated => "has ended (hop limit reached)".to_string(),
    };
    Err(BaselineError::NotRunning { state })
}

/// Setting (m) whose next apex is the target, to `tol` m in height, clipped to the
/// action bounds when the target is out of reach in one hop.
pub fn oracle_setting(env: &HopperEnv, tol: f64) -> f64 {
    match env.planner() {
        Ok(p) => greedy_setting(&p, tol),
        // No coming hop to search for (the checked form says so).
        Err(_) => env.setting_bounds().1,
    }
}

/// [`oracle_setting`] on a preview: the setting whose coming apex is the preview's
/// target (docs/baselines.md, oracle).
pub fn greedy_setting(p: &Planner<'_>, tol: f64) -> f64 {
    match p.target() {
        Some((y_d, _)) => greedy_search(p.setting_bounds(), y_d, |s| p.apex(s), tol),
        None => p.setting_bounds().1,
    }
}

/// [`oracle_setting`] on the 3-D environment: the same search over its noise-free
/// preview of the coming apex (docs/baselines.md, oracle).
pub fn oracle_setting_3d(env: &HopperEnv3d, tol: f64) -> f64 {
    let bounds = env.setting_bounds();
    match env.next_target() {
        Some(t) if matches!(env.status(), Status::Running) => {
            greedy_search(bounds, t.y_d, |s| env.preview_apex(s), tol)
        }
        _ => bounds.1,
    }
}

/// The setting in `(lo, hi)` whose apex (`apex`, None on a failure) is `y_d`, to `tol`
/// m, or the bound nearest to it when it is out of reach in one hop.
fn greedy_search(
    (lo, hi): (f64, f64),
    y_d: f64,
    apex: impl Fn(f64) -> Option<f64>,
    tol: f64,
) -> f64 {
    // A failing probe (bottom-out on a short leg) means too much energy: count it high.
    let f = |s: f64| apex(s).map(|y| y - y_d).unwrap_or(1.0);
    let (a, b) = (lo, hi);
    let (fa, fb) = (f(a), f(b));
    if fb >= 0.0 {
        return hi;
    }
    if fa <= 0.0 {
        return lo;
    }
    // f decreases with the setting (a longer leg is a softer spring).
    match illinois(
        |s| Ok::<f64, Infallible>(f(s)),
        (a, b),
        (fa, fb),
        ORACLE_BRACKET_TOL,
        tol,
        ORACLE_MAX_PREVIEWS,
    ) {
        Ok(root) => root.best,
        Err(never) => match never {},
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hopper_env::env::ActionMode;
    use hopper_env::Scenario;

    #[test]
    fn oracle_reaches_the_target_on_vertical_hops() {
        let mut env =
            HopperEnv::new(Scenario::builtin("vertical").unwrap(), ActionMode::Metres).unwrap();
        env.reset(Some(0));
        // Hops 20.. climb from 0.50 to 0.60 m, reachable within one hop each time.
        let mut hit = 0;
        for k in 0..30 {
            let s = oracle_setting(&env, 1e-7);
            let r = env.step(s).unwrap();
            let reachable = s > 0.15 && s < 0.285;
            if reachable {
                assert!(
                    r.info.error.abs() < 1e-5,
                    "hop {k}: error {} m",
                    r.info.error
                );
                hit += 1;
            }
        }
        assert!(hit > 10, "only {hit} hops had a reachable target");
    }

    #[test]
    fn the_checked_oracle_refuses_an_episode_not_running() {
        let mut env =
            HopperEnv::new(Scenario::builtin("vertical").unwrap(), ActionMode::Metres).unwrap();
        let e = try_oracle_setting(&env, 1e-7).unwrap_err().to_string();
        assert!(e.contains("never reset"), "{e}");
        env.reset(Some(0));
        assert_eq!(
            try_oracle_setting(&env, 1e-7),
            Ok(oracle_setting(&env, 1e-7))
        );
        env.step(0.15).unwrap();
        let e = try_oracle_setting(&env, 1e-7).unwrap_err().to_string();
        assert!(e.contains("has ended (bottom_out)"), "{e}");
    }

    #[test]
    fn oracle_clips_when_the_target_is_out_of_reach() {
        let mut env =
            HopperEnv::new(Scenario::builtin("vertical").unwrap(), ActionMode::Metres).unwrap();
        env.reset(Some(0));
        // Dropped from 0.75 m towards 0.50 m: one hop cannot shed that much energy.
        assert_eq!(oracle_setting(&env, 1e-7), 0.285);
    }
}
