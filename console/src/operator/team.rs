//! Team orders as spots: several robots told one place get distinct spots around it, a team
//! told to spread out gets distinct places, a line up gets evenly spaced spots on an edge;
//! robots are matched to spots with the least total distance driven (Kuhn-Munkres).

use pathfinding::prelude::{kuhn_munkres_min, Matrix};

/// Robots sharing a place stand this far apart at least, metres: the collision radius
/// (0.4 m) and the safety layer's margin.
pub const SPACING: f64 = 0.5;

/// Distances are matched in micrometres (the matching takes integers).
const SCALE: f64 = 1e6;

/// `n` spots around `place`, at least [`SPACING`] apart: the place itself, then rings of
/// radius `SPACING`, `2 SPACING`, ... (6 k spots on ring k), keeping only spots with
/// |north|, |east| <= `limit`. Nearest to the place first.
pub fn around(place: [f64; 2], n: usize, limit: f64) -> Result<Vec<[f64; 2]>, String> {
    let inside = |p: &[f64; 2]| p.iter().all(|x| x.abs() <= limit + 1e-9);
    let mut spots: Vec<[f64; 2]> = [place].into_iter().filter(inside).collect();
    let mut ring = 1;
    while spots.len() < n {
        let r = ring as f64 * SPACING;
        if r > 4.0 * limit + SPACING {
            return Err(format!(
                "{n} robots do not fit around ({:+.2} N, {:+.2} E) {SPACING} m apart inside the arena",
                place[0], place[1]
            ));
        }
        let count = 6 * ring;
        for k in 0..count {
            let a = k as f64 * std::f64::consts::TAU / count as f64;
            let p = [place[0] + r * a.cos(), place[1] + r * a.sin()];
            if inside(&p) && spots.iter().all(|q| dist(p, *q) >= SPACING - 1e-9) {
                spots.push(p);
            }
        }
        ring += 1;
    }
    spots.truncate(n);
    Ok(spots)
}

/// The spot nearest `place` (it first, then its rings) at least [`SPACING`] from every spot
/// in `held`; `None` when none fits inside the arena.
pub fn free_spot(place: [f64; 2], held: &[[f64; 2]], limit: f64) -> Option<[f64; 2]> {
    let free = |s: &[f64; 2]| held.iter().all(|h| dist(*h, *s) >= SPACING - 1e-9);
    // Each held spot blocks at most a few of a ring's spots: seven per held one is plenty.
    let tries = [7 * (held.len() + 1), held.len() + 1];
    tries.iter().find_map(|&n| around(place, n, limit).ok()?.into_iter().find(free))
}

/// `n` spots evenly spaced along the edge through `at` (north edge when `at` is off-centre
/// north, and so on), centred, [`SPACING`] apart at least and spread over the edge's length.
pub fn along_edge(at: [f64; 2], n: usize, limit: f64) -> Result<Vec<[f64; 2]>, String> {
    let (axis, other) = match (at[0].abs() > 0.5, at[1].abs() > 0.5) {
        (true, false) => (0, 1),
        (false, true) => (1, 0),
        _ => {
            return Err(format!(
                "({:+.2} N, {:+.2} E) is not on an edge: line up along the north, south, east or west edge",
                at[0], at[1]
            ))
        }
    };
    let length = 2.0 * limit;
    if n > 1 && length / (n - 1) as f64 + 1e-9 < SPACING {
        let most = (length / SPACING).floor() as usize + 1;
        return Err(format!(
            "{n} robots do not fit on one edge {SPACING} m apart (at most {most})"
        ));
    }
    // Evenly spread: n spots cut the edge into n equal parts, each spot in the middle of one.
    let gap = length / n as f64;
    Ok((0..n)
        .map(|i| {
            let mut p = [0.0; 2];
            p[axis] = at[axis].clamp(-limit, limit);
            p[other] = -limit + gap * (i as f64 + 0.5);
            p
        })
        .collect())
}

/// For each robot (its position), the index of its spot, so that the total distance driven
/// is least; every robot gets a distinct spot (needs at least as many spots as robots).
pub fn assign(robots: &[[f64; 2]], spots: &[[f64; 2]]) -> Result<Vec<usize>, String> {
    if robots.len() > spots.len() {
        return Err(format!("{} robots and only {} spots", robots.len(), spots.len()));
    }
    if robots.is_empty() {
        return Ok(Vec::new());
    }
    let weights: Vec<i64> = robots
        .iter()
        .flat_map(|r| spots.iter().map(move |s| (dist(*r, *s) * SCALE).round() as i64))
        .collect();
    let m = Matrix::from_vec(robots.len(), spots.len(), weights).map_err(|e| e.to_string())?;
    Ok(kuhn_munkres_min(&m).1)
}

/// Total distance from each robot to its assigned spot.
pub fn total(robots: &[[f64; 2]], spots: &[[f64; 2]], of: &[usize]) -> f64 {
    robots.iter().zip(of).map(|(r, s)| dist(*r, spots[*s])).sum()
}

/// Distance between two points, metres.
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spots_around_a_place_are_apart_inside_and_nearest_first() {
        let s = around([0.0, 0.0], 7, 1.7).unwrap();
        assert_eq!(s.len(), 7);
        assert_eq!(s[0], [0.0, 0.0]);
        for (i, a) in s.iter().enumerate() {
            for b in &s[i + 1..] {
                assert!(dist(*a, *b) >= SPACING - 1e-9, "{a:?} {b:?}");
            }
        }
        // By a wall: spots past it are left out, the rest still apart.
        let s = around([-1.1, 0.0], 5, 1.7).unwrap();
        assert!(s.iter().all(|p| p[0] >= -1.7 - 1e-9), "{s:?}");
        assert!(around([0.0, 0.0], 500, 1.7).is_err());
    }

    #[test]
    fn a_line_on_an_edge_is_evenly_spaced() {
        let s = along_edge([1.1, 0.05], 4, 1.6).unwrap();
        assert!(s.iter().all(|p| (p[0] - 1.1).abs() < 1e-12));
        let gaps: Vec<f64> = s.windows(2).map(|w| w[1][1] - w[0][1]).collect();
        assert!(gaps.iter().all(|g| (g - 0.8).abs() < 1e-12), "{gaps:?}");
        assert!((s[0][1] + s[3][1]).abs() < 1e-12, "centred");
        assert!(along_edge([1.1, 1.1], 3, 1.6).unwrap_err().contains("not on an edge"));
        assert!(along_edge([0.0, -1.1], 9, 1.6).unwrap_err().contains("at most 7"));
    }

    #[test]
    fn the_matching_drives_the_least_total_distance() {
        let robots = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let spots = [[0.0, 1.2], [1.2, 0.0], [-0.2, 0.0], [5.0, 5.0]];
        let of = assign(&robots, &spots).unwrap();
        assert_eq!(of, vec![2, 1, 0]);
        // No other distinct choice is shorter.
        let best = total(&robots, &spots, &of);
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    if a != b && b != c && a != c {
                        assert!(total(&robots, &spots, &[a, b, c]) >= best - 1e-9);
                    }
                }
            }
        }
        assert!(assign(&robots, &spots[..2]).is_err());
    }
}
