//! The LiDAR: ray directions, exact ray casting against the world, sector reduction.
//!
//! Ray `i` points at `−fov/2 + (i + ½)·fov/rays` from the heading (counter-clockwise
//! positive); sector `j` holds rays `[j·rays/sectors, (j+1)·rays/sectors)`. A reading is the
//! distance from the robot centre to the first obstacle surface, clipped to
//! `[range_min, range_max]`, and `range_max` when nothing is hit.
//!
//! Speed comes from culling and vector lanes, not approximation: shapes wholly behind a
//! LiDAR of at most 180° are skipped, for each other shape only the run of rays inside the
//! angle it subtends (plus one ray of margin) is tested, and those tests run as the
//! branch-free kernels of [`crate::rays`], compiled for AVX-512 or AVX2 when the CPU has
//! them; each test is exact. In
//! cluttered worlds a uniform grid over the static shapes ([`crate::broad`]) instead lets
//! each ray test only the shapes in the cells it crosses before its first hit. Both give
//! the bits of testing every ray against every shape ([`BroadPhase::BruteForce`]).

use crate::cull::Cull;
use crate::geometry::{Shape, Vec2, shape_hit};
use crate::rays::{self, LANES};
use crate::robot::Pose;
use crate::scenario::LidarSpec;
use crate::table::Columns;
use crate::world::{BroadPhase, World};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::{PI, TAU};

/// The smaller of `m` and `r`, ignoring a NaN `r` as [`f64::min`] does, in one compare
/// (`m` is never NaN in the folds that use it: they start from +∞).
#[inline(always)]
fn least(m: f64, r: f64) -> f64 {
    if r < m { r } else { m }
}

/// Ray `i`'s direction `(rx, ry)` turned to the world (by the angle whose sine and cosine
/// are given) into `dir_x[i]`, `dir_y[i]`; returns its reciprocals.
#[inline(always)]
fn direction(
    rx: f64,
    ry: f64,
    (s, c): (f64, f64),
    dir_x: &mut [f64],
    dir_y: &mut [f64],
    i: usize,
) -> (f64, f64) {
    let d = Vec2::new(rx, ry).rotate(c, s);
    (dir_x[i], dir_y[i]) = (d.x, d.y);
    (1.0 / d.x, 1.0 / d.y)
}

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
    /// Probability that a ray reads `range_max` (no echo).
    pub dropout: f64,
    /// Ray directions in the robot frame, x and y apart (as are the ones below: the ray
    /// kernels of [`crate::rays`] run along these slices), padded with rays along the
    /// heading to whole blocks of [`LANES`].
    rel_x: Vec<f64>,
    rel_y: Vec<f64>,
    /// Ray directions in the world frame for the current scan.
    dir_x: Vec<f64>,
    dir_y: Vec<f64>,
    /// Their reciprocals, shared by every axis-aligned box.
    inv_x: Vec<f64>,
    inv_y: Vec<f64>,
    /// Angle between neighbouring rays (rad), and its reciprocal.
    step: f64,
    inv_step: f64,
    /// Scratch: the angles of the shapes of a scan.
    cull: Cull,
    /// Scratch: the readings of a scan, padded like the directions.
    buf: Vec<f64>,
}

impl Lidar {
    /// A LiDAR as a scenario describes it.
    pub fn new(spec: &LidarSpec) -> Self {
        let fov = spec.fov_deg.to_radians();
        let padded = spec.rays.next_multiple_of(LANES);
        let mut l = Lidar {
            rays: spec.rays,
            fov,
            range_min: spec.range_min,
            range_max: spec.range_max,
            sectors: spec.sectors,
            noise_std: spec.noise_std,
            dropout: spec.dropout,
            rel_x: Vec::new(),
            rel_y: Vec::new(),
            dir_x: vec![0.0; padded],
            dir_y: vec![0.0; padded],
            inv_x: vec![0.0; padded],
            inv_y: vec![0.0; padded],
            step: fov / spec.rays as f64,
            inv_step: spec.rays as f64 / fov,
            cull: Cull::default(),
            buf: vec![0.0; padded],
        };
        (l.rel_x, l.rel_y) = (0..padded)
            .map(|i| {
                let d = if i < l.rays {
                    Vec2::from_angle(l.ray_angle(i))
                } else {
                    Vec2::new(1.0, 0.0)
                };
                (d.x, d.y)
            })
            .unzip();
        l
    }

    /// Angle of ray `i` from the heading (rad).
    pub fn ray_angle(&self, i: usize) -> f64 {
        -self.fov / 2.0 + (i as f64 + 0.5) * self.fov / self.rays as f64
    }

    /// Casts every ray from `pose` into `world`, writing the clipped readings to `out`.
    pub fn scan(&mut self, world: &World, pose: Pose, rng: &mut impl Rng, out: &mut [f64]) {
        self.scan_facing(world, pose, pose.yaw.sin_cos(), rng, out);
    }

    /// [`Lidar::scan`] given `pose.yaw.sin_cos()` (the episode has it already).
    pub(crate) fn scan_facing(
        &mut self,
        world: &World,
        pose: Pose,
        trig: (f64, f64),
        rng: &mut impl Rng,
        out: &mut [f64],
    ) {
        assert_eq!(out.len(), self.rays, "one reading per ray");
        // The same code compiled for the widest vectors the CPU has: the per-ray loops are
        // branch-free and vectorise, and every width gives the same bits (see `rays`).
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F (checked on the line above).
                return unsafe { self.scan_avx512(world, pose, trig, rng, out) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked on the line above).
                return unsafe { self.scan_avx2(world, pose, trig, rng, out) };
            }
        }
        self.scan_any(world, pose, trig, rng, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn scan_avx512(
        &mut self,
        world: &World,
        pose: Pose,
        trig: (f64, f64),
        rng: &mut impl Rng,
        out: &mut [f64],
    ) {
        self.scan_any(world, pose, trig, rng, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn scan_avx2(
        &mut self,
        world: &World,
        pose: Pose,
        trig: (f64, f64),
        rng: &mut impl Rng,
        out: &mut [f64],
    ) {
        self.scan_any(world, pose, trig, rng, out);
    }

    /// The scan itself, inlined into each of the variants above.
    #[inline(always)]
    fn scan_any(
        &mut self,
        world: &World,
        pose: Pose,
        (s, c): (f64, f64),
        rng: &mut impl Rng,
        out: &mut [f64],
    ) {
        let mut buf = std::mem::take(&mut self.buf);
        self.scan_padded(world, pose, (s, c), &mut buf);
        let (range_min, range_max) = (self.range_min, self.range_max);
        if self.noise_std > 0.0 {
            let noise = Normal::new(0.0, self.noise_std).expect("σ ≥ 0");
            for (o, &b) in out.iter_mut().zip(&buf) {
                let r = b.min(range_max) + noise.sample(rng);
                *o = r.clamp(range_min, range_max) + 0.0;
            }
        } else {
            // `clamp` as `max` (range_min < range_max, checked on load), which vectorises.
            // `+ 0.0` turns a −0.0 into +0.0 and changes nothing else: a ray that starts on
            // a surface reads 0, and the broad phases must agree on it to the bit.
            for (o, &b) in out.iter_mut().zip(&buf) {
                *o = b.min(range_max).max(range_min) + 0.0;
            }
        }
        // After the noise, so a run without dropout draws the same numbers as before.
        if self.dropout > 0.0 {
            for o in out.iter_mut() {
                if rng.random::<f64>() < self.dropout {
                    *o = range_max;
                }
            }
        }
        self.buf = buf;
    }

    /// The unclipped readings of every ray into `out`, one per direction (padding
    /// included).
    #[inline(always)]
    fn scan_padded(&mut self, world: &World, pose: Pose, (s, c): (f64, f64), out: &mut [f64]) {
        let p = pose.position();
        let heading = Vec2::new(c, s);
        let (lo, hi) = world.bounds;
        let inside = p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y;
        let walls_done = world.has_boundary_walls() && inside;
        // One pass: each ray's world direction, its reciprocals, and (from inside) where it
        // leaves the walls, while the reciprocals are still in registers.
        let n = self.dir_x.len();
        let (dir_x, dir_y) = (&mut self.dir_x[..n], &mut self.dir_y[..n]);
        let (inv_x, inv_y) = (&mut self.inv_x[..n], &mut self.inv_y[..n]);
        let (rel_x, rel_y, out) = (&self.rel_x[..n], &self.rel_y[..n], &mut out[..n]);
        if walls_done {
            for i in 0..n {
                let (ix, iy) = direction(rel_x[i], rel_y[i], (s, c), dir_x, dir_y, i);
                (inv_x[i], inv_y[i]) = (ix, iy);
                // From inside, the walls' inner faces are the arena's edges: each ray leaves
                // the box [lo, hi] at the nearer of its x and y exits, exactly as the wall
                // shapes would report, at a fraction of the cost.
                let tx = if ix > 0.0 {
                    (hi.x - p.x) * ix
                } else {
                    (lo.x - p.x) * ix
                };
                let ty = if iy > 0.0 {
                    (hi.y - p.y) * iy
                } else {
                    (lo.y - p.y) * iy
                };
                out[i] = tx.min(ty);
            }
        } else {
            for i in 0..n {
                let (ix, iy) = direction(rel_x[i], rel_y[i], (s, c), dir_x, dir_y, i);
                (inv_x[i], inv_y[i]) = (ix, iy);
                out[i] = f64::INFINITY;
            }
        }
        let rest = if walls_done {
            (world.interior_shapes(), world.interior_rows())
        } else {
            (world.shapes(), world.all_rows())
        };
        // The grid pays per ray, culling per shape: `Auto` walks the grid only where there
        // are 2.5 shapes per ray or more (the crossover of the vectorised culling, measured
        // in docs/results/env-scaling.md).
        let grid = world.shape_grid().filter(|g| {
            g.contains(p)
                && (world.broad_phase() == BroadPhase::Grid || 2 * g.shapes() >= 5 * self.rays)
        });
        if world.broad_phase() == BroadPhase::BruteForce {
            for (i, o) in out[..self.rays].iter_mut().enumerate() {
                let (d, inv) = self.ray(i);
                for shape in rest.0 {
                    if let Some(t) = shape_hit(shape, p, d, inv).filter(|t| t < o) {
                        *o = t;
                    }
                }
            }
        } else if let Some(g) = grid {
            // The few shapes outside the grid first: their hits tighten the walk's exit.
            if !walls_done {
                let walls = (world.boundary_shapes(), world.boundary_rows());
                self.cast_shapes(walls, p, pose.yaw, heading, out);
            }
            let unbinned = (world.unbinned_shapes(), world.unbinned_rows());
            self.cast_shapes(unbinned, p, pose.yaw, heading, out);
            let shapes = world.shapes();
            for (i, o) in out[..self.rays].iter_mut().enumerate() {
                let (d, inv) = self.ray(i);
                g.cast(p, d, inv, self.range_max, o, |k| {
                    shape_hit(&shapes[k], p, d, inv)
                });
            }
        } else {
            self.cast_shapes(rest, p, pose.yaw, heading, out);
        }
        if let Some(g) = world.grid() {
            for (i, o) in out[..self.rays].iter_mut().enumerate() {
                let limit = o.min(self.range_max);
                if let Some(t) = g.ray_distance(p, self.ray(i).0, limit) {
                    *o = o.min(t);
                }
            }
        }
    }

    /// Ray `i`'s world direction and its reciprocal, for the one-ray paths.
    #[inline(always)]
    fn ray(&self, i: usize) -> (Vec2, Vec2) {
        (
            Vec2::new(self.dir_x[i], self.dir_y[i]),
            Vec2::new(self.inv_x[i], self.inv_y[i]),
        )
    }

    /// Tests `shapes` (their table `rows` beside them) against the rays that can reach them
    /// (the same exact tests as [`shape_hit`], on fewer rays, run by the kernels of
    /// [`crate::rays`]), in any order: a reading is the least hit, and the kernels have no
    /// early exit an order could feed.
    #[inline(always)]
    fn cast_shapes(
        &mut self,
        (shapes, rows): (&[Shape], Columns<'_>),
        p: Vec2,
        yaw: f64,
        heading: Vec2,
        out: &mut [f64],
    ) {
        let mut cull = std::mem::take(&mut self.cull);
        cull.run(rows, p, yaw, heading, self.fov, self.range_max);
        for (k, shape) in shapes.iter().enumerate() {
            if cull.skip[k] {
                continue;
            }
            let runs = if cull.every[k] {
                [(0, self.rays), (0, 0), (0, 0)]
            } else {
                self.rays_in(cull.lo[k], cull.hi[k])
            };
            // Each run widened to whole blocks of rays, as the kernels want them (more rays,
            // the same readings: see `rays`).
            let mut runs = runs;
            for (from, to) in &mut runs {
                (*from, *to) = (*from / LANES * LANES, to.next_multiple_of(LANES));
            }
            match shape {
                Shape::Rect(r) => {
                    let o = r.to_local(p);
                    let axis_aligned = r.is_axis_aligned();
                    for (from, to) in runs {
                        let out = &mut out[from..to];
                        if axis_aligned {
                            let (ix, iy) = (&self.inv_x[from..to], &self.inv_y[from..to]);
                            rays::rect_axis(o, r.half, ix, iy, out);
                        } else {
                            let (dx, dy) = (&self.dir_x[from..to], &self.dir_y[from..to]);
                            rays::rect_turned(o, r.cos_sin(), r.half, dx, dy, out);
                        }
                    }
                }
                Shape::Disc(d) => {
                    let o = p - d.center;
                    for (from, to) in runs {
                        let (dx, dy) = (&self.dir_x[from..to], &self.dir_y[from..to]);
                        rays::disc(o, d.radius, dx, dy, &mut out[from..to]);
                    }
                }
            }
        }
        self.cull = cull;
    }

    /// The runs of rays `from..to` whose directions lie within the angles `lo..hi` from the
    /// heading (either end may lie past ±π), with one ray of margin on each side: at most
    /// three, one per turn of the angle, empty runs being `(0, 0)`.
    #[inline(always)]
    fn rays_in(&self, lo: f64, hi: f64) -> [(usize, usize); 3] {
        let (step, inv_step) = (self.step, self.inv_step);
        let n = self.rays as f64;
        let mut runs = [(0, 0); 3];
        for (run, shift) in runs.iter_mut().zip([-TAU, 0.0, TAU]) {
            let (a, b) = (lo + shift, hi + shift);
            if b < -PI - step || a > PI + step {
                continue;
            }
            // Ray i is at −fov/2 + (i + ½)·step; one ray of margin covers the fast atan2.
            // (Times the reciprocal: an ulp of difference is far inside that margin.)
            let (x, y) = (
                (a + self.fov / 2.0) * inv_step - 0.5,
                (b + self.fov / 2.0) * inv_step - 0.5,
            );
            if !(x.abs() < 1e15 && y.abs() < 1e15) {
                // Not a usable angle (a non-finite pose): test every ray.
                return [(0, self.rays), (0, 0), (0, 0)];
            }
            // `floor` and `ceil` are one instruction each in the AVX2 and AVX-512 builds of
            // the scan (a library call only on CPUs with neither).
            let first = x.ceil() - 1.0;
            let last = y.floor() + 1.0;
            let from = first.max(0.0);
            let to = (last + 1.0).min(n);
            if from < to {
                *run = (from as usize, to as usize);
            }
        }
        runs
    }

    /// Reduces ray readings to sector minima (`out.len() == sectors`); NaN readings are
    /// skipped, as by [`f64::min`].
    pub fn reduce_sectors(&self, readings: &[f64], out: &mut [f64]) {
        let per = self.rays / self.sectors;
        for (o, chunk) in out.iter_mut().zip(readings.chunks_exact(per)) {
            *o = chunk.iter().copied().fold(f64::INFINITY, least);
        }
    }
}
