//! Dormand-Prince 5(4) with Hairer's 4th-order dense output.
//!
//! Written here rather than taken from a crate because the simulator needs three things
//! together that the Rust ODE crates do not give at once: a fixed-size stack state (no
//! heap allocation inside a hop), direct access to the dense output of each accepted step
//! so that events are located on the interpolant (never by a sign check after a step),
//! and restarting from an event state with the previous step-size proposal kept.

use nalgebra::SVector;

/// One accepted step with everything needed to interpolate inside it.
#[derive(Clone, Copy, Debug)]
pub struct DenseStep<const N: usize> {
    /// Start of the step (independent variable, s in the simulator).
    pub t0: f64,
    /// Length of the step.
    pub h: f64,
    /// State at `t0`.
    pub y0: SVector<f64, N>,
    /// State at `t0 + h`.
    pub y1: SVector<f64, N>,
    /// f(t1, y1): the first stage of the next step (FSAL).
    pub f1: SVector<f64, N>,
    rc2: SVector<f64, N>,
    rc3: SVector<f64, N>,
    rc4: SVector<f64, N>,
    rc5: SVector<f64, N>,
}

impl<const N: usize> DenseStep<N> {
    /// End of the step, `t0 + h`.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// State at `t0 + theta h`, theta in [0, 1].
    #[inline]
    pub fn at_fraction(&self, theta: f64) -> SVector<f64, N> {
        let th1 = 1.0 - theta;
        self.y0 + (self.rc2 + (self.rc3 + (self.rc4 + self.rc5 * th1) * theta) * th1) * theta
    }
}

/// Why [`Dopri5::step`] gave no step.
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

/// Named options of [`Dopri5`]; build one with [`Dopri5Options::new`] and the `with_*`
/// methods. See docs/integrator.md.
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
/// [`integrate`] move the step size.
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

/// Adaptive Dormand-Prince stepper. Built from [`Dopri5Options`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5 {
    s: StepSize,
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

/// DOPRI5's controller (Hairer's beta = 0.04; 0.17 = 1/5 - 0.75 beta).
const DOPRI5_CONTROL: Controller = Controller {
    alpha: 0.17,
    beta: 0.04,
    fac_min: 0.2,
    fac_max: 10.0,
    reject_exp: 0.2,
};

// Butcher tableau of Dormand & Prince (1980), error and dense-output weights from
// Hairer, Norsett & Wanner, "Solving ODEs I", dopri5.f.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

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

step_size_stepper!(Dopri5);

impl Dopri5 {
    /// Takes one accepted step from `(t, y)` whose derivative is `f0`, retrying with
    /// smaller steps until the local error is within tolerance.
    /// Returns the step and the number of rejected attempts.
    #[inline]
    pub fn step<const N: usize, F>(
        &mut self,
        f: &F,
        t: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
    ) -> Result<(DenseStep<N>, u32), StepError>
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        let mut rejected = 0u32;
        let mut h = self.s.first_trial();
        loop {
            self.s.check_trial(t, h)?;
            let k1 = *f0;
            let k2 = f(t + C2 * h, &(y + k1 * (A21 * h)));
            let k3 = f(t + C3 * h, &(y + (k1 * A31 + k2 * A32) * h));
            let k4 = f(t + C4 * h, &(y + (k1 * A41 + k2 * A42 + k3 * A43) * h));
            let k5 = f(
                t + C5 * h,
                &(y + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
            );
            let k6 = f(
                t + h,
                &(y + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
            );
            let y1 = y + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
            let k7 = f(t + h, &y1);
            let err_vec = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
            let mut sum = 0.0;
            for i in 0..N {
                let sc = self.s.scale(i, y[i], y1[i]);
                let e = err_vec[i] / sc;
                sum += e * e;
            }
            let err = (sum / N as f64).sqrt();
            if !err.is_finite() {
                h = self.s.after_non_finite(t, h, y, f0)?;
                rejected += 1;
                continue;
            }
            if err <= 1.0 {
                self.s.accept(&DOPRI5_CONTROL, err, h, rejected);
                let ydiff = y1 - y;
                let bspl = k1 * h - ydiff;
                let rc4 = ydiff - k7 * h - bspl;
                let rc5 = (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h;
                return Ok((
                    DenseStep {
                        t0: t,
                        h,
                        y0: *y,
                        y1,
                        f1: k7,
                        rc2: ydiff,
                        rc3: bspl,
                        rc4,
                        rc5,
                    },
                    rejected,
                ));
            }
            h = StepSize::after_reject(&DOPRI5_CONTROL, err, h);
            rejected += 1;
        }
    }
}

/// Options of [`integrate`]: the stepper tolerances, the tolerances that choose the
/// first step, and the step budget.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpanOptions {
    /// Relative tolerance of the local error (to [`Dopri5Options::rtol`]).
    pub rtol: f64,
    /// Absolute tolerance of the local error (to [`Dopri5Options::atol`]).
    pub atol: f64,
    /// Relative tolerance with which [`initial_step`] scales component 0.
    pub first_step_rtol: f64,
    /// Absolute tolerance with which [`initial_step`] scales component 0.
    pub first_step_atol: f64,
    /// Upper limit on accepted + rejected steps.
    pub max_steps: u32,
}

/// Why [`integrate`] stopped before the end of its span.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpanError<E, const N: usize> {
    /// The span ends or the initial state are not finite, or the span is negative.
    BadSpan,
    /// The derivative at the start is not finite.
    NonFiniteStart,
    /// A step failed; `(s, y)` is the last accepted point.
    Step {
        /// The stepper's error.
        error: StepError,
        /// Independent variable of the last accepted point.
        s: f64,
        /// State at the last accepted point.
        y: SVector<f64, N>,
    },
    /// More than [`SpanOptions::max_steps`] steps; `(s, y)` is where they ran out.
    StepLimit {
        /// Independent variable where the budget ran out.
        s: f64,
        /// State there.
        y: SVector<f64, N>,
    },
    /// The caller's check ended the integration.
    Stopped(E),
}

/// Smallest step of [`integrate`], as a fraction of its span.
pub const SPAN_H_MIN: f64 = 1e-13;
/// [`integrate`] is done when less than this fraction of the span remains.
pub const SPAN_END_TOL: f64 = 1e-14;
/// [`integrate`] stretches a last step by up to this factor to land on the end rather
/// than leave a sliver.
pub const LAST_STEP_STRETCH: f64 = 1.01;

/// Integrates `dy/ds = f(s, y)` from `s0` to `s1 >= s0` with [`Dopri5`], landing on
/// `s1` exactly. The first step comes from [`initial_step`]. After each accepted step,
/// `check(s, y)` returning an error ends the integration with it.
pub fn integrate<const N: usize, F, S, E>(
    f: &F,
    (s0, s1): (f64, f64),
    y0: SVector<f64, N>,
    opts: &SpanOptions,
    check: S,
) -> Result<SVector<f64, N>, SpanError<E, N>>
where
    F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    S: Fn(f64, &SVector<f64, N>) -> Option<E>,
{
    if !(s0.is_finite() && s1.is_finite() && y0.iter().all(|v| v.is_finite())) {
        return Err(SpanError::BadSpan);
    }
    let span = s1 - s0;
    if span < 0.0 {
        return Err(SpanError::BadSpan);
    }
    if span == 0.0 {
        return Ok(y0);
    }
    let f0 = f(s0, &y0);
    if !f0.iter().all(|v| v.is_finite()) {
        return Err(SpanError::NonFiniteStart);
    }
    let h0 = initial_step(f, s0, &y0, &f0, span, opts);
    let mut dp = Dopri5::new(
        &Dopri5Options::new(opts.rtol, opts.atol, span, span * SPAN_H_MIN).with_first_step(h0),
    );

    let mut s = s0;
    let mut y = y0;
    let mut f_cur = f0;
    let mut steps = 0u32;
    loop {
        let remaining = s1 - s;
        if remaining <= span * SPAN_END_TOL {
            return Ok(y);
        }
        let last = dp.s.h * LAST_STEP_STRETCH >= remaining;
        if last {
            dp.s.h = remaining;
        }
        let (st, rejected) = match dp.step(f, s, &y, &f_cur) {
            Ok(r) => r,
            Err(error) => return Err(SpanError::Step { error, s, y }),
        };
        steps += 1 + rejected;
        s = if last && st.h == remaining {
            s1
        } else {
            st.t1()
        };
        y = st.y1;
        f_cur = st.f1;
        if let Some(e) = check(s, &y) {
            return Err(SpanError::Stopped(e));
        }
        if s >= s1 {
            return Ok(y);
        }
        if steps >= opts.max_steps {
            return Err(SpanError::StepLimit { s, y });
        }
    }
}

/// Hairer, Norsett & Wanner's starting step (dopri5.f `hinit`) on component 0, with
/// the tolerances `first_step_rtol` and `first_step_atol` of `opts`, at most `span`.
pub fn initial_step<const N: usize, F>(
    f: &F,
    s0: f64,
    y0: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    span: f64,
    opts: &SpanOptions,
) -> f64
where
    F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    // The numbers below are hinit's own.
    let sk = opts.first_step_atol + opts.first_step_rtol * y0[0].abs();
    let d0 = (y0[0] / sk).abs();
    let d1 = (f0[0] / sk).abs();
    let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6 * span
    } else {
        0.01 * d0 / d1
    };
    h0 = h0.min(span);
    let y1 = y0 + f0 * h0;
    let f1 = f(s0 + h0, &y1);
    let d2 = ((f1[0] - f0[0]) / sk).abs() / h0;
    if !d2.is_finite() {
        return h0 * 0.1;
    }
    let dm = d1.max(d2);
    let h1 = if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6 * span)
    } else {
        (0.01 / dm).powf(0.2)
    };
    (100.0 * h0).min(h1).min(span)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn harmonic_oscillator_is_accurate_and_dense_output_matches() {
        let f = |_t: f64, y: &Vector2<f64>| Vector2::new(y[1], -y[0]);
        let mut dp = Dopri5::new(&Dopri5Options::new(1e-10, 1e-12, 0.1, 1e-14));
        let mut t = 0.0;
        let mut y = Vector2::new(1.0, 0.0);
        let mut f0 = f(t, &y);
        let mut worst_dense: f64 = 0.0;
        while t < 10.0 {
            let (st, _) = dp.step(&f, t, &y, &f0).unwrap();
            let mid = st.at_fraction(0.5);
            let tm = st.t0 + 0.5 * st.h;
            worst_dense = worst_dense.max((mid[0] - tm.cos()).abs());
            t = st.t1();
            y = st.y1;
            f0 = st.f1;
        }
        assert!(
            (y[0] - t.cos()).abs() < 1e-8,
            "y0 err {}",
            (y[0] - t.cos()).abs()
        );
        assert!(worst_dense < 1e-8, "dense err {worst_dense}");
    }

    #[test]
    fn dense_output_hits_the_endpoints() {
        let f = |_t: f64, y: &Vector2<f64>| Vector2::new(y[1], -4.0 * y[0]);
        let mut dp = Dopri5::new(&Dopri5Options::new(1e-6, 1e-9, 0.5, 1e-14));
        let y = Vector2::new(0.3, 1.0);
        let (st, _) = dp.step(&f, 0.0, &y, &f(0.0, &y)).unwrap();
        assert!((st.at_fraction(0.0) - y).norm() < 1e-15);
        assert!((st.at_fraction(1.0) - st.y1).norm() < 1e-14);
    }

    #[test]
    fn underflow_is_reported_not_looped() {
        // Finite-time blow-up: y' = y^2 from y = 1 explodes at t = 1.
        let f = |_t: f64, y: &SVector<f64, 1>| SVector::<f64, 1>::new(y[0] * y[0]);
        let mut dp = Dopri5::new(&Dopri5Options::new(1e-10, 1e-12, 0.1, 1e-9));
        let mut t = 0.0;
        let mut y = SVector::<f64, 1>::new(1.0);
        let mut f0 = f(t, &y);
        let mut failed = false;
        for _ in 0..100_000 {
            match dp.step(&f, t, &y, &f0) {
                Ok((st, _)) => {
                    t = st.t1();
                    y = st.y1;
                    f0 = st.f1;
                }
                Err(_) => {
                    failed = true;
                    break;
                }
            }
        }
        assert!(failed && t < 1.0);
    }

    #[test]
    fn the_retry_loop_ends_for_a_nan_error_norm_and_no_step_floor() {
        // Every trial state gives a NaN derivative; the start is finite, so the loop
        // shrinks the step: it must stop at H_FLOOR even with h_min = 0 and atol = 0.
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let f = |t: f64, y: &Vector2<f64>| {
                if t > 0.0 {
                    Vector2::new(f64::NAN, f64::NAN)
                } else {
                    Vector2::new(y[1], -y[0])
                }
            };
            let opts = Dopri5Options::new(1e-7, 0.0, 0.1, 0.0).with_fast_components(&[1], 0.0);
            let mut dp = Dopri5::new(&opts);
            let y = Vector2::new(1.0, 0.0);
            let _ = tx.send(dp.step(&f, 0.0, &y, &f(0.0, &y)));
        });
        match rx.recv_timeout(std::time::Duration::from_secs(10)) {
            Ok(Err(StepError::Underflow { h, .. })) => assert!(h < H_FLOOR, "{h}"),
            other => panic!("expected an underflow within 10 s, got {other:?}"),
        }
    }

    fn exp_options(max_steps: u32) -> SpanOptions {
        SpanOptions {
            rtol: 1e-10,
            atol: 1e-12,
            first_step_rtol: 1e-10,
            first_step_atol: 1e-12,
            max_steps,
        }
    }

    #[test]
    fn span_driver_lands_on_the_end_and_reports_its_stops() {
        let f = |_s: f64, y: &SVector<f64, 1>| *y;
        let y0 = SVector::<f64, 1>::new(1.0);
        let none = |_: f64, _: &SVector<f64, 1>| None::<&str>;
        let y = integrate(&f, (0.0, 1.0), y0, &exp_options(10_000), none).unwrap();
        assert!((y[0] - 1f64.exp()).abs() < 1e-8, "{}", y[0]);
        assert_eq!(
            integrate(&f, (1.0, 0.0), y0, &exp_options(10), none),
            Err(SpanError::BadSpan)
        );
        match integrate(&f, (0.0, 50.0), y0, &exp_options(3), none) {
            Err(SpanError::StepLimit { s, y }) => assert!(s < 50.0 && y[0] > 1.0),
            other => panic!("expected the step limit, got {other:?}"),
        }
        let stop = |s: f64, _: &SVector<f64, 1>| (s > 0.5).then_some("past half");
        assert_eq!(
            integrate(&f, (0.0, 1.0), y0, &exp_options(10_000), stop),
            Err(SpanError::Stopped("past half"))
        );
    }
}
