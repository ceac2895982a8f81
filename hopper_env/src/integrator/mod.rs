//! The integrator (docs/integrator.md): the step control and options that every method
//! shares, beside one file a method ([`dopri5`], [`dop853`], [`rodas5p`]), the trait
//! through which the simulator drives them ([`stepper`]) and DOPRI5's span driver
//! ([`span`]). The methods depend on this module, never the reverse, so it names none
//! of them.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::error::{check_count, check_range, HopperError};

pub mod dop853;
pub mod dopri5;
pub mod rodas5p;
pub mod span;
pub mod stepper;

/// Why a stepper's `step` ([`dopri5::Dopri5::step`] and the others) gave no step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepError {
    /// The step size fell below `h_min`.
    Underflow {
        /// Where the step started.
        t: f64,
        /// The rejected step size.
        h: f64,
    },
    /// The derivative or the new state is not finite.
    NonFinite {
        /// Where the step started.
        t: f64,
    },
}

/// Absolute floor of the step size, s: below it a step is an underflow whatever
/// `h_min` says, so the retry loop ends even for a NaN error norm or `h_min = 0` (see
/// docs/integrator.md, Limits).
pub const H_FLOOR: f64 = 1e-300;

/// First step proposal when the options give none (capped by `h_max`).
pub const DEFAULT_FIRST_STEP: f64 = 1e-4;

/// Named options of a stepper (of every method, after [`dopri5::Dopri5`]); build one
/// with [`Dopri5Options::new`] and the `with_*` methods. See docs/integrator.md.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5Options {
    /// Relative tolerance of the local error.
    pub rtol: f64,
    /// Absolute tolerance of the local error (state units).
    pub atol: f64,
    /// Largest step.
    pub h_max: f64,
    /// Smallest step before [`StepError::Underflow`].
    pub h_min: f64,
    /// Components whose bit is set here are held to `atol_fast` instead of `atol`.
    pub fast_mask: u32,
    /// Absolute tolerance of the components in `fast_mask`.
    pub atol_fast: f64,
    /// Size of the first attempted step; `None` takes [`DEFAULT_FIRST_STEP`].
    pub first_step: Option<f64>,
}

impl Dopri5Options {
    /// Tolerances and step bounds; no fast components, the default first step.
    pub fn new(rtol: f64, atol: f64, h_max: f64, h_min: f64) -> Self {
        Self {
            rtol,
            atol,
            h_max,
            h_min,
            fast_mask: 0,
            atol_fast: atol,
            first_step: None,
        }
    }

    /// Holds the components in `fast` (indices below 32) to `atol_fast`.
    pub fn with_fast_components(mut self, fast: &[usize], atol_fast: f64) -> Self {
        self.fast_mask = fast.iter().fold(0, |m, &i| m | (1 << i));
        self.atol_fast = atol_fast;
        self
    }

    /// Starts with a step of `h` (still capped by `h_max`).
    pub fn with_first_step(mut self, h: f64) -> Self {
        self.first_step = Some(h);
        self
    }
}

/// Tolerances, step bounds and step-size state of an adaptive stepper (the proposal
/// carries over from step to step), the same for both methods (docs/integrator.md,
/// Step control). The fields are private to the crate so that only the steppers and
/// [`span::integrate`] move the step size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSize {
    pub(crate) rtol: f64,
    pub(crate) atol: f64,
    pub(crate) h_max: f64,
    pub(crate) h_min: f64,
    pub(crate) fast_mask: u32,
    pub(crate) atol_fast: f64,
    /// Proposed size of the next step.
    pub(crate) h: f64,
    pub(crate) err_old: f64,
}

impl StepSize {
    /// The options `opts`, before the first step.
    pub fn new(opts: &Dopri5Options) -> Self {
        Self::from_parts(
            opts,
            opts.first_step
                .unwrap_or(DEFAULT_FIRST_STEP)
                .min(opts.h_max),
            ERR_OLD_INITIAL,
        )
    }

    /// The options `opts` (first step aside) in the step-size state `(h, err_old)` (a
    /// restored snapshot).
    pub fn from_parts(opts: &Dopri5Options, h: f64, err_old: f64) -> Self {
        Self {
            rtol: opts.rtol,
            atol: opts.atol,
            h_max: opts.h_max,
            h_min: opts.h_min,
            fast_mask: opts.fast_mask,
            atol_fast: opts.atol_fast,
            h,
            err_old,
        }
    }

    /// Size of the next step attempt (the last proposal).
    pub fn proposed_step(&self) -> f64 {
        self.h
    }

    /// The error norm the PI controller remembers, in [`ERR_OLD_INITIAL`, 1].
    pub fn remembered_error(&self) -> f64 {
        self.err_old
    }

    /// The tolerances and step bounds (first step aside).
    pub fn options(&self) -> Dopri5Options {
        Dopri5Options {
            rtol: self.rtol,
            atol: self.atol,
            h_max: self.h_max,
            h_min: self.h_min,
            fast_mask: self.fast_mask,
            atol_fast: self.atol_fast,
            first_step: None,
        }
    }

    /// The first trial size of a step.
    #[inline]
    pub(crate) fn first_trial(&self) -> f64 {
        self.h.min(self.h_max)
    }

    /// A trial of size `h` from `t` may be taken: an underflow otherwise (a NaN step
    /// size also stops here).
    #[inline]
    pub(crate) fn check_trial(&self, t: f64, h: f64) -> Result<(), StepError> {
        if h.is_nan() || h < self.h_min.max(H_FLOOR) {
            return Err(StepError::Underflow { t, h });
        }
        Ok(())
    }

    /// The size to retry after a trial of size `h` from `(t, y)` with derivative `f0`
    /// came out non-finite: usually a too-large step into a singular region, so shrink
    /// hard, and report only if the state itself is bad.
    #[inline]
    pub(crate) fn after_non_finite<const N: usize>(
        &self,
        t: f64,
        h: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
    ) -> Result<f64, StepError> {
        if !y.iter().all(|v| v.is_finite()) || !f0.iter().all(|v| v.is_finite()) {
            return Err(StepError::NonFinite { t });
        }
        Ok(h * NON_FINITE_SHRINK)
    }

    /// Takes a trial of size `h` with error norm `err` <= 1 after `rejected` rejected
    /// ones: PI control of the next proposal, never above a rejected size.
    #[inline]
    pub(crate) fn accept(&mut self, c: &Controller, err: f64, h: f64, rejected: u32) {
        let fac = SAFETY * err.max(ERR_FLOOR).powf(-c.alpha) * self.err_old.powf(c.beta);
        let fac = fac.clamp(c.fac_min, c.fac_max);
        self.err_old = err.max(ERR_OLD_INITIAL);
        let h_new = (h * fac).min(self.h_max);
        self.h = if rejected > 0 { h_new.min(h) } else { h_new };
    }

    /// The size to retry after a trial of size `h` was rejected with error norm `err` > 1.
    #[inline]
    pub(crate) fn after_reject(c: &Controller, err: f64, h: f64) -> f64 {
        h * (SAFETY * err.powf(-c.reject_exp)).clamp(c.fac_min, 1.0)
    }

    /// Error scale of component `i` over a step from `y_i` to `y1_i`.
    #[inline]
    pub(crate) fn scale(&self, i: usize, y_i: f64, y1_i: f64) -> f64 {
        let atol = if (self.fast_mask >> i) & 1 == 1 {
            self.atol_fast
        } else {
            self.atol
        };
        atol + self.rtol * y_i.abs().max(y1_i.abs())
    }
}

/// Error norm remembered before the first step (dopri5.f's `facold`); also the
/// floor of the remembered norm.
pub const ERR_OLD_INITIAL: f64 = 1e-4;
/// Safety factor on the step-size proposals.
const SAFETY: f64 = 0.9;
/// Floor of the error norm in the PI factor (keeps the power finite).
const ERR_FLOOR: f64 = 1e-10;
/// A non-finite trial step is retried this much smaller.
const NON_FINITE_SHRINK: f64 = 0.1;

/// The constants of a method's step-size controller; the controller itself is
/// [`StepSize`]'s (docs/integrator.md, Step control).
pub(crate) struct Controller {
    /// PI exponents: the factor is `SAFETY err^-alpha err_old^beta`.
    pub(crate) alpha: f64,
    pub(crate) beta: f64,
    /// Bounds of the growth factor of an accepted step.
    pub(crate) fac_min: f64,
    pub(crate) fac_max: f64,
    /// Exponent of the shrink factor after a rejected step.
    pub(crate) reject_exp: f64,
}

/// The constructors and the accessor of a stepper whose whole state is a [`StepSize`]
/// in a field `s` (each method differs only in its stages and constants).
macro_rules! step_size_stepper {
    ($stepper:ty) => {
        impl $stepper {
            /// A stepper with the options `opts`.
            pub fn new(opts: &$crate::integrator::Dopri5Options) -> Self {
                Self {
                    s: $crate::integrator::StepSize::new(opts),
                }
            }

            /// A stepper in the step-size state `s` (a restored snapshot).
            pub fn from_step_size(s: $crate::integrator::StepSize) -> Self {
                Self { s }
            }

            /// Its tolerances, step bounds and step-size state.
            pub fn step_size(&self) -> &$crate::integrator::StepSize {
                &self.s
            }
        }
    };
}
pub(crate) use step_size_stepper;

/// The integration method of the simulator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", try_from = "String")]
pub enum Method {
    /// Dormand-Prince 5(4), 6 evaluations a step, dense output of order 4 for free.
    #[default]
    Dopri5,
    /// Hairer's DOP853, 12 evaluations a step, dense output of order 7 for 3 more.
    Dop853,
    /// Steinebach's Rodas5P, a linearly implicit (Rosenbrock) 5(4) method: a
    /// difference Jacobian (N evaluations) and 8 evaluations a step, dense output of
    /// order 4 for free.
    Rodas5p,
}

impl Method {
    /// Every method, in the order of this enum.
    pub const ALL: [Method; 3] = [Method::Dopri5, Method::Dop853, Method::Rodas5p];

    /// The method's name in `integrator.method`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Method::Dopri5 => "dopri5",
            Method::Dop853 => "dop853",
            Method::Rodas5p => "rodas5p",
        }
    }
}

impl TryFrom<String> for Method {
    type Error = String;

    // serde's own message for an unknown variant names neither the field nor, through
    // the scenario's merged section, where it came from.
    fn try_from(s: String) -> Result<Self, String> {
        Method::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| {
                format!(
                    "integrator.method = '{s}' is not a method; allowed: {}",
                    Method::ALL.map(Method::as_str).join(", ")
                )
            })
    }
}

/// Options of the integrator and of the hang guards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorOptions {
    /// The Runge-Kutta method (docs/integrator.md, Method).
    pub method: Method,
    /// Relative tolerance of the local error.
    pub rtol: f64,
    /// Absolute tolerance of the local error (state units).
    pub atol: f64,
    /// Absolute tolerance of the light, fast coordinates (foot position and velocity,
    /// body pitch rate). Their local errors hardly reach the apex height, and holding
    /// them to `atol` cost a third more steps on lateral runs for no change there; the
    /// 100-fold tightening test guards the choice.
    pub atol_fast: f64,
    /// Largest step, s.
    pub h_max: f64,
    /// Smallest step before the integrator gives up, s.
    pub h_min: f64,
    /// Event times are located to this accuracy, s.
    pub event_tol: f64,
    /// A phase longer than this (simulated) is an integrator failure, s.
    pub max_phase_time: f64,
    /// A phase taking more accepted + rejected steps than this is an integrator failure.
    pub max_phase_steps: u32,
    /// A hop with more transitions (events) than this is an integrator failure: the
    /// guards are chattering.
    pub max_transitions: u32,
    /// The work budget of one hop: accepted + rejected steps + transitions, over all
    /// its phases. A hop that needs more is an integrator failure; the range's top,
    /// [`MAX_HOP_STEPS_LIMIT`], keeps any hop well under 0.1 s (see docs/integrator.md,
    /// Limits).
    pub max_hop_steps: u32,
}

/// Default of [`IntegratorOptions::max_hop_steps`]: about 40 times the work of the
/// costliest hop of the shipped scenarios (253 steps).
pub const MAX_HOP_STEPS_DEFAULT: u32 = 10_000;
/// Highest allowed [`IntegratorOptions::max_hop_steps`]: at the costliest steps seen
/// in fuzzing (about 6 us each on a loaded machine), about 0.1 s a hop.
pub const MAX_HOP_STEPS_LIMIT: u32 = 20_000;

impl Default for IntegratorOptions {
    fn default() -> Self {
        Self {
            // The cheapest method of the measured sweep, at the loosest tolerances
            // that hold the accuracy constraint ten times over (docs/integrator.md,
            // Accuracy).
            method: Method::Dop853,
            rtol: 1e-6,
            atol: 1e-7,
            atol_fast: 1e-5,
            h_max: 0.02,
            h_min: 1e-13,
            event_tol: 1e-12,
            max_phase_time: 5.0,
            max_phase_steps: 100_000,
            max_transitions: 10_000,
            max_hop_steps: MAX_HOP_STEPS_DEFAULT,
        }
    }
}

impl IntegratorOptions {
    /// The stepper options: these tolerances and step bounds, with the components
    /// `fast` held to `atol_fast` (the simulator's are
    /// [`crate::dynamics::FAST_COMPONENTS`]; the state layout is the model's, so the
    /// caller names them).
    pub fn stepper_options(&self, fast: &[usize]) -> Dopri5Options {
        Dopri5Options::new(self.rtol, self.atol, self.h_max, self.h_min)
            .with_fast_components(fast, self.atol_fast)
    }

    /// Checks every field against its allowed range (the error names it).
    pub fn validate(&self) -> Result<(), HopperError> {
        check_range("integrator.rtol", self.rtol, 1e-15, 1e-2)?;
        check_range("integrator.atol", self.atol, 1e-16, 1e-2)?;
        check_range("integrator.atol_fast", self.atol_fast, 1e-16, 1e-2)?;
        check_range("integrator.h_max", self.h_max, 1e-6, 1.0)?;
        check_range("integrator.h_min", self.h_min, 1e-16, 1e-6)?;
        check_range("integrator.event_tol", self.event_tol, 1e-15, 1e-9)?;
        check_range(
            "integrator.max_phase_time",
            self.max_phase_time,
            0.01,
            1000.0,
        )?;
        check_count(
            "integrator.max_phase_steps",
            self.max_phase_steps,
            10,
            10_000_000,
        )?;
        check_count(
            "integrator.max_transitions",
            self.max_transitions,
            10,
            1_000_000,
        )?;
        check_count(
            "integrator.max_hop_steps",
            self.max_hop_steps,
            10,
            MAX_HOP_STEPS_LIMIT,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transition_limit_is_validated_with_its_range() {
        let mut o = IntegratorOptions::default();
        assert_eq!(o.max_transitions, 10_000);
        assert!(o.validate().is_ok());
        o.max_transitions = 5;
        let msg = o.validate().unwrap_err().to_string();
        assert!(
            msg.contains("integrator.max_transitions") && msg.contains("[10, 1000000]"),
            "{msg}"
        );
    }
}
