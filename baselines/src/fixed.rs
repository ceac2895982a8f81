//! A constant leg setting (the analogue of Raibert's fixed thrust).

use hopper_env::Observation;

use crate::policy::Policy;

/// Always returns the same setting, name `"fixed"`. The default is 0.27 m, the setting
/// with which a lateral check held its speed ramp (docs/baselines.md, fixed).
#[derive(Clone, Debug, PartialEq)]
pub struct Fixed {
    setting: f64,
}

impl Fixed {
    pub const NAME: &'static str = "fixed";
    pub const DEFAULT_SETTING: f64 = 0.27;

    /// A non-finite `setting` is replaced by [`Fixed::DEFAULT_SETTING`]; other values are
    /// returned as given (the environment clips them to its action box).
    pub fn new(setting: f64) -> Self {
        let setting = if setting.is_finite() {
            setting
        } else {
            Self::DEFAULT_SETTING
        };
        Self { setting }
    }

    /// A setting checked to be finite and within `[lo, hi]` metres.
    pub fn checked(setting: f64, lo: f64, hi: f64) -> Result<Self, crate::policy::BaselineError> {
        if setting.is_finite() && (lo..=hi).contains(&setting) {
            Ok(Self { setting })
        } else {
            Err(crate::policy::BaselineError::BadSetting { setting, lo, hi })
        }
    }

    pub fn setting(&self) -> f64 {
        self.setting
    }
}

impl Default for Fixed {
    fn default() -> Self {
        Self::new(Self::DEFAULT_SETTING)
    }
}

impl Policy for Fixed {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn act(&mut self, _obs: &Observation) -> f64 {
        self.setting
    }
}
