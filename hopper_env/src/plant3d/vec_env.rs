//! N environments on the 3-D plant stepped together, with Gymnasium's next-step
//! autoreset: the planar vector environment's machinery ([`crate::vec_env::VecEnv`],
//! its worker threads, autoreset, snapshots and JSON) holding [`HopperEnv3d`]s. A
//! sub-environment whose episode ended in one step is reset in the next (continuing
//! its RNG stream), which returns its first observation with reward 0 and no flags.

use serde::{Deserialize, Serialize};

use super::env::{EnvState3d, HopperEnv3d};
use super::observation::Observation3d;
use crate::action::BasePolicy;
use crate::env::StepInfo;
use crate::error::HopperError;
use crate::options::EnvOptions;
use crate::scenario::Scenario;
use crate::snapshot::Status;
use crate::vec_env::{VecEnv, VecJson, VecMember, VecSlot};

/// One sub-environment on the 3-D plant (its `path` is `()`: nothing is recorded).
pub type Slot3d = VecSlot<HopperEnv3d>;

/// Sub-environments of one scenario on the 3-D plant, stepped together.
pub type VecHopperEnv3d = VecEnv<HopperEnv3d>;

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

/// The serialised 3-D vector environment (for pickling): the planar form without
/// `record_path` (no path is recorded), as pickled before the two shared their code.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VecJson3d {
    scenario: Scenario,
    options: EnvOptions,
    residual_base: Option<String>,
    threads: usize,
    states: Vec<EnvState3d>,
    pending_reset: Vec<bool>,
}

impl From<VecJson<EnvState3d>> for VecJson3d {
    fn from(v: VecJson<EnvState3d>) -> Self {
        Self {
            scenario: v.scenario,
            options: v.options,
            residual_base: v.residual_base,
            threads: v.threads,
            states: v.states,
            pending_reset: v.pending_reset,
        }
    }
}

impl From<VecJson3d> for VecJson<EnvState3d> {
    fn from(v: VecJson3d) -> Self {
        Self {
            scenario: v.scenario,
            options: v.options,
            residual_base: v.residual_base,
            threads: v.threads,
            record_path: false,
            states: v.states,
            pending_reset: v.pending_reset,
        }
    }
}

impl VecMember for HopperEnv3d {
    type State = EnvState3d;
    type Output = SlotOutput3d;
    type Path = ();
    type Json = VecJson3d;

    fn from_parts(
        scenario: Scenario,
        options: EnvOptions,
        base: Option<Box<dyn BasePolicy>>,
    ) -> Result<Self, HopperError> {
        Self::new(scenario, options, base)
    }
    fn scenario(&self) -> &Scenario {
        HopperEnv3d::scenario(self)
    }
    fn options(&self) -> &EnvOptions {
        HopperEnv3d::options(self)
    }
    fn residual_base(&self) -> Option<&str> {
        HopperEnv3d::residual_base(self)
    }
    fn status(&self) -> &Status {
        HopperEnv3d::status(self)
    }
    fn max_hops(&self) -> u32 {
        HopperEnv3d::max_hops(self)
    }
    fn snapshot(&self) -> EnvState3d {
        HopperEnv3d::snapshot(self)
    }
    fn restore(&mut self, state: &EnvState3d) -> Result<(), HopperError> {
        HopperEnv3d::restore(self, state)
    }
    fn reset_seeded(&mut self, seed: Option<u64>) {
        self.reset(seed);
    }
    fn autoreset(&mut self) -> SlotOutput3d {
        SlotOutput3d {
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
        _path: Option<&mut ()>,
    ) -> Result<(SlotOutput3d, bool), HopperError> {
        let r = self.step(action)?;
        let out = SlotOutput3d {
            obs: r.obs,
            reward: r.reward,
            terminated: r.terminated,
            truncated: r.truncated,
            autoreset: false,
            info: r.info,
            lateral_speed: r.lateral_speed,
            push: r.push,
        };
        Ok((out, r.terminated || r.truncated))
    }
    fn clear_path(_path: &mut ()) {}
}

impl VecEnv<HopperEnv3d> {
    /// `num_envs` copies of `proto`; `threads = 0` uses [`crate::vec_env::default_threads`].
    pub fn new(proto: &HopperEnv3d, num_envs: usize, threads: usize) -> Result<Self, HopperError> {
        Self::build(proto, num_envs, threads, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{ActionMode, EnvVersion};
    use crate::vec_env::MAX_ENVS;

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
        // The 3-D form, pickled before it shared the planar code, has no record_path.
        let text = v.to_json();
        assert!(text.contains(",\"threads\":2,\"states\":["), "{text}");
        let recorded = text.replace("\"threads\":2,", "\"threads\":2,\"record_path\":false,");
        assert!(VecHopperEnv3d::from_json(&recorded).is_err());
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
        while *single.status() == Status::Running {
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
