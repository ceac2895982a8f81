//! Dormand-Prince 5(4) with Hairer's 4th-order dense output.
//!
//! Written here rather than taken from a crate because the simulator needs three things
//! together that the Rust ODE crates do not give at once: a fixed-size stack state (no
//! heap allocation inside a hop), direct access to the dense output of each accepted step
//! so that events are located on the interpolant (never by a sign check after a step),
//! and restarting from an event state with the previous step-size proposal kept.

use nalgebra::SVector;

use super::{step_size_stepper, Controller, StepError, StepSize};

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

/// Adaptive Dormand-Prince stepper. Built from [`Dopri5Options`](super::Dopri5Options).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5 {
    // The span driver (`super::span`) sets the proposal to land on its end.
    pub(super) s: StepSize,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::{Dopri5Options, H_FLOOR};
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
}
