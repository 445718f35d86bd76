//! Moving obstacles: discs that follow a closed polyline of waypoints at constant speed.

use crate::geometry::{Disc, Vec2};

/// A disc moving along waypoints `w0 → w1 → … → w_last → w0 …` at `speed`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mover {
    /// Disc radius (m).
    pub radius: f64,
    /// Waypoints (m).
    pub waypoints: Vec<Vec2>,
    /// Speed along the path (m/s).
    pub speed: f64,
    /// Path length of the whole loop (m).
    perimeter: f64,
}

impl Mover {
    /// A mover starting at the first waypoint at time 0.
    pub fn new(radius: f64, waypoints: Vec<Vec2>, speed: f64) -> Self {
        let n = waypoints.len();
        let perimeter = (0..n)
            .map(|i| (waypoints[(i + 1) % n] - waypoints[i]).norm())
            .sum();
        Self {
            radius,
            waypoints,
            speed,
            perimeter,
        }
    }

    /// Length of one loop (m).
    pub fn perimeter(&self) -> f64 {
        self.perimeter
    }

    /// Centre at time `t` seconds after the episode start.
    pub fn position(&self, t: f64) -> Vec2 {
        let n = self.waypoints.len();
        if n == 1 || self.perimeter == 0.0 || self.speed == 0.0 {
            return self.waypoints[0];
        }
        let mut s = (self.speed * t).rem_euclid(self.perimeter);
        for i in 0..n {
            let (a, b) = (self.waypoints[i], self.waypoints[(i + 1) % n]);
            let len = (b - a).norm();
            if s <= len && len > 0.0 {
                return a + (b - a) * (s / len);
            }
            s -= len;
        }
        self.waypoints[0]
    }

    /// The disc at time `t`.
    pub fn disc(&self, t: f64) -> Disc {
        Disc {
            center: self.position(t),
            radius: self.radius,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_along_loop_at_speed() {
        // Square of side 2: perimeter 8; at 0.5 m/s a loop takes 16 s.
        let m = Mover::new(
            0.25,
            vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(2.0, 0.0),
                Vec2::new(2.0, 2.0),
                Vec2::new(0.0, 2.0),
            ],
            0.5,
        );
        assert_eq!(m.perimeter(), 8.0);
        let close = |a: Vec2, b: Vec2| (a - b).norm() < 1e-12;
        assert!(close(m.position(0.0), Vec2::new(0.0, 0.0)));
        assert!(close(m.position(2.0), Vec2::new(1.0, 0.0)));
        assert!(close(m.position(5.0), Vec2::new(2.0, 0.5)));
        assert!(close(m.position(14.0), Vec2::new(0.0, 1.0)));
        assert!(close(m.position(16.0 + 2.0), Vec2::new(1.0, 0.0)));
        // Two waypoints: out and back.
        let m = Mover::new(0.2, vec![Vec2::new(-3.0, 3.0), Vec2::new(3.0, 3.0)], 0.3);
        assert!(close(m.position(20.0), Vec2::new(3.0, 3.0)));
        assert!(close(m.position(30.0), Vec2::new(0.0, 3.0)));
    }
}
