//! N environments stepped together on worker threads, with Gymnasium's next-step
//! autoreset: a sub-environment whose episode ended in one step is reset in the next,
//! which returns its first observation with reward 0 and no flags. One implementation,
//! [`VecEnv`], serves both plants through [`VecMember`]: the planar [`HopperEnv`]
//! ([`VecHopperEnv`], here) and the 3-D environment
//! ([`crate::plant3d::VecHopperEnv3d`], in its own module).

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::action::{no_base, BaseFactory, BasePolicy};
use crate::env::{EnvOptions, EnvState, HopperEnv, Status, StepInfo, StepResult};
use crate::error::HopperError;
use crate::observation::Observation;
use crate::scenario::Scenario;
use crate::sim::PathRecorder;
use crate::strict_json::from_str_named;
use crate::worker_pool::{StealQueues, WorkerPool};
use std::sync::{Arc, Mutex};

/// An environment that [`VecEnv`] can hold. A method named as one of the
/// environment's own calls it.
pub trait VecMember: Clone + Send + 'static {
    /// Its snapshot.
    type State: Serialize + DeserializeOwned;
    /// What one sub-environment produced in a step.
    type Output: Clone + Default + Send + 'static;
    /// What a slot records of its last hop (`()` for an environment that records
    /// nothing).
    type Path: Default + Send + 'static;
    /// The vector environment's JSON form: the pickled fields in their order.
    type Json: Serialize
        + DeserializeOwned
        + From<VecJson<Self::State>>
        + Into<VecJson<Self::State>>;

    /// An environment for `scenario` with `options` and the residual mode's `base`.
    fn from_parts(
        scenario: Scenario,
        options: EnvOptions,
        base: Option<Box<dyn BasePolicy>>,
    ) -> Result<Self, HopperError>;
    /// Its scenario.
    fn scenario(&self) -> &Scenario;
    /// Its options.
    fn options(&self) -> &EnvOptions;
    /// Name of the residual mode's base policy.
    fn residual_base(&self) -> Option<&str>;
    /// Where its episode stands.
    fn status(&self) -> &Status;
    /// Hops in an episode.
    fn max_hops(&self) -> u32;
    /// Its snapshot.
    fn snapshot(&self) -> Self::State;
    /// Continues from `state`.
    fn restore(&mut self, state: &Self::State) -> Result<(), HopperError>;
    /// Starts an episode; `seed` re-seeds the RNG, `None` continues its stream.
    fn reset_seeded(&mut self, seed: Option<u64>);
    /// Resets, continuing the RNG stream; the output of the step that did it.
    fn autoreset(&mut self) -> Self::Output;
    /// Whether `action` maps to a setting at the current apex.
    fn check_action(&self, action: f64) -> Result<(), HopperError>;
    /// One hop, recording it into `path` when given; its output and whether the
    /// episode ended.
    fn step_output(
        &mut self,
        action: f64,
        path: Option<&mut Self::Path>,
    ) -> Result<(Self::Output, bool), HopperError>;
    /// Forgets the recorded hop.
    fn clear_path(path: &mut Self::Path);
}

/// One sub-environment with the path of its last hop.
pub struct VecSlot<M: VecMember> {
    /// The environment.
    pub env: M,
    /// Accepted integrator states of the last hop, from its starting apex (when
    /// recording).
    pub path: M::Path,
    /// The episode ended in the previous step: the next step resets it.
    pub pending_reset: bool,
}

/// A planar sub-environment.
pub type Slot = VecSlot<HopperEnv>;

/// What one planar sub-environment produced in a step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SlotOutput {
    /// Observation after the step (the reset one after an autoreset).
    pub obs: Observation,
    /// Reward of the hop (0 after an autoreset).
    pub reward: f64,
    /// The episode ended by a failure.
    pub terminated: bool,
    /// The episode reached its hop limit.
    pub truncated: bool,
    /// Reset in this step (next-step autoreset); `info` is then the default.
    pub autoreset: bool,
    /// Per-hop information.
    pub info: StepInfo,
}

/// A sub-environment handed to a thread for one step: its index, itself, its action.
type Job<M> = (usize, Box<VecSlot<M>>, f64);
/// A stepped sub-environment with its index and output.
type Stepped<M> = (usize, Box<VecSlot<M>>, <M as VecMember>::Output);

/// The work of one threaded step, kept from step to step so that a step allocates
/// nothing: each thread's share of the sub-environments, and what came back.
struct Shares<M: VecMember> {
    todo: StealQueues<Job<M>>,
    done: Mutex<Vec<Stepped<M>>>,
}

/// Sub-environments of one scenario stepped together, in threads.
pub struct VecEnv<M: VecMember> {
    /// Boxed, so that handing one to a thread and back moves a pointer (a planar
    /// `Slot` is about 1.8 kB).
    #[allow(clippy::vec_box)]
    slots: Vec<Box<VecSlot<M>>>,
    outs: Vec<M::Output>,
    threads: usize,
    record_path: bool,
    /// Threads beyond the caller's, kept from step to step.
    pool: WorkerPool<()>,
    shares: Arc<Shares<M>>,
    /// The stepped sub-environments with their indices, to be put back in order.
    order: Vec<(usize, Box<VecSlot<M>>)>,
}

/// Planar sub-environments stepped together.
pub type VecHopperEnv = VecEnv<HopperEnv>;

/// One hop, recording the path (starting at the current apex) when asked.
pub fn step_recording(
    env: &mut HopperEnv,
    action: f64,
    path: Option<&mut PathRecorder>,
) -> Result<StepResult, HopperError> {
    match path {
        None => env.step(action),
        Some(path) => {
            let mut rec = PathRecorder::default();
            let st = &env.simulator().st;
            rec.points.push((st.t, st.s, st.phase));
            let r = env.step_observed(action, &mut rec)?;
            *path = rec;
            Ok(r)
        }
    }
}

impl VecMember for HopperEnv {
    type State = EnvState;
    type Output = SlotOutput;
    type Path = PathRecorder;
    type Json = VecJson<EnvState>;

    fn from_parts(
        scenario: Scenario,
        options: EnvOptions,
        base: Option<Box<dyn BasePolicy>>,
    ) -> Result<Self, HopperError> {
        Self::with_options(scenario, options, base)
    }
    fn scenario(&self) -> &Scenario {
        HopperEnv::scenario(self)
    }
    fn options(&self) -> &EnvOptions {
        HopperEnv::options(self)
    }
    fn residual_base(&self) -> Option<&str> {
        HopperEnv::residual_base(self)
    }
    fn status(&self) -> &Status {
        HopperEnv::status(self)
    }
    fn max_hops(&self) -> u32 {
        HopperEnv::max_hops(self)
    }
    fn snapshot(&self) -> EnvState {
        HopperEnv::snapshot(self)
    }
    fn restore(&mut self, state: &EnvState) -> Result<(), HopperError> {
        HopperEnv::restore(self, state)
    }
    fn reset_seeded(&mut self, seed: Option<u64>) {
        self.reset(seed);
    }
    fn autoreset(&mut self) -> SlotOutput {
        SlotOutput {
            obs: self.reset(None),
            autoreset: true,
            ..Default::default()
        }
    }
    fn check_action(&self, action: f64) -> Result<(), HopperError> {
        self.action_to_setting(action).map(|_| ())
    }
    fn step_output(
        &mut self,
        action: f64,
        path: Option<&mut PathRecorder>,
    ) -> Result<(SlotOutput, bool), HopperError> {
        let r = step_recording(self, action, path)?;
        let out = SlotOutput {
            obs: r.obs,
            reward: r.reward,
            terminated: r.terminated,
            truncated: r.truncated,
            autoreset: false,
            info: r.info,
        };
        Ok((out, r.terminated || r.truncated))
    }
    fn clear_path(path: &mut PathRecorder) {
        path.points.clear();
    }
}

fn step_slot<M: VecMember>(slot: &mut VecSlot<M>, action: f64, record: bool, out: &mut M::Output) {
    if slot.pending_reset {
        *out = slot.env.autoreset();
        M::clear_path(&mut slot.path);
        slot.pending_reset = false;
        return;
    }
    let path = if record { Some(&mut slot.path) } else { None };
    // The actions were validated before any slot was stepped, so this cannot fail.
    if let Ok((o, ended)) = slot.env.step_output(action, path) {
        slot.pending_reset = ended;
        *out = o;
    }
}

fn ended(status: &Status) -> bool {
    matches!(status, Status::Terminated(_) | Status::Truncated)
}

/// Most sub-environments a vector environment holds.
pub const MAX_ENVS: usize = 1_000_000;
/// Most per-hop targets all sub-environments hold together (`num_envs` x hops), 16
/// bytes each on the planar plant (24 on the 3-D one): the vector environment's memory
/// stays under about 1 GB (1.2 GB).
pub const MAX_VEC_TARGETS: u64 = 50_000_000;

/// The serialised vector environment (for pickling): one scenario, each slot's state.
/// The planar form; another member's [`VecMember::Json`] converts to and from it.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VecJson<S> {
    /// The scenario of every sub-environment.
    pub scenario: Scenario,
    /// Their options.
    pub options: EnvOptions,
    /// Name of the residual mode's base policy.
    pub residual_base: Option<String>,
    /// Threads used to step.
    pub threads: usize,
    /// Whether the hop paths are recorded.
    pub record_path: bool,
    /// Each sub-environment's snapshot.
    pub states: Vec<S>,
    /// Each sub-environment's pending autoreset.
    pub pending_reset: Vec<bool>,
}

/// The thread count `threads = 0` stands for: one per core this process may use, not
/// per core of the machine. `available_parallelism` gives, on Linux, the CPUs of the
/// process's affinity mask (`sched_getaffinity`, as `taskset` or a container's cpuset
/// set it), capped by a cgroup v1 or v2 CPU quota (quota over period, at least 1);
/// elsewhere the cores the system reports. 1 when it cannot tell.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl<M: VecMember> VecEnv<M> {
    /// `num_envs` copies of `proto`; `threads = 0` uses [`default_threads`].
    pub(crate) fn build(
        proto: &M,
        num_envs: usize,
        threads: usize,
        record_path: bool,
    ) -> Result<Self, HopperError> {
        if !(1..=MAX_ENVS).contains(&num_envs) {
            return Err(HopperError::OutOfRange {
                field: "num_envs".into(),
                value: num_envs as f64,
                lo: 1.0,
                hi: MAX_ENVS as f64,
            });
        }
        let targets = num_envs as u64 * u64::from(proto.max_hops());
        if targets > MAX_VEC_TARGETS {
            return Err(HopperError::Invalid {
                field: "num_envs".into(),
                message: format!(
                    "{num_envs} environments x {} hops = {targets} targets; allowed at most \
                     {MAX_VEC_TARGETS} (MAX_VEC_TARGETS)",
                    proto.max_hops()
                ),
            });
        }
        let threads = if threads == 0 {
            default_threads()
        } else {
            threads
        }
        .clamp(1, num_envs);
        let slots = (0..num_envs)
            .map(|_| {
                Box::new(VecSlot {
                    env: proto.clone(),
                    path: M::Path::default(),
                    pending_reset: false,
                })
            })
            .collect();
        Ok(Self {
            slots,
            outs: vec![M::Output::default(); num_envs],
            threads,
            record_path,
            pool: WorkerPool::default(),
            shares: Arc::new(Shares {
                todo: StealQueues::new(threads, num_envs.div_ceil(threads)),
                done: Mutex::new(Vec::with_capacity(num_envs)),
            }),
            order: Vec::with_capacity(num_envs),
        })
    }

    /// Number of sub-environments.
    pub fn len(&self) -> usize {
        self.slots.len()
    }
    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
    /// Threads used to step.
    pub fn threads(&self) -> usize {
        self.threads
    }
    /// Whether the hop paths are recorded.
    pub fn record_path(&self) -> bool {
        self.record_path
    }
    /// The sub-environments, in order.
    pub fn slots(&self) -> impl ExactSizeIterator<Item = &VecSlot<M>> {
        self.slots.iter().map(|s| &**s)
    }
    /// Sub-environment `index`, if there is one.
    pub fn slot(&self, index: usize) -> Option<&VecSlot<M>> {
        self.slots.get(index).map(|s| &**s)
    }
    /// The first sub-environment (all share scenario, configuration and options).
    pub fn first(&self) -> &M {
        &self.slots[0].env
    }

    /// Resets the sub-environments where `mask` is true, each with its seed (`None`
    /// continues its RNG stream).
    pub fn reset(&mut self, seeds: &[Option<u64>], mask: &[bool]) -> Result<(), HopperError> {
        let n = self.slots.len();
        for (field, len) in [("seeds", seeds.len()), ("mask", mask.len())] {
            if len != n {
                return Err(HopperError::Invalid {
                    field: field.into(),
                    message: format!("needs one entry per sub-environment ({n}), got {len}"),
                });
            }
        }
        for ((slot, seed), &reset) in self.slots.iter_mut().zip(seeds).zip(mask) {
            if reset {
                slot.env.reset_seeded(*seed);
                M::clear_path(&mut slot.path);
                slot.pending_reset = false;
            }
        }
        Ok(())
    }

    /// Restores sub-environment `index`; a snapshot of an ended episode is reset on the
    /// next step, as after a step that ended it.
    pub fn restore(&mut self, index: usize, state: &M::State) -> Result<(), HopperError> {
        let n = self.slots.len();
        let slot = self
            .slots
            .get_mut(index)
            .ok_or_else(|| HopperError::Invalid {
                field: "index".into(),
                message: format!("{index} is out of range for {n} environments"),
            })?;
        slot.env.restore(state)?;
        M::clear_path(&mut slot.path);
        slot.pending_reset = ended(slot.env.status());
        Ok(())
    }

    /// The whole vector environment as JSON: the scenario, options and base policy
    /// name once, each slot's state and pending reset (not N copies of the scenario,
    /// not the recorded paths).
    pub fn to_json(&self) -> String {
        let first = self.first();
        let json = VecJson {
            scenario: first.scenario().clone(),
            options: *first.options(),
            residual_base: first.residual_base().map(str::to_string),
            threads: self.threads,
            record_path: self.record_path,
            states: self.slots.iter().map(|s| s.env.snapshot()).collect(),
            pending_reset: self.slots.iter().map(|s| s.pending_reset).collect(),
        };
        serde_json::to_string(&M::Json::from(json)).expect("vector environment serialises")
    }

    /// A vector environment from [`VecEnv::to_json`]; every state is validated. Not
    /// the residual mode: see [`VecEnv::from_json_with`].
    pub fn from_json(text: &str) -> Result<Self, HopperError> {
        Self::from_json_with(text, &no_base)
    }

    /// [`VecEnv::from_json`], the base policy built by `make_base`.
    pub fn from_json_with(text: &str, make_base: BaseFactory<'_>) -> Result<Self, HopperError> {
        let v: VecJson<M::State> = from_str_named::<M::Json>(text)
            .map_err(HopperError::BadSnapshot)?
            .into();
        if v.pending_reset.len() != v.states.len() {
            return Err(HopperError::BadSnapshot(format!(
                "{} states but {} pending_reset flags",
                v.states.len(),
                v.pending_reset.len()
            )));
        }
        let base = v.residual_base.as_deref().map(make_base).transpose()?;
        let proto = M::from_parts(v.scenario, v.options, base)?;
        let mut out = Self::build(&proto, v.states.len(), v.threads, v.record_path)?;
        for (i, (state, &pending)) in v.states.iter().zip(&v.pending_reset).enumerate() {
            out.restore(i, state)?;
            // Only an ended episode can wait for its autoreset.
            out.slots[i].pending_reset = pending && ended(out.slots[i].env.status());
        }
        Ok(out)
    }

    /// Everything a step needs, checked before anything is stepped.
    fn validate(&self, actions: &[f64]) -> Result<(), HopperError> {
        let n = self.slots.len();
        if actions.len() != n {
            return Err(HopperError::Invalid {
                field: "actions".into(),
                message: format!("must have shape ({n},), got ({},)", actions.len()),
            });
        }
        for (i, (slot, &v)) in self.slots.iter().zip(actions).enumerate() {
            // A pending reset's episode has ended (it was set so), and its action is
            // not used.
            if slot.pending_reset {
                continue;
            }
            match slot.env.status() {
                Status::NotReset => return Err(HopperError::NotReset),
                Status::Terminated(_) | Status::Truncated => {
                    return Err(HopperError::Invalid {
                        field: format!("sub-environment {i}"),
                        message: "its episode has ended; reset it".into(),
                    })
                }
                Status::Running => {}
            }
            slot.env.check_action(v).map_err(|e| HopperError::Invalid {
                field: format!("actions[{i}]"),
                message: e.to_string(),
            })?;
        }
        Ok(())
    }

    /// Steps every sub-environment with its action (ignored for one being reset).
    /// Everything is validated first, so an error leaves every sub-environment as it
    /// was. Each sub-environment is stepped alone, so the bits do not depend on the
    /// thread count.
    pub fn step(&mut self, actions: &[f64]) -> Result<&[M::Output], HopperError> {
        self.validate(actions)?;
        let record = self.record_path;
        // Handing a sub-environment to a worker costs more than an autoreset step.
        let hops = self.slots.iter().filter(|s| !s.pending_reset).count();
        let threads = if hops >= 2 { self.threads.min(hops) } else { 1 };
        if threads <= 1 {
            for ((slot, out), &act) in self.slots.iter_mut().zip(self.outs.iter_mut()).zip(actions)
            {
                step_slot(slot, act, record, out);
            }
            return Ok(&self.outs);
        }
        if !self.pool.ensure(threads - 1) {
            return Err(HopperError::Invalid {
                field: "threads".into(),
                message: "could not start a worker thread; no sub-environment was stepped".into(),
            });
        }
        if !self.step_threaded(actions, threads) {
            return Err(HopperError::Invalid {
                field: "threads".into(),
                message: "a worker thread failed; the vector environment lost sub-environments"
                    .into(),
            });
        }
        Ok(&self.outs)
    }

    /// Steps on `threads` threads (the pool holds the workers); false when a worker
    /// failed and sub-environments were lost.
    fn step_threaded(&mut self, actions: &[f64], threads: usize) -> bool {
        let n = self.slots.len();
        let record = self.record_path;
        // Thread k's share is the k-th contiguous chunk, the same every step, so each
        // mostly steps the same sub-environments (their data stays in its cache); one
        // that is done takes from the end of another's share, so the threads finish
        // within about one hop of each other instead of waiting for the slower half
        // (2.7 % of a 64-env step with fixed halves). The sub-environments are moved
        // to the threads and back: nothing is shared.
        let chunk = n.div_ceil(threads);
        for (i, (slot, &act)) in self.slots.drain(..).zip(actions).enumerate() {
            self.shares.todo.push(i / chunk, (i, slot, act));
        }
        let work = move |shares: &Shares<M>, k: usize| {
            while let Some((i, mut slot, act)) = shares.todo.take(k) {
                let mut out = M::Output::default();
                step_slot(&mut slot, act, record, &mut out);
                shares
                    .done
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push((i, slot, out));
            }
        };
        for k in 1..threads {
            let shares = Arc::clone(&self.shares);
            self.pool.submit(k - 1, Box::new(move || work(&shares, k)));
        }
        work(&self.shares, 0);
        let mut lost = false;
        for k in 1..threads {
            lost |= self.pool.collect(k - 1).is_none();
        }
        let mut done = self.shares.done.lock().unwrap_or_else(|e| e.into_inner());
        lost |= done.len() != n;
        // Each output moves once, to its place; only the boxes (16 bytes with their
        // index) are sorted back into order. `outs` keeps its length, the buffers
        // their capacity.
        for (i, slot, out) in done.drain(..) {
            if let Some(o) = self.outs.get_mut(i) {
                *o = out;
            }
            self.order.push((i, slot));
        }
        drop(done);
        self.order.sort_unstable_by_key(|&(i, _)| i);
        self.slots
            .extend(self.order.drain(..).map(|(_, slot)| slot));
        !lost
    }
}

impl VecEnv<HopperEnv> {
    /// `num_envs` copies of `proto`; `threads = 0` uses [`default_threads`]; `record_path`
    /// keeps each sub-environment's last hop path.
    pub fn new(
        proto: &HopperEnv,
        num_envs: usize,
        threads: usize,
        record_path: bool,
    ) -> Result<Self, HopperError> {
        Self::build(proto, num_envs, threads, record_path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::ActionMode;
    use crate::scenario::Scenario;

    fn proto() -> HopperEnv {
        HopperEnv::new(
            Scenario::builtin("vertical_noisy").unwrap(),
            ActionMode::Metres,
        )
        .unwrap()
    }

    #[test]
    fn threads_match_single_environments_bit_for_bit_with_autoreset() {
        let mut v = VecHopperEnv::new(&proto(), 5, 2, false).unwrap();
        let seeds: Vec<Option<u64>> = (0..5).map(|i| Some(10 + i)).collect();
        v.reset(&seeds, &[true; 5]).unwrap();
        let mut singles: Vec<HopperEnv> = (0..5).map(|_| proto()).collect();
        for (e, s) in singles.iter_mut().zip(&seeds) {
            e.reset(*s);
        }
        let mut ended = [false; 5];
        let mut resets = 0;
        for k in 0..110 {
            let acts: Vec<f64> = (0..5)
                .map(|i| 0.25 + 0.005 * ((i + k) % 5) as f64)
                .collect();
            let outs = v.step(&acts).unwrap().to_vec();
            for i in 0..5 {
                if ended[i] {
                    assert!(outs[i].autoreset && outs[i].reward == 0.0);
                    assert_eq!(outs[i].obs, singles[i].reset(None));
                    ended[i] = false;
                    resets += 1;
                    continue;
                }
                let r = singles[i].step(acts[i]).unwrap();
                assert_eq!(outs[i].obs, r.obs, "env {i} hop {k}");
                assert_eq!(outs[i].reward.to_bits(), r.reward.to_bits());
                ended[i] = r.terminated || r.truncated;
            }
        }
        assert_eq!(resets, 5, "every env ended its 100-hop episode once");
    }

    #[test]
    fn every_thread_count_gives_one_threads_bits_at_every_size() {
        // Wide actions end some episodes early, so steps mix hops and autoresets and
        // the threads' shares differ in cost from step to step.
        let run = |n: usize, threads: usize| {
            let mut v = VecHopperEnv::new(&proto(), n, threads, false).unwrap();
            let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(40 + i)).collect();
            v.reset(&seeds, &vec![true; n]).unwrap();
            let mut outs = Vec::new();
            for k in 0..60 {
                let acts: Vec<f64> = (0..n)
                    .map(|i| 0.15 + 0.14 * (((i * 7 + k * 3) % 11) as f64 / 10.0))
                    .collect();
                // Debug text: equal for equal bits, NaN (a phase that did not happen)
                // included, which `==` would not take as equal.
                outs.push(format!("{:?}", v.step(&acts).unwrap()));
            }
            (outs, v.to_json())
        };
        for n in [1, 2, 7, 64] {
            let (want, want_json) = run(n, 1);
            assert!(
                want.iter().any(|o| o.contains("autoreset: true")),
                "no episode ended at N = {n}"
            );
            for threads in [2, 3, 8] {
                let (got, got_json) = run(n, threads);
                assert_eq!(got, want, "N = {n}, {threads} threads");
                let json =
                    got_json.replace(&format!("\"threads\":{}", threads.min(n)), "\"threads\":1");
                assert_eq!(json, want_json, "N = {n}, {threads} threads");
            }
        }
    }

    #[test]
    fn the_json_form_continues_bit_for_bit_and_sizes_are_capped() {
        let mut v = VecHopperEnv::new(&proto(), 3, 2, false).unwrap();
        v.reset(&[Some(1), Some(2), Some(3)], &[true; 3]).unwrap();
        for _ in 0..5 {
            v.step(&[0.26, 0.27, 0.15]).unwrap();
        }
        let mut copy = VecHopperEnv::from_json(&v.to_json()).unwrap();
        assert_eq!(copy.to_json(), v.to_json());
        for _ in 0..5 {
            let a = v.step(&[0.27; 3]).unwrap().to_vec();
            let b = copy.step(&[0.27; 3]).unwrap().to_vec();
            assert_eq!(a, b);
        }
        let e = VecHopperEnv::new(&proto(), MAX_ENVS, 1, false)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("MAX_VEC_TARGETS"), "{e}");
    }

    #[test]
    fn the_json_form_keeps_its_pickled_fields_in_order() {
        let mut v = VecHopperEnv::new(&proto(), 2, 1, true).unwrap();
        v.reset(&[Some(1), Some(2)], &[true; 2]).unwrap();
        let text = v.to_json();
        // Pickles written before must load: the fields and their order are fixed. (No
        // braces in these strings: scripts/module_cycles.py counts them.)
        let keys = [
            "\"scenario\":",
            ",\"options\":",
            ",\"residual_base\":null,\"threads\":1,\"record_path\":true,\"states\":[",
            ",\"pending_reset\":[false,false]",
        ];
        let places: Vec<usize> = keys.iter().map(|k| text.find(k).unwrap()).collect();
        assert_eq!(places[0], 1);
        assert!(places.windows(2).all(|w| w[0] < w[1]), "{places:?}");
        assert_eq!(places[3] + keys[3].len() + 1, text.len());
        let missing = text.replace("\"record_path\":true,", "");
        assert!(VecHopperEnv::from_json(&missing).is_err());
    }

    #[test]
    fn a_bad_action_leaves_every_environment_as_it_was() {
        let mut v = VecHopperEnv::new(&proto(), 3, 2, false).unwrap();
        assert!(matches!(v.step(&[0.27; 3]), Err(HopperError::NotReset)));
        v.reset(&[Some(1), Some(2), Some(3)], &[true; 3]).unwrap();
        let before: Vec<_> = v.slots().map(|s| s.env.snapshot()).collect();
        let e = v.step(&[0.27, f64::NAN, 0.27]).unwrap_err().to_string();
        assert!(e.contains("actions[1]"), "{e}");
        assert!(v.step(&[0.27; 2]).is_err());
        let after: Vec<_> = v.slots().map(|s| s.env.snapshot()).collect();
        assert_eq!(before, after);
        assert!(VecHopperEnv::new(&proto(), 0, 1, false).is_err());
    }
}
