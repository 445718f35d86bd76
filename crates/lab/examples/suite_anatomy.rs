//! How an Actor fails on a suite of fixed tasks: one line per file with the outcome, whether
//! the world is passable at a wider clearance than its own, and for timeouts what the robot
//! did over its last 100 steps (frozen, turning in place, or wandering).
//!
//! Run: `cargo run --release -p lab --example suite_anatomy -- MODEL [CLEARANCE] FILE...`
//! (CLEARANCE in metres, default 0.35: the arena's collision distance, which the Actor
//! trained at). The last line sums the table. Used for `docs/results/train-nstep.md`,
//! "Where the cluttered suite fails".

use anyhow::{Context, Result};
use navsim::planning::shortest_path_length;
use navsim::{Env, NavError, Scenario};
use std::path::Path;

/// Steps at the end of a timeout that tell what the robot was doing.
const TAIL: usize = 100;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((model, rest)) = args.split_first() else {
        anyhow::bail!("usage: suite_anatomy MODEL [CLEARANCE] FILE...");
    };
    let (clearance, files) = match rest.first().and_then(|a| a.parse::<f64>().ok()) {
        Some(c) => (c, &rest[1..]),
        None => (0.35, rest),
    };
    let actor = snn::SpikingActor::load(Path::new(model)).context("loading the model")?;
    let mut totals = std::collections::BTreeMap::<String, usize>::new();
    for file in files {
        let scenario = Scenario::from_file(Path::new(file))?;
        let sectors = scenario.spec.lidar.sectors;
        let mut env = Env::new(scenario, 0);
        let c = &actor.config;
        navsim::episode::fit_observation(&mut env, c.history, c.obs_dim())?;
        env.reset_task()?;
        // Passable for a robot that keeps the wider clearance?
        let wide = shortest_path_length(
            env.world(),
            env.pose().position(),
            env.goal(),
            clearance,
            0.05,
        )
        .is_ok();
        let mut policy = lab::suite::policy(Some(&actor), sectors);
        let mut trail = Vec::new();
        let mut actions = Vec::new();
        let result = navsim::episode::run_episode::<NavError>(
            &mut env,
            None,
            |obs| {
                let a = policy(obs)?;
                actions.push(a);
                Ok(a)
            },
            |env, _| trail.push(env.pose().position()),
        )?;
        let outcome = if result.reached {
            "goal".to_string()
        } else if result.collided {
            "collision".to_string()
        } else {
            // v = (a0 + 1)/2 m/s, ω = a1 rad/s; displacement over the tail.
            let tail = &actions[actions.len().saturating_sub(TAIL)..];
            let turn = tail.iter().map(|a| a[1].abs()).sum::<f64>() / tail.len() as f64;
            let n = trail.len();
            let moved = (trail[n - 1] - trail[n.saturating_sub(TAIL)]).norm();
            if turn < 0.1 && moved < 0.1 {
                "timeout, frozen".to_string()
            } else if moved < 0.5 {
                "timeout, turning in place".to_string()
            } else {
                "timeout, wandering".to_string()
            }
        };
        let key = format!(
            "{outcome} / {} at {clearance} m",
            if wide { "passable" } else { "impassable" }
        );
        println!("{file}: {key}");
        *totals.entry(key).or_default() += 1;
    }
    for (k, n) in &totals {
        println!("{n:4}  {k}");
    }
    Ok(())
}
