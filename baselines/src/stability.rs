//! Stability of a height controller in vertical hopping: the apex-to-apex return map on
//! the true plant, its period-1 fixed point and the eigenvalues of its Jacobian there
//! (see docs/baselines.md, Stability).
//!
//! # The state
//!
//! In vertical hopping the closed loop at an apex is the body height `y_max^k` (the
//! body is at rest, the leg hangs at `L_max` on its stop, the foot follows the body)
//! plus what the controller remembers of the previous hop, which it reads from the
//! observation. The paper's models read two such quantities: the previous lift-off
//! speed `ydot_lo-^k` (the apex they rebuild) and the previous touch-down leg length
//! `L_td^k`. On the plant the first is a function of the apex itself: the vertical
//! lift-off happens at `y_lo^k` with the stop impact `ydot_lo+ = m_s / (m_s + m_u)
//! ydot_lo-` and a ballistic flight, so `ydot_lo-^k = (m_s + m_u) / m_s sqrt(2 g
//! (y_max^k - y_lo^k))` (tested against the simulator). The state of the map is
//! therefore `x^k = (y_max^k, L_td^k)` ([`STATE_NAMES`]); the other remembered
//! quantities (stance time, touch-down speed, angles) are held at the values of the
//! settled hop the map starts from, and none of the model baselines reads them in
//! vertical hopping.
//!
//! # The computation
//!
//! The scenario's plant, gains and integrator options are kept; its profile is
//! replaced by a constant target apex `target` at zero speed, without noise. The
//! controller is run for `settle_hops` hops from a drop at the target; that apex is the
//! template. `F(x)`: the template with the body (and foot) moved to height `x_0`, the
//! observation's `y_max`, `ydot_lo_minus` and `l_td` set from `x`, one hop with the
//! controller's setting, and the next apex's `(y_max, l_td)`. The period-1 fixed
//! point `F(x*) = x*` is found by Newton's method with central-difference Jacobians
//! (it exists whether or not it is stable, so a period-2 oscillation does not hide it),
//! and the Jacobian there and its eigenvalues are returned. `|lambda| < 1` for both
//! eigenvalues: the fixed point is stable; an eigenvalue below -1 gives the period-2
//! oscillation.

use hopper_env::dynamics::{Y, YF};
use hopper_env::env::ActionMode;
use hopper_env::scenario::{Initial, Noise, Segment};
use hopper_env::{HopperEnv, HopperError, Observation, PlantParams, Scenario};
use nalgebra::{Matrix2, Vector2};

use crate::policy::Policy;

/// Names of the return map's state components, in order (m both).
pub const STATE_NAMES: [&str; 2] = ["y_max", "l_td"];

/// Options of [`return_map`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReturnMapOptions {
    /// Half-step of the central differences, m (both components). The plant integrates
    /// at rtol 1e-7 and the paper's models at 1e-4, so the differences need steps well
    /// above their rounding; 1e-4 m keeps the curvature error below 1e-3.
    pub step: f64,
    /// Hops run from the drop before the template apex is taken.
    pub settle_hops: u32,
    /// The fixed point is accepted when `|F(x) - x|` (max norm) is below this, m.
    pub tol: f64,
    /// Most Newton iterations.
    pub max_iter: u32,
}

impl Default for ReturnMapOptions {
    fn default() -> Self {
        Self {
            step: 1e-4,
            settle_hops: 30,
            tol: 1e-8,
            max_iter: 20,
        }
    }
}

/// The return map at its fixed point.
#[derive(Clone, Debug, PartialEq)]
pub struct ReturnMap {
    /// The target apex height, m.
    pub target: f64,
    /// The period-1 fixed point `(y_max*, L_td*)`, m.
    pub fixed_point: [f64; 2],
    /// The controller's setting at the fixed point, m.
    pub setting: f64,
    /// `dF/dx` at the fixed point, rows and columns in [`STATE_NAMES`] order.
    pub jacobian: Matrix2<f64>,
    /// Eigenvalues `(re, im)` of the Jacobian, largest modulus first.
    pub eigenvalues: [(f64, f64); 2],
    /// `|F(x*) - x*|` (max norm) at the returned fixed point, m.
    pub residual: f64,
    /// Newton iterations taken.
    pub iterations: u32,
}

impl ReturnMap {
    /// The largest eigenvalue modulus: below 1 the fixed point is stable.
    pub fn spectral_radius(&self) -> f64 {
        let (re, im) = self.eigenvalues[0];
        re.hypot(im)
    }
}

/// Why no return map was computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StabilityError {
    /// The scenario or the environment rejected the set-up.
    #[error(transparent)]
    Core(#[from] HopperError),
    /// The target is outside what a vertical hop can have.
    #[error(
        "target = {target} m is out of range; allowed ({lo}, {hi}] (above the lift-off height)"
    )]
    BadTarget { target: f64, lo: f64, hi: f64 },
    /// An option is outside its range.
    #[error("{field} = {value} is out of range; allowed [{lo}, {hi}]")]
    BadOption {
        field: &'static str,
        value: f64,
        lo: f64,
        hi: f64,
    },
    /// A hop of the map failed (the controller cannot hop at this target).
    #[error("the hop from apex y_max = {y_max} m, l_td = {l_td} m failed: {reason}")]
    HopFailed {
        y_max: f64,
        l_td: f64,
        reason: String,
    },
    /// Newton's method did not reach the tolerance.
    #[error("no period-1 fixed point within {iterations} Newton steps (residual {residual} m)")]
    NoFixedPoint { iterations: u32, residual: f64 },
}

/// Highest target accepted, m.
pub const TARGET_MAX: f64 = 5.0;

/// The apex-to-apex return map of `policy` hopping vertically at the apex height
/// `target` (m) on the plant of `scenario` (its overrides; its profile and noise are
/// replaced), at its period-1 fixed point. See the module docs for the state and the
/// method. `policy` is reset once, before the settling hops.
pub fn return_map(
    policy: &mut dyn Policy,
    target: f64,
    scenario: &Scenario,
    opts: &ReturnMapOptions,
) -> Result<ReturnMap, StabilityError> {
    check_option("step", opts.step, 1e-7, 1e-2)?;
    check_option("tol", opts.tol, 1e-14, 1e-3)?;
    check_option("settle_hops", opts.settle_hops as f64, 1.0, 1e4)?;
    check_option("max_iter", opts.max_iter as f64, 1.0, 1e3)?;
    let plant = scenario.sim_config()?.plant;
    let lo = plant.l_max + plant.d_hip;
    if !(target.is_finite() && target > lo && target <= TARGET_MAX) {
        return Err(StabilityError::BadTarget {
            target,
            lo,
            hi: TARGET_MAX,
        });
    }
    let mut sc = scenario.clone();
    sc.profile = vec![Segment {
        hops: opts.settle_hops + 1,
        y_d: target,
        xdot_d: 0.0,
        y_d_end: None,
        xdot_d_end: None,
        heading_deg: None,
        heading_deg_end: None,
    }];
    sc.random_targets = None;
    sc.noise = Noise::default();
    sc.initial = Initial {
        y0: target,
        xdot0: 0.0,
        y0_jitter: 0.0,
    };
    let mut env = HopperEnv::new(sc, ActionMode::Metres)?;
    env.reset(Some(0));
    policy.reset();
    let mut last = [[0.0; 2]; 2];
    for k in 0..opts.settle_hops {
        let obs = env.observation();
        let r = env.step(policy.act(&obs))?;
        if let Some(reason) = r.info.failure {
            return Err(StabilityError::HopFailed {
                y_max: obs.y_max,
                l_td: obs.l_td,
                reason: format!("{reason} (settling hop {})", k + 1),
            });
        }
        last = [last[1], [r.obs.y_max, r.obs.l_td]];
    }
    let template = env.snapshot();
    let mut map = Map {
        env,
        template,
        plant,
        policy,
    };
    // Start between the two last apexes: the middle of a period-2 oscillation.
    let mut x = Vector2::new(
        0.5 * (last[0][0] + last[1][0]),
        0.5 * (last[0][1] + last[1][1]),
    );
    let mut iterations = 0;
    loop {
        let (fx, _) = map.eval(x)?;
        let residual = (fx - x).amax();
        if residual <= opts.tol || iterations >= opts.max_iter {
            if residual > opts.tol {
                return Err(StabilityError::NoFixedPoint {
                    iterations,
                    residual,
                });
            }
            let jacobian = map.jacobian(x, opts.step)?;
            let (_, setting) = map.eval(x)?;
            return Ok(ReturnMap {
                target,
                fixed_point: [x[0], x[1]],
                setting,
                jacobian,
                eigenvalues: eigenvalues(&jacobian),
                residual,
                iterations,
            });
        }
        let j = map.jacobian(x, opts.step)?;
        let step = (j - Matrix2::identity())
            .try_inverse()
            .map(|m| m * (fx - x))
            .ok_or(StabilityError::NoFixedPoint {
                iterations,
                residual,
            })?;
        x -= step;
        iterations += 1;
    }
}

fn check_option(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), StabilityError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(StabilityError::BadOption {
            field,
            value,
            lo,
            hi,
        })
    }
}

/// `ydot_lo-` of a vertical lift-off at `y_lo` whose flight peaks at `y_max`: the
/// plant's stop impact (`ydot_lo+ = m_s / (m_s + m_u) ydot_lo-`) and ballistic flight.
pub fn lift_off_speed_for_apex(plant: &PlantParams, y_max: f64, y_lo: f64) -> f64 {
    (2.0 * plant.g * (y_max - y_lo)).max(0.0).sqrt() * plant.total_mass() / plant.m_s
}

/// Eigenvalues `(re, im)` of a 2x2 matrix, largest modulus first.
pub fn eigenvalues(m: &Matrix2<f64>) -> [(f64, f64); 2] {
    let half_tr = 0.5 * m.trace();
    let disc = half_tr * half_tr - m.determinant();
    let mut ev = if disc >= 0.0 {
        let r = disc.sqrt();
        [(half_tr + r, 0.0), (half_tr - r, 0.0)]
    } else {
        let r = (-disc).sqrt();
        [(half_tr, r), (half_tr, -r)]
    };
    if ev[1].0.hypot(ev[1].1) > ev[0].0.hypot(ev[0].1) {
        ev.swap(0, 1);
    }
    ev
}

struct Map<'a> {
    env: HopperEnv,
    template: hopper_env::env::EnvState,
    plant: PlantParams,
    policy: &'a mut dyn Policy,
}

impl Map<'_> {
    /// `F(x)` and the setting the controller chose.
    fn eval(&mut self, x: Vector2<f64>) -> Result<(Vector2<f64>, f64), StabilityError> {
        let mut st = self.template.clone();
        let dy = x[0] - st.sim.s[Y];
        st.sim.s[Y] += dy;
        st.sim.s[YF] += dy;
        let set = |o: &mut Observation, plant: &PlantParams| {
            o.y_max = x[0];
            o.l_td = x[1];
            o.ydot_lo_minus = lift_off_speed_for_apex(plant, x[0], o.y_lo);
        };
        set(&mut st.obs_true, &self.plant);
        set(&mut st.obs, &self.plant);
        self.env.restore(&st)?;
        let obs = self.env.observation();
        let setting = self.policy.act(&obs);
        let r = self.env.step(setting)?;
        if let Some(reason) = r.info.failure {
            return Err(StabilityError::HopFailed {
                y_max: x[0],
                l_td: x[1],
                reason,
            });
        }
        let next = self.env.true_observation();
        Ok((Vector2::new(next.y_max, next.l_td), setting))
    }

    /// Central-difference Jacobian of `F` at `x`.
    fn jacobian(&mut self, x: Vector2<f64>, h: f64) -> Result<Matrix2<f64>, StabilityError> {
        let mut j = Matrix2::zeros();
        for c in 0..2 {
            let mut e = Vector2::zeros();
            e[c] = h;
            let (fp, _) = self.eval(x + e)?;
            let (fm, _) = self.eval(x - e)?;
            j.set_column(c, &((fp - fm) / (2.0 * h)));
        }
        Ok(j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_2x2_matrices() {
        let m = Matrix2::new(0.0, 1.0, -2.0, -3.0); // roots -1, -2
        assert_eq!(eigenvalues(&m), [(-2.0, 0.0), (-1.0, 0.0)]);
        let rot = Matrix2::new(0.0, -0.5, 0.5, 0.0);
        let ev = eigenvalues(&rot);
        assert_eq!(ev[0].0, 0.0);
        assert!((ev[0].1.abs() - 0.5).abs() < 1e-15);
        assert_eq!(ev[0].1, -ev[1].1);
    }
}
