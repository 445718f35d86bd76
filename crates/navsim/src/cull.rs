//! Which rays can reach which shape, worked out for all the shapes of a scan at once.
//!
//! The LiDAR tests a shape only on the rays inside the angle it subtends. Those angles come
//! from [`fast_atan2`], so the LiDAR keeps one ray of margin around them: the angles are
//! approximate, the readings are not, since any run of rays that holds every ray that can
//! hit gives the same readings. Shape by shape, this was most of a scan's cost in a room of
//! twenty shapes; here the arithmetic runs along arrays, one shape per vector lane, with
//! its branches turned into selects.

use crate::geometry::{Shape, Vec2, fast_atan2};
use std::f64::consts::{PI, TAU};

/// Slack (m) of the test that skips shapes behind the robot: far above the rounding of a
/// dot product, so a shape that could be hit is never skipped.
const BEHIND_MARGIN: f64 = 1e-9;

/// The angles of one scan's shapes, seen from the robot.
#[derive(Clone, Debug, Default)]
pub(crate) struct Cull {
    // The shapes as arrays: centre, half extents (a disc's radius in `hx`), rotation
    // (a disc: cos 1, sin 0), bounding radius, and which are discs.
    cx: Vec<f64>,
    cy: Vec<f64>,
    hx: Vec<f64>,
    hy: Vec<f64>,
    cos: Vec<f64>,
    sin: Vec<f64>,
    bound: Vec<f64>,
    disc: Vec<bool>,
    /// No ray can reach the shape: it lies wholly behind a LiDAR of at most 180°, or
    /// beyond its range.
    pub skip: Vec<bool>,
    /// The robot is inside the shape's outline: every ray must be tested.
    pub every: Vec<bool>,
    /// The angle the shape subtends, from the heading (rad): `lo ≤ hi`, and `hi − lo < π`;
    /// either end may lie past ±π.
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

/// The angle of a rectangle's corner `(kx, ky)` (in its frame: centre `c`, rotation
/// `(cos, sin)`) seen from `p`, from the direction `to_c` of its centre.
#[inline(always)]
fn corner_angle((kx, ky): (f64, f64), c: Vec2, (cos, sin): (f64, f64), p: Vec2, to_c: Vec2) -> f64 {
    let q = c + Vec2::new(kx, ky).rotate(cos, sin) - p;
    fast_atan2(to_c.cross(q), to_c.dot(q))
}

impl Cull {
    /// Works out the angles of `shapes` seen from `p` facing `yaw` (`heading` its unit
    /// vector), for a LiDAR of field of view `fov` and range `range_max`.
    #[inline(always)]
    pub fn run(
        &mut self,
        shapes: &[Shape],
        p: Vec2,
        yaw: f64,
        heading: Vec2,
        fov: f64,
        range_max: f64,
    ) {
        self.load(shapes);
        let n = shapes.len();
        // The difference of two angles in [−π, π] needs one turn at most to come back.
        let yaw = crate::geometry::wrap_angle(yaw);
        let narrow = fov <= PI;
        // Slices of one length, indexed: the form the vectoriser takes.
        let (cx, cy, hx, hy) = (&self.cx[..n], &self.cy[..n], &self.hx[..n], &self.hy[..n]);
        let (cos, sin, bound, disc) = (
            &self.cos[..n],
            &self.sin[..n],
            &self.bound[..n],
            &self.disc[..n],
        );
        let (skip, every) = (&mut self.skip[..n], &mut self.every[..n]);
        let (lo, hi) = (&mut self.lo[..n], &mut self.hi[..n]);
        for i in 0..n {
            let (hx, hy, cos, sin) = (hx[i], hy[i], cos[i], sin[i]);
            let c = Vec2::new(cx[i], cy[i]);
            let to_c = c - p;
            let dist2 = to_c.norm2();
            let dist = dist2.sqrt();
            skip[i] = (narrow && to_c.dot(heading) < -bound[i] - BEHIND_MARGIN)
                | (dist - bound[i] > range_max);

            // A rectangle: the two corners of its outline as seen from the robot (as
            // `Rect::silhouette` picks them), then their angles from the centre's direction.
            let o = (p - c).rotate(cos, -sin);
            let (sx, sy) = (o.x.signum(), o.y.signum());
            let (out_x, out_y) = (o.x.abs() > hx, o.y.abs() > hy);
            // Beyond a corner: the two corners beside the nearest one; facing a side: its ends.
            let k1x = if out_x { sx * hx } else { hx };
            let k1y = if out_x && out_y {
                -sy * hy
            } else if out_x {
                hy
            } else {
                sy * hy
            };
            let k2x = if out_x && !out_y { sx * hx } else { -sx * hx };
            let k2x = if out_x { k2x } else { -hx };
            let k2y = if out_y { sy * hy } else { -hy };
            let a1 = corner_angle((k1x, k1y), c, (cos, sin), p, to_c);
            let a2 = corner_angle((k2x, k2y), c, (cos, sin), p, to_c);
            let rect_lo = 0.0f64.min(a1).min(a2);
            let rect_hi = 0.0f64.max(a1).max(a2);
            let rect_inside = !(out_x | out_y);

            // A disc: half the angle it subtends on each side of its centre.
            let h = fast_atan2(hx, (dist2 - hx * hx).sqrt());
            let disc_inside = dist <= hx;

            let centre = fast_atan2(to_c.y, to_c.x) - yaw;
            let centre = if centre > PI {
                centre - TAU
            } else if centre < -PI {
                centre + TAU
            } else {
                centre
            };
            let d = disc[i];
            every[i] = if d { disc_inside } else { rect_inside };
            lo[i] = centre + if d { -h } else { rect_lo };
            hi[i] = centre + if d { h } else { rect_hi };
        }
    }

    /// Copies the shapes into the arrays, and sizes the outputs.
    #[inline(always)]
    fn load(&mut self, shapes: &[Shape]) {
        let n = shapes.len();
        for v in [
            &mut self.cx,
            &mut self.cy,
            &mut self.hx,
            &mut self.hy,
            &mut self.cos,
            &mut self.sin,
            &mut self.bound,
            &mut self.lo,
            &mut self.hi,
        ] {
            v.resize(n, 0.0);
        }
        for v in [&mut self.disc, &mut self.skip, &mut self.every] {
            v.resize(n, false);
        }
        for (i, s) in shapes.iter().enumerate() {
            let (c, h, (cos, sin), disc) = match s {
                Shape::Rect(r) => (r.center, r.half, r.cos_sin(), false),
                Shape::Disc(d) => (d.center, Vec2::new(d.radius, d.radius), (1.0, 0.0), true),
            };
            (self.cx[i], self.cy[i], self.hx[i], self.hy[i]) = (c.x, c.y, h.x, h.y);
            (self.cos[i], self.sin[i]) = (cos, sin);
            self.bound[i] = s.bounding_radius();
            self.disc[i] = disc;
        }
    }
}
