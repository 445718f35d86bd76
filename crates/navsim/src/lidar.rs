//! The LiDAR: ray directions, exact ray casting against the world, sector reduction.
//!
//! Ray `i` points at `−fov/2 + (i + ½)·fov/rays` from the heading (counter-clockwise
//! positive); sector `j` holds rays `[j·rays/sectors, (j+1)·rays/sectors)`. A reading is the
//! distance from the robot centre to the first obstacle surface, clipped to
//! `[range_min, range_max]`, and `range_max` when nothing is hit.
//!
//! Speed comes from culling, not approximation: for each shape only the rays inside the
//! angle it subtends (plus one ray of margin) are tested, and each test is exact. In
//! cluttered worlds a uniform grid over the static shapes ([`crate::broad`]) instead lets
//! each ray test only the shapes in the cells it crosses before its first hit. Both give
//! the bits of testing every ray against every shape ([`BroadPhase::BruteForce`]).

use crate::geometry::{
    Shape, Vec2, fast_atan2, ray_disc, ray_rect_inv, ray_rect_local, shape_hit, wrap_angle,
};
use crate::robot::Pose;
use crate::scenario::LidarSpec;
use crate::world::{BroadPhase, World};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::{PI, TAU};

/// `x.floor()` for `|x| < 1e15`, without the library call that `floor` costs on the
/// baseline x86-64 target.
#[inline]
fn floor_small(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// `x.ceil()` for `|x| < 1e15` (see [`floor_small`]).
#[inline]
fn ceil_small(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t < x { t + 1.0 } else { t }
}

/// How far below the exact distance to a shape its culling bound sits (m): far above the
/// rounding of any hit distance, so skipping a ray already nearer never changes a reading.
const NEAR_MARGIN: f64 = 1e-9;

/// A LiDAR's geometry and noise.
#[derive(Clone, Debug)]
pub struct Lidar {
    /// Number of rays.
    pub rays: usize,
    /// Field of view (rad).
    pub fov: f64,
    /// Lower clip (m).
    pub range_min: f64,
    /// Upper clip and no-hit value (m).
    pub range_max: f64,
    /// Number of sectors.
    pub sectors: usize,
    /// Gaussian reading noise (m).
    pub noise_std: f64,
    /// Ray directions in the robot frame.
    rel_dirs: Vec<Vec2>,
    /// Ray directions in the world frame for the current scan.
    dirs: Vec<Vec2>,
    /// Their componentwise reciprocals, shared by every axis-aligned box.
    inv_dirs: Vec<Vec2>,
    /// Scratch: the shapes of a scan, nearest first.
    order: Vec<(f64, usize)>,
}

impl Lidar {
    /// A LiDAR as a scenario describes it.
    pub fn new(spec: &LidarSpec) -> Self {
        let fov = spec.fov_deg.to_radians();
        let mut l = Lidar {
            rays: spec.rays,
            fov,
            range_min: spec.range_min,
            range_max: spec.range_max,
            sectors: spec.sectors,
            noise_std: spec.noise_std,
            rel_dirs: Vec::new(),
            dirs: vec![Vec2::default(); spec.rays],
            inv_dirs: vec![Vec2::default(); spec.rays],
            order: Vec::new(),
        };
        l.rel_dirs = (0..spec.rays)
            .map(|i| Vec2::from_angle(l.ray_angle(i)))
            .collect();
        l
    }

    /// Angle of ray `i` from the heading (rad).
    pub fn ray_angle(&self, i: usize) -> f64 {
        -self.fov / 2.0 + (i as f64 + 0.5) * self.fov / self.rays as f64
    }

    /// Casts every ray from `pose` into `world`, writing the clipped readings to `out`.
    pub fn scan(&mut self, world: &World, pose: Pose, rng: &mut impl Rng, out: &mut [f64]) {
        assert_eq!(out.len(), self.rays, "one reading per ray");
        let p = pose.position();
        let (s, c) = pose.yaw.sin_cos();
        for ((d, inv), r) in self
            .dirs
            .iter_mut()
            .zip(&mut self.inv_dirs)
            .zip(&self.rel_dirs)
        {
            *d = r.rotate(c, s);
            *inv = Vec2::new(1.0 / d.x, 1.0 / d.y);
        }
        let (lo, hi) = world.bounds;
        let inside = p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y;
        let walls_done = world.has_boundary_walls() && inside;
        if walls_done {
            // From inside, the walls' inner faces are the arena's edges: each ray leaves
            // the box [lo, hi] at the nearer of its x and y exits, exactly as the wall
            // shapes would report, at a fraction of the cost.
            for (o, inv) in out.iter_mut().zip(&self.inv_dirs) {
                let tx = if inv.x > 0.0 {
                    (hi.x - p.x) * inv.x
                } else {
                    (lo.x - p.x) * inv.x
                };
                let ty = if inv.y > 0.0 {
                    (hi.y - p.y) * inv.y
                } else {
                    (lo.y - p.y) * inv.y
                };
                *o = tx.min(ty);
            }
        } else {
            out.fill(f64::INFINITY);
        }
        let rest = if walls_done {
            world.interior_shapes()
        } else {
            world.shapes()
        };
        // The grid pays per ray, culling per shape: `Auto` walks the grid only where the
        // shapes outnumber the rays (the crossover measured in docs/results/env-speed.md).
        let grid = world.shape_grid().filter(|g| {
            g.contains(p) && (world.broad_phase() == BroadPhase::Grid || g.shapes() >= self.rays)
        });
        if world.broad_phase() == BroadPhase::BruteForce {
            for ((o, d), inv) in out.iter_mut().zip(&self.dirs).zip(&self.inv_dirs) {
                for shape in rest {
                    if let Some(t) = shape_hit(shape, p, *d, *inv).filter(|t| t < o) {
                        *o = t;
                    }
                }
            }
        } else if let Some(g) = grid {
            // The few shapes outside the grid first: their hits tighten the walk's exit.
            if !walls_done {
                for shape in world.boundary_shapes() {
                    self.cast_shape(shape, p, pose.yaw, out);
                }
            }
            for shape in world.unbinned_shapes() {
                self.cast_shape(shape, p, pose.yaw, out);
            }
            let shapes = world.shapes();
            for ((o, d), inv) in out.iter_mut().zip(&self.dirs).zip(&self.inv_dirs) {
                g.cast(p, *d, *inv, self.range_max, o, |k| {
                    shape_hit(&shapes[k], p, *d, *inv)
                });
            }
        } else {
            // Nearest first, so that rays already blocked nearer skip farther shapes.
            let mut order = std::mem::take(&mut self.order);
            order.clear();
            order.extend(
                rest.iter()
                    .enumerate()
                    .map(|(k, s)| ((s.center() - p).norm() - s.bounding_radius(), k)),
            );
            order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
            for &(_, k) in &order {
                self.cast_shape(&rest[k], p, pose.yaw, out);
            }
            self.order = order;
        }
        if let Some(g) = world.grid() {
            for (o, d) in out.iter_mut().zip(&self.dirs) {
                let limit = o.min(self.range_max);
                if let Some(t) = g.ray_distance(p, *d, limit) {
                    *o = o.min(t);
                }
            }
        }
        let noise =
            (self.noise_std > 0.0).then(|| Normal::new(0.0, self.noise_std).expect("σ ≥ 0"));
        for o in out.iter_mut() {
            let mut r = o.min(self.range_max);
            if let Some(n) = &noise {
                r += n.sample(rng);
            }
            // `+ 0.0` turns a −0.0 into +0.0 and changes nothing else: a ray that starts on a
            // surface reads 0, and the broad phases must agree on it to the bit.
            *o = r.clamp(self.range_min, self.range_max) + 0.0;
        }
    }

    /// Tests one shape against the rays that can reach it (the same exact tests as
    /// [`shape_hit`], on fewer rays).
    fn cast_shape(&self, shape: &Shape, p: Vec2, yaw: f64, out: &mut [f64]) {
        let to_c = shape.center() - p;
        let dist = to_c.norm();
        if dist - shape.bounding_radius() > self.range_max {
            return;
        }
        match shape {
            Shape::Rect(r) => {
                let o = r.to_local(p);
                // Seen from outside, a convex shape spans less than π around the
                // direction to its centre, so corner angles relative to it never wrap;
                // the two outline corners bound the others.
                let span = r.silhouette(o).map(|corners| {
                    let (mut lo, mut hi) = (0.0f64, 0.0f64);
                    for q in corners {
                        let q = q - p;
                        let a = fast_atan2(to_c.cross(q), to_c.dot(q));
                        lo = lo.min(a);
                        hi = hi.max(a);
                    }
                    (lo, hi)
                });
                let half = r.half;
                // Seen from outside, no hit is nearer than the distance to the rectangle
                // (less a margin far above rounding).
                let near = if span.is_some() {
                    let q = Vec2::new((o.x.abs() - half.x).max(0.0), (o.y.abs() - half.y).max(0.0));
                    q.norm() - NEAR_MARGIN
                } else {
                    f64::NEG_INFINITY
                };
                if r.is_axis_aligned() {
                    self.for_rays_in(
                        span,
                        near,
                        to_c,
                        yaw,
                        |i| ray_rect_inv(o, self.inv_dirs[i], half),
                        out,
                    );
                } else {
                    self.for_rays_in(
                        span,
                        near,
                        to_c,
                        yaw,
                        |i| ray_rect_local(o, r.dir_to_local(self.dirs[i]), half),
                        out,
                    );
                }
            }
            Shape::Disc(d) => {
                let span = (dist > d.radius).then(|| {
                    let h = fast_atan2(d.radius, (dist * dist - d.radius * d.radius).sqrt());
                    (-h, h)
                });
                let o = p - d.center;
                let near = if span.is_some() {
                    dist - d.radius - NEAR_MARGIN
                } else {
                    f64::NEG_INFINITY
                };
                self.for_rays_in(
                    span,
                    near,
                    to_c,
                    yaw,
                    |i| ray_disc(o, self.dirs[i], d.radius),
                    out,
                );
            }
        }
    }

    /// Runs `hit` on each ray whose direction lies within `span` (angles relative to the
    /// direction `to_c`; `None` = every ray) and keeps the nearest distance. Rays already at
    /// or below `near` (a lower bound of every hit distance) are left alone.
    fn for_rays_in(
        &self,
        span: Option<(f64, f64)>,
        near: f64,
        to_c: Vec2,
        yaw: f64,
        hit: impl Fn(usize) -> Option<f64>,
        out: &mut [f64],
    ) {
        let mut visit = |from: usize, to: usize| {
            for (i, o) in out.iter_mut().enumerate().take(to).skip(from) {
                if *o <= near {
                    continue;
                }
                if let Some(t) = hit(i).filter(|t| t < o) {
                    *o = t;
                }
            }
        };
        let Some((lo, hi)) = span else {
            visit(0, self.rays);
            return;
        };
        let centre = wrap_angle(fast_atan2(to_c.y, to_c.x) - yaw);
        let step = self.fov / self.rays as f64;
        let n = self.rays as f64;
        for shift in [-TAU, 0.0, TAU] {
            let (a, b) = (centre + lo + shift, centre + hi + shift);
            if b < -PI - step || a > PI + step {
                continue;
            }
            // Ray i is at −fov/2 + (i + ½)·step; one ray of margin covers the fast atan2.
            let (x, y) = (
                (a + self.fov / 2.0) / step - 0.5,
                (b + self.fov / 2.0) / step - 0.5,
            );
            if !(x.abs() < 1e15 && y.abs() < 1e15) {
                // Not a usable angle (a non-finite pose): test every ray.
                visit(0, self.rays);
                return;
            }
            let first = ceil_small(x) - 1.0;
            let last = floor_small(y) + 1.0;
            let from = first.max(0.0);
            let to = (last + 1.0).min(n);
            if from < to {
                visit(from as usize, to as usize);
            }
        }
    }

    /// Reduces ray readings to sector minima (`out.len() == sectors`).
    pub fn reduce_sectors(&self, readings: &[f64], out: &mut [f64]) {
        let per = self.rays / self.sectors;
        for (o, chunk) in out.iter_mut().zip(readings.chunks_exact(per)) {
            *o = chunk.iter().copied().fold(f64::INFINITY, f64::min);
        }
    }
}
