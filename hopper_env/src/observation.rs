//! What a height controller sees at the apex: the apex state, the next targets, and the
//! previous hop's touch-down and lift-off quantities (the paper's superscript k).
//!
//! | index | field           | meaning                                              | unit  |
//! |-------|-----------------|------------------------------------------------------|-------|
//! | 0     | `y_max`         | apex height of the body c.m., y_max^k                | m     |
//! | 1     | `xdot`          | forward speed at the apex                            | m/s   |
//! | 2     | `phi`           | body pitch at the apex (ccw positive)                | rad   |
//! | 3     | `phidot`        | body pitch rate at the apex                          | rad/s |
//! | 4     | `y_d_next`      | target apex height of the coming hop, y_d^{k+1}      | m     |
//! | 5     | `xdot_d_next`   | target forward speed of the coming hop               | m/s   |
//! | 6     | `l_td`          | previous touch-down leg length L_td^k                | m     |
//! | 7     | `theta_td`      | previous touch-down leg angle theta_td^k             | rad   |
//! | 8     | `theta_lo`      | previous lift-off leg angle theta_lo^k               | rad   |
//! | 9     | `ydot_lo_minus` | previous lift-off vertical speed ydot_lo-^k          | m/s   |
//! | 10    | `xdot_lo_minus` | previous lift-off forward speed xdot_lo-^k           | m/s   |
//! | 11    | `t_stance`      | previous stance duration T_s^k                       | s     |
//! | 12    | `y_td`          | previous touch-down body height y_td^k               | m     |
//! | 13    | `ydot_td`       | previous touch-down vertical speed ydot_td^k         | m/s   |
//! | 14    | `y_lo`          | previous lift-off body height y_lo^k                 | m     |
//! | 15    | `theta`         | leg angle at the apex                                | rad   |
//!
//! Angles follow SPEC sec. 1: theta from the +x axis, pi/2 vertical.

use serde::{Deserialize, Serialize};

use crate::sim::HopRecord;

/// Number of observation entries.
pub const OBS_DIM: usize = 16;

/// Names of the flat observation entries, in index order.
pub const OBS_NAMES: [&str; OBS_DIM] = [
    "y_max",
    "xdot",
    "phi",
    "phidot",
    "y_d_next",
    "xdot_d_next",
    "l_td",
    "theta_td",
    "theta_lo",
    "ydot_lo_minus",
    "xdot_lo_minus",
    "t_stance",
    "y_td",
    "ydot_td",
    "y_lo",
    "theta",
];

/// Lower and upper bounds of each entry (the observation space), in index order.
pub const OBS_LOW: [f64; OBS_DIM] = [
    0.0, -10.0, -3.2, -100.0, 0.0, -10.0, 0.0, 0.0, 0.0, -20.0, -10.0, 0.0, 0.0, -20.0, 0.0, -3.2,
];
/// Upper bounds of each entry, in index order.
pub const OBS_HIGH: [f64; OBS_DIM] = [
    10.0, 10.0, 3.2, 100.0, 10.0, 10.0, 1.0, 3.2, 3.2, 20.0, 10.0, 10.0, 10.0, 20.0, 10.0, 3.2,
];

/// The apex observation; see the module table for the entries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Apex height of the body c.m., m.
    pub y_max: f64,
    /// Forward speed at the apex, m/s.
    pub xdot: f64,
    /// Body pitch at the apex, rad.
    pub phi: f64,
    /// Pitch rate at the apex, rad/s.
    pub phidot: f64,
    /// Target apex height of the coming hop, m.
    pub y_d_next: f64,
    /// Target forward speed of the coming hop, m/s.
    pub xdot_d_next: f64,
    /// Previous touch-down leg length, m.
    pub l_td: f64,
    /// Previous touch-down leg angle, rad.
    pub theta_td: f64,
    /// Previous lift-off leg angle, rad.
    pub theta_lo: f64,
    /// Previous lift-off vertical speed (before the impact), m/s.
    pub ydot_lo_minus: f64,
    /// Previous lift-off forward speed, m/s.
    pub xdot_lo_minus: f64,
    /// Previous stance duration, s.
    pub t_stance: f64,
    /// Previous touch-down body height, m.
    pub y_td: f64,
    /// Previous touch-down vertical speed, m/s.
    pub ydot_td: f64,
    /// Previous lift-off body height, m.
    pub y_lo: f64,
    /// Leg angle at the apex, rad.
    pub theta: f64,
}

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

    /// The entries in index order.
    pub fn to_array(&self) -> [f64; OBS_DIM] {
        [
            self.y_max,
            self.xdot,
            self.phi,
            self.phidot,
            self.y_d_next,
            self.xdot_d_next,
            self.l_td,
            self.theta_td,
            self.theta_lo,
            self.ydot_lo_minus,
            self.xdot_lo_minus,
            self.t_stance,
            self.y_td,
            self.ydot_td,
            self.y_lo,
            self.theta,
        ]
    }

    /// From entries in index order; `None` unless `v` has [`OBS_DIM`] of them.
    pub fn from_slice(v: &[f64]) -> Option<Self> {
        if v.len() != OBS_DIM {
            return None;
        }
        Some(Self {
            y_max: v[0],
            xdot: v[1],
            phi: v[2],
            phidot: v[3],
            y_d_next: v[4],
            xdot_d_next: v[5],
            l_td: v[6],
            theta_td: v[7],
            theta_lo: v[8],
            ydot_lo_minus: v[9],
            xdot_lo_minus: v[10],
            t_stance: v[11],
            y_td: v[12],
            ydot_td: v[13],
            y_lo: v[14],
            theta: v[15],
        })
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
}
