//! The TD3 learner: targets on hand-made numbers, Critic gradients, the constraint, Polyak,
//! determinism, checkpoints, and a small learning task.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use td3::{Critic, ReplayBuffer, Td3, TrainConfig, smoothed_actions, td_targets};

fn small_config(seed: u64) -> TrainConfig {
    TrainConfig {
        seed,
        batch_size: 16,
        actor_h1: 12,
        actor_h2: 10,
        critic_hidden: [20, 16],
        ..TrainConfig::default()
    }
}

fn random_replay(seed: u64, n: usize) -> ReplayBuffer {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut rb = ReplayBuffer::new(n);
    for _ in 0..n {
        let obs: [f32; 24] = std::array::from_fn(|_| rng.random_range(0.1..10.0));
        let next: [f32; 24] = std::array::from_fn(|_| rng.random_range(0.1..10.0));
        rb.push(
            &obs,
            &[rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)],
            rng.random_range(-1.0..1.0),
            &next,
            rng.random::<f32>() < 0.1,
        );
    }
    rb
}

/// y = r + γ(1 − terminated)·min(q1', q2') with γ = 0.5:
/// [1 + 0.5·min(10, 8), 2 (terminal: no bootstrap), 3 + 0.5·min(−1, −2)] = [5, 2, 2].
#[test]
fn td_target_takes_min_of_twins_and_masks_terminals() {
    let mut y = Vec::new();
    td_targets(
        &[1.0, 2.0, 3.0],
        &[0.0, 1.0, 0.0],
        &[1, 1, 1],
        &[10.0, 5.0, -1.0],
        &[8.0, 7.0, -2.0],
        0.5,
        &mut y,
    );
    assert_eq!(y, vec![5.0, 2.0, 2.0]);
}

/// An n-step transition bootstraps with γʰ: γ = 0.5, h = 3 → 1 + 0.125·min(16, 24) = 3;
/// h = 2 and terminated → 7 (no bootstrap).
#[test]
fn n_step_target_discounts_by_the_horizon() {
    let mut y = Vec::new();
    td_targets(
        &[1.0, 7.0],
        &[0.0, 1.0],
        &[3, 2],
        &[16.0, 9.0],
        &[24.0, 9.0],
        0.5,
        &mut y,
    );
    assert_eq!(y, vec![3.0, 7.0]);
}

/// A time-limit truncation is stored as not terminated, so its target bootstraps.
#[test]
fn truncation_bootstraps_through_the_replay_buffer() {
    let mut rb = ReplayBuffer::new(4);
    rb.push(&[1.0; 24], &[0.0, 0.0], 1.0, &[1.0; 24], false); // truncated at the step limit
    let mut batch = td3::Batch::default();
    rb.sample_into(1, &mut ChaCha8Rng::seed_from_u64(0), &mut batch);
    let mut y = Vec::new();
    td_targets(
        &batch.reward,
        &batch.terminated,
        &batch.horizon,
        &[4.0],
        &[6.0],
        0.99,
        &mut y,
    );
    assert!((y[0] - (1.0 + 0.99 * 4.0)).abs() < 1e-6);
}

#[test]
fn smoothing_noise_is_clipped_then_the_action_is_clipped() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let base: Vec<f32> = (0..2000)
        .map(|i| if i % 2 == 0 { 0.0 } else { 0.9 })
        .collect();
    let mut out = Vec::new();
    smoothed_actions(&base, 10.0, 0.5, &mut rng, &mut out); // σ = 10: nearly every draw clips
    for (a, o) in base.iter().zip(&out) {
        assert!((o - a).abs() <= 0.5 + 1e-6 && o.abs() <= 1.0, "{a} → {o}");
    }
    let at_clip = out
        .iter()
        .step_by(2)
        .filter(|o| (o.abs() - 0.5).abs() < 1e-6)
        .count();
    assert!(
        at_clip > 900,
        "noise should sit at ±0.5 when σ ≫ clip: {at_clip}"
    );
    assert!(
        out.iter().skip(1).step_by(2).any(|&o| o == 1.0),
        "0.9 + 0.5 is clipped to 1"
    );
    smoothed_actions(&base, 0.0, 0.5, &mut rng, &mut out);
    assert_eq!(out, base);
}

/// Critic backward (every weight and bias) and its action gradient against central
/// differences of `Σ c ⊙ Q(s, a)`.
#[test]
fn critic_gradients_match_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut critic = Critic::new(
        snn::OBS_DIM,
        [7, 5],
        snn::encoding::default_input_scale(),
        None,
        &mut rng,
    );
    let batch = 3;
    let obs: Vec<f32> = (0..batch * 24)
        .map(|_| rng.random_range(0.1..10.0))
        .collect();
    let mut act: Vec<f32> = (0..batch * 2)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let c: Vec<f32> = (0..batch).map(|_| rng.random_range(-1.0..1.0)).collect();
    let loss = |cr: &mut Critic, a: &[f32]| -> f64 {
        cr.forward(&obs, a, batch)
            .iter()
            .zip(&c)
            .map(|(q, c)| *q as f64 * *c as f64)
            .sum()
    };
    loss(&mut critic, &act);
    critic.zero_grad();
    critic.backward(&c);
    // A second backward overwrites the gradients (did it add, they would be twice the
    // finite differences below).
    critic.backward(&c);
    let d_action = critic.backward_action(&c).to_vec();
    let eps = 1e-3;
    let check = |what: String, analytic: f32, numeric: f64| {
        assert!(
            (analytic as f64 - numeric).abs() < 2e-3 + 1e-2 * numeric.abs(),
            "{what}: backward {analytic}, numeric {numeric}"
        );
    };
    let n_params = critic.params().count();
    for pi in 0..n_params {
        let grads = critic.params().nth(pi).unwrap().grad.clone();
        assert!(
            grads.iter().any(|g| g.abs() > 1e-4),
            "param {pi}: zero gradient proves nothing"
        );
        for (i, &g) in grads.iter().enumerate() {
            let mut probe = critic.clone();
            let w0 = probe.params().nth(pi).unwrap().value[i];
            probe.params_mut().nth(pi).unwrap().value[i] = w0 + eps;
            let up = loss(&mut probe, &act);
            probe.params_mut().nth(pi).unwrap().value[i] = w0 - eps;
            let down = loss(&mut probe, &act);
            check(
                format!("param {pi}[{i}]"),
                g,
                (up - down) / (2.0 * eps as f64),
            );
        }
    }
    assert!(d_action.iter().any(|g| g.abs() > 1e-4));
    for (i, &g) in d_action.iter().enumerate() {
        let a0 = act[i];
        act[i] = a0 + eps;
        let up = loss(&mut critic.clone(), &act);
        act[i] = a0 - eps;
        let down = loss(&mut critic.clone(), &act);
        act[i] = a0;
        check(format!("dQ/da[{i}]"), g, (up - down) / (2.0 * eps as f64));
    }
}

fn all_params(agent: &Td3) -> Vec<Vec<f32>> {
    let mut v: Vec<Vec<f32>> = agent
        .actor
        .params()
        .chain(agent.actor_target.params())
        .map(|p| p.value.clone())
        .collect();
    for c in [
        &agent.critic1,
        &agent.critic2,
        &agent.critic1_target,
        &agent.critic2_target,
    ] {
        v.extend(c.params().map(|p| p.value.clone()));
    }
    v
}

#[test]
fn constraint_holds_after_every_update_and_off_switch_lets_weights_go_negative() {
    let replay = random_replay(3, 500);
    let mut agent = Td3::new(&small_config(3)).unwrap();
    let w1_before = agent.actor.fc1.weight.value.clone();
    for _ in 0..40 {
        agent.update(&replay);
        for w in [
            &agent.actor.fc1.weight,
            &agent.actor.fc2.weight,
            &agent.actor_target.fc1.weight,
            &agent.actor_target.fc2.weight,
        ] {
            assert!(w.value.iter().all(|&x| x >= 0.0));
        }
        assert!(
            agent.actor.fc1.bias.is_none()
                && agent.actor.fc2.bias.is_none()
                && agent.actor.fc3.bias.is_none()
        );
    }
    assert_ne!(
        agent.actor.fc1.weight.value, w1_before,
        "the Actor must have learned something"
    );
    let mut free = Td3::new(&TrainConfig {
        constrained: false,
        ..small_config(3)
    })
    .unwrap();
    for _ in 0..40 {
        free.update(&replay);
    }
    assert!(free.actor.fc2.weight.value.iter().any(|&x| x < 0.0));
}

/// Targets move only on Actor updates, by exactly τ of the way: after updates 1 and 2,
/// target = (1 − τ)·initial + τ·online(after update 2).
#[test]
fn polyak_targets_follow_with_tau_every_second_update() {
    let replay = random_replay(4, 300);
    let mut agent = Td3::new(&small_config(4)).unwrap();
    let t0 = agent.critic1_target.l2.weight.value.clone();
    let a0 = agent.actor_target.fc3.weight.value.clone();
    let s1 = agent.update(&replay);
    assert!(s1.actor_loss.is_none());
    assert_eq!(
        agent.critic1_target.l2.weight.value, t0,
        "no target update on a Critic-only step"
    );
    let s2 = agent.update(&replay);
    assert!(s2.actor_loss.is_some() && s2.firing_rates.is_some());
    let tau = agent.params.tau;
    for ((t, t0), w) in agent
        .critic1_target
        .l2
        .weight
        .value
        .iter()
        .zip(&t0)
        .zip(&agent.critic1.l2.weight.value)
    {
        assert!((t - ((1.0 - tau) * t0 + tau * w)).abs() < 1e-6);
    }
    for ((t, a0), w) in agent
        .actor_target
        .fc3
        .weight
        .value
        .iter()
        .zip(&a0)
        .zip(&agent.actor.fc3.weight.value)
    {
        assert!((t - ((1.0 - tau) * a0 + tau * w)).abs() < 1e-6);
    }
}

#[test]
fn same_seed_gives_bit_identical_weights_serial_or_parallel() {
    let replay = random_replay(5, 400);
    let run = |seed: u64, parallel: bool| {
        let mut agent = Td3::new(&small_config(seed)).unwrap();
        agent.set_parallel(parallel);
        for _ in 0..6 {
            agent.update(&replay);
        }
        all_params(&agent)
    };
    let a = run(7, false);
    assert_eq!(a, run(7, false));
    assert_eq!(a, run(7, true));
    assert_ne!(a, run(8, false));
}

#[test]
fn a_stochastic_layer_two_changes_the_actor_step_and_stays_seeded() {
    let replay = random_replay(5, 400);
    let run = |noise: f32| {
        let mut agent = Td3::new(&TrainConfig {
            layer2_current_noise: noise,
            ..small_config(7)
        })
        .unwrap();
        for _ in 0..6 {
            agent.update(&replay);
        }
        all_params(&agent)
    };
    let clean = run(0.0);
    let noisy = run(0.05);
    assert_eq!(noisy, run(0.05), "same seed, same noise draws");
    // all_params starts with the Actor's three weight matrices.
    assert_ne!(
        clean[..3],
        noisy[..3],
        "the Actor's step saw the noisy layer 2"
    );
}

#[test]
fn checkpoint_resume_continues_identically() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ckpt.safetensors");
    let replay = random_replay(6, 300);
    let cfg = small_config(6);
    let mut a = Td3::new(&cfg).unwrap();
    for _ in 0..3 {
        a.update(&replay);
    }
    a.save_checkpoint(&path).unwrap();
    let mut b = Td3::new(&cfg).unwrap();
    b.load_checkpoint(&path).unwrap();
    assert_eq!(b.updates(), 3);
    for _ in 0..3 {
        a.update(&replay);
        b.update(&replay);
    }
    assert_eq!(all_params(&a), all_params(&b));
    let other = Td3::new(&TrainConfig {
        actor_h1: 13,
        ..cfg
    })
    .unwrap()
    .load_checkpoint(&path)
    .unwrap_err()
    .to_string();
    assert!(other.contains("ckpt.safetensors"), "{other}");
}

/// A one-step bandit: reward −(a₀ − 0.5)² − (a₁ + 0.3)², every episode terminal. Actor and
/// Critics must find the best action quickly: this fails if the Actor gradient does not flow
/// from Q1 through the action input into the spiking Actor.
#[test]
fn learns_a_one_step_bandit() {
    let cfg = TrainConfig {
        seed: 11,
        batch_size: 64,
        actor_h1: 32,
        actor_h2: 32,
        critic_hidden: [64, 64],
        ..TrainConfig::default()
    };
    let mut agent = Td3::new(&cfg).unwrap();
    let mut explorer = td3::Explorer::new(&cfg);
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut replay = ReplayBuffer::new(10_000);
    let obs_of =
        |rng: &mut ChaCha8Rng| -> [f32; 24] { std::array::from_fn(|_| rng.random_range(2.0..6.0)) };
    let reward = |a: [f32; 2]| -(a[0] - 0.5).powi(2) - (a[1] + 0.3).powi(2);
    let probe: Vec<f32> = (0..50).flat_map(|_| obs_of(&mut rng)).collect();
    let off = |agent: &mut Td3| {
        let acts = agent.actor.forward(&probe, 50).to_vec();
        let mean = |k: usize| acts.iter().skip(k).step_by(2).sum::<f32>() / 50.0;
        (mean(0) - 0.5).abs().max((mean(1) + 0.3).abs())
    };
    assert!(
        off(&mut agent) > 0.3,
        "the untrained Actor must start far from the optimum"
    );
    for step in 0..1500u64 {
        let obs = obs_of(&mut rng);
        let a = if step < 300 {
            explorer.random_action()
        } else {
            td3::gaussian_noise(agent.act(&obs), 0.3, &mut rng)
        };
        replay.push(&obs, &a, reward(a), &obs, true);
        if step >= 300 {
            agent.update(&replay);
        }
    }
    let err = off(&mut agent);
    assert!(err < 0.15, "learned mean action is {err} from (0.5, −0.3)");
}

#[test]
fn calibration_sets_firing_and_keeps_the_target_a_copy() {
    let replay = random_replay(9, 256);
    let mut batch = td3::Batch::default();
    replay.sample_into(256, &mut ChaCha8Rng::seed_from_u64(0), &mut batch);
    let mut agent = Td3::new(&TrainConfig {
        init_firing_rate: 0.25,
        ..small_config(9)
    })
    .unwrap();
    let (r1, r2) = agent.calibrate_actor_firing(&batch.obs, 256, 0.25);
    assert!(
        (r1 - 0.25).abs() < 0.08 && (r2 - 0.25).abs() < 0.08,
        "{r1} {r2}"
    );
    let a: Vec<_> = agent.actor.params().map(|p| p.value.clone()).collect();
    let t: Vec<_> = agent
        .actor_target
        .params()
        .map(|p| p.value.clone())
        .collect();
    assert_eq!(a, t);
}
