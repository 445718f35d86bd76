//! The world of one episode: static shapes and map, the random boxes of this episode, and
//! the moving discs at the current time.

use crate::dynamic::Mover;
use crate::error::NavError;
use crate::geometry::{Rect, Shape, Vec2};
use crate::grid::OccupancyGrid;
use crate::scenario::Scenario;
use rand::Rng;

/// Obstacles as they stand at one instant.
#[derive(Clone, Debug)]
pub struct World {
    /// Arena lower-left and upper-right corners.
    pub bounds: (Vec2, Vec2),
    /// Every shape: static ones (the 4 boundary walls first, when present), then this
    /// episode's random boxes, then the moving discs.
    shapes: Vec<Shape>,
    n_boundary: usize,
    n_static: usize,
    n_boxes: usize,
    movers: Vec<Mover>,
    grid: Option<OccupancyGrid>,
}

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
            n_static: scenario.static_shapes.len(),
            n_boundary: if scenario.spec.world.boundary_walls {
                4
            } else {
                0
            },
            n_boxes: 0,
            movers,
            grid: scenario.grid.clone(),
        };
        w.shapes
            .extend(w.movers.iter().map(|m| Shape::Disc(m.disc(0.0))));
        w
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
        for (s, m) in self.shapes[first..].iter_mut().zip(&self.movers) {
            *s = Shape::Disc(m.disc(t));
        }
    }

    /// Distance from `p` to the nearest obstacle surface, looking no further than `limit`
    /// (returns a value ≥ `limit` when nothing is that close; negative inside a shape).
    pub fn clearance(&self, p: Vec2, limit: f64) -> f64 {
        let mut best = limit;
        for s in &self.shapes {
            best = best.min(s.signed_distance(p));
        }
        if let Some(g) = &self.grid {
            best = best.min(g.distance_within(p, best.max(0.0)));
        }
        best
    }

    /// Removes the random boxes.
    pub fn clear_random_boxes(&mut self) {
        self.shapes
            .drain(self.n_static..self.n_static + self.n_boxes);
        self.n_boxes = 0;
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
        Ok(())
    }
}
