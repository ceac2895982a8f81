//! Translation between the simulator's leg angle (docs/model.md, Bodies and geometry) and the paper's.
//!
//! # Simulator convention
//!
//! The leg unit vector from foot to hip is `u = (cos theta, sin theta)` with x forward:
//! theta is measured counter-clockwise from the ground *ahead* of the foot (+x axis),
//! `theta = pi/2` is vertical and `theta < pi/2` puts the foot behind the hip (the
//! lift-off posture of a hopper moving forward); `theta > pi/2` puts the foot ahead of
//! the hip (the touch-down posture).
//!
//! # Paper convention: `theta_paper = pi - theta_spec`
//!
//! The paper (Table II) only says "angle of leg measured from ground". Its equations fix
//! the side:
//!
//! * Eqs. 2, 3, `y_lo = (L_max + d_hip) sin theta_lo` and
//!   `y_td = (L_td + d_hip) sin theta_td` use `sin theta` only, which is the same for
//!   `theta` and `pi - theta`: they cannot tell the conventions apart.
//! * The lift-off angular rate is written
//!   `thetadot_lo = (xdot sin(pi - theta_lo) + ydot cos(pi - theta_lo)) / L_max`.
//!   Writing `pi - theta` only makes sense if `pi - theta` is the angle of the leg in
//!   the usual forward-x frame, i.e. if the paper's theta is measured from the ground
//!   *behind* the foot (the -x axis, clockwise): `theta_paper = pi - theta_spec`, so the
//!   hip sits at `L (-cos theta_paper, sin theta_paper)` from the foot.
//! * The sign settles it. A hopper moving forward sweeps its leg during stance from
//!   foot-ahead to foot-behind, so `theta_spec` decreases and `theta_paper` increases.
//!   At a forward lift-off (foot behind, `theta_spec < pi/2`, `xdot > 0`, `ydot > 0`) the
//!   paper's formula, evaluated with `theta_paper = pi - theta_spec`, is
//!   `(xdot sin theta_spec + ydot cos theta_spec) / L_max > 0`: the right sign for the
//!   rate of `theta_paper`, and Eq. 3 integrated backwards then moves the leg back
//!   through vertical to a foot-ahead touch-down, as it should. Read with
//!   `theta_paper = theta_spec` instead, the same formula equals exactly
//!   `-dtheta_spec/dt` (the exact rate is `(-xdot sin theta + ydot cos theta) / L`), so
//!   Eq. 3 would rotate the leg the wrong way, away from vertical, going back in time.
//!
//! The velocity components are the same in both: x forward, y up (`xdot > 0` moving
//! forward).
//!
//! # Two literal readings (issue 23; docs/baselines.md, Angle convention)
//!
//! With `theta_paper = pi - theta_spec` (theta from the ground *behind* the foot,
//! `paper_2d_theta_behind`, [`crate::model::ThetadotRule::Paper`]) the exact rate of the
//! paper's angle is `(xdot sin theta_paper + ydot cos theta_paper) / L = (xdot sin
//! theta_spec - ydot cos theta_spec) / L`: the printed `ydot` term has the opposite sign,
//! so it overstates the lift-off angular rate whenever the leg is not vertical (for
//! `theta_spec = 75 deg`, `xdot = 1 m/s`, `ydot = 1.9 m/s` it gives 5.115 rad/s against
//! the exact 1.664 rad/s).
//!
//! With theta from the ground *ahead* of the foot (the simulator's), the printed formula
//! is exactly `d(pi - theta)/dt`, 1.664 rad/s in the same example: the exact rate of the
//! angle from the ground behind, the angle the model integrates. That reading is
//! `paper_2d_theta_ahead` ([`crate::model::ThetadotRule::Kinematic`]). Both take the
//! printed text literally; neither is the faithful one. [`crate::model::paper_thetadot_lo`]
//! is the formula as printed, [`crate::model::exact_thetadot`] the exact rate.

use std::f64::consts::PI;

/// The paper's leg angle from the simulator's: `theta_paper = pi - theta_spec` (measured
/// from the ground behind the foot instead of ahead of it). Vertical maps to vertical
/// exactly (`pi - pi/2 == pi/2` in floating point).
#[inline]
pub fn paper_angle_from_spec(theta_spec: f64) -> f64 {
    PI - theta_spec
}

/// Inverse of [`paper_angle_from_spec`] (the map is its own inverse).
#[inline]
pub fn spec_angle_from_paper(theta_paper: f64) -> f64 {
    PI - theta_paper
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn vertical_is_fixed_exactly_and_the_map_is_an_involution() {
        assert_eq!(paper_angle_from_spec(FRAC_PI_2), FRAC_PI_2);
        assert_eq!(FRAC_PI_2.sin(), 1.0);
        for &t in &[0.3, 1.2, FRAC_PI_2, 1.9, 2.8] {
            assert!((spec_angle_from_paper(paper_angle_from_spec(t)) - t).abs() < 1e-15);
            assert!((paper_angle_from_spec(spec_angle_from_paper(t)) - t).abs() < 1e-15);
        }
    }

    #[test]
    fn foot_ahead_of_hip_is_an_acute_paper_angle() {
        // Simulator: theta_spec > pi/2 puts the foot ahead of the hip (hip behind the foot).
        let theta_spec = FRAC_PI_2 + 0.25;
        let (hx, hy) = (theta_spec.cos(), theta_spec.sin()); // hip relative to foot
        assert!(hx < 0.0 && hy > 0.0, "foot ahead of the hip");
        let theta_paper = paper_angle_from_spec(theta_spec);
        // The paper's angle is measured from the ground behind the foot (-x).
        let from_behind = hy.atan2(-hx);
        assert!((theta_paper - from_behind).abs() < 1e-14);
        assert!(theta_paper < FRAC_PI_2);
        assert!((theta_paper - (FRAC_PI_2 - 0.25)).abs() < 1e-15);
    }
}
