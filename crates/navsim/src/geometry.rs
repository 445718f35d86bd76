//! Plain 2D geometry: vectors, the two obstacle shapes and their ray and distance queries.
//!
//! Nothing here knows about robots, episodes or scenarios (the parry split: shapes and
//! queries apart from the simulation that uses them).

use std::ops::{Add, Mul, Neg, Sub};

/// A point or direction in the plane (metres).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec2 {
    /// x coordinate.
    pub x: f64,
    /// y coordinate.
    pub y: f64,
}

impl Vec2 {
    /// Builds a vector from its coordinates.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
    /// Unit vector at `angle` radians from the x axis.
    pub fn from_angle(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self { x: c, y: s }
    }
    /// Dot product.
    pub fn dot(self, o: Self) -> f64 {
        self.x * o.x + self.y * o.y
    }
    /// z component of the cross product (positive when `o` is counter-clockwise of `self`).
    pub fn cross(self, o: Self) -> f64 {
        self.x * o.y - self.y * o.x
    }
    /// Squared length.
    pub fn norm2(self) -> f64 {
        self.dot(self)
    }
    /// Length. (A plain square root: `hypot`'s overflow care costs 10% of a step and
    /// distances here are metres.)
    pub fn norm(self) -> f64 {
        self.norm2().sqrt()
    }
    /// Rotates by the angle whose cosine and sine are given.
    pub fn rotate(self, cos: f64, sin: f64) -> Self {
        Self {
            x: cos * self.x - sin * self.y,
            y: sin * self.x + cos * self.y,
        }
    }
}

impl Add for Vec2 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }
}
impl Sub for Vec2 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }
}
impl Mul<f64> for Vec2 {
    type Output = Self;
    fn mul(self, k: f64) -> Self {
        Self::new(self.x * k, self.y * k)
    }
}
impl Neg for Vec2 {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y)
    }
}

/// Wraps an angle to `[-π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if (-PI..=PI).contains(&a) {
        return a;
    }
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w < -PI { w + TAU } else { w }
}

/// A rectangle of half-extents `half`, centred at `center`, rotated by `angle`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Centre of the rectangle.
    pub center: Vec2,
    /// Half of the width (local x) and height (local y).
    pub half: Vec2,
    /// Rotation in radians, counter-clockwise.
    pub angle: f64,
    cos: f64,
    sin: f64,
    /// `half.norm()`, kept: culling asks for it on every scan.
    bound: f64,
}

impl Rect {
    /// A rectangle of full `size` centred at `center`, rotated by `angle` radians.
    pub fn new(center: Vec2, size: Vec2, angle: f64) -> Self {
        let (sin, cos) = angle.sin_cos();
        let half = size * 0.5;
        Self {
            center,
            half,
            angle,
            cos,
            sin,
            bound: half.norm(),
        }
    }

    /// The rectangle of width `thickness` centred on the segment `from`–`to`.
    pub fn from_segment(from: Vec2, to: Vec2, thickness: f64) -> Self {
        let d = to - from;
        Self::new(
            (from + to) * 0.5,
            Vec2::new(d.norm(), thickness),
            d.y.atan2(d.x),
        )
    }

    /// `p` in the rectangle's own frame (centre at the origin, axes along its sides).
    pub fn to_local(&self, p: Vec2) -> Vec2 {
        (p - self.center).rotate(self.cos, -self.sin)
    }

    /// A world direction in the rectangle's frame.
    pub fn dir_to_local(&self, d: Vec2) -> Vec2 {
        d.rotate(self.cos, -self.sin)
    }

    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [Vec2; 4] {
        let (hx, hy) = (self.half.x, self.half.y);
        [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
            .map(|(x, y)| self.center + Vec2::new(x, y).rotate(self.cos, self.sin))
    }

    /// The two corners that bound the rectangle's outline as seen from a point whose
    /// position in the rectangle's frame is `local` (see [`Rect::to_local`]), or `None`
    /// when the point is inside or on the boundary. Every other corner lies within the
    /// angle these two subtend from the point.
    pub fn silhouette(&self, local: Vec2) -> Option<[Vec2; 2]> {
        let (hx, hy) = (self.half.x, self.half.y);
        let (sx, sy) = (local.x.signum(), local.y.signum());
        let (out_x, out_y) = (local.x.abs() > hx, local.y.abs() > hy);
        let pair = match (out_x, out_y) {
            // Beyond a corner: the two corners beside the nearest one.
            (true, true) => [(sx * hx, -sy * hy), (-sx * hx, sy * hy)],
            // Facing a side: that side's ends.
            (true, false) => [(sx * hx, hy), (sx * hx, -hy)],
            (false, true) => [(hx, sy * hy), (-hx, sy * hy)],
            (false, false) => return None,
        };
        Some(pair.map(|(x, y)| self.center + Vec2::new(x, y).rotate(self.cos, self.sin)))
    }

    /// Signed distance from `p` to the boundary: positive outside, negative inside.
    pub fn signed_distance(&self, p: Vec2) -> f64 {
        let l = self.to_local(p);
        let qx = l.x.abs() - self.half.x;
        let qy = l.y.abs() - self.half.y;
        let outside = Vec2::new(qx.max(0.0), qy.max(0.0)).norm();
        outside + qx.max(qy).min(0.0)
    }

    /// Cosine and sine of `angle`, as `to_local` and `dir_to_local` use them.
    pub(crate) fn cos_sin(&self) -> (f64, f64) {
        (self.cos, self.sin)
    }

    /// Whether the rectangle is axis-aligned (its frame differs from the world's only by a
    /// shift), so rays need no rotation.
    pub fn is_axis_aligned(&self) -> bool {
        self.sin == 0.0 && self.cos == 1.0
    }

    /// Radius of the circle around the centre that holds the rectangle.
    pub fn bounding_radius(&self) -> f64 {
        self.bound
    }
}

/// A disc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre of the disc.
    pub center: Vec2,
    /// Radius (m).
    pub radius: f64,
}

impl Disc {
    /// Signed distance from `p` to the circle: positive outside, negative inside.
    pub fn signed_distance(&self, p: Vec2) -> f64 {
        (p - self.center).norm() - self.radius
    }
}

/// An obstacle shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A (possibly rotated) rectangle: boxes and thick walls.
    Rect(Rect),
    /// A disc: pillars and moving obstacles.
    Disc(Disc),
}

impl Shape {
    /// Signed distance from `p` to the shape's boundary (negative inside).
    pub fn signed_distance(&self, p: Vec2) -> f64 {
        match self {
            Shape::Rect(r) => r.signed_distance(p),
            Shape::Disc(d) => d.signed_distance(p),
        }
    }

    /// Centre of the shape.
    pub fn center(&self) -> Vec2 {
        match self {
            Shape::Rect(r) => r.center,
            Shape::Disc(d) => d.center,
        }
    }

    /// Radius of a circle about [`Shape::center`] that holds the shape.
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Shape::Rect(r) => r.bounding_radius(),
            Shape::Disc(d) => d.radius,
        }
    }

    /// Distance along the ray `origin + t·dir` (`dir` a unit vector) to the first point of
    /// the shape's boundary, or `None` when the ray misses. From inside the shape the first
    /// boundary point is where the ray leaves it.
    pub fn ray_distance(&self, origin: Vec2, dir: Vec2) -> Option<f64> {
        match self {
            Shape::Rect(r) => ray_rect_local(r.to_local(origin), r.dir_to_local(dir), r.half),
            Shape::Disc(d) => ray_disc(origin - d.center, dir, d.radius),
        }
    }
}

/// One ray against one shape, computed exactly as the LiDAR's culled cast does it (`inv`
/// is `1/dir` componentwise), so every broad phase gives the same bits.
#[inline]
pub(crate) fn shape_hit(shape: &Shape, p: Vec2, dir: Vec2, inv: Vec2) -> Option<f64> {
    match shape {
        Shape::Rect(r) if r.is_axis_aligned() => ray_rect_inv(r.to_local(p), inv, r.half),
        Shape::Rect(r) => ray_rect_local(r.to_local(p), r.dir_to_local(dir), r.half),
        Shape::Disc(d) => ray_disc(p - d.center, dir, d.radius),
    }
}

/// Ray against an axis-aligned box `[-half, half]` (slab method); `o`, `d` in the box frame.
#[inline]
pub(crate) fn ray_rect_local(o: Vec2, d: Vec2, half: Vec2) -> Option<f64> {
    let mut t_enter = f64::NEG_INFINITY;
    let mut t_exit = f64::INFINITY;
    for (o, d, h) in [(o.x, d.x, half.x), (o.y, d.y, half.y)] {
        if d == 0.0 {
            if o.abs() > h {
                return None;
            }
        } else {
            let inv = 1.0 / d;
            let (a, b) = ((-h - o) * inv, (h - o) * inv);
            let (a, b) = if a < b { (a, b) } else { (b, a) };
            t_enter = t_enter.max(a);
            t_exit = t_exit.min(b);
        }
    }
    if t_exit < t_enter || t_exit < 0.0 {
        None
    } else if t_enter >= 0.0 {
        Some(t_enter)
    } else {
        Some(t_exit)
    }
}

/// Like [`ray_rect_local`] with the direction's reciprocals precomputed (`1/0 = ±∞` is
/// what the slab method wants), for axis-aligned boxes hit by many rays.
#[inline]
pub(crate) fn ray_rect_inv(o: Vec2, inv: Vec2, half: Vec2) -> Option<f64> {
    let (ax, bx) = ((-half.x - o.x) * inv.x, (half.x - o.x) * inv.x);
    let (ay, by) = ((-half.y - o.y) * inv.y, (half.y - o.y) * inv.y);
    let t_enter = ax.min(bx).max(ay.min(by));
    let t_exit = ax.max(bx).min(ay.max(by));
    // 0·∞ = NaN arises only for an origin exactly on a face line with the ray along it;
    // `min`/`max` then take the other operand, so that face counts as touched.
    if t_exit >= t_enter && t_exit >= 0.0 {
        Some(if t_enter >= 0.0 { t_enter } else { t_exit })
    } else {
        None
    }
}

/// Ray against a circle of radius `r` centred at the origin; `o` relative to the centre.
#[inline]
pub(crate) fn ray_disc(o: Vec2, d: Vec2, r: f64) -> Option<f64> {
    let b = -o.dot(d);
    let c = o.norm2() - r * r;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    if b - s >= 0.0 {
        Some(b - s)
    } else if b + s >= 0.0 {
        Some(b + s)
    } else {
        None
    }
}

/// `atan2` to within about 1e-5 rad, several times faster than the exact one.
///
/// Used only to choose which LiDAR rays can hit a shape (with a one-ray margin), never
/// for a reading itself. Written with selects, not branches, so that it vectorises in
/// [`crate::cull`]'s loop over shapes.
#[inline(always)]
pub(crate) fn fast_atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    let z = num / den;
    let z2 = z * z;
    // Minimax polynomial for atan on [0, 1].
    let a = z
        * (0.999_866_0
            + z2 * (-0.330_299_5 + z2 * (0.180_141_0 + z2 * (-0.085_133_0 + z2 * 0.020_835_1))));
    let a = if swap { FRAC_PI_2 - a } else { a };
    let a = if x < 0.0 { PI - a } else { a };
    let a = if y < 0.0 { -a } else { a };
    // 0/0 above: the origin's angle is taken as 0.
    if ax == 0.0 && ay == 0.0 { 0.0 } else { a }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_atan2_is_close() {
        let mut worst: f64 = 0.0;
        for i in 0..3600 {
            let a = -std::f64::consts::PI + i as f64 * std::f64::consts::TAU / 3600.0;
            for r in [0.01, 1.0, 37.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max(wrap_angle(fast_atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 2e-5, "worst error {worst}");
    }

    #[test]
    fn wrap_angle_range() {
        use std::f64::consts::PI;
        assert!(
            (wrap_angle(3.0 * PI) - PI).abs() < 1e-12 || (wrap_angle(3.0 * PI) + PI).abs() < 1e-12
        );
        assert!((wrap_angle(-0.5 - 4.0 * PI) + 0.5).abs() < 1e-12);
        assert_eq!(wrap_angle(1.0), 1.0);
    }

    #[test]
    fn rect_distance_and_rays() {
        let r = Rect::new(Vec2::new(2.0, 0.0), Vec2::new(1.0, 2.0), 0.0);
        assert!((r.signed_distance(Vec2::new(0.0, 0.0)) - 1.5).abs() < 1e-12);
        assert!((r.signed_distance(Vec2::new(2.0, 0.0)) + 0.5).abs() < 1e-12);
        let s = Shape::Rect(r);
        let t = s
            .ray_distance(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0))
            .unwrap();
        assert!((t - 1.5).abs() < 1e-12);
        assert!(
            s.ray_distance(Vec2::new(0.0, 0.0), Vec2::new(-1.0, 0.0))
                .is_none()
        );
        // From inside, the first boundary point is the exit.
        let t = s
            .ray_distance(Vec2::new(2.0, 0.0), Vec2::new(1.0, 0.0))
            .unwrap();
        assert!((t - 0.5).abs() < 1e-12);
    }

    #[test]
    fn disc_rays() {
        let s = Shape::Disc(Disc {
            center: Vec2::new(3.0, 0.0),
            radius: 1.0,
        });
        let t = s
            .ray_distance(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0))
            .unwrap();
        assert!((t - 2.0).abs() < 1e-12);
        // Tangent-ish miss.
        let d = Vec2::from_angle(0.5);
        assert!(s.ray_distance(Vec2::new(0.0, 0.0), d).is_none());
    }
}
