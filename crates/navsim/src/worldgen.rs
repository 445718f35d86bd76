//! Generated training worlds, and a weighted mix of worlds to draw training episodes from.
//!
//! Three generators, each a function of an RNG alone (so a training run is reproducible):
//! - [`WorldKind::Rooms`]: a hall of 8–12 m × 6–10 m split by 1–3 walls, each with one
//!   doorway 1.0–1.8 m wide at a random place, and 2 random boxes per episode.
//! - [`WorldKind::Clutter`]: a cellular-automaton obstacle field in a 4.5 m corridor, made
//!   the way [`crate::barn`] makes its benchmark worlds but drawn from the training RNG (a
//!   separate ChaCha key, never `(suite seed, index)`), so no held-out suite world is trained
//!   on. Robot radius 0.2 m, collision distance 0.25 m as in the benchmark.
//! - [`WorldKind::Corridor`]: a serpentine: 2–4 walls across a 10–14 m × 6–9 m hall, attached
//!   alternately to the top and the bottom, each leaving a 1.0–1.8 m gap at its free end.
//!
//! [`WorldMix`] holds weighted entries (a scenario file or a generator) and draws each
//! episode's world with its own RNG. Episodes in generated worlds are kept only when the
//! goal is reachable (a planned path at the collision distance), since a generated doorway
//! can be blocked by a random box or a goal drawn in a closed pocket of clutter.

use crate::barn::{self, Field};
use crate::env::Env;
use crate::error::NavError;
use crate::geometry::Vec2;
use crate::planning;
use crate::scenario::{
    EpisodeSpec, LidarSpec, ObstacleSpec, RandomBoxesSpec, RobotSpec, Scenario, ScenarioSpec,
    WorldSpec,
};
use crate::world::World;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A world generator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WorldKind {
    /// Rooms joined by doorways.
    Rooms,
    /// A BARN-style cluttered corridor (training draws, not a benchmark suite's).
    Clutter,
    /// A serpentine corridor.
    Corridor,
}

impl WorldKind {
    /// Every kind, with its config name.
    pub const ALL: [(&'static str, WorldKind); 3] = [
        ("rooms", WorldKind::Rooms),
        ("clutter", WorldKind::Clutter),
        ("corridor", WorldKind::Corridor),
    ];

    /// The kind of a config name.
    pub fn from_name(name: &str) -> Option<WorldKind> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, k)| *k)
    }

    /// The config name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, k)| *k == self)
            .map(|(n, _)| *n)
            .expect("every kind is listed")
    }

    /// A world of this kind drawn from `rng`.
    pub fn generate(self, rng: &mut impl Rng) -> ScenarioSpec {
        match self {
            WorldKind::Rooms => rooms(rng),
            WorldKind::Clutter => clutter(rng),
            WorldKind::Corridor => corridor(rng),
        }
    }
}

const WALL: f64 = 0.15;

fn closed_hall(width: f64, height: f64) -> ScenarioSpec {
    ScenarioSpec {
        world: WorldSpec {
            width: Some(width),
            height: Some(height),
            boundary_walls: true,
            map: None,
        },
        obstacles: Vec::new(),
        random_boxes: None,
        dynamic: Vec::new(),
        robot: RobotSpec::default(),
        lidar: LidarSpec::default(),
        episode: EpisodeSpec::default(),
        task: None,
    }
}

/// A wall along one axis from `a` to `b` at `at`, with a gap `[g0, g1]` (clipped to the
/// wall); `vertical` walls run along y at x = `at`.
fn wall_with_gap(vertical: bool, at: f64, a: f64, b: f64, g0: f64, g1: f64) -> Vec<ObstacleSpec> {
    let seg = |from: f64, to: f64| {
        let (p, q) = if vertical {
            ([at, from], [at, to])
        } else {
            ([from, at], [to, at])
        };
        ObstacleSpec::Wall {
            from: p,
            to: q,
            thickness: WALL,
        }
    };
    let mut out = Vec::new();
    if g0 - a > 0.05 {
        out.push(seg(a, g0));
    }
    if b - g1 > 0.05 {
        out.push(seg(g1, b));
    }
    out
}

fn rooms(rng: &mut impl Rng) -> ScenarioSpec {
    let w = rng.random_range(8.0..=12.0);
    let h = rng.random_range(6.0..=10.0);
    let mut spec = closed_hall(w, h);
    let walls = rng.random_range(1..=3usize);
    // Cross walls split the long side into `walls + 1` rooms of at least 2 m.
    let (long, short, vertical) = if w >= h { (w, h, true) } else { (h, w, false) };
    for k in 0..walls {
        let slot = long / (walls + 1) as f64;
        let at = -long / 2.0 + slot * (k as f64 + 1.0) + rng.random_range(-0.2..=0.2) * slot;
        let door = rng.random_range(1.0..=1.8);
        let d0 = rng.random_range(-short / 2.0 + 0.3..=short / 2.0 - 0.3 - door);
        spec.obstacles.extend(wall_with_gap(
            vertical,
            at,
            -short / 2.0,
            short / 2.0,
            d0,
            d0 + door,
        ));
    }
    spec.random_boxes = Some(RandomBoxesSpec {
        count: 2,
        size: 0.5,
        clearance: 1.5,
    });
    spec
}

fn corridor(rng: &mut impl Rng) -> ScenarioSpec {
    let w = rng.random_range(10.0..=14.0);
    let h = rng.random_range(6.0..=9.0);
    let mut spec = closed_hall(w, h);
    let walls = rng.random_range(2..=4usize);
    let from_top = rng.random_bool(0.5);
    for k in 0..walls {
        let at = -w / 2.0 + w * (k as f64 + 1.0) / (walls + 1) as f64;
        let gap = rng.random_range(1.0..=1.8);
        let (g0, g1) = if (k % 2 == 0) == from_top {
            (-h / 2.0, -h / 2.0 + gap)
        } else {
            (h / 2.0 - gap, h / 2.0)
        };
        spec.obstacles
            .extend(wall_with_gap(true, at, -h / 2.0, h / 2.0, g0, g1));
    }
    spec
}

fn clutter(rng: &mut impl Rng) -> ScenarioSpec {
    let params = barn::BarnParams::default();
    let start = Vec2::new(barn::START[0], barn::START[1]);
    let goal = Vec2::new(barn::GOAL[0], barn::GOAL[1]);
    let inflation = params.collision_distance.max(0.2);
    let mut spec = None;
    for _ in 0..params.max_tries {
        let fill = rng.random_range(params.fill.0..=params.fill.1);
        let iterations = rng.random_range(params.iterations.0..=params.iterations.1);
        let mut field = Field::random(rng, fill);
        for _ in 0..iterations {
            field = field.smooth();
        }
        let s = barn::scenario_spec(&field, params.collision_distance, 0);
        let scenario = Scenario::from_spec(s.clone(), "<clutter>", None)
            .expect("a generated field is a valid scenario");
        let passable =
            planning::shortest_path_length(&World::new(&scenario), start, goal, inflation, 0.1)
                .is_ok();
        spec = Some(s);
        if passable {
            break;
        }
    }
    let mut s = spec.expect("max_tries ≥ 1");
    // Training samples its own starts and goals; the training goal tolerance applies.
    s.task = None;
    s.robot.goal_tolerance = RobotSpec::default().goal_tolerance;
    s
}

/// Where one entry of a mix takes its worlds from.
#[derive(Clone, Debug)]
pub enum WorldSource {
    /// A scenario file, loaded once (its random boxes are re-placed every episode).
    Scenario(Box<Scenario>),
    /// A generator: a new world every episode.
    Generated(WorldKind),
}

/// Sensor and robot settings a training run imposes on every world it draws, whatever the
/// world's own file says (unset: as written). The levers of robustness training: noisy and
/// dropped LiDAR rays, late commands.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WorldOverrides {
    /// Replaces `lidar.noise_std` (m).
    pub lidar_noise_std: Option<f64>,
    /// Replaces `lidar.dropout` (probability per ray).
    pub lidar_dropout: Option<f64>,
    /// Replaces `robot.action_delay` (control periods).
    pub action_delay: Option<usize>,
}

impl WorldOverrides {
    /// Checks the values as a scenario file's would be checked; errors name the key.
    pub fn validate(&self) -> Result<(), NavError> {
        let bad = |key: &str, why: String| Err(NavError::invalid("<training overrides>", key, why));
        if let Some(n) = self
            .lidar_noise_std
            .filter(|n| !(n.is_finite() && *n >= 0.0))
        {
            return bad(
                "lidar_noise_std",
                format!("must be a finite number ≥ 0 (got {n})"),
            );
        }
        if let Some(p) = self.lidar_dropout.filter(|p| !(0.0..1.0).contains(p)) {
            return bad(
                "lidar_dropout",
                format!("must be a probability in [0, 1) (got {p})"),
            );
        }
        if let Some(k) = self.action_delay
            && let Err(e) = limits::ACTION_DELAY.check(k as u64)
        {
            return bad("action_delay", e.to_string());
        }
        Ok(())
    }

    /// Writes the set values into `scenario`.
    pub fn apply(&self, scenario: &mut Scenario) {
        if let Some(n) = self.lidar_noise_std {
            scenario.spec.lidar.noise_std = n;
        }
        if let Some(p) = self.lidar_dropout {
            scenario.spec.lidar.dropout = p;
        }
        if let Some(k) = self.action_delay {
            scenario.spec.robot.action_delay = k;
        }
    }
}

/// A weighted mix of worlds; each training episode draws its world from it.
#[derive(Clone, Debug)]
pub struct WorldMix {
    sources: Vec<WorldSource>,
    cumulative: Vec<f64>,
    overrides: WorldOverrides,
    /// Earlier scans in each observation ([`Env::set_history`]).
    history: usize,
    rng: ChaCha8Rng,
}

/// An episode drawn from a [`WorldMix`]: its environment, reset and ready to step.
#[derive(Debug)]
pub struct MixEpisode {
    /// Which entry of the mix it came from.
    pub entry: usize,
    /// The environment (already reset).
    pub env: Env,
}

/// Tries at drawing a reachable goal in a generated world before a fresh world is drawn.
const REACH_TRIES: usize = 20;
/// Generated worlds tried before giving up.
const WORLD_TRIES: usize = 100;
/// ChaCha stream of a mix: far above the benchmark suites' streams (their world indices,
/// `u32`), so a mix never replays a suite's draws even with the suite's seed.
const MIX_STREAM: u64 = 0x6d69_7800_0000_0000;
/// Planning grid of the reachability check (m).
const REACH_RESOLUTION: f64 = 0.1;

impl WorldMix {
    /// A mix of `(source, weight)` entries drawn with `seed`; `overrides` are applied to
    /// every world drawn.
    ///
    /// Errors name the entry (`mix[2].weight`) when a weight is not a finite number > 0,
    /// when the mix is empty, or when a scenario's observation width differs from the
    /// others'.
    pub fn new(
        entries: Vec<(WorldSource, f64)>,
        seed: u64,
        overrides: WorldOverrides,
    ) -> Result<WorldMix, NavError> {
        if entries.is_empty() {
            return Err(NavError::invalid(
                "<mix>",
                "mix",
                "needs at least one entry",
            ));
        }
        overrides.validate()?;
        let mut cumulative = Vec::with_capacity(entries.len());
        let mut total = 0.0;
        for (i, (_, w)) in entries.iter().enumerate() {
            if !(w.is_finite() && *w > 0.0) {
                return Err(NavError::invalid(
                    "<mix>",
                    format!("mix[{i}].weight"),
                    format!("must be a finite number > 0 (got {w})"),
                ));
            }
            total += w;
            cumulative.push(total);
        }
        let sectors = LidarSpec::default().sectors;
        for (i, (s, _)) in entries.iter().enumerate() {
            if let WorldSource::Scenario(sc) = s
                && sc.spec.lidar.sectors != sectors
            {
                return Err(NavError::invalid(
                    &sc.source,
                    format!("mix[{i}]: lidar.sectors"),
                    format!(
                        "is {}, but every world of a mix gives {sectors} sectors",
                        sc.spec.lidar.sectors
                    ),
                ));
            }
        }
        Ok(WorldMix {
            sources: entries.into_iter().map(|(s, _)| s).collect(),
            cumulative,
            overrides,
            history: 0,
            rng: {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(MIX_STREAM);
                rng
            },
        })
    }

    /// The entries' sources.
    pub fn sources(&self) -> &[WorldSource] {
        &self.sources
    }

    /// Draws an entry index with probability proportional to its weight.
    pub fn pick(&mut self) -> usize {
        let total = *self.cumulative.last().expect("a mix is never empty");
        let u = self.rng.random_range(0.0..total);
        self.cumulative
            .iter()
            .position(|c| u < *c)
            .unwrap_or(self.cumulative.len() - 1)
    }

    /// Every episode's environment carries `scans` earlier scans in its observation
    /// ([`Env::set_history`]; checked when the next episode is drawn).
    pub fn set_history(&mut self, scans: usize) {
        self.history = scans;
    }

    /// The next training episode: an entry drawn by weight, its world (generated afresh for
    /// a generator), and a reset with goals within `goal_radius` of the start.
    pub fn next_episode(&mut self, goal_radius: Option<f64>) -> Result<MixEpisode, NavError> {
        for _ in 0..WORLD_TRIES {
            let entry = self.pick();
            let (mut scenario, generated) = match &self.sources[entry] {
                WorldSource::Scenario(s) => (Scenario::clone(s), false),
                WorldSource::Generated(k) => {
                    let spec = k.generate(&mut self.rng);
                    (Scenario::from_spec(spec, k.name(), None)?, true)
                }
            };
            self.overrides.apply(&mut scenario);
            let inflation = scenario
                .spec
                .robot
                .collision_distance
                .max(scenario.spec.robot.radius);
            let mut env = Env::new(scenario, self.rng.random());
            env.set_history(self.history)?;
            env.set_goal_radius(goal_radius);
            for _ in 0..REACH_TRIES {
                env.reset()?;
                if !generated {
                    return Ok(MixEpisode { entry, env });
                }
                let reachable = planning::shortest_path_length(
                    env.world(),
                    env.pose().position(),
                    env.goal(),
                    inflation,
                    REACH_RESOLUTION,
                )
                .is_ok();
                if reachable {
                    return Ok(MixEpisode { entry, env });
                }
            }
            // A world whose free space is mostly pockets: draw another.
        }
        Err(NavError::placement(
            "training episode",
            format!("no reachable goal in {WORLD_TRIES} generated worlds of the mix"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gen_mix(weights: &[(WorldKind, f64)], seed: u64) -> WorldMix {
        let entries = weights
            .iter()
            .map(|(k, w)| (WorldSource::Generated(*k), *w))
            .collect();
        WorldMix::new(entries, seed, WorldOverrides::default()).unwrap()
    }

    #[test]
    fn picks_follow_the_weights() {
        // Weights 1 : 2 : 5 over 8000 draws: expected 1000, 2000, 5000; the binomial std is
        // at most √(8000·¼) ≈ 45, so ±4σ = ±180.
        let mut m = gen_mix(
            &[
                (WorldKind::Rooms, 1.0),
                (WorldKind::Clutter, 2.0),
                (WorldKind::Corridor, 5.0),
            ],
            3,
        );
        let mut counts = [0usize; 3];
        for _ in 0..8000 {
            counts[m.pick()] += 1;
        }
        for (c, e) in counts.iter().zip([1000.0, 2000.0, 5000.0]) {
            assert!((*c as f64 - e).abs() < 180.0, "{counts:?}");
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_episodes() {
        let w = [(WorldKind::Rooms, 1.0), (WorldKind::Corridor, 1.0)];
        let run = |seed| {
            let mut m = gen_mix(&w, seed);
            (0..6)
                .map(|_| {
                    let e = m.next_episode(Some(3.0)).unwrap();
                    (e.entry, e.env.pose(), e.env.goal(), e.env.obs().to_vec())
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(11), run(11));
        assert_ne!(run(11), run(12));
    }

    #[test]
    fn bad_weights_and_empty_mixes_are_named() {
        for w in [0.0, -1.0, f64::NAN] {
            let e = WorldMix::new(
                vec![
                    (WorldSource::Generated(WorldKind::Rooms), 1.0),
                    (WorldSource::Generated(WorldKind::Rooms), w),
                ],
                0,
                WorldOverrides::default(),
            )
            .unwrap_err()
            .to_string();
            assert!(e.contains("mix[1].weight") && e.contains("> 0"), "{e}");
        }
        let e = WorldMix::new(Vec::new(), 0, WorldOverrides::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least one entry"), "{e}");
    }

    #[test]
    fn overrides_reach_every_drawn_world_and_bad_ones_are_named() {
        let overrides = WorldOverrides {
            lidar_noise_std: Some(0.03),
            lidar_dropout: Some(0.1),
            action_delay: Some(2),
        };
        let entries = vec![
            (WorldSource::Generated(WorldKind::Rooms), 1.0),
            (WorldSource::Generated(WorldKind::Clutter), 1.0),
        ];
        let mut m = WorldMix::new(entries.clone(), 5, overrides).unwrap();
        for _ in 0..4 {
            let episode = m.next_episode(Some(3.0)).unwrap();
            let spec = &episode.env.scenario().spec;
            assert_eq!(
                (
                    spec.lidar.noise_std,
                    spec.lidar.dropout,
                    spec.robot.action_delay
                ),
                (0.03, 0.1, 2)
            );
        }
        for (bad, key) in [
            (
                WorldOverrides {
                    lidar_dropout: Some(1.0),
                    ..overrides
                },
                "lidar_dropout",
            ),
            (
                WorldOverrides {
                    lidar_noise_std: Some(-1.0),
                    ..overrides
                },
                "lidar_noise_std",
            ),
            (
                WorldOverrides {
                    action_delay: Some(1 << 20),
                    ..overrides
                },
                "action_delay",
            ),
        ] {
            let e = WorldMix::new(entries.clone(), 5, bad)
                .unwrap_err()
                .to_string();
            assert!(e.contains(key), "{e}");
        }
    }

    #[test]
    fn generated_episodes_have_reachable_goals_and_valid_worlds() {
        for (_, kind) in WorldKind::ALL {
            let mut m = gen_mix(&[(kind, 1.0)], 5);
            for _ in 0..5 {
                let e = m.next_episode(None).unwrap();
                let sc = e.env.scenario();
                let infl = sc.spec.robot.collision_distance.max(sc.spec.robot.radius);
                let len = planning::shortest_path_length(
                    e.env.world(),
                    e.env.pose().position(),
                    e.env.goal(),
                    infl,
                    REACH_RESOLUTION,
                )
                .unwrap();
                // At least the straight line.
                let straight = (e.env.goal() - e.env.pose().position()).norm();
                assert!(len >= straight - 0.2, "{kind:?}: {len} < {straight}");
                assert_eq!(e.env.obs().len(), 24);
            }
        }
    }

    #[test]
    fn rooms_have_one_doorway_per_wall_and_corridors_alternate() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..20 {
            let s = rooms(&mut rng);
            let (w, h) = (s.world.width.unwrap(), s.world.height.unwrap());
            assert!((8.0..=12.0).contains(&w) && (6.0..=10.0).contains(&h));
            // Each cross wall is one or two segments (a doorway at an end leaves one).
            assert!(
                (1..=6).contains(&s.obstacles.len()),
                "{}",
                s.obstacles.len()
            );
            let c = corridor(&mut rng);
            let ends: Vec<f64> = c
                .obstacles
                .iter()
                .map(|o| match o {
                    ObstacleSpec::Wall { from, to, .. } => from[1] + to[1],
                    _ => unreachable!("corridors are walls only"),
                })
                .collect();
            // Consecutive walls hang from opposite sides: their centre lines' y-sums alternate
            // in sign.
            for pair in ends.windows(2) {
                assert!(pair[0] * pair[1] < 0.0, "{ends:?}");
            }
        }
    }

    #[test]
    fn clutter_is_passable_and_not_a_benchmark_world() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let held_out: Vec<_> = (0..5)
            .map(|i| {
                barn::generate(2026, i, &barn::BarnParams::default())
                    .unwrap()
                    .spec
                    .obstacles
            })
            .collect();
        for _ in 0..3 {
            let s = clutter(&mut rng);
            assert!(s.task.is_none());
            assert_eq!(s.robot.collision_distance, 0.25);
            assert!(!held_out.contains(&s.obstacles));
            let sc = Scenario::from_spec(s, "<t>", None).unwrap();
            let start = Vec2::new(barn::START[0], barn::START[1]);
            let goal = Vec2::new(barn::GOAL[0], barn::GOAL[1]);
            assert!(
                planning::shortest_path_length(&World::new(&sc), start, goal, 0.25, 0.1).is_ok()
            );
        }
    }

    #[test]
    fn kind_names_round_trip() {
        for (n, k) in WorldKind::ALL {
            assert_eq!(WorldKind::from_name(n), Some(k));
            assert_eq!(k.name(), n);
        }
        assert_eq!(WorldKind::from_name("maze"), None);
    }
}
