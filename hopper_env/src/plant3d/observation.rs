//! What a height controller sees at an apex of the 3-D plant (docs/environment3d.md,
//! Observation): the planar observation read in the commanded frame, then the lateral
//! speed, roll and yaw with their rates, and the coming hop's commanded velocity.
//!
//! The commanded frame of a hop is its heading's: forward e_f = (cos psi, 0, -sin psi),
//! lateral e_l = (sin psi, 0, cos psi), pitch axis n = e_f x up (docs/model3d.md,
//! Frames). The planar entries are the planar plant's quantities in the plane of e_f
//! and up, so that the planar controllers run on them unchanged; on a planar motion
//! along heading 0 they are the planar plant's.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::dynamics::{get3, rotation, Kinematics3d, State3d, OMEGA, POS, UP, VEL};
use super::params::Sim3dConfig;
use super::sim::{HopRecord3d, Transition3d};
use crate::observation::{NoiseKind, ObsField, Observation, OBS_DIM, OBS_FIELDS};
use crate::sim::{HopRecord, TransitionState};

/// Number of entries beyond the planar observation.
pub const EXTRA_DIM: usize = 7;
/// Number of observation entries of the 3-D environment.
pub const OBS3D_DIM: usize = OBS_DIM + EXTRA_DIM;

/// The entries beyond the planar ones, in index order (from [`OBS_DIM`]).
pub const EXTRA_FIELDS: [ObsField; EXTRA_DIM] = [
    field(
        "zdot",
        "m/s",
        [-10.0, 10.0],
        NoiseKind::Speed,
        "lateral speed at the apex, along e_l",
    ),
    field(
        "roll",
        "rad",
        [-3.2, 3.2],
        NoiseKind::Angle,
        "body roll at the apex, about e_f (right-handed)",
    ),
    field(
        "roll_rate",
        "rad/s",
        [-100.0, 100.0],
        NoiseKind::Rate,
        "body angular velocity along e_f at the apex",
    ),
    field(
        "yaw",
        "rad",
        [-3.2, 3.2],
        NoiseKind::Angle,
        "body yaw at the apex relative to the commanded heading, about up",
    ),
    field(
        "yaw_rate",
        "rad/s",
        [-100.0, 100.0],
        NoiseKind::Rate,
        "body angular velocity about up at the apex",
    ),
    field(
        "vx_d_next",
        "m/s",
        [-10.0, 10.0],
        NoiseKind::Exact,
        "commanded velocity of the coming hop, world x",
    ),
    field(
        "vz_d_next",
        "m/s",
        [-10.0, 10.0],
        NoiseKind::Exact,
        "commanded velocity of the coming hop, world z",
    ),
];

const fn field(
    name: &'static str,
    unit: &'static str,
    [low, high]: [f64; 2],
    noise: NoiseKind,
    meaning: &'static str,
) -> ObsField {
    ObsField {
        name,
        unit,
        meaning,
        low,
        high,
        noise,
    }
}

/// The whole layout: the planar [`OBS_FIELDS`], then [`EXTRA_FIELDS`].
pub const OBS3D_FIELDS: [ObsField; OBS3D_DIM] = {
    let mut out = [OBS_FIELDS[0]; OBS3D_DIM];
    let mut i = 0;
    while i < OBS3D_DIM {
        out[i] = if i < OBS_DIM {
            OBS_FIELDS[i]
        } else {
            EXTRA_FIELDS[i - OBS_DIM]
        };
        i += 1;
    }
    out
};

/// The observation at an apex of the 3-D plant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observation3d {
    /// The planar entries in the commanded frame (indices 0 to 15).
    pub planar: Observation,
    /// The entries of [`EXTRA_FIELDS`], in order (indices 16 to 22).
    pub extra: [f64; EXTRA_DIM],
}

impl Observation3d {
    /// The entries in index order.
    pub fn to_array(&self) -> [f64; OBS3D_DIM] {
        let mut out = [0.0; OBS3D_DIM];
        out[..OBS_DIM].copy_from_slice(&self.planar.to_array());
        out[OBS_DIM..].copy_from_slice(&self.extra);
        out
    }

    /// From entries in index order.
    pub fn from_array(a: [f64; OBS3D_DIM]) -> Self {
        let mut planar = [0.0; OBS_DIM];
        planar.copy_from_slice(&a[..OBS_DIM]);
        let mut extra = [0.0; EXTRA_DIM];
        extra.copy_from_slice(&a[OBS_DIM..]);
        Self {
            planar: Observation::from_array(planar),
            extra,
        }
    }

    /// As the agent receives it: clipped to the bounds, float32, NaN as 0 (the planar
    /// [`Observation::to_f32`]).
    pub fn to_f32(&self) -> [f32; OBS3D_DIM] {
        let mut out = [0.0f32; OBS3D_DIM];
        for ((o, v), f) in out.iter_mut().zip(self.to_array()).zip(&OBS3D_FIELDS) {
            let v = if v.is_nan() { 0.0 } else { v };
            *o = v.clamp(f.low, f.high) as f32;
        }
        out
    }

    /// The planar entries as the agent receives them, widened back to f64: what a
    /// planar controller computes on.
    pub fn planar_as_agent_sees(&self) -> Observation {
        self.planar.as_agent_sees()
    }
}

/// A hop's commanded frame: heading psi (rad), forward e_f, lateral e_l and pitch
/// axis n = e_f x up.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// Heading, rad.
    pub psi: f64,
    /// Forward axis.
    pub e_f: Vector3<f64>,
    /// Lateral axis.
    pub e_l: Vector3<f64>,
    /// Pitch axis.
    pub n: Vector3<f64>,
}

impl Frame {
    /// The frame of heading `psi`, rad.
    pub fn of(psi: f64) -> Self {
        let (s, c) = psi.sin_cos();
        let e_f = Vector3::new(c, 0.0, -s);
        Self {
            psi,
            e_f,
            e_l: Vector3::new(s, 0.0, c),
            n: e_f.cross(&UP),
        }
    }

    /// Pitch, roll and yaw (rad) of the body in this frame: R = R_up(yaw) R_n(pitch)
    /// R_f(roll) with R the body-to-world rotation turned back by psi (docs/model3d.md,
    /// Frames). In the planar case pitch is the planar phi.
    pub fn attitude(&self, s: &State3d) -> (f64, f64, f64) {
        let (sn, cs) = self.psi.sin_cos();
        // R_up(psi)^T: world to the commanded frame.
        let back = Matrix3::new(cs, 0.0, -sn, 0.0, 1.0, 0.0, sn, 0.0, cs);
        let r = back * rotation(s);
        let pitch = r[(1, 0)].atan2(r[(0, 0)].hypot(r[(2, 0)]));
        let roll = (-r[(1, 2)]).atan2(r[(1, 1)]);
        let yaw = (-r[(2, 0)]).atan2(r[(0, 0)]);
        (pitch, roll, yaw)
    }

    /// The planar transition quantities of `s` at time `t`, in this frame.
    pub fn transition(&self, cfg: &Sim3dConfig, t: f64, s: &State3d) -> TransitionState {
        let k = Kinematics3d::of(cfg, s);
        let v = get3(s, VEL);
        let p = get3(s, POS);
        TransitionState {
            t,
            x: p.dot(&self.e_f),
            y: s[POS + 1],
            xdot: v.dot(&self.e_f),
            ydot: s[VEL + 1],
            phi: self.attitude(s).0,
            phidot: k.omega_w.dot(&self.n),
            l: k.l,
            theta: k.u.dot(&UP).atan2(k.u.dot(&self.e_f)),
            thetadot: k.omega_leg.dot(&self.n),
        }
    }

    /// The 3-D record read as a planar one in this frame (for the planar observation
    /// and info entries).
    pub fn record(&self, cfg: &Sim3dConfig, rec: &HopRecord3d) -> HopRecord {
        let tr = |x: &Transition3d| self.transition(cfg, x.t, &x.s);
        HopRecord {
            start: tr(&rec.start),
            touchdown: tr(&rec.touchdown),
            liftoff_minus: tr(&rec.liftoff_minus),
            liftoff_plus: tr(&rec.liftoff_plus),
            apex: tr(&rec.apex),
            t_descent: rec.t_descent,
            t_stance: rec.t_stance,
            t_ascent: rec.t_ascent,
            touchdown_energy_loss: rec.touchdown_energy_loss,
            stances: rec.stances,
            unloaded: rec.unloaded,
            accepted_steps: rec.accepted_steps,
            rejected_steps: rec.rejected_steps,
            f_evals: rec.f_evals,
        }
    }

    /// Lateral speed, roll, roll rate, yaw (relative to psi) and yaw rate of `s`: the
    /// first five extra entries.
    pub fn lateral(&self, s: &State3d) -> [f64; 5] {
        let (_, roll, yaw) = self.attitude(s);
        let omega_w = rotation(s) * get3(s, OMEGA);
        [
            get3(s, VEL).dot(&self.e_l),
            roll,
            omega_w.dot(&self.e_f),
            yaw,
            omega_w.dot(&UP),
        ]
    }
}

/// The extra entries: `lateral` (see [`Frame::lateral`]) and the commanded velocity
/// `v_d` (m/s) along heading `psi_next` (rad) of the coming hop.
pub fn extra(lateral: [f64; 5], v_d: f64, psi_next: f64) -> [f64; EXTRA_DIM] {
    let e = Frame::of(psi_next).e_f * v_d;
    let [a, b, c, d, f] = lateral;
    [a, b, c, d, f, e.x, e.z]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_is_the_planar_one_then_the_extras() {
        assert_eq!(OBS3D_FIELDS[0].name, "y_max");
        assert_eq!(OBS3D_FIELDS[OBS_DIM - 1].name, "theta");
        assert_eq!(OBS3D_FIELDS[OBS_DIM].name, "zdot");
        assert_eq!(OBS3D_FIELDS[OBS3D_DIM - 1].name, "vz_d_next");
        let mut a = [0.0; OBS3D_DIM];
        for (i, x) in a.iter_mut().enumerate() {
            *x = i as f64;
        }
        let o = Observation3d::from_array(a);
        assert_eq!(o.to_array(), a);
        assert_eq!(o.planar.theta, 15.0);
        assert_eq!(o.extra[0], 16.0);
    }

    #[test]
    fn a_frame_reads_a_turned_body_as_level_and_aligned() {
        // A body yawed to the heading and pitched by 0.1 in that frame reads as pitch
        // 0.1, roll 0, yaw 0, whatever the heading.
        for psi in [0.0, 0.5, -2.0, 3.0] {
            let f = Frame::of(psi);
            let q = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::y_axis(), psi)
                * nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.1);
            let mut s = State3d::zeros();
            let q = q.into_inner();
            s.fixed_rows_mut::<4>(super::super::dynamics::QUAT)
                .copy_from_slice(&[q.w, q.i, q.j, q.k]);
            let (pitch, roll, yaw) = f.attitude(&s);
            assert!((pitch - 0.1).abs() < 1e-15, "{psi}: {pitch}");
            assert!(
                roll.abs() < 1e-15 && yaw.abs() < 1e-15,
                "{psi}: {roll} {yaw}"
            );
            assert!((f.n - f.e_f.cross(&UP)).norm() == 0.0);
        }
    }
}
