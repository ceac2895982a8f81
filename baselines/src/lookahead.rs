//! `oracle_lookahead`: the oracle with a search over the coming hops' settings on
//! copies of the true simulator (docs/baselines.md, oracle_lookahead). Like `oracle`,
//! an upper bound, not a controller one could build.

use hopper_env::env::Status;
use hopper_env::{HopperEnv, Planner};

use crate::oracle::greedy_setting;
use crate::policy::BaselineError;

/// Registry name of the lookahead oracle (it acts on the environment).
pub const ORACLE_LOOKAHEAD_NAME: &str = "oracle_lookahead";
/// Hops each candidate is scored over, this one included (the horizon H).
pub const LOOKAHEAD_HORIZON: usize = 4;
/// Longest horizon [`try_oracle_lookahead_setting`] accepts (each hop of it costs a
/// greedy search per candidate).
pub const LOOKAHEAD_MAX_HORIZON: usize = 10;
/// Interior points of the even grid of candidates over the action bounds.
pub const LOOKAHEAD_GRID: usize = 12;
/// Candidates around the greedy root, m (clipped to the action bounds).
pub const LOOKAHEAD_OFFSETS: [f64; 4] = [-2e-3, -5e-4, 5e-4, 2e-3];
/// Least cost of a hop lost to a failure within the horizon, m: above any apex error
/// of a flown hop, so that a candidate that falls never beats one that lasts (v0's
/// `lost_hop_cost` is 0).
pub const LOOKAHEAD_MIN_LOST_HOP_COST: f64 = 1.0;

/// What the lookahead oracle's horizon knows of the targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preview {
    /// The scenario's coming targets, random ones included (the shipped oracle).
    Targets,
    /// Only the coming hop's target, taken to hold over the horizon: what an agent's
    /// observation tells (docs/baselines.md, oracle_lookahead, Information).
    HeldTarget,
}

/// [`oracle_lookahead_setting`] on a running episode and a horizon in
/// 1..=[`LOOKAHEAD_MAX_HORIZON`] only.
pub fn try_oracle_lookahead_setting(
    env: &HopperEnv,
    tol: f64,
    horizon: usize,
) -> Result<f64, BaselineError> {
    try_oracle_lookahead_setting_with(env, tol, horizon, Preview::Targets)
}

/// [`try_oracle_lookahead_setting`] with the horizon's knowledge of the targets chosen.
pub fn try_oracle_lookahead_setting_with(
    env: &HopperEnv,
    tol: f64,
    horizon: usize,
    preview: Preview,
) -> Result<f64, BaselineError> {
    if !(1..=LOOKAHEAD_MAX_HORIZON).contains(&horizon) {
        return Err(BaselineError::BadHorizon {
            horizon,
            max: LOOKAHEAD_MAX_HORIZON,
        });
    }
    let state = match env.status() {
        Status::Running => return Ok(oracle_lookahead_setting_with(env, tol, horizon, preview)),
        Status::NotReset => "was never reset".to_string(),
        Status::Terminated(reason) => format!("has ended ({reason})"),
        Status::Truncated => "has ended (hop limit reached)".to_string(),
    };
    Err(BaselineError::NotRunning { state })
}

/// This hop's setting (m) of the candidate whose horizon cost (see [`horizon_cost`]) is
/// least; the greedy root unless another is strictly cheaper.
pub fn oracle_lookahead_setting(env: &HopperEnv, tol: f64, horizon: usize) -> f64 {
    oracle_lookahead_setting_with(env, tol, horizon, Preview::Targets)
}

/// [`oracle_lookahead_setting`] with the horizon's knowledge of the targets chosen.
pub fn oracle_lookahead_setting_with(
    env: &HopperEnv,
    tol: f64,
    horizon: usize,
    preview: Preview,
) -> f64 {
    let Ok(p) = env.planner() else {
        // No coming hop: the greedy oracle's answer.
        return env.setting_bounds().1;
    };
    let p = match preview {
        Preview::Targets => p,
        Preview::HeldTarget => p.holding_target(),
    };
    lookahead_setting(&p, tol, horizon, lost_hop_charge(env))
}

/// The cost a hop lost within the horizon is charged, m: the environment's
/// `lost_hop_cost`, at least [`LOOKAHEAD_MIN_LOST_HOP_COST`].
pub fn lost_hop_charge(env: &HopperEnv) -> f64 {
    env.options().lost_hop_cost.max(LOOKAHEAD_MIN_LOST_HOP_COST)
}

/// [`oracle_lookahead_setting`] on a preview, each lost hop charged `lost_charge` m.
pub fn lookahead_setting(p: &Planner<'_>, tol: f64, horizon: usize, lost_charge: f64) -> f64 {
    let greedy = greedy_setting(p, tol);
    let mut best = (greedy, horizon_cost(p, greedy, tol, horizon, lost_charge));
    // Every hop of the horizon on target to the search tolerance: nothing to gain.
    if best.1 <= tol * horizon as f64 {
        return best.0;
    }
    let (lo, hi) = p.setting_bounds();
    let grid =
        (1..=LOOKAHEAD_GRID).map(|i| lo + (hi - lo) * i as f64 / (LOOKAHEAD_GRID + 1) as f64);
    let near = LOOKAHEAD_OFFSETS.iter().map(|d| (greedy + d).clamp(lo, hi));
    for s in [lo, hi].into_iter().chain(grid).chain(near) {
        if s == greedy {
            continue;
        }
        let cost = horizon_cost(p, s, tol, horizon, lost_charge);
        // Strictly cheaper only: ties keep the greedy root (or the earlier candidate).
        if cost < best.1 {
            best = (s, cost);
        }
    }
    best.0
}

/// Sum of |apex - target| (m) over the coming `horizon` hops (fewer when the episode
/// ends sooner) when this hop flies `first` and the later ones the greedy oracle's
/// setting; each hop lost to a failure costs `lost_charge`.
pub fn horizon_cost(
    p: &Planner<'_>,
    first: f64,
    tol: f64,
    horizon: usize,
    lost_charge: f64,
) -> f64 {
    let mut q = p.clone();
    let n = horizon.min(q.hops_left());
    let mut cost = 0.0;
    for i in 0..n {
        let Some((y_d, _)) = q.target() else {
            break;
        };
        let s = if i == 0 {
            first
        } else {
            greedy_setting(&q, tol)
        };
        match q.advance(s) {
            Some(y) => cost += (y - y_d).abs(),
            None => return cost + lost_charge * (n - i) as f64,
        }
    }
    cost
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oracle::{oracle_setting, ORACLE_BRACKET_TOL, ORACLE_MAX_PREVIEWS};
    use hopper_env::env::ActionMode;
    use hopper_env::roots::illinois;
    use hopper_env::sim::HopRecord;
    use hopper_env::Scenario;
    use std::convert::Infallible;

    const TOL: f64 = 1e-7;

    #[test]
    fn a_held_preview_takes_the_coming_target_for_every_later_hop() {
        let mut env = env("random_targets");
        let targets = env.targets().to_vec();
        let (mut same, mut differs) = (0, 0);
        for k in 0..60 {
            let full = env.planner().unwrap();
            let held = full.clone().holding_target();
            let (mut f, mut h) = (full.clone(), held.clone());
            for ahead in 0..4 {
                assert_eq!(h.target(), Some(targets[k]), "hop {k}, {ahead} ahead");
                assert_eq!(f.target(), Some(targets[k + ahead]));
                let s = greedy_setting(&f, TOL);
                assert_eq!(f.advance(s), h.advance(s), "the same flight");
            }
            let a = lookahead_setting(&full, TOL, 4, 1.0);
            let b = lookahead_setting(&held, TOL, 4, 1.0);
            if targets[k..k + 4].iter().all(|t| *t == targets[k]) {
                // The whole horizon at one target: the same search.
                assert_eq!(a.to_bits(), b.to_bits(), "hop {k}");
                same += 1;
            } else if a != b {
                differs += 1;
            }
            env.step(a).unwrap();
        }
        // Before a change of target only the full preview sees it coming.
        assert!(same > 0 && differs > 0, "{same} same, {differs} differ");
    }

    fn env(name: &str) -> HopperEnv {
        let mut env = HopperEnv::new(Scenario::builtin(name).unwrap(), ActionMode::Metres).unwrap();
        env.reset(Some(0));
        env
    }

    /// `lateral_050` with the body 20 % heavier (m_s = 1.2 x 8.375 kg).
    fn heavy_lateral() -> HopperEnv {
        let mut sc = Scenario::builtin("lateral_050").unwrap();
        let mut plant = serde_json::Map::new();
        plant.insert("m_s".into(), serde_json::json!(1.2 * 8.375));
        sc.overrides.plant = Some(plant);
        let mut env = HopperEnv::new(sc, ActionMode::Metres).unwrap();
        env.reset(Some(0));
        env
    }

    /// The greedy oracle as it was before the planner: preview on a clone of the
    /// environment's simulator, then Illinois.
    fn greedy_before_planner(env: &HopperEnv, tol: f64) -> f64 {
        let (lo, hi) = env.setting_bounds();
        let Some((y_d, xdot_d)) = env.next_target() else {
            return hi;
        };
        let f = |s: f64| {
            let mut sim = env.simulator().clone();
            sim.st.inputs.xdot_d = xdot_d;
            let mut rec = HopRecord::default();
            sim.hop(s, &mut rec, &mut ())
                .ok()
                .map(|_| rec.apex.y - y_d)
                .unwrap_or(1.0)
        };
        let (fa, fb) = (f(lo), f(hi));
        if fb >= 0.0 {
            return hi;
        }
        if fa <= 0.0 {
            return lo;
        }
        match illinois(
            |s| Ok::<f64, Infallible>(f(s)),
            (lo, hi),
            (fa, fb),
            ORACLE_BRACKET_TOL,
            tol,
            ORACLE_MAX_PREVIEWS,
        ) {
            Ok(root) => root.best,
            Err(never) => match never {},
        }
    }

    /// Runs `policy` to the episode's end; the number of hops flown and whether it fell.
    fn run(mut env: HopperEnv, policy: impl Fn(&HopperEnv) -> f64) -> (u32, bool) {
        loop {
            let r = env.step(policy(&env)).unwrap();
            if r.terminated || r.truncated {
                return (env.hop_index(), r.terminated);
            }
        }
    }

    #[test]
    fn the_greedy_oracle_gives_the_bits_it_gave_before_the_planner() {
        for name in ["vertical", "lateral_050", "random_targets"] {
            let mut env = env(name);
            for k in 0..25 {
                let s = oracle_setting(&env, TOL);
                assert_eq!(
                    s.to_bits(),
                    greedy_before_planner(&env, TOL).to_bits(),
                    "{name} hop {k}"
                );
                assert_eq!(env.preview_apex(s), env.planner().unwrap().apex(s));
                env.step(s).unwrap();
            }
        }
    }

    #[test]
    fn over_its_horizon_the_lookahead_never_costs_more_than_greedy() {
        let mut states = 0;
        for name in [
            "vertical",
            "lateral_050",
            "random_targets",
            "vertical_mismatch",
        ] {
            let mut env = env(name);
            for _ in 0..12 {
                let p = env.planner().unwrap();
                let charge = lost_hop_charge(&env);
                let g = greedy_setting(&p, TOL);
                let l = lookahead_setting(&p, TOL, LOOKAHEAD_HORIZON, charge);
                let (cg, cl) = (
                    horizon_cost(&p, g, TOL, LOOKAHEAD_HORIZON, charge),
                    horizon_cost(&p, l, TOL, LOOKAHEAD_HORIZON, charge),
                );
                assert!(cl <= cg, "{name} hop {}: {cl} > {cg}", env.hop_index());
                states += 1;
                // Mixed settings reach states the oracles would not: a richer sample.
                let s = if states % 3 == 0 { 0.2 } else { g };
                if env.step(s).unwrap().terminated {
                    break;
                }
            }
        }
        assert!(states > 30, "{states}");
    }

    #[test]
    fn a_fall_within_the_horizon_is_charged_every_hop_it_loses() {
        let env = env("vertical");
        let p = env.planner().unwrap();
        // The shortest leg bottoms out from the 0.75 m drop (see oracle's tests).
        assert!(p.apex(0.15).is_none());
        assert_eq!(horizon_cost(&p, 0.15, TOL, 3, 2.0), 6.0);
        assert!(horizon_cost(&p, greedy_setting(&p, TOL), TOL, 3, 2.0) < 1.0);
        assert_ne!(lookahead_setting(&p, TOL, 3, 2.0), 0.15);
    }

    #[test]
    fn the_checked_lookahead_refuses_an_episode_not_running_and_a_bad_horizon() {
        let mut env =
            HopperEnv::new(Scenario::builtin("vertical").unwrap(), ActionMode::Metres).unwrap();
        let e = try_oracle_lookahead_setting(&env, TOL, 3)
            .unwrap_err()
            .to_string();
        assert!(e.contains("never reset"), "{e}");
        env.reset(Some(0));
        for h in [0, LOOKAHEAD_MAX_HORIZON + 1] {
            let e = try_oracle_lookahead_setting(&env, TOL, h)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("horizon") && e.contains(&format!("= {h} ")),
                "{e}"
            );
        }
        assert_eq!(
            try_oracle_lookahead_setting(&env, TOL, 3),
            Ok(oracle_lookahead_setting(&env, TOL, 3))
        );
        env.step(0.15).unwrap();
        let e = try_oracle_lookahead_setting(&env, TOL, 3)
            .unwrap_err()
            .to_string();
        assert!(e.contains("has ended (bottom_out)"), "{e}");
    }

    #[test]
    fn where_greedy_slips_on_lateral_050_with_half_the_body_inertia_the_lookahead_lasts() {
        // results/paper/plant_sensitivity.md: the greedy oracle slips at hop 19 there,
        // while paper_2d_theta_behind lasts.
        let (hops, fell) = run(env("lateral_050_i_s_02"), |e| oracle_setting(e, TOL));
        assert!(fell, "greedy lasted {hops} hops");
        let (hops, fell) = run(env("lateral_050_i_s_02"), |e| {
            oracle_lookahead_setting(e, TOL, LOOKAHEAD_HORIZON)
        });
        assert!(!fell, "the lookahead fell at hop {hops}");
        assert_eq!(hops, 150);
    }

    #[test]
    fn with_the_body_20_percent_heavier_on_lateral_050_both_oracles_last() {
        // Issue 24 saw greedy slip here; under plant version 4 it lasts (docs/baselines.md,
        // oracle_lookahead).
        for horizon in [1, LOOKAHEAD_HORIZON] {
            let (hops, fell) = run(heavy_lateral(), |e| {
                oracle_lookahead_setting(e, TOL, horizon)
            });
            assert!(
                !fell && hops == 150,
                "horizon {horizon}: fell at hop {hops}"
            );
        }
        assert!(!run(heavy_lateral(), |e| oracle_setting(e, TOL)).1);
    }
}
