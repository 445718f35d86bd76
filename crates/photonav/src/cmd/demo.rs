//! What `photonav` does with no arguments (until the learner lands): one episode of the
//! hand-written goal seeker in the default arena, drawn to `runs/<time>-demo/`.

use crate::figures::world::EpisodePicture;
use anyhow::Result;
use navsim::{Env, Scenario, baseline::goal_seeker, workload::ARENA_TOML};

/// Runs the default job.
pub fn run() -> Result<()> {
    let scenario = Scenario::from_toml(ARENA_TOML, "scenarios/arena.toml (built in)", None)?;
    let sectors = scenario.spec.lidar.sectors;
    let mut env = Env::new(scenario, 3);
    env.reset()?;
    let mut pic = EpisodePicture::new(&env);
    let last = loop {
        let a = goal_seeker(env.obs(), sectors);
        let o = env.step(a);
        pic.record(&env, &o);
        if o.done() {
            break o;
        }
    };
    let dir = crate::fsutil::new_run_dir("demo")?;
    let outcome = if last.reached {
        "reached the goal"
    } else if last.collided {
        "collided"
    } else {
        "timed out"
    };
    println!(
        "goal-seeker demo in the default arena: {} steps, {outcome}, reward {:.1}",
        env.steps(),
        pic.total_reward()
    );
    let (png, _) = crate::figures::save(
        &pic.finish(&env, "goal-seeker demo, default arena"),
        &dir.join("episode"),
    )?;
    println!("wrote {}", png.display());
    Ok(())
}
