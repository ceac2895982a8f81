//! Core figures for `research/perf.py` (docs/performance.md), printed as one
//! JSON object: hops/s and integrator steps per hop on one thread (constant setting
//! 0.27 m, best of several timed rounds), and the tolerance sweep of docs/integrator.md,
//! Accuracy: the largest apex-height deviation of a 150-hop `lateral_050` run from the
//! same run with DOPRI5 at rtol 1e-11, for DOPRI5 and DOP853 (`integrator.method`),
//! with the evaluations of the vector field per hop; the default timed against the
//! previous one (DOPRI5 at rtol 3e-8) in alternating rounds; and the vector env's
//! scaling over threads (docs/integrator.md, Alternatives measured).
//!
//! `cargo run --release -p hopper_env --example perf_core [-- SECONDS_PER_ROUND]`
use hopper_env::env::ActionMode;
use hopper_env::sim::{HopRecord, PathRecorder, Phase, Simulator, NOMINAL_STANCE_TIME};
use hopper_env::vec_env::VecHopperEnv;
use hopper_env::{HopperEnv, Scenario};
use std::hint::black_box;
use std::time::Instant;

const SETTING: f64 = 0.27;
const ROUNDS: usize = 5;
const ACCURACY_HOPS: usize = 150;
/// The scenarios of the accuracy constraint (hopper_env/tests/accuracy.rs).
const ACCURACY_SCENARIOS: [&str; 3] = ["vertical", "lateral_050", "lateral_045"];

/// The integrator default before DOP853 became it (docs/integrator.md, Accuracy).
fn previous_default() -> serde_json::Value {
    serde_json::json!({"method": "dopri5", "rtol": 3e-8, "atol": 3e-9, "atol_fast": 3e-7})
}

fn scenario(name: &str, integrator: serde_json::Value) -> Scenario {
    let mut sc = Scenario::builtin(name).expect("builtin scenario");
    if !integrator.is_null() {
        sc.overrides = serde_json::from_value(serde_json::json!({ "integrator": integrator }))
            .expect("integrator overrides");
        sc.validate().expect("valid overrides");
    }
    sc
}

/// One episode from seed 0: hops, integrator steps, apex heights.
fn episode(env: &mut HopperEnv, max_hops: usize) -> (u64, f64, Vec<f64>) {
    env.reset(Some(0));
    let (mut hops, mut steps, mut apex) = (0u64, 0.0, Vec::new());
    loop {
        let r = env.step(black_box(SETTING)).expect("running episode");
        hops += 1;
        steps += r.info.integrator_steps;
        apex.push(r.info.apex_height);
        if r.terminated || r.truncated || apex.len() >= max_hops {
            return (hops, steps, apex);
        }
    }
}

/// Hops/s of one round of about `seconds` on `env`.
fn one_round(env: &mut HopperEnv, seconds: f64) -> f64 {
    let start = Instant::now();
    let mut hops = 0u64;
    while start.elapsed().as_secs_f64() < seconds {
        hops += episode(env, usize::MAX).0;
    }
    hops as f64 / start.elapsed().as_secs_f64()
}

/// The stiff plant inside the documented ranges on which the explicit methods end
/// their first hop on the hop budget (docs/integrator.md, Limits), as `vertical`.
fn stiff_scenario(integrator: serde_json::Value) -> Scenario {
    let mut sc = Scenario::builtin("vertical").expect("builtin scenario");
    sc.overrides = serde_json::from_value(serde_json::json!({
        "plant": {"m_u": 1e-4, "k_p_len": 1e6, "k_d_len": 1e5},
        "integrator": integrator,
    }))
    .expect("stiff overrides");
    sc.validate().expect("valid overrides");
    sc
}

/// Up to `hops` hops of `sc` at the constant setting, in the simulator: hops flown,
/// steps and f evaluations per hop, best µs per hop over [`ROUNDS`] repetitions, and
/// the failure that ended the run if any.
fn stiff_run(sc: &Scenario, hops: usize) -> serde_json::Value {
    let mut best = f64::INFINITY;
    let mut out = serde_json::Value::Null;
    for _ in 0..ROUNDS {
        let mut sim = Simulator::new(
            sc.sim_config().expect("valid"),
            sc.initial.y0,
            sc.initial.xdot0,
            NOMINAL_STANCE_TIME,
        );
        let (mut n, mut steps, mut evals, mut failure) = (0u32, 0u64, 0u64, None);
        let start = Instant::now();
        for (_, xdot_d) in sc.targets().iter().take(hops) {
            sim.st.inputs.xdot_d = *xdot_d;
            let mut rec = HopRecord::default();
            let r = sim.hop(black_box(SETTING), &mut rec, &mut ());
            n += 1;
            steps += u64::from(rec.accepted_steps + rec.rejected_steps);
            evals += u64::from(rec.f_evals);
            if let Err(e) = r {
                failure = Some(e.detail);
                break;
            }
        }
        let us = start.elapsed().as_secs_f64() * 1e6 / f64::from(n);
        if us < best {
            best = us;
            out = serde_json::json!({
                "hops": n, "steps_per_hop": steps as f64 / f64::from(n),
                "f_evals_per_hop": evals as f64 / f64::from(n), "us_per_hop": us,
                "failure": failure,
            });
        }
    }
    out
}

/// Hops, and steps (accepted + rejected) and evaluations of the vector field per hop,
/// over the first [`ACCURACY_HOPS`] hops of `sc` at the constant setting, from the
/// simulator's hop records.
fn work_per_hop(sc: &Scenario) -> (u64, f64, f64) {
    let mut sim = Simulator::new(
        sc.sim_config().expect("valid"),
        sc.initial.y0,
        sc.initial.xdot0,
        NOMINAL_STANCE_TIME,
    );
    let (mut steps, mut evals, mut n) = (0u64, 0u64, 0u64);
    for (_, xdot_d) in sc.targets().iter().take(ACCURACY_HOPS) {
        sim.st.inputs.xdot_d = *xdot_d;
        let mut rec = HopRecord::default();
        sim.hop(SETTING, &mut rec, &mut ()).expect("hop");
        steps += u64::from(rec.accepted_steps + rec.rejected_steps);
        evals += u64::from(rec.f_evals);
        n += 1;
    }
    (n, steps as f64 / n as f64, evals as f64 / n as f64)
}

/// Best hops/s over [`ROUNDS`] rounds of about `seconds` each, and steps per hop.
fn rate(sc: Scenario, seconds: f64) -> (f64, f64) {
    let mut env = HopperEnv::new(sc, ActionMode::Metres).expect("valid scenario");
    let (n, steps, _) = episode(&mut env, usize::MAX);
    let best = (0..ROUNDS)
        .map(|_| one_round(&mut env, seconds))
        .fold(0.0f64, f64::max);
    (best, steps / n as f64)
}

/// A reset `num_envs`-env `lateral_050` vector env on `threads` threads.
fn vector_env(num_envs: usize, threads: usize) -> VecHopperEnv {
    let proto = HopperEnv::new(
        scenario("lateral_050", serde_json::Value::Null),
        ActionMode::Metres,
    )
    .expect("valid scenario");
    let mut v = VecHopperEnv::new(&proto, num_envs, threads, false).expect("vector env");
    let seeds: Vec<Option<u64>> = (0..num_envs as u64).map(Some).collect();
    v.reset(&seeds, &vec![true; num_envs]).expect("reset");
    v
}

/// Hops of one vector-env round (at least two steps; see [`vector_round`]).
const VECTOR_ROUND_HOPS: usize = 8192;

/// Hops/s of one round on `v`: a reset (seeds 0.., untimed), then `steps` steps, so
/// that every env compared flies the same hops of its episodes (rounds of a fixed time
/// would leave the faster env further into its episodes, among the costlier hops at
/// speed). Autoreset steps are not hops.
fn vector_round(v: &mut VecHopperEnv, steps: usize) -> f64 {
    let n = v.len();
    let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
    v.reset(&seeds, &vec![true; n]).expect("reset");
    let actions = vec![SETTING; n];
    let start = Instant::now();
    let mut hops = 0usize;
    for _ in 0..steps {
        let outs = v.step(black_box(&actions)).expect("step");
        hops += outs.iter().filter(|o| !o.autoreset).count();
    }
    hops as f64 / start.elapsed().as_secs_f64()
}

/// Runs `a` and `b` in alternate rounds, so that a slow drift of the machine (other
/// load, the host's scheduling of the virtual CPUs) falls on both alike. Returns the
/// best rate of each and the per-round ratios b / a.
fn interleaved(mut a: impl FnMut() -> f64, mut b: impl FnMut() -> f64) -> (f64, f64, Vec<f64>) {
    let (mut best_a, mut best_b, mut ratios) = (0.0f64, 0.0f64, Vec::new());
    for _ in 0..ROUNDS {
        let ra = a();
        let rb = b();
        best_a = best_a.max(ra);
        best_b = best_b.max(rb);
        ratios.push(rb / ra);
    }
    (best_a, best_b, ratios)
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// The Rust vector env alone (no Python): `num_envs` envs on one thread against the
/// same on two, in alternate rounds; and the machine's ceiling for that workload, two
/// threads each stepping its own `num_envs / 2`-env vector env on one thread (no
/// sharing, no synchronisation) against the one-thread env, also in alternate rounds.
fn vector_scaling(num_envs: usize) -> serde_json::Value {
    let steps = (VECTOR_ROUND_HOPS / num_envs).max(2);
    let mut one = vector_env(num_envs, 1);
    let mut two = vector_env(num_envs, 2);
    let (r1, r2, ratios) = interleaved(
        || vector_round(&mut one, steps),
        || vector_round(&mut two, steps),
    );
    let mut halves = [vector_env(num_envs / 2, 1), vector_env(num_envs / 2, 1)];
    let (solo, pair, pair_ratios) = interleaved(
        || vector_round(&mut one, steps),
        || {
            std::thread::scope(|s| {
                let handles: Vec<_> = halves
                    .iter_mut()
                    .map(|v| s.spawn(move || vector_round(v, steps)))
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("worker"))
                    .sum::<f64>()
            })
        },
    );
    serde_json::json!({
        "num_envs": num_envs,
        "one_thread_hops_per_s": r1,
        "two_threads_hops_per_s": r2,
        "ratio_of_best": r2 / r1,
        "ratio_per_round": ratios,
        "ratio_median": median(&ratios),
        "ceiling": {
            "one_thread_hops_per_s": solo,
            "two_independent_hops_per_s": pair,
            "ratio_of_best": pair / solo,
            "ratio_per_round": pair_ratios,
            "ratio_median": median(&pair_ratios),
        },
    })
}

/// What a 2-thread step loses to the spread of hop times, free of the machine's noise:
/// the hops of `num_envs` `lateral_050` envs timed one by one on one thread, 1,500
/// steps, and the time the slower thread would take, over half the step's total, when
/// each thread steps a fixed half (as the vector env did) and when the threads take
/// from either end until they meet (as it does now: `StealQueues`).
fn load_balance(num_envs: usize) -> serde_json::Value {
    let proto = HopperEnv::new(
        scenario("lateral_050", serde_json::Value::Null),
        ActionMode::Metres,
    )
    .expect("valid scenario");
    let mut envs: Vec<HopperEnv> = (0..num_envs as u64)
        .map(|k| {
            let mut e = proto.clone();
            e.reset(Some(k));
            e
        })
        .collect();
    let steps = 1_500;
    let (mut ideal, mut halves, mut two_ended) = (0.0, 0.0, 0.0);
    let mut t = vec![0.0; num_envs];
    for _ in 0..steps {
        for (e, tk) in envs.iter_mut().zip(t.iter_mut()) {
            let start = Instant::now();
            let r = e.step(black_box(SETTING)).expect("step");
            *tk = start.elapsed().as_secs_f64();
            if r.terminated || r.truncated {
                e.reset(None);
            }
        }
        let total: f64 = t.iter().sum();
        let first: f64 = t[..num_envs / 2].iter().sum();
        ideal += total / 2.0;
        halves += first.max(total - first);
        let (mut i, mut j, mut a, mut b) = (0, num_envs, 0.0f64, 0.0f64);
        while i < j {
            if a <= b {
                a += t[i];
                i += 1;
            } else {
                j -= 1;
                b += t[j];
            }
        }
        two_ended += a.max(b);
    }
    serde_json::json!({
        "num_envs": num_envs, "steps": steps,
        "fixed_halves_excess": halves / ideal - 1.0,
        "two_ended_excess": two_ended / ideal - 1.0,
    })
}

/// Recorded points (accepted steps and events) per hop in each phase, and simulated
/// seconds per hop in each, over a 150-hop run of `sc`.
fn by_phase(sc: Scenario) -> serde_json::Value {
    let mut env = HopperEnv::new(sc, ActionMode::Metres).expect("valid scenario");
    env.reset(Some(0));
    let mut points = [0usize; 3];
    let mut seconds = [0.0f64; 3];
    for _ in 0..ACCURACY_HOPS {
        let mut rec = PathRecorder::default();
        env.step_observed(SETTING, &mut rec)
            .expect("running episode");
        for w in rec.points.windows(2) {
            let i = w[1].2.code() as usize;
            points[i] += 1;
            seconds[i] += w[1].0 - w[0].0;
        }
    }
    let n = ACCURACY_HOPS as f64;
    let mut out = serde_json::Map::new();
    for ph in Phase::ALL {
        let i = ph.code() as usize;
        out.insert(
            ph.name().into(),
            serde_json::json!({"points_per_hop": points[i] as f64 / n, "seconds_per_hop": seconds[i] / n}),
        );
    }
    out.into()
}

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("seconds per round"))
        .unwrap_or(0.5);
    let mut core = serde_json::Map::new();
    for name in ["vertical", "lateral_050"] {
        let (hops_s, steps) = rate(scenario(name, serde_json::Value::Null), seconds);
        core.insert(
            name.into(),
            serde_json::json!({"hops_per_s": hops_s, "us_per_hop": 1e6 / hops_s, "steps_per_hop": steps}),
        );
    }
    let tight =
        serde_json::json!({"method": "dopri5", "rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12});
    let references: Vec<Vec<f64>> = ACCURACY_SCENARIOS
        .iter()
        .map(|name| {
            let mut env = HopperEnv::new(scenario(name, tight.clone()), ActionMode::Metres)
                .expect("valid scenario");
            episode(&mut env, ACCURACY_HOPS).2
        })
        .collect();
    let mut sweep = Vec::new();
    // The cheapest DOP853 row (f evaluations per hop) that holds 1e-7 m on all three.
    let mut loosest_dop853: Option<(f64, serde_json::Value)> = None;
    // The default ratios, atol = rtol / 10 and atol_fast = 10 rtol; for DOP853 also
    // atol_fast = rtol, which the fast coordinates need at its longer steps, and h_max
    // raised above the default 20 ms, which tells whether stability or accuracy limits
    // its flight steps (docs/integrator.md, Alternatives measured); Rodas5P, whose
    // stability does not bound its steps, also with h_max raised.
    const H_MAX: f64 = 0.02;
    let rows = [1e-3f64, 1e-5, 1e-6, 1e-7, 3e-8, 1e-8]
        .map(|r| ("dopri5", r, 10.0, H_MAX))
        .into_iter()
        .chain([1e-4f64, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9].map(|r| ("dop853", r, 10.0, H_MAX)))
        .chain([1e-8f64, 3e-9, 1e-9].map(|r| ("dop853", r, 1.0, H_MAX)))
        .chain([1e-6f64, 1e-7, 1e-8, 1e-9].map(|r| ("dop853", r, 10.0, 0.03)))
        .chain([1e-6f64, 1e-7, 1e-8, 1e-9].map(|r| ("dop853", r, 10.0, 0.1)))
        .chain([1e-4f64, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9].map(|r| ("rodas5p", r, 10.0, H_MAX)))
        .chain([1e-6f64, 1e-8].map(|r| ("rodas5p", r, 10.0, 0.1)));
    for (method, rtol, fast_ratio, h_max) in rows {
        let mut tols = serde_json::json!({"method": method, "rtol": rtol, "atol": rtol / 10.0, "atol_fast": (rtol * fast_ratio).min(1e-2)});
        if h_max != H_MAX {
            tols["h_max"] = h_max.into();
        }
        let mut by_scenario = serde_json::Map::new();
        let mut worst = 0.0f64;
        for (name, reference) in ACCURACY_SCENARIOS.iter().zip(&references) {
            let mut env = HopperEnv::new(scenario(name, tols.clone()), ActionMode::Metres)
                .expect("valid scenario");
            let apex = episode(&mut env, ACCURACY_HOPS).2;
            let dev = apex
                .iter()
                .zip(reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            worst = worst.max(dev);
            by_scenario.insert((*name).into(), dev.into());
        }
        let sc = scenario("lateral_050", tols.clone());
        let (n, steps_per_hop, evals) = work_per_hop(&sc);
        let (hops_s, _) = rate(sc, seconds / 2.0);
        if method == "dop853"
            && worst < 1e-7
            && loosest_dop853.as_ref().is_none_or(|(e, _)| evals < *e)
        {
            loosest_dop853 = Some((evals, tols.clone()));
        }
        sweep.push(serde_json::json!({
            "method": method, "integrator": tols, "hops": n,
            "steps_per_hop": steps_per_hop, "f_evals_per_hop": evals,
            "us_per_hop": 1e6 / hops_s,
            "max_apex_deviation_m": by_scenario["lateral_050"],
            "max_apex_deviation_m_by_scenario": by_scenario,
        }));
    }
    // The default against the previous one (DOPRI5 at rtol 3e-8), in alternating
    // rounds, best of each: the machine is shared and noisy.
    let method_comparison = {
        let mut envs = [previous_default(), serde_json::Value::Null].map(|t| {
            HopperEnv::new(scenario("lateral_050", t), ActionMode::Metres).expect("valid")
        });
        let mut best = [0.0f64; 2];
        for _ in 0..2 * ROUNDS {
            for (env, b) in envs.iter_mut().zip(best.iter_mut()) {
                *b = b.max(one_round(env, seconds));
            }
        }
        serde_json::json!({
            "scenario": "lateral_050", "rounds": 2 * ROUNDS,
            "previous_default": {"integrator": previous_default(), "us_per_hop": 1e6 / best[0], "hops_per_s": best[0]},
            "default": {"us_per_hop": 1e6 / best[1], "hops_per_s": best[1]},
            "speed_up": best[1] / best[0],
            "cheapest_dop853_within_1e-7_m": loosest_dop853.map(|(_, t)| t),
        })
    };
    let phases = serde_json::json!({
        "default": by_phase(scenario("lateral_050", serde_json::Value::Null)),
        "previous_default": by_phase(scenario("lateral_050", previous_default())),
    });
    let stiff_plant: Vec<_> = [
        serde_json::json!({"method": "dop853"}),
        serde_json::json!({"method": "rodas5p"}),
        serde_json::json!({"method": "rodas5p", "h_max": 0.1}),
    ]
    .into_iter()
    .map(|t| {
        let run = stiff_run(&stiff_scenario(t.clone()), 20);
        serde_json::json!({"integrator": t, "run": run})
    })
    .collect();
    let vector: Vec<_> = [8usize, 64, 512, 4096]
        .iter()
        .map(|&n| vector_scaling(n))
        .collect();
    let out = serde_json::json!({
        "setting_m": SETTING,
        "rust_vector_scaling": vector,
        "load_balance_64": load_balance(64),
        "lateral_050_by_phase": phases,
        "core": core,
        "accuracy_reference": {"scenario": "lateral_050", "scenarios": ACCURACY_SCENARIOS, "hops": ACCURACY_HOPS, "rtol": 1e-11, "atol": 1e-12, "atol_fast": 1e-12},
        "tolerance_sweep": sweep,
        "method_comparison": method_comparison,
        "stiff_plant": stiff_plant,
    });
    println!("{out}");
}
