//! The square arena centred on the origin, and the geofence that keeps a robot inside it.

use serde::{Deserialize, Serialize};

/// A square arena of side `size` metres centred on the origin (the paper: 3.8 m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arena {
    /// Side length in metres.
    pub size: f64,
}

impl Default for Arena {
    fn default() -> Self {
        Self { size: 3.8 }
    }
}

impl Arena {
    /// Half the side length: the largest |north| or |east| inside the arena.
    pub fn half(&self) -> f64 {
        self.size / 2.0
    }

    /// True when the point lies inside the arena (boundary included).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        p.iter().all(|c| c.abs() <= self.half())
    }

    /// Clamp a point so that a robot of `radius` centred there stays inside the arena.
    pub fn clamp(&self, p: [f64; 2], radius: f64) -> [f64; 2] {
        let lim = (self.half() - radius).max(0.0);
        [p[0].clamp(-lim, lim), p[1].clamp(-lim, lim)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamp_keeps_the_body_inside() {
        let a = Arena::default();
        assert_eq!(a.clamp([5.0, -5.0], 0.25), [1.65, -1.65]);
        assert_eq!(a.clamp([0.3, 0.2], 0.25), [0.3, 0.2]);
        assert!(a.contains([1.9, -1.9]));
        assert!(!a.contains([1.91, 0.0]));
    }
}
