//! The per-step information of the environment as one table, [`INFO_FIELDS`]: the
//! struct [`StepInfo`], the order of [`StepInfo::numeric`], the kinds and units all
//! come from the `step_info_layout!` invocation below (see docs/environment.md, Info).

use serde::{Deserialize, Serialize};

use crate::sim::HopRecord;

/// How an info entry is typed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InfoKind {
    /// float64; NaN where the phase it describes did not happen.
    Float,
    /// A flag; 0/1 in [`StepInfo::numeric`], a bool in Python.
    Flag,
    /// A count, held as f64 (exact below 2^53) so that [`StepInfo::numeric`] stays one
    /// array; an int in Python.
    Count,
    /// A string or nothing (`Option<String>`); not among the numeric entries.
    Text,
}

/// One info entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InfoField {
    /// The key in the info dict (and the field of [`StepInfo`]).
    pub name: &'static str,
    /// How the entry is typed.
    pub kind: InfoKind,
    /// SI unit; "1" for counts and plain numbers, "-" for flags and text.
    pub unit: &'static str,
    /// What the entry is, in words.
    pub meaning: &'static str,
}

/// The Rust type of an info entry of a kind.
macro_rules! info_type {
    (Float) => {
        f64
    };
    (Flag) => {
        bool
    };
    (Count) => {
        f64
    };
}

/// A numeric entry as f64 (flags as 0/1).
trait AsNumber {
    fn to_number(self) -> f64;
}
impl AsNumber for f64 {
    fn to_number(self) -> f64 {
        self
    }
}
impl AsNumber for bool {
    fn to_number(self) -> f64 {
        self as u8 as f64
    }
}

/// Defines [`StepInfo`], [`INFO_FIELDS`] and [`StepInfo::numeric`] from one list: the
/// numeric entries in their fixed order, then the text entries.
macro_rules! step_info_layout {
    (
        numeric { $( $field:ident: $kind:ident, $unit:literal, $meaning:literal; )* }
        text { $( $tfield:ident: $tmeaning:literal; )* }
    ) => {
        /// Per-step information; every number is float64 (NaN where a phase did not
        /// happen).
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        pub struct StepInfo {
            $(
                #[doc = concat!($meaning, " (", $unit, ").")]
                pub $field: info_type!($kind),
            )*
            $(
                #[doc = concat!($tmeaning, ".")]
                pub $tfield: Option<String>,
            )*
        }

        /// Number of numeric entries (floats and flags), the first of [`INFO_FIELDS`].
        pub const INFO_NUMERIC_DIM: usize = [$(stringify!($field)),*].len();
        /// Number of info entries.
        pub const INFO_DIM: usize = INFO_NUMERIC_DIM + [$(stringify!($tfield)),*].len();

        /// Every info entry, the numeric ones first in the order of
        /// [`StepInfo::numeric`].
        pub const INFO_FIELDS: [InfoField; INFO_DIM] = [
            $(
                InfoField {
                    name: stringify!($field),
                    kind: InfoKind::$kind,
                    unit: $unit,
                    meaning: $meaning,
                },
            )*
            $(
                InfoField {
                    name: stringify!($tfield),
                    kind: InfoKind::Text,
                    unit: "-",
                    meaning: $tmeaning,
                },
            )*
        ];

        impl StepInfo {
            /// The numeric entries with their names (flags as 0/1), in the order of
            /// [`INFO_FIELDS`].
            pub fn numeric(&self) -> [(&'static str, f64); INFO_NUMERIC_DIM] {
                [$((stringify!($field), self.$field.to_number())),*]
            }
        }
    };
}

step_info_layout! {
    numeric {
        hop: Count, "1", "index k of the hop, from 0";
        time: Float, "s", "simulated time at the end of the hop";
        apex_height: Float, "m", "apex height the hop reached, y_max^{k+1} (NaN after a failure)";
        target_height: Float, "m", "target apex height of the hop, y_d^{k+1}";
        error: Float, "m", "apex_height - target_height";
        speed: Float, "m/s", "forward speed at the apex (at the failure after one)";
        target_speed: Float, "m/s", "target forward speed of the hop";
        action_raw: Float, "m or 1", "the action as given (metres, or [-1, 1] normalized or residual)";
        action_applied: Float, "m", "leg setting L_set applied, after clipping and actuator noise";
        action_clipped: Flag, "-", "the action, or the setting it maps to, was outside its bounds and clipped";
        setting: Float, "m", "leg setting the action maps to, within the action bounds, before actuator noise";
        base_action: Float, "m", "setting of the base policy in the residual mode (0 in the other modes)";
        y_td: Float, "m", "body height at touch-down, y_td";
        ydot_td: Float, "m/s", "vertical speed at touch-down, ydot_td";
        xdot_td: Float, "m/s", "forward speed at touch-down";
        l_td: Float, "m", "leg length at touch-down, L_td";
        theta_td: Float, "rad", "leg angle at touch-down, theta_td";
        y_lo: Float, "m", "body height at lift-off, y_lo";
        ydot_lo_minus: Float, "m/s", "vertical speed just before the stop impact at lift-off, ydot_lo-";
        ydot_lo_plus: Float, "m/s", "vertical speed just after the stop impact at lift-off, ydot_lo+";
        xdot_lo_minus: Float, "m/s", "forward speed just before the stop impact at lift-off, xdot_lo-";
        theta_lo: Float, "rad", "leg angle at lift-off, theta_lo";
        t_descent: Float, "s", "duration of the descent (apex to touch-down)";
        t_stance: Float, "s", "duration of the stance, T_s";
        t_ascent: Float, "s", "duration of the ascent (lift-off to apex)";
        touchdown_energy_loss: Float, "J", "foot kinetic energy lost at touch-down";
        unloaded: Flag, "-", "the stance ended by unloading (the foot left without a stop impact)";
        integrator_steps: Count, "1", "integrator steps of the hop, accepted and rejected";
        reward_tracking: Float, "m", "tracking part of the reward, minus the absolute error, capped at lost_hop_cost when positive (0 after a failure)";
        reward_fall: Float, "1", "failure part of the reward, -fall_penalty (0 without a failure)";
        reward_lost_hops: Float, "m", "-lost_hop_cost for the failing hop and each hop not flown (0 without a failure)";
    }
    text {
        failure: "why the hop ended the episode (one of the failure reasons), or none";
        failure_detail: "what the failure was, in words, or none";
    }
}

impl StepInfo {
    /// The entries read off the record of hop `k`, ended at time `time` (s): the
    /// touch-down and lift-off quantities (NaN for a phase that did not happen), the
    /// phase durations, the foot's energy loss and the integrator steps. The apex, the
    /// targets, the action, the reward and the failure are left to the caller.
    pub fn from_record(k: usize, time: f64, rec: &HopRecord) -> Self {
        let nan = f64::NAN;
        let stance_done = rec.stances > 0 && rec.liftoff_minus.t > 0.0;
        let td = |v: f64| if rec.stances > 0 { v } else { nan };
        let lo = |v: f64| if stance_done { v } else { nan };
        StepInfo {
            hop: k as f64,
            time,
            y_td: td(rec.touchdown.y),
            ydot_td: td(rec.touchdown.ydot),
            xdot_td: td(rec.touchdown.xdot),
            l_td: td(rec.touchdown.l),
            theta_td: td(rec.touchdown.theta),
            y_lo: lo(rec.liftoff_minus.y),
            ydot_lo_minus: lo(rec.liftoff_minus.ydot),
            ydot_lo_plus: lo(rec.liftoff_plus.ydot),
            xdot_lo_minus: lo(rec.liftoff_minus.xdot),
            theta_lo: lo(rec.liftoff_minus.theta),
            t_descent: td(rec.t_descent),
            t_stance: lo(rec.t_stance),
            t_ascent: nan,
            touchdown_energy_loss: rec.touchdown_energy_loss,
            unloaded: rec.unloaded,
            integrator_steps: (rec.accepted_steps + rec.rejected_steps) as f64,
            ..Default::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numeric_follows_the_table() {
        let info = StepInfo {
            hop: 3.0,
            action_clipped: true,
            reward_fall: -1.0,
            ..Default::default()
        };
        let numeric = info.numeric();
        assert_eq!(INFO_NUMERIC_DIM, 31);
        for (i, (name, _)) in numeric.iter().enumerate() {
            assert_eq!(*name, INFO_FIELDS[i].name);
            assert_ne!(INFO_FIELDS[i].kind, InfoKind::Text);
        }
        assert_eq!(numeric[0], ("hop", 3.0));
        assert_eq!(numeric[9], ("action_clipped", 1.0));
        assert_eq!(numeric[29], ("reward_fall", -1.0));
        assert_eq!(numeric[30].0, "reward_lost_hops");
        let flags: Vec<&str> = INFO_FIELDS
            .iter()
            .filter(|f| f.kind == InfoKind::Flag)
            .map(|f| f.name)
            .collect();
        assert_eq!(flags, ["action_clipped", "unloaded"]);
        assert_eq!(INFO_FIELDS[INFO_NUMERIC_DIM].name, "failure");
        assert_eq!(INFO_FIELDS[INFO_DIM - 1].name, "failure_detail");
    }
}
