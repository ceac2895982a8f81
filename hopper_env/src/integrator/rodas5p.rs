//! Rodas5P: the linearly implicit (Rosenbrock) method of order 5 of Steinebach
//! ("Construction of Rosenbrock-Wanner method Rodas5P and numerical benchmarks within
//! the Julia Differential Equations package", BIT 2023): eight stages, an embedded
//! solution of order 4, stiffly accurate and L-stable, with a dense output of order 4
//! from the stages (see docs/integrator.md, Rodas5P). Its stability does not bound the
//! step on the stiff linear modes of the flight phase, which limit the explicit methods.
//! The step-size state and options are the integrator's ([`StepSize`]).

use nalgebra::{Const, DimMin, SMatrix, SVector};

use super::{step_size_stepper, Controller, StepError, StepSize};

/// One accepted Rodas5P step with its dense output (built from the stages, so free).
#[derive(Clone, Copy, Debug)]
pub struct Rodas5pStep<const N: usize> {
    /// Start of the step.
    pub t0: f64,
    /// Length of the step.
    pub h: f64,
    /// State at `t0`.
    pub y0: SVector<f64, N>,
    /// State at `t0 + h`.
    pub y1: SVector<f64, N>,
    /// f(t1, y1): the next step's f0 and the point of the Jacobian there.
    pub f1: SVector<f64, N>,
    /// The three dense-output vectors (combinations of the stages with weights H).
    d: [SVector<f64, N>; 3],
}

impl<const N: usize> Rodas5pStep<N> {
    /// End of the step, `t0 + h`.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// State at `t0 + theta h`, theta in [0, 1]; exactly y0 and y1 at the ends.
    #[inline]
    pub fn at_fraction(&self, theta: f64) -> SVector<f64, N> {
        let th1 = 1.0 - theta;
        let [d1, d2, d3] = &self.d;
        self.y0 * th1 + (self.y1 + (d1 + (d2 + d3 * theta) * theta) * th1) * theta
    }
}

/// Adaptive Rodas5P stepper: the tolerances and step-size state of
/// [`Dopri5`](super::dopri5::Dopri5) ([`StepSize`]) with its own controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rodas5p {
    s: StepSize,
}

/// Evaluations of the vector field of an accepted step without retries, beyond its
/// first stage: the `N` of the difference Jacobian, stages 2 to 8 and f(t1, y1).
pub const fn evals_per_step(n: usize) -> u32 {
    n as u32 + 8
}

/// The embedded estimate is of order 4, so the error is O(h^5) as DOPRI5's: its PI
/// exponents; growth and shrink bounds of Hairer's rodas.f (fac1 = 5, fac2 = 1/6).
const RODAS5P_CONTROL: Controller = Controller {
    alpha: 0.17,
    beta: 0.04,
    fac_min: 0.2,
    fac_max: 6.0,
    reject_exp: 0.2,
};

// Coefficients of Rodas5P in the W-transformed form of Hairer & Wanner (stages
// k_i = h K_i solved with (I / (h gamma) - J) k_i = f(y0 + sum_j A_ij k_j)
// + sum_j C_ij k_j / h), from SciML OrdinaryDiffEq.jl, src/tableaus/rosenbrock_tableaus.jl
// (`Rodas5PTableau`), with its `perform_step!` for `Rodas5` (stages 7 and 8 evaluated
// at the previous stage's point plus its increment) and its Rosenbrock5 interpolant
// (weights H). The time coefficients c_i and d_i are not needed: the vector field of a
// phase is autonomous (f(t, y) ignores t), so there is no df/dt term.
const GAMMA: f64 = 0.21193756319429014;
const A21: f64 = 3.0;
const A31: f64 = 2.849394379747939;
const A32: f64 = 0.45842242204463923;
const A41: f64 = -6.954028509809101;
const A42: f64 = 2.489845061869568;
const A43: f64 = -10.358996098473584;
const A51: f64 = 2.8029986275628964;
const A52: f64 = 0.5072464736228206;
const A53: f64 = -0.3988312541770524;
const A54: f64 = -0.04721187230404641;
const A61: f64 = -7.502846399306121;
const A62: f64 = 2.561846144803919;
const A63: f64 = -11.627539656261098;
const A64: f64 = -0.18268767659942256;
const A65: f64 = 0.030198172008377946;
const C21: f64 = -14.155112264123755;
const C31: f64 = -17.97296035885952;
const C32: f64 = -2.859693295451294;
const C41: f64 = 147.12150275711716;
const C42: f64 = -1.41221402718213;
const C43: f64 = 71.68940251302358;
const C51: f64 = 165.43517024871676;
const C52: f64 = -0.4592823456491126;
const C53: f64 = 42.90938336958603;
const C54: f64 = -5.961986721573306;
const C61: f64 = 24.854864614690072;
const C62: f64 = -3.0009227002832186;
const C63: f64 = 47.4931110020768;
const C64: f64 = 5.5814197821558125;
const C65: f64 = -0.6610691825249471;
const C71: f64 = 30.91273214028599;
const C72: f64 = -3.1208243349937974;
const C73: f64 = 77.79954646070892;
const C74: f64 = 34.28646028294783;
const C75: f64 = -19.097331116725623;
const C76: f64 = -28.087943162872662;
const C81: f64 = 37.80277123390563;
const C82: f64 = -3.2571969029072276;
const C83: f64 = 112.26918849496327;
const C84: f64 = 66.9347231244047;
const C85: f64 = -40.06618937091002;
const C86: f64 = -54.66780262877968;
const C87: f64 = -9.48861652309627;
const H: [[f64; 8]; 3] = [
    [
        25.948786856663858,
        -2.5579724845846235,
        10.433815404888879,
        -2.3679251022685204,
        0.524948541321073,
        1.1241088310450404,
        0.4272876194431874,
        -0.17202221070155493,
    ],
    [
        -9.91568850695171,
        -0.9689944594115154,
        3.0438037242978453,
        -24.495224566215796,
        20.176138334709044,
        15.98066361424651,
        -6.789040303419874,
        -6.710236069923372,
    ],
    [
        11.419903575922262,
        2.8879645146136994,
        72.92137995996029,
        80.12511834622643,
        -52.072871366152654,
        -59.78993625266729,
        -0.15582684282751913,
        4.883087185713722,
    ],
];

/// Forward-difference Jacobian of `f` at `y`, where `f(t, y) = f0`: N evaluations.
/// The increment is rodas.f's, sqrt(eps max(|y_j|, 1e-5)): about the square root of
/// the rounding error for components of order one, and nonzero for a component at 0.
fn jacobian<const N: usize, F>(
    f: &F,
    t: f64,
    y: &SVector<f64, N>,
    f0: &SVector<f64, N>,
) -> SMatrix<f64, N, N>
where
    F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    let mut jac = SMatrix::<f64, N, N>::zeros();
    let mut yp = *y;
    for j in 0..N {
        let delta = (f64::EPSILON * y[j].abs().max(1e-5)).sqrt();
        yp[j] = y[j] + delta;
        // The increment actually applied, after rounding of y_j + delta.
        let dj = yp[j] - y[j];
        jac.set_column(j, &((f(t, &yp) - f0) / dj));
        yp[j] = y[j];
    }
    jac
}

step_size_stepper!(Rodas5p);

impl Rodas5p {
    /// Takes one accepted step from `(t, y)` whose derivative is `f0`, retrying with
    /// smaller steps until the local error is within tolerance; the Jacobian at `y` is
    /// formed once and serves every trial. Returns the step and the number of rejected
    /// attempts.
    #[inline]
    pub fn step<const N: usize, F>(
        &mut self,
        f: &F,
        t: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
    ) -> Result<(Rodas5pStep<N>, u32), StepError>
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
        Const<N>: DimMin<Const<N>, Output = Const<N>>,
    {
        if !y.iter().all(|v| v.is_finite()) || !f0.iter().all(|v| v.is_finite()) {
            return Err(StepError::NonFinite { t });
        }
        let jac = jacobian(f, t, y, f0);
        // A derivative that is not finite next to a finite state: no smaller step helps.
        if !jac.iter().all(|v| v.is_finite()) {
            return Err(StepError::NonFinite { t });
        }
        let mut rejected = 0u32;
        let mut h = self.s.first_trial();
        loop {
            self.s.check_trial(t, h)?;
            match self.trial(f, t, h, y, f0, &jac) {
                Some((y1, f1, err, d)) if err <= 1.0 => {
                    self.s.accept(&RODAS5P_CONTROL, err, h, rejected);
                    let step = Rodas5pStep {
                        t0: t,
                        h,
                        y0: *y,
                        y1,
                        f1,
                        d,
                    };
                    return Ok((step, rejected));
                }
                Some((_, _, err, _)) => h = StepSize::after_reject(&RODAS5P_CONTROL, err, h),
                // A singular iteration matrix or a non-finite stage: a smaller step
                // makes I / (h gamma) - J diagonally dominant.
                None => h = self.s.after_non_finite(t, h, y, f0)?,
            }
            rejected += 1;
        }
    }

    /// One trial of size `h`: the new state, f there (only if the error norm is <= 1,
    /// so that it is the trial's last evaluation), the error norm and the dense-output
    /// vectors; `None` when a solve or a stage is not finite.
    #[allow(clippy::type_complexity)]
    #[inline]
    fn trial<const N: usize, F>(
        &self,
        f: &F,
        t: f64,
        h: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        jac: &SMatrix<f64, N, N>,
    ) -> Option<(SVector<f64, N>, SVector<f64, N>, f64, [SVector<f64, N>; 3])>
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
        Const<N>: DimMin<Const<N>, Output = Const<N>>,
    {
        let mut m = -*jac;
        let diag = 1.0 / (h * GAMMA);
        for i in 0..N {
            m[(i, i)] += diag;
        }
        // Fixed-size LU: the factors and the permutation live on the stack.
        let lu = m.lu();
        let solve = |rhs: SVector<f64, N>| {
            let mut b = rhs;
            (lu.solve_mut(&mut b) && b.iter().all(|v| v.is_finite())).then_some(b)
        };
        let ih = 1.0 / h;
        let k1 = solve(*f0)?;
        let k2 = solve(f(t, &(y + k1 * A21)) + k1 * (C21 * ih))?;
        let k3 = solve(f(t, &(y + k1 * A31 + k2 * A32)) + (k1 * C31 + k2 * C32) * ih)?;
        let k4 = solve(
            f(t, &(y + k1 * A41 + k2 * A42 + k3 * A43)) + (k1 * C41 + k2 * C42 + k3 * C43) * ih,
        )?;
        let k5 = solve(
            f(t, &(y + k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54))
                + (k1 * C51 + k2 * C52 + k3 * C53 + k4 * C54) * ih,
        )?;
        let u6 = y + k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65;
        let k6 = solve(f(t, &u6) + (k1 * C61 + k2 * C62 + k3 * C63 + k4 * C64 + k5 * C65) * ih)?;
        let u7 = u6 + k6;
        let k7 = solve(
            f(t, &u7) + (k1 * C71 + k2 * C72 + k3 * C73 + k4 * C74 + k5 * C75 + k6 * C76) * ih,
        )?;
        // u8 is the embedded solution of order 4, y1 = u8 + k8 the one of order 5.
        let u8 = u7 + k7;
        let k8 = solve(
            f(t, &u8)
                + (k1 * C81 + k2 * C82 + k3 * C83 + k4 * C84 + k5 * C85 + k6 * C86 + k7 * C87) * ih,
        )?;
        let y1 = u8 + k8;
        let mut sum = 0.0;
        for i in 0..N {
            let e = k8[i] / self.s.scale(i, y[i], y1[i]);
            sum += e * e;
        }
        let err = (sum / N as f64).sqrt();
        if !err.is_finite() {
            return None;
        }
        if err > 1.0 {
            return Some((y1, *f0, err, [*f0; 3]));
        }
        let f1 = f(t + h, &y1);
        if !f1.iter().all(|v| v.is_finite()) {
            return None;
        }
        let ks = [k1, k2, k3, k4, k5, k6, k7, k8];
        let d = H.map(|w| {
            ks.iter()
                .zip(w)
                .fold(SVector::<f64, N>::zeros(), |acc, (k, wi)| acc + k * wi)
        });
        Some((y1, f1, err, d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::dop853::Dop853;
    use crate::integrator::Dopri5Options;
    use nalgebra::Vector2;

    /// Van der Pol with mu = 1 (smooth, nonlinear, not stiff), from (2, 0).
    fn van_der_pol(_t: f64, y: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(y[1], (1.0 - y[0] * y[0]) * y[1] - y[0])
    }

    /// The state at t = 2 with every step of size `h` (tolerance too loose to reject).
    fn fixed_step_end(h: f64) -> Vector2<f64> {
        let opts = Dopri5Options::new(1.0, 1e6, h, 1e-14).with_first_step(h);
        let mut st = Rodas5p::new(&opts);
        let (mut t, mut y) = (0.0, Vector2::new(2.0, 0.0));
        let mut f0 = van_der_pol(t, &y);
        for _ in 0..(2.0 / h).round() as usize {
            let (s, rejected) = st.step(&van_der_pol, t, &y, &f0).unwrap();
            assert_eq!((rejected, s.h), (0, h));
            (t, y, f0) = (s.t1(), s.y1, s.f1);
        }
        y
    }

    #[test]
    fn fixed_step_error_falls_with_the_fifth_power_of_the_step() {
        // Reference by the method itself at a step 16 times smaller (its error there
        // is 1e6 times below the coarse one's).
        let reference = fixed_step_end(1.0 / 320.0);
        let e = |h: f64| (fixed_step_end(h) - reference).norm();
        let (e1, e2, e3) = (e(0.1), e(0.05), e(0.025));
        let (o1, o2) = ((e1 / e2).log2(), (e2 / e3).log2());
        // Measured: 5.05 and 5.04 (errors 1.1e-6, 3.3e-8, 1.0e-9).
        assert!(
            (4.7..5.3).contains(&o1) && (4.7..5.3).contains(&o2),
            "order {o1} {o2} ({e1:e} {e2:e} {e3:e})"
        );
    }

    #[test]
    fn dense_output_hits_the_ends_and_has_order_four() {
        let f = |_t: f64, y: &Vector2<f64>| Vector2::new(y[1], -y[0]);
        // Worst mid-step error of one step of size h from (1, 0).
        let mid_err = |h: f64| {
            let mut st = Rodas5p::new(&Dopri5Options::new(1.0, 1e6, h, 1e-14).with_first_step(h));
            let y = Vector2::new(1.0, 0.0);
            let (s, _) = st.step(&f, 0.0, &y, &f(0.0, &y)).unwrap();
            assert_eq!(s.at_fraction(0.0), s.y0);
            assert_eq!(s.at_fraction(1.0), s.y1);
            [0.2, 0.5, 0.8]
                .map(|th: f64| {
                    let tm = th * h;
                    (s.at_fraction(th) - Vector2::new(tm.cos(), -tm.sin())).norm()
                })
                .into_iter()
                .fold(0.0, f64::max)
        };
        let (e1, e2) = (mid_err(0.2), mid_err(0.1));
        // Local error of an order-4 interpolant: h^5 (measured: 4.98).
        let order = (e1 / e2).log2();
        assert!(
            (4.6..5.6).contains(&order),
            "local order {order} ({e1:e}, {e2:e})"
        );
        // And adaptive steps at a tight tolerance keep it inside the steps.
        let mut st = Rodas5p::new(&Dopri5Options::new(1e-9, 1e-11, 0.5, 1e-14));
        let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
        let mut f0 = f(t, &y);
        let mut worst: f64 = 0.0;
        while t < 10.0 {
            let (s, _) = st.step(&f, t, &y, &f0).unwrap();
            for th in [0.25, 0.5, 0.75] {
                let tm = s.t0 + th * s.h;
                worst = worst.max((s.at_fraction(th) - Vector2::new(tm.cos(), -tm.sin())).norm());
            }
            (t, y, f0) = (s.t1(), s.y1, s.f1);
        }
        // Measured: 1.6e-10.
        assert!(worst < 1e-8, "dense error {worst:e}");
    }

    /// Steps (accepted + rejected) of `step` from y0 at 0 to past `t_end`; the end.
    fn count_steps<S, F>(
        mut step: S,
        f: &F,
        y0: Vector2<f64>,
        t_end: f64,
    ) -> (u32, f64, Vector2<f64>)
    where
        S: FnMut(&F, f64, &Vector2<f64>, &Vector2<f64>) -> (f64, Vector2<f64>, Vector2<f64>, u32),
        F: Fn(f64, &Vector2<f64>) -> Vector2<f64>,
    {
        let (mut t, mut y) = (0.0, y0);
        let mut f0 = f(t, &y);
        let mut n = 0;
        while t < t_end {
            let (t1, y1, f1, rejected) = step(f, t, &y, &f0);
            n += 1 + rejected;
            (t, y, f0) = (t1, y1, f1);
        }
        (n, t, y)
    }

    #[test]
    fn stiff_linear_system_takes_far_fewer_steps_than_dop853() {
        // Eigenvalues -1 and -1e4: y = (e^-t, e^-t + e^(-1e4 t)).
        let f = |_t: f64, y: &Vector2<f64>| Vector2::new(-y[0], 1e4 * (y[0] - y[1]) - y[0]);
        let opts = Dopri5Options::new(1e-6, 1e-8, 1.0, 1e-14);
        let y0 = Vector2::new(1.0, 2.0);
        let mut ro = Rodas5p::new(&opts);
        let (n_ro, t_ro, y_ro) = count_steps(
            |f, t, y, f0| {
                let (s, r) = ro.step(f, t, y, f0).unwrap();
                (s.t1(), s.y1, s.f1, r)
            },
            &f,
            y0,
            10.0,
        );
        let mut dp = Dop853::new(&opts);
        let (n_dp, t_dp, y_dp) = count_steps(
            |f, t, y, f0| {
                let (s, r) = dp.step(f, t, y, f0).unwrap();
                (s.t1(), s.y1, s.f1, r)
            },
            &f,
            y0,
            10.0,
        );
        for (t, y) in [(t_ro, y_ro), (t_dp, y_dp)] {
            let err = (y - Vector2::new(1.0, 1.0) * (-t).exp()).amax();
            assert!(err < 1e-7, "{err:e} at {t}");
        }
        // Measured: Rodas5P 49 steps, DOP853 15,650 (its stability bound, |h lambda| ~ 6).
        assert!(n_ro < 60, "Rodas5P {n_ro} steps");
        assert!(n_dp > 2_000, "DOP853 {n_dp} steps");
    }

    #[test]
    fn event_on_the_dense_output_lands_on_the_analytic_time() {
        // y' = -1000 (y - cos t) made autonomous with t as a second component; the
        // slow solution is cos t + O(1e-3), and y crosses 0.5 near t = pi/3.
        let f = |_t: f64, y: &Vector2<f64>| Vector2::new(-1000.0 * (y[0] - y[1].cos()), 1.0);
        // Exact solution from y(0) = 1: (cos t + 1000 sin t / 1000) 1e6/(1e6+1) + c e^-1000t.
        let a = 1e6 / (1e6 + 1.0);
        let exact = |t: f64| a * (t.cos() + 1e-3 * t.sin()) + (1.0 - a) * (-1000.0 * t).exp();
        let mut st = Rodas5p::new(&Dopri5Options::new(1e-8, 1e-10, 0.5, 1e-14));
        let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
        let mut f0 = f(t, &y);
        let te = loop {
            let (s, _) = st.step(&f, t, &y, &f0).unwrap();
            if s.y1[0] <= 0.5 {
                let g = |th: f64| s.at_fraction(th)[0] - 0.5;
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if g(mid) > 0.0 {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                break s.t0 + hi * s.h;
            }
            (t, y, f0) = (s.t1(), s.y1, s.f1);
        };
        // Analytic root by Newton on the exact solution.
        let mut r = std::f64::consts::FRAC_PI_3;
        for _ in 0..20 {
            let d = -a * (r.sin() - 1e-3 * r.cos());
            r -= (exact(r) - 0.5) / d;
        }
        // Measured: 2.8e-9 s at rtol 1e-8.
        assert!((te - r).abs() < 3e-8, "event at {te}, analytic {r}");
    }

    #[test]
    fn singular_matrix_and_non_finite_stages_are_errors_not_panics() {
        // A vector field that is NaN off the start: every trial is non-finite, the
        // retry loop shrinks to the floor and reports an underflow.
        let g = |_t: f64, y: &Vector2<f64>| {
            if y[0] != 1.0 {
                Vector2::new(f64::NAN, 0.0)
            } else {
                Vector2::new(y[1], -y[0])
            }
        };
        let mut st = Rodas5p::new(&Dopri5Options::new(1e-7, 0.0, 0.1, 0.0));
        let y = Vector2::new(1.0, 0.0);
        // Its difference Jacobian is already NaN: reported at once.
        assert_eq!(
            st.step(&g, 0.0, &y, &g(0.0, &y)).unwrap_err(),
            StepError::NonFinite { t: 0.0 }
        );
        // J = I / (h gamma): the iteration matrix of a trial of size h is exactly zero,
        // and the trial gives up instead of dividing by a zero pivot.
        let h = 0.1;
        let jac = SMatrix::<f64, 2, 2>::identity() * (1.0 / (h * GAMMA));
        let lin = |_t: f64, y: &Vector2<f64>| jac * y;
        let st = Rodas5p::new(&Dopri5Options::new(1e-7, 1e-9, h, 0.0));
        let y = Vector2::new(1.0, 1.0);
        assert!(st.trial(&lin, 0.0, h, &y, &lin(0.0, &y), &jac).is_none());
        // In a step (its difference Jacobian is J to rounding) that trial is retried
        // smaller, and one succeeds.
        let mut st = Rodas5p::new(&Dopri5Options::new(1e-7, 1e-9, h, 0.0).with_first_step(h));
        let (s, rejected) = st.step(&lin, 0.0, &y, &lin(0.0, &y)).unwrap();
        assert!(rejected >= 1 && s.h < h, "{rejected} {}", s.h);
        // A blow-up (y' = y^2 from 1, singular at t = 1) ends in an error before t = 1.
        let sq = |_t: f64, y: &SVector<f64, 1>| SVector::<f64, 1>::new(y[0] * y[0]);
        let mut st = Rodas5p::new(&Dopri5Options::new(1e-10, 1e-12, 0.1, 1e-9));
        let (mut t, mut y) = (0.0, SVector::<f64, 1>::new(1.0));
        let mut f0 = sq(t, &y);
        let mut failed = None;
        for _ in 0..100_000 {
            match st.step(&sq, t, &y, &f0) {
                Ok((s, _)) => (t, y, f0) = (s.t1(), s.y1, s.f1),
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
        assert!(failed.is_some() && t < 1.0, "{failed:?} at {t}");
    }
}
