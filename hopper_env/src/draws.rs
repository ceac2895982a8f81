//! The random draws of an episode's reset (the drop height, the random target levels)
//! and the draws they are made of: one place that the environments and the snapshot
//! check share, so that a restored snapshot's targets can be drawn again.

use rand_chacha::rand_core::Rng;
use rand_chacha::ChaCha8Rng;

use crate::params::PlantParams;
use crate::scenario::Scenario;

/// A jittered drop height stays at least this far above the lift-off height, m.
const MIN_DROP_CLEARANCE: f64 = 1e-3;

/// Standard normal draw by Box-Muller (rand_distr is not among the project's
/// dependencies, and two lines do not justify one).
pub(crate) fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64);
    let u2 = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

pub(crate) fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The drop height of a reset: `initial.y0` with its jitter drawn from `rng`, kept
/// above the lift-off height.
pub(crate) fn drop_height(sc: &Scenario, p: &PlantParams, rng: &mut ChaCha8Rng) -> f64 {
    let ini = &sc.initial;
    if ini.y0_jitter > 0.0 {
        (ini.y0 + ini.y0_jitter * (2.0 * uniform(rng) - 1.0))
            .max(p.l_max + p.d_hip + MIN_DROP_CLEARANCE)
    } else {
        ini.y0
    }
}

/// Heights of the random target levels (and, for a 3-D scenario with
/// `random_targets.speed_max`, a speed and heading per level) written over `targets`
/// and `headings` (rad), drawn from `rng` in hold-block order: level, hold, then speed
/// and heading.
pub(crate) fn draw_random_targets(
    sc: &Scenario,
    rng: &mut ChaCha8Rng,
    targets: &mut [(f64, f64)],
    headings: &mut [f64],
) {
    let Some(r) = &sc.random_targets else {
        return;
    };
    let mut i = 0;
    while i < targets.len() {
        let level = r.y_min + (r.y_max - r.y_min) * uniform(rng);
        let span = (r.hold_max - r.hold_min + 1) as f64;
        let hold = r.hold_min + ((uniform(rng) * span) as u32).min(r.hold_max - r.hold_min);
        let velocity = r.speed_max.map(|v_max| {
            let speed = v_max * uniform(rng);
            let turn = r.heading_deg_max.unwrap_or(0.0) * (2.0 * uniform(rng) - 1.0);
            (speed, turn.to_radians())
        });
        let end = (i + hold as usize).min(targets.len());
        for j in i..end {
            targets[j].0 = level;
            if let Some((speed, turn)) = velocity {
                targets[j].1 = speed;
                headings[j] += turn;
            }
        }
        i = end;
    }
}

/// The draws of a reset from `rng`, in order: the drop height (m), then the random
/// target levels over the scenario's targets and headings (the restore check of
/// snapshots, `snapshot::Origin::derive`, draws them again).
pub(crate) fn draw_episode(
    sc: &Scenario,
    p: &PlantParams,
    rng: &mut ChaCha8Rng,
) -> (f64, Vec<(f64, f64)>, Vec<f64>) {
    let y0 = drop_height(sc, p, rng);
    let mut targets = sc.targets();
    let mut headings = sc.headings();
    draw_random_targets(sc, rng, &mut targets, &mut headings);
    (y0, targets, headings)
}
