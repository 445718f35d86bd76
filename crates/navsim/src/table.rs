//! The world's shapes as columns of numbers, kept up to date as the shapes change.
//!
//! Every scan works out the angles of all shapes at once ([`crate::cull`]), and every step
//! asks whether the robot overlaps a shape; both run along arrays, one shape per vector
//! lane. Gathering those arrays from the [`Shape`]s on every scan cost more than keeping
//! them: the static shapes never change, and a step moves only the moving discs.

use crate::geometry::{Shape, Vec2};

/// Shapes as columns: centre, half extents (a disc's radius in both), rotation (a disc:
/// cos 1, sin 0), bounding radius, and which are discs. Row `i` is shape `i`.
#[derive(Clone, Debug, Default)]
pub(crate) struct ShapeTable {
    cx: Vec<f64>,
    cy: Vec<f64>,
    hx: Vec<f64>,
    hy: Vec<f64>,
    cos: Vec<f64>,
    sin: Vec<f64>,
    bound: Vec<f64>,
    disc: Vec<bool>,
}

/// Rows `range` of a [`ShapeTable`], as slices of one length.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Columns<'a> {
    pub cx: &'a [f64],
    pub cy: &'a [f64],
    pub hx: &'a [f64],
    pub hy: &'a [f64],
    pub cos: &'a [f64],
    pub sin: &'a [f64],
    pub bound: &'a [f64],
    pub disc: &'a [bool],
}

impl ShapeTable {
    /// The table of `shapes`.
    pub fn new(shapes: &[Shape]) -> Self {
        let mut t = ShapeTable::default();
        t.rebuild(shapes);
        t
    }

    /// Rebuilds every row from `shapes`.
    pub fn rebuild(&mut self, shapes: &[Shape]) {
        let n = shapes.len();
        for v in [
            &mut self.cx,
            &mut self.cy,
            &mut self.hx,
            &mut self.hy,
            &mut self.cos,
            &mut self.sin,
            &mut self.bound,
        ] {
            v.resize(n, 0.0);
        }
        self.disc.resize(n, false);
        for (i, s) in shapes.iter().enumerate() {
            self.set(i, s);
        }
    }

    /// Row `i` from `s`.
    pub fn set(&mut self, i: usize, s: &Shape) {
        let (c, h, (cos, sin), disc) = match s {
            Shape::Rect(r) => (r.center, r.half, r.cos_sin(), false),
            Shape::Disc(d) => (d.center, Vec2::new(d.radius, d.radius), (1.0, 0.0), true),
        };
        (self.cx[i], self.cy[i], self.hx[i], self.hy[i]) = (c.x, c.y, h.x, h.y);
        (self.cos[i], self.sin[i]) = (cos, sin);
        self.bound[i] = s.bounding_radius();
        self.disc[i] = disc;
    }

    /// Moves the shape of row `i` to `c` (a moving disc: nothing else of it changes).
    #[inline]
    pub fn set_center(&mut self, i: usize, c: Vec2) {
        (self.cx[i], self.cy[i]) = (c.x, c.y);
    }

    /// Rows `range`.
    pub fn rows(&self, range: std::ops::Range<usize>) -> Columns<'_> {
        Columns {
            cx: &self.cx[range.clone()],
            cy: &self.cy[range.clone()],
            hx: &self.hx[range.clone()],
            hy: &self.hy[range.clone()],
            cos: &self.cos[range.clone()],
            sin: &self.sin[range.clone()],
            bound: &self.bound[range.clone()],
            disc: &self.disc[range],
        }
    }
}

impl Columns<'_> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.cx.len()
    }

    /// Whether some shape's signed distance from `p` is below `r`: the same distances as
    /// [`Shape::signed_distance`], operation for operation, for every shape at once.
    pub fn any_closer(&self, p: Vec2, r: f64) -> bool {
        // Compiled for the widest vectors the CPU has, as the LiDAR's scan is.
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F (checked on the line above).
                return unsafe { self.any_closer_avx512(p, r) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked on the line above).
                return unsafe { self.any_closer_avx2(p, r) };
            }
        }
        self.any_closer_any(p, r)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn any_closer_avx512(&self, p: Vec2, r: f64) -> bool {
        self.any_closer_any(p, r)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn any_closer_avx2(&self, p: Vec2, r: f64) -> bool {
        self.any_closer_any(p, r)
    }

    #[inline(always)]
    fn any_closer_any(&self, p: Vec2, r: f64) -> bool {
        let n = self.len();
        let (cx, cy, hx, hy) = (&self.cx[..n], &self.cy[..n], &self.hx[..n], &self.hy[..n]);
        let (cos, sin, disc) = (&self.cos[..n], &self.sin[..n], &self.disc[..n]);
        let mut any = false;
        for i in 0..n {
            let d = p - Vec2::new(cx[i], cy[i]);
            // `Rect::signed_distance`.
            let l = d.rotate(cos[i], -sin[i]);
            let qx = l.x.abs() - hx[i];
            let qy = l.y.abs() - hy[i];
            let outside = Vec2::new(qx.max(0.0), qy.max(0.0)).norm();
            let rect = outside + qx.max(qy).min(0.0);
            // `Disc::signed_distance`.
            let round = d.norm() - hx[i];
            any |= (if disc[i] { round } else { rect }) < r;
        }
        any
    }
}
