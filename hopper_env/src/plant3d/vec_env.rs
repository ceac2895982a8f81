//! N environments on the 3-D plant stepped together, with Gymnasium's next-step
//! autoreset, as the planar [`crate::vec_env::VecHopperEnv`]: a sub-environment whose
//! episode ended in one step is reset in the next (continuing its RNG stream), which
//! returns its first observation with reward 0 and no flags.

use serde::{Deserialize, Serialize};

use super::env::{EnvState3d, HopperEnv3d};
use super::observation::Observation3d;
use crate::action::{no_base, BaseFactory};
use crate::env::StepInfo;
use crate::error::HopperError;
use crate::options::EnvOptions;
use crate::scenario::Scenario;
use crate::snapshot::Status;
use crate::strict_json::from_str_named;
use crate::vec_env::{MAX_ENVS, MAX_VEC_TARGETS};

/// One sub-environment.
#[derive(Clone)]
pub struct Slot3d {
    /// The environment.
    pub env: HopperEnv3d,
    /// The episode ended in the previous step: the next step resets it.
    pub pending_reset: bool,
}

/// What one sub-environment produced in a step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SlotOutput3d {
    /// Observation after the step (the reset one after an autoreset).
    pub obs: Observation3d,
    /// Reward of the hop (0 after an autoreset).
    pub reward: f64,
    /// The episode ended by a failure.
    pub terminated: bool,
    /// The episode reached its hop limit.
    pub truncated: bool,
    /// Reset in this step (next-step autoreset); the rest is then the default.
    pub autoreset: bool,
    /// The planar info entries, read in the hop's commanded frame.
    pub info: StepInfo,
    /// Lateral speed at the apex (at the failure after one), m/s.
    pub lateral_speed: f64,
    /// Velocity change of the push at this apex along e_l, m/s.
    pub push: f64,
}

/// The serialised vector environment (for pickling): one scenario, each slot's state.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct VecJson3d {
    scenario: Scenario,
    options: EnvOptions,
    residual_base: Option<String>,
    threads: usize,
    states: Vec<EnvState3d>,
    pending_reset: Vec<bool>,
}

/// Sub-environments of one scenario on the 3-D plant, stepped together.
pub struct VecHopperEnv3d {
    slots: Vec<Slot3d>,
    outs: Vec<SlotOutput3d>,
    threads: usize,
}

fn step_slot(slot: &mut Slot3d, action: f64, out: &mut SlotOutput3d) {
    if slot.pending_reset {
        // No seed: the sub-environment continues its RNG stream.
        let obs = slot.env.reset(None);
        slot.pending_reset = false;
        *out = SlotOutput3d {
            obs,
            autoreset: true,
            ..Default::default()
        };
        return;
    }
    // The actions were validated before any slot was stepped, so this cannot fail.
    if let Ok(r) = slot.env.step(action) {
        slot.pending_reset = r.terminated || r.truncated;
        *out = SlotOutput3d {
            obs: r.obs,
            reward: r.reward,
            terminated: r.terminated,
            truncated: r.truncated,
            autoreset: false,
            info: r.info,
            lateral_speed: r.lateral_speed,
            push: r.push,
        };
    }
}

fn step_chunk(slots: &mut [Slot3d], outs: &mut [SlotOutput3d], actions: &[f64]) {
    for ((slot, out), &a) in slots.iter_mut().zip(outs.iter_mut()).zip(actions) {
        step_slot(slot, a, out);
    }
}

fn ended(env: &HopperEnv3d) -> bool {
    matches!(env.status(), Status::Terminated(_) | Status::Truncated)
}

fn lost_thread() -> HopperError {
    HopperError::Invalid {
        field: "threads".into(),
        message: "a stepping thread could not start or failed; sub-environments may be \
                  part-stepped"
            .into(),
    }
}

impl VecHopperEnv3d {
    /// `num_envs` copies of `proto`; `threads = 0` uses every core.
    pub fn new(proto: &HopperEnv3d, num_envs: usize, threads: usize) -> Result<Self, HopperError> {
        if !(1..=MAX_ENVS).contains(&num_envs) {
            return Err(HopperError::OutOfRange {
                field: "num_envs".into(),
                value: num_envs as f64,
                lo: 1.0,
                hi: MAX_ENVS as f64,
            });
        }
        // Each target is 24 bytes here; the planar cap keeps memory to about 1.2 GB.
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
        let slot = Slot3d {
            env: proto.clone(),
            pending_reset: false,
        };
        Ok(Self {
            slots: vec![slot; num_envs],
            outs: vec![SlotOutput3d::default(); num_envs],
            threads,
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
    /// The sub-environments, in order.
    pub fn slots(&self) -> impl ExactSizeIterator<Item = &Slot3d> {
        self.slots.iter()
    }
    /// Sub-environment `index`, if there is one.
    pub fn slot(&self, index: usize) -> Option<&Slot3d> {
        self.slots.get(index)
    }
    /// The first sub-environment (all share scenario, configuration and options).
    pub fn first(&self) -> &HopperEnv3d {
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
                slot.pending_reset = false;
            }
        }
        Ok(())
    }

    /// Restores sub-environment `index`; a snapshot of an ended episode is reset on the
    /// next step, as after a step that ended it.
    pub fn restore(&mut self, index: usize, state: &EnvState3d) -> Result<(), HopperError> {
        let n = self.slots.len();
        let slot = self
            .slots
            .get_mut(index)
            .ok_or_else(|| HopperError::Invalid {
                field: "index".into(),
                message: format!("{index} is out of range for {n} environments"),
            })?;
        slot.env.restore(state)?;
        slot.pending_reset = ended(&slot.env);
        Ok(())
    }

    /// The whole vector environment as JSON: the scenario and options once, each slot's
    /// [`HopperEnv3d::snapshot`] and pending reset (not N copies of the scenario).
    pub fn to_json(&self) -> String {
        let first = self.first();
        serde_json::to_string(&VecJson3d {
            scenario: first.scenario().clone(),
            options: *first.options(),
            residual_base: first.residual_base().map(str::to_string),
            threads: self.threads,
            states: self.slots.iter().map(|s| s.env.snapshot()).collect(),
            pending_reset: self.slots.iter().map(|s| s.pending_reset).collect(),
        })
        .expect("vector environment serialises")
    }

    /// A vector environment from [`VecHopperEnv3d::to_json`]; every state is
    /// validated. Not the residual mode: see [`VecHopperEnv3d::from_json_with`].
    pub fn from_json(text: &str) -> Result<Self, HopperError> {
        Self::from_json_with(text, &no_base)
    }

    /// [`VecHopperEnv3d::from_json`], the base policy built by `make_base`.
    pub fn from_json_with(text: &str, make_base: BaseFactory<'_>) -> Result<Self, HopperError> {
        let v: VecJson3d = from_str_named(text).map_err(HopperError::BadSnapshot)?;
        if v.pending_reset.len() != v.states.len() {
            return Err(HopperError::BadSnapshot(format!(
                "{} states but {} pending_reset flags",
                v.states.len(),
                v.pending_reset.len()
            )));
        }
        let base = v.residual_base.as_deref().map(make_base).transpose()?;
        let proto = HopperEnv3d::new(v.scenario, v.options, base)?;
        let mut out = Self::new(&proto, v.states.len(), v.threads)?;
        for (i, (state, &pending)) in v.states.iter().zip(&v.pending_reset).enumerate() {
            out.restore(i, state)?;
            // Only an ended episode can wait for its autoreset.
            out.slots[i].pending_reset = pending && ended(&out.slots[i].env);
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
            slot.env
                .action_to_setting(v)
                .map_err(|e| HopperError::Invalid {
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
    pub fn step(&mut self, actions: &[f64]) -> Result<&[SlotOutput3d], HopperError> {
        self.validate(actions)?;
        let n = self.slots.len();
        // Starting a thread costs more than an autoreset step.
        let hops = self.slots.iter().filter(|s| !s.pending_reset).count();
        let threads = if hops >= 2 { self.threads.min(hops) } else { 1 };
        if threads <= 1 {
            step_chunk(&mut self.slots, &mut self.outs, actions);
            return Ok(&self.outs);
        }
        let chunk = n.div_ceil(threads);
        let mut lost = false;
        std::thread::scope(|s| {
            let mut handles = Vec::with_capacity(threads);
            let parts = self
                .slots
                .chunks_mut(chunk)
                .zip(self.outs.chunks_mut(chunk))
                .zip(actions.chunks(chunk));
            let mut mine = None;
            for (k, ((slots, outs), acts)) in parts.enumerate() {
                if k == 0 {
                    // The caller's thread steps the first chunk.
                    mine = Some((slots, outs, acts));
                    continue;
                }
                // `Builder::spawn_scoped` reports a failure to start where `spawn`
                // would panic.
                let h = std::thread::Builder::new()
                    .spawn_scoped(s, move || step_chunk(slots, outs, acts));
                match h {
                    Ok(h) => handles.push(h),
                    Err(_) => lost = true,
                }
            }
            if let Some((slots, outs, acts)) = mine {
                step_chunk(slots, outs, acts);
            }
            // Joined here, so a panicked thread is reported, not re-raised by the scope.
            for h in handles {
                lost |= h.join().is_err();
            }
        });
        if lost {
            return Err(lost_thread());
        }
        Ok(&self.outs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{ActionMode, EnvVersion};

    fn proto(name: &str) -> HopperEnv3d {
        let opts = EnvOptions::new(EnvVersion::V1, ActionMode::Metres);
        HopperEnv3d::new(Scenario::builtin(name).unwrap(), opts, None).unwrap()
    }

    /// Equal to the bit, NaN included (a failed hop's apex height is NaN).
    fn same(a: &[SlotOutput3d], b: &[SlotOutput3d]) -> bool {
        format!("{a:?}") == format!("{b:?}")
    }

    fn action(i: usize, k: usize) -> f64 {
        0.26 + 0.004 * ((i + k) % 5) as f64
    }

    /// Steps `v` and `n` single environments with the same seeds for `hops` steps,
    /// checking the bits and the autoreset; returns how many autoresets happened.
    fn compare_with_singles(v: &mut VecHopperEnv3d, name: &str, hops: usize) -> usize {
        let n = v.len();
        let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(7 + i)).collect();
        v.reset(&seeds, &vec![true; n]).unwrap();
        let mut singles: Vec<HopperEnv3d> = (0..n).map(|_| proto(name)).collect();
        for (i, (e, s)) in singles.iter_mut().zip(&seeds).enumerate() {
            assert_eq!(e.reset(*s), v.slot(i).unwrap().env.observation());
        }
        let mut ended = vec![false; n];
        let mut resets = 0;
        for k in 0..hops {
            let acts: Vec<f64> = (0..n).map(|i| action(i, k)).collect();
            let outs = v.step(&acts).unwrap().to_vec();
            for i in 0..n {
                if ended[i] {
                    let o = &outs[i];
                    assert!(o.autoreset && o.reward == 0.0 && !o.terminated && !o.truncated);
                    assert_eq!(o.obs, singles[i].reset(None), "env {i} reset at {k}");
                    ended[i] = false;
                    resets += 1;
                    continue;
                }
                let r = singles[i].step(acts[i]).unwrap();
                let o = &outs[i];
                assert!(!o.autoreset);
                assert_eq!(o.obs, r.obs, "env {i} hop {k}");
                assert_eq!(o.reward.to_bits(), r.reward.to_bits());
                assert_eq!((o.terminated, o.truncated), (r.terminated, r.truncated));
                assert_eq!(o.lateral_speed.to_bits(), r.lateral_speed.to_bits());
                assert_eq!(o.push.to_bits(), r.push.to_bits());
                assert_eq!(o.info.apex_height.to_bits(), r.info.apex_height.to_bits());
                ended[i] = r.terminated || r.truncated;
            }
        }
        resets
    }

    #[test]
    fn the_same_bits_as_single_environments_with_next_step_autoreset() {
        let hops = proto("vertical_short").max_hops() as usize;
        for threads in [1, 2, 3] {
            let mut v = VecHopperEnv3d::new(&proto("vertical_short"), 3, threads).unwrap();
            let resets = compare_with_singles(&mut v, "vertical_short", 2 * hops + 3);
            assert_eq!(
                resets, 6,
                "every env ended its episode twice ({threads} threads)"
            );
        }
    }

    #[test]
    fn pushes_are_the_same_bits_on_one_and_two_threads() {
        let run = |threads| {
            let mut v = VecHopperEnv3d::new(&proto("push_recovery_3d"), 4, threads).unwrap();
            v.reset(&[Some(1), Some(2), Some(3), Some(4)], &[true; 4])
                .unwrap();
            let mut all = Vec::new();
            for k in 0..25 {
                let acts: Vec<f64> = (0..4).map(|i| action(i, k)).collect();
                all.extend(v.step(&acts).unwrap().to_vec());
            }
            all
        };
        let (a, b) = (run(1), run(2));
        assert!(a.iter().any(|o| o.push != 0.0), "the scenario pushes");
        assert!(same(&a, &b));
        compare_with_singles(
            &mut VecHopperEnv3d::new(&proto("push_recovery_3d"), 4, 2).unwrap(),
            "push_recovery_3d",
            25,
        );
    }

    #[test]
    fn the_json_form_continues_bit_for_bit_through_an_autoreset() {
        let mut v = VecHopperEnv3d::new(&proto("vertical_short"), 3, 2).unwrap();
        v.reset(&[Some(1), Some(2), Some(3)], &[true; 3]).unwrap();
        let hops = v.first().max_hops() as usize;
        for _ in 0..hops - 2 {
            v.step(&[0.26, 0.27, 0.265]).unwrap();
        }
        let mut copy = VecHopperEnv3d::from_json(&v.to_json()).unwrap();
        assert_eq!(copy.to_json(), v.to_json());
        let mut resets = 0;
        for _ in 0..6 {
            let a = v.step(&[0.27; 3]).unwrap().to_vec();
            let b = copy.step(&[0.27; 3]).unwrap().to_vec();
            resets += a.iter().filter(|o| o.autoreset).count();
            assert!(same(&a, &b));
        }
        assert_eq!(resets, 3);
        let bad = v
            .to_json()
            .replace("\"pending_reset\":[", "\"pending_reset\":[true,");
        assert!(VecHopperEnv3d::from_json(&bad).is_err());
    }

    #[test]
    fn bad_input_is_an_error_that_changes_nothing() {
        let mut v = VecHopperEnv3d::new(&proto("push_recovery_3d"), 3, 2).unwrap();
        assert!(matches!(v.step(&[0.27; 3]), Err(HopperError::NotReset)));
        v.reset(&[Some(1), Some(2), Some(3)], &[true; 3]).unwrap();
        let before: Vec<_> = v.slots().map(|s| s.env.snapshot()).collect();
        let e = v.step(&[0.27, f64::NAN, 0.27]).unwrap_err().to_string();
        assert!(e.contains("actions[1]"), "{e}");
        let e = v.step(&[0.27; 2]).unwrap_err().to_string();
        assert!(e.contains("actions") && e.contains("(3,)"), "{e}");
        assert!(v.reset(&[None; 2], &[true; 3]).is_err());
        assert!(v.reset(&[None; 3], &[true; 2]).is_err());
        let after: Vec<_> = v.slots().map(|s| s.env.snapshot()).collect();
        assert_eq!(before, after);
        assert!(v.restore(3, &before[0]).is_err());
        assert!(VecHopperEnv3d::new(&proto("push_recovery_3d"), 0, 1).is_err());
        let e = VecHopperEnv3d::new(&proto("push_recovery_3d"), MAX_ENVS, 1)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("MAX_VEC_TARGETS"), "{e}");
    }

    #[test]
    fn a_restored_ended_episode_is_reset_on_the_next_step() {
        let mut single = proto("vertical_short");
        single.reset(Some(5));
        while !ended(&single) {
            single.step(0.27).unwrap();
        }
        let mut v = VecHopperEnv3d::new(&proto("vertical_short"), 2, 1).unwrap();
        v.reset(&[Some(1), Some(2)], &[true; 2]).unwrap();
        v.restore(1, &single.snapshot()).unwrap();
        let outs = v.step(&[0.27, f64::NAN]).unwrap();
        assert!(!outs[0].autoreset && outs[1].autoreset);
        assert_eq!(outs[1].obs, single.reset(None));
    }
}
