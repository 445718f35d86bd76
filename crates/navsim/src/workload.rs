//! The standard speed workload: the default arena with its 4 random boxes plus 2 moving
//! discs, 180 rays, random actions, resets included. `cargo bench -p navsim` and
//! `photonav bench` both time this, so their figures compare.

use crate::{Env, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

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
