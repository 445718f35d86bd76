//! Episodes: rewards, termination, truncation, resets, determinism, moving obstacles.

use navsim::geometry::Vec2;
use navsim::{Env, Pose, Scenario, shaping_reward};
use proptest::prelude::*;

fn scenario(extra: &str) -> Scenario {
    let text = format!("[world]\nwidth = 10.0\nheight = 10.0\nboundary_walls = true\n{extra}");
    Scenario::from_toml(&text, "<test>", None).unwrap()
}

fn arena() -> Scenario {
    Scenario::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/arena.toml"
    ))
    .unwrap()
}

#[test]
fn shaping_reward_by_hand() {
    // v = 0.75, ω = −0.4, nearest reading 0.6 m: 0.375 − 0.2 − 0.2 = −0.025.
    assert!((shaping_reward(0.75, -0.4, 0.6) - (-0.025)).abs() < 1e-12);
    // Beyond 1 m the obstacle term vanishes.
    assert!((shaping_reward(1.0, 0.0, 1.5) - 0.5).abs() < 1e-12);
    // In a step: straight at full speed in the open, far from walls.
    let mut env = Env::new(scenario(""), 0);
    env.reset_to(Pose::new(-1.0, 0.0, 0.0), Vec2::new(4.0, 0.0), false)
        .unwrap();
    let o = env.step([1.0, 0.0]);
    assert!(!o.done());
    let min = env.readings().iter().copied().fold(f64::INFINITY, f64::min);
    assert!(min > 1.0);
    assert!((o.reward - 0.5).abs() < 1e-12, "{}", o.reward);
    // Pose after the step, goal distance and heading error in the observation.
    assert!((env.pose().x - (-0.9)).abs() < 1e-12);
    assert!((env.obs()[20] - 4.9).abs() < 1e-12);
    assert!(env.obs()[21].abs() < 1e-12);
    assert_eq!(&env.obs()[22..], &[1.0, 0.0]);
}

#[test]
fn goal_reward_and_termination() {
    let mut env = Env::new(scenario(""), 0);
    env.reset_to(Pose::new(0.0, 0.0, 0.0), Vec2::new(0.35, 0.0), false)
        .unwrap();
    // 0.1 m forward leaves 0.25 m < 0.3 m tolerance.
    let o = env.step([1.0, 0.0]);
    assert!(o.reached && o.terminated && !o.truncated && !o.collided);
    assert_eq!(o.reward, 100.0);
}

#[test]
fn collision_by_reading_and_by_overlap() {
    // Wall face at x = 5: starting at x = 4.5 heading +x, one step at 1 m/s leaves 0.4 m,
    // a second leaves 0.3 m < 0.35 m.
    let mut env = Env::new(scenario(""), 0);
    env.reset_to(Pose::new(4.5, 0.0, 0.0), Vec2::new(-4.0, 0.0), false)
        .unwrap();
    let o = env.step([1.0, 0.0]);
    assert!(!o.collided, "0.4 m is still clear");
    let o = env.step([1.0, 0.0]);
    assert!(o.collided && o.terminated && !o.reached);
    assert_eq!(o.reward, -100.0);
    // Backing into a wall is not seen by the front LiDAR, but the robot disc overlaps it.
    let mut env = Env::new(scenario(""), 0);
    env.reset_to(
        Pose::new(4.85, 0.0, std::f64::consts::PI),
        Vec2::new(-4.0, 0.0),
        false,
    )
    .unwrap();
    let o = env.step([-1.0, 0.0]);
    assert!(
        o.collided,
        "disc of radius 0.2 at x = 4.85 overlaps the wall at x = 5"
    );
}

#[test]
fn goal_wins_over_collision() {
    // The goal sits 0.25 m from a wall: the step that reaches it (x = 4.7) also reads 0.3 m.
    let mut env = Env::new(scenario(""), 0);
    env.reset_to(Pose::new(4.6, 0.0, 0.0), Vec2::new(4.75, 0.0), false)
        .unwrap();
    let o = env.step([1.0, 0.0]);
    let min = env.readings().iter().copied().fold(f64::INFINITY, f64::min);
    assert!(min < 0.35);
    assert!(o.reached && !o.collided);
    assert_eq!(o.reward, 100.0);
}

#[test]
fn truncation_is_not_terminal() {
    let mut env = Env::new(scenario("[episode]\nmax_steps = 5\n"), 0);
    env.reset_to(Pose::new(0.0, 0.0, 0.0), Vec2::new(4.0, 4.0), false)
        .unwrap();
    for k in 1..=5 {
        let o = env.step([-1.0, 0.5]); // turn in place
        assert_eq!(o.truncated, k == 5);
        assert!(!o.terminated);
    }
}

#[test]
fn same_seed_same_episodes() {
    let run = |seed| {
        let mut env = Env::new(arena(), seed);
        let mut trace = Vec::new();
        for _ in 0..5 {
            trace.extend_from_slice(env.reset().unwrap());
            for k in 0..50 {
                let o = env.step([0.3, ((k as f64) * 0.37).sin()]);
                trace.extend_from_slice(env.obs());
                trace.push(o.reward);
                if o.done() {
                    break;
                }
            }
        }
        trace
    };
    assert_eq!(run(11), run(11));
    assert_ne!(run(11), run(12));
}

#[test]
fn noise_is_seeded_and_clipped() {
    let s = scenario("[lidar]\nnoise_std = 0.05\n");
    let obs = |seed| {
        let mut env = Env::new(s.clone(), seed);
        env.reset_to(Pose::new(0.0, 0.0, 0.0), Vec2::new(4.0, 4.0), false)
            .unwrap();
        env.readings().to_vec()
    };
    assert_eq!(obs(1), obs(1));
    assert_ne!(obs(1), obs(2));
    let quiet = {
        let mut env = Env::new(scenario(""), 1);
        env.reset_to(Pose::new(0.0, 0.0, 0.0), Vec2::new(4.0, 4.0), false)
            .unwrap();
        env.readings().to_vec()
    };
    let noisy = obs(1);
    let mean_dev = noisy
        .iter()
        .zip(&quiet)
        .map(|(a, b)| (a - b).abs())
        .sum::<f64>()
        / noisy.len() as f64;
    // E|N(0, σ)| = σ·√(2/π) ≈ 0.04 (readings capped at 10 m pull it down a little).
    assert!(mean_dev > 0.02 && mean_dev < 0.06, "{mean_dev}");
    assert!(noisy.iter().all(|r| (0.1..=10.0).contains(r)));
}

#[test]
fn dynamic_obstacle_moves_as_specified() {
    let s = scenario(
        "[[dynamic]]\nradius = 0.25\nwaypoints = [[-3.0, 3.0], [3.0, 3.0]]\nspeed = 0.3\n",
    );
    let mut env = Env::new(s, 0);
    env.reset_to(Pose::new(0.0, -3.0, 0.0), Vec2::new(4.0, -4.0), false)
        .unwrap();
    for _ in 0..100 {
        env.step([-1.0, 0.0]);
    }
    // 100 steps of 0.1 s at 0.3 m/s: 3 m along the path from (−3, 3).
    let c = env.world().dynamic_shapes()[0].center();
    assert!((c - Vec2::new(0.0, 3.0)).norm() < 1e-9, "{c:?}");
    // A robot in its way is hit.
    let s = scenario(
        "[[dynamic]]\nradius = 0.25\nwaypoints = [[-3.0, 0.0], [3.0, 0.0]]\nspeed = 0.3\n",
    );
    let mut env = Env::new(s, 0);
    env.reset_to(
        Pose::new(-1.0, 0.0, std::f64::consts::PI),
        Vec2::new(4.0, 4.0),
        false,
    )
    .unwrap();
    let mut hit = false;
    for _ in 0..100 {
        if env.step([-1.0, 0.0]).collided {
            hit = true;
            break;
        }
    }
    assert!(hit);
}

#[test]
fn curriculum_radius_limits_goals() {
    let mut env = Env::new(arena(), 5);
    env.set_goal_radius(Some(1.5));
    for _ in 0..200 {
        env.reset().unwrap();
        let d = (env.goal() - env.pose().position()).norm();
        assert!((0.75 - 1e-12..=1.5 + 1e-12).contains(&d), "{d}");
    }
}

#[test]
fn task_scenarios_are_fixed() {
    for task in ["task1", "task2"] {
        let path = format!("{}/../../scenarios/{task}.toml", env!("CARGO_MANIFEST_DIR"));
        let mut a = Env::new(Scenario::from_file(&path).unwrap(), 1);
        let mut b = Env::new(Scenario::from_file(&path).unwrap(), 99);
        assert_eq!(a.reset_task().unwrap(), b.reset_task().unwrap());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]
    /// No reset starts in collision, and every observation is finite and within range.
    #[test]
    fn reset_is_never_in_collision(seed in any::<u64>()) {
        for file in ["arena", "dynamic", "office"] {
            let s = Scenario::from_file(format!("{}/../../scenarios/{file}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
            let mut env = Env::new(s, seed);
            let obs = env.reset().unwrap().to_vec();
            let robot = env.scenario().spec.robot.clone();
            let min = env.readings().iter().copied().fold(f64::INFINITY, f64::min);
            prop_assert!(min >= robot.collision_distance, "{file}: reading {min}");
            prop_assert!(env.world().clearance(env.pose().position(), 1.0) > robot.radius);
            prop_assert!(obs.iter().all(|v| v.is_finite()));
            prop_assert!(obs[..20].iter().all(|r| (0.1..=10.0).contains(r)));
            prop_assert!(obs[21].abs() <= std::f64::consts::PI);
            prop_assert!(obs[20] > robot.goal_tolerance);
            // A few random steps keep the observation in range too.
            for k in 0..5 {
                let o = env.step([((seed >> k) & 1) as f64 * 2.0 - 1.0, 0.5]);
                let obs = env.obs();
                prop_assert!(obs.iter().all(|v| v.is_finite()));
                prop_assert!((0.0..=1.0).contains(&obs[22]) && (-1.0..=1.0).contains(&obs[23]));
                if o.done() { break; }
            }
        }
    }
}

#[test]
fn observation_width_mismatch_names_both_widths() {
    use navsim::episode::check_obs_width;
    let text = "[world]\nwidth = 10.0\nheight = 10.0\n[lidar]\nsectors = 10\n";
    let s = Scenario::from_toml(text, "ten.toml", None).unwrap();
    let env = Env::new(s, 0);
    assert_eq!(env.obs_dim(), 14);
    assert!(check_obs_width(&env, 14).is_ok());
    let e = check_obs_width(&env, 24).unwrap_err();
    assert_eq!(
        e.to_string(),
        "ten.toml: scenario gives 14 observation values (10 sectors) but the model expects 24 \
         (20 sectors)"
    );
}

#[test]
fn the_episode_runner_counts_reward_steps_and_stops_at_max_steps() {
    use navsim::episode::run_episode;
    let mut env = Env::new(scenario(""), 3);
    env.reset().unwrap();
    let mut seen = 0.0;
    let r = run_episode::<()>(
        &mut env,
        Some(5),
        |_| Ok([0.0, 0.0]),
        |_, o| seen += o.reward,
    )
    .unwrap();
    assert_eq!(r.steps, 5);
    assert_eq!(r.reward, seen);
    // A failing policy ends the episode with its error, before any step.
    let steps_before = env.steps();
    let e = run_episode(&mut env, None, |_| Err("no action"), |_, _| {}).unwrap_err();
    assert_eq!(e, "no action");
    assert_eq!(env.steps(), steps_before);
}

/// An observation history repeats, slot by slot, what an Env without one observed one and
/// two steps earlier; after a reset every slot holds the first scan. The two Envs share a
/// seed, so the same actions give the same scans (LiDAR noise included).
#[test]
fn history_holds_the_earlier_scans_of_a_plain_env() {
    let mut sc = arena();
    sc.spec.lidar.noise_std = 0.01;
    let (mut plain, mut hist) = (Env::new(sc.clone(), 3), Env::new(sc, 3));
    hist.set_history(2).unwrap();
    assert_eq!((plain.obs_dim(), hist.obs_dim()), (24, 64));
    let mut seen: Vec<Vec<f64>> = Vec::new();
    for episode in 0..2 {
        plain.reset().unwrap();
        hist.reset().unwrap();
        seen.clear();
        for t in 0..40 {
            let o = hist.obs();
            assert_eq!(&o[..24], plain.obs(), "episode {episode}, step {t}");
            seen.push(plain.obs()[..20].to_vec());
            for k in 1..=2 {
                // k steps back, or the first scan of the episode before that.
                let back = &seen[seen.len().saturating_sub(k + 1)];
                assert_eq!(
                    &o[24 + (k - 1) * 20..24 + k * 20],
                    &back[..],
                    "step {t}, slot {k}"
                );
            }
            let a = [0.6, if t % 7 < 3 { 0.8 } else { -0.5 }];
            if plain.step(a).done() | hist.step(a).done() {
                break;
            }
        }
    }
    assert!(
        hist.set_history(1_000_000)
            .unwrap_err()
            .to_string()
            .contains("obs_history")
    );
}

#[test]
fn dropout_reads_range_max_at_its_rate_and_leaves_other_rays_alone() {
    // In the walled 10 m × 10 m world every ray from the centre hits a wall within 7.1 m, so
    // a reading of range_max (10 m) is a dropped ray and nothing else.
    let scan = |extra: &str, seed: u64| {
        let mut env = Env::new(scenario(extra), seed);
        let mut all = Vec::new();
        for _ in 0..40 {
            env.reset_to(Pose::new(0.0, 0.0, 0.3), Vec2::new(4.0, 4.0), false)
                .unwrap();
            all.extend_from_slice(env.readings());
        }
        all
    };
    let quiet = scan("", 1);
    assert!(quiet.iter().all(|&r| r < 7.2));
    let dropped = scan("[lidar]\ndropout = 0.3\n", 1);
    assert_eq!(dropped, scan("[lidar]\ndropout = 0.3\n", 1), "seeded");
    let n = dropped.iter().filter(|&&r| r == 10.0).count() as f64;
    // 7,200 rays at p = 0.3: 2,160 ± 39 expected.
    let rate = n / dropped.len() as f64;
    assert!((0.27..0.33).contains(&rate), "{rate}");
    for (d, q) in dropped.iter().zip(&quiet) {
        assert!(*d == 10.0 || d == q, "{d} vs {q}");
    }
    for bad in ["dropout = 1.0", "dropout = -0.1", "dropout = nan"] {
        let text = format!("[world]\nwidth = 10.0\nheight = 10.0\n[lidar]\n{bad}\n");
        let e = Scenario::from_toml(&text, "drop.toml", None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("lidar.dropout") && e.contains("drop.toml"),
            "{e}"
        );
    }
}

#[test]
fn action_delay_applies_each_command_k_steps_late() {
    let start = Pose::new(-1.0, 0.0, 0.0);
    let goal = Vec2::new(4.0, 0.0);
    let mut late = Env::new(scenario("[robot]\naction_delay = 2\n"), 0);
    let mut now = Env::new(scenario(""), 0);
    late.reset_to(start, goal, false).unwrap();
    now.reset_to(start, goal, false).unwrap();
    let commands = [[1.0, 0.0], [1.0, 1.0], [-1.0, -0.5], [0.2, 0.0]];
    // The first two steps apply the "stand still" the delay starts with.
    for a in &commands[..2] {
        late.step(*a);
        assert_eq!(
            (late.pose().x, late.pose().y, late.pose().yaw),
            (-1.0, 0.0, 0.0)
        );
        assert_eq!(&late.obs()[22..], &[0.0, 0.0]);
    }
    // Then the commands of two steps before, exactly as an undelayed robot takes them.
    for a in &commands[2..] {
        late.step(*a);
    }
    for a in &commands[..2] {
        now.step(*a);
    }
    assert_eq!(late.pose(), now.pose());
    assert_eq!(late.obs(), now.obs());
    // A reset empties the queue again.
    late.reset_to(start, goal, false).unwrap();
    late.step([1.0, 0.0]);
    assert_eq!(late.pose().x, -1.0);
    let text = "[world]\nwidth = 10.0\nheight = 10.0\n[robot]\naction_delay = 5000\n";
    let e = Scenario::from_toml(text, "late.toml", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("robot.action_delay") && e.contains("PHOTONAV_MAX_ACTION_DELAY"),
        "{e}"
    );
}
