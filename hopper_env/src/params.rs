//! Plant parameters, low-level controller gains, and the configuration that holds them
//! with the integrator's options ([`crate::integrator::IntegratorOptions`]).
//!
//! Every struct deserialises with unknown keys rejected and missing keys taken from the
//! defaults (docs/model.md, Parameters: the paper's Table III), and has a `validate()` whose error
//! names the field and its allowed range.

use serde::{Deserialize, Serialize};

use crate::error::{check_range, HopperError};
use crate::integrator::IntegratorOptions;

/// Lower end of the leg setting's range, m: the default lower bound of the action box
/// and the baselines' lower clamp (see docs/environment.md, Action).
pub const L_SET_MIN: f64 = 0.15;

/// Default maximum leg length L_max (the leg stop), m: also the default upper bound of
/// the action box (see docs/model.md, Parameters).
pub const L_MAX_DEFAULT: f64 = 0.285;

/// Default integral gain of the foot placement k_i_xdot, s (see docs/model.md, Foot
/// placement, for the search that chose it).
pub const K_I_XDOT_DEFAULT: f64 = 0.0075;

/// Default stance-time slope of the neutral point's setting feedforward k_ts_l, s/m
/// (see docs/model.md, Foot placement, for the search that chose it).
pub const K_TS_L_DEFAULT: f64 = 0.45;

/// Default stance attitude damping k_v,att, N m s/rad (see docs/model.md, Foot placement,
/// for the search that chose it).
pub const K_V_ATT_DEFAULT: f64 = 40.0;

/// Physical parameters of the hopper (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantParams {
    /// Gravitational acceleration magnitude, m/s^2 (acts along -y).
    pub g: f64,
    /// Sprung (body) mass m_s, kg.
    pub m_s: f64,
    /// Unsprung (foot) mass m_u, kg.
    pub m_u: f64,
    /// Body moment of inertia about its c.m., kg m^2 (not in the paper; assumed).
    pub i_s: f64,
    /// Distance from the body c.m. down to the hip, m.
    pub d_hip: f64,
    /// Maximum leg length (the leg stop), m.
    pub l_max: f64,
    /// Leg length below which the leg bottoms out (a failure), m.
    pub l_bottom: f64,
    /// Piston area A_p, m^2.
    pub a_p: f64,
    /// Nominal chamber pressure P_0 at L = L_max, Pa (absolute).
    pub p_0: f64,
    /// Pressure behind the piston p_back, Pa (absolute); 0 is the paper's Eq. 1. It
    /// subtracts A_p p_back from the spring force (docs/model.md, Air spring).
    pub p_back: f64,
    /// Polytropic exponent of the air spring: 1 isothermal (Eq. 1), 1.4 adiabatic.
    pub n_poly: f64,
    /// Viscous leg friction mu_k, N/(m/s).
    pub mu_k: f64,
    /// Flight leg-length PD proportional gain K_P, N/m.
    pub k_p_len: f64,
    /// Flight leg-length PD derivative gain K_D, N/(m/s).
    pub k_d_len: f64,
    /// Ground friction coefficient; |R_x| > mu_ground R_y is a slip failure.
    pub mu_ground: f64,
    /// Hip height below which the hopper has fallen, m.
    pub fall_hip_height: f64,
    /// |pitch| above which the hopper has fallen, rad.
    pub fall_pitch: f64,
}

impl Default for PlantParams {
    fn default() -> Self {
        Self {
            g: 9.81,
            m_s: 8.375,
            m_u: 0.225,
            i_s: 0.40,
            d_hip: 0.05,
            l_max: L_MAX_DEFAULT,
            l_bottom: 0.08,
            a_p: 4.91e-4,
            p_0: 4.0e5,
            p_back: 0.0,
            n_poly: 1.0,
            mu_k: 5.0,
            k_p_len: 1300.0,
            k_d_len: 50.0,
            mu_ground: 1.0,
            fall_hip_height: 0.02,
            fall_pitch: 0.8,
        }
    }
}

impl PlantParams {
    /// K_s = A_p P_0 L_max, N m (Eq. 1): F_air = K_s / L when n_poly = 1.
    pub fn k_s(&self) -> f64 {
        self.a_p * self.p_0 * self.l_max
    }

    /// Air-spring force F_air(L) = A_p (P_0 (L_max / L)^n_poly - p_back), N (extending).
    #[inline]
    pub fn air_force(&self, l: f64) -> f64 {
        let ratio = self.l_max / l;
        let base = self.a_p * self.p_0;
        let chamber = if self.n_poly == 1.0 {
            base * ratio
        } else {
            base * ratio.powf(self.n_poly)
        };
        // With p_back = 0 this subtracts a zero, which IEEE 754 leaves exact for every
        // chamber value but -0.0 (never reached: the chamber term is positive), so the
        // default force is the paper's Eq. 1 bit for bit (docs/model.md, Air spring).
        chamber - self.a_p * self.p_back
    }

    /// Potential energy of the air spring relative to L = L_max, J (minus the integral
    /// of F_air from L_max to L).
    pub fn air_potential(&self, l: f64) -> f64 {
        let base = self.a_p * self.p_0;
        let chamber = if self.n_poly == 1.0 {
            -base * self.l_max * (l / self.l_max).ln()
        } else {
            let n = self.n_poly;
            -base * self.l_max / (1.0 - n) * ((l / self.l_max).powf(1.0 - n) - 1.0)
        };
        // The back pressure's constant force -A_p p_back has potential A_p p_back (L - L_max).
        chamber + self.a_p * self.p_back * (l - self.l_max)
    }

    /// Total mass m_s + m_u, kg.
    pub fn total_mass(&self) -> f64 {
        self.m_s + self.m_u
    }

    /// Checks every field against its allowed range (the error names it).
    pub fn validate(&self) -> Result<(), HopperError> {
        check_range("plant.g", self.g, 0.1, 100.0)?;
        check_range("plant.m_s", self.m_s, 1e-3, 1e4)?;
        check_range("plant.m_u", self.m_u, 1e-4, 1e3)?;
        check_range("plant.i_s", self.i_s, 1e-5, 1e3)?;
        check_range("plant.d_hip", self.d_hip, 0.0, 1.0)?;
        check_range("plant.l_max", self.l_max, 0.01, 5.0)?;
        check_range("plant.l_bottom", self.l_bottom, 1e-4, self.l_max * 0.99)?;
        check_range("plant.a_p", self.a_p, 1e-7, 1.0)?;
        check_range("plant.p_0", self.p_0, 1.0, 1e8)?;
        // p_back above P_0 would pull the leg in at L_max.
        check_range("plant.p_back", self.p_back, 0.0, self.p_0)?;
        check_range("plant.n_poly", self.n_poly, 1.0, 2.0)?;
        check_range("plant.mu_k", self.mu_k, 0.0, 1e4)?;
        check_range("plant.k_p_len", self.k_p_len, 1.0, 1e6)?;
        check_range("plant.k_d_len", self.k_d_len, 0.0, 1e5)?;
        check_range("plant.mu_ground", self.mu_ground, 0.0, 100.0)?;
        check_range(
            "plant.fall_hip_height",
            self.fall_hip_height,
            0.0,
            self.l_max,
        )?;
        check_range("plant.fall_pitch", self.fall_pitch, 0.01, 3.0)?;
        Ok(())
    }
}

/// Which foot-placement rule the flight leg-angle servo follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FootPlacement {
    /// x_f = c_N xdot T_s / 2 + k_xdot (xdot - xdot_d) + k_phi phi + k_phidot phidot
    /// + k_i_xdot sum_j (xdot_apex,j - xdot_d,j), the sum over the hops so far.
    Tuned,
    /// Raibert's plain rule: x_f = xdot T_s / 2 + k_xdot (xdot - xdot_d).
    Raibert,
}

/// Gains of Raibert's forward-speed (flight) and attitude (stance) loops.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlGains {
    /// Leg-angle servo stiffness k_p,leg, N m/rad.
    pub k_p_leg: f64,
    /// Leg-angle servo damping k_v,leg, N m s/rad.
    pub k_v_leg: f64,
    /// Foot-placement rule.
    pub placement: FootPlacement,
    /// Neutral-point factor c_N (used by `tuned`; `raibert` uses 1).
    pub c_n: f64,
    /// Speed-error gain k_xdot, s.
    pub k_xdot: f64,
    /// Pitch gain k_phi, m/rad (used by `tuned`).
    pub k_phi: f64,
    /// Pitch-rate gain k_phidot, m s/rad (used by `tuned`).
    pub k_phidot: f64,
    /// Integral gain k_i_xdot on the sum of the per-hop apex speed errors, s (used by
    /// `tuned`; 0 gives plant version 1's rule).
    pub k_i_xdot: f64,
    /// Bound on the integral term's foot offset |k_i_xdot * sum|, m (anti-windup).
    pub x_f_i_clip: f64,
    /// Stance-time slope of the setting feedforward k_ts_l, s/m (used by `tuned`): while
    /// descending, the neutral point plans with T_s + k_ts_l (l_set - l_set of the previous
    /// hop); 0 gives plant version 2's rule.
    pub k_ts_l: f64,
    /// Foot offset clip: |x_f| <= x_f_clip * L.
    pub x_f_clip: f64,
    /// Stance attitude servo stiffness k_p,att, N m/rad.
    pub k_p_att: f64,
    /// Stance attitude servo damping k_v,att, N m s/rad.
    pub k_v_att: f64,
    /// Switches the hip torque off in both phases (for energy checks).
    pub hip_torque_enabled: bool,
}

impl Default for ControlGains {
    fn default() -> Self {
        Self {
            k_p_leg: 60.0,
            k_v_leg: 4.0,
            placement: FootPlacement::Tuned,
            c_n: 0.80,
            k_xdot: 0.024,
            k_phi: -0.27,
            k_phidot: -0.14,
            k_i_xdot: K_I_XDOT_DEFAULT,
            x_f_i_clip: 0.05,
            k_ts_l: K_TS_L_DEFAULT,
            x_f_clip: 0.8,
            k_p_att: 100.0,
            k_v_att: K_V_ATT_DEFAULT,
            hip_torque_enabled: true,
        }
    }
}

impl ControlGains {
    /// Checks every field against its allowed range (the error names it).
    pub fn validate(&self) -> Result<(), HopperError> {
        check_range("control.k_p_leg", self.k_p_leg, 0.0, 1e5)?;
        check_range("control.k_v_leg", self.k_v_leg, 0.0, 1e4)?;
        check_range("control.c_n", self.c_n, 0.0, 2.0)?;
        check_range("control.k_xdot", self.k_xdot, -1.0, 1.0)?;
        check_range("control.k_phi", self.k_phi, -10.0, 10.0)?;
        check_range("control.k_phidot", self.k_phidot, -10.0, 10.0)?;
        check_range("control.k_i_xdot", self.k_i_xdot, 0.0, 0.5)?;
        check_range("control.x_f_i_clip", self.x_f_i_clip, 0.0, 0.5)?;
        check_range("control.k_ts_l", self.k_ts_l, -10.0, 10.0)?;
        check_range("control.x_f_clip", self.x_f_clip, 0.0, 0.99)?;
        check_range("control.k_p_att", self.k_p_att, 0.0, 1e5)?;
        check_range("control.k_v_att", self.k_v_att, 0.0, 1e4)?;
        Ok(())
    }
}

/// Everything the hybrid simulator needs besides the state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Physical parameters.
    pub plant: PlantParams,
    /// Low-level controller gains.
    pub control: ControlGains,
    /// Integrator options and hang guards.
    pub integrator: IntegratorOptions,
}

impl SimConfig {
    /// Validates the three parts.
    pub fn validate(&self) -> Result<(), HopperError> {
        self.plant.validate()?;
        self.control.validate()?;
        self.integrator.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integral_gains_are_validated_with_their_ranges() {
        let mut g = ControlGains::default();
        assert!(g.validate().is_ok());
        g.k_i_xdot = -0.01;
        let msg = g.validate().unwrap_err().to_string();
        assert!(
            msg.contains("control.k_i_xdot") && msg.contains("[0, 0.5]"),
            "{msg}"
        );
        g.k_i_xdot = 0.01;
        g.x_f_i_clip = f64::NAN;
        let msg = g.validate().unwrap_err().to_string();
        assert!(
            msg.contains("control.x_f_i_clip") && msg.contains("[0, 0.5]"),
            "{msg}"
        );
    }
}
