//! Scenario files (TOML): the arena, its obstacles, the robot, the LiDAR and the episode.
//!
//! Unknown keys are errors that name the key; every value is checked for range, and the
//! error names the file and the key (`obstacles[2].size: must be > 0`).

use crate::error::NavError;
use crate::geometry::{Disc, Rect, Shape, Vec2};
use crate::grid::OccupancyGrid;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `[world]`: the arena spans `[-width/2, width/2] × [-height/2, height/2]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Arena width (m); with a `map` and no width, the map's extent is the arena.
    pub width: Option<f64>,
    /// Arena height (m).
    pub height: Option<f64>,
    /// Walls whose inner faces lie on the arena's edges.
    #[serde(default = "yes")]
    pub boundary_walls: bool,
    /// A ROS `map_server` YAML file (relative to the scenario file) for the static world.
    pub map: Option<PathBuf>,
}

/// A static obstacle.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ObstacleSpec {
    /// A rectangle of `size` centred at `center`, rotated by `angle` radians.
    Box {
        /// Centre (m).
        center: [f64; 2],
        /// Width and height (m).
        size: [f64; 2],
        /// Rotation (rad, counter-clockwise).
        #[serde(default)]
        angle: f64,
    },
    /// A disc.
    Disc {
        /// Centre (m).
        center: [f64; 2],
        /// Radius (m).
        radius: f64,
    },
    /// The rectangle of width `thickness` centred on the segment `from`–`to`.
    Wall {
        /// One end of the wall's centre line (m).
        from: [f64; 2],
        /// The other end (m).
        to: [f64; 2],
        /// Wall thickness (m).
        thickness: f64,
    },
}

/// `[random_boxes]`: square boxes re-placed every episode, clear of start and goal.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RandomBoxesSpec {
    /// How many boxes.
    #[serde(default = "default_box_count")]
    pub count: usize,
    /// Side of each box (m).
    #[serde(default = "default_box_size")]
    pub size: f64,
    /// Least distance from a box centre to the start and to the goal (m).
    #[serde(default = "default_box_clearance")]
    pub clearance: f64,
}

/// `[[dynamic]]`: a disc moving along looping waypoints at constant speed.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DynamicSpec {
    /// Radius (m).
    pub radius: f64,
    /// Waypoints (m); the path goes through them in order and back to the first.
    pub waypoints: Vec<[f64; 2]>,
    /// Speed along the path (m/s).
    #[serde(default = "default_dynamic_speed")]
    pub speed: f64,
}

/// `[robot]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSpec {
    /// Robot disc radius (m), used for the overlap part of collision.
    pub radius: f64,
    /// Control period (s).
    pub dt: f64,
    /// A LiDAR reading below this is a collision (m).
    pub collision_distance: f64,
    /// Distance to the goal below this is success (m).
    pub goal_tolerance: f64,
    /// Control periods between a command and its effect: the robot applies the action it was
    /// given this many steps earlier (standing still until the first one arrives). 0, the
    /// default, applies it at once.
    #[serde(skip_serializing_if = "is_zero_usize")]
    pub action_delay: usize,
}

/// `[lidar]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct LidarSpec {
    /// Number of rays.
    pub rays: usize,
    /// Field of view (degrees), centred on the heading.
    pub fov_deg: f64,
    /// Readings are clipped to at least this (m).
    pub range_min: f64,
    /// Readings are clipped to at most this; nothing hit reads this (m).
    pub range_max: f64,
    /// Sectors (each the minimum of `rays / sectors` consecutive rays).
    pub sectors: usize,
    /// Gaussian noise added to each reading before clipping (m).
    pub noise_std: f64,
    /// Probability that a ray returns no echo and reads `range_max`, drawn per ray and scan
    /// (dark or glossy surfaces, rain). 0, the default, drops nothing. Like the noise, it
    /// reaches the collision test by reading, not the one by overlap.
    #[serde(skip_serializing_if = "is_zero_f64")]
    pub dropout: f64,
}

fn is_zero_usize(v: &usize) -> bool {
    *v == 0
}
fn is_zero_f64(v: &f64) -> bool {
    *v == 0.0
}

/// `[episode]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodeSpec {
    /// Steps after which an episode is truncated (not terminal).
    pub max_steps: usize,
    /// Least clearance of a sampled start from every obstacle (m).
    pub start_clearance: f64,
    /// Least clearance of a sampled goal from every obstacle (m).
    pub goal_clearance: f64,
    /// Least start–goal distance of a sampled goal (m).
    pub min_goal_distance: f64,
}

/// `[task]`: a fixed episode (start, goal, seed for the random boxes).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Start pose `[x, y, yaw]` (m, m, rad).
    pub start: [f64; 3],
    /// Goal `[x, y]` (m).
    pub goal: [f64; 2],
    /// Seed for the random boxes of this task.
    #[serde(default)]
    pub seed: u64,
}

/// A whole scenario file, as written.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// `[world]`.
    pub world: WorldSpec,
    /// `[[obstacles]]`.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// `[random_boxes]`.
    pub random_boxes: Option<RandomBoxesSpec>,
    /// `[[dynamic]]`.
    #[serde(default)]
    pub dynamic: Vec<DynamicSpec>,
    /// `[robot]`.
    #[serde(default)]
    pub robot: RobotSpec,
    /// `[lidar]`.
    #[serde(default)]
    pub lidar: LidarSpec,
    /// `[episode]`.
    #[serde(default)]
    pub episode: EpisodeSpec,
    /// `[task]`.
    pub task: Option<TaskSpec>,
}

fn yes() -> bool {
    true
}
fn default_box_count() -> usize {
    4
}
fn default_box_size() -> f64 {
    0.6
}
fn default_box_clearance() -> f64 {
    1.5
}
fn default_dynamic_speed() -> f64 {
    0.3
}

impl Default for RobotSpec {
    fn default() -> Self {
        Self {
            radius: 0.2,
            dt: 0.1,
            collision_distance: 0.35,
            goal_tolerance: 0.3,
            action_delay: 0,
        }
    }
}
impl Default for LidarSpec {
    fn default() -> Self {
        Self {
            rays: 180,
            fov_deg: 180.0,
            range_min: 0.1,
            range_max: 10.0,
            sectors: 20,
            noise_std: 0.0,
            dropout: 0.0,
        }
    }
}
impl Default for EpisodeSpec {
    fn default() -> Self {
        Self {
            max_steps: 500,
            start_clearance: 0.6,
            goal_clearance: 0.5,
            min_goal_distance: 1.0,
        }
    }
}

/// A validated scenario, ready to build a world from.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The file it came from (for messages), or `<inline>`.
    pub source: String,
    /// The spec as written (defaults filled in).
    pub spec: ScenarioSpec,
    /// Arena lower-left and upper-right corners.
    pub bounds: (Vec2, Vec2),
    /// Static shapes: boundary walls first, then the `[[obstacles]]` in file order.
    pub static_shapes: Vec<Shape>,
    /// The static occupancy map, when `[world] map` is given.
    pub grid: Option<OccupancyGrid>,
}

/// Thickness given to boundary walls outside the arena; only their inner faces matter.
const BOUNDARY_THICKNESS: f64 = 0.5;

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, NavError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        // Bounded: `--scenario /dev/zero` is an error, not an endless read.
        let text = limits::read_to_string(path).map_err(|e| NavError::Io {
            file: file.clone(),
            source: e.into(),
        })?;
        Self::from_toml(&text, &file, path.parent())
    }

    /// Parses and validates scenario TOML; `file` names it in messages, `base_dir` resolves
    /// a relative `map` path.
    pub fn from_toml(text: &str, file: &str, base_dir: Option<&Path>) -> Result<Self, NavError> {
        let spec: ScenarioSpec = toml::from_str(text).map_err(|e| {
            let key = e
                .message()
                .split('`')
                .nth(1)
                .map(|k| k.to_string())
                .unwrap_or_else(|| "syntax".into());
            let key = if e.message().contains("unknown") || e.message().contains("missing") {
                key
            } else {
                "syntax".into()
            };
            NavError::invalid(file, key, e.to_string().trim_end().replace('\n', " | "))
        })?;
        Self::from_spec(spec, file, base_dir)
    }

    /// Validates a spec built in code.
    pub fn from_spec(
        spec: ScenarioSpec,
        file: &str,
        base_dir: Option<&Path>,
    ) -> Result<Self, NavError> {
        let err = |key: &str, msg: String| NavError::invalid(file, key, msg);
        let positive = |key: &str, v: f64| -> Result<(), NavError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(err(key, format!("must be a finite number > 0 (got {v})")))
            }
        };
        let non_negative = |key: &str, v: f64| -> Result<(), NavError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(err(key, format!("must be a finite number ≥ 0 (got {v})")))
            }
        };
        let finite2 = |key: &str, v: [f64; 2]| -> Result<Vec2, NavError> {
            if v.iter().all(|x| x.is_finite()) {
                Ok(Vec2::new(v[0], v[1]))
            } else {
                Err(err(key, format!("must be finite (got {v:?})")))
            }
        };

        let grid = match &spec.world.map {
            Some(m) => {
                let p = base_dir.map(|d| d.join(m)).unwrap_or_else(|| m.clone());
                Some(crate::map::load_ros_map(&p).map_err(|e| err("world.map", e.to_string()))?)
            }
            None => None,
        };
        let bounds = match (spec.world.width, spec.world.height, &grid) {
            (Some(w), Some(h), _) => {
                positive("world.width", w)?;
                positive("world.height", h)?;
                (Vec2::new(-w / 2.0, -h / 2.0), Vec2::new(w / 2.0, h / 2.0))
            }
            (None, None, Some(g)) => g.extent(),
            (None, _, None) => {
                return Err(err(
                    "world.width",
                    "is required (m, > 0) unless world.map is given".into(),
                ));
            }
            (_, None, None) => {
                return Err(err(
                    "world.height",
                    "is required (m, > 0) unless world.map is given".into(),
                ));
            }
            _ => {
                return Err(err(
                    "world.width",
                    "give both world.width and world.height, or neither with a map".into(),
                ));
            }
        };

        let mut static_shapes = Vec::new();
        if spec.world.boundary_walls {
            let (lo, hi) = bounds;
            let t = BOUNDARY_THICKNESS;
            let (w, h) = (hi.x - lo.x, hi.y - lo.y);
            let cx = (lo.x + hi.x) / 2.0;
            let cy = (lo.y + hi.y) / 2.0;
            for (c, s) in [
                (Vec2::new(cx, lo.y - t / 2.0), Vec2::new(w + 2.0 * t, t)),
                (Vec2::new(cx, hi.y + t / 2.0), Vec2::new(w + 2.0 * t, t)),
                (Vec2::new(lo.x - t / 2.0, cy), Vec2::new(t, h + 2.0 * t)),
                (Vec2::new(hi.x + t / 2.0, cy), Vec2::new(t, h + 2.0 * t)),
            ] {
                static_shapes.push(Shape::Rect(Rect::new(c, s, 0.0)));
            }
        }
        for (i, o) in spec.obstacles.iter().enumerate() {
            let k = |f: &str| format!("obstacles[{i}].{f}");
            let shape = match *o {
                ObstacleSpec::Box {
                    center,
                    size,
                    angle,
                } => {
                    let c = finite2(&k("center"), center)?;
                    if !size.iter().all(|s| s.is_finite() && *s > 0.0) {
                        return Err(err(
                            &k("size"),
                            format!("both sides must be > 0 (got {size:?})"),
                        ));
                    }
                    if !angle.is_finite() {
                        return Err(err(
                            &k("angle"),
                            format!("must be finite radians (got {angle})"),
                        ));
                    }
                    Shape::Rect(Rect::new(c, Vec2::new(size[0], size[1]), angle))
                }
                ObstacleSpec::Disc { center, radius } => {
                    let c = finite2(&k("center"), center)?;
                    positive(&k("radius"), radius)?;
                    Shape::Disc(Disc { center: c, radius })
                }
                ObstacleSpec::Wall {
                    from,
                    to,
                    thickness,
                } => {
                    let a = finite2(&k("from"), from)?;
                    let b = finite2(&k("to"), to)?;
                    positive(&k("thickness"), thickness)?;
                    if (b - a).norm() <= 0.0 {
                        return Err(err(
                            &k("to"),
                            "must differ from `from` (a wall needs a length > 0)".into(),
                        ));
                    }
                    Shape::Rect(Rect::from_segment(a, b, thickness))
                }
            };
            static_shapes.push(shape);
        }
        if let Some(rb) = &spec.random_boxes {
            positive("random_boxes.size", rb.size)?;
            non_negative("random_boxes.clearance", rb.clearance)?;
            if rb.count > 1000 {
                return Err(err(
                    "random_boxes.count",
                    format!("must be at most 1000 (got {})", rb.count),
                ));
            }
        }
        for (i, d) in spec.dynamic.iter().enumerate() {
            positive(&format!("dynamic[{i}].radius"), d.radius)?;
            non_negative(&format!("dynamic[{i}].speed"), d.speed)?;
            if d.waypoints.is_empty() {
                return Err(err(
                    &format!("dynamic[{i}].waypoints"),
                    "needs at least one waypoint [x, y]".into(),
                ));
            }
            for (j, w) in d.waypoints.iter().enumerate() {
                finite2(&format!("dynamic[{i}].waypoints[{j}]"), *w)?;
            }
        }
        let r = &spec.robot;
        positive("robot.radius", r.radius)?;
        positive("robot.dt", r.dt)?;
        positive("robot.collision_distance", r.collision_distance)?;
        positive("robot.goal_tolerance", r.goal_tolerance)?;
        let l = &spec.lidar;
        if l.rays == 0 {
            return Err(err("lidar.rays", "must be ≥ 1".into()));
        }
        limits::RAYS
            .check(l.rays as u64)
            .map_err(|e| err("lidar.rays", e.to_string()))?;
        if l.sectors == 0 || !l.rays.is_multiple_of(l.sectors) {
            return Err(err(
                "lidar.sectors",
                format!(
                    "must be ≥ 1 and divide lidar.rays = {} (got {})",
                    l.rays, l.sectors
                ),
            ));
        }
        if !(l.fov_deg.is_finite() && l.fov_deg > 0.0 && l.fov_deg <= 360.0) {
            return Err(err(
                "lidar.fov_deg",
                format!("must lie in (0, 360] degrees (got {})", l.fov_deg),
            ));
        }
        non_negative("lidar.range_min", l.range_min)?;
        positive("lidar.range_max", l.range_max)?;
        if l.range_min >= l.range_max {
            return Err(err(
                "lidar.range_min",
                format!(
                    "must be below lidar.range_max = {} (got {})",
                    l.range_max, l.range_min
                ),
            ));
        }
        if r.collision_distance >= l.range_max {
            // Every reading is ≤ range_max, so every step would end in a collision.
            return Err(err(
                "robot.collision_distance",
                format!(
                    "must be below lidar.range_max = {} (got {})",
                    l.range_max, r.collision_distance
                ),
            ));
        }
        non_negative("lidar.noise_std", l.noise_std)?;
        if !(0.0..1.0).contains(&l.dropout) {
            return Err(err(
                "lidar.dropout",
                format!("must be a probability in [0, 1) (got {})", l.dropout),
            ));
        }
        limits::ACTION_DELAY
            .check(r.action_delay as u64)
            .map_err(|e| err("robot.action_delay", e.to_string()))?;
        let e = &spec.episode;
        if e.max_steps == 0 {
            return Err(err("episode.max_steps", "must be ≥ 1".into()));
        }
        limits::EPISODE_STEPS
            .check(e.max_steps as u64)
            .map_err(|e| err("episode.max_steps", e.to_string()))?;
        non_negative("episode.start_clearance", e.start_clearance)?;
        non_negative("episode.goal_clearance", e.goal_clearance)?;
        non_negative("episode.min_goal_distance", e.min_goal_distance)?;

        let scenario = Scenario {
            source: file.to_string(),
            spec,
            bounds,
            static_shapes,
            grid,
        };
        if let Some(t) = &scenario.spec.task {
            let start = Vec2::new(t.start[0], t.start[1]);
            if !t.start[2].is_finite() {
                return Err(err("task.start", "yaw must be finite".into()));
            }
            scenario
                .check_point("task.start", start)
                .map_err(|e| err("task.start", e))?;
            scenario
                .check_point("task.goal", Vec2::new(t.goal[0], t.goal[1]))
                .map_err(|e| err("task.goal", e))?;
        }
        Ok(scenario)
    }

    /// Whether `p` lies inside the arena.
    pub fn in_arena(&self, p: Vec2) -> bool {
        let (lo, hi) = self.bounds;
        p.x.is_finite()
            && p.y.is_finite()
            && p.x >= lo.x
            && p.x <= hi.x
            && p.y >= lo.y
            && p.y <= hi.y
    }

    /// Checks that a caller-given point is inside the arena and not inside a static obstacle.
    pub fn check_point(&self, what: &str, p: Vec2) -> Result<(), String> {
        let (lo, hi) = self.bounds;
        if !self.in_arena(p) {
            return Err(format!(
                "{what} ({}, {}) lies outside the arena [{}, {}] × [{}, {}]",
                p.x, p.y, lo.x, hi.x, lo.y, hi.y
            ));
        }
        if let Some(i) = self
            .static_shapes
            .iter()
            .position(|s| s.signed_distance(p) < 0.0)
        {
            return Err(format!(
                "{what} ({}, {}) lies inside static obstacle {i}",
                p.x, p.y
            ));
        }
        if self
            .grid
            .as_ref()
            .is_some_and(|g| g.distance_within(p, 0.0) == 0.0)
        {
            return Err(format!(
                "{what} ({}, {}) lies in an occupied map cell",
                p.x, p.y
            ));
        }
        Ok(())
    }
}
