//! The broad phase of cluttered worlds: a uniform grid over the static obstacle shapes.
//!
//! Each cell lists the shapes whose bounding box, padded by [`PAD`], overlaps it (CSR
//! layout: one offset per cell into one index array). A ray walks the cells it crosses in
//! order (Amanatides–Woo) and stops as soon as its nearest hit so far lies before the exit
//! of the current cell; a clearance query visits the cells under its search square.
//!
//! The grid only chooses *which* shapes are tested; every test is the same exact one the
//! brute force runs, and a minimum does not depend on the order it is taken in, so readings
//! and clearances are bit-for-bit those of testing every shape.
//!
//! Why the early exit is exact: a shape hit at distance `t'` has its hit point in its box,
//! so the padded box holds the ray points at `[t' − PAD, t' + PAD]`; if the shape was in no
//! visited cell, those points lie past the visited cells, so `t' ≥ t_exit − PAD`. Stopping
//! once `best ≤ t_exit − PAD` therefore loses no nearer hit (float error in the walk, about
//! 1e-12 m, is far below `PAD`).

use crate::geometry::{Shape, Vec2};

/// Padding of every bounding box, and the walk's safety margin (m).
pub(crate) const PAD: f64 = 1e-6;

/// At most this many cells per axis.
const MAX_CELLS_PER_AXIS: usize = 256;

/// Axis-aligned bounding box `(min, max)` of a shape, unpadded.
pub(crate) fn aabb(shape: &Shape) -> (Vec2, Vec2) {
    match shape {
        Shape::Disc(d) => (
            d.center - Vec2::new(d.radius, d.radius),
            d.center + Vec2::new(d.radius, d.radius),
        ),
        Shape::Rect(r) => {
            let c = r.corners();
            let mut lo = c[0];
            let mut hi = c[0];
            for q in &c[1..] {
                lo = Vec2::new(lo.x.min(q.x), lo.y.min(q.y));
                hi = Vec2::new(hi.x.max(q.x), hi.y.max(q.y));
            }
            (lo, hi)
        }
    }
}

/// A uniform grid of cells listing the shapes that overlap them.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ShapeGrid {
    /// Lower-left corner of cell (0, 0).
    origin: Vec2,
    /// Upper-right corner of the last cell.
    top: Vec2,
    cell: f64,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    /// `items[starts[c]..starts[c + 1]]` are the shapes of cell `c = row · nx + col`.
    starts: Vec<u32>,
    /// Indices into the slice of shapes the grid was built from, plus `offset`.
    items: Vec<u32>,
    n_shapes: usize,
}

impl ShapeGrid {
    /// A grid over `shapes` (stored as indices `offset + k`) covering `bounds` and every
    /// shape, with about two cells per shape.
    pub(crate) fn build(shapes: &[Shape], offset: usize, bounds: (Vec2, Vec2)) -> Self {
        let boxes: Vec<(Vec2, Vec2)> = shapes
            .iter()
            .map(|s| {
                let (lo, hi) = aabb(s);
                (lo - Vec2::new(PAD, PAD), hi + Vec2::new(PAD, PAD))
            })
            .collect();
        let (mut lo, mut hi) = bounds;
        for (a, b) in &boxes {
            lo = Vec2::new(lo.x.min(a.x), lo.y.min(a.y));
            hi = Vec2::new(hi.x.max(b.x), hi.y.max(b.y));
        }
        let size = hi - lo;
        // About two cells per shape, square cells, capped per axis.
        let area = (size.x * size.y).max(1e-12);
        let n = shapes.len().max(1) as f64;
        let mut cell = (area / (2.0 * n)).sqrt();
        let longest = size.x.max(size.y).max(1e-9);
        cell = cell.max(longest / MAX_CELLS_PER_AXIS as f64);
        let nx = ((size.x / cell).ceil() as usize).clamp(1, MAX_CELLS_PER_AXIS);
        let ny = ((size.y / cell).ceil() as usize).clamp(1, MAX_CELLS_PER_AXIS);
        let mut g = ShapeGrid {
            origin: lo,
            top: lo + Vec2::new(nx as f64 * cell, ny as f64 * cell),
            cell,
            inv_cell: 1.0 / cell,
            nx,
            ny,
            starts: vec![0; nx * ny + 1],
            items: Vec::new(),
            n_shapes: shapes.len(),
        };
        // Two passes: count per cell, then fill.
        let ranges: Vec<_> = boxes.iter().map(|&(a, b)| g.cell_range(a, b)).collect();
        for &(c0, r0, c1, r1) in &ranges {
            for row in r0..=r1 {
                for col in c0..=c1 {
                    g.starts[row * nx + col + 1] += 1;
                }
            }
        }
        for c in 0..nx * ny {
            g.starts[c + 1] += g.starts[c];
        }
        let mut fill = g.starts.clone();
        g.items = vec![0; g.starts[nx * ny] as usize];
        for (k, &(c0, r0, c1, r1)) in ranges.iter().enumerate() {
            for row in r0..=r1 {
                for col in c0..=c1 {
                    let slot = &mut fill[row * nx + col];
                    g.items[*slot as usize] = (offset + k) as u32;
                    *slot += 1;
                }
            }
        }
        g
    }

    /// Column of x, clamped to the grid.
    fn col(&self, x: f64) -> usize {
        (((x - self.origin.x) * self.inv_cell).floor().max(0.0) as usize).min(self.nx - 1)
    }

    /// Row of y, clamped to the grid.
    fn row(&self, y: f64) -> usize {
        (((y - self.origin.y) * self.inv_cell).floor().max(0.0) as usize).min(self.ny - 1)
    }

    /// Cells `(col0, row0, col1, row1)` (inclusive) under the box `[lo, hi]`.
    fn cell_range(&self, lo: Vec2, hi: Vec2) -> (usize, usize, usize, usize) {
        (
            self.col(lo.x),
            self.row(lo.y),
            self.col(hi.x),
            self.row(hi.y),
        )
    }

    /// Number of shapes the grid holds.
    pub(crate) fn shapes(&self) -> usize {
        self.n_shapes
    }

    /// Whether `p` lies in the grid's extent (rays from elsewhere use the brute force).
    pub(crate) fn contains(&self, p: Vec2) -> bool {
        p.x >= self.origin.x && p.x <= self.top.x && p.y >= self.origin.y && p.y <= self.top.y
    }

    /// Number of cells.
    #[cfg(test)]
    pub(crate) fn cells(&self) -> usize {
        self.nx * self.ny
    }

    fn cell_items(&self, col: usize, row: usize) -> &[u32] {
        let c = row * self.nx + col;
        &self.items[self.starts[c] as usize..self.starts[c + 1] as usize]
    }

    /// Walks the ray `p + t·dir` (`inv` = componentwise `1/dir`, `p` inside the grid)
    /// through the cells, calling `hit(k)` for each listed shape `k` and keeping the
    /// smallest distance in `best`, until no unvisited shape can come nearer than
    /// `min(best, limit)` (hits past `limit` are of no interest to the caller).
    #[inline]
    pub(crate) fn cast(
        &self,
        p: Vec2,
        dir: Vec2,
        inv: Vec2,
        limit: f64,
        best: &mut f64,
        mut hit: impl FnMut(usize) -> Option<f64>,
    ) {
        let (mut col, mut row) = (self.col(p.x), self.row(p.y));
        // Next boundary crossing along each axis, and the distance between crossings.
        let axis = |c: usize, o: f64, po: f64, d: f64, inv: f64| -> (f64, f64) {
            if d == 0.0 {
                (f64::INFINITY, f64::INFINITY)
            } else {
                let edge = o + (c + usize::from(d > 0.0)) as f64 * self.cell;
                ((edge - po) * inv, self.cell * inv.abs())
            }
        };
        let (mut tx, dtx) = axis(col, self.origin.x, p.x, dir.x, inv.x);
        let (mut ty, dty) = axis(row, self.origin.y, p.y, dir.y, inv.y);
        loop {
            for &k in self.cell_items(col, row) {
                if let Some(t) = hit(k as usize).filter(|t| t < best) {
                    *best = t;
                }
            }
            let exit = tx.min(ty);
            if best.min(limit) <= exit - PAD {
                return;
            }
            if tx < ty {
                if dir.x > 0.0 {
                    col += 1;
                    if col == self.nx {
                        return;
                    }
                } else {
                    if col == 0 {
                        return;
                    }
                    col -= 1;
                }
                tx += dtx;
            } else {
                if ty == f64::INFINITY {
                    return;
                }
                if dir.y > 0.0 {
                    row += 1;
                    if row == self.ny {
                        return;
                    }
                } else {
                    if row == 0 {
                        return;
                    }
                    row -= 1;
                }
                ty += dty;
            }
        }
    }

    /// Calls `f(k)` for every shape listed in a cell under the square of half-side `r`
    /// about `p` (a shape may come more than once).
    #[inline]
    pub(crate) fn for_near(&self, p: Vec2, r: f64, mut f: impl FnMut(usize)) {
        let (c0, r0, c1, r1) = self.cell_range(p - Vec2::new(r, r), p + Vec2::new(r, r));
        for row in r0..=r1 {
            for col in c0..=c1 {
                for &k in self.cell_items(col, row) {
                    f(k as usize);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Disc, Rect, shape_hit};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random discs and boxes, many centred and sized on a lattice of half the cell.
    fn shapes(rng: &mut ChaCha8Rng, n: usize) -> Vec<Shape> {
        (0..n)
            .map(|k| {
                let c = Vec2::new(
                    f64::from(rng.random_range(-16i32..=16)) * 0.25,
                    f64::from(rng.random_range(-16i32..=16)) * 0.25,
                );
                match k % 3 {
                    0 => Shape::Disc(Disc {
                        center: c,
                        radius: [0.25, 0.5, 0.1][k % 9 / 3],
                    }),
                    1 => Shape::Rect(Rect::new(c, Vec2::new(0.5, 1.0), 0.0)),
                    _ => Shape::Rect(Rect::new(
                        c,
                        Vec2::new(0.3, 2.0),
                        rng.random_range(-3.0..3.0),
                    )),
                }
            })
            .collect()
    }

    fn brute(shapes: &[Shape], p: Vec2, d: Vec2) -> f64 {
        let inv = Vec2::new(1.0 / d.x, 1.0 / d.y);
        shapes
            .iter()
            .filter_map(|s| shape_hit(s, p, d, inv))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn rays_along_cell_lines_and_from_cell_corners_match_the_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut walked = 0;
        for n in [1, 7, 40, 200] {
            let sh = shapes(&mut rng, n);
            let bounds = (Vec2::new(-5.0, -5.0), Vec2::new(5.0, 5.0));
            let g = ShapeGrid::build(&sh, 0, bounds);
            assert!(g.cells() >= n.min(MAX_CELLS_PER_AXIS * MAX_CELLS_PER_AXIS));
            // Every shape is listed in the cell of its centre.
            for (k, s) in sh.iter().enumerate() {
                let c = s.center();
                assert!(g.cell_items(g.col(c.x), g.row(c.y)).contains(&(k as u32)));
            }
            let dirs = [
                Vec2::new(1.0, 0.0),
                Vec2::new(-1.0, 0.0),
                Vec2::new(0.0, 1.0),
                Vec2::new(0.0, -1.0),
                Vec2::new(1.0, 1.0) * 0.5f64.sqrt(),
                Vec2::new(-1.0, 1.0) * 0.5f64.sqrt(),
                Vec2::from_angle(0.3),
                Vec2::from_angle(-2.0),
            ];
            for _ in 0..400 {
                // Origins on cell corners, on cell edges, or at shape centres (inside).
                let (i, j) = (rng.random_range(0..=g.nx), rng.random_range(0..=g.ny));
                let corner = g.origin + Vec2::new(i as f64, j as f64) * g.cell;
                let p = match rng.random_range(0..3) {
                    0 => corner,
                    1 => corner + Vec2::new(rng.random_range(0.0..g.cell), 0.0),
                    _ => sh[rng.random_range(0..n)].center(),
                };
                if !g.contains(p) {
                    continue;
                }
                for d in dirs {
                    let inv = Vec2::new(1.0 / d.x, 1.0 / d.y);
                    for limit in [f64::INFINITY, 1.0] {
                        let mut best = f64::INFINITY;
                        g.cast(p, d, inv, limit, &mut best, |k| {
                            shape_hit(&sh[k], p, d, inv)
                        });
                        let want = brute(&sh, p, d);
                        if want <= limit {
                            assert_eq!(best.to_bits(), want.to_bits(), "{n} shapes, {p:?} {d:?}");
                        } else {
                            assert!(best > limit, "{best} vs {want} past {limit}");
                        }
                        walked += 1;
                    }
                }
            }
        }
        assert!(walked > 10_000, "{walked}");
    }

    #[test]
    fn a_wall_spanning_many_cells_is_in_all_of_them() {
        // Ten discs give the grid its cells; a 6 m wall along y = 0 crosses many.
        let mut sh: Vec<Shape> = (0..10)
            .map(|k| {
                Shape::Disc(Disc {
                    center: Vec2::new(f64::from(k) - 4.5, 3.0),
                    radius: 0.1,
                })
            })
            .collect();
        sh.push(Shape::Rect(Rect::from_segment(
            Vec2::new(-3.0, 0.0),
            Vec2::new(3.0, 0.0),
            0.2,
        )));
        let g = ShapeGrid::build(&sh, 0, (Vec2::new(-5.0, -5.0), Vec2::new(5.0, 5.0)));
        let (c0, c1, r) = (g.col(-2.99), g.col(2.99), g.row(0.0));
        assert!(c1 > c0 + 2);
        for c in c0..=c1 {
            assert!(g.cell_items(c, r).contains(&10), "column {c}");
        }
        // A ray from below meets its lower face at y = -0.1 through any of those cells.
        let d = Vec2::new(0.0, 1.0);
        for x in [-2.5, 0.0, 2.5] {
            let mut best = f64::INFINITY;
            let p = Vec2::new(x, -2.0);
            g.cast(
                p,
                d,
                Vec2::new(f64::INFINITY, 1.0),
                f64::INFINITY,
                &mut best,
                |k| shape_hit(&sh[k], p, d, Vec2::new(f64::INFINITY, 1.0)),
            );
            assert!((best - 1.9).abs() < 1e-12, "{best}");
        }
    }

    #[test]
    fn clearance_query_lists_every_shape_within_reach() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let sh = shapes(&mut rng, 120);
        let g = ShapeGrid::build(&sh, 0, (Vec2::new(-5.0, -5.0), Vec2::new(5.0, 5.0)));
        for _ in 0..2000 {
            let p = Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
            let r = rng.random_range(0.0..1.5);
            let mut listed = vec![false; sh.len()];
            g.for_near(p, r, |k| listed[k] = true);
            for (k, s) in sh.iter().enumerate() {
                if s.signed_distance(p) <= r {
                    assert!(
                        listed[k],
                        "shape {k} at {} from {p:?}",
                        s.signed_distance(p)
                    );
                }
            }
        }
    }
}
