//! The differential-drive robot: action mapping and exact unicycle integration.

use crate::geometry::{Vec2, wrap_angle};

/// A planar pose: position (m) and yaw (rad, counter-clockwise from +x, in `[-π, π]`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad).
    pub yaw: f64,
}

impl Pose {
    /// Builds a pose; the yaw is wrapped to `[-π, π]`.
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self {
            x,
            y,
            yaw: wrap_angle(yaw),
        }
    }
    /// The position.
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
}

/// Maps an action `a ∈ [-1, 1]²` to `(v, ω)`: `v = (a0 + 1)/2` m/s, `ω = a1` rad/s.
/// Actions outside the box are clipped into it first.
pub fn action_to_velocity(a: [f64; 2]) -> (f64, f64) {
    let a0 = if a[0].is_nan() {
        -1.0
    } else {
        a[0].clamp(-1.0, 1.0)
    };
    let a1 = if a[1].is_nan() {
        0.0
    } else {
        a[1].clamp(-1.0, 1.0)
    };
    ((a0 + 1.0) / 2.0, a1)
}

/// Integrates the unicycle `ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω` exactly over `dt`
/// (a circular arc when ω ≠ 0, a straight line otherwise).
pub fn integrate(p: Pose, v: f64, w: f64, dt: f64) -> Pose {
    let th1 = p.yaw + w * dt;
    let (x, y) = if w.abs() > 1e-9 {
        let r = v / w;
        (
            p.x + r * (th1.sin() - p.yaw.sin()),
            p.y + r * (p.yaw.cos() - th1.cos()),
        )
    } else {
        // Second-order term keeps the tiny-ω limit continuous with the arc.
        let th_mid = p.yaw + 0.5 * w * dt;
        (p.x + v * dt * th_mid.cos(), p.y + v * dt * th_mid.sin())
    };
    Pose::new(x, y, th1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn straight_line() {
        let p = integrate(Pose::new(1.0, 2.0, FRAC_PI_2), 0.5, 0.0, 0.1);
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 2.05).abs() < 1e-12);
    }

    #[test]
    fn quarter_circle_closed_form() {
        // v = 1, ω = 1 over π/2 s from the origin heading +x: centre (0, 1), radius 1,
        // ends at (1, 1) heading +y.
        let p = integrate(Pose::new(0.0, 0.0, 0.0), 1.0, 1.0, FRAC_PI_2);
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
        assert!((p.yaw - FRAC_PI_2).abs() < 1e-12);
        // Many small arcs compose to the same circle: 20 steps of 0.1 s at ω = −0.5.
        let mut q = Pose::new(0.3, -0.2, 1.0);
        for _ in 0..20 {
            q = integrate(q, 0.8, -0.5, 0.1);
        }
        let one = integrate(Pose::new(0.3, -0.2, 1.0), 0.8, -0.5, 2.0);
        assert!((q.x - one.x).abs() < 1e-12 && (q.y - one.y).abs() < 1e-12);
        // Every point stays on the circle of radius v/|ω| = 1.6 about the centre
        // p + (v/ω)(−sin θ, cos θ), here to the robot's right since ω < 0.
        let c = (0.3 + 1.6 * 1.0f64.sin(), -0.2 - 1.6 * 1.0f64.cos());
        assert!(((q.x - c.0).hypot(q.y - c.1) - 1.6).abs() < 1e-12);
    }

    #[test]
    fn yaw_wraps_and_actions_clip() {
        let p = integrate(Pose::new(0.0, 0.0, PI - 0.05), 0.0, 1.0, 0.1);
        assert!((p.yaw - (-PI + 0.05)).abs() < 1e-12);
        assert_eq!(action_to_velocity([-1.0, 0.3]), (0.0, 0.3));
        assert_eq!(action_to_velocity([3.0, -7.0]), (1.0, -1.0));
    }
}
