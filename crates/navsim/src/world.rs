//! The world of one episode: static shapes and map, the random boxes of this episode, and
//! the moving discs at the current time.

use crate::broad::ShapeGrid;
use crate::dynamic::Mover;
use crate::error::NavError;
use crate::geometry::{Rect, Shape, Vec2};
use crate::grid::OccupancyGrid;
use crate::scenario::Scenario;
use crate::table::{Columns, ShapeTable};
use rand::Rng;

/// Obstacles as they stand at one instant.
#[derive(Clone, Debug)]
pub struct World {
    /// Arena lower-left and upper-right corners.
    pub bounds: (Vec2, Vec2),
    /// Every shape: static ones (the 4 boundary walls first, when present), then this
    /// episode's random boxes, then the moving discs.
    shapes: Vec<Shape>,
    /// The same shapes as columns, row for row.
    table: ShapeTable,
    n_boundary: usize,
    n_static: usize,
    n_boxes: usize,
    movers: Vec<Mover>,
    grid: Option<OccupancyGrid>,
    broad_phase: BroadPhase,
    /// The broad phase over the interior static shapes, when [`World::broad_phase`] wants
    /// one (random boxes and moving discs, few, are always tested directly).
    shape_grid: Option<ShapeGrid>,
}

/// How ray casts and clearance queries find the shapes to test. Every choice gives the
/// same readings and clearances, bit for bit; only the time differs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BroadPhase {
    /// A uniform grid over the static shapes when there are at least
    /// [`GRID_MIN_SHAPES`] of them (not counting boundary walls), else angular culling;
    /// the LiDAR walks the grid only when those shapes number at least 2.5 per ray
    /// (clearances use it always).
    #[default]
    Auto,
    /// Angular culling only: each shape is tested against the rays in the angle it
    /// subtends (plus one ray of margin); every shape for a clearance.
    Culled,
    /// Always the uniform grid over the static shapes (angular culling for the rest).
    Grid,
    /// Every ray against every shape, no culling: the reference the others must equal.
    BruteForce,
}

impl BroadPhase {
    /// Lower-case name, as in tables and figures.
    pub fn name(self) -> &'static str {
        match self {
            BroadPhase::Auto => "auto",
            BroadPhase::Culled => "culled",
            BroadPhase::Grid => "grid",
            BroadPhase::BruteForce => "brute force",
        }
    }
}

/// Static shapes (boundary walls aside) from which [`BroadPhase::Auto`] uses the grid.
pub const GRID_MIN_SHAPES: usize = 32;

impl World {
    /// The world of a scenario at time 0, without random boxes.
    pub fn new(scenario: &Scenario) -> Self {
        let movers: Vec<Mover> = scenario
            .spec
            .dynamic
            .iter()
            .map(|d| {
                let wps = d.waypoints.iter().map(|w| Vec2::new(w[0], w[1])).collect();
                Mover::new(d.radius, wps, d.speed)
            })
            .collect();
        let mut w = World {
            bounds: scenario.bounds,
            shapes: scenario.static_shapes.clone(),
            table: ShapeTable::default(),
            n_static: scenario.static_shapes.len(),
            n_boundary: if scenario.spec.world.boundary_walls {
                4
            } else {
                0
            },
            n_boxes: 0,
            movers,
            grid: scenario.grid.clone(),
            broad_phase: BroadPhase::Auto,
            shape_grid: None,
        };
        w.shapes
            .extend(w.movers.iter().map(|m| Shape::Disc(m.disc(0.0))));
        w.table = ShapeTable::new(&w.shapes);
        w.set_broad_phase(BroadPhase::Auto);
        w
    }

    /// Chooses how ray casts and clearances find their shapes (built once here: the grid
    /// covers only the static shapes, which never change).
    pub fn set_broad_phase(&mut self, broad_phase: BroadPhase) {
        self.broad_phase = broad_phase;
        let interior = &self.shapes[self.n_boundary..self.n_static];
        let want = match broad_phase {
            BroadPhase::Auto => interior.len() >= GRID_MIN_SHAPES,
            BroadPhase::Grid => true,
            BroadPhase::Culled | BroadPhase::BruteForce => false,
        };
        self.shape_grid = want.then(|| ShapeGrid::build(interior, self.n_boundary, self.bounds));
    }

    /// How ray casts and clearances find their shapes.
    pub fn broad_phase(&self) -> BroadPhase {
        self.broad_phase
    }

    /// The broad phase over the interior static shapes, if one is in use.
    pub(crate) fn shape_grid(&self) -> Option<&ShapeGrid> {
        self.shape_grid.as_ref()
    }

    /// The shapes no grid covers: random boxes and moving discs.
    pub(crate) fn unbinned_shapes(&self) -> &[Shape] {
        &self.shapes[self.n_static..]
    }

    /// The boundary walls (none when the scenario has none).
    pub(crate) fn boundary_shapes(&self) -> &[Shape] {
        &self.shapes[..self.n_boundary]
    }

    /// The table rows of [`World::shapes`].
    pub(crate) fn all_rows(&self) -> Columns<'_> {
        self.table.rows(0..self.shapes.len())
    }

    /// The table rows of [`World::interior_shapes`].
    pub(crate) fn interior_rows(&self) -> Columns<'_> {
        self.table.rows(self.n_boundary..self.shapes.len())
    }

    /// The table rows of the boundary walls.
    pub(crate) fn boundary_rows(&self) -> Columns<'_> {
        self.table.rows(0..self.n_boundary)
    }

    /// The table rows of the random boxes and moving discs.
    pub(crate) fn unbinned_rows(&self) -> Columns<'_> {
        self.table.rows(self.n_static..self.shapes.len())
    }

    /// All obstacle shapes at the current time.
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// Whether the arena is closed by boundary walls (the first 4 shapes).
    pub fn has_boundary_walls(&self) -> bool {
        self.n_boundary > 0
    }

    /// All shapes except the boundary walls.
    pub fn interior_shapes(&self) -> &[Shape] {
        &self.shapes[self.n_boundary..]
    }

    /// The static shapes (boundary walls first).
    pub fn static_shapes(&self) -> &[Shape] {
        &self.shapes[..self.n_static]
    }

    /// This episode's random boxes.
    pub fn random_boxes(&self) -> &[Shape] {
        &self.shapes[self.n_static..self.n_static + self.n_boxes]
    }

    /// The moving discs at the current time.
    pub fn dynamic_shapes(&self) -> &[Shape] {
        &self.shapes[self.n_static + self.n_boxes..]
    }

    /// The moving obstacles.
    pub fn movers(&self) -> &[Mover] {
        &self.movers
    }

    /// The static occupancy map, if any.
    pub fn grid(&self) -> Option<&OccupancyGrid> {
        self.grid.as_ref()
    }

    /// Moves the dynamic discs to where they are `t` seconds after the episode start.
    pub fn set_time(&mut self, t: f64) {
        let first = self.n_static + self.n_boxes;
        for (k, (s, m)) in self.shapes[first..]
            .iter_mut()
            .zip(&self.movers)
            .enumerate()
        {
            let d = m.disc(t);
            *s = Shape::Disc(d);
            // Only the centre moves.
            self.table.set_center(first + k, d.center);
        }
    }

    /// Distance from `p` to the nearest obstacle surface, looking no further than `limit`
    /// (returns a value ≥ `limit` when nothing is that close; negative inside a shape).
    pub fn clearance(&self, p: Vec2, limit: f64) -> f64 {
        let mut best = limit;
        let usable = p.x.is_finite() && p.y.is_finite() && !limit.is_nan();
        match self.shape_grid.as_ref().filter(|_| usable) {
            Some(g) => {
                // Shapes in no cell under the square of half-side `limit` are farther
                // than `limit` (a shape holding `p` is in `p`'s cell), so the minimum is
                // that of all shapes.
                for s in self.boundary_shapes().iter().chain(self.unbinned_shapes()) {
                    best = best.min(s.signed_distance(p));
                }
                g.for_near(p, limit.max(0.0), |k| {
                    best = best.min(self.shapes[k].signed_distance(p));
                });
            }
            None => {
                for s in &self.shapes {
                    // A shape's distance is at least its centre's distance less its
                    // bounding radius, so one beyond `best` by a margin far above rounding
                    // cannot lower the minimum.
                    let reach = best + s.bounding_radius() + 1e-9;
                    if (s.center() - p).norm2() > reach * reach && reach > 0.0 {
                        continue;
                    }
                    best = best.min(s.signed_distance(p));
                }
            }
        }
        if let Some(g) = &self.grid {
            best = best.min(g.distance_within(p, best.max(0.0)));
        }
        best
    }

    /// Whether the robot disc of radius `r` at `p` overlaps an obstacle:
    /// `self.clearance(p, r) < r`, decided without the minimum.
    pub fn overlaps(&self, p: Vec2, r: f64) -> bool {
        // Some distance below r is what makes the clearance fall below r. Distances of
        // every shape, none skipped: a shape `clearance` skips lies farther than its
        // running minimum, which is r or already below it. The map only counts when no
        // shape did (then the clearance's limit there is r itself).
        let usable = p.x.is_finite() && p.y.is_finite() && r > 0.0;
        if self.shape_grid.is_some() || !usable {
            return self.clearance(p, r) < r;
        }
        self.all_rows().any_closer(p, r)
            || self
                .grid
                .as_ref()
                .is_some_and(|g| g.distance_within(p, r) < r)
    }

    /// Removes the random boxes.
    pub fn clear_random_boxes(&mut self) {
        self.shapes
            .drain(self.n_static..self.n_static + self.n_boxes);
        self.n_boxes = 0;
        self.table.rebuild(&self.shapes);
    }

    /// Places `count` axis-aligned square boxes of side `size` uniformly in the arena, each
    /// centre at least `clearance` from every point of `keep_clear` and not overlapping a
    /// static obstacle.
    pub fn place_random_boxes(
        &mut self,
        count: usize,
        size: f64,
        clearance: f64,
        keep_clear: &[Vec2],
        rng: &mut impl Rng,
    ) -> Result<(), NavError> {
        self.clear_random_boxes();
        let (lo, hi) = self.bounds;
        let half = size / 2.0;
        if hi.x - lo.x <= size || hi.y - lo.y <= size {
            return Err(NavError::placement(
                "random boxes",
                format!("a box of side {size} m does not fit in the arena"),
            ));
        }
        let mut boxes = Vec::with_capacity(count);
        for k in 0..count {
            let mut placed = None;
            for _ in 0..10_000 {
                let c = Vec2::new(
                    rng.random_range(lo.x + half..hi.x - half),
                    rng.random_range(lo.y + half..hi.y - half),
                );
                if keep_clear.iter().any(|q| (*q - c).norm() < clearance) {
                    continue;
                }
                let b = Rect::new(c, Vec2::new(size, size), 0.0);
                let free = self.shapes[..self.n_static]
                    .iter()
                    .all(|s| s.signed_distance(c) > b.bounding_radius())
                    && self
                        .grid
                        .as_ref()
                        .is_none_or(|g| g.distance_within(c, b.bounding_radius()).is_infinite());
                if free {
                    placed = Some(b);
                    break;
                }
            }
            let b = placed.ok_or_else(|| {
                NavError::placement(
                    format!("random box {k}"),
                    "found no free place in 10000 tries (arena too full?)",
                )
            })?;
            boxes.push(Shape::Rect(b));
        }
        self.n_boxes = boxes.len();
        let at = self.n_static;
        self.shapes.splice(at..at, boxes);
        self.table.rebuild(&self.shapes);
        Ok(())
    }
}
