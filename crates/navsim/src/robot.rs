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
    integrate_turning(p, p.yaw.sin_cos(), v, w, dt).0
}

/// [`integrate`] given the sine and cosine of `p.yaw`, returning those of the new yaw too:
/// a step's sines and cosines then cost one `sin_cos` instead of three (the old yaw's was
/// the last step's new one, and the LiDAR wants the new one). Same bits as [`integrate`].
pub(crate) fn integrate_turning(
    p: Pose,
    (sin, cos): (f64, f64),
    v: f64,
    w: f64,
    dt: f64,
) -> (Pose, (f64, f64)) {
    let th1 = p.yaw + w * dt;
    let (sin1, cos1) = th1.sin_cos();
    let (x, y) = if w.abs() > 1e-9 {
        let r = v / w;
        (p.x + r * (sin1 - sin), p.y + r * (cos - cos1))
    } else {
        // Second-order term keeps the tiny-ω limit continuous with the arc.
        let th_mid = p.yaw + 0.5 * w * dt;
        (p.x + v * dt * th_mid.cos(), p.y + v * dt * th_mid.sin())
    };
    let pose = Pose::new(x, y, th1);
    // Wrapping changed the angle only when it left [−π, π]: then its own sine and cosine.
    let trig = if pose.yaw.to_bits() == th1.to_bits() {
        (sin1, cos1)
    } else {
        pose.yaw.sin_cos()
    };
    (pose, trig)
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
    fn the_carried_sines_are_those_of_the_yaw() {
        let mut p = Pose::new(0.3, -0.2, 3.0);
        let mut trig = p.yaw.sin_cos();
        for k in 0..200 {
            let w = [1.0, -0.7, 0.0, 1e-10][k % 4];
            let (q, t) = integrate_turning(p, trig, 0.6, w, 0.1);
            let want = integrate(p, 0.6, w, 0.1);
            assert_eq!(
                (q.x.to_bits(), q.y.to_bits()),
                (want.x.to_bits(), want.y.to_bits())
            );
            assert_eq!(q.yaw.to_bits(), want.yaw.to_bits());
            let (s, c) = q.yaw.sin_cos();
            assert_eq!((t.0.to_bits(), t.1.to_bits()), (s.to_bits(), c.to_bits()));
            (p, trig) = (q, t);
        }
    }

    #[test]
    fn yaw_wraps_and_actions_clip() {
        let p = integrate(Pose::new(0.0, 0.0, PI - 0.05), 0.0, 1.0, 0.1);
        assert!((p.yaw - (-PI + 0.05)).abs() < 1e-12);
        assert_eq!(action_to_velocity([-1.0, 0.3]), (0.0, 0.3));
        assert_eq!(action_to_velocity([3.0, -7.0]), (1.0, -1.0));
    }
}
