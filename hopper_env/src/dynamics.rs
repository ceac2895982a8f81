//! Equations of motion of the planar hopper (docs/model.md) in each mode, the low-level
//! Raibert loops, and the impact maps.

use nalgebra::{SVector, Vector2};
use std::f64::consts::FRAC_PI_2;

use crate::params::{ControlGains, FootPlacement, PlantParams};

/// Number of state entries.
pub const STATE_DIM: usize = 10;
/// Full state: body c.m., pitch, foot point, and their rates.
/// `[x, y, phi, x_f, y_f, xdot, ydot, phidot, xdot_f, ydot_f]` (m, rad, m/s, rad/s).
pub type State = SVector<f64, STATE_DIM>;
/// Names of the state entries, in index order (the indices below).
pub const STATE_NAMES: [&str; STATE_DIM] = [
    "x", "y", "phi", "x_f", "y_f", "xdot", "ydot", "phidot", "xdot_f", "ydot_f",
];

/// Index of the body c.m. x, m.
pub const X: usize = 0;
/// Index of the body c.m. height y, m.
pub const Y: usize = 1;
/// Index of the body pitch phi (ccw positive), rad.
pub const PHI: usize = 2;
/// Index of the foot x_f, m.
pub const XF: usize = 3;
/// Index of the foot height y_f, m.
pub const YF: usize = 4;
/// Index of the body forward speed xdot, m/s.
pub const XD: usize = 5;
/// Index of the body vertical speed ydot, m/s.
pub const YD: usize = 6;
/// Index of the pitch rate phidot, rad/s.
pub const PHID: usize = 7;
/// Index of the foot speed xdot_f, m/s.
pub const XFD: usize = 8;
/// Index of the foot vertical speed ydot_f, m/s.
pub const YFD: usize = 9;

/// The light, fast coordinates (foot position and velocity, body pitch rate) that the
/// integrator holds to `integrator.atol_fast` rather than `atol` (see
/// [`crate::integrator::IntegratorOptions::atol_fast`]).
pub const FAST_COMPONENTS: [usize; 5] = [XF, YF, PHID, XFD, YFD];

#[inline]
fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Leg geometry derived from a state.
#[derive(Clone, Copy, Debug)]
pub struct Kinematics {
    /// Hip relative to the body c.m., h - c.
    pub hip_rel: Vector2<f64>,
    /// Hip position, m.
    pub hip: Vector2<f64>,
    /// Leg length L = |h - f|, m.
    pub l: f64,
    /// Unit vector from foot to hip, (cos theta, sin theta).
    pub u: Vector2<f64>,
    /// (-sin theta, cos theta).
    pub n: Vector2<f64>,
    /// dL/dt, m/s.
    pub ldot: f64,
    /// dtheta/dt, rad/s.
    pub thetadot: f64,
    /// d(h - f)/dt.
    pub rdot: Vector2<f64>,
    /// sin(phi) of the body pitch.
    pub sin_phi: f64,
    /// cos(phi) of the body pitch.
    pub cos_phi: f64,
}

impl Kinematics {
    /// Geometry of state `s` for the plant `p`.
    #[inline]
    pub fn of(p: &PlantParams, s: &State) -> Self {
        let (sin_phi, cos_phi) = s[PHI].sin_cos();
        let hip_rel = Vector2::new(p.d_hip * sin_phi, -p.d_hip * cos_phi);
        let hip = Vector2::new(s[X], s[Y]) + hip_rel;
        let r = hip - Vector2::new(s[XF], s[YF]);
        let l = r.norm();
        let u = r / l;
        let n = Vector2::new(-u.y, u.x);
        let hip_vel = Vector2::new(
            s[XD] + p.d_hip * cos_phi * s[PHID],
            s[YD] + p.d_hip * sin_phi * s[PHID],
        );
        let rdot = hip_vel - Vector2::new(s[XFD], s[YFD]);
        let ldot = u.dot(&rdot);
        let thetadot = cross(&u, &rdot) / l;
        Self {
            hip_rel,
            hip,
            l,
            u,
            n,
            ldot,
            thetadot,
            rdot,
            sin_phi,
            cos_phi,
        }
    }

    /// Leg angle from the +x axis, rad.
    #[inline]
    pub fn theta(&self) -> f64 {
        self.u.y.atan2(self.u.x)
    }

    /// 1 / m_eff of the leg-stop impact along u (docs/model.md, Lift-off), free foot.
    #[inline]
    pub fn inv_axial_mass(&self, p: &PlantParams) -> f64 {
        let c = cross(&self.hip_rel, &self.u);
        1.0 / p.m_s + c * c / p.i_s + 1.0 / p.m_u
    }
}

/// Mode of the hybrid system that selects the vector field.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    /// Body and foot free.
    Flight {
        /// True while the leg stop holds L = L_max.
        stop: bool,
    },
    /// Foot pinned on the ground, actuator released.
    Stance,
}

/// Inputs of the low-level loops that stay fixed within a phase.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopInputs {
    /// Flight leg-length setting, m.
    pub l_set: f64,
    /// Target forward speed, m/s.
    pub xdot_d: f64,
    /// Stance time T_s the neutral point plans with, s: the previous stance's duration,
    /// while descending corrected for the setting change (`ControlGains::k_ts_l`).
    pub t_stance_prev: f64,
    /// Integral state of the foot placement: the sum of the forward-speed errors
    /// `xdot - xdot_d` at the apexes of the hops so far, m/s (see docs/model.md, Foot placement).
    /// Absent in snapshots of plant version 1, where it reads as 0.
    #[serde(default)]
    pub xdot_err_sum: f64,
    /// Setting of the previous hop, m: None before the first hop, and in snapshots of
    /// plant version 2 and earlier (docs/model.md, Foot placement).
    #[serde(default)]
    pub l_set_prev: Option<f64>,
}

/// Forces and accelerations at one state.
#[derive(Clone, Copy, Debug)]
pub struct Forces {
    /// Axial leg force F (positive extends), N, including the stop force.
    pub f_axial: f64,
    /// Hip torque on the leg, N m.
    pub tau: f64,
    /// Free axial acceleration d2L/dt2 without the stop force (flight), m/s^2.
    pub lddot_free: f64,
    /// Ground reaction on the foot (stance), N.
    pub ground: Vector2<f64>,
    /// theta - theta_d of the flight leg-angle servo, rad (0 in stance).
    pub angle_error: f64,
    /// Leg length, m.
    pub l: f64,
    /// Hip height, m.
    pub hip_y: f64,
}

/// The vector field of one mode with its parameters.
#[derive(Clone, Copy, Debug)]
pub struct Dynamics<'a> {
    /// Plant parameters.
    pub plant: &'a PlantParams,
    /// Low-level loop gains.
    pub gains: &'a ControlGains,
    /// Mode that selects the vector field.
    pub mode: Mode,
    /// Inputs of the loops, fixed within the phase.
    pub inputs: LoopInputs,
}

impl<'a> Dynamics<'a> {
    /// Foot offset x_f of the placement rule (ahead of the hip positive), clipped, m.
    #[inline]
    fn foot_offset(&self, s: &State, l: f64) -> f64 {
        let g = self.gains;
        let xdot = s[XD];
        let x_f = match g.placement {
            FootPlacement::Tuned => {
                g.c_n * xdot * self.inputs.t_stance_prev * 0.5
                    + g.k_xdot * (xdot - self.inputs.xdot_d)
                    + g.k_phi * s[PHI]
                    + g.k_phidot * s[PHID]
                    + g.k_i_xdot * self.inputs.xdot_err_sum
            }
            FootPlacement::Raibert => {
                xdot * self.inputs.t_stance_prev * 0.5 + g.k_xdot * (xdot - self.inputs.xdot_d)
            }
        };
        let lim = g.x_f_clip * l;
        // The integrator also evaluates trial states that have blown up; a NaN or negative
        // leg length there would make `clamp` panic. NaN passes on instead, so the step is
        // rejected or the hop ends as `non_finite` (docs/integrator.md, Limits and failures).
        if lim.is_nan() || lim < 0.0 {
            return f64::NAN;
        }
        x_f.clamp(-lim, lim)
    }

    /// Foot-placement leg-angle set point theta_d = pi/2 + asin(x_f / L), rad.
    #[inline]
    pub fn theta_d(&self, s: &State, l: f64) -> f64 {
        FRAC_PI_2 + (self.foot_offset(s, l) / l).asin()
    }

    /// theta - theta_d from one asin instead of atan2 + asin (atan2 was a sixth of the
    /// run time): with alpha = theta - pi/2 and beta = theta_d - pi/2,
    /// sin(alpha - beta) = -u_x cos(beta) - u_y sin(beta). Exact while the foot is
    /// below the hip (u_y > 0) and |alpha - beta| < pi/2.
    #[inline]
    fn angle_error(&self, s: &State, k: &Kinematics) -> f64 {
        let sb = self.foot_offset(s, k.l) / k.l;
        let cb = (1.0 - sb * sb).sqrt();
        if k.u.y > 0.0 {
            (-k.u.x * cb - k.u.y * sb).clamp(-1.0, 1.0).asin()
        } else {
            k.theta() - FRAC_PI_2 - sb.asin()
        }
    }

    /// Derivative of the state and the forces behind it.
    #[inline]
    pub fn eval(&self, s: &State) -> (State, Forces) {
        let p = self.plant;
        let k = Kinematics::of(p, s);
        let mut d = State::zeros();
        d[X] = s[XD];
        d[Y] = s[YD];
        d[PHI] = s[PHID];
        match self.mode {
            Mode::Flight { stop } => {
                let err = self.angle_error(s, &k);
                let tau = if self.gains.hip_torque_enabled {
                    -self.gains.k_p_leg * err - self.gains.k_v_leg * k.thetadot
                } else {
                    0.0
                };
                let mut f_ax =
                    -p.k_p_len * (k.l - self.inputs.l_set) - (p.k_d_len + p.mu_k) * k.ldot;
                let (mut acc_b, mut acc_f, mut phidd) = flight_accels(p, &k, f_ax, tau);
                let lddot_free = axial_accel(p, &k, s, &acc_b, &acc_f, phidd);
                if stop {
                    // The compressive stop force that holds d2L/dt2 = 0.
                    let lambda = lddot_free / k.inv_axial_mass(p);
                    f_ax -= lambda;
                    let (b, f, ph) = flight_accels(p, &k, f_ax, tau);
                    acc_b = b;
                    acc_f = f;
                    phidd = ph;
                }
                d[XF] = s[XFD];
                d[YF] = s[YFD];
                d[XD] = acc_b.x;
                d[YD] = acc_b.y;
                d[PHID] = phidd;
                d[XFD] = acc_f.x;
                d[YFD] = acc_f.y;
                (
                    d,
                    Forces {
                        f_axial: f_ax,
                        tau,
                        lddot_free,
                        ground: Vector2::zeros(),
                        angle_error: err,
                        l: k.l,
                        hip_y: k.hip.y,
                    },
                )
            }
            Mode::Stance => {
                let tau = if self.gains.hip_torque_enabled {
                    self.gains.k_p_att * s[PHI] + self.gains.k_v_att * s[PHID]
                } else {
                    0.0
                };
                let f_ax = p.air_force(k.l) - p.mu_k * k.ldot;
                let on_body = k.u * f_ax + k.n * (tau / k.l);
                d[XD] = on_body.x / p.m_s;
                d[YD] = on_body.y / p.m_s - p.g;
                d[PHID] = (-tau + cross(&k.hip_rel, &on_body)) / p.i_s;
                let ground = on_body + Vector2::new(0.0, p.m_u * p.g);
                (
                    d,
                    Forces {
                        f_axial: f_ax,
                        tau,
                        lddot_free: 0.0,
                        ground,
                        angle_error: 0.0,
                        l: k.l,
                        hip_y: k.hip.y,
                    },
                )
            }
        }
    }
}

/// Body, foot and pitch accelerations in flight for leg force `f_ax` and torque `tau`.
#[inline]
fn flight_accels(
    p: &PlantParams,
    k: &Kinematics,
    f_ax: f64,
    tau: f64,
) -> (Vector2<f64>, Vector2<f64>, f64) {
    let on_body = k.u * f_ax + k.n * (tau / k.l);
    let acc_b = on_body / p.m_s - Vector2::new(0.0, p.g);
    let acc_f = -on_body / p.m_u - Vector2::new(0.0, p.g);
    let phidd = (-tau + cross(&k.hip_rel, &on_body)) / p.i_s;
    (acc_b, acc_f, phidd)
}

/// d2L/dt2 = u . r'' + (|r'|^2 - L'^2) / L for given accelerations.
#[inline]
fn axial_accel(
    p: &PlantParams,
    k: &Kinematics,
    s: &State,
    acc_b: &Vector2<f64>,
    acc_f: &Vector2<f64>,
    phidd: f64,
) -> f64 {
    let w = s[PHID];
    let hip_acc = acc_b
        + Vector2::new(k.cos_phi, k.sin_phi) * (p.d_hip * phidd)
        + Vector2::new(-k.sin_phi, k.cos_phi) * (p.d_hip * w * w);
    let rdd = hip_acc - acc_f;
    k.u.dot(&rdd) + (k.rdot.norm_squared() - k.ldot * k.ldot) / k.l
}

/// Plastic impact at the leg stop: the foot takes J u and the body -J u at the hip, with
/// J making the axial rate zero. The same map serves lift-off (the foot was pinned at
/// rest) and a re-engagement of the stop in flight.
pub fn stop_impact(p: &PlantParams, s: &State) -> State {
    let k = Kinematics::of(p, s);
    if k.ldot <= 0.0 {
        return *s;
    }
    let j = k.ldot / k.inv_axial_mass(p);
    let mut out = *s;
    out[XD] -= j * k.u.x / p.m_s;
    out[YD] -= j * k.u.y / p.m_s;
    out[PHID] += cross(&k.hip_rel, &(-k.u * j)) / p.i_s;
    out[XFD] += j * k.u.x / p.m_u;
    out[YFD] += j * k.u.y / p.m_u;
    out
}

/// Puts a state back on the active leg stop (L = L_max, dL/dt = 0) by moving body and
/// foot along u in inverse proportion to their masses, so that the centre of mass and
/// the linear momentum are untouched. Removes the integrator's drift off the
/// constraint, which is of the order of its tolerance.
pub fn project_to_stop(p: &PlantParams, s: &State) -> State {
    let k = Kinematics::of(p, s);
    let m = p.m_s + p.m_u;
    // Excess length and axial rate, shared so that m_s db + m_u df = 0.
    let dl = k.l - p.l_max;
    let mut out = *s;
    let body = -dl * p.m_u / m;
    let foot = dl * p.m_s / m;
    out[X] += body * k.u.x;
    out[Y] += body * k.u.y;
    out[XF] += foot * k.u.x;
    out[YF] += foot * k.u.y;
    let k2 = Kinematics::of(p, &out);
    let dv = k2.ldot;
    out[XD] -= dv * p.m_u / m * k2.u.x;
    out[YD] -= dv * p.m_u / m * k2.u.y;
    out[XFD] += dv * p.m_s / m * k2.u.x;
    out[YFD] += dv * p.m_s / m * k2.u.y;
    out
}

/// Touch-down: the foot stops dead on the ground (plastic, no slip); the body's state
/// is unchanged.
pub fn touchdown_map(s: &State) -> State {
    let mut out = *s;
    out[YF] = 0.0;
    out[XFD] = 0.0;
    out[YFD] = 0.0;
    out
}

/// Mechanical energy of the flight system (kinetic + gravity), J.
pub fn flight_energy(p: &PlantParams, s: &State) -> f64 {
    0.5 * p.m_s * (s[XD] * s[XD] + s[YD] * s[YD])
        + 0.5 * p.i_s * s[PHID] * s[PHID]
        + 0.5 * p.m_u * (s[XFD] * s[XFD] + s[YFD] * s[YFD])
        + p.g * (p.m_s * s[Y] + p.m_u * s[YF])
}

/// Centre of mass of body + foot.
pub fn system_com(p: &PlantParams, s: &State) -> Vector2<f64> {
    let m = p.m_s + p.m_u;
    Vector2::new(
        (p.m_s * s[X] + p.m_u * s[XF]) / m,
        (p.m_s * s[Y] + p.m_u * s[YF]) / m,
    )
}

/// Linear momentum of body + foot.
pub fn momentum(p: &PlantParams, s: &State) -> Vector2<f64> {
    Vector2::new(
        p.m_s * s[XD] + p.m_u * s[XFD],
        p.m_s * s[YD] + p.m_u * s[YFD],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{ControlGains, PlantParams};

    /// A trial state with a non-finite hip or foot (the integrator tries such states
    /// after a blow-up) gives a non-finite derivative instead of a panic; found by
    /// tests/env/test_properties.py.
    #[test]
    fn a_non_finite_trial_state_gives_nan_not_a_panic() {
        let plant = PlantParams::default();
        let gains = ControlGains::default();
        let inputs = LoopInputs {
            l_set: 0.27,
            xdot_d: 0.5,
            t_stance_prev: 0.1,
            xdot_err_sum: 0.0,
            l_set_prev: None,
        };
        let dynamics = Dynamics {
            plant: &plant,
            gains: &gains,
            mode: Mode::Flight { stop: false },
            inputs,
        };
        for bad in [f64::NAN, f64::INFINITY] {
            let mut s = State::zeros();
            s[Y] = 0.8;
            s[YF] = bad;
            let (d, _) = dynamics.eval(&s);
            assert!(d.iter().any(|v| !v.is_finite()), "{d:?}");
        }
        // A foot above the hip: the leg length is finite, the offset still bounded.
        let mut s = State::zeros();
        s[Y] = 0.8;
        s[YF] = 0.55;
        assert!(dynamics.theta_d(&s, 0.25).is_finite());
    }
}
