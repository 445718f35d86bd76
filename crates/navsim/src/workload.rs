//! The standard speed workload: the default arena with its 4 random boxes plus 2 moving
//! discs, 180 rays, random actions, resets included. `cargo bench -p navsim` and
//! `photonav bench` both time this, so their figures compare.
//!
//! And the scaling study ([`scaling_study`]): steps/s of a cluttered room against its disc
//! count and its ray count, for each [`BroadPhase`].

use crate::{BroadPhase, Env, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;

/// The default arena scenario (`scenarios/arena.toml`), built in.
pub const ARENA_TOML: &str = include_str!("../../../scenarios/arena.toml");

const MOVERS: &str = r#"
[[dynamic]]
radius = 0.25
waypoints = [[-3.5, 0.8], [3.0, 0.8]]
speed = 0.3

[[dynamic]]
radius = 0.25
waypoints = [[0.0, -4.0], [0.0, -2.0], [1.8, -2.0]]
speed = 0.3
"#;

/// The benchmark environment: arena + 2 moving discs, seeded.
pub fn bench_env(seed: u64) -> Env {
    // Appending works because `[[dynamic]]` tables may follow any other table.
    let text = format!("{ARENA_TOML}\n{MOVERS}");
    let scenario =
        Scenario::from_toml(&text, "<bench arena>", None).expect("built-in scenario is valid");
    let mut env = Env::new(scenario, seed);
    env.reset().expect("the arena has free space");
    env
}

/// Runs `steps` random-action steps (resetting at episode ends); returns the summed reward
/// so the work cannot be optimised away.
pub fn run_random_steps(env: &mut Env, rng: &mut ChaCha8Rng, steps: usize) -> f64 {
    let mut total = 0.0;
    for _ in 0..steps {
        let a = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        let out = env.step(a);
        total += out.reward;
        if out.done() {
            env.reset().expect("the arena has free space");
        }
    }
    total
}

/// Measures environment steps per second on one core over about `seconds` of work.
pub fn env_steps_per_s(seconds: f64) -> f64 {
    let mut env = bench_env(0);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    run_random_steps(&mut env, &mut rng, 2_000);
    let mut steps = 0usize;
    let t0 = std::time::Instant::now();
    while t0.elapsed().as_secs_f64() < seconds {
        std::hint::black_box(run_random_steps(&mut env, &mut rng, 10_000));
        steps += 10_000;
    }
    steps as f64 / t0.elapsed().as_secs_f64()
}

/// Radius of the static discs of the scaling study's cluttered rooms (m): thin poles.
pub const CLUTTER_DISC_RADIUS: f64 = 0.05;

/// The scaling study's cluttered room: the arena's 10 m × 10 m walled room and robot, the
/// two moving discs of [`bench_env`], `discs` static discs of radius
/// [`CLUTTER_DISC_RADIUS`] at uniform random places (from `seed`), and `rays` LiDAR rays
/// in 20 sectors (`rays` must be a multiple of 20).
pub fn cluttered_scenario(discs: usize, rays: usize, seed: u64) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut text = format!(
        "[world]\nwidth = 10.0\nheight = 10.0\nboundary_walls = true\n\
         [lidar]\nrays = {rays}\nsectors = 20\n\
         [episode]\nmax_steps = 500\nstart_clearance = 0.4\ngoal_clearance = 0.3\n{MOVERS}"
    );
    for _ in 0..discs {
        let (x, y): (f64, f64) = (rng.random_range(-4.9..4.9), rng.random_range(-4.9..4.9));
        text += &format!(
            "[[obstacles]]\nkind = \"disc\"\ncenter = [{x}, {y}]\nradius = {CLUTTER_DISC_RADIUS}\n"
        );
    }
    Scenario::from_toml(&text, "<cluttered room>", None).expect("generated scenario is valid")
}

/// Random-action steps per second on one core over about `seconds`, resets excluded from
/// the timing (in a cluttered room episodes are short, and a reset's free-point search
/// would otherwise dominate what is meant to time the step).
pub fn steps_per_s_excluding_resets(env: &mut Env, seconds: f64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    env.reset().expect("the room has free space");
    let (mut steps, mut busy) = (0usize, 0.0f64);
    let t0 = std::time::Instant::now();
    while t0.elapsed().as_secs_f64() < seconds || steps < 50 {
        let ts = std::time::Instant::now();
        let mut total = 0.0;
        let mut done = false;
        for _ in 0..256 {
            let a = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            let out = env.step(a);
            total += out.reward;
            steps += 1;
            if out.done() {
                done = true;
                break;
            }
        }
        busy += ts.elapsed().as_secs_f64();
        std::hint::black_box(total);
        if done {
            env.reset().expect("the room has free space");
        }
    }
    steps as f64 / busy
}

/// Which quantity a [`ScalingPoint`] varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sweep {
    /// The static disc count, at 180 rays.
    Discs,
    /// The ray count, at [`SCALING_RAY_SWEEP_DISCS`] discs.
    Rays,
}

/// One measured point of [`scaling_study`].
#[derive(Clone, Debug, PartialEq)]
pub struct ScalingPoint {
    /// What this point's sweep varies.
    pub sweep: Sweep,
    /// Static discs in the room.
    pub discs: usize,
    /// LiDAR rays.
    pub rays: usize,
    /// How shapes were found.
    pub broad_phase: BroadPhase,
    /// Env steps per second, resets excluded.
    pub steps_per_s: f64,
}

/// Disc counts of the disc sweep.
pub const SCALING_DISCS: [usize; 7] = [10, 20, 50, 100, 200, 500, 1000];
/// Ray counts of the ray sweep.
pub const SCALING_RAYS: [usize; 7] = [20, 40, 100, 180, 360, 500, 1000];
/// Disc count of the ray sweep.
pub const SCALING_RAY_SWEEP_DISCS: usize = 200;

/// Steps/s of the cluttered room against disc count (at 180 rays) and against ray count
/// (at [`SCALING_RAY_SWEEP_DISCS`] discs), for the brute force, angular culling and the
/// grid, about `seconds` per point. Every method sees the same rooms and the same bits.
pub fn scaling_study(seconds: f64) -> Vec<ScalingPoint> {
    let mut points = Vec::new();
    let worlds = SCALING_DISCS.iter().map(|&d| (Sweep::Discs, d, 180)).chain(
        SCALING_RAYS
            .iter()
            .map(|&r| (Sweep::Rays, SCALING_RAY_SWEEP_DISCS, r)),
    );
    for (sweep, discs, rays) in worlds {
        let scenario = cluttered_scenario(discs, rays, 7);
        for bp in [BroadPhase::BruteForce, BroadPhase::Culled, BroadPhase::Grid] {
            let mut env = Env::new(scenario.clone(), 0);
            env.set_broad_phase(bp);
            points.push(ScalingPoint {
                sweep,
                discs,
                rays,
                broad_phase: bp,
                steps_per_s: steps_per_s_excluding_resets(&mut env, seconds),
            });
        }
    }
    points
}

/// The points as a Markdown table (one row per world, one column per broad phase).
pub fn scaling_table(points: &[ScalingPoint]) -> String {
    let mut s = String::from(
        "| sweep | discs | rays | brute force | culled | grid | grid ÷ culled |\n\
         |---|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut rows: Vec<(Sweep, usize, usize)> = Vec::new();
    for p in points {
        if !rows.contains(&(p.sweep, p.discs, p.rays)) {
            rows.push((p.sweep, p.discs, p.rays));
        }
    }
    for (sweep, discs, rays) in rows {
        let get = |bp| {
            points
                .iter()
                .find(|p| {
                    p.sweep == sweep && p.discs == discs && p.rays == rays && p.broad_phase == bp
                })
                .map(|p| p.steps_per_s)
        };
        let cell = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.0}"));
        let ratio = match (get(BroadPhase::Grid), get(BroadPhase::Culled)) {
            (Some(g), Some(c)) => format!("{:.2}×", g / c),
            _ => "—".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {discs} | {rays} | {} | {} | {} | {ratio} |",
            match sweep {
                Sweep::Discs => "discs",
                Sweep::Rays => "rays",
            },
            cell(get(BroadPhase::BruteForce)),
            cell(get(BroadPhase::Culled)),
            cell(get(BroadPhase::Grid)),
        );
    }
    s
}
