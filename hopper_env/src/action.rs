//! How an action becomes the leg setting L_set: the action modes, the environment
//! versions' normalized mappings, and the base policy of the residual mode (see
//! docs/environment.md, Action).

use serde::{Deserialize, Serialize};

use crate::error::HopperError;
use crate::observation::Observation;

/// How the action is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// The leg setting in metres, within [action_low, action_high].
    Metres,
    /// [-1, 1] mapped onto the settings (v0: linearly onto [action_low, action_high];
    /// v1: 0 at [`NORMALIZED_CENTRE_V1`]).
    Normalized,
    /// [-1, 1], a correction of `residual_scale` metres per unit added to a base
    /// policy's setting.
    Residual,
}

/// The environment's version (`hopper_env/PneumaticHopper-v0`, `-v1`): what the
/// normalized action means and the default reward.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnvVersion {
    /// The first version: normalized actions span the action box, flat fall penalty.
    V0,
    /// Normalized actions centred on a setting that survives, failures charged the
    /// hops lost.
    V1,
}

/// v1 normalized action 0, m: the middle of [0.281, 0.2835] m, the constant settings
/// that survive every shipped scenario, inside the range exact_td_1d uses there,
/// [0.198, 0.285] m (docs/environment.md, Action, where both are measured).
pub const NORMALIZED_CENTRE_V1: f64 = 0.282;
/// v1 normalized metres per unit action below 0: a = -1 is 0.192 m, 6 mm under the
/// lowest setting exact_td_1d uses.
pub const NORMALIZED_SCALE_BELOW_V1: f64 = 0.09;
/// v1 normalized metres per unit action above 0: a = +1 is 0.285 m = L_max, the
/// highest setting there is. One scale for both sides would leave most of [0, 1] at
/// the bound, where the lateral scenarios fall.
pub const NORMALIZED_SCALE_ABOVE_V1: f64 = 0.003;
/// Default metres per unit of a residual action.
pub const DEFAULT_RESIDUAL_SCALE: f64 = 0.01;
/// Largest residual scale, m: the whole default action box is 0.135 m wide.
pub const MAX_RESIDUAL_SCALE: f64 = 1.0;

/// The controller a residual action corrects. It is called at every apex where the
/// episode runs, on the observation as the agent receives it
/// ([`Observation::as_agent_sees`]), and must be a pure function of that observation:
/// snapshots and copies rebuild it by name instead of saving its state.
pub trait BasePolicy: Send + Sync {
    /// Its name (a baseline's, e.g. `exact_td_1d`).
    fn name(&self) -> &str;
    /// The leg setting, m, never NaN.
    fn setting(&mut self, obs: &Observation) -> f64;
    /// An equal policy.
    fn clone_box(&self) -> Box<dyn BasePolicy>;
}

impl Clone for Box<dyn BasePolicy> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Builds a base policy from its name (snapshots hold the name only).
pub type BaseFactory<'a> = &'a dyn Fn(&str) -> Result<Box<dyn BasePolicy>, HopperError>;

/// The factory of the core alone, which knows no base policy: the residual mode's bases
/// live in the baselines crate, which depends on this one.
pub fn no_base(name: &str) -> Result<Box<dyn BasePolicy>, HopperError> {
    Err(HopperError::Invalid {
        field: "residual_base".into(),
        message: format!("cannot build base policy '{name}' here"),
    })
}

/// `residual_scale` finite in (0, [`MAX_RESIDUAL_SCALE`]] m.
pub fn check_residual_scale(value: f64) -> Result<(), HopperError> {
    if value > 0.0 && value <= MAX_RESIDUAL_SCALE {
        Ok(())
    } else {
        Err(HopperError::Invalid {
            field: "residual_scale".into(),
            message: format!(
                "{value} is out of range; allowed (0, {MAX_RESIDUAL_SCALE}] metres per unit action"
            ),
        })
    }
}

/// The setting (m, clipped to [`lo`, `hi`]) an action maps to, and whether anything was
/// clipped (the action outside its box, or the setting outside [lo, hi]). `base` is
/// the base policy's setting in residual mode (ignored otherwise).
pub fn map_action(
    mode: ActionMode,
    version: EnvVersion,
    action: f64,
    (lo, hi): (f64, f64),
    base: f64,
    residual_scale: f64,
) -> Result<(f64, bool), HopperError> {
    if !action.is_finite() {
        return Err(HopperError::NonFinite {
            field: "action".into(),
            value: action,
        });
    }
    let unit = action.clamp(-1.0, 1.0);
    let raw = match (mode, version) {
        (ActionMode::Metres, _) => return Ok((action.clamp(lo, hi), !(lo..=hi).contains(&action))),
        // v0 kept exactly: the affine map lands in [lo, hi] by construction.
        (ActionMode::Normalized, EnvVersion::V0) => {
            return Ok((lo + (unit + 1.0) * 0.5 * (hi - lo), unit != action))
        }
        (ActionMode::Normalized, EnvVersion::V1) => {
            let scale = if unit < 0.0 {
                NORMALIZED_SCALE_BELOW_V1
            } else {
                NORMALIZED_SCALE_ABOVE_V1
            };
            NORMALIZED_CENTRE_V1 + scale * unit
        }
        (ActionMode::Residual, _) => base + residual_scale * unit,
    };
    let setting = raw.clamp(lo, hi);
    Ok((setting, unit != action || setting != raw))
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOX: (f64, f64) = (0.15, 0.285);

    #[test]
    fn v0_normalized_spans_the_box_and_v1_is_centred() {
        let m = |v, a| map_action(ActionMode::Normalized, v, a, BOX, 0.0, 0.0).unwrap();
        assert_eq!(m(EnvVersion::V0, -1.0), (0.15, false));
        assert_eq!(m(EnvVersion::V0, 1.0), (0.285, false));
        assert!((m(EnvVersion::V0, 0.0).0 - 0.2175).abs() < 1e-15);
        assert_eq!(m(EnvVersion::V1, 0.0), (NORMALIZED_CENTRE_V1, false));
        assert!((m(EnvVersion::V1, -1.0).0 - 0.192).abs() < 1e-15);
        assert!((m(EnvVersion::V1, 1.0).0 - 0.285).abs() < 1e-15);
        assert!((m(EnvVersion::V1, -0.5).0 - 0.237).abs() < 1e-15);
        let (s, clipped) = m(EnvVersion::V1, 2.0);
        assert!(clipped && (s - 0.285).abs() < 1e-15);
        // A box narrower than the mapping clips the setting and says so.
        let (s, clipped) = map_action(
            ActionMode::Normalized,
            EnvVersion::V1,
            1.0,
            (0.2, 0.27),
            0.0,
            0.0,
        )
        .unwrap();
        assert!(clipped && s == 0.27);
    }

    #[test]
    fn residual_adds_a_bounded_correction_to_the_base() {
        let r = |a, base| map_action(ActionMode::Residual, EnvVersion::V1, a, BOX, base, 0.01);
        assert_eq!(r(0.0, 0.26).unwrap(), (0.26, false));
        assert_eq!(r(-5.0, 0.26).unwrap(), (0.26 - 0.01, true));
        assert_eq!(r(1.0, 0.284).unwrap(), (0.285, true));
        assert!(r(f64::NAN, 0.26).is_err());
        for bad in [0.0, -0.01, f64::NAN, 2.0] {
            let e = check_residual_scale(bad).unwrap_err().to_string();
            assert!(e.contains("residual_scale") && e.contains("(0, 1]"), "{e}");
        }
    }
}
