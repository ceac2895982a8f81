//! Scenarios (docs/environment.md, Scenarios): initial condition, per-hop targets, noise, parameter
//! overrides and which hops the metrics skip, loaded from JSON with unknown keys
//! rejected.

use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::error::check_range;
use crate::error::HopperError;
use crate::integrator::IntegratorOptions;
use crate::params::{ControlGains, PlantParams, SimConfig, L_MAX_DEFAULT, L_SET_MIN};
use crate::strict_json::from_str_named;

/// Drop state of the first apex: body at rest (vertically) at `y0`, level, leg at L_max.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Initial {
    /// Drop height of the body c.m., m.
    pub y0: f64,
    /// Initial forward speed, m/s.
    pub xdot0: f64,
    /// Uniform jitter added to y0 at each reset, +- m.
    pub y0_jitter: f64,
}

impl Default for Initial {
    fn default() -> Self {
        Self {
            y0: 0.75,
            xdot0: 0.0,
            y0_jitter: 0.0,
        }
    }
}

/// `hops` consecutive hops whose targets go linearly from (`y_d`, `xdot_d`) to
/// (`y_d_end`, `xdot_d_end`) (constant when the end values are absent).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// Number of hops in the segment.
    pub hops: u32,
    /// Target apex height, m.
    pub y_d: f64,
    /// Target forward speed, m/s.
    #[serde(default)]
    pub xdot_d: f64,
    /// Target apex height at the segment's last hop (linear ramp from `y_d`), m; `None` holds `y_d`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_d_end: Option<f64>,
    /// Target speed at the segment's last hop (linear ramp from `xdot_d`), m/s; `None` holds `xdot_d`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xdot_d_end: Option<f64>,
    /// 3-D only: heading of the commanded velocity, degrees, a rotation about the up
    /// axis from +x (docs/model3d.md, Frames); `None` is 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg: Option<f64>,
    /// 3-D only: heading at the segment's last hop (linear ramp, a turn), degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg_end: Option<f64>,
}

/// Random piecewise-constant apex targets drawn at each reset (for training): each
/// level is uniform in [y_min, y_max] and held for a uniform number of hops in
/// [hold_min, hold_max]. Replaces the heights of the profile; speeds are kept.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomTargets {
    /// Lowest target apex height, m.
    pub y_min: f64,
    /// Highest target apex height, m.
    pub y_max: f64,
    /// Fewest hops a random level holds.
    pub hold_min: u32,
    /// Most hops a random level holds.
    pub hold_max: u32,
    /// 3-D only: each level also draws a commanded speed, uniform in [0, speed_max]
    /// m/s (replacing the profile's speed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_max: Option<f64>,
    /// 3-D only: and a heading uniform in +-heading_deg_max degrees about the
    /// profile's (needs `speed_max`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg_max: Option<f64>,
}

/// 3-D only: lateral pushes (docs/environment3d.md, Pushes). At each apex after the
/// first `skip_hops`, with `probability`, the whole robot's horizontal velocity (body
/// and foot alike, an impulse through the system's c.m.) changes by a normal draw of
/// standard deviation `speed_sd` along the commanded lateral axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pushes {
    /// Chance of a push at an apex, in [0, 1].
    pub probability: f64,
    /// Standard deviation of the velocity change, m/s.
    pub speed_sd: f64,
}

/// Which plant a scenario is written for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Model {
    /// The planar plant (docs/model.md); also runs on the 3-D one as its special case.
    #[default]
    #[serde(rename = "planar")]
    Planar,
    /// The 3-D plant only (docs/model3d.md): may use headings, pushes and `body`.
    #[serde(rename = "3d")]
    Spatial,
}

impl Model {
    fn is_planar(&self) -> bool {
        *self == Model::Planar
    }
}

/// Gaussian noise: standard deviations of the sensed observation entries and of the
/// realised leg setting.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Noise {
    /// On heights (apex, touch-down, lift-off), m.
    pub height: f64,
    /// On linear speeds, m/s.
    pub speed: f64,
    /// On angles (pitch, leg angles), rad.
    pub angle: f64,
    /// On angular rates, rad/s.
    pub rate: f64,
    /// On leg lengths, m.
    pub length: f64,
    /// On the stance duration, s.
    pub time: f64,
    /// On the leg setting the actuator realises, m.
    pub action: f64,
}

impl Noise {
    /// True when every standard deviation is zero (no draw is made).
    pub fn is_zero(&self) -> bool {
        [
            self.height,
            self.speed,
            self.angle,
            self.rate,
            self.length,
            self.time,
            self.action,
        ]
        .iter()
        .all(|v| *v == 0.0)
    }
}

/// Partial overrides of the simulator configuration: a JSON object per section.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Overrides {
    /// Plant parameters to replace (keys of [`crate::PlantParams`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<serde_json::Map<String, serde_json::Value>>,
    /// Gains to replace (keys of [`crate::ControlGains`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<serde_json::Map<String, serde_json::Value>>,
    /// Integrator options to replace (keys of [`crate::IntegratorOptions`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator: Option<serde_json::Map<String, serde_json::Value>>,
    /// 3-D only: body parameters to replace (keys of
    /// [`crate::plant3d::Body3dParams`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<serde_json::Map<String, serde_json::Value>>,
}

/// An episode definition: the drop, the target profile, noise, parameter overrides and the action box (see docs/environment.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (the built-in scenarios' key).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The drop that starts the episode.
    #[serde(default)]
    pub initial: Initial,
    /// Target segments, in order; their hops add up to the episode length.
    pub profile: Vec<Segment>,
    /// Random target levels that replace the profile's heights at each reset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_targets: Option<RandomTargets>,
    /// Sensor and actuator noise.
    #[serde(default)]
    pub noise: Noise,
    /// Parameter overrides on the defaults.
    #[serde(default)]
    pub overrides: Overrides,
    /// The metrics ignore this many first hops (the transient after the drop).
    #[serde(default)]
    pub skip_hops: u32,
    /// Reward of a failed hop is -fall_penalty.
    #[serde(default = "default_fall_penalty")]
    pub fall_penalty: f64,
    /// Action bounds of the leg setting, m.
    #[serde(default = "default_action_low")]
    pub action_low: f64,
    /// Upper action bound of the leg setting, m.
    #[serde(default = "default_action_high")]
    pub action_high: f64,
    /// 3-D only: lateral pushes at seeded random apexes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pushes: Option<Pushes>,
    /// The plant it is written for; `"3d"` allows the 3-D fields (last, so that the
    /// older fields keep their positions in a positional array, which is refused).
    #[serde(default, skip_serializing_if = "Model::is_planar")]
    pub model: Model,
}

fn default_fall_penalty() -> f64 {
    1.0
}
fn default_action_low() -> f64 {
    L_SET_MIN
}
fn default_action_high() -> f64 {
    L_MAX_DEFAULT
}

/// Most hops of one episode (all profile segments together): the per-hop targets are
/// held in memory, 16 bytes a hop (see docs/environment.md, Episode end).
pub const MAX_TOTAL_HOPS: u32 = 1_000_000;

/// Scenarios shipped in `configs/`, embedded so that a name works from anywhere.
pub const BUILTIN: [(&str, &str); 27] = [
    ("vertical", include_str!("../../configs/vertical.json")),
    (
        "lateral_050",
        include_str!("../../configs/lateral_050.json"),
    ),
    (
        "lateral_045",
        include_str!("../../configs/lateral_045.json"),
    ),
    (
        "vertical_short",
        include_str!("../../configs/vertical_short.json"),
    ),
    (
        "vertical_noisy",
        include_str!("../../configs/vertical_noisy.json"),
    ),
    (
        "random_targets",
        include_str!("../../configs/random_targets.json"),
    ),
    (
        "vertical_mismatch",
        include_str!("../../configs/vertical_mismatch.json"),
    ),
    (
        "vertical_seeded",
        include_str!("../../configs/vertical_seeded.json"),
    ),
    (
        "lateral_050_seeded",
        include_str!("../../configs/lateral_050_seeded.json"),
    ),
    (
        "lateral_045_seeded",
        include_str!("../../configs/lateral_045_seeded.json"),
    ),
    (
        "vertical_mismatch_seeded",
        include_str!("../../configs/vertical_mismatch_seeded.json"),
    ),
    (
        "lateral_050_gauge",
        include_str!("../../configs/lateral_050_gauge.json"),
    ),
    (
        "lateral_050_adiabatic",
        include_str!("../../configs/lateral_050_adiabatic.json"),
    ),
    (
        "lateral_050_i_s_02",
        include_str!("../../configs/lateral_050_i_s_02.json"),
    ),
    (
        "lateral_050_i_s_06",
        include_str!("../../configs/lateral_050_i_s_06.json"),
    ),
    (
        "lateral_050_ramp150",
        include_str!("../../configs/lateral_050_ramp150.json"),
    ),
    (
        "lateral_045_gauge",
        include_str!("../../configs/lateral_045_gauge.json"),
    ),
    (
        "lateral_045_adiabatic",
        include_str!("../../configs/lateral_045_adiabatic.json"),
    ),
    (
        "lateral_045_i_s_02",
        include_str!("../../configs/lateral_045_i_s_02.json"),
    ),
    (
        "lateral_045_i_s_06",
        include_str!("../../configs/lateral_045_i_s_06.json"),
    ),
    (
        "lateral_045_ramp150",
        include_str!("../../configs/lateral_045_ramp150.json"),
    ),
    (
        "vertical_3d",
        include_str!("../../configs/vertical_3d.json"),
    ),
    (
        "heading_30_3d",
        include_str!("../../configs/heading_30_3d.json"),
    ),
    ("turn_3d", include_str!("../../configs/turn_3d.json")),
    (
        "side_step_3d",
        include_str!("../../configs/side_step_3d.json"),
    ),
    (
        "push_recovery_3d",
        include_str!("../../configs/push_recovery_3d.json"),
    ),
    (
        "random_targets_3d",
        include_str!("../../configs/random_targets_3d.json"),
    ),
];

fn merge(
    section: &str,
    base: serde_json::Value,
    over: &Option<serde_json::Map<String, serde_json::Value>>,
) -> Result<serde_json::Value, HopperError> {
    let mut base = base;
    if let Some(over) = over {
        let obj = base.as_object_mut().ok_or_else(|| HopperError::Invalid {
            field: section.into(),
            message: "not an object".into(),
        })?;
        for (k, v) in over {
            if !obj.contains_key(k) {
                let known: Vec<&String> = obj.keys().collect();
                return Err(HopperError::Invalid {
                    field: format!("overrides.{section}.{k}"),
                    message: format!(
                        "unknown parameter; known: {}",
                        known
                            .iter()
                            .map(|s| s.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                });
            }
            obj.insert(k.clone(), v.clone());
        }
    }
    Ok(base)
}

fn section<T: serde::de::DeserializeOwned + Serialize>(
    name: &str,
    default: &T,
    over: &Option<serde_json::Map<String, serde_json::Value>>,
) -> Result<T, HopperError> {
    let base = serde_json::to_value(default).map_err(|e| HopperError::Json(e.to_string()))?;
    let merged = merge(name, base, over)?;
    serde_json::from_value(merged).map_err(|e| HopperError::Invalid {
        field: format!("overrides.{name}"),
        message: e.to_string(),
    })
}

/// The default plant with `over` applied (keys of [`PlantParams`]), validated as a
/// scenario's `overrides.plant`: an unknown key or a bad value is an error naming
/// `overrides.plant.<key>` or the field and its allowed range.
pub fn plant_with_overrides(
    over: &serde_json::Map<String, serde_json::Value>,
) -> Result<PlantParams, HopperError> {
    let plant: PlantParams = section("plant", &PlantParams::default(), &Some(over.clone()))?;
    plant.validate()?;
    Ok(plant)
}

/// Hop `i` of `hops` on the linear ramp from `a` to `b`.
fn ramp(a: f64, b: f64, i: u32, hops: u32) -> f64 {
    let f = if hops > 1 {
        i as f64 / (hops - 1) as f64
    } else {
        0.0
    };
    a + (b - a) * f
}

impl Scenario {
    /// Parses a scenario from JSON (unknown keys are errors).
    pub fn from_json(text: &str) -> Result<Self, HopperError> {
        let sc: Scenario = from_str_named(text).map_err(HopperError::Json)?;
        sc.validate()?;
        Ok(sc)
    }

    /// Reads a scenario JSON file.
    pub fn from_file(path: &Path) -> Result<Self, HopperError> {
        let text = std::fs::read_to_string(path).map_err(|e| HopperError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_json(&text)
    }

    /// A shipped scenario by name (see `BUILTIN`).
    pub fn builtin(name: &str) -> Result<Self, HopperError> {
        BUILTIN
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, text)| Self::from_json(text))
            .unwrap_or_else(|| {
                Err(HopperError::UnknownScenario {
                    name: name.into(),
                    known: Self::builtin_names().join(", "),
                })
            })
    }

    /// Names of the built-in scenarios.
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    /// The scenario as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("scenario serialises")
    }

    /// Number of hops of an episode (saturating; [`Scenario::validate`] caps it at
    /// [`MAX_TOTAL_HOPS`]).
    pub fn hops(&self) -> u32 {
        u32::try_from(self.total_hops()).unwrap_or(u32::MAX)
    }

    /// The profile's hops summed without overflow.
    fn total_hops(&self) -> u64 {
        self.profile.iter().map(|s| u64::from(s.hops)).sum()
    }

    /// The simulator configuration: defaults with the overrides applied, validated.
    pub fn sim_config(&self) -> Result<SimConfig, HopperError> {
        let cfg = SimConfig {
            plant: section("plant", &PlantParams::default(), &self.overrides.plant)?,
            control: section("control", &ControlGains::default(), &self.overrides.control)?,
            integrator: section(
                "integrator",
                &IntegratorOptions::default(),
                &self.overrides.integrator,
            )?,
        };
        cfg.validate()?;
        Ok(cfg)
    }

    /// The 3-D simulator configuration: [`Scenario::sim_config`] with the body's
    /// parameters and their overrides (docs/model3d.md, Parameters).
    pub fn sim3d_config(&self) -> Result<crate::plant3d::params::Sim3dConfig, HopperError> {
        let planar = self.sim_config()?;
        let body = section(
            "body",
            &crate::plant3d::params::Body3dParams::default(),
            &self.overrides.body,
        )?;
        body.validate()?;
        Ok(crate::plant3d::params::Sim3dConfig {
            plant: planar.plant,
            control: planar.control,
            integrator: planar.integrator,
            body,
        })
    }

    /// Commanded heading of each hop in order, rad (0 for a planar scenario), before
    /// random replacement.
    pub fn headings(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.hops() as usize);
        for seg in &self.profile {
            let h0 = seg.heading_deg.unwrap_or(0.0);
            let h1 = seg.heading_deg_end.unwrap_or(h0);
            out.extend((0..seg.hops).map(|i| ramp(h0, h1, i, seg.hops).to_radians()));
        }
        out
    }

    /// The first field that only a 3-D scenario may set, if any.
    pub fn spatial_field(&self) -> Option<String> {
        for (i, seg) in self.profile.iter().enumerate() {
            if seg.heading_deg.is_some() {
                return Some(format!("profile[{i}].heading_deg"));
            }
            if seg.heading_deg_end.is_some() {
                return Some(format!("profile[{i}].heading_deg_end"));
            }
        }
        if let Some(r) = &self.random_targets {
            if r.speed_max.is_some() {
                return Some("random_targets.speed_max".into());
            }
            if r.heading_deg_max.is_some() {
                return Some("random_targets.heading_deg_max".into());
            }
        }
        if self.pushes.is_some() {
            return Some("pushes".into());
        }
        self.overrides
            .body
            .as_ref()
            .map(|_| "overrides.body".into())
    }

    /// Target (apex height, speed) of each hop in order, before random replacement.
    pub fn targets(&self) -> Vec<(f64, f64)> {
        let mut out = Vec::with_capacity(self.hops() as usize);
        for seg in &self.profile {
            let y1 = seg.y_d_end.unwrap_or(seg.y_d);
            let v1 = seg.xdot_d_end.unwrap_or(seg.xdot_d);
            for i in 0..seg.hops {
                out.push((
                    ramp(seg.y_d, y1, i, seg.hops),
                    ramp(seg.xdot_d, v1, i, seg.hops),
                ));
            }
        }
        out
    }

    /// Checks the scenario and its configuration; the error names the field and its range.
    pub fn validate(&self) -> Result<(), HopperError> {
        let cfg = self.sim_config()?;
        let l_max = cfg.plant.l_max;
        if self.profile.is_empty() {
            return Err(HopperError::Invalid {
                field: "profile".into(),
                message: "must hold at least one segment".into(),
            });
        }
        // The name is written into reports (JUnit XML cannot hold most control
        // characters) and terminals: docs/harness.md, Guarantees (issue 22).
        if self.name.chars().any(char::is_control) {
            return Err(HopperError::Invalid {
                field: "name".into(),
                message: "must not hold control characters (U+0000-U+001F, U+007F-U+009F)".into(),
            });
        }
        let floor = l_max + cfg.plant.d_hip;
        check_range("initial.y0", self.initial.y0, floor, 10.0)?;
        check_range("initial.xdot0", self.initial.xdot0, -5.0, 5.0)?;
        check_range("initial.y0_jitter", self.initial.y0_jitter, 0.0, 0.5)?;
        for (i, seg) in self.profile.iter().enumerate() {
            if seg.hops == 0 || seg.hops > 1_000_000 {
                return Err(HopperError::OutOfRange {
                    field: format!("profile[{i}].hops"),
                    value: seg.hops as f64,
                    lo: 1.0,
                    hi: 1e6,
                });
            }
            check_range(&format!("profile[{i}].y_d"), seg.y_d, floor, 5.0)?;
            check_range(&format!("profile[{i}].xdot_d"), seg.xdot_d, -5.0, 5.0)?;
            if let Some(v) = seg.y_d_end {
                check_range(&format!("profile[{i}].y_d_end"), v, floor, 5.0)?;
            }
            if let Some(v) = seg.xdot_d_end {
                check_range(&format!("profile[{i}].xdot_d_end"), v, -5.0, 5.0)?;
            }
        }
        self.validate_spatial()?;
        let total = self.total_hops();
        if total > u64::from(MAX_TOTAL_HOPS) {
            return Err(HopperError::TooManyHops {
                total,
                max: MAX_TOTAL_HOPS,
            });
        }
        if let Some(r) = &self.random_targets {
            check_range("random_targets.y_min", r.y_min, floor, 5.0)?;
            check_range("random_targets.y_max", r.y_max, r.y_min, 5.0)?;
            if r.hold_min == 0 || r.hold_max < r.hold_min {
                return Err(HopperError::Invalid {
                    field: "random_targets.hold_min".into(),
                    message: format!(
                        "need 1 <= hold_min <= hold_max, got {} and {}",
                        r.hold_min, r.hold_max
                    ),
                });
            }
        }
        let n = &self.noise;
        check_range("noise.height", n.height, 0.0, 1.0)?;
        check_range("noise.speed", n.speed, 0.0, 1.0)?;
        check_range("noise.angle", n.angle, 0.0, 1.0)?;
        check_range("noise.rate", n.rate, 0.0, 10.0)?;
        check_range("noise.length", n.length, 0.0, 0.1)?;
        check_range("noise.time", n.time, 0.0, 0.1)?;
        check_range("noise.action", n.action, 0.0, 0.1)?;
        check_range("fall_penalty", self.fall_penalty, 0.0, 1e6)?;
        check_range("action_low", self.action_low, cfg.plant.l_bottom, l_max)?;
        check_range("action_high", self.action_high, self.action_low, l_max)?;
        Ok(())
    }

    /// The 3-D fields: allowed only with `"model": "3d"`, each in its range, and the
    /// body's overrides valid (docs/environment3d.md, Scenarios).
    fn validate_spatial(&self) -> Result<(), HopperError> {
        for (i, seg) in self.profile.iter().enumerate() {
            for (key, v) in [
                ("heading_deg", seg.heading_deg),
                ("heading_deg_end", seg.heading_deg_end),
            ] {
                if let Some(v) = v {
                    check_range(&format!("profile[{i}].{key}"), v, -3600.0, 3600.0)?;
                }
            }
        }
        if self.model.is_planar() {
            if let Some(field) = self.spatial_field() {
                return Err(HopperError::Invalid {
                    field,
                    message: "a 3-D field: the scenario needs \"model\": \"3d\"".into(),
                });
            }
        } else {
            self.sim3d_config()?;
        }
        if let Some(p) = &self.pushes {
            check_range("pushes.probability", p.probability, 0.0, 1.0)?;
            check_range("pushes.speed_sd", p.speed_sd, 0.0, 2.0)?;
        }
        if let Some(r) = &self.random_targets {
            if let Some(v) = r.speed_max {
                check_range("random_targets.speed_max", v, 0.0, 5.0)?;
            }
            if let Some(v) = r.heading_deg_max {
                if r.speed_max.is_none() {
                    return Err(HopperError::Invalid {
                        field: "random_targets.heading_deg_max".into(),
                        message: "needs random_targets.speed_max".into(),
                    });
                }
                check_range("random_targets.heading_deg_max", v, 0.0, 180.0)?;
            }
        }
        Ok(())
    }

    /// FNV-1a hash of the canonical JSON, for result provenance.
    pub fn hash(&self) -> String {
        let text = serde_json::to_string(self).expect("scenario serialises");
        let mut h: u64 = 0xcbf29ce484222325;
        for b in text.bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
        format!("{h:016x}")
    }
}

#[cfg(test)]
mod plant_override_tests {
    use super::*;

    #[test]
    fn plant_overrides_apply_and_are_validated() {
        let over = |v: serde_json::Value| v.as_object().unwrap().clone();
        let p = plant_with_overrides(&over(serde_json::json!({"m_s": 9.2, "p_0": 5e5}))).unwrap();
        assert_eq!(
            (p.m_s, p.p_0, p.m_u),
            (9.2, 5e5, PlantParams::default().m_u)
        );
        let e = plant_with_overrides(&over(serde_json::json!({"mass": 1.0}))).unwrap_err();
        assert!(e.to_string().contains("overrides.plant.mass"), "{e}");
        let e = plant_with_overrides(&over(serde_json::json!({"m_s": -1.0}))).unwrap_err();
        assert!(e.to_string().contains("plant.m_s"), "{e}");
    }
}

#[cfg(test)]
mod name_tests {
    use super::*;

    #[test]
    fn a_name_with_a_control_character_is_refused() {
        let mut sc = Scenario::builtin("vertical_short").unwrap();
        sc.name = "bell\u{7}".into();
        let e = sc.validate().unwrap_err();
        assert!(e.to_string().contains("name"), "{e}");
        sc.name = "../odd name+plant.m_s=x1.2".into();
        sc.validate().unwrap();
    }
}
