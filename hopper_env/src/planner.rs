//! A noise-free preview of the coming hops, for search controllers (the oracles of
//! docs/baselines.md, "oracle" and "oracle_lookahead").

use std::borrow::Cow;

use crate::sim::{HopRecord, Simulator};

/// The environment's simulator, targets and hop index, to fly hops on without noise
/// and without touching the environment ([`crate::HopperEnv::planner`]). Borrowed until
/// the first [`Planner::advance`], which copies the simulator once.
#[derive(Clone)]
pub struct Planner<'a> {
    sim: Cow<'a, Simulator>,
    targets: &'a [(f64, f64)],
    /// Index of the coming hop; `targets.len()` once the episode's hops are spent or a
    /// hop has failed.
    hop: usize,
    bounds: (f64, f64),
    /// When set, every later hop's target is taken to be this one (see
    /// [`Planner::holding_target`]).
    held: Option<(f64, f64)>,
}

impl<'a> Planner<'a> {
    pub(crate) fn new(
        sim: &'a Simulator,
        targets: &'a [(f64, f64)],
        hop: usize,
        bounds: (f64, f64),
    ) -> Self {
        Self {
            sim: Cow::Borrowed(sim),
            targets,
            hop: hop.min(targets.len()),
            bounds,
            held: None,
        }
    }

    /// The same preview, except that every later hop's target (height and speed) is
    /// taken to be the coming hop's: what an agent's observation tells of the targets
    /// (`y_d_next`, `xdot_d_next`), without the scenario's later ones.
    pub fn holding_target(mut self) -> Self {
        self.held = self.targets.get(self.hop).copied();
        self
    }

    /// Target (apex height m, forward speed m/s) of the coming hop; `None` when no hop
    /// is left to fly.
    pub fn target(&self) -> Option<(f64, f64)> {
        let t = self.targets.get(self.hop).copied();
        t.and(self.held).or(t)
    }

    /// Hops the preview can still fly (the episode's, less those flown or lost).
    pub fn hops_left(&self) -> usize {
        self.targets.len() - self.hop
    }

    /// Action bounds in metres (the scenario's).
    pub fn setting_bounds(&self) -> (f64, f64) {
        self.bounds
    }

    /// Apex height the coming hop reaches with the leg setting `setting_m` (metres,
    /// unclipped), flown on a copy; `None` when it fails or no hop is left.
    pub fn apex(&self, setting_m: f64) -> Option<f64> {
        let (_, xdot_d) = self.target()?;
        fly(&mut self.sim.clone().into_owned(), xdot_d, setting_m)
    }

    /// Flies the coming hop with `setting_m` and keeps the state at its apex (the next
    /// hop comes next); on a failure the preview ends (`target()` is `None`).
    pub fn advance(&mut self, setting_m: f64) -> Option<f64> {
        let (_, xdot_d) = self.target()?;
        let apex = fly(self.sim.to_mut(), xdot_d, setting_m);
        self.hop = if apex.is_some() {
            self.hop + 1
        } else {
            self.targets.len()
        };
        apex
    }
}

/// One hop from the current apex with target speed `xdot_d`, as `HopperEnv::step` flies
/// it without noise.
fn fly(sim: &mut Simulator, xdot_d: f64, setting_m: f64) -> Option<f64> {
    if !setting_m.is_finite() {
        return None;
    }
    sim.st.inputs.xdot_d = xdot_d;
    let mut rec = HopRecord::default();
    sim.hop(setting_m, &mut rec, &mut ())
        .ok()
        .map(|_| rec.apex.y)
}
