//! Work counters of the model solves, for the paper's claim that the integration
//! "converges in six or seven steps" (measured in results/paper/convergence.md by
//! `baselines/examples/convergence.rs`; docs/baselines.md, Convergence and timing).
//!
//! The counters are per thread and only add: a policy's decision on one thread is
//! bracketed by [`take`] before and after. Counting changes no value a policy computes.

use std::cell::Cell;

use serde::{Deserialize, Serialize};

/// Work done since the last [`take`] on this thread.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SolveStats {
    /// Stance-model integrations (Eq. 4 or Eqs. 2-3, lift-off back to touch-down).
    pub integrations: u32,
    /// Accepted Dormand-Prince steps over those integrations (the paper's "steps").
    pub steps: u32,
    /// Right-hand-side evaluations over those integrations (accepted, rejected and the
    /// starting-step estimate).
    pub evals: u32,
    /// Evaluations of the fixed-point map by [`crate::exact::solve_fixed_point`] (0 for
    /// the controllers that integrate once).
    pub map_evals: u32,
}

thread_local! {
    static STATS: Cell<SolveStats> = const { Cell::new(SolveStats {
        integrations: 0,
        steps: 0,
        evals: 0,
        map_evals: 0,
    }) };
}

/// The counts since the last call on this thread, which are then reset to zero.
pub fn take() -> SolveStats {
    STATS.with(|c| c.replace(SolveStats::default()))
}

fn update(f: impl FnOnce(&mut SolveStats)) {
    STATS.with(|c| {
        let mut s = c.get();
        f(&mut s);
        c.set(s);
    });
}

/// One integration of `steps` accepted steps and `evals` right-hand-side calls.
pub(crate) fn record_integration(steps: u32, evals: u32) {
    update(|s| {
        s.integrations = s.integrations.saturating_add(1);
        s.steps = s.steps.saturating_add(steps);
        s.evals = s.evals.saturating_add(evals);
    });
}

/// One evaluation of a fixed-point map.
pub(crate) fn record_map_eval() {
    update(|s| s.map_evals = s.map_evals.saturating_add(1));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{make, Observation};
    use hopper_env::PlantParams;

    fn apex() -> Observation {
        Observation {
            y_max: 0.50,
            y_d_next: 0.52,
            l_td: 0.26,
            theta_td: std::f64::consts::FRAC_PI_2,
            theta_lo: std::f64::consts::FRAC_PI_2,
            ydot_lo_minus: 2.8,
            t_stance: 0.15,
            theta: std::f64::consts::FRAC_PI_2,
            ..Observation::default()
        }
    }

    #[test]
    fn one_integration_per_literal_decision_and_a_fixed_point_for_exact() {
        let plant = PlantParams::default();
        take();
        let mut p = make("paper_1d", &plant).unwrap();
        let a = p.act(&apex());
        let s = take();
        assert_eq!((s.integrations, s.map_evals), (1, 0), "{s:?}");
        // The paper's 0.01 % tolerance: a handful of steps, 6 evaluations each plus 2.
        assert!((3..=12).contains(&s.steps), "{s:?}");
        assert!(s.evals >= 6 * s.steps + 2, "{s:?}");
        assert_eq!(take(), SolveStats::default());
        // Counting is invisible: the same decision again, the same bits.
        assert_eq!(p.act(&apex()).to_bits(), a.to_bits());
        take();
        let mut e = make("exact_td_1d", &plant).unwrap();
        e.act(&apex());
        let s = take();
        assert!(s.map_evals >= 2 && s.integrations == s.map_evals, "{s:?}");
    }
}
