//! Ray tests over runs of rays, written so that the compiler vectorises them.
//!
//! Each kernel tests one shape against a run of consecutive rays given as plain `f64` slices
//! (directions or their reciprocals, one slice per component) and lowers each reading in
//! `out` to the hit when it is nearer. A run is whole blocks of [`LANES`] rays: a shape's
//! run is a dozen or two rays, and a loop of any length spent much of its time in its
//! scalar remainder, while a length known to be whole blocks compiles to vector
//! iterations only. (Testing a few more rays changes no reading: each test is exact, and a
//! reading is the least hit.) They compute exactly what the one-ray tests of
//! [`crate::geometry`] compute, operation for operation, with the branches turned into
//! selects: a vector lane and the scalar code round alike, so the readings keep their bits
//! whichever SIMD width [`crate::lidar`] compiles them for.

use crate::geometry::Vec2;

/// Rays per block: one AVX-512 vector of `f64`, two AVX2 ones.
pub(crate) const LANES: usize = 8;

/// The whole blocks of a run's length (which should be nothing less).
#[inline(always)]
fn blocks(len: usize) -> usize {
    debug_assert!(len.is_multiple_of(LANES), "runs are whole blocks");
    len / LANES * LANES
}

/// Lowers `o` to `t` when the ray hits (`hit`) and `t` is nearer.
#[inline(always)]
fn keep_nearest(o: &mut f64, hit: bool, t: f64) {
    *o = if hit && t < *o { t } else { *o };
}

/// An axis-aligned box `[-half, half]` seen from `o` (box frame), rays given by the
/// reciprocals of their directions: [`crate::geometry::ray_rect_inv`] on every ray.
#[inline(always)]
pub(crate) fn rect_axis(o: Vec2, half: Vec2, inv_x: &[f64], inv_y: &[f64], out: &mut [f64]) {
    let (x_lo, x_hi) = (-half.x - o.x, half.x - o.x);
    let (y_lo, y_hi) = (-half.y - o.y, half.y - o.y);
    let n = blocks(out.len());
    let (out, inv_x, inv_y) = (&mut out[..n], &inv_x[..n], &inv_y[..n]);
    for ((r, &ix), &iy) in out.iter_mut().zip(inv_x).zip(inv_y) {
        let (ax, bx) = (x_lo * ix, x_hi * ix);
        let (ay, by) = (y_lo * iy, y_hi * iy);
        let t_enter = ax.min(bx).max(ay.min(by));
        let t_exit = ax.max(bx).min(ay.max(by));
        let hit = t_exit >= t_enter && t_exit >= 0.0;
        let t = if t_enter >= 0.0 { t_enter } else { t_exit };
        keep_nearest(r, hit, t);
    }
}

/// One slab of [`crate::geometry::ray_rect_local`]: the entry and exit along one box axis
/// for a ray from `o` with direction component `d`, and `(−∞, −∞)` when a ray parallel to
/// the slab starts outside it (a miss: the exit lies behind the origin).
#[inline(always)]
fn slab(o: f64, d: f64, h: f64) -> (f64, f64) {
    let inv = 1.0 / d;
    let (a, b) = ((-h - o) * inv, (h - o) * inv);
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    if d == 0.0 {
        let hi = if o.abs() > h {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        };
        (f64::NEG_INFINITY, hi)
    } else {
        (lo, hi)
    }
}

/// A box `[-half, half]` turned by the angle whose cosine and sine are `cos`, `sin`, seen
/// from `o` (box frame), rays given by their world directions:
/// [`crate::geometry::ray_rect_local`] of the direction in the box frame, on every ray.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn rect_turned(
    o: Vec2,
    (cos, sin): (f64, f64),
    half: Vec2,
    dir_x: &[f64],
    dir_y: &[f64],
    out: &mut [f64],
) {
    let n = blocks(out.len());
    let (out, dir_x, dir_y) = (&mut out[..n], &dir_x[..n], &dir_y[..n]);
    for ((r, &dx), &dy) in out.iter_mut().zip(dir_x).zip(dir_y) {
        // `Rect::dir_to_local`, written out.
        let d = Vec2::new(dx, dy).rotate(cos, -sin);
        let (ex, xx) = slab(o.x, d.x, half.x);
        let (ey, xy) = slab(o.y, d.y, half.y);
        // `ray_rect_local` starts from (−∞, ∞) and folds the x slab in first.
        let t_enter = f64::NEG_INFINITY.max(ex).max(ey);
        let t_exit = f64::INFINITY.min(xx).min(xy);
        let hit = !(t_exit < t_enter || t_exit < 0.0);
        let t = if t_enter >= 0.0 { t_enter } else { t_exit };
        keep_nearest(r, hit, t);
    }
}

/// A disc of radius `radius` seen from `o` (relative to its centre), rays given by their
/// directions: [`crate::geometry::ray_disc`] on every ray.
#[inline(always)]
pub(crate) fn disc(o: Vec2, radius: f64, dir_x: &[f64], dir_y: &[f64], out: &mut [f64]) {
    let c = o.norm2() - radius * radius;
    let n = blocks(out.len());
    let (out, dir_x, dir_y) = (&mut out[..n], &dir_x[..n], &dir_y[..n]);
    for ((r, &dx), &dy) in out.iter_mut().zip(dir_x).zip(dir_y) {
        let b = -o.dot(Vec2::new(dx, dy));
        let disc = b * b - c;
        // A negative discriminant gives a NaN root, which fails both tests below: the miss
        // that `ray_disc` returns early for.
        let s = disc.sqrt();
        let (near_root, far_root) = (b - s, b + s);
        let hit = near_root >= 0.0 || far_root >= 0.0;
        let t = if near_root >= 0.0 {
            near_root
        } else {
            far_root
        };
        keep_nearest(r, hit, t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{ray_disc, ray_rect_inv, ray_rect_local};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The one-ray reference: a hit replaces a reading it is nearer than.
    fn reference(o: f64, hit: Option<f64>) -> f64 {
        match hit {
            Some(t) if t < o => t,
            _ => o,
        }
    }

    /// Directions: random ones, and the axis-parallel ones where the slabs divide by zero.
    fn directions(rng: &mut ChaCha8Rng, n: usize) -> (Vec<f64>, Vec<f64>) {
        let mut dx = Vec::with_capacity(n);
        let mut dy = Vec::with_capacity(n);
        for i in 0..n {
            let a = match i % 8 {
                0 => 0.0,
                1 => std::f64::consts::FRAC_PI_2,
                2 => std::f64::consts::PI,
                _ => rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            };
            let d = Vec2::from_angle(a);
            // from_angle(π/2) has x = 6e-17, not 0: force exact zeros too.
            let d = match i % 8 {
                1 => Vec2::new(0.0, 1.0),
                3 => Vec2::new(-1.0, 0.0),
                _ => d,
            };
            dx.push(d.x);
            dy.push(d.y);
        }
        (dx, dy)
    }

    fn readings(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| match i % 5 {
                0 => f64::INFINITY,
                _ => rng.random_range(0.0..6.0),
            })
            .collect()
    }

    #[test]
    fn kernels_equal_the_one_ray_tests_to_the_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 26 * LANES;
        for _ in 0..300 {
            let (dx, dy) = directions(&mut rng, n);
            let ix: Vec<f64> = dx.iter().map(|d| 1.0 / d).collect();
            let iy: Vec<f64> = dy.iter().map(|d| 1.0 / d).collect();
            // Origins outside, inside and on the faces of a box of half size (0.4, 0.15).
            let half = Vec2::new(0.4, 0.15);
            let o = match rng.random_range(0..4) {
                0 => Vec2::new(half.x, rng.random_range(-1.0..1.0)),
                1 => Vec2::new(rng.random_range(-0.3..0.3), rng.random_range(-0.1..0.1)),
                _ => Vec2::new(rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0)),
            };
            let before = readings(&mut rng, n);

            let mut got = before.clone();
            rect_axis(o, half, &ix, &iy, &mut got);
            for i in 0..n {
                let want = reference(before[i], ray_rect_inv(o, Vec2::new(ix[i], iy[i]), half));
                assert_eq!(got[i].to_bits(), want.to_bits(), "axis box, ray {i}");
            }

            let angle: f64 = rng.random_range(-3.0..3.0);
            let (sin, cos) = angle.sin_cos();
            let mut got = before.clone();
            rect_turned(o, (cos, sin), half, &dx, &dy, &mut got);
            for i in 0..n {
                let d = Vec2::new(dx[i], dy[i]).rotate(cos, -sin);
                let want = reference(before[i], ray_rect_local(o, d, half));
                assert_eq!(got[i].to_bits(), want.to_bits(), "turned box, ray {i}");
            }
            // Turned by zero, the local directions keep their exact zeros.
            let mut got = before.clone();
            rect_turned(o, (1.0, 0.0), half, &dx, &dy, &mut got);
            for i in 0..n {
                let d = Vec2::new(dx[i], dy[i]).rotate(1.0, -0.0);
                let want = reference(before[i], ray_rect_local(o, d, half));
                assert_eq!(got[i].to_bits(), want.to_bits(), "unturned box, ray {i}");
            }

            let radius = rng.random_range(0.05..0.8);
            let mut got = before.clone();
            disc(o, radius, &dx, &dy, &mut got);
            for i in 0..n {
                let want = reference(before[i], ray_disc(o, Vec2::new(dx[i], dy[i]), radius));
                assert_eq!(got[i].to_bits(), want.to_bits(), "disc, ray {i}");
            }
        }
    }

    #[test]
    fn a_hit_lowers_a_reading_and_a_miss_keeps_it() {
        // Box [-1, 1]² seen from (−3, 0): the ray along +x enters at 2, the ray along +y
        // misses (and so do the block's other rays, along −x).
        let lanes = |a: f64, b: f64, rest: f64| {
            let mut v = vec![rest; LANES];
            (v[0], v[1]) = (a, b);
            v
        };
        let (dx, dy) = (lanes(1.0, 0.0, -1.0), lanes(0.0, 1.0, 0.0));
        let mut out = lanes(10.0, 10.0, 10.0);
        rect_turned(
            Vec2::new(-3.0, 0.0),
            (1.0, 0.0),
            Vec2::new(1.0, 1.0),
            &dx,
            &dy,
            &mut out,
        );
        assert_eq!(out, lanes(2.0, 10.0, 10.0));
        // A unit disc from (−3, 0): the near root is 2; a reading below it stays.
        let mut out = lanes(10.0, 1.5, 1.5);
        disc(
            Vec2::new(-3.0, 0.0),
            1.0,
            &lanes(1.0, 1.0, 1.0),
            &lanes(0.0, 0.0, 0.0),
            &mut out,
        );
        assert_eq!(out, lanes(2.0, 1.5, 1.5));
    }
}
