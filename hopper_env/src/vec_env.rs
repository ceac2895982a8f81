//! N environments stepped together on worker threads, with Gymnasium's next-step
//! autoreset: a sub-environment whose episode ended in one step is reset in the next,
//! which returns its first observation with reward 0 and no flags.

use serde::{Deserialize, Serialize};

use crate::action::{no_base, BaseFactory};
use crate::env::{EnvOptions, EnvState, HopperEnv, Status, StepInfo, StepResult};
use crate::error::HopperError;
use crate::observation::Observation;
use crate::scenario::Scenario;
use crate::sim::PathRecorder;
use crate::strict_json::from_str_named;
use crate::worker_pool::{StealQueues, WorkerPool};
use std::sync::{Arc, Mutex};

/// One sub-environment with the path of its last hop.
pub struct Slot {
    /// The environment.
    pub env: HopperEnv,
    /// Accepted integrator states of the last hop, from its starting apex (when
    /// recording).
    pub path: PathRecorder,
    /// The episode ended in the previous step: the next step resets it.
    pub pending_reset: bool,
}

/// What one sub-environment produced in a step.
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
type Job = (usize, Box<Slot>, f64);
/// A stepped sub-environment with its index and output.
type Stepped = (usize, Box<Slot>, SlotOutput);

/// The work of one threaded step, kept from step to step so that a step allocates
/// nothing: each thread's share of the sub-environments, and what came back.
struct Shares {
    todo: StealQueues<Job>,
    done: Mutex<Vec<Stepped>>,
}

/// Sub-environments of one scenario stepped together, in threads.
pub struct VecHopperEnv {
    /// Boxed, so that handing one to a thread and back moves a pointer (a `Slot` is
    /// about 1.8 kB).
    #[allow(clippy::vec_box)]
    slots: Vec<Box<Slot>>,
    outs: Vec<SlotOutput>,
    threads: usize,
    record_path: bool,
    /// Threads beyond the caller's, kept from step to step.
    pool: WorkerPool<()>,
    shares: Arc<Shares>,
    /// The stepped sub-environments with their indices, to be put back in order.
    order: Vec<(usize, Box<Slot>)>,
}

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

fn step_slot(slot: &mut Slot, action: f64, record: bool, out: &mut SlotOutput) {
    if slot.pending_reset {
        let obs = slot.env.reset(None);
        slot.path.points.clear();
        slot.pending_reset = false;
        *out = SlotOutput {
            obs,
            autoreset: true,
            ..Default::default()
        };
        return;
    }
    let path = if record { Some(&mut slot.path) } else { None };
    // The actions were validated before any slot was stepped, so this cannot fail.
    if let Ok(r) = step_recording(&mut slot.env, action, path) {
        slot.pending_reset = r.terminated || r.truncated;
        *out = SlotOutput {
            obs: r.obs,
            reward: r.reward,
            terminated: r.terminated,
            truncated: r.truncated,
            autoreset: false,
            info: r.info,
        };
    }
}

/// Most sub-environments a vector environment holds.
pub const MAX_ENVS: usize = 1_000_000;
/// Most per-hop targets all sub-environments hold together (`num_envs` x hops), 16
/// bytes each: the vector environment's memory stays under about 1 GB.
pub const MAX_VEC_TARGETS: u64 = 50_000_000;

/// The serialised vector environment (for pickling): one scenario, each slot's state.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct VecJson {
    scenario: Scenario,
    options: EnvOptions,
    residual_base: Option<String>,
    threads: usize,
    record_path: bool,
    states: Vec<EnvState>,
    pending_reset: Vec<bool>,
}

impl VecHopperEnv {
    /// `num_envs` copies of `proto`; `threads = 0` uses every core.
    pub fn new(
        proto: &HopperEnv,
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
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        }
        .clamp(1, num_envs);
        let slots = (0..num_envs)
            .map(|_| {
                Box::new(Slot {
                    env: proto.clone(),
                    path: PathRecorder::default(),
                    pending_reset: false,
                })
            })
            .collect();
        Ok(Self {
            slots,
            outs: vec![SlotOutput::default(); num_envs],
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
    pub fn slots(&self) -> impl ExactSizeIterator<Item = &Slot> {
        self.slots.iter().map(|s| &**s)
    }
    /// Sub-environment `index`, if there is one.
    pub fn slot(&self, index: usize) -> Option<&Slot> {
        self.slots.get(index).map(|s| &**s)
    }
    /// The first sub-environment (all share scenario, configuration and action mode).
    pub fn first(&self) -> &HopperEnv {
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
                slot.env.reset(*seed);
                slot.path.points.clear();
                slot.pending_reset = false;
            }
        }
        Ok(())
    }

    /// Restores sub-environment `index`; a snapshot of an ended episode is reset on the
    /// next step, as after a step that ended it.
    pub fn restore(
        &mut self,
        index: usize,
        state: &crate::env::EnvState,
    ) -> Result<(), HopperError> {
        let n = self.slots.len();
        let slot = self
            .slots
            .get_mut(index)
            .ok_or_else(|| HopperError::Invalid {
                field: "index".into(),
                message: format!("{index} is out of range for {n} environments"),
            })?;
        slot.env.restore(state)?;
        slot.path.points.clear();
        slot.pending_reset = matches!(slot.env.status(), Status::Terminated(_) | Status::Truncated);
        Ok(())
    }

    /// The whole vector environment as JSON (scenario, options, base policy name, each
    /// slot's state and pending reset; not the recorded paths).
    pub fn to_json(&self) -> String {
        let first = self.first();
        serde_json::to_string(&VecJson {
            scenario: first.scenario().clone(),
            options: *first.options(),
            residual_base: first.residual_base().map(str::to_string),
            threads: self.threads,
            record_path: self.record_path,
            states: self.slots.iter().map(|s| s.env.snapshot()).collect(),
            pending_reset: self.slots.iter().map(|s| s.pending_reset).collect(),
        })
        .expect("vector environment serialises")
    }

    /// A vector environment from [`VecHopperEnv::to_json`]; every state is validated.
    /// Not the residual mode: see [`VecHopperEnv::from_json_with`].
    pub fn from_json(text: &str) -> Result<Self, HopperError> {
        Self::from_json_with(text, &no_base)
    }

    /// [`VecHopperEnv::from_json`], the base policy built by `make_base`.
    pub fn from_json_with(text: &str, make_base: BaseFactory<'_>) -> Result<Self, HopperError> {
        let v: VecJson = from_str_named(text).map_err(HopperError::BadSnapshot)?;
        if v.pending_reset.len() != v.states.len() {
            return Err(HopperError::BadSnapshot(format!(
                "{} states but {} pending_reset flags",
                v.states.len(),
                v.pending_reset.len()
            )));
        }
        let base = v.residual_base.as_deref().map(make_base).transpose()?;
        let proto = HopperEnv::with_options(v.scenario, v.options, base)?;
        let mut out = Self::new(&proto, v.states.len(), v.threads, v.record_path)?;
        for (i, (state, pending)) in v.states.iter().zip(&v.pending_reset).enumerate() {
            out.restore(i, state)?;
            let ended = matches!(
                out.slots[i].env.status(),
                Status::Terminated(_) | Status::Truncated
            );
            // Only an ended episode can wait for its autoreset.
            out.slots[i].pending_reset = *pending && ended;
        }
        Ok(out)
    }

    /// Steps every sub-environment with its action. Everything is validated before
    /// anything is stepped, so an error leaves every sub-environment as it was.
    pub fn step(&mut self, actions: &[f64]) -> Result<&[SlotOutput], HopperError> {
        let n = self.slots.len();
        if actions.len() != n {
            return Err(HopperError::Invalid {
                field: "actions".into(),
                message: format!("must have shape ({n},), got ({},)", actions.len()),
            });
        }
        for (i, (slot, &v)) in self.slots.iter().zip(actions).enumerate() {
            match slot.env.status() {
                Status::NotReset => return Err(HopperError::NotReset),
                Status::Terminated(_) | Status::Truncated if !slot.pending_reset => {
                    return Err(HopperError::Invalid {
                        field: format!("sub-environment {i}"),
                        message: "its episode has ended; reset it".into(),
                    })
                }
                _ => {}
            }
            if !slot.pending_reset {
                slot.env
                    .action_to_setting(v)
                    .map_err(|e| HopperError::Invalid {
                        field: format!("actions[{i}]"),
                        message: e.to_string(),
                    })?;
            }
        }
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
        let work = move |shares: &Shares, k: usize| {
            while let Some((i, mut slot, act)) = shares.todo.take(k) {
                let mut out = SlotOutput::default();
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
        if lost {
            return Err(HopperError::Invalid {
                field: "threads".into(),
                message: "a worker thread failed; the vector environment lost sub-environments"
                    .into(),
            });
        }
        Ok(&self.outs)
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
