//! The span driver: [`integrate`] carries `dy/ds = f(s, y)` over a whole interval with
//! [`Dopri5`], choosing its first step by Hairer's rule (the baselines' ODEs; the
//! simulator steps phase by phase through [`super::stepper`] instead).

use nalgebra::SVector;

use super::dopri5::Dopri5;
use super::{Dopri5Options, StepError};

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
