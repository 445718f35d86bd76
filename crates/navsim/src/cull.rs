//! Which rays can reach which shape, worked out for all the shapes of a scan at once.
//!
//! The LiDAR tests a shape only on the rays inside the angle it subtends. Those angles come
//! from [`fast_atan2`], so the LiDAR keeps one ray of margin around them: the angles are
//! approximate, the readings are not, since any run of rays that holds every ray that can
//! hit gives the same readings. Shape by shape, this was most of a scan's cost in a room of
//! twenty shapes; here the arithmetic runs along arrays, one shape per vector lane, with
//! its branches turned into selects.

use crate::geometry::{Vec2, fast_atan2};
use crate::table::Columns;
use std::f64::consts::{PI, TAU};

/// Slack (m) of the test that skips shapes behind the robot: far above the rounding of a
/// dot product, so a shape that could be hit is never skipped.
const BEHIND_MARGIN: f64 = 1e-9;

/// The angles of one scan's shapes, seen from the robot.
#[derive(Clone, Debug, Default)]
pub(crate) struct Cull {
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
    /// Works out the angles of the shapes of `shapes` (the world's table rows) seen from
    /// `p` facing `yaw` (`heading` its unit vector), for a LiDAR of field of view `fov` and
    /// range `range_max`.
    #[inline(always)]
    pub fn run(
        &mut self,
        shapes: Columns<'_>,
        p: Vec2,
        yaw: f64,
        heading: Vec2,
        fov: f64,
        range_max: f64,
    ) {
        let n = shapes.len();
        self.skip.resize(n, false);
        self.every.resize(n, false);
        self.lo.resize(n, 0.0);
        self.hi.resize(n, 0.0);
        // The difference of two angles in [−π, π] needs one turn at most to come back.
        let yaw = crate::geometry::wrap_angle(yaw);
        let narrow = fov <= PI;
        // Slices of one length, indexed: the form the vectoriser takes.
        let Columns {
            cx,
            cy,
            hx,
            hy,
            cos,
            sin,
            bound,
            disc,
        } = shapes;
        let (cx, cy, hx, hy) = (&cx[..n], &cy[..n], &hx[..n], &hy[..n]);
        let (cos, sin, bound, disc) = (&cos[..n], &sin[..n], &bound[..n], &disc[..n]);
        let (skip, every) = (&mut self.skip[..n], &mut self.every[..n]);
        let (lo, hi) = (&mut self.lo[..n], &mut self.hi[..n]);
        for i in 0..n {
            let (hx, hy, cos, sin) = (hx[i], hy[i], cos[i], sin[i]);
            let c = Vec2::new(cx[i], cy[i]);
            let to_c = c - p;
            let dist2 = to_c.norm2();
            let dist = dist2.sqrt();
            skip[i] = (narrow & (to_c.dot(heading) < -bound[i] - BEHIND_MARGIN))
                | (dist - bound[i] > range_max);

            // A rectangle: the two corners of its outline as seen from the robot (as
            // `Rect::silhouette` picks them), then their angles from the centre's direction.
            let o = (p - c).rotate(cos, -sin);
            let (sx, sy) = (o.x.signum(), o.y.signum());
            let (out_x, out_y) = (o.x.abs() > hx, o.y.abs() > hy);
            // Beyond a corner: the two corners beside the nearest one; facing a side: its ends.
            let k1x = if out_x { sx * hx } else { hx };
            let k1y = if out_x & out_y {
                -sy * hy
            } else if out_x {
                hy
            } else {
                sy * hy
            };
            let k2x = if out_x & !out_y { sx * hx } else { -sx * hx };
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
}
