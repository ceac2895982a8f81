//! Hairer's DOP853: the explicit Runge-Kutta method of order 8 of Dormand & Prince
//! with the 5th- and 3rd-order error estimators and the 7th-order dense output of
//! Hairer, Norsett & Wanner, "Solving ODEs I", code dop853.f (see docs/integrator.md,
//! Method). The step-size state and options are the integrator's ([`StepSize`]).

use nalgebra::SVector;

use super::{step_size_stepper, Controller, StepError, StepSize};

/// One accepted DOP853 step: its ends and the stages that the dense output needs.
/// The dense output itself costs three more evaluations of the vector field, so it is
/// built only on demand by [`Dop853Step::dense`].
#[derive(Clone, Copy, Debug)]
pub struct Dop853Step<const N: usize> {
    /// Start of the step.
    pub t0: f64,
    /// Length of the step.
    pub h: f64,
    /// State at `t0`.
    pub y0: SVector<f64, N>,
    /// State at `t0 + h`.
    pub y1: SVector<f64, N>,
    /// f(t1, y1): the first stage of the next step (FSAL).
    pub f1: SVector<f64, N>,
    /// Stages 1 and 6 to 12 (dop853.f numbering; `k[0]` is f(t0, y0)).
    k: [SVector<f64, N>; 8],
}

/// The 7th-order interpolant of one DOP853 step.
#[derive(Clone, Copy, Debug)]
pub struct Dop853Dense<const N: usize> {
    /// Start of the step.
    pub t0: f64,
    /// Length of the step.
    pub h: f64,
    y0: SVector<f64, N>,
    r: [SVector<f64, N>; 7],
}

impl<const N: usize> Dop853Dense<N> {
    /// State at `t0 + theta h`, theta in [0, 1].
    #[inline]
    pub fn at_fraction(&self, theta: f64) -> SVector<f64, N> {
        let th1 = 1.0 - theta;
        let r = &self.r;
        let a = (r[6] * theta + r[5]) * th1 + r[4];
        let b = ((a * theta + r[3]) * th1 + r[2]) * theta + r[1];
        self.y0 + (b * th1 + r[0]) * theta
    }
}

/// Adaptive DOP853 stepper: the tolerances and step-size state of
/// [`Dopri5`](super::dopri5::Dopri5) ([`StepSize`]), with DOP853's controller
/// exponents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dop853 {
    s: StepSize,
}

/// Evaluations of the vector field in an accepted step without retries (stages 2 to
/// 12 and f(t1, y1); stage 1 is the previous step's f(t1, y1)).
pub const EVALS_PER_STEP: u32 = 12;
/// Evaluations of the vector field of [`Dop853Step::dense`].
pub const EVALS_PER_DENSE: u32 = 3;

/// dop853.f's controller: beta = 0.04 as DOPRI5's, alpha = 1/8 - 0.2 beta, growth
/// bounds fac1 and fac2, shrink exponent 1/8.
const DOP853_CONTROL: Controller = Controller {
    alpha: 1.0 / 8.0 - 0.2 * 0.04,
    beta: 0.04,
    fac_min: 0.333,
    fac_max: 6.0,
    reject_exp: 1.0 / 8.0,
};
/// Weight of the 3rd-order estimate in the combined error norm (dop853.f).
const ERR3_WEIGHT: f64 = 0.01;

// Coefficients generated from scipy's copy of dop853.f's table
// (scipy/integrate/_ivp/dop853_coefficients.py): stage i (from 0, stage 0 = f(t0, y0))
// at t0 + C{i} h from stages j < i with weights A{i}_{j}; stage 12 is f(t1, y1) and
// row 12 of A the 8th-order weights; E5_j, E3_j the two error estimators; D{r}_{j} the
// dense-output rows 3 to 6; stages 13 to 15 are the dense output's extra stages.
const C1: f64 = 0.05260015195876773;
const C2: f64 = 0.0789002279381516;
const C3: f64 = 0.1183503419072274;
const C4: f64 = 0.2816496580927726;
const C5: f64 = 0.3333333333333333;
const C6: f64 = 0.25;
const C7: f64 = 0.3076923076923077;
const C8: f64 = 0.6512820512820513;
const C9: f64 = 0.6;
const C10: f64 = 0.8571428571428571;
const C11: f64 = 1.0;
const C13: f64 = 0.1;
const C14: f64 = 0.2;
const C15: f64 = 0.7777777777777778;
const A1_0: f64 = 0.05260015195876773;
const A2_0: f64 = 0.0197250569845379;
const A2_1: f64 = 0.0591751709536137;
const A3_0: f64 = 0.02958758547680685;
const A3_2: f64 = 0.08876275643042054;
const A4_0: f64 = 0.2413651341592667;
const A4_2: f64 = -0.8845494793282861;
const A4_3: f64 = 0.924834003261792;
const A5_0: f64 = 0.037037037037037035;
const A5_3: f64 = 0.17082860872947386;
const A5_4: f64 = 0.12546768756682242;
const A6_0: f64 = 0.037109375;
const A6_3: f64 = 0.17025221101954405;
const A6_4: f64 = 0.06021653898045596;
const A6_5: f64 = -0.017578125;
const A7_0: f64 = 0.03709200011850479;
const A7_3: f64 = 0.17038392571223998;
const A7_4: f64 = 0.10726203044637328;
const A7_5: f64 = -0.015319437748624402;
const A7_6: f64 = 0.008273789163814023;
const A8_0: f64 = 0.6241109587160757;
const A8_3: f64 = -3.3608926294469414;
const A8_4: f64 = -0.868219346841726;
const A8_5: f64 = 27.59209969944671;
const A8_6: f64 = 20.154067550477894;
const A8_7: f64 = -43.48988418106996;
const A9_0: f64 = 0.47766253643826434;
const A9_3: f64 = -2.4881146199716677;
const A9_4: f64 = -0.590290826836843;
const A9_5: f64 = 21.230051448181193;
const A9_6: f64 = 15.279233632882423;
const A9_7: f64 = -33.28821096898486;
const A9_8: f64 = -0.020331201708508627;
const A10_0: f64 = -0.9371424300859873;
const A10_3: f64 = 5.186372428844064;
const A10_4: f64 = 1.0914373489967295;
const A10_5: f64 = -8.149787010746927;
const A10_6: f64 = -18.52006565999696;
const A10_7: f64 = 22.739487099350505;
const A10_8: f64 = 2.4936055526796523;
const A10_9: f64 = -3.0467644718982196;
const A11_0: f64 = 2.273310147516538;
const A11_3: f64 = -10.53449546673725;
const A11_4: f64 = -2.0008720582248625;
const A11_5: f64 = -17.9589318631188;
const A11_6: f64 = 27.94888452941996;
const A11_7: f64 = -2.8589982771350235;
const A11_8: f64 = -8.87285693353063;
const A11_9: f64 = 12.360567175794303;
const A11_10: f64 = 0.6433927460157636;
const A12_0: f64 = 0.054293734116568765;
const A12_5: f64 = 4.450312892752409;
const A12_6: f64 = 1.8915178993145003;
const A12_7: f64 = -5.801203960010585;
const A12_8: f64 = 0.3111643669578199;
const A12_9: f64 = -0.1521609496625161;
const A12_10: f64 = 0.20136540080403034;
const A12_11: f64 = 0.04471061572777259;
const A13_0: f64 = 0.056167502283047954;
const A13_6: f64 = 0.25350021021662483;
const A13_7: f64 = -0.2462390374708025;
const A13_8: f64 = -0.12419142326381637;
const A13_9: f64 = 0.15329179827876568;
const A13_10: f64 = 0.00820105229563469;
const A13_11: f64 = 0.007567897660545699;
const A13_12: f64 = -0.008298;
const A14_0: f64 = 0.03183464816350214;
const A14_5: f64 = 0.028300909672366776;
const A14_6: f64 = 0.053541988307438566;
const A14_7: f64 = -0.05492374857139099;
const A14_10: f64 = -0.00010834732869724932;
const A14_11: f64 = 0.0003825710908356584;
const A14_12: f64 = -0.00034046500868740456;
const A14_13: f64 = 0.1413124436746325;
const A15_0: f64 = -0.42889630158379194;
const A15_5: f64 = -4.697621415361164;
const A15_6: f64 = 7.683421196062599;
const A15_7: f64 = 4.06898981839711;
const A15_8: f64 = 0.3567271874552811;
const A15_12: f64 = -0.0013990241651590145;
const A15_13: f64 = 2.9475147891527724;
const A15_14: f64 = -9.15095847217987;
const E5_0: f64 = 0.01312004499419488;
const E5_5: f64 = -1.2251564463762044;
const E5_6: f64 = -0.4957589496572502;
const E5_7: f64 = 1.6643771824549864;
const E5_8: f64 = -0.35032884874997366;
const E5_9: f64 = 0.3341791187130175;
const E5_10: f64 = 0.08192320648511571;
const E5_11: f64 = -0.022355307863886294;
const E3_0: f64 = -0.18980075407240762;
const E3_5: f64 = 4.450312892752409;
const E3_6: f64 = 1.8915178993145003;
const E3_7: f64 = -5.801203960010585;
const E3_8: f64 = -0.4226823213237919;
const E3_9: f64 = -0.1521609496625161;
const E3_10: f64 = 0.20136540080403034;
const E3_11: f64 = 0.02265179219836082;
const D3_0: f64 = -8.428938276109013;
const D3_5: f64 = 0.5667149535193777;
const D3_6: f64 = -3.0689499459498917;
const D3_7: f64 = 2.38466765651207;
const D3_8: f64 = 2.117034582445028;
const D3_9: f64 = -0.871391583777973;
const D3_10: f64 = 2.2404374302607883;
const D3_11: f64 = 0.6315787787694688;
const D3_12: f64 = -0.08899033645133331;
const D3_13: f64 = 18.148505520854727;
const D3_14: f64 = -9.194632392478356;
const D3_15: f64 = -4.436036387594894;
const D4_0: f64 = 10.427508642579134;
const D4_5: f64 = 242.28349177525817;
const D4_6: f64 = 165.20045171727028;
const D4_7: f64 = -374.5467547226902;
const D4_8: f64 = -22.113666853125306;
const D4_9: f64 = 7.733432668472264;
const D4_10: f64 = -30.674084731089398;
const D4_11: f64 = -9.332130526430229;
const D4_12: f64 = 15.697238121770845;
const D4_13: f64 = -31.139403219565178;
const D4_14: f64 = -9.35292435884448;
const D4_15: f64 = 35.81684148639408;
const D5_0: f64 = 19.985053242002433;
const D5_5: f64 = -387.0373087493518;
const D5_6: f64 = -189.17813819516758;
const D5_7: f64 = 527.8081592054236;
const D5_8: f64 = -11.57390253995963;
const D5_9: f64 = 6.8812326946963;
const D5_10: f64 = -1.0006050966910838;
const D5_11: f64 = 0.7777137798053443;
const D5_12: f64 = -2.778205752353508;
const D5_13: f64 = -60.19669523126412;
const D5_14: f64 = 84.32040550667716;
const D5_15: f64 = 11.99229113618279;
const D6_0: f64 = -25.69393346270375;
const D6_5: f64 = -154.18974869023643;
const D6_6: f64 = -231.5293791760455;
const D6_7: f64 = 357.6391179106141;
const D6_8: f64 = 93.40532418362432;
const D6_9: f64 = -37.45832313645163;
const D6_10: f64 = 104.0996495089623;
const D6_11: f64 = 29.8402934266605;
const D6_12: f64 = -43.53345659001114;
const D6_13: f64 = 96.32455395918828;
const D6_14: f64 = -39.17726167561544;
const D6_15: f64 = -149.72683625798564;

/// One trial of DOP853 (dop853.f's tableau, unrolled): from `(t, y)` with first stage
/// `k0` and size `h`, the 8th-order solution, the 5th- and 3rd-order error estimates
/// (unscaled, before the factor h) and the stages the dense output keeps.
#[inline]
fn trial<const N: usize, F>(
    f: &F,
    t: f64,
    y: &SVector<f64, N>,
    k0: SVector<f64, N>,
    h: f64,
) -> Trial<N>
where
    F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    let k1 = f(t + C1 * h, &(y + (k0 * A1_0) * h));
    let k2 = f(t + C2 * h, &(y + (k0 * A2_0 + k1 * A2_1) * h));
    let k3 = f(t + C3 * h, &(y + (k0 * A3_0 + k2 * A3_2) * h));
    let k4 = f(t + C4 * h, &(y + (k0 * A4_0 + k2 * A4_2 + k3 * A4_3) * h));
    let k5 = f(t + C5 * h, &(y + (k0 * A5_0 + k3 * A5_3 + k4 * A5_4) * h));
    let k6 = f(
        t + C6 * h,
        &(y + (k0 * A6_0 + k3 * A6_3 + k4 * A6_4 + k5 * A6_5) * h),
    );
    let k7 = f(
        t + C7 * h,
        &(y + (k0 * A7_0 + k3 * A7_3 + k4 * A7_4 + k5 * A7_5 + k6 * A7_6) * h),
    );
    let k8 = f(
        t + C8 * h,
        &(y + (k0 * A8_0 + k3 * A8_3 + k4 * A8_4 + k5 * A8_5 + k6 * A8_6 + k7 * A8_7) * h),
    );
    let k9 = f(
        t + C9 * h,
        &(y + (k0 * A9_0 + k3 * A9_3 + k4 * A9_4 + k5 * A9_5 + k6 * A9_6 + k7 * A9_7 + k8 * A9_8)
            * h),
    );
    let k10 = f(
        t + C10 * h,
        &(y + (k0 * A10_0
            + k3 * A10_3
            + k4 * A10_4
            + k5 * A10_5
            + k6 * A10_6
            + k7 * A10_7
            + k8 * A10_8
            + k9 * A10_9)
            * h),
    );
    let k11 = f(
        t + C11 * h,
        &(y + (k0 * A11_0
            + k3 * A11_3
            + k4 * A11_4
            + k5 * A11_5
            + k6 * A11_6
            + k7 * A11_7
            + k8 * A11_8
            + k9 * A11_9
            + k10 * A11_10)
            * h),
    );
    let y1 = y
        + (k0 * A12_0
            + k5 * A12_5
            + k6 * A12_6
            + k7 * A12_7
            + k8 * A12_8
            + k9 * A12_9
            + k10 * A12_10
            + k11 * A12_11)
            * h;
    let e5 = k0 * E5_0
        + k5 * E5_5
        + k6 * E5_6
        + k7 * E5_7
        + k8 * E5_8
        + k9 * E5_9
        + k10 * E5_10
        + k11 * E5_11;
    let e3 = k0 * E3_0
        + k5 * E3_5
        + k6 * E3_6
        + k7 * E3_7
        + k8 * E3_8
        + k9 * E3_9
        + k10 * E3_10
        + k11 * E3_11;
    Trial {
        y1,
        e5,
        e3,
        k: [k0, k5, k6, k7, k8, k9, k10, k11],
    }
}

/// What [`trial`] gives: the solution, the error estimates and stages 1, 6 to 12.
struct Trial<const N: usize> {
    y1: SVector<f64, N>,
    e5: SVector<f64, N>,
    e3: SVector<f64, N>,
    k: [SVector<f64, N>; 8],
}

step_size_stepper!(Dop853);

impl Dop853 {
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
    ) -> Result<(Dop853Step<N>, u32), StepError>
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        let mut rejected = 0u32;
        let mut h = self.s.first_trial();
        loop {
            self.s.check_trial(t, h)?;
            let k0 = *f0;
            let Trial { y1, e5, e3, k } = trial(f, t, y, k0, h);
            let (mut sum5, mut sum3) = (0.0, 0.0);
            for i in 0..N {
                let sc = self.s.scale(i, y[i], y1[i]);
                let (a, b) = (e5[i] / sc, e3[i] / sc);
                sum5 += a * a;
                sum3 += b * b;
            }
            // dop853.f's combination: the 5th-order estimate, damped where the
            // 3rd-order one is much larger (err5^2 / sqrt(err5^2 + 0.01 err3^2)).
            let deno = sum5 + ERR3_WEIGHT * sum3;
            let deno = if deno > 0.0 { deno } else { 1.0 };
            let err = h * sum5 / (deno * N as f64).sqrt();
            // f(t1, y1) belongs to the step (FSAL); a non-finite one is treated as a
            // non-finite trial, as DOPRI5's last stage is.
            let k12 = if err.is_finite() && err <= 1.0 {
                f(t + h, &y1)
            } else {
                k0
            };
            if !err.is_finite() || !k12.iter().all(|v| v.is_finite()) {
                h = self.s.after_non_finite(t, h, y, f0)?;
                rejected += 1;
                continue;
            }
            if err <= 1.0 {
                self.s.accept(&DOP853_CONTROL, err, h, rejected);
                return Ok((
                    Dop853Step {
                        t0: t,
                        h,
                        y0: *y,
                        y1,
                        f1: k12,
                        k,
                    },
                    rejected,
                ));
            }
            h = StepSize::after_reject(&DOP853_CONTROL, err, h);
            rejected += 1;
        }
    }
}

impl<const N: usize> Dop853Step<N> {
    /// End of the step, `t0 + h`.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// Stages 13 to 15 (dop853.f's tableau, unrolled), which only the dense output
    /// uses.
    #[inline]
    fn dense_stages<F>(&self, f: &F) -> [SVector<f64, N>; 3]
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        let (t0, h, y0) = (self.t0, self.h, &self.y0);
        let [k0, k5, k6, k7, k8, k9, k10, k11] = self.k;
        let k12 = self.f1;
        let k13 = f(
            t0 + C13 * h,
            &(y0 + (k0 * A13_0
                + k6 * A13_6
                + k7 * A13_7
                + k8 * A13_8
                + k9 * A13_9
                + k10 * A13_10
                + k11 * A13_11
                + k12 * A13_12)
                * h),
        );
        let k14 = f(
            t0 + C14 * h,
            &(y0 + (k0 * A14_0
                + k5 * A14_5
                + k6 * A14_6
                + k7 * A14_7
                + k10 * A14_10
                + k11 * A14_11
                + k12 * A14_12
                + k13 * A14_13)
                * h),
        );
        let k15 = f(
            t0 + C15 * h,
            &(y0 + (k0 * A15_0
                + k5 * A15_5
                + k6 * A15_6
                + k7 * A15_7
                + k8 * A15_8
                + k12 * A15_12
                + k13 * A15_13
                + k14 * A15_14)
                * h),
        );
        [k13, k14, k15]
    }

    /// The step's 7th-order interpolant: three more evaluations of `f`, the vector
    /// field the step was taken with.
    pub fn dense<F>(&self, f: &F) -> Dop853Dense<N>
    where
        F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        let (t0, h, y0) = (self.t0, self.h, &self.y0);
        let [k0, k5, k6, k7, k8, k9, k10, k11] = self.k;
        let k12 = self.f1;
        let [k13, k14, k15] = self.dense_stages(f);
        let dy = self.y1 - y0;
        let r3 = (k0 * D3_0
            + k5 * D3_5
            + k6 * D3_6
            + k7 * D3_7
            + k8 * D3_8
            + k9 * D3_9
            + k10 * D3_10
            + k11 * D3_11
            + k12 * D3_12
            + k13 * D3_13
            + k14 * D3_14
            + k15 * D3_15)
            * h;
        let r4 = (k0 * D4_0
            + k5 * D4_5
            + k6 * D4_6
            + k7 * D4_7
            + k8 * D4_8
            + k9 * D4_9
            + k10 * D4_10
            + k11 * D4_11
            + k12 * D4_12
            + k13 * D4_13
            + k14 * D4_14
            + k15 * D4_15)
            * h;
        let r5 = (k0 * D5_0
            + k5 * D5_5
            + k6 * D5_6
            + k7 * D5_7
            + k8 * D5_8
            + k9 * D5_9
            + k10 * D5_10
            + k11 * D5_11
            + k12 * D5_12
            + k13 * D5_13
            + k14 * D5_14
            + k15 * D5_15)
            * h;
        let r6 = (k0 * D6_0
            + k5 * D6_5
            + k6 * D6_6
            + k7 * D6_7
            + k8 * D6_8
            + k9 * D6_9
            + k10 * D6_10
            + k11 * D6_11
            + k12 * D6_12
            + k13 * D6_13
            + k14 * D6_14
            + k15 * D6_15)
            * h;
        Dop853Dense {
            t0,
            h,
            y0: *y0,
            r: [dy, k0 * h - dy, dy * 2.0 - (k12 + k0) * h, r3, r4, r5, r6],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::{Dopri5Options, H_FLOOR};
    use nalgebra::Vector2;

    /// y' = y cos t, y(0) = 1: y = exp(sin t).
    fn f_exp_sin(t: f64, y: &SVector<f64, 1>) -> SVector<f64, 1> {
        *y * t.cos()
    }

    /// Error at t = 2 with every step of size `h` (the tolerance too loose to reject).
    fn fixed_step_error(h: f64) -> f64 {
        let opts = Dopri5Options::new(1.0, 1e6, h, 1e-14).with_first_step(h);
        let mut st = Dop853::new(&opts);
        let (mut t, mut y) = (0.0, SVector::<f64, 1>::new(1.0));
        let mut f0 = f_exp_sin(t, &y);
        let n = (2.0 / h).round() as usize;
        for _ in 0..n {
            let (s, rejected) = st.step(&f_exp_sin, t, &y, &f0).unwrap();
            assert_eq!((rejected, s.h), (0, h));
            (t, y, f0) = (s.t1(), s.y1, s.f1);
        }
        (y[0] - t.sin().exp()).abs()
    }

    #[test]
    fn fixed_step_error_falls_with_the_eighth_power_of_the_step() {
        let (e1, e2) = (fixed_step_error(0.25), fixed_step_error(0.125));
        let order = (e1 / e2).log2();
        assert!(
            (7.5..8.8).contains(&order),
            "order {order} ({e1:e}, {e2:e})"
        );
    }

    #[test]
    fn harmonic_oscillator_dense_output_holds_the_tolerance() {
        let f = |_t: f64, y: &Vector2<f64>| Vector2::new(y[1], -y[0]);
        let mut st = Dop853::new(&Dopri5Options::new(1e-10, 1e-12, 0.5, 1e-14));
        let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
        let mut f0 = f(t, &y);
        let (mut worst_dense, mut steps): (f64, u32) = (0.0, 0);
        while t < 10.0 {
            let (s, _) = st.step(&f, t, &y, &f0).unwrap();
            let d = s.dense(&f);
            assert!((d.at_fraction(0.0) - s.y0).norm() < 1e-15);
            assert!((d.at_fraction(1.0) - s.y1).norm() < 1e-14);
            for th in [0.1, 0.3, 0.5, 0.7, 0.9] {
                let tm = s.t0 + th * s.h;
                let exact = Vector2::new(tm.cos(), -tm.sin());
                worst_dense = worst_dense.max((d.at_fraction(th) - exact).norm());
            }
            (t, y, f0) = (s.t1(), s.y1, s.f1);
            steps += 1;
        }
        // The global error after 10 s is a few times the local tolerance.
        let end = (y - Vector2::new(t.cos(), -t.sin())).norm();
        assert!(end < 1e-9, "end error {end:e}");
        assert!(worst_dense < 1e-9, "dense error {worst_dense:e}");
        // Order 8: far fewer steps than DOPRI5 needs at this tolerance.
        assert!(steps < 60, "{steps} steps");
    }

    #[test]
    fn underflow_and_nan_trials_end_the_retry_loop() {
        let f = |_t: f64, y: &SVector<f64, 1>| SVector::<f64, 1>::new(y[0] * y[0]);
        let mut st = Dop853::new(&Dopri5Options::new(1e-10, 1e-12, 0.1, 1e-9));
        let (mut t, mut y) = (0.0, SVector::<f64, 1>::new(1.0));
        let mut f0 = f(t, &y);
        let mut failed = false;
        for _ in 0..100_000 {
            match st.step(&f, t, &y, &f0) {
                Ok((s, _)) => (t, y, f0) = (s.t1(), s.y1, s.f1),
                Err(_) => {
                    failed = true;
                    break;
                }
            }
        }
        assert!(failed && t < 1.0);
        let g = |t: f64, y: &Vector2<f64>| {
            if t > 0.0 {
                Vector2::new(f64::NAN, f64::NAN)
            } else {
                Vector2::new(y[1], -y[0])
            }
        };
        let mut st = Dop853::new(&Dopri5Options::new(1e-7, 0.0, 0.1, 0.0));
        let y = Vector2::new(1.0, 0.0);
        match st.step(&g, 0.0, &y, &g(0.0, &y)) {
            Err(StepError::Underflow { h, .. }) => assert!(h < H_FLOOR, "{h}"),
            other => panic!("expected an underflow, got {other:?}"),
        }
    }
}
