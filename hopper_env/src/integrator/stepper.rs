//! The integration method as the simulator sees it (`integrator.method`, see
//! docs/integrator.md, Method): one trait over [`Dopri5`], [`Dop853`] and [`Rodas5p`] so that a
//! phase is integrated by one generic loop, monomorphised per method, and the
//! step-size state of either in one serialised form.

use nalgebra::{Const, DimMin, SVector};
use serde::{Deserialize, Serialize};

use super::dop853::{self, Dop853, Dop853Dense, Dop853Step};
use super::dopri5::{DenseStep, Dopri5};
use super::rodas5p::{self, Rodas5p, Rodas5pStep};
use super::{Dopri5Options, Method, StepError, StepSize};

/// An accepted step as the simulator uses it: its ends and the derivative at the end.
pub trait AcceptedStep<const N: usize>: Copy {
    /// Start of the step.
    fn start(&self) -> f64;
    /// Length of the step.
    fn size(&self) -> f64;
    /// State at the end.
    fn end_state(&self) -> &SVector<f64, N>;
    /// f at the end (the next step's first stage).
    fn end_derivative(&self) -> &SVector<f64, N>;
}

/// The continuous extension of an accepted step.
pub trait Interpolant<const N: usize> {
    /// State at `t0 + theta h`, theta in [0, 1].
    fn at_fraction(&self, theta: f64) -> SVector<f64, N>;
}

/// An adaptive one-step method with dense output (Runge-Kutta or Rosenbrock).
pub trait RkStepper<const N: usize>: Copy {
    /// What an accepted step returns.
    type Step: AcceptedStep<N>;
    /// Its interpolant.
    type Dense: Interpolant<N>;
    /// Evaluations of `f` of an accepted step without retries, beyond its first stage.
    const EVALS_PER_STEP: u32;
    /// Evaluations of `f` that [`RkStepper::dense`] costs.
    const EVALS_PER_DENSE: u32;

    /// One accepted step and the number of rejected attempts (see [`Dopri5::step`]).
    fn step<F>(
        &mut self,
        f: &F,
        t: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
    ) -> Result<(Self::Step, u32), StepError>
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>;

    /// The interpolant of `step`, which was taken with the vector field `f`.
    fn dense<F>(step: &Self::Step, f: &F) -> Self::Dense
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>;

    /// The stepper in the simulator's state.
    fn into_state(self) -> StepperState;
}

/// Every method's accepted step keeps its start `t0`, length `h`, end state `y1` and the
/// derivative there `f1` under these names.
macro_rules! accepted_step {
    ($($step:ident),+) => {$(
        impl<const N: usize> AcceptedStep<N> for $step<N> {
            fn start(&self) -> f64 {
                self.t0
            }
            fn size(&self) -> f64 {
                self.h
            }
            fn end_state(&self) -> &SVector<f64, N> {
                &self.y1
            }
            fn end_derivative(&self) -> &SVector<f64, N> {
                &self.f1
            }
        }
    )+};
}

accepted_step!(DenseStep, Dop853Step, Rodas5pStep);

impl<const N: usize> Interpolant<N> for DenseStep<N> {
    #[inline]
    fn at_fraction(&self, theta: f64) -> SVector<f64, N> {
        DenseStep::at_fraction(self, theta)
    }
}

impl<const N: usize> RkStepper<N> for Dopri5 {
    type Step = DenseStep<N>;
    type Dense = DenseStep<N>;
    const EVALS_PER_STEP: u32 = 6;
    const EVALS_PER_DENSE: u32 = 0;

    #[inline]
    fn step<F>(
        &mut self,
        f: &F,
        t: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
    ) -> Result<(Self::Step, u32), StepError>
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        Dopri5::step(self, f, t, y, f0)
    }

    #[inline]
    fn dense<F>(step: &Self::Step, _f: &F) -> Self::Dense
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        *step
    }

    fn into_state(self) -> StepperState {
        StepperState::Dopri5(self)
    }
}

impl<const N: usize> Interpolant<N> for Dop853Dense<N> {
    #[inline]
    fn at_fraction(&self, theta: f64) -> SVector<f64, N> {
        Dop853Dense::at_fraction(self, theta)
    }
}

impl<const N: usize> RkStepper<N> for Dop853 {
    type Step = Dop853Step<N>;
    type Dense = Dop853Dense<N>;
    const EVALS_PER_STEP: u32 = dop853::EVALS_PER_STEP;
    const EVALS_PER_DENSE: u32 = dop853::EVALS_PER_DENSE;

    #[inline]
    fn step<F>(
        &mut self,
        f: &F,
        t: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
    ) -> Result<(Self::Step, u32), StepError>
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        Dop853::step(self, f, t, y, f0)
    }

    fn dense<F>(step: &Self::Step, f: &F) -> Self::Dense
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        step.dense(f)
    }

    fn into_state(self) -> StepperState {
        StepperState::Dop853(self)
    }
}

impl<const N: usize> Interpolant<N> for Rodas5pStep<N> {
    #[inline]
    fn at_fraction(&self, theta: f64) -> SVector<f64, N> {
        Rodas5pStep::at_fraction(self, theta)
    }
}

// The bound holds for every N nalgebra can name (its LU needs the dimension as a type).
impl<const N: usize> RkStepper<N> for Rodas5p
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    type Step = Rodas5pStep<N>;
    type Dense = Rodas5pStep<N>;
    const EVALS_PER_STEP: u32 = rodas5p::evals_per_step(N);
    const EVALS_PER_DENSE: u32 = 0;

    #[inline]
    fn step<F>(
        &mut self,
        f: &F,
        t: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
    ) -> Result<(Self::Step, u32), StepError>
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        Rodas5p::step(self, f, t, y, f0)
    }

    #[inline]
    fn dense<F>(step: &Self::Step, _f: &F) -> Self::Dense
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        *step
    }

    fn into_state(self) -> StepperState {
        StepperState::Rodas5p(self)
    }
}

/// The step-size state of the simulator's method (what a snapshot saves). Serialised
/// as one object: `method` and the fields of [`Dopri5`]; a snapshot without `method`
/// (written before DOP853 existed) is a DOPRI5 one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "StepperRepr", from = "StepperRepr")]
pub enum StepperState {
    /// Dormand-Prince 5(4).
    Dopri5(Dopri5),
    /// DOP853.
    Dop853(Dop853),
    /// Rodas5P.
    Rodas5p(Rodas5p),
}

impl StepperState {
    /// A fresh stepper of `method` with the options `opts`.
    pub fn new(method: Method, opts: &Dopri5Options) -> Self {
        Self::with_step_size(method, StepSize::new(opts))
    }

    /// A stepper of `method` in the step-size state `s`.
    fn with_step_size(method: Method, s: StepSize) -> Self {
        match method {
            Method::Dopri5 => Self::Dopri5(Dopri5::from_step_size(s)),
            Method::Dop853 => Self::Dop853(Dop853::from_step_size(s)),
            Method::Rodas5p => Self::Rodas5p(Rodas5p::from_step_size(s)),
        }
    }

    /// The method.
    pub fn method(&self) -> Method {
        match self {
            Self::Dopri5(_) => Method::Dopri5,
            Self::Dop853(_) => Method::Dop853,
            Self::Rodas5p(_) => Method::Rodas5p,
        }
    }

    /// The tolerances, step bounds and step-size state.
    pub fn step_size(&self) -> &StepSize {
        match self {
            Self::Dopri5(s) => s.step_size(),
            Self::Dop853(s) => s.step_size(),
            Self::Rodas5p(s) => s.step_size(),
        }
    }

    /// The tolerances and step bounds.
    pub fn options(&self) -> Dopri5Options {
        self.step_size().options()
    }

    /// Size of the next step attempt.
    pub fn proposed_step(&self) -> f64 {
        self.step_size().proposed_step()
    }

    /// The error norm the PI controller remembers.
    pub fn remembered_error(&self) -> f64 {
        self.step_size().remembered_error()
    }
}

/// The serialised form of [`StepperState`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StepperRepr {
    #[serde(default)]
    method: Method,
    rtol: f64,
    atol: f64,
    h_max: f64,
    h_min: f64,
    fast_mask: u32,
    atol_fast: f64,
    h: f64,
    err_old: f64,
}

impl From<StepperState> for StepperRepr {
    fn from(s: StepperState) -> Self {
        let o = s.options();
        Self {
            method: s.method(),
            rtol: o.rtol,
            atol: o.atol,
            h_max: o.h_max,
            h_min: o.h_min,
            fast_mask: o.fast_mask,
            atol_fast: o.atol_fast,
            h: s.proposed_step(),
            err_old: s.remembered_error(),
        }
    }
}

impl From<StepperRepr> for StepperState {
    fn from(r: StepperRepr) -> Self {
        let o = Dopri5Options {
            rtol: r.rtol,
            atol: r.atol,
            h_max: r.h_max,
            h_min: r.h_min,
            fast_mask: r.fast_mask,
            atol_fast: r.atol_fast,
            first_step: None,
        };
        Self::with_step_size(r.method, StepSize::from_parts(&o, r.h, r.err_old))
    }
}
