//! The paper's controllers under other defensible readings of its text, each named by
//! what it changes (see docs/baselines.md, Readings). The literal readings stay in
//! [`crate::paper`]; a [`Reading`] with every option at its literal value reproduces
//! [`crate::Paper1d`] / [`crate::Paper2d`] bit for bit (tested).
//!
//! The options, each against the paper's Section III:
//! * [`ApexFrom`]: `y_max^k` rebuilt from the previous lift-off speed (the paper's
//!   `y_max^k = y_lo^k + (ydot_lo+^k)^2 / (2 g)`), or the measured apex `obs.y_max`.
//! * [`TouchDownFrom`]: the paper's `y_td^{k+1} ~ (L_td^k + d_hip) sin theta_td^k`
//!   (previous hop's leg length), or the setting being chosen, `L_set + d_hip` (times
//!   `sin theta_td^k`): a fixed point `L_set = phi(L_set)`, solved by
//!   [`crate::exact::solve_fixed_point`].
//! * [`LiftOffAngle`] (2-D): the paper's symmetry assumption
//!   `theta_lo^{k+1} = theta_lo^k`, or the stance symmetric about vertical,
//!   `theta_lo^{k+1} = pi - theta_td^k`.
//! * [`ThetadotRule`] (2-D): the lift-off rate printed below Eq. 3 with theta from the
//!   ground behind the foot (`theta_behind`), or the same formula with theta from the
//!   ground ahead (`theta_ahead`), which is the kinematic
//!   rate `(xdot sin theta + ydot cos theta) / L_max` (paper's angle).
//!
//! Everything else is the paper's (Eqs. 1-5, `Tolerance::PAPER`). The measured-apex,
//! fixed-point combinations with the printed rate are [`crate::ExactTd1d`] and
//! [`crate::ExactTd2d`] (which also integrate at `Tolerance::TIGHT`).

use std::f64::consts::PI;

use hopper_env::{Observation, PlantParams};
use serde::{Deserialize, Serialize};

use crate::angles::paper_angle_from_spec;
use crate::exact::solve_fixed_point;
use crate::model::{
    stance_setting_1d, stance_setting_2d, ModelError, ModelParams, ThetadotRule, Tolerance,
};
use crate::paper::require_finite;
use crate::policy::Policy;

/// Where the current apex `y_max^k` comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ApexFrom {
    /// Rebuilt from the previous lift-off speed `obs.ydot_lo_minus`, as the paper does.
    LiftOff,
    /// The measured apex `obs.y_max`.
    Measured,
}

/// Which leg length the coming touch-down height is computed from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TouchDownFrom {
    /// The previous hop's touch-down leg length `obs.l_td`, as the paper does.
    PreviousHop,
    /// The setting being chosen (the coming touch-down leg length): a fixed point.
    FixedPoint,
}

/// The coming lift-off angle `theta_lo^{k+1}` of the 2-D model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LiftOffAngle {
    /// The paper's symmetry assumption `theta_lo^{k+1} = theta_lo^k` (`obs.theta_lo`).
    Previous,
    /// A stance symmetric about vertical: `theta_lo^{k+1} = pi - theta_td^k`
    /// (`obs.theta_td`; the same formula in either angle convention).
    Symmetric,
}

/// The model a reading uses: the 1-D model of Eq. 4, or the 2-D model of Eqs. 2-3 with
/// its lift-off angle and rate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Section III-B, Eqs. 4-5.
    OneD,
    /// Section III-A, Eqs. 2-3.
    TwoD {
        /// The coming lift-off angle.
        lift_off_angle: LiftOffAngle,
        /// The lift-off angular rate.
        thetadot: ThetadotRule,
    },
}

/// One reading of the paper's controller: a name and its options.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Reading {
    /// Registry name.
    pub name: &'static str,
    /// The model.
    pub model: ModelKind,
    /// Source of the current apex.
    pub apex: ApexFrom,
    /// Source of the coming touch-down height.
    pub touch_down: TouchDownFrom,
}

const fn one_d(name: &'static str, apex: ApexFrom, touch_down: TouchDownFrom) -> Reading {
    Reading {
        name,
        model: ModelKind::OneD,
        apex,
        touch_down,
    }
}

const fn two_d(
    name: &'static str,
    thetadot: ThetadotRule,
    lift_off_angle: LiftOffAngle,
    touch_down: TouchDownFrom,
) -> Reading {
    Reading {
        name,
        model: ModelKind::TwoD {
            lift_off_angle,
            thetadot,
        },
        apex: ApexFrom::LiftOff,
        touch_down,
    }
}

use ApexFrom::{LiftOff, Measured};
use LiftOffAngle::{Previous, Symmetric};
use ThetadotRule::{Kinematic, Paper as Printed};
use TouchDownFrom::{FixedPoint, PreviousHop};

/// The literal 1-D reading ([`crate::Paper1d`]); not registered under this type.
pub const LITERAL_1D: Reading = one_d("paper_1d", LiftOff, PreviousHop);
/// The literal 2-D reading ([`crate::Paper2d`]); not registered under this type.
pub const LITERAL_2D: Reading = two_d("paper_2d_theta_behind", Printed, Previous, PreviousHop);

/// The registered readings beside the literal ones, each changing the named options.
pub const READINGS: [Reading; 9] = [
    // Eq. 4 with the touch-down height from the setting being chosen.
    one_d("paper_1d_fixed_point", LiftOff, FixedPoint),
    // Eq. 4 with the measured apex instead of the one rebuilt from lift-off.
    one_d("paper_1d_measured_apex", Measured, PreviousHop),
    // Eqs. 2-3 with theta from the ground ahead (the printed rate is then kinematic).
    two_d("paper_2d_theta_ahead", Kinematic, Previous, PreviousHop),
    // Eqs. 2-3 with theta_lo^{k+1} = pi - theta_td^k.
    two_d(
        "paper_2d_theta_behind_symmetric_lo",
        Printed,
        Symmetric,
        PreviousHop,
    ),
    // Eqs. 2-3 with the fixed-point touch-down height.
    two_d(
        "paper_2d_theta_behind_fixed_point",
        Printed,
        Previous,
        FixedPoint,
    ),
    // Combinations.
    two_d(
        "paper_2d_theta_ahead_fixed_point",
        Kinematic,
        Previous,
        FixedPoint,
    ),
    two_d(
        "paper_2d_theta_ahead_symmetric_lo",
        Kinematic,
        Symmetric,
        PreviousHop,
    ),
    two_d(
        "paper_2d_theta_behind_symmetric_lo_fixed_point",
        Printed,
        Symmetric,
        FixedPoint,
    ),
    two_d(
        "paper_2d_theta_ahead_symmetric_lo_fixed_point",
        Kinematic,
        Symmetric,
        FixedPoint,
    ),
];

/// The registered reading called `name`.
pub fn reading(name: &str) -> Option<Reading> {
    READINGS.iter().find(|r| r.name == name).copied()
}

/// A policy of one [`Reading`] (registry name: the reading's).
///
/// Fallbacks as [`crate::Paper1d`]: `L_max` on a non-finite input, an impossible leg
/// angle or a failed integration; a setting above the range gives `L_max`.
#[derive(Clone, Debug)]
pub struct PaperReading {
    /// The options.
    pub reading: Reading,
    /// The plant constants the model uses.
    pub model: ModelParams,
    /// Integration tolerance (the paper's 0.01 % by default).
    pub tol: Tolerance,
}

impl PaperReading {
    /// The reading with the model of `plant` at the paper's tolerance.
    pub fn new(reading: Reading, plant: &PlantParams) -> Self {
        Self {
            reading,
            model: ModelParams::from_plant(plant),
            tol: Tolerance::PAPER,
        }
    }

    /// The registered reading `name` for `plant`.
    pub fn by_name(name: &str, plant: &PlantParams) -> Option<Self> {
        reading(name).map(|r| Self::new(r, plant))
    }

    /// The model's setting (unclamped) when the coming touch-down leg length is `l_td`.
    pub fn map(&self, obs: &Observation, l_td: f64) -> Result<f64, ModelError> {
        let p = &self.model;
        let y_max_measured = match self.reading.apex {
            ApexFrom::LiftOff => 0.0,
            ApexFrom::Measured => obs.y_max,
        };
        match self.reading.model {
            ModelKind::OneD => {
                require_finite(&[obs.y_d_next, obs.ydot_lo_minus, y_max_measured, l_td])?;
                let y_lo = p.y_lo_1d();
                let ydot_lo = p.lift_off_speed_minus(obs.y_d_next, y_lo);
                let y_max_k = match self.reading.apex {
                    ApexFrom::LiftOff => p.apex_from_lift_off(obs.ydot_lo_minus, y_lo),
                    ApexFrom::Measured => obs.y_max,
                };
                let ydot_td = p.touch_down_speed(y_max_k, l_td + p.d_hip);
                stance_setting_1d(p, ydot_lo, ydot_td, self.tol)
            }
            ModelKind::TwoD {
                lift_off_angle,
                thetadot,
            } => {
                require_finite(&[
                    obs.y_d_next,
                    obs.ydot_lo_minus,
                    obs.xdot_lo_minus,
                    y_max_measured,
                    l_td,
                    obs.theta_lo,
                    obs.theta_td,
                ])?;
                let theta_lo_k = paper_angle_from_spec(obs.theta_lo);
                let theta_td_k = paper_angle_from_spec(obs.theta_td);
                let theta_lo_next = match lift_off_angle {
                    LiftOffAngle::Previous => theta_lo_k,
                    LiftOffAngle::Symmetric => PI - theta_td_k,
                };
                let sin_td = theta_td_k.sin();
                if !(theta_lo_k.sin() > 0.0 && theta_lo_next.sin() > 0.0 && sin_td > 0.0) {
                    return Err(ModelError::Geometry);
                }
                let ydot_lo = p.lift_off_speed_minus(obs.y_d_next, p.y_lo_2d(theta_lo_next));
                let y_max_k = match self.reading.apex {
                    ApexFrom::LiftOff => {
                        p.apex_from_lift_off(obs.ydot_lo_minus, p.y_lo_2d(theta_lo_k))
                    }
                    ApexFrom::Measured => obs.y_max,
                };
                let ydot_td = p.touch_down_speed(y_max_k, (l_td + p.d_hip) * sin_td);
                let rate = thetadot.thetadot_lo(p, obs.xdot_lo_minus, ydot_lo, theta_lo_next);
                stance_setting_2d(p, ydot_lo, ydot_td, theta_lo_next, rate, self.tol)
                    .map(|(l, _)| l)
            }
        }
    }

    /// The model's setting (unclamped for [`TouchDownFrom::PreviousHop`], within
    /// `[l_set_min, l_set_max]` for the fixed point), or why there is none.
    pub fn solve(&self, obs: &Observation) -> Result<f64, ModelError> {
        match self.reading.touch_down {
            TouchDownFrom::PreviousHop => self.map(obs, obs.l_td),
            TouchDownFrom::FixedPoint => solve_fixed_point(
                |l| self.map(obs, l),
                self.model.l_set_min,
                self.model.l_set_max,
            ),
        }
    }
}

impl Policy for PaperReading {
    fn name(&self) -> &str {
        self.reading.name
    }

    fn act(&mut self, obs: &Observation) -> f64 {
        self.model.setting_from(self.solve(obs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_say_what_changes() {
        for (i, r) in READINGS.iter().enumerate() {
            assert!(READINGS[..i].iter().all(|q| q.name != r.name), "{}", r.name);
            assert_ne!(*r, LITERAL_1D);
            assert_ne!(*r, LITERAL_2D);
            let n = r.name;
            assert_eq!(n.contains("fixed_point"), r.touch_down == FixedPoint, "{n}");
            assert_eq!(n.contains("measured_apex"), r.apex == Measured, "{n}");
            match r.model {
                ModelKind::OneD => assert!(n.starts_with("paper_1d_"), "{n}"),
                ModelKind::TwoD {
                    lift_off_angle,
                    thetadot,
                } => {
                    // The printed rate names the angle convention it is read in
                    // (docs/baselines.md, Angle convention): exactly one of the two.
                    assert!(n.starts_with("paper_2d_"), "{n}");
                    assert_eq!(n.contains("theta_ahead"), thetadot == Kinematic, "{n}");
                    assert_eq!(n.contains("theta_behind"), thetadot == Printed, "{n}");
                    assert_eq!(
                        n.contains("symmetric_lo"),
                        lift_off_angle == Symmetric,
                        "{n}"
                    );
                }
            }
        }
        assert!(reading("paper_1d").is_none());
        assert_eq!(
            reading("paper_2d_theta_ahead").unwrap().name,
            "paper_2d_theta_ahead"
        );
    }
}
