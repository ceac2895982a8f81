//! The reward of one hop and the bound it guarantees (see docs/environment.md, Reward).

use crate::error::HopperError;

/// Largest `lost_hop_cost`, m per lost hop: far above any apex error worth charging.
pub const MAX_LOST_HOP_COST: f64 = 1e3;

/// The reward terms of one hop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reward {
    /// What `step` returns: the sum of the three terms.
    pub total: f64,
    /// Minus the absolute apex error, m, capped at `lost_hop_cost` when that is
    /// positive (0 after a failure).
    pub tracking: f64,
    /// Minus the fall penalty after a failure (0 otherwise).
    pub fall: f64,
    /// Minus `lost_hop_cost` for the failing hop and every hop not flown (0 otherwise).
    pub lost_hops: f64,
}

/// `lost_hop_cost` finite in [0, `MAX_LOST_HOP_COST`].
pub fn check_lost_hop_cost(value: f64) -> Result<(), HopperError> {
    if (0.0..=MAX_LOST_HOP_COST).contains(&value) {
        Ok(())
    } else {
        Err(HopperError::OutOfRange {
            field: "lost_hop_cost".into(),
            value,
            lo: 0.0,
            hi: MAX_LOST_HOP_COST,
        })
    }
}

/// Reward of hop `hop` (from 0) of an episode of `hops` hops, whose apex missed its
/// target by `apex_error` (m), or that failed (`None`).
///
/// With `lost_hop_cost` c > 0 a surviving hop costs min(|error|, c) and a failure costs
/// `fall_penalty` + c for itself and for each hop not flown, so for any discount in
/// (0, 1] failing at hop k returns at least `fall_penalty` x gamma^k less than any
/// continuation that survives from k on (docs/environment.md, Reward). c = 0 is the
/// v0 reward: the error unclipped and a flat penalty.
pub fn reward(
    apex_error: Option<f64>,
    hop: u32,
    hops: u32,
    fall_penalty: f64,
    lost_hop_cost: f64,
) -> Reward {
    match apex_error {
        Some(err) => {
            let tracking = if lost_hop_cost > 0.0 {
                -err.abs().min(lost_hop_cost)
            } else {
                -err.abs()
            };
            Reward {
                total: tracking,
                tracking,
                fall: 0.0,
                lost_hops: 0.0,
            }
        }
        None => {
            let lost_hops = if lost_hop_cost > 0.0 {
                -(lost_hop_cost * f64::from(hops.saturating_sub(hop)))
            } else {
                0.0
            };
            Reward {
                total: -fall_penalty + lost_hops,
                tracking: 0.0,
                fall: -fall_penalty,
                lost_hops,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn v0_reward_is_the_tracking_error_or_the_flat_penalty() {
        let r = reward(Some(-0.02), 3, 10, 1.0, 0.0);
        assert_eq!(
            (r.total, r.tracking, r.fall, r.lost_hops),
            (-0.02, -0.02, 0.0, 0.0)
        );
        let r = reward(Some(-5.0), 3, 10, 1.0, 0.0);
        assert_eq!(r.total, -5.0, "no cap without a lost-hop cost");
        let r = reward(None, 3, 10, 3.0, 0.0);
        assert_eq!(
            (r.total, r.tracking, r.fall, r.lost_hops),
            (-3.0, 0.0, -3.0, 0.0)
        );
        assert_eq!(r.total.to_bits(), (-3.0f64).to_bits());
    }

    #[test]
    fn v1_reward_caps_the_error_and_charges_the_hops_lost() {
        let r = reward(Some(0.3), 0, 10, 1.0, 0.1);
        assert_eq!(r.total, -0.1);
        // Hop 7 of 10 fails: hops 7, 8 and 9 are lost.
        let r = reward(None, 7, 10, 1.0, 0.1);
        assert!((r.lost_hops + 0.3).abs() < 1e-12 && r.fall == -1.0);
        assert_eq!(r.total, r.fall + r.lost_hops);
        for bad in [f64::NAN, f64::INFINITY, -0.1, 2e3] {
            let e = check_lost_hop_cost(bad).unwrap_err().to_string();
            assert!(
                e.contains("lost_hop_cost") && e.contains("[0, 1000]"),
                "{e}"
            );
        }
        check_lost_hop_cost(0.0).unwrap();
    }

    proptest! {
        /// Falling at hop k never beats surviving from k to the end, by at least the
        /// discounted fall penalty, whatever the errors of the surviving hops.
        #[test]
        fn a_failure_never_scores_better_than_surviving(
            errors in proptest::collection::vec(-10.0f64..10.0, 1..60),
            k_frac in 0.0f64..1.0,
            gamma in 0.01f64..=1.0,
            fall_penalty in 0.0f64..100.0,
            c in 1e-4f64..10.0,
        ) {
            let n = errors.len() as u32;
            let k = ((k_frac * n as f64) as u32).min(n - 1);
            let disc = |j: u32| gamma.powi(j as i32);
            let surviving: f64 = (k..n)
                .map(|j| disc(j) * reward(Some(errors[j as usize]), j, n, fall_penalty, c).total)
                .sum();
            let failing = disc(k) * reward(None, k, n, fall_penalty, c).total;
            let slack = 1e-9 * (1.0 + surviving.abs());
            prop_assert!(failing <= surviving - fall_penalty * disc(k) + slack,
                "failing {failing} surviving {surviving}");
        }
    }
}
