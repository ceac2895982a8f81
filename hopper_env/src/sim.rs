//! The hybrid simulator: integrates one mode at a time, locates every transition as a
//! root of an event function on the dense output, applies the reset map and steps off
//! the guard.

use serde::{Deserialize, Serialize};

use crate::dynamics::{
    project_to_stop, stop_impact, touchdown_map, Dynamics, Forces, Kinematics, LoopInputs, Mode,
    State, FAST_COMPONENTS, PHI, PHID, STATE_DIM, STATE_NAMES, XD, XFD, Y, YD, YF, YFD,
};
use crate::integrator::stepper::{AcceptedStep, Interpolant, RkStepper, StepperState};
use crate::integrator::StepError;
use crate::params::{FootPlacement, SimConfig};
use crate::roots::illinois;

/// Flight is split at the apex: before it the setting is L_max, after it the action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Flight from an apex or lift-off up to the apex (setting L_max).
    Ascent,
    /// Flight from the apex down to touch-down (the hop's setting).
    Descent,
    /// Foot on the ground.
    Stance,
}

impl Phase {
    /// Every phase, in the order of its [`code`](Self::code).
    pub const ALL: [Phase; 3] = [Phase::Descent, Phase::Stance, Phase::Ascent];

    /// The phase's name in [`PATH_COLUMNS`]' phase column and in Python.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Descent => "descent",
            Self::Stance => "stance",
            Self::Ascent => "ascent",
        }
    }

    /// The phase's index in [`Phase::ALL`] (the last column of a recorded path).
    pub const fn code(self) -> u8 {
        match self {
            Self::Descent => 0,
            Self::Stance => 1,
            Self::Ascent => 2,
        }
    }
}

/// Why a hop ended the episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FailureReason {
    /// Hip below `fall_hip_height` or |pitch| above `fall_pitch`.
    Fall,
    /// Ground reaction outside the friction cone.
    Slip,
    /// Leg shorter than `l_bottom`.
    BottomOut,
    /// A state or derivative became NaN or infinite.
    NonFinite,
    /// Step size underflow, or a phase too long in time or steps.
    Integrator,
}

impl FailureReason {
    /// Every reason, in the order of this enum.
    pub const ALL: [FailureReason; 5] = [
        Self::Fall,
        Self::Slip,
        Self::BottomOut,
        Self::NonFinite,
        Self::Integrator,
    ];

    /// The reason's name in `info["failure"]`.
    pub const fn as_str(&self) -> &'static str {
        match self {
            Self::Fall => "fall",
            Self::Slip => "slip",
            Self::BottomOut => "bottom_out",
            Self::NonFinite => "non_finite",
            Self::Integrator => "integrator",
        }
    }
}

/// A failed hop: why, when and what.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// Why the hop failed.
    pub reason: FailureReason,
    /// Simulated time of the failure, s.
    pub t: f64,
    /// A readable account with the numbers.
    pub detail: String,
}

/// The transitions, each with an event function g that triggers when it falls through 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Event {
    Apex,
    TouchDown,
    StopEngage,
    StopRelease,
    LiftOff,
    Unload,
    Slip,
    BottomOut,
    FallHip,
    FallPitch,
}

impl Event {
    /// A failure, or an unloading, may already hold where a phase starts; the other
    /// guards start at (or rounding-close to) zero by their reset maps.
    pub(crate) fn can_hold_at_start(self) -> bool {
        matches!(
            self,
            Event::Slip | Event::BottomOut | Event::FallHip | Event::FallPitch | Event::Unload
        )
    }

    /// A step that starts on the far side of this guard, where a reset map leaves it
    /// by rounding (g0 <= 0), and ends beyond it by more than the stop's length
    /// tolerance: the guard was crossed inside the step, which a sign test of the
    /// step's ends cannot see. Only the stop engages this way: a free leg at lift-off
    /// or at the stop's release may leave the stop and come back within one step
    /// (docs/integrator.md, Event location).
    pub(crate) fn passed_from_guard(self, g0: f64, g1: f64) -> bool {
        matches!(self, Event::StopEngage) && g0 <= 0.0 && g1 < -STOP_LENGTH_TOL
    }
}

/// Most events one phase watches: the size of the per-step arrays of event values.
pub(crate) const MAX_EVENTS: usize = 6;

/// The events one phase watches, in a fixed-size array so that the event values need
/// no allocation. Built only by [`EventList::new`], which rejects a list longer than
/// [`MAX_EVENTS`] when the constants below are compiled.
#[derive(Clone, Copy, Debug)]
pub(crate) struct EventList {
    events: [Event; MAX_EVENTS],
    len: usize,
}

impl EventList {
    const fn new<const K: usize>(list: [Event; K]) -> Self {
        assert!(K <= MAX_EVENTS, "a phase watches at most MAX_EVENTS events");
        let mut events = [Event::Apex; MAX_EVENTS];
        let mut i = 0;
        while i < K {
            events[i] = list[i];
            i += 1;
        }
        Self { events, len: K }
    }

    pub(crate) fn as_slice(&self) -> &[Event] {
        &self.events[..self.len]
    }
}

/// Flight before the apex, leg free of the stop.
pub(crate) const ASCENT_FREE_EVENTS: EventList = EventList::new([
    Event::Apex,
    Event::TouchDown,
    Event::StopEngage,
    Event::BottomOut,
    Event::FallHip,
    Event::FallPitch,
]);
/// Flight before the apex, leg held at the stop.
pub(crate) const ASCENT_STOP_EVENTS: EventList = EventList::new([
    Event::Apex,
    Event::TouchDown,
    Event::StopRelease,
    Event::FallHip,
    Event::FallPitch,
]);
/// Flight after the apex, leg free of the stop.
pub(crate) const FLIGHT_FREE_EVENTS: EventList = EventList::new([
    Event::TouchDown,
    Event::StopEngage,
    Event::BottomOut,
    Event::FallHip,
    Event::FallPitch,
]);
/// Flight after the apex, leg held at the stop.
pub(crate) const FLIGHT_STOP_EVENTS: EventList = EventList::new([
    Event::TouchDown,
    Event::StopRelease,
    Event::FallHip,
    Event::FallPitch,
]);
pub(crate) const STANCE_EVENTS: EventList = EventList::new([
    Event::LiftOff,
    Event::Unload,
    Event::Slip,
    Event::BottomOut,
    Event::FallHip,
    Event::FallPitch,
]);

/// A leg within this of L_max counts as at the stop when the stop is settled, m.
pub(crate) const STOP_LENGTH_TOL: f64 = 1e-9;
/// A leg shortening faster than this is leaving the stop when it is settled, m/s.
pub(crate) const STOP_SPEED_TOL: f64 = 1e-12;
/// While the stop holds, a leg length this far from L_max after a step is projected
/// back onto it (integration drift), m.
pub(crate) const STOP_DRIFT_TOL: f64 = 1e-12;
/// Points of the interpolant searched for the rise of a guard function that starts a
/// phase at zero (`locate`).
const GUARD_START_SAMPLES: usize = 16;
/// Floor of the step length when the event tolerance is turned into a fraction of the
/// step (keeps the division finite), s.
pub(crate) const MIN_STEP_FOR_EVENT_TOL: f64 = 1e-300;
/// Root-finder evaluations allowed to locate one event inside one step.
const EVENT_MAX_ITER: u32 = 200;

/// State of the body at a transition, in the quantities of the paper's Table II.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TransitionState {
    /// Time, s.
    pub t: f64,
    /// Body c.m. x, m.
    pub x: f64,
    /// Body c.m. height, m.
    pub y: f64,
    /// Forward speed, m/s.
    pub xdot: f64,
    /// Vertical speed, m/s.
    pub ydot: f64,
    /// Pitch, rad.
    pub phi: f64,
    /// Pitch rate, rad/s.
    pub phidot: f64,
    /// Leg length L, m.
    pub l: f64,
    /// Leg angle theta from the +x axis, rad.
    pub theta: f64,
    /// Leg angular rate, rad/s.
    pub thetadot: f64,
}

impl TransitionState {
    fn of(cfg: &SimConfig, t: f64, s: &State) -> Self {
        let k = Kinematics::of(&cfg.plant, s);
        Self {
            t,
            x: s[0],
            y: s[Y],
            xdot: s[XD],
            ydot: s[YD],
            phi: s[PHI],
            phidot: s[PHID],
            l: k.l,
            theta: k.theta(),
            thetadot: k.thetadot,
        }
    }
}

/// What happened between two apexes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HopRecord {
    /// Apex at which the hop started.
    pub start: TransitionState,
    /// Touch-down (just before the foot stops; body rates are unchanged by it).
    pub touchdown: TransitionState,
    /// Lift-off just before the stop impact (`lo-`).
    pub liftoff_minus: TransitionState,
    /// Lift-off just after the stop impact (`lo+`).
    pub liftoff_plus: TransitionState,
    /// Apex at which the hop ended.
    pub apex: TransitionState,
    /// Apex to touch-down, s.
    pub t_descent: f64,
    /// Touch-down to lift-off, s.
    pub t_stance: f64,
    /// Lift-off to apex, s.
    pub t_ascent: f64,
    /// Foot kinetic energy lost at touch-down, J.
    pub touchdown_energy_loss: f64,
    /// Number of stance phases in the hop (more than 1 after an early unloading).
    pub stances: u32,
    /// The stance ended by unloading (foot left without a stop impact).
    pub unloaded: bool,
    /// Accepted integrator steps.
    pub accepted_steps: u32,
    /// Rejected integrator steps.
    pub rejected_steps: u32,
    /// Evaluations of the vector field by the integrator: stages, the dense output of
    /// the steps in which an event fired, the derivative at each phase start (not the
    /// event functions).
    pub f_evals: u32,
}

/// Simulator state that a snapshot must carry besides the configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimState {
    /// Simulated time, s.
    pub t: f64,
    /// State vector (see [`crate::dynamics::State`]).
    pub s: State,
    /// Current phase.
    pub phase: Phase,
    /// Whether the leg stop holds L = L_max (flight).
    pub stop_active: bool,
    /// Inputs of the low-level loops.
    pub inputs: LoopInputs,
    /// Method and step-size state of the integrator.
    pub integrator: StepperState,
}

/// Observer of accepted steps (for plotting the path of a hop); `()` ignores them.
pub trait StepObserver {
    /// Called with the state after every accepted step and at every event.
    fn on_step(&mut self, _t: f64, _s: &State, _phase: Phase) {}
}
impl StepObserver for () {}

/// Columns of a recorded path ([`PathRecorder::rows`]): time, the state, the phase code.
pub const PATH_DIM: usize = STATE_DIM + 2;
/// Names of the columns of a recorded path: "t" (s), [`STATE_NAMES`], "phase"
/// ([`Phase::code`]).
pub const PATH_COLUMNS: [&str; PATH_DIM] = {
    let mut out = [""; PATH_DIM];
    out[0] = "t";
    let mut i = 0;
    while i < STATE_DIM {
        out[i + 1] = STATE_NAMES[i];
        i += 1;
    }
    out[PATH_DIM - 1] = "phase";
    out
};

/// Collects the state after every accepted step and at every event (the event state
/// is recorded before its reset map, with the phase that ends there).
#[derive(Clone, Debug, Default)]
pub struct PathRecorder {
    /// `(t, state, phase)` in time order.
    pub points: Vec<(f64, State, Phase)>,
}

impl PathRecorder {
    /// The points as rows of [`PATH_COLUMNS`], flattened row by row.
    pub fn rows(&self) -> Vec<f64> {
        let mut flat = Vec::with_capacity(self.points.len() * PATH_DIM);
        for (t, s, phase) in &self.points {
            flat.push(*t);
            flat.extend(s.iter());
            flat.push(f64::from(phase.code()));
        }
        flat
    }
}
impl StepObserver for PathRecorder {
    fn on_step(&mut self, t: f64, s: &State, phase: Phase) {
        self.points.push((t, *s, phase));
    }
}

/// The hybrid simulator: configuration and state.
#[derive(Clone)]
pub struct Simulator {
    /// Parameters, gains and integrator options.
    pub cfg: SimConfig,
    /// The mutable state (what a snapshot saves).
    pub st: SimState,
}

impl Simulator {
    /// Body at rest at height `y0` with speed `xdot0`, level, the leg vertical at L_max.
    pub fn new(cfg: SimConfig, y0: f64, xdot0: f64, t_stance_prev: f64) -> Self {
        let p = &cfg.plant;
        let mut s = State::zeros();
        s[Y] = y0;
        s[XD] = xdot0;
        s[YF] = y0 - p.d_hip - p.l_max;
        s[XFD] = xdot0;
        let integ = StepperState::new(
            cfg.integrator.method,
            &cfg.integrator.stepper_options(&FAST_COMPONENTS),
        );
        let st = SimState {
            t: 0.0,
            s,
            phase: Phase::Ascent,
            stop_active: true,
            inputs: LoopInputs {
                l_set: p.l_max,
                xdot_d: 0.0,
                t_stance_prev,
                xdot_err_sum: 0.0,
                l_set_prev: None,
            },
            integrator: integ,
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

    fn dynamics(&self) -> Dynamics<'_> {
        Dynamics {
            plant: &self.cfg.plant,
            gains: &self.cfg.control,
            mode: self.mode(),
            inputs: self.st.inputs,
        }
    }

    /// Sets the stop from the sign of the free axial acceleration at L = L_max.
    fn settle_stop(&mut self) {
        let p = &self.cfg.plant;
        let k = Kinematics::of(p, &self.st.s);
        if k.l < p.l_max - STOP_LENGTH_TOL || k.ldot < -STOP_SPEED_TOL {
            self.st.stop_active = false;
            return;
        }
        let probe = Dynamics {
            plant: p,
            gains: &self.cfg.control,
            mode: Mode::Flight { stop: false },
            inputs: self.st.inputs,
        };
        let (_, forces) = probe.eval(&self.st.s);
        self.st.stop_active = forces.lddot_free >= 0.0;
    }

    /// Event function at `s`, with only as much of the model evaluated as the event
    /// needs: the root finder calls this several times an event (docs/integrator.md,
    /// Root finding), and only three events need the forces. The values equal those of
    /// [`Self::event_from`] on a full evaluation bit for bit, since `eval` takes `l` and
    /// `hip_y` from the same [`Kinematics::of`].
    fn event_value(&self, dynm: &Dynamics<'_>, ev: Event, s: &State) -> f64 {
        let p = &self.cfg.plant;
        match ev {
            Event::Apex => s[YD],
            Event::TouchDown => s[YF],
            Event::FallPitch => p.fall_pitch - s[PHI].abs(),
            Event::StopEngage | Event::LiftOff | Event::BottomOut | Event::FallHip => {
                let k = Kinematics::of(p, s);
                match ev {
                    Event::BottomOut => k.l - p.l_bottom,
                    Event::FallHip => k.hip.y - p.fall_hip_height,
                    _ => p.l_max - k.l,
                }
            }
            Event::StopRelease | Event::Unload | Event::Slip => {
                Self::event_from(p, ev, s, &dynm.eval(s).1)
            }
        }
    }

    /// Event function from a state and the forces already evaluated there.
    #[inline]
    fn event_from(p: &crate::params::PlantParams, ev: Event, s: &State, fr: &Forces) -> f64 {
        match ev {
            Event::Apex => s[YD],
            Event::TouchDown => s[YF],
            Event::StopEngage | Event::LiftOff => p.l_max - fr.l,
            Event::StopRelease => fr.lddot_free,
            Event::Unload => fr.ground.y,
            Event::Slip => p.mu_ground * fr.ground.y - fr.ground.x.abs(),
            Event::BottomOut => fr.l - p.l_bottom,
            Event::FallHip => fr.hip_y - p.fall_hip_height,
            Event::FallPitch => p.fall_pitch - s[PHI].abs(),
        }
    }

    fn events(&self) -> &'static [Event] {
        event_list(self.st.phase, self.st.stop_active)
    }

    /// Root of event `ev` inside `step`, where g(theta = 0) >= 0 and g(1) <= 0; returns
    /// the fraction on the far side of the guard.
    fn locate<D: Interpolant<STATE_DIM>>(
        &self,
        dynm: &Dynamics<'_>,
        ev: Event,
        (dense, h): (&D, f64),
        g0: f64,
        g1: f64,
    ) -> f64 {
        let value = |th: f64| self.event_value(dynm, ev, &dense.at_fraction(th));
        locate_root(ev, h, self.cfg.integrator.event_tol, g0, g1, value)
    }

    /// Integrates the current mode until one of its events, returning it with the state
    /// on the far side of the guard.
    fn run_phase<O: StepObserver>(
        &mut self,
        rec: &mut HopRecord,
        transitions: u32,
        obs: &mut O,
    ) -> Result<(Event, f64, State), Failure> {
        match self.st.integrator {
            StepperState::Dopri5(integ) => self.run_phase_with(integ, rec, transitions, obs),
            StepperState::Dop853(integ) => self.run_phase_with(integ, rec, transitions, obs),
            StepperState::Rodas5p(integ) => self.run_phase_with(integ, rec, transitions, obs),
        }
    }

    /// [`Self::run_phase`] with the stepper `integ` (one copy of this loop per method).
    #[inline]
    fn run_phase_with<M: RkStepper<STATE_DIM>, O: StepObserver>(
        &mut self,
        mut integ: M,
        rec: &mut HopRecord,
        transitions: u32,
        obs: &mut O,
    ) -> Result<(Event, f64, State), Failure> {
        let events = self.events();
        let dynm = self.dynamics();
        let mut g_prev = [0.0f64; MAX_EVENTS];
        if let Some(ev) = self.start_values(&dynm, events, &mut g_prev) {
            return Ok((ev, self.st.t, self.st.s));
        }
        // The last evaluation of an accepted step is at its end point (FSAL), so the
        // cell then holds the forces there and the event functions need no new one.
        let last_forces = std::cell::Cell::new(None::<Forces>);
        let evals = std::cell::Cell::new(0u32);
        let f = |_t: f64, y: &State| {
            let (d, fr) = dynm.eval(y);
            last_forces.set(Some(fr));
            evals.set(evals.get() + 1);
            d
        };
        let t_start = self.st.t;
        let mut steps = 0u32;
        let mut t = self.st.t;
        let mut y = self.st.s;
        let mut f0 = f(t, &y);
        let out = loop {
            if let Err(e) = self.check_finite(t, &y, &f0) {
                break Err(e);
            }
            let (step, rejected) = match integ.step(&f, t, &y, &f0) {
                Ok(r) => r,
                Err(e) => break Err(self.step_failure(e)),
            };
            steps += 1 + rejected;
            rec.accepted_steps += 1;
            rec.rejected_steps += rejected;
            let y1 = *step.end_state();
            let fr1 = last_forces.get().unwrap_or_else(|| dynm.eval(&y1).1);
            let mut g_new = [0.0f64; MAX_EVENTS];
            let first =
                self.first_crossing::<M, _>(&dynm, events, &step, &f, &fr1, &g_prev, &mut g_new);
            if let Some((ev, th, ye)) = first {
                let te = step.start() + th * step.size();
                self.st.integrator = integ.into_state();
                obs.on_step(te, &ye, self.st.phase);
                break Ok((ev, te, ye));
            }
            t = step.start() + step.size();
            y = y1;
            f0 = *step.end_derivative();
            g_prev = g_new;
            if let Mode::Flight { stop: true } = dynm.mode {
                if (fr1.l - self.cfg.plant.l_max).abs() > STOP_DRIFT_TOL {
                    y = project_to_stop(&self.cfg.plant, &y);
                    f0 = f(t, &y);
                }
            }
            obs.on_step(t, &y, self.st.phase);
            if let Err(e) = self
                .check_phase_limits(t, t - t_start, steps)
                .and_then(|()| self.check_hop_budget(t, rec, transitions))
            {
                break Err(e);
            }
        };
        rec.f_evals += evals.get();
        out
    }

    /// Event values at the start of a phase, into `g`; returns an event that already
    /// holds there (see [`Event::can_hold_at_start`]).
    fn start_values(
        &self,
        dynm: &Dynamics<'_>,
        events: &[Event],
        g: &mut [f64; MAX_EVENTS],
    ) -> Option<Event> {
        for (i, ev) in events.iter().enumerate() {
            g[i] = self.event_value(dynm, *ev, &self.st.s);
            if ev.can_hold_at_start() && g[i] < 0.0 {
                return Some(*ev);
            }
        }
        None
    }

    /// Earliest event whose function fell through zero in `step`, with the fraction of
    /// the step where it did and the state there; `g_new` receives the values at the
    /// step's end, where the forces are `fr1`. The interpolant is built (with `f`, for
    /// a method whose dense output needs more stages) only when an event fired.
    #[allow(clippy::too_many_arguments)]
    fn first_crossing<M: RkStepper<STATE_DIM>, F>(
        &self,
        dynm: &Dynamics<'_>,
        events: &[Event],
        step: &M::Step,
        f: &F,
        fr1: &Forces,
        g_prev: &[f64; MAX_EVENTS],
        g_new: &mut [f64; MAX_EVENTS],
    ) -> Option<(Event, f64, State)>
    where
        F: Fn(f64, &State) -> State,
    {
        let mut best: Option<(Event, f64)> = None;
        let mut dense: Option<M::Dense> = None;
        for (i, ev) in events.iter().enumerate() {
            let g1 = Self::event_from(&self.cfg.plant, *ev, step.end_state(), fr1);
            g_new[i] = g1;
            let g0 = g_prev[i];
            if crossed(*ev, g0, g1) {
                let d = dense.get_or_insert_with(|| M::dense(step, f));
                let th = self.locate(dynm, *ev, (&*d, step.size()), g0, g1);
                if best.is_none_or(|(_, tb)| th < tb) {
                    best = Some((*ev, th));
                }
            }
        }
        let (ev, th) = best?;
        dense.map(|d| (ev, th, d.at_fraction(th)))
    }

    fn check_finite(&self, t: f64, y: &State, f0: &State) -> Result<(), Failure> {
        if y.iter().all(|v| v.is_finite()) && f0.iter().all(|v| v.is_finite()) {
            return Ok(());
        }
        Err(Failure {
            reason: FailureReason::NonFinite,
            t,
            detail: format!("non-finite state in phase {:?}", self.st.phase),
        })
    }

    fn step_failure(&self, e: StepError) -> Failure {
        step_failure(e, self.st.phase)
    }

    /// The hang guards: a phase that has lasted `elapsed` (s) or taken `steps` steps
    /// beyond the integrator options' limits is a failure at `t`.
    fn check_phase_limits(&self, t: f64, elapsed: f64, steps: u32) -> Result<(), Failure> {
        check_phase_limits(&self.cfg.integrator, self.st.phase, t, elapsed, steps)
    }

    /// The work budget of a hop (see docs/integrator.md, Limits).
    fn check_hop_budget(&self, t: f64, rec: &HopRecord, transitions: u32) -> Result<(), Failure> {
        let steps = (rec.accepted_steps, rec.rejected_steps);
        check_hop_budget(&self.cfg.integrator, self.st.phase, t, steps, transitions)
    }

    /// Applies the setting `l_set` at the current apex and integrates to the next apex.
    /// `rec` is filled as the hop goes, so it describes the partial hop on failure.
    pub fn hop<O: StepObserver>(
        &mut self,
        l_set: f64,
        rec: &mut HopRecord,
        obs: &mut O,
    ) -> Result<(), Failure> {
        *rec = HopRecord {
            start: TransitionState::of(&self.cfg, self.st.t, &self.st.s),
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
            self.check_hop_budget(self.st.t, rec, transitions)?;
            let t_phase = self.st.t;
            let (ev, te, ye) = self.run_phase(rec, transitions, obs)?;
            self.st.t = te;
            self.st.s = ye;
            match ev {
                Event::Apex => {
                    rec.apex = TransitionState::of(&self.cfg, te, &ye);
                    rec.t_ascent = te - rec.liftoff_minus.t;
                    self.integrate_speed_error();
                    return Ok(());
                }
                Event::TouchDown => self.touch_down(rec, te - t_hop, &ye),
                Event::LiftOff | Event::Unload => self.lift_off(rec, ev == Event::Unload, &ye),
                Event::StopEngage => {
                    // A leg at rest on the stop when the phase began that still went out
                    // past it within the step (`Event::passed_from_guard`) presses on
                    // it: the stop holds, whatever the free acceleration at this one
                    // instant says (it grazes zero when the setting is L_max); settling
                    // by that sign would release the leg again here, in zero time.
                    let grazing = te == t_phase
                        && Kinematics::of(&self.cfg.plant, &ye).ldot <= STOP_SPEED_TOL;
                    self.st.s = stop_impact(&self.cfg.plant, &ye);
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

    /// Touch-down at the current time with the pre-impact state `ye`, after a descent
    /// of `t_descent` (s): the foot stops and stance begins.
    fn touch_down(&mut self, rec: &mut HopRecord, t_descent: f64, ye: &State) {
        let p = &self.cfg.plant;
        rec.touchdown = TransitionState::of(&self.cfg, self.st.t, ye);
        rec.touchdown_energy_loss = 0.5 * p.m_u * (ye[XFD] * ye[XFD] + ye[YFD] * ye[YFD]);
        rec.t_descent = t_descent;
        self.st.s = touchdown_map(ye);
        self.st.phase = Phase::Stance;
        rec.stances += 1;
    }

    /// End of stance at the current time with the state `ye`: a lift-off at L_max
    /// (with the stop impact), or an unloading (`unloaded`, no impact).
    fn lift_off(&mut self, rec: &mut HopRecord, unloaded: bool, ye: &State) {
        let p = &self.cfg.plant;
        let te = self.st.t;
        rec.liftoff_minus = TransitionState::of(&self.cfg, te, ye);
        rec.t_stance = te - rec.touchdown.t;
        self.st.inputs.t_stance_prev = rec.t_stance;
        if unloaded {
            rec.unloaded = true;
        } else {
            self.st.s = stop_impact(p, ye);
        }
        rec.liftoff_plus = TransitionState::of(&self.cfg, te, &self.st.s);
        if !unloaded || ye[YD] > 0.0 {
            // Rising after stance: the setting returns to L_max until the apex.
            self.st.phase = Phase::Ascent;
            self.st.inputs.l_set = p.l_max;
        } else {
            // Unloaded while still falling: the hop's setting still holds.
            self.st.phase = Phase::Descent;
        }
        self.settle_stop();
    }

    /// The stance time the neutral point plans with for the coming touch-down: the last
    /// stance's, plus k_ts_l times the setting's change from the previous hop (a longer
    /// setting lengthens the stance; docs/model.md, Foot placement). Lift-off puts the
    /// measured duration back.
    fn plan_stance_time(&mut self, l_set: f64) {
        let g = &self.cfg.control;
        let inp = &mut self.st.inputs;
        if let (FootPlacement::Tuned, Some(prev)) = (g.placement, inp.l_set_prev) {
            inp.t_stance_prev = (inp.t_stance_prev + g.k_ts_l * (l_set - prev)).max(0.0);
        }
        inp.l_set_prev = Some(l_set);
    }

    /// Adds the hop's speed error at its apex to the foot placement's integral state,
    /// clamped so that its offset k_i_xdot * sum stays within `x_f_i_clip` (anti-windup;
    /// see docs/model.md, Foot placement). With k_i_xdot = 0 the state stays 0.
    fn integrate_speed_error(&mut self) {
        let g = &self.cfg.control;
        if g.k_i_xdot > 0.0 {
            let lim = g.x_f_i_clip / g.k_i_xdot;
            let inp = &mut self.st.inputs;
            inp.xdot_err_sum = (inp.xdot_err_sum + self.st.s[XD] - inp.xdot_d).clamp(-lim, lim);
        }
    }

    /// Leg angle of the current state (rad).
    pub fn theta(&self) -> f64 {
        Kinematics::of(&self.cfg.plant, &self.st.s).theta()
    }
}

/// The events watched in `phase` with the stop flag `stop` (docs/model.md, Events);
/// shared with the 3-D plant (docs/model3d.md, Events).
pub(crate) fn event_list(phase: Phase, stop: bool) -> &'static [Event] {
    let list = match (phase, stop) {
        (Phase::Stance, _) => &STANCE_EVENTS,
        (Phase::Ascent, false) => &ASCENT_FREE_EVENTS,
        (Phase::Ascent, true) => &ASCENT_STOP_EVENTS,
        (_, false) => &FLIGHT_FREE_EVENTS,
        (_, true) => &FLIGHT_STOP_EVENTS,
    };
    list.as_slice()
}

/// Whether event `ev` fired in a step where its function went from `g0` to `g1`: it
/// fell through zero, or left an exact zero downwards, or passed its guard within the
/// step ([`Event::passed_from_guard`]).
#[inline]
pub(crate) fn crossed(ev: Event, g0: f64, g1: f64) -> bool {
    (g0 > 0.0 && g1 <= 0.0) || (g0 == 0.0 && g1 < 0.0) || ev.passed_from_guard(g0, g1)
}

/// Root of event `ev` inside a step of length `h` whose event function is `value` of
/// the step fraction, where g(0) = `g0` >= 0 and g(1) = `g1` <= 0, to `event_tol`
/// seconds; returns the fraction on the far side of the guard.
pub(crate) fn locate_root(
    ev: Event,
    h: f64,
    event_tol: f64,
    g0: f64,
    g1: f64,
    value: impl Fn(f64) -> f64,
) -> f64 {
    let tol = event_tol / h.max(MIN_STEP_FOR_EVENT_TOL);
    let mut bracket = ((0.0, 1.0), (g0, g1));
    if ev.passed_from_guard(g0, g1) {
        // Either the function rose and fell back within the step (the leg left its
        // stop and came back to it), and the crossing is the first fall after the
        // rise; or it never rose, and the stop engages at the start (see the
        // `StopEngage` arm of `Simulator::hop` for a leg that was at rest on it).
        let mut rise = None;
        let mut found = None;
        for k in 1..GUARD_START_SAMPLES {
            let th = k as f64 / GUARD_START_SAMPLES as f64;
            let g = value(th);
            if g > 0.0 {
                rise = Some((th, g));
            } else if let Some(r) = rise {
                found = Some((r, (th, g)));
                break;
            }
        }
        match (found, rise) {
            (Some(((a, fa), (b, fb))), _) => bracket = ((a, b), (fa, fb)),
            (None, Some((a, fa))) => bracket = ((a, 1.0), (fa, g1)),
            (None, None) => return 0.0,
        }
    }
    let g = |th: f64| Ok::<f64, std::convert::Infallible>(value(th));
    match illinois(g, bracket.0, bracket.1, tol, 0.0, EVENT_MAX_ITER) {
        Ok(root) => root.b,
        Err(never) => match never {},
    }
}

/// The failure a failure event `ev` (slip, bottom-out, a fall) located at `te` ends
/// the hop with.
pub(crate) fn event_failure(ev: Event, te: f64) -> Failure {
    let reason = match ev {
        Event::Slip => FailureReason::Slip,
        Event::BottomOut => FailureReason::BottomOut,
        _ => FailureReason::Fall,
    };
    Failure {
        reason,
        t: te,
        detail: format!("{ev:?} at t = {te:.6} s"),
    }
}

/// The failure for a step the integrator could not take in `phase`.
pub(crate) fn step_failure(e: StepError, phase: Phase) -> Failure {
    match e {
        StepError::Underflow { t, h } => Failure {
            reason: FailureReason::Integrator,
            t,
            detail: format!("step size underflow (h = {h:e} s) in {phase:?}"),
        },
        StepError::NonFinite { t } => Failure {
            reason: FailureReason::NonFinite,
            t,
            detail: format!("non-finite derivative in {phase:?}"),
        },
    }
}

/// The hang guards: a phase that has lasted `elapsed` (s) or taken `steps` steps
/// beyond the limits of `opts` is a failure at `t`.
pub(crate) fn check_phase_limits(
    opts: &crate::integrator::IntegratorOptions,
    phase: Phase,
    t: f64,
    elapsed: f64,
    steps: u32,
) -> Result<(), Failure> {
    if elapsed > opts.max_phase_time || steps > opts.max_phase_steps {
        return Err(Failure {
            reason: FailureReason::Integrator,
            t,
            detail: format!("phase {phase:?} exceeded its limits ({elapsed:.3} s, {steps} steps)"),
        });
    }
    Ok(())
}

/// The work budget of a hop: `(accepted, rejected)` steps and `transitions` beyond
/// `max_hop_steps` are a failure at `t` (see docs/integrator.md, Limits).
pub(crate) fn check_hop_budget(
    opts: &crate::integrator::IntegratorOptions,
    phase: Phase,
    t: f64,
    (accepted, rejected): (u32, u32),
    transitions: u32,
) -> Result<(), Failure> {
    let max = opts.max_hop_steps;
    let work = u64::from(accepted) + u64::from(rejected) + u64::from(transitions);
    if work > u64::from(max) {
        return Err(Failure {
            reason: FailureReason::Integrator,
            t,
            detail: format!(
                "hop exceeded its work budget: {accepted} accepted + {rejected} rejected steps + \
                 {transitions} transitions > max_hop_steps = {max} (phase {phase:?})"
            ),
        });
    }
    Ok(())
}

/// Nominal stance duration for the virtual lift-off before the first hop, s.
pub const NOMINAL_STANCE_TIME: f64 = 0.15;
