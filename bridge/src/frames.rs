//! The one ENU <-> NED conversion (REP-103 ENU, Freyja NED), as Freyja's state_manager maps
//! motion capture: pn = y, pe = x, pd = -z, yaw_ned = pi/2 - yaw_enu.

use std::f64::consts::{FRAC_PI_2, PI};

/// A 3-D vector in ENU: `[east, north, up]`.
pub type Enu = [f64; 3];
/// A 3-D vector in NED: `[north, east, down]`.
pub type Ned = [f64; 3];

/// ENU position or velocity to NED.
pub fn enu_to_ned(v: Enu) -> Ned {
    [v[1], v[0], -v[2]]
}

/// NED position or velocity to ENU (the same swap, it is its own inverse).
pub fn ned_to_enu(v: Ned) -> Enu {
    [v[1], v[0], -v[2]]
}

/// ENU yaw (0 = east, counter-clockwise) to NED heading (0 = north, clockwise), in (-pi, pi].
pub fn yaw_enu_to_ned(yaw_enu: f64) -> f64 {
    wrap_pi(FRAC_PI_2 - yaw_enu)
}

/// NED heading to ENU yaw, in (-pi, pi].
pub fn yaw_ned_to_enu(yaw_ned: f64) -> f64 {
    wrap_pi(FRAC_PI_2 - yaw_ned)
}

/// Wrap an angle into (-pi, pi].
pub fn wrap_pi(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI {
        w + 2.0 * PI
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn axes_map_as_freyja_does() {
        // 1 m east, 2 m north, 3 m up in ENU is 2 m north, 1 m east, 3 m up (-3 down) in NED.
        assert_eq!(enu_to_ned([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0]);
        assert_eq!(ned_to_enu([2.0, 1.0, -3.0]), [1.0, 2.0, 3.0]);
    }

    #[test]
    fn headings_map_as_freyja_does() {
        // Facing east: ENU yaw 0, NED heading +pi/2. Facing north: ENU pi/2, NED 0.
        assert!(close(yaw_enu_to_ned(0.0), FRAC_PI_2));
        assert!(close(yaw_enu_to_ned(FRAC_PI_2), 0.0));
        // Facing west: ENU pi, NED -pi/2. Facing south: ENU -pi/2, NED pi.
        assert!(close(yaw_enu_to_ned(PI), -FRAC_PI_2));
        assert!(close(yaw_enu_to_ned(-FRAC_PI_2), PI));
    }

    #[test]
    fn conversions_are_inverse() {
        for i in -20..=20 {
            let a = f64::from(i) * 0.37;
            let back = yaw_ned_to_enu(yaw_enu_to_ned(a));
            assert!(close(wrap_pi(back - a), 0.0), "{a} -> {back}");
            let v = [a, -2.0 * a, 0.5 * a];
            assert_eq!(ned_to_enu(enu_to_ned(v)), v);
        }
        assert!(close(wrap_pi(3.0 * PI), PI));
        assert!(close(wrap_pi(-PI), PI));
    }
}
