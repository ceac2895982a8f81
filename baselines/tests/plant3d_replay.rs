//! The 3-D plant as the planar plant's special case under the baselines' own settings
//! (docs/model3d.md, Checks): every baseline of [`NAMES`] and the oracle chooses its
//! settings on the planar environment (`vertical`, `lateral_050`, `lateral_045`), and
//! both plants replay them open loop, so that no closed loop amplifies a difference.

use baselines::{make, oracle_setting, NAMES};
use hopper_env::env::ActionMode;
use hopper_env::plant3d::{HopRecord3d, Sim3dConfig, Simulator3d};
use hopper_env::sim::{HopRecord, Simulator, NOMINAL_STANCE_TIME};
use hopper_env::{HopperEnv, IntegratorOptions, Method, PlantParams, Scenario, SimConfig};

/// (setting, commanded speed) per hop of `policy` on `scenario`, up to a failure.
fn recorded(policy: &str, scenario: &str) -> (Scenario, Vec<(f64, f64)>) {
    let sc = Scenario::builtin(scenario).unwrap();
    let targets = sc.targets();
    let mut env = HopperEnv::new(sc.clone(), ActionMode::Metres).unwrap();
    let mut pol = (policy != "oracle").then(|| make(policy, &PlantParams::default()).unwrap());
    let mut obs = env.reset(Some(0));
    let mut out = Vec::new();
    for (_, xdot_d) in targets {
        let action = match &mut pol {
            Some(p) => p.act(&obs.as_agent_sees()),
            None => oracle_setting(&env, 1e-9),
        };
        let r = env.step(action).unwrap();
        if r.terminated {
            break;
        }
        out.push((r.info.setting, xdot_d));
        obs = r.obs;
        if r.truncated {
            break;
        }
    }
    (sc, out)
}

/// Apex heights and forward speeds of both plants replaying `seq` from the scenario's
/// initial state, at the tolerances `integ`.
fn replay(sc: &Scenario, seq: &[(f64, f64)], integ: &IntegratorOptions) -> [Vec<(f64, f64)>; 2] {
    let cfg = SimConfig {
        integrator: integ.clone(),
        ..Default::default()
    };
    let (y0, xdot0) = (sc.initial.y0, sc.initial.xdot0);
    let mut planar = Simulator::new(cfg, y0, xdot0, NOMINAL_STANCE_TIME);
    let cfg3 = Sim3dConfig {
        integrator: integ.clone(),
        ..Default::default()
    };
    let mut spatial = Simulator3d::from_planar(cfg3, &planar.st, 0.0);
    let (mut rec, mut rec3) = (HopRecord::default(), HopRecord3d::default());
    let mut out = [Vec::new(), Vec::new()];
    for &(l_set, v_d) in seq {
        planar.st.inputs.xdot_d = v_d;
        planar.hop(l_set, &mut rec, &mut ()).unwrap();
        out[0].push((rec.apex.y, rec.apex.xdot));
        spatial.st.inputs.v_d = v_d;
        let a = spatial.hop(l_set, &mut rec3, &mut ()).unwrap();
        out[1].push((a.height, a.velocity.x));
        assert_eq!(a.velocity.z, 0.0);
    }
    out
}

fn max_diff([a, b]: [&Vec<(f64, f64)>; 2]) -> (f64, f64) {
    a.iter().zip(b).fold((0.0f64, 0.0f64), |(h, v), (x, y)| {
        (h.max((x.0 - y.0).abs()), v.max((x.1 - y.1).abs()))
    })
}

#[test]
fn the_3d_plant_replays_every_baselines_planar_settings() {
    // rtol 1e-11 with atol 1e-13 (docs/model3d.md, Checks, for why not 1e-12).
    let tight = IntegratorOptions {
        method: Method::Dop853,
        rtol: 1e-11,
        atol: 1e-13,
        atol_fast: 1e-13,
        ..Default::default()
    };
    let default = IntegratorOptions::default();
    let mut worst_default = (0.0f64, 0.0f64);
    for scenario in ["vertical", "lateral_050", "lateral_045"] {
        for policy in NAMES.iter().copied().chain(["oracle"]) {
            let (sc, seq) = recorded(policy, scenario);
            assert!(seq.len() >= 5, "{policy} on {scenario}: {} hops", seq.len());
            let [planar_tight, spatial_tight] = replay(&sc, &seq, &tight);
            let (dh, dv) = max_diff([&planar_tight, &spatial_tight]);
            assert!(
                dh <= 1e-9 && dv <= 1e-9,
                "{policy} on {scenario} ({} hops), tight: apex {dh:e} m, speed {dv:e} m/s",
                seq.len()
            );
            // At the default tolerances these sequences take the planar plant itself past
            // 1e-7 off its tight run (docs/model3d.md, Checks), so the 3-D plant is held
            // to the planar plant's own accuracy there: off the planar tight run by at most
            // ten times the planar plant's error (worst measured 6.8 times), or 1e-7.
            let [planar, spatial] = replay(&sc, &seq, &default);
            let (dh, dv) = max_diff([&planar, &spatial]);
            let (ph, pv) = max_diff([&planar, &planar_tight]);
            let (sh, sv) = max_diff([&spatial, &planar_tight]);
            assert!(
                sh <= (10.0 * ph).max(1e-7) && sv <= (10.0 * pv).max(1e-7),
                "{policy} on {scenario}, default: 3-D off tight {sh:e} m, {sv:e} m/s; \
                 planar off tight {ph:e} m, {pv:e} m/s"
            );
            eprintln!(
                "{policy} on {scenario} ({} hops), default: plants apart {dh:.1e} m, \
                 {dv:.1e} m/s; planar off tight {ph:.1e} m, {pv:.1e} m/s; 3-D off tight \
                 {sh:.1e} m, {sv:.1e} m/s",
                seq.len()
            );
            worst_default = (worst_default.0.max(ph), worst_default.1.max(sh));
        }
    }
    eprintln!("worst apex error off tight at the defaults, planar and 3-D: {worst_default:?}");
}
