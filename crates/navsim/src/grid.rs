//! Occupancy grids: exact ray casts through square cells and distance queries.

use crate::geometry::Vec2;

/// A grid of square cells, `true` where occupied. Row 0 is the bottom row (lowest y).
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyGrid {
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Cell side (m).
    pub resolution: f64,
    /// World position of the lower-left corner of cell (0, 0).
    pub origin: Vec2,
    cells: Vec<bool>,
}

impl OccupancyGrid {
    /// A grid from row-major cells, bottom row first.
    pub fn new(
        width: usize,
        height: usize,
        resolution: f64,
        origin: Vec2,
        cells: Vec<bool>,
    ) -> Self {
        assert_eq!(cells.len(), width * height, "grid cell count");
        Self {
            width,
            height,
            resolution,
            origin,
            cells,
        }
    }

    /// Whether cell (`col`, `row`) is occupied; cells outside the grid are free.
    pub fn occupied(&self, col: i64, row: i64) -> bool {
        col >= 0
            && row >= 0
            && (col as usize) < self.width
            && (row as usize) < self.height
            && self.cells[row as usize * self.width + col as usize]
    }

    /// Number of occupied cells.
    pub fn occupied_count(&self) -> usize {
        self.cells.iter().filter(|&&c| c).count()
    }

    /// World extent `(min, max)` of the grid.
    pub fn extent(&self) -> (Vec2, Vec2) {
        let size = Vec2::new(self.width as f64, self.height as f64) * self.resolution;
        (self.origin, self.origin + size)
    }

    /// Lower-left corner of a cell.
    pub fn cell_corner(&self, col: usize, row: usize) -> Vec2 {
        self.origin + Vec2::new(col as f64, row as f64) * self.resolution
    }

    fn cell_of(&self, p: Vec2) -> (i64, i64) {
        let q = (p - self.origin) * (1.0 / self.resolution);
        (q.x.floor() as i64, q.y.floor() as i64)
    }

    /// Distance along `origin + t·dir` to the first occupied cell's boundary, up to `max_t`.
    /// Walks the cells the ray crosses in order (Amanatides–Woo), so the result is the exact
    /// distance to the square cell that is hit.
    pub fn ray_distance(&self, origin: Vec2, dir: Vec2, max_t: f64) -> Option<f64> {
        let (mut col, mut row) = self.cell_of(origin);
        if self.occupied(col, row) {
            return Some(0.0);
        }
        let res = self.resolution;
        let step = |d: f64| if d > 0.0 { 1 } else { -1 };
        let (sx, sy) = (step(dir.x), step(dir.y));
        let next_boundary = |c: i64, s: i64, o: f64, d: f64, base: f64| -> (f64, f64) {
            if d == 0.0 {
                return (f64::INFINITY, f64::INFINITY);
            }
            let edge = base + (c + if s > 0 { 1 } else { 0 }) as f64 * res;
            ((edge - o) / d, res / d.abs())
        };
        let (mut tx, dtx) = next_boundary(col, sx, origin.x, dir.x, self.origin.x);
        let (mut ty, dty) = next_boundary(row, sy, origin.y, dir.y, self.origin.y);
        let (cols, rows) = (self.width as i64, self.height as i64);
        loop {
            let t = tx.min(ty);
            if t > max_t {
                return None;
            }
            if tx < ty {
                col += sx;
                tx += dtx;
            } else {
                row += sy;
                ty += dty;
            }
            // Once outside the grid and moving away from it, nothing more can be hit.
            let gone = (col < 0 && sx < 0)
                || (col >= cols && sx > 0)
                || (row < 0 && sy < 0)
                || (row >= rows && sy > 0);
            if gone {
                return None;
            }
            if self.occupied(col, row) {
                return Some(t);
            }
        }
    }

    /// Distance from `p` to the nearest occupied cell, searching only within `radius`
    /// (returns `f64::INFINITY` when none is that close; 0 inside an occupied cell).
    pub fn distance_within(&self, p: Vec2, radius: f64) -> f64 {
        let (c0, r0) = self.cell_of(p - Vec2::new(radius, radius));
        let (c1, r1) = self.cell_of(p + Vec2::new(radius, radius));
        let (c0, r0) = (c0.max(0), r0.max(0));
        let (c1, r1) = (
            c1.min(self.width as i64 - 1),
            r1.min(self.height as i64 - 1),
        );
        let mut best = f64::INFINITY;
        for row in r0..=r1 {
            for col in c0..=c1 {
                if !self.occupied(col, row) {
                    continue;
                }
                let lo = self.cell_corner(col as usize, row as usize);
                let dx = (lo.x - p.x).max(p.x - lo.x - self.resolution).max(0.0);
                let dy = (lo.y - p.y).max(p.y - lo.y - self.resolution).max(0.0);
                let d = dx.hypot(dy);
                if d < best {
                    best = d;
                }
            }
        }
        if best <= radius { best } else { f64::INFINITY }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_cell() -> OccupancyGrid {
        // 10 × 10 cells of 0.1 m from (0, 0); cell (7, 2) occupied.
        let mut cells = vec![false; 100];
        cells[2 * 10 + 7] = true;
        OccupancyGrid::new(10, 10, 0.1, Vec2::new(0.0, 0.0), cells)
    }

    #[test]
    fn ray_hits_cell_face() {
        let g = one_cell();
        // From (0.05, 0.25) along +x the ray meets the cell's left face at x = 0.7.
        let t = g
            .ray_distance(Vec2::new(0.05, 0.25), Vec2::new(1.0, 0.0), 10.0)
            .unwrap();
        assert!((t - 0.65).abs() < 1e-12, "{t}");
        // Along +y from below the cell: bottom face at y = 0.2.
        let t = g
            .ray_distance(Vec2::new(0.75, 0.01), Vec2::new(0.0, 1.0), 10.0)
            .unwrap();
        assert!((t - 0.19).abs() < 1e-12, "{t}");
        // Diagonal: from (0.45, -0.05) at 45° reaches x = 0.7 at y = 0.2, the cell's corner.
        let d = Vec2::new(1.0, 1.0) * (0.5f64.sqrt());
        let t = g.ray_distance(Vec2::new(0.45, -0.05), d, 10.0).unwrap();
        assert!((t - 0.25 * 2f64.sqrt()).abs() < 1e-9, "{t}");
        assert!(
            g.ray_distance(Vec2::new(0.05, 0.25), Vec2::new(-1.0, 0.0), 10.0)
                .is_none()
        );
        assert!(
            g.ray_distance(Vec2::new(0.05, 0.25), Vec2::new(1.0, 0.0), 0.5)
                .is_none()
        );
    }

    #[test]
    fn distance_to_cell() {
        let g = one_cell();
        assert!((g.distance_within(Vec2::new(0.75, 0.5), 1.0) - 0.2).abs() < 1e-12);
        assert_eq!(g.distance_within(Vec2::new(0.75, 0.25), 1.0), 0.0);
        assert_eq!(g.distance_within(Vec2::new(0.75, 0.9), 0.1), f64::INFINITY);
    }
}
