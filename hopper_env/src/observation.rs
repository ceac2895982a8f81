//! What a height controller sees at the apex: the apex state, the next targets, and the
//! previous hop's touch-down and lift-off quantities (the paper's superscript k).
//!
//! The layout is one table, [`OBS_FIELDS`]: the struct [`Observation`], its flat array
//! order, the names, units and bounds all come from the `observation_layout!` invocation
//! below, so they cannot drift apart (see docs/environment.md, Observation).
//!
//! Angles follow docs/model.md, Bodies and geometry: theta from the +x axis, pi/2 vertical.

use serde::{Deserialize, Serialize};

use crate::sim::HopRecord;

/// Number of observation entries.
pub const OBS_DIM: usize = 16;

/// Which sensor noise of the scenario (`noise.*`, standard deviations) perturbs an entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoiseKind {
    /// `noise.height`, m.
    Height,
    /// `noise.speed`, m/s.
    Speed,
    /// `noise.angle`, rad.
    Angle,
    /// `noise.rate`, rad/s.
    Rate,
    /// `noise.length`, m.
    Length,
    /// `noise.time`, s.
    Time,
    /// Targets are given, not sensed: no noise.
    Exact,
}

/// One entry of the flat observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObsField {
    /// The field name of [`Observation`] (the paper's symbol).
    pub name: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// What the entry is, in words.
    pub meaning: &'static str,
    /// Lower bound of the observation space.
    pub low: f64,
    /// Upper bound of the observation space.
    pub high: f64,
    /// The sensor noise that perturbs it.
    pub noise: NoiseKind,
}

/// Defines [`Observation`], [`OBS_FIELDS`] and the array conversions from one list, in
/// index order.
macro_rules! observation_layout {
    ($( $field:ident: $unit:literal, [$low:expr, $high:expr], $noise:ident, $meaning:literal; )*) => {
        /// The observation at an apex; field order is the flat array's index order.
        #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct Observation {
            $(
                #[doc = concat!($meaning, ", ", $unit, ".")]
                pub $field: f64,
            )*
        }

        /// The observation layout, in index order.
        pub const OBS_FIELDS: [ObsField; OBS_DIM] = [
            $(
                ObsField {
                    name: stringify!($field),
                    unit: $unit,
                    meaning: $meaning,
                    low: $low,
                    high: $high,
                    noise: NoiseKind::$noise,
                },
            )*
        ];

        impl Observation {
            /// The entries in index order.
            pub fn to_array(&self) -> [f64; OBS_DIM] {
                [$(self.$field),*]
            }

            /// From entries in index order.
            pub fn from_array(a: [f64; OBS_DIM]) -> Self {
                let [$($field),*] = a;
                Self { $($field),* }
            }

            /// `None` unless `v` has exactly [`OBS_DIM`] entries.
            pub fn from_slice(v: &[f64]) -> Option<Self> {
                v.try_into().ok().map(Self::from_array)
            }
        }
    };
}

observation_layout! {
    y_max: "m", [0.0, 10.0], Height, "apex height of the body c.m., y_max^k";
    xdot: "m/s", [-10.0, 10.0], Speed, "forward speed at the apex";
    phi: "rad", [-3.2, 3.2], Angle, "body pitch at the apex (counter-clockwise positive)";
    phidot: "rad/s", [-100.0, 100.0], Rate, "body pitch rate at the apex";
    y_d_next: "m", [0.0, 10.0], Exact, "target apex height of the coming hop, y_d^{k+1}";
    xdot_d_next: "m/s", [-10.0, 10.0], Exact, "target forward speed of the coming hop";
    l_td: "m", [0.0, 1.0], Length, "previous touch-down leg length L_td^k";
    theta_td: "rad", [0.0, 3.2], Angle, "previous touch-down leg angle theta_td^k";
    theta_lo: "rad", [0.0, 3.2], Angle, "previous lift-off leg angle theta_lo^k";
    ydot_lo_minus: "m/s", [-20.0, 20.0], Speed, "previous lift-off vertical speed ydot_lo-^k";
    xdot_lo_minus: "m/s", [-10.0, 10.0], Speed, "previous lift-off forward speed xdot_lo-^k";
    t_stance: "s", [0.0, 10.0], Time, "previous stance duration T_s^k";
    y_td: "m", [0.0, 10.0], Height, "previous touch-down body height y_td^k";
    ydot_td: "m/s", [-20.0, 20.0], Speed, "previous touch-down vertical speed ydot_td^k";
    y_lo: "m", [0.0, 10.0], Height, "previous lift-off body height y_lo^k";
    theta: "rad", [-3.2, 3.2], Angle, "leg angle at the apex";
}

/// One column of [`OBS_FIELDS`] as an array (for the constants below).
macro_rules! obs_column {
    ($col:ident, $ty:ty, $zero:expr) => {{
        let mut out: [$ty; OBS_DIM] = [$zero; OBS_DIM];
        let mut i = 0;
        while i < OBS_DIM {
            out[i] = OBS_FIELDS[i].$col;
            i += 1;
        }
        out
    }};
}

/// Names of the flat observation entries, in index order.
pub const OBS_NAMES: [&str; OBS_DIM] = obs_column!(name, &str, "");
/// Units of the flat observation entries, in index order.
pub const OBS_UNITS: [&str; OBS_DIM] = obs_column!(unit, &str, "");
/// Lower bounds of each entry (the observation space), in index order.
pub const OBS_LOW: [f64; OBS_DIM] = obs_column!(low, f64, 0.0);
/// Upper bounds of each entry (the observation space), in index order.
pub const OBS_HIGH: [f64; OBS_DIM] = obs_column!(high, f64, 0.0);

impl Observation {
    /// The observation at the apex that ended the hop recorded in `rec`, with the
    /// coming hop's `target` (apex height m, forward speed m/s).
    pub fn at_apex(rec: &HopRecord, target: (f64, f64)) -> Self {
        Self {
            y_max: rec.apex.y,
            xdot: rec.apex.xdot,
            phi: rec.apex.phi,
            phidot: rec.apex.phidot,
            y_d_next: target.0,
            xdot_d_next: target.1,
            l_td: rec.touchdown.l,
            theta_td: rec.touchdown.theta,
            theta_lo: rec.liftoff_minus.theta,
            ydot_lo_minus: rec.liftoff_minus.ydot,
            xdot_lo_minus: rec.liftoff_minus.xdot,
            t_stance: rec.t_stance,
            y_td: rec.touchdown.y,
            ydot_td: rec.touchdown.ydot,
            y_lo: rec.liftoff_minus.y,
            theta: rec.apex.theta,
        }
    }

    /// The observation as the agent receives it: clipped to the bounds, float32; a NaN
    /// entry (only possible in the state where a `non_finite` failure happened)
    /// becomes 0, which every bound admits.
    pub fn to_f32(&self) -> [f32; OBS_DIM] {
        let mut out = [0.0f32; OBS_DIM];
        for (i, v) in self.to_array().iter().enumerate() {
            let v = if v.is_nan() { 0.0 } else { *v };
            out[i] = v.clamp(OBS_LOW[i], OBS_HIGH[i]) as f32;
        }
        out
    }

    /// [`Observation::to_f32`] widened back to f64: what a policy given the agent's
    /// observation computes on.
    pub fn as_agent_sees(&self) -> Observation {
        let mut a = [0.0; OBS_DIM];
        for (v, x) in a.iter_mut().zip(self.to_f32()) {
            *v = f64::from(x);
        }
        Observation::from_array(a)
    }

    /// The array clipped to the observation bounds.
    pub fn to_clipped_array(&self) -> [f64; OBS_DIM] {
        let mut a = self.to_array();
        for (i, v) in a.iter_mut().enumerate() {
            *v = v.clamp(OBS_LOW[i], OBS_HIGH[i]);
        }
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_round_trip_keeps_index_order() {
        let mut v = [0.0; OBS_DIM];
        for (i, x) in v.iter_mut().enumerate() {
            *x = i as f64 + 0.5;
        }
        let o = Observation::from_slice(&v).unwrap();
        assert_eq!(o.to_array(), v);
        assert_eq!(o.l_td, 6.5);
        assert_eq!(o.theta, 15.5);
        assert!(Observation::from_slice(&v[..3]).is_none());
    }

    #[test]
    fn table_columns_follow_the_fields() {
        // The bounds as they were written out by hand before the table.
        let low = [
            0.0, -10.0, -3.2, -100.0, 0.0, -10.0, 0.0, 0.0, 0.0, -20.0, -10.0, 0.0, 0.0, -20.0,
            0.0, -3.2,
        ];
        let high = [
            10.0, 10.0, 3.2, 100.0, 10.0, 10.0, 1.0, 3.2, 3.2, 20.0, 10.0, 10.0, 10.0, 20.0, 10.0,
            3.2,
        ];
        assert_eq!(OBS_LOW, low);
        assert_eq!(OBS_HIGH, high);
        assert_eq!(OBS_NAMES[0], "y_max");
        assert_eq!(OBS_NAMES[6], "l_td");
        assert_eq!(OBS_NAMES[15], "theta");
        assert_eq!(OBS_UNITS[3], "rad/s");
        for (i, f) in OBS_FIELDS.iter().enumerate() {
            assert!(f.low < f.high, "{}", f.name);
            assert!(!OBS_NAMES[..i].contains(&f.name), "{} twice", f.name);
        }
    }
}
