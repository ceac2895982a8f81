//! The hybrid simulator of the 3-D plant: the planar simulator's phase loop (one mode
//! at a time, every transition a root of its event function on the dense output, the
//! reset map, a step off the guard) over the 3-D state, with the planar plant's events,
//! guards and failures (docs/model3d.md, Events).

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::dynamics::{
    body_up, get3, project_to_stop, put3, renormalise, stop_impact, touchdown_map, Dynamics3d,
    Forces3d, Inputs3d, Kinematics3d, State3d, FAST_COMPONENTS_3D, FOOT, FOOT_VEL, OMEGA, POS,
    QUAT, STATE3D_DIM, VEL,
};
use super::params::Sim3dConfig;
use crate::dynamics::{self as planar, Mode};
use crate::integrator::stepper::{AcceptedStep, Interpolant, RkStepper, StepperState};
use crate::params::FootPlacement;
use crate::sim::{
    check_hop_budget, check_phase_limits, crossed, event_failure, event_list, locate_root,
    step_failure, Event, Failure, FailureReason, Phase, SimState, MAX_EVENTS, STOP_DRIFT_TOL,
    STOP_LENGTH_TOL, STOP_SPEED_TOL,
};

/// The state at a transition.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transition3d {
    /// Time, s.
    pub t: f64,
    /// State (see [`State3d`]).
    pub s: State3d,
}

impl Default for Transition3d {
    fn default() -> Self {
        Self {
            t: 0.0,
            s: State3d::zeros(),
        }
    }
}

impl Transition3d {
    /// Body c.m. height, m.
    pub fn height(&self) -> f64 {
        self.s[POS + 1]
    }

    /// Body c.m. velocity, m/s.
    pub fn velocity(&self) -> Vector3<f64> {
        get3(&self.s, VEL)
    }
}

/// What happened between two apexes (the planar `HopRecord`'s durations and counts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HopRecord3d {
    /// Apex at which the hop started.
    pub start: Transition3d,
    /// Touch-down, before the foot stops.
    pub touchdown: Transition3d,
    /// Lift-off just before the stop impact.
    pub liftoff_minus: Transition3d,
    /// Lift-off just after the stop impact.
    pub liftoff_plus: Transition3d,
    /// Apex at which the hop ended.
    pub apex: Transition3d,
    /// Apex to touch-down, s.
    pub t_descent: f64,
    /// Touch-down to lift-off, s.
    pub t_stance: f64,
    /// Lift-off to apex, s.
    pub t_ascent: f64,
    /// Foot kinetic energy lost at touch-down, J.
    pub touchdown_energy_loss: f64,
    /// Number of stance phases in the hop.
    pub stances: u32,
    /// The stance ended by unloading.
    pub unloaded: bool,
    /// Accepted integrator steps.
    pub accepted_steps: u32,
    /// Rejected integrator steps.
    pub rejected_steps: u32,
    /// Evaluations of the vector field by the integrator.
    pub f_evals: u32,
}

/// The apex a hop ends at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Apex3d {
    /// Body c.m. height, m.
    pub height: f64,
    /// Body c.m. velocity (its vertical component is the apex's zero), m/s.
    pub velocity: Vector3<f64>,
}

/// Simulator state besides the configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimState3d {
    /// Simulated time, s.
    pub t: f64,
    /// State vector.
    pub s: State3d,
    /// Current phase.
    pub phase: Phase,
    /// Whether the leg stop holds L = L_max (flight).
    pub stop_active: bool,
    /// Inputs of the low-level loops.
    pub inputs: Inputs3d,
    /// Method and step-size state of the integrator.
    pub integrator: StepperState,
}

/// Observer of accepted steps; `()` ignores them.
pub trait StepObserver3d {
    /// Called with the state after every accepted step and at every event.
    fn on_step(&mut self, _t: f64, _s: &State3d, _phase: Phase) {}
}
impl StepObserver3d for () {}

/// The 3-D hybrid simulator: configuration and state.
#[derive(Clone)]
pub struct Simulator3d {
    /// Parameters, gains and integrator options.
    pub cfg: Sim3dConfig,
    /// The mutable state.
    pub st: SimState3d,
}

/// Quaternion (w, x, y, z) of a rotation by `angle` about the unit `axis`.
fn axis_angle(axis: &Vector3<f64>, angle: f64) -> [f64; 4] {
    let (s, c) = (0.5 * angle).sin_cos();
    [c, axis.x * s, axis.y * s, axis.z * s]
}

impl Simulator3d {
    /// Body at rest at height `y0` with horizontal velocity `v0` (its y is ignored),
    /// level, not rotating, the leg vertical at L_max and the foot moving with the
    /// body; the commanded frame along `heading` (the planar `Simulator::new`).
    pub fn new(cfg: Sim3dConfig, y0: f64, v0: Vector3<f64>, heading: f64, t_ts: f64) -> Self {
        let mut s = State3d::zeros();
        s[POS + 1] = y0;
        let v = Vector3::new(v0.x, 0.0, v0.z);
        put3(&mut s, VEL, &v);
        let q = axis_angle(&Vector3::y(), heading);
        s.fixed_rows_mut::<4>(QUAT).copy_from_slice(&q);
        s[FOOT + 1] = y0 - cfg.plant.d_hip - cfg.plant.l_max;
        put3(&mut s, FOOT_VEL, &v);
        let inputs = Inputs3d {
            l_set: cfg.plant.l_max,
            v_d: 0.0,
            heading,
            t_stance_prev: t_ts,
            err_sum: [0.0; 2],
            l_set_prev: None,
        };
        Self::with_state(cfg, 0.0, s, Phase::Ascent, true, inputs)
    }

    /// The planar simulator's state `planar` as a 3-D one, turned about the vertical by
    /// `heading` (0: the planar x-y plane; docs/model3d.md, Planar special case). The
    /// planar loop inputs carry over with the commanded speed along the heading.
    pub fn from_planar(cfg: Sim3dConfig, planar: &SimState, heading: f64) -> Self {
        let p = &planar.s;
        let rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), heading);
        let turn = |x: f64, y: f64| rot * Vector3::new(x, y, 0.0);
        let mut s = State3d::zeros();
        put3(&mut s, POS, &turn(p[planar::X], p[planar::Y]));
        put3(&mut s, VEL, &turn(p[planar::XD], p[planar::YD]));
        put3(&mut s, FOOT, &turn(p[planar::XF], p[planar::YF]));
        put3(&mut s, FOOT_VEL, &turn(p[planar::XFD], p[planar::YFD]));
        // Planar pitch is a rotation about +z; the heading turns it about +y after.
        let q_pitch = axis_angle(&Vector3::z(), p[planar::PHI]);
        let q = if heading == 0.0 {
            q_pitch
        } else {
            let qp = nalgebra::Quaternion::new(q_pitch[0], q_pitch[1], q_pitch[2], q_pitch[3]);
            let qt = rot.into_inner() * qp;
            [qt.w, qt.i, qt.j, qt.k]
        };
        s.fixed_rows_mut::<4>(QUAT).copy_from_slice(&q);
        s[OMEGA + 2] = p[planar::PHID];
        let pi = &planar.inputs;
        let inputs = Inputs3d {
            l_set: pi.l_set,
            v_d: pi.xdot_d,
            heading,
            t_stance_prev: pi.t_stance_prev,
            err_sum: [pi.xdot_err_sum, 0.0],
            l_set_prev: pi.l_set_prev,
        };
        Self::with_state(cfg, planar.t, s, planar.phase, planar.stop_active, inputs)
    }

    fn with_state(
        cfg: Sim3dConfig,
        t: f64,
        s: State3d,
        phase: Phase,
        stop_active: bool,
        inputs: Inputs3d,
    ) -> Self {
        let integrator = StepperState::new(
            cfg.integrator.method,
            &cfg.integrator.stepper_options(&FAST_COMPONENTS_3D),
        );
        let st = SimState3d {
            t,
            s,
            phase,
            stop_active,
            inputs,
            integrator,
        };
        Self { cfg, st }
    }

    fn mode(&self) -> Mode {
        match self.st.phase {
            Phase::Stance => Mode::Stance,
            _ => Mode::Flight {
                stop: self.st.stop_active,
            },
        }
    }

    fn dynamics(&self) -> Dynamics3d<'_> {
        Dynamics3d::new(&self.cfg, self.mode(), self.st.inputs)
    }

    /// Sets the stop from the sign of the free axial acceleration at L = L_max (the
    /// planar `settle_stop`).
    fn settle_stop(&mut self) {
        let p = &self.cfg.plant;
        let k = Kinematics3d::of(&self.cfg, &self.st.s);
        if k.l < p.l_max - STOP_LENGTH_TOL || k.ldot < -STOP_SPEED_TOL {
            self.st.stop_active = false;
            return;
        }
        let probe = Dynamics3d::new(&self.cfg, Mode::Flight { stop: false }, self.st.inputs);
        self.st.stop_active = probe.eval(&self.st.s).1.lddot_free >= 0.0;
    }

    /// Event function at `s`, evaluating only what the event needs (as the planar
    /// `event_value`).
    fn event_value(&self, dynm: &Dynamics3d<'_>, ev: Event, s: &State3d) -> f64 {
        let p = &self.cfg.plant;
        match ev {
            Event::Apex => s[VEL + 1],
            Event::TouchDown => s[FOOT + 1],
            Event::FallPitch => tilt_margin(dynm, s),
            Event::StopEngage | Event::LiftOff | Event::BottomOut | Event::FallHip => {
                let k = Kinematics3d::of(&self.cfg, s);
                match ev {
                    Event::BottomOut => k.l - p.l_bottom,
                    Event::FallHip => k.hip.y - p.fall_hip_height,
                    _ => p.l_max - k.l,
                }
            }
            Event::StopRelease | Event::Unload | Event::Slip => {
                Self::event_from(dynm, ev, s, &dynm.eval(s).1)
            }
        }
    }

    /// Event function from a state and the forces already evaluated there.
    #[inline]
    fn event_from(dynm: &Dynamics3d<'_>, ev: Event, s: &State3d, fr: &Forces3d) -> f64 {
        let p = &dynm.cfg.plant;
        match ev {
            Event::Apex => s[VEL + 1],
            Event::TouchDown => s[FOOT + 1],
            Event::StopEngage | Event::LiftOff => p.l_max - fr.l,
            Event::StopRelease => fr.lddot_free,
            Event::Unload => fr.ground.y,
            // The friction cone in 3-D: |R_t| <= mu R_n (docs/model3d.md, Events).
            Event::Slip => {
                let g = &fr.ground;
                p.mu_ground * g.y - (g.x * g.x + g.z * g.z).sqrt()
            }
            Event::BottomOut => fr.l - p.l_bottom,
            Event::FallHip => fr.hip_y - p.fall_hip_height,
            Event::FallPitch => tilt_margin(dynm, s),
        }
    }

    /// Integrates the current mode until one of its events.
    fn run_phase<O: StepObserver3d>(
        &mut self,
        rec: &mut HopRecord3d,
        transitions: u32,
        obs: &mut O,
    ) -> Result<(Event, f64, State3d), Failure> {
        match self.st.integrator {
            StepperState::Dopri5(integ) => self.run_phase_with(integ, rec, transitions, obs),
            StepperState::Dop853(integ) => self.run_phase_with(integ, rec, transitions, obs),
            StepperState::Rodas5p(integ) => self.run_phase_with(integ, rec, transitions, obs),
        }
    }

    /// [`Self::run_phase`] with the stepper `integ` (the planar `run_phase_with`, plus
    /// the quaternion's renormalisation after each accepted step).
    #[inline]
    fn run_phase_with<M: RkStepper<STATE3D_DIM>, O: StepObserver3d>(
        &mut self,
        mut integ: M,
        rec: &mut HopRecord3d,
        transitions: u32,
        obs: &mut O,
    ) -> Result<(Event, f64, State3d), Failure> {
        let events = event_list(self.st.phase, self.st.stop_active);
        let dynm = self.dynamics();
        let mut g_prev = [0.0f64; MAX_EVENTS];
        for (i, ev) in events.iter().enumerate() {
            g_prev[i] = self.event_value(&dynm, *ev, &self.st.s);
            if ev.can_hold_at_start() && g_prev[i] < 0.0 {
                return Ok((*ev, self.st.t, self.st.s));
            }
        }
        let last_forces = std::cell::Cell::new(None::<Forces3d>);
        let evals = std::cell::Cell::new(0u32);
        let f = |_t: f64, y: &State3d| {
            let (d, fr) = dynm.eval(y);
            last_forces.set(Some(fr));
            evals.set(evals.get() + 1);
            d
        };
        let phase = self.st.phase;
        let opts = &self.cfg.integrator;
        let t_start = self.st.t;
        let mut steps = 0u32;
        let mut t = self.st.t;
        let mut y = self.st.s;
        let mut f0 = f(t, &y);
        let out = loop {
            if !(y.iter().all(|v| v.is_finite()) && f0.iter().all(|v| v.is_finite())) {
                break Err(Failure {
                    reason: FailureReason::NonFinite,
                    t,
                    detail: format!("non-finite state in phase {phase:?}"),
                });
            }
            let (step, rejected) = match integ.step(&f, t, &y, &f0) {
                Ok(r) => r,
                Err(e) => break Err(step_failure(e, phase)),
            };
            steps += 1 + rejected;
            rec.accepted_steps += 1;
            rec.rejected_steps += rejected;
            let y1 = *step.end_state();
            let fr1 = last_forces.get().unwrap_or_else(|| dynm.eval(&y1).1);
            let mut g_new = [0.0f64; MAX_EVENTS];
            let first =
                self.first_crossing::<M, _>(&dynm, events, &step, &f, &fr1, &g_prev, &mut g_new);
            if let Some((ev, th, mut ye)) = first {
                let te = step.start() + th * step.size();
                // The dense output is a polynomial in each component: back to |q| = 1
                // before a reset map or an observer sees the attitude.
                renormalise(&mut ye);
                self.st.integrator = integ.into_state();
                obs.on_step(te, &ye, phase);
                break Ok((ev, te, ye));
            }
            t = step.start() + step.size();
            y = y1;
            f0 = *step.end_derivative();
            g_prev = g_new;
            // Runge-Kutta steps keep |q| = 1 only to their local error; the rate q' is
            // linear in q and the rest of f sees q / |q|, so scaling the FSAL
            // derivative's quaternion rows keeps it the derivative at the scaled state
            // (docs/model3d.md, State).
            let inv = renormalise(&mut y);
            for i in QUAT..QUAT + 4 {
                f0[i] *= inv;
            }
            if let Mode::Flight { stop: true } = dynm.mode {
                if (fr1.l - self.cfg.plant.l_max).abs() > STOP_DRIFT_TOL {
                    y = project_to_stop(&self.cfg, &y);
                    f0 = f(t, &y);
                }
            }
            obs.on_step(t, &y, phase);
            let budget = (rec.accepted_steps, rec.rejected_steps);
            if let Err(e) = check_phase_limits(opts, phase, t, t - t_start, steps)
                .and_then(|()| check_hop_budget(opts, phase, t, budget, transitions))
            {
                break Err(e);
            }
        };
        rec.f_evals += evals.get();
        out
    }

    /// Earliest event whose function fell through zero in `step`, with the fraction of
    /// the step where it did and the state there; `g_new` receives the values at the
    /// step's end, where the forces are `fr1` (the planar `first_crossing`).
    #[allow(clippy::too_many_arguments)]
    fn first_crossing<M: RkStepper<STATE3D_DIM>, F>(
        &self,
        dynm: &Dynamics3d<'_>,
        events: &[Event],
        step: &M::Step,
        f: &F,
        fr1: &Forces3d,
        g_prev: &[f64; MAX_EVENTS],
        g_new: &mut [f64; MAX_EVENTS],
    ) -> Option<(Event, f64, State3d)>
    where
        F: Fn(f64, &State3d) -> State3d,
    {
        let mut best: Option<(Event, f64)> = None;
        let mut dense: Option<M::Dense> = None;
        for (i, ev) in events.iter().enumerate() {
            let g1 = Self::event_from(dynm, *ev, step.end_state(), fr1);
            g_new[i] = g1;
            let g0 = g_prev[i];
            if crossed(*ev, g0, g1) {
                let d = dense.get_or_insert_with(|| M::dense(step, f));
                let value = |th: f64| self.event_value(dynm, *ev, &d.at_fraction(th));
                let tol = self.cfg.integrator.event_tol;
                let th = locate_root(*ev, step.size(), tol, g0, g1, value);
                if best.is_none_or(|(_, tb)| th < tb) {
                    best = Some((*ev, th));
                }
            }
        }
        let (ev, th) = best?;
        dense.map(|d| (ev, th, d.at_fraction(th)))
    }

    /// Applies the setting `l_set` at the current apex and integrates to the next apex,
    /// with the commanded velocity in `st.inputs` (`v_d`, `heading`): the planar
    /// `Simulator::hop`. `rec` describes the partial hop on failure.
    pub fn hop<O: StepObserver3d>(
        &mut self,
        l_set: f64,
        rec: &mut HopRecord3d,
        obs: &mut O,
    ) -> Result<Apex3d, Failure> {
        *rec = HopRecord3d {
            start: Transition3d {
                t: self.st.t,
                s: self.st.s,
            },
            ..Default::default()
        };
        self.st.phase = Phase::Descent;
        self.plan_stance_time(l_set);
        self.st.inputs.l_set = l_set;
        self.settle_stop();
        let t_hop = self.st.t;
        let mut transitions = 0u32;
        loop {
            transitions += 1;
            let max = self.cfg.integrator.max_transitions;
            if transitions > max {
                return Err(Failure {
                    reason: FailureReason::Integrator,
                    t: self.st.t,
                    detail: format!("more than {max} transitions in one hop (chattering)"),
                });
            }
            let budget = (rec.accepted_steps, rec.rejected_steps);
            check_hop_budget(
                &self.cfg.integrator,
                self.st.phase,
                self.st.t,
                budget,
                transitions,
            )?;
            let t_phase = self.st.t;
            let (ev, te, ye) = self.run_phase(rec, transitions, obs)?;
            self.st.t = te;
            self.st.s = ye;
            match ev {
                Event::Apex => {
                    rec.apex = Transition3d { t: te, s: ye };
                    rec.t_ascent = te - rec.liftoff_minus.t;
                    self.integrate_speed_error();
                    return Ok(Apex3d {
                        height: ye[POS + 1],
                        velocity: get3(&ye, VEL),
                    });
                }
                Event::TouchDown => {
                    let p = &self.cfg.plant;
                    rec.touchdown = Transition3d { t: te, s: ye };
                    rec.touchdown_energy_loss = 0.5 * p.m_u * get3(&ye, FOOT_VEL).norm_squared();
                    rec.t_descent = te - t_hop;
                    self.st.s = touchdown_map(&ye);
                    self.st.phase = Phase::Stance;
                    rec.stances += 1;
                }
                Event::LiftOff | Event::Unload => self.lift_off(rec, ev == Event::Unload, &ye),
                Event::StopEngage => {
                    // As the planar `StopEngage` arm: a leg at rest on the stop that went
                    // past it within the step presses on it.
                    let grazing =
                        te == t_phase && Kinematics3d::of(&self.cfg, &ye).ldot <= STOP_SPEED_TOL;
                    self.st.s = stop_impact(&self.cfg, &ye);
                    if grazing {
                        self.st.stop_active = true;
                    } else {
                        self.settle_stop();
                    }
                }
                Event::StopRelease => self.st.stop_active = false,
                Event::Slip | Event::BottomOut | Event::FallHip | Event::FallPitch => {
                    return Err(event_failure(ev, te));
                }
            }
        }
    }

    /// End of stance with the state `ye`: a lift-off at L_max with the stop impact, or
    /// an unloading (`unloaded`, no impact); as the planar `lift_off`.
    fn lift_off(&mut self, rec: &mut HopRecord3d, unloaded: bool, ye: &State3d) {
        let te = self.st.t;
        rec.liftoff_minus = Transition3d { t: te, s: *ye };
        rec.t_stance = te - rec.touchdown.t;
        self.st.inputs.t_stance_prev = rec.t_stance;
        if unloaded {
            rec.unloaded = true;
        } else {
            self.st.s = stop_impact(&self.cfg, ye);
        }
        rec.liftoff_plus = Transition3d {
            t: te,
            s: self.st.s,
        };
        if !unloaded || ye[VEL + 1] > 0.0 {
            self.st.phase = Phase::Ascent;
            self.st.inputs.l_set = self.cfg.plant.l_max;
        } else {
            self.st.phase = Phase::Descent;
        }
        self.settle_stop();
    }

    /// The planar `plan_stance_time`: the last stance's duration plus k_ts_l times the
    /// setting's change (docs/model.md, Foot placement).
    fn plan_stance_time(&mut self, l_set: f64) {
        let g = &self.cfg.control;
        let inp = &mut self.st.inputs;
        if let (FootPlacement::Tuned, Some(prev)) = (g.placement, inp.l_set_prev) {
            inp.t_stance_prev = (inp.t_stance_prev + g.k_ts_l * (l_set - prev)).max(0.0);
        }
        inp.l_set_prev = Some(l_set);
    }

    /// Adds the apex speed errors along the commanded frame to the integral state, each
    /// clamped as the planar one (docs/model.md, Foot placement).
    fn integrate_speed_error(&mut self) {
        let g = &self.cfg.control;
        if g.k_i_xdot > 0.0 {
            let lim = g.x_f_i_clip / g.k_i_xdot;
            let inp = &mut self.st.inputs;
            let (e_f, e_l) = inp.frame();
            let v = get3(&self.st.s, VEL);
            let err = [v.dot(&e_f) - inp.v_d, v.dot(&e_l)];
            for (sum, e) in inp.err_sum.iter_mut().zip(err) {
                *sum = (*sum + e).clamp(-lim, lim);
            }
        }
    }
}

/// The tilt guard cos(tilt) - cos(fall_pitch): the body's up axis more than
/// `fall_pitch` from the vertical, without an inverse cosine (docs/model3d.md, Events).
#[inline]
fn tilt_margin(dynm: &Dynamics3d<'_>, s: &State3d) -> f64 {
    body_up(s).y - dynm.cos_fall
}
