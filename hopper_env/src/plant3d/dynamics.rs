//! Equations of motion of the 3-D hopper (docs/model3d.md) in each mode, its low-level
//! loops and impact maps. The planar plant's `dynamics.rs` is the special case with the
//! motion in the x-y plane; every formula here reduces to its planar one there
//! (docs/model3d.md, Planar special case).

use nalgebra::{Matrix3, SVector, Vector3};

use super::params::Sim3dConfig;
use crate::dynamics::Mode;
use crate::params::FootPlacement;

/// Number of state entries.
pub const STATE3D_DIM: usize = 19;
/// Full state (docs/model3d.md, State): body c.m. position and velocity (world),
/// attitude quaternion (w, x, y, z; body to world), body-frame angular velocity, foot
/// position and velocity (world).
pub type State3d = SVector<f64, STATE3D_DIM>;

/// Index of the body c.m. position (3 entries x, y, z), m.
pub const POS: usize = 0;
/// Index of the body c.m. velocity (3 entries), m/s.
pub const VEL: usize = 3;
/// Index of the attitude quaternion (4 entries w, x, y, z).
pub const QUAT: usize = 6;
/// Index of the body-frame angular velocity (3 entries: roll, yaw, pitch axes), rad/s.
pub const OMEGA: usize = 10;
/// Index of the foot position (3 entries), m.
pub const FOOT: usize = 13;
/// Index of the foot velocity (3 entries), m/s.
pub const FOOT_VEL: usize = 16;

/// Names of the state entries, in index order.
pub const STATE3D_NAMES: [&str; STATE3D_DIM] = [
    "x", "y", "z", "xdot", "ydot", "zdot", "q_w", "q_x", "q_y", "q_z", "omega_x", "omega_y",
    "omega_z", "x_f", "y_f", "z_f", "xdot_f", "ydot_f", "zdot_f",
];

/// The light, fast coordinates held to `integrator.atol_fast`: the planar plant's
/// (foot position and velocity, body rates; `crate::dynamics::FAST_COMPONENTS`) on
/// three axes.
pub const FAST_COMPONENTS_3D: [usize; 9] = [
    OMEGA,
    OMEGA + 1,
    OMEGA + 2,
    FOOT,
    FOOT + 1,
    FOOT + 2,
    FOOT_VEL,
    FOOT_VEL + 1,
    FOOT_VEL + 2,
];

/// The world's up axis (gravity acts along its negative).
pub const UP: Vector3<f64> = Vector3::new(0.0, 1.0, 0.0);

#[inline]
fn v3(s: &State3d, i: usize) -> Vector3<f64> {
    Vector3::new(s[i], s[i + 1], s[i + 2])
}

#[inline]
fn set3(s: &mut State3d, i: usize, v: &Vector3<f64>) {
    s[i] = v.x;
    s[i + 1] = v.y;
    s[i + 2] = v.z;
}

/// Rotation matrix (body to world) of the quaternion in `s`, normalised on the fly:
/// the homogeneous formula with 2 / |q|^2 is the rotation of q / |q| for any q != 0.
#[inline]
pub fn rotation(s: &State3d) -> Matrix3<f64> {
    let (w, x, y, z) = (s[QUAT], s[QUAT + 1], s[QUAT + 2], s[QUAT + 3]);
    let k = 2.0 / (w * w + x * x + y * y + z * z);
    Matrix3::new(
        1.0 - k * (y * y + z * z),
        k * (x * y - z * w),
        k * (x * z + y * w),
        k * (x * y + z * w),
        1.0 - k * (x * x + z * z),
        k * (y * z - x * w),
        k * (x * z - y * w),
        k * (y * z + x * w),
        1.0 - k * (x * x + y * y),
    )
}

/// The body's up axis in the world, b_y = R e_y, without the rest of R (the tilt event
/// needs only its vertical component).
#[inline]
pub fn body_up(s: &State3d) -> Vector3<f64> {
    let (w, x, y, z) = (s[QUAT], s[QUAT + 1], s[QUAT + 2], s[QUAT + 3]);
    let k = 2.0 / (w * w + x * x + y * y + z * z);
    Vector3::new(
        k * (x * y - z * w),
        1.0 - k * (x * x + z * z),
        k * (y * z + x * w),
    )
}

/// Tilt of the body as a rotation vector: axis e_y x b_y (horizontal), length the angle
/// between the body's up axis and the vertical. In the planar case (0, 0, phi).
#[inline]
pub fn tilt_vector(b_up: &Vector3<f64>) -> Vector3<f64> {
    // e_y x b_y = (b_z, 0, -b_x).
    let axis = Vector3::new(b_up.z, 0.0, -b_up.x);
    let sn = (b_up.z * b_up.z + b_up.x * b_up.x).sqrt();
    if sn == 0.0 {
        return Vector3::zeros();
    }
    axis * (sn.atan2(b_up.y) / sn)
}

/// Leg geometry derived from a state.
#[derive(Clone, Copy, Debug)]
pub struct Kinematics3d {
    /// Body to world rotation.
    pub r: Matrix3<f64>,
    /// Body angular velocity in the world frame, rad/s.
    pub omega_w: Vector3<f64>,
    /// Hip relative to the body c.m., h - c (world), m.
    pub hip_rel: Vector3<f64>,
    /// Hip position, m.
    pub hip: Vector3<f64>,
    /// Leg length L = |h - f|, m.
    pub l: f64,
    /// 1 / L, 1/m.
    pub inv_l: f64,
    /// Unit vector from foot to hip.
    pub u: Vector3<f64>,
    /// dL/dt, m/s.
    pub ldot: f64,
    /// Angular velocity of the leg (perpendicular to u), u x r' / L, rad/s.
    pub omega_leg: Vector3<f64>,
    /// d(h - f)/dt, m/s.
    pub rdot: Vector3<f64>,
}

impl Kinematics3d {
    /// Geometry of state `s` for the configuration `cfg`.
    #[inline]
    pub fn of(cfg: &Sim3dConfig, s: &State3d) -> Self {
        let r = rotation(s);
        let omega_w = r * v3(s, OMEGA);
        // The hip lies d_hip below the c.m. along the body's up axis (docs/model3d.md,
        // Frames and state).
        let hip_rel = r.column(1) * (-cfg.plant.d_hip);
        let hip = v3(s, POS) + hip_rel;
        let rv = hip - v3(s, FOOT);
        let l = rv.norm();
        let inv_l = 1.0 / l;
        let u = rv * inv_l;
        let hip_vel = v3(s, VEL) + omega_w.cross(&hip_rel);
        let rdot = hip_vel - v3(s, FOOT_VEL);
        let ldot = u.dot(&rdot);
        let omega_leg = u.cross(&rdot) * inv_l;
        Self {
            r,
            omega_w,
            hip_rel,
            hip,
            l,
            inv_l,
            u,
            ldot,
            omega_leg,
            rdot,
        }
    }

    /// 1 / m_eff of an impulse along u between hip and foot (docs/model3d.md,
    /// Impacts): 1/m_s + (r x u)^T I_w^-1 (r x u) + 1/m_u.
    #[inline]
    pub fn inv_axial_mass(&self, cfg: &Sim3dConfig) -> f64 {
        let c = self.r.tr_mul(&self.hip_rel.cross(&self.u));
        let j = inertia(cfg);
        1.0 / cfg.plant.m_s
            + c.x * c.x / j.x
            + c.y * c.y / j.y
            + c.z * c.z / j.z
            + 1.0 / cfg.plant.m_u
    }
}

/// Principal inertias along the body axes (x roll, y yaw, z pitch), kg m^2.
#[inline]
pub fn inertia(cfg: &Sim3dConfig) -> Vector3<f64> {
    Vector3::new(cfg.body.i_roll, cfg.body.i_yaw, cfg.plant.i_s)
}

/// Inputs of the low-level loops that stay fixed within a phase: the planar
/// `LoopInputs` with the commanded velocity as speed and heading, and the integral
/// state on both axes of the commanded frame.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inputs3d {
    /// Flight leg-length setting, m.
    pub l_set: f64,
    /// Commanded speed along the heading, m/s (the planar `xdot_d`).
    pub v_d: f64,
    /// Heading psi of the commanded velocity: a rotation about +y from +x, rad. The
    /// commanded frame is e_f = (cos psi, 0, -sin psi), e_l = (sin psi, 0, cos psi).
    pub heading: f64,
    /// Stance time T_s the neutral point plans with, s (as the planar one).
    pub t_stance_prev: f64,
    /// Sums of the apex speed errors along e_f and e_l, m/s.
    pub err_sum: [f64; 2],
    /// Setting of the previous hop, m; None before the first hop.
    pub l_set_prev: Option<f64>,
}

impl Inputs3d {
    /// The commanded frame: forward e_f and lateral e_l (both horizontal).
    #[inline]
    pub fn frame(&self) -> (Vector3<f64>, Vector3<f64>) {
        let (s, c) = self.heading.sin_cos();
        (Vector3::new(c, 0.0, -s), Vector3::new(s, 0.0, c))
    }
}

/// Forces at one state.
#[derive(Clone, Copy, Debug)]
pub struct Forces3d {
    /// Axial leg force F (positive extends), N, including the stop force.
    pub f_axial: f64,
    /// Hip torque on the leg (perpendicular to u), world, N m.
    pub tau: Vector3<f64>,
    /// Free axial acceleration d2L/dt2 without the stop force (flight), m/s^2.
    pub lddot_free: f64,
    /// Ground reaction on the foot (stance), N.
    pub ground: Vector3<f64>,
    /// Leg length, m.
    pub l: f64,
    /// Hip height, m.
    pub hip_y: f64,
}

/// The vector field of one mode with its parameters (build it with [`Dynamics3d::new`]).
#[derive(Clone, Copy, Debug)]
pub struct Dynamics3d<'a> {
    /// Configuration.
    pub cfg: &'a Sim3dConfig,
    /// Mode that selects the vector field (the planar plant's).
    pub mode: Mode,
    /// Inputs of the loops, fixed within the phase.
    pub inputs: Inputs3d,
    /// The commanded frame of `inputs` (`Inputs3d::frame`), computed once a phase: its
    /// sine and cosine were a twentieth of the run time per evaluation.
    pub(crate) frame: (Vector3<f64>, Vector3<f64>),
    /// cos(fall_pitch), the tilt guard's threshold.
    pub(crate) cos_fall: f64,
}

impl<'a> Dynamics3d<'a> {
    /// The vector field of `mode` with the loop inputs `inputs`.
    pub fn new(cfg: &'a Sim3dConfig, mode: Mode, inputs: Inputs3d) -> Self {
        Self {
            cfg,
            mode,
            inputs,
            frame: inputs.frame(),
            cos_fall: cfg.plant.fall_pitch.cos(),
        }
    }

    /// Horizontal foot offset from the hip of the placement rule, world, clipped to
    /// |d| <= x_f_clip L: the planar rule on each axis of the commanded frame
    /// (docs/model3d.md, Foot placement).
    #[inline]
    pub fn foot_offset(&self, s: &State3d, k: &Kinematics3d) -> Vector3<f64> {
        let g = &self.cfg.control;
        let inp = &self.inputs;
        let (e_f, e_l) = self.frame;
        let v = v3(s, VEL);
        let (v_f, v_l) = (v.dot(&e_f), v.dot(&e_l));
        let half_t = inp.t_stance_prev * 0.5;
        let (x_f, z_f) = match g.placement {
            FootPlacement::Tuned => {
                // The planar pitch is the tilt about e_f x e_y = e_l; the lateral
                // axis's is about e_l x e_y = -e_f.
                let tilt = tilt_vector(&k.r.column(1).into_owned());
                let (th_f, th_l) = (tilt.dot(&e_l), -tilt.dot(&e_f));
                let (w_f, w_l) = (k.omega_w.dot(&e_l), -k.omega_w.dot(&e_f));
                (
                    g.c_n * v_f * half_t
                        + g.k_xdot * (v_f - inp.v_d)
                        + g.k_phi * th_f
                        + g.k_phidot * w_f
                        + g.k_i_xdot * inp.err_sum[0],
                    g.c_n * v_l * half_t
                        + g.k_xdot * v_l
                        + g.k_phi * th_l
                        + g.k_phidot * w_l
                        + g.k_i_xdot * inp.err_sum[1],
                )
            }
            FootPlacement::Raibert => (
                v_f * half_t + g.k_xdot * (v_f - inp.v_d),
                v_l * half_t + g.k_xdot * v_l,
            ),
        };
        let lim = g.x_f_clip * k.l;
        // As in the planar rule: NaN passes on for a blown-up trial state
        // (docs/integrator.md, Limits and failures).
        if lim.is_nan() || lim < 0.0 {
            return Vector3::repeat(f64::NAN);
        }
        let norm = (x_f * x_f + z_f * z_f).sqrt();
        let scale = if norm > lim { lim / norm } else { 1.0 };
        e_f * (x_f * scale) + e_l * (z_f * scale)
    }

    /// Set point of the leg direction u_d (foot to hip) for the foot offset: the foot
    /// at d from below the hip at the current length (planar theta_d = pi/2 + asin(x_f / L)).
    #[inline]
    pub fn leg_direction_set(&self, s: &State3d, k: &Kinematics3d) -> Vector3<f64> {
        let d = self.foot_offset(s, k) * k.inv_l;
        let up = (1.0 - d.norm_squared()).sqrt();
        Vector3::new(-d.x, up, -d.z)
    }

    /// Rotation vector from u_d to u (its planar value is theta - theta_d about z).
    #[inline]
    fn angle_error(&self, s: &State3d, k: &Kinematics3d) -> Vector3<f64> {
        let u_d = self.leg_direction_set(s, k);
        let c = u_d.cross(&k.u);
        let sn = c.norm();
        if sn == 0.0 || sn.is_nan() {
            return c;
        }
        let cs = u_d.dot(&k.u);
        // asin is exact for angles below pi/2 and matches the planar servo there.
        let angle = if cs > 0.0 {
            sn.min(1.0).asin()
        } else {
            sn.atan2(cs)
        };
        c * (angle / sn)
    }

    /// Derivative of the state and the forces behind it.
    #[inline]
    pub fn eval(&self, s: &State3d) -> (State3d, Forces3d) {
        let cfg = self.cfg;
        let p = &cfg.plant;
        let g = &cfg.control;
        let k = Kinematics3d::of(cfg, s);
        let mut d = State3d::zeros();
        set3(&mut d, POS, &v3(s, VEL));
        let w_b = v3(s, OMEGA);
        // q' = q (x) (0, omega_b) / 2.
        let (qw, qv) = (s[QUAT], v3(s, QUAT + 1));
        d[QUAT] = -0.5 * qv.dot(&w_b);
        set3(&mut d, QUAT + 1, &((w_b * qw + qv.cross(&w_b)) * 0.5));
        match self.mode {
            Mode::Flight { stop } => {
                let tau = if g.hip_torque_enabled {
                    -self.angle_error(s, &k) * g.k_p_leg - k.omega_leg * g.k_v_leg
                } else {
                    Vector3::zeros()
                };
                let mut f_ax =
                    -p.k_p_len * (k.l - self.inputs.l_set) - (p.k_d_len + p.mu_k) * k.ldot;
                let mut acc = accels(cfg, &k, &w_b, f_ax, &tau, &Vector3::zeros());
                let lddot_free = axial_accel(&k, &acc);
                if stop {
                    // The compressive stop force that holds d2L/dt2 = 0.
                    f_ax -= lddot_free / k.inv_axial_mass(cfg);
                    acc = accels(cfg, &k, &w_b, f_ax, &tau, &Vector3::zeros());
                }
                set3(&mut d, VEL, &acc.body);
                set3(&mut d, OMEGA, &acc.omega_dot_b);
                set3(&mut d, FOOT, &v3(s, FOOT_VEL));
                set3(&mut d, FOOT_VEL, &acc.foot);
                (
                    d,
                    Forces3d {
                        f_axial: f_ax,
                        tau,
                        lddot_free,
                        ground: Vector3::zeros(),
                        l: k.l,
                        hip_y: k.hip.y,
                    },
                )
            }
            Mode::Stance => {
                let tau = if g.hip_torque_enabled {
                    // Attitude servo on roll and pitch: the tilt and the horizontal
                    // body rate (docs/model3d.md, Stance attitude servo); the leg
                    // carries no torsion, so only the part across u acts.
                    let b_up = k.r.column(1).into_owned();
                    let w_h = Vector3::new(k.omega_w.x, 0.0, k.omega_w.z);
                    let cmd = tilt_vector(&b_up) * g.k_p_att + w_h * g.k_v_att;
                    cmd - k.u * cmd.dot(&k.u)
                } else {
                    Vector3::zeros()
                };
                let f_ax = p.air_force(k.l) - p.mu_k * k.ldot;
                // The foot pad's torsional friction (docs/model3d.md, Yaw).
                let yaw = UP * (-cfg.body.c_yaw * k.omega_w.y);
                let acc = accels(cfg, &k, &w_b, f_ax, &tau, &yaw);
                set3(&mut d, VEL, &acc.body);
                set3(&mut d, OMEGA, &acc.omega_dot_b);
                let ground = acc.on_body + UP * (p.m_u * p.g);
                (
                    d,
                    Forces3d {
                        f_axial: f_ax,
                        tau,
                        lddot_free: 0.0,
                        ground,
                        l: k.l,
                        hip_y: k.hip.y,
                    },
                )
            }
        }
    }
}

/// Accelerations of one evaluation.
#[derive(Clone, Copy, Debug)]
struct Accels {
    /// Force of the leg on the body at the hip, N.
    on_body: Vector3<f64>,
    /// Body c.m. acceleration, m/s^2.
    body: Vector3<f64>,
    /// Foot acceleration (flight), m/s^2.
    foot: Vector3<f64>,
    /// d omega_b / dt (body frame), rad/s^2.
    omega_dot_b: Vector3<f64>,
    /// Angular acceleration in the world frame, R omega_dot_b.
    alpha_w: Vector3<f64>,
}

/// Newton-Euler for leg force `f_ax`, hip torque `tau` (on the leg, across u) and an
/// external couple `ext` on the body (docs/model3d.md, Equations of motion).
#[inline]
fn accels(
    cfg: &Sim3dConfig,
    k: &Kinematics3d,
    w_b: &Vector3<f64>,
    f_ax: f64,
    tau: &Vector3<f64>,
    ext: &Vector3<f64>,
) -> Accels {
    let p = &cfg.plant;
    // Divisions were a sizeable part of an evaluation; the inverses are exact to
    // round-off (docs/model3d.md, Benchmark).
    let on_body = k.u * f_ax + tau.cross(&k.u) * k.inv_l;
    let body = on_body * (1.0 / p.m_s) - UP * p.g;
    let foot = on_body * (-1.0 / p.m_u) - UP * p.g;
    let torque_w = -tau + k.hip_rel.cross(&on_body) + ext;
    let torque_b = k.r.tr_mul(&torque_w);
    let j = inertia(cfg);
    let jw = w_b.component_mul(&j);
    let omega_dot_b = (torque_b - w_b.cross(&jw)).component_div(&j);
    let alpha_w = k.r * omega_dot_b;
    Accels {
        on_body,
        body,
        foot,
        omega_dot_b,
        alpha_w,
    }
}

/// d2L/dt2 = u . r'' + (|r'|^2 - L'^2) / L for given accelerations.
#[inline]
fn axial_accel(k: &Kinematics3d, acc: &Accels) -> f64 {
    let hip_acc =
        acc.body + acc.alpha_w.cross(&k.hip_rel) + k.omega_w.cross(&k.omega_w.cross(&k.hip_rel));
    let rdd = hip_acc - acc.foot;
    k.u.dot(&rdd) + (k.rdot.norm_squared() - k.ldot * k.ldot) * k.inv_l
}

/// Plastic impact at the leg stop (docs/model3d.md, Impacts): the foot takes J u and
/// the body -J u at the hip, with J making the axial rate zero; the body's full
/// inertia tensor takes part.
pub fn stop_impact(cfg: &Sim3dConfig, s: &State3d) -> State3d {
    let k = Kinematics3d::of(cfg, s);
    if k.ldot <= 0.0 {
        return *s;
    }
    let p = &cfg.plant;
    let j = k.ldot / k.inv_axial_mass(cfg);
    let mut out = *s;
    set3(&mut out, VEL, &(v3(s, VEL) - k.u * (j / p.m_s)));
    let dl_b = k.r.tr_mul(&k.hip_rel.cross(&(-k.u * j)));
    set3(
        &mut out,
        OMEGA,
        &(v3(s, OMEGA) + dl_b.component_div(&inertia(cfg))),
    );
    set3(&mut out, FOOT_VEL, &(v3(s, FOOT_VEL) + k.u * (j / p.m_u)));
    out
}

/// Puts a state back on the active leg stop (L = L_max, dL/dt = 0) by moving body and
/// foot along u in inverse proportion to their masses (the planar `project_to_stop`).
pub fn project_to_stop(cfg: &Sim3dConfig, s: &State3d) -> State3d {
    let p = &cfg.plant;
    let k = Kinematics3d::of(cfg, s);
    let m = p.m_s + p.m_u;
    let dl = k.l - p.l_max;
    let mut out = *s;
    set3(&mut out, POS, &(v3(s, POS) + k.u * (-dl * p.m_u / m)));
    set3(&mut out, FOOT, &(v3(s, FOOT) + k.u * (dl * p.m_s / m)));
    let k2 = Kinematics3d::of(cfg, &out);
    let dv = k2.ldot;
    let (v, vf) = (v3(&out, VEL), v3(&out, FOOT_VEL));
    set3(&mut out, VEL, &(v - k2.u * (dv * p.m_u / m)));
    set3(&mut out, FOOT_VEL, &(vf + k2.u * (dv * p.m_s / m)));
    out
}

/// Touch-down: the foot stops dead on the ground (plastic, no slip); the body's state
/// is unchanged.
pub fn touchdown_map(s: &State3d) -> State3d {
    let mut out = *s;
    out[FOOT + 1] = 0.0;
    set3(&mut out, FOOT_VEL, &Vector3::zeros());
    out
}

/// Scales the quaternion to unit norm and returns the factor 1 / |q| applied
/// (docs/model3d.md, State: why after each accepted step).
#[inline]
pub fn renormalise(s: &mut State3d) -> f64 {
    let n = (s[QUAT] * s[QUAT]
        + s[QUAT + 1] * s[QUAT + 1]
        + s[QUAT + 2] * s[QUAT + 2]
        + s[QUAT + 3] * s[QUAT + 3])
        .sqrt();
    let inv = 1.0 / n;
    for i in QUAT..QUAT + 4 {
        s[i] *= inv;
    }
    inv
}

/// Mechanical energy of the flight system (kinetic + gravity), J.
pub fn flight_energy(cfg: &Sim3dConfig, s: &State3d) -> f64 {
    let p = &cfg.plant;
    let w = v3(s, OMEGA);
    0.5 * p.m_s * v3(s, VEL).norm_squared()
        + 0.5 * w.dot(&w.component_mul(&inertia(cfg)))
        + 0.5 * p.m_u * v3(s, FOOT_VEL).norm_squared()
        + p.g * (p.m_s * s[POS + 1] + p.m_u * s[FOOT + 1])
}

/// Centre of mass of body + foot.
pub fn system_com(cfg: &Sim3dConfig, s: &State3d) -> Vector3<f64> {
    let p = &cfg.plant;
    (v3(s, POS) * p.m_s + v3(s, FOOT) * p.m_u) / (p.m_s + p.m_u)
}

/// Linear momentum of body + foot.
pub fn momentum(cfg: &Sim3dConfig, s: &State3d) -> Vector3<f64> {
    let p = &cfg.plant;
    v3(s, VEL) * p.m_s + v3(s, FOOT_VEL) * p.m_u
}

/// Angular momentum of body + foot about the system's centre of mass (world).
pub fn angular_momentum(cfg: &Sim3dConfig, s: &State3d) -> Vector3<f64> {
    let p = &cfg.plant;
    let c = system_com(cfg, s);
    let vc = momentum(cfg, s) / (p.m_s + p.m_u);
    let r = rotation(s);
    let spin = r * v3(s, OMEGA).component_mul(&inertia(cfg));
    spin + (v3(s, POS) - c).cross(&((v3(s, VEL) - vc) * p.m_s))
        + (v3(s, FOOT) - c).cross(&((v3(s, FOOT_VEL) - vc) * p.m_u))
}

/// Reads a 3-vector of the state at index `i` (one of the index constants).
pub fn get3(s: &State3d, i: usize) -> Vector3<f64> {
    v3(s, i)
}

/// Writes a 3-vector into the state at index `i` (one of the index constants).
pub fn put3(s: &mut State3d, i: usize, v: &Vector3<f64>) {
    set3(s, i, v)
}
