//! The discrete action set shared by collection, training and control: 0 = stop, 1..=8 = the
//! compass directions N, NE, E, SE, S, SW, W, NW, each at [`SPEED`] (NED, `[north, east]`).

/// Number of actions.
pub const COUNT: usize = 9;
/// Speed of every moving action, m/s (the paper: 0.3).
pub const SPEED: f64 = 0.3;
/// Short names, in index order (written into dataset headers so files describe themselves).
pub const NAMES: [&str; COUNT] = ["stop", "N", "NE", "E", "SE", "S", "SW", "W", "NW"];

/// The velocity `[v_north, v_east]` of action `a`; `None` for an index outside the set.
pub fn velocity(a: usize) -> Option<[f64; 2]> {
    if a == 0 {
        return Some([0.0, 0.0]);
    }
    if a >= COUNT {
        return None;
    }
    // Compass bearing, clockwise from north: N = 0, NE = 45 degrees, ...
    let bearing = (a - 1) as f64 * std::f64::consts::FRAC_PI_4;
    Some([SPEED * bearing.cos(), SPEED * bearing.sin()])
}

/// The action whose velocity is closest to `v` (used to record what a robot really executed
/// when its link altered the command, e.g. a safety stop).
pub fn nearest(v: [f64; 2]) -> usize {
    let mut best = (0, f64::INFINITY);
    for a in 0..COUNT {
        let Some(u) = velocity(a) else { continue };
        let d = (u[0] - v[0]).hypot(u[1] - v[1]);
        if d < best.1 {
            best = (a, d);
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_speeds_and_nearest() {
        let n = velocity(1).unwrap();
        assert!((n[0] - 0.3).abs() < 1e-12 && n[1].abs() < 1e-12);
        let e = velocity(3).unwrap();
        assert!(e[0].abs() < 1e-12 && (e[1] - 0.3).abs() < 1e-12);
        let sw = velocity(6).unwrap();
        assert!(
            (sw[0] + 0.3 / 2f64.sqrt()).abs() < 1e-12 && (sw[1] + 0.3 / 2f64.sqrt()).abs() < 1e-12
        );
        for a in 1..COUNT {
            let v = velocity(a).unwrap();
            assert!((v[0].hypot(v[1]) - SPEED).abs() < 1e-12);
            assert_eq!(nearest(v), a);
        }
        assert_eq!(nearest([0.01, 0.0]), 0);
        assert!(velocity(COUNT).is_none());
    }
}
