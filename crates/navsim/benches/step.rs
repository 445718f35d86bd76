//! `cargo bench -p navsim`: one `Env::step` on the default arena (180 rays, 4 random boxes,
//! 2 moving discs), random actions, resets included; and on the scaling study's cluttered
//! room of 300 discs, with angular culling and with the grid.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use navsim::workload::{bench_env, cluttered_scenario, run_random_steps};
use navsim::{BroadPhase, Env};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn step(c: &mut Criterion) {
    let mut env = bench_env(0);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut g = c.benchmark_group("navsim");
    g.throughput(Throughput::Elements(1000));
    g.bench_function("arena_step_x1000", |b| {
        b.iter(|| run_random_steps(&mut env, &mut rng, 1000))
    });
    for bp in [BroadPhase::Culled, BroadPhase::Grid] {
        let mut env = Env::new(cluttered_scenario(300, 180, 7), 0);
        env.set_broad_phase(bp);
        env.reset().expect("the room has free space");
        g.bench_function(format!("clutter300_{}_step_x1000", bp.name()), |b| {
            b.iter(|| run_random_steps(&mut env, &mut rng, 1000))
        });
    }
    g.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
