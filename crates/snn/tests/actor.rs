//! The spiking Actor against hand-computed numbers, finite differences and its model file.

use nn::tensorio;
use nn::{Dense, Surrogate};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use snn::{ActorConfig, ActorPenalties, InputEncoding, OBS_DIM, SpikingActor};

fn tiny_config(steps: usize) -> ActorConfig {
    ActorConfig {
        h1: 2,
        h2: 2,
        steps,
        beta: 0.5,
        v_th: 1.0,
        input_scale: vec![1.0; OBS_DIM],
        ..ActorConfig::default()
    }
}

/// h1 = h2 = 2, T = 2, β = 0.5, V_th = 1, obs = e₀:
/// I1 = [1.2, 0.6];  LIF1: t0 u = [1.2, 0.6] s = [1, 0] v = [0.2, 0.6];
///                         t1 u = [1.3, 0.9] s = [1, 0]
/// I2 = W2·s1 = [1.5, 0.8] both steps; LIF2: t0 u = [1.5, 0.8] s = [1, 0] v = [0.5, 0.8];
///                                           t1 u = [1.75, 1.2] s = [1, 1]
/// fc3: o0 = [0.5, 0.25], o1 = [0.5 − 1, 0.25 + 0.75] = [−0.5, 1]; mean [0, 0.625]
/// action = [tanh 0, tanh 0.625].
#[test]
fn actor_matches_hand_computation() {
    let (mut actor, obs) = hand_actor();
    let taps = actor.act_with_taps(&obs);
    assert!(taps.action[0].abs() < 1e-7, "{:?}", taps.action);
    assert!(
        (taps.action[1] - 0.625f32.tanh()).abs() < 1e-6,
        "{:?}",
        taps.action
    );
    assert_eq!(taps.layer2_current, vec![1.5, 0.8, 1.5, 0.8]);
    assert_eq!(taps.layer2_spikes, vec![1.0, 0.0, 1.0, 1.0]);
    // The batched path gives the same action for the same observation twice.
    let batch: Vec<f32> = obs.iter().chain(obs.iter()).copied().collect();
    let a = actor.forward(&batch, 2).to_vec();
    assert!((a[1] - taps.action[1]).abs() < 1e-6 && (a[3] - taps.action[1]).abs() < 1e-6);
    assert_eq!(actor.firing_rates(), (0.5, 0.75));
}

/// The hand-computed Actor of the comment above (T = 2, batch 1, h1 = h2 = 2, obs = e₀).
fn hand_actor() -> (SpikingActor, [f32; OBS_DIM]) {
    let mut w1 = vec![0.0; 2 * OBS_DIM];
    w1[0] = 1.2;
    w1[OBS_DIM] = 0.6;
    let fc1 = Dense::from_weights(w1, 2, OBS_DIM, None);
    let fc2 = Dense::from_weights(vec![1.5, 0.0, 0.8, 2.0], 2, 2, None);
    let fc3 = Dense::from_weights(vec![0.5, -1.0, 0.25, 0.75], 2, 2, None);
    let mut obs = [0.0; OBS_DIM];
    obs[0] = 1.0;
    (
        SpikingActor::from_layers(tiny_config(2), fc1, fc2, fc3),
        obs,
    )
}

/// Pre-tanh penalty on the hand Actor: z = [0, 0.625], so with no loss gradient
/// dL/dz = 2λz / 2 = [0, 0.625λ], each step gets half of it, and
/// dW3[j][k] = Σ_t (dL/dz_j / 2) · s2[t][k] with s2 = [1, 0], [1, 1]: row 1 = [0.625λ, 0.3125λ].
#[test]
fn preact_penalty_gradient_matches_hand_computation() {
    let (mut actor, obs) = hand_actor();
    actor.forward(&obs, 1);
    actor.zero_grad();
    let penalties = ActorPenalties {
        preact: 2.0,
        ..ActorPenalties::default()
    };
    actor.backward_with(&[0.0, 0.0], &penalties);
    let g3 = &actor.fc3.weight.grad;
    for (g, w) in g3.iter().zip([0.0, 0.0, 1.25, 0.625]) {
        assert!((g - w).abs() < 1e-6, "{g3:?}");
    }
    // Without penalties the same zero loss gradient moves nothing.
    actor.zero_grad();
    actor.backward(&[0.0, 0.0]);
    assert!(actor.params().all(|p| p.grad.iter().all(|g| *g == 0.0)));
}

/// Margin term on the hand Actor: i2 = [1.5, 0.8] at both steps, V_th = 1, band w = 0.6: both
/// inside, 0.5 above and 0.2 below, N = 4 currents, k = λ / (N w) = 0.5 for λ = 1.2. So
/// dL/di2 = [−0.5, +0.5] per step and dW2[j][i] = Σ_t dL/di2[t][j] · s1[t][i] with s1 = [1, 0]:
/// [−1, 0, 1, 0]. Descending it raises 1.5 and lowers 0.8, both away from V_th.
/// A band of 0.4 holds only 0.8: row 0 gets nothing.
#[test]
fn margin_penalty_gradient_matches_hand_computation() {
    for (width, want) in [(0.6, [-1.0, 0.0, 1.0, 0.0]), (0.4, [0.0, 0.0, 1.5, 0.0])] {
        let (mut actor, obs) = hand_actor();
        actor.forward(&obs, 1);
        actor.zero_grad();
        let penalties = ActorPenalties {
            margin: 1.2,
            margin_width: width,
            ..ActorPenalties::default()
        };
        actor.backward_with(&[0.0, 0.0], &penalties);
        let g2 = &actor.fc2.weight.grad;
        for (g, w) in g2.iter().zip(want) {
            assert!((g - w).abs() < 1e-5, "w = {width}: {g2:?}");
        }
        assert!(actor.fc3.weight.grad.iter().all(|g| *g == 0.0));
    }
}

fn random_obs(rng: &mut impl Rng, batch: usize) -> Vec<f32> {
    (0..batch)
        .flat_map(|_| {
            let mut o: Vec<f32> = (0..20).map(|_| rng.random_range(0.1..10.0)).collect();
            o.extend([
                rng.random_range(0.0..10.0),
                rng.random_range(-3.1..3.1),
                rng.random_range(0.0..1.0),
                rng.random_range(-1.0..1.0),
            ]);
            o
        })
        .collect()
}

/// The smooth surrogate as spike function and the reset differentiated, so the forward is
/// smooth and backward is its exact gradient; larger weights so the currents reach the
/// threshold region.
fn make_smooth(actor: &mut SpikingActor) {
    for lif in [&mut actor.lif1, &mut actor.lif2] {
        lif.smooth_forward = true;
        lif.detach_reset = false;
    }
    actor.fc1.weight.value.iter_mut().for_each(|w| *w *= 4.0);
    actor.fc2.weight.value.iter_mut().for_each(|w| *w *= 3.0);
}

/// Every weight gradient in `analytic` (one per tensor, in `params` order) against central
/// differences of `loss`, to 1% of the tensor's largest gradient.
fn assert_matches_central_differences(
    actor: &SpikingActor,
    analytic: &[Vec<f32>],
    loss: impl Fn(&mut SpikingActor) -> f64,
    label: &str,
) {
    let eps = 1e-3;
    for (li, want) in analytic.iter().enumerate() {
        let scale = want.iter().fold(0.0f32, |m, g| m.max(g.abs()));
        assert!(
            scale > 1e-4,
            "{label} layer {li}: zero gradient proves nothing"
        );
        for (i, &g) in want.iter().enumerate() {
            let mut probe = actor.clone();
            let w0 = probe.params().nth(li).unwrap().value[i];
            probe.params_mut().nth(li).unwrap().value[i] = w0 + eps;
            let up = loss(&mut probe);
            probe.params_mut().nth(li).unwrap().value[i] = w0 - eps;
            let down = loss(&mut probe);
            let num = ((up - down) / (2.0 * eps as f64)) as f32;
            assert!(
                (num - g).abs() <= 1e-2 * scale + 1e-4,
                "{label} fc{} w[{i}]: backward {g}, numeric {num}",
                li + 1
            );
        }
    }
}

/// Actor backward (tanh, mean over T, fc3, LIF2, fc2, LIF1, fc1) against central differences,
/// with the smooth surrogate as spike function and the reset differentiated, so the forward is
/// smooth and backward is its exact gradient.
#[test]
fn actor_backward_matches_finite_differences() {
    for (steps, encoding) in [
        (1, InputEncoding::Direct),
        (2, InputEncoding::SplitSigned),
        (4, InputEncoding::Direct),
    ] {
        let mut rng = ChaCha8Rng::seed_from_u64(steps as u64);
        let cfg = ActorConfig {
            h1: 6,
            h2: 5,
            steps,
            encoding,
            surrogate: Surrogate::ArcTan { slope: 2.0 },
            ..ActorConfig::default()
        };
        let mut actor = SpikingActor::new(cfg, &mut rng);
        make_smooth(&mut actor);
        let batch = 3;
        let obs = random_obs(&mut rng, batch);
        let c: Vec<f32> = (0..batch * 2)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let loss = |a: &mut SpikingActor| -> f64 {
            a.forward(&obs, batch)
                .iter()
                .zip(&c)
                .map(|(x, y)| (*x as f64) * (*y as f64))
                .sum()
        };
        loss(&mut actor);
        actor.zero_grad();
        actor.backward(&c);
        let analytic: Vec<Vec<f32>> = actor.params().map(|p| p.grad.clone()).collect();
        assert_matches_central_differences(&actor, &analytic, loss, &format!("T={steps}"));
    }
}

/// The rate and pre-tanh terms against central differences on the smooth Actor (as above):
/// L = λr · max(0, r − r*)² + λp · mean(z²), r = mean layer-2 firing, z = atanh(action).
#[test]
fn rate_and_preact_penalties_match_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let cfg = ActorConfig {
        h1: 6,
        h2: 5,
        steps: 2,
        ..ActorConfig::default()
    };
    let mut actor = SpikingActor::new(cfg, &mut rng);
    make_smooth(&mut actor);
    let batch = 3;
    let obs = random_obs(&mut rng, batch);
    let penalties = ActorPenalties {
        preact: 0.7,
        rate: 3.0,
        rate_target: 0.05,
        ..ActorPenalties::default()
    };
    let loss = |a: &mut SpikingActor| -> f64 {
        let z: Vec<f64> = a
            .forward(&obs, batch)
            .iter()
            .map(|&x| (x as f64).atanh())
            .collect();
        let r = a.firing_rates().1 as f64;
        let excess = (r - penalties.rate_target as f64).max(0.0);
        penalties.rate as f64 * excess * excess
            + penalties.preact as f64 * z.iter().map(|z| z * z).sum::<f64>() / z.len() as f64
    };
    loss(&mut actor);
    assert!(actor.firing_rates().1 > 0.1, "the rate term must be active");
    actor.zero_grad();
    actor.backward_with(&vec![0.0; batch * 2], &penalties);
    let analytic: Vec<Vec<f32>> = actor.params().map(|p| p.grad.clone()).collect();
    assert_matches_central_differences(&actor, &analytic, loss, "penalties");
}

#[test]
fn constrained_actor_has_no_bias_and_nonnegative_hidden_weights() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let actor = SpikingActor::new(ActorConfig::default(), &mut rng);
    assert!(actor.fc1.bias.is_none() && actor.fc2.bias.is_none() && actor.fc3.bias.is_none());
    assert!(
        actor
            .fc1
            .weight
            .value
            .iter()
            .chain(&actor.fc2.weight.value)
            .all(|&w| w >= 0.0)
    );
    assert!(
        actor.fc3.weight.value.iter().any(|&w| w < 0.0),
        "readout stays signed"
    );
    let names: Vec<String> = actor.tensors().into_keys().collect();
    assert_eq!(names, ["fc1.weight", "fc2.weight", "fc3.weight"]);
    let free = SpikingActor::new(
        ActorConfig {
            constrained: false,
            ..ActorConfig::default()
        },
        &mut rng,
    );
    assert!(
        free.fc1.weight.value.iter().any(|&w| w < 0.0),
        "ablation keeps signed weights"
    );
}

#[test]
fn calibration_reaches_the_target_firing_rate() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut actor = SpikingActor::new(ActorConfig::default(), &mut rng);
    let obs = random_obs(&mut rng, 256);
    actor.forward(&obs, 256);
    let (r1, r2) = actor.calibrate_firing(&obs, 256, 0.3);
    assert!(
        (r1 - 0.3).abs() < 0.05 && (r2 - 0.3).abs() < 0.05,
        "{r1} {r2}"
    );
    assert!(actor.fc1.weight.value.iter().all(|&w| w >= 0.0));
}

#[test]
fn model_file_round_trips_with_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for (encoding, lidar_clip) in [
        (InputEncoding::Direct, None),
        (InputEncoding::SplitSigned, Some(2.5)),
    ] {
        let cfg = ActorConfig {
            steps: 3,
            beta: 0.75,
            encoding,
            surrogate: Surrogate::FastSigmoid { slope: 5.0 },
            lidar_clip,
            ..ActorConfig::default()
        };
        let mut actor = SpikingActor::new(cfg.clone(), &mut rng);
        let path = dir.path().join(format!("{}.safetensors", encoding.name()));
        actor.save(&path).unwrap();
        let mut back = SpikingActor::load(&path).unwrap();
        assert_eq!(back.config, cfg);
        assert_eq!(back.fc1.weight, actor.fc1.weight);
        assert_eq!(back.fc1.weight.shape, vec![128, encoding.input_dim()]);
        let obs = random_obs(&mut rng, 1);
        assert_eq!(back.act(&obs), actor.act(&obs));
        let f = nn::TensorFile::load(&path).unwrap();
        assert_eq!(f.meta("input_encoding").unwrap(), encoding.name());
        assert_eq!(f.meta("T").unwrap(), "3");
        assert_eq!(f.meta("reset").unwrap(), "subtract");
        assert_eq!(
            f.metadata.get("lidar_clip").map(String::as_str),
            lidar_clip.map(|_| "2.5")
        );
    }
}

/// A model with an observation history keeps it through its file, reads 24 + 20·k values,
/// and its layer 1 depends on the earlier scans; a file without the key reads 24.
#[test]
fn model_file_keeps_the_observation_history() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = ActorConfig {
        history: 2,
        constrained: false,
        ..ActorConfig::default()
    };
    let mut actor = SpikingActor::with_seed(cfg.clone(), 9);
    // PyTorch's initialisation barely fires on these inputs: strengthen layer 1.
    actor.fc1.weight.value.iter_mut().for_each(|w| *w *= 20.0);
    assert_eq!((cfg.obs_dim(), cfg.input_dim()), (64, 64));
    assert_eq!(actor.fc1.weight.shape, vec![128, 64]);
    let path = dir.path().join("h2.safetensors");
    actor.save(&path).unwrap();
    let f = nn::TensorFile::load(&path).unwrap();
    assert_eq!(f.meta("obs_history").unwrap(), "2");
    let mut back = SpikingActor::load(&path).unwrap();
    assert_eq!(back.config, cfg);
    let mut obs: Vec<f32> = (0..64).map(|i| 0.5 + 0.05 * i as f32).collect();
    let taps = back.act_with_taps(&obs);
    assert_eq!(taps.action, actor.act(&obs));
    // Only the earlier scans change: the layer-2 currents move.
    obs[30..40].fill(0.2);
    assert_ne!(back.act_with_taps(&obs).layer2_current, taps.layer2_current);
    // The paper's files carry no key and read 24 values.
    let plain = SpikingActor::with_seed(ActorConfig::default(), 9);
    let p = dir.path().join("h0.safetensors");
    plain.save(&p).unwrap();
    let meta = nn::TensorFile::load(&p).unwrap().metadata;
    assert!(!meta.contains_key("obs_history"));
    assert_eq!(SpikingActor::load(&p).unwrap().config.obs_dim(), 24);
}

#[test]
fn bad_model_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let actor = SpikingActor::new(ActorConfig::default(), &mut rng);
    let write = |name: &str,
                 tensors: &tensorio::Tensors,
                 meta: &std::collections::BTreeMap<String, String>| {
        let p = dir.path().join(name);
        tensorio::save(&p, tensors, meta).unwrap();
        p
    };
    let err = |p: &std::path::Path| SpikingActor::load(p).unwrap_err().to_string();

    let mut t = actor.tensors();
    t.get_mut("fc3.weight").unwrap().0 = vec![128, 2];
    let e = err(&write("shape.safetensors", &t, &actor.metadata()));
    assert!(
        e.contains("shape.safetensors") && e.contains("fc3.weight") && e.contains("[2, 128]"),
        "{e}"
    );

    let mut m = actor.metadata();
    m.remove("beta");
    let e = err(&write("meta.safetensors", &actor.tensors(), &m));
    assert!(
        e.contains("meta.safetensors") && e.contains("`beta`"),
        "{e}"
    );

    let mut m = actor.metadata();
    m.insert("input_encoding".into(), "split-signed".into()); // fc1 is [128, 24], not 26
    let e = err(&write("enc.safetensors", &actor.tensors(), &m));
    assert!(e.contains("fc1.weight") && e.contains("[128, 26]"), "{e}");

    let mut m = actor.metadata();
    m.insert("surrogate".into(), "sigmoid".into());
    let e = err(&write("sur.safetensors", &actor.tensors(), &m));
    assert!(e.contains("surrogate") && e.contains("arctan"), "{e}");

    for bad in ["0", "-1", "far"] {
        let mut m = actor.metadata();
        m.insert("lidar_clip".into(), bad.into());
        let e = err(&write("clip.safetensors", &actor.tensors(), &m));
        assert!(
            e.contains("clip.safetensors") && e.contains("lidar_clip"),
            "{e}"
        );
    }

    let mut t = actor.tensors();
    t.get_mut("fc2.weight").unwrap().1[7] = -0.5;
    let e = err(&write("neg.safetensors", &t, &actor.metadata()));
    assert!(e.contains("fc2.weight") && e.contains("negative"), "{e}");

    let p = dir.path().join("corrupt.safetensors");
    std::fs::write(&p, b"\x10\x00\x00\x00\x00\x00\x00\x00{not json").unwrap();
    let e = err(&p);
    assert!(
        e.contains("corrupt.safetensors") && e.contains("not a valid"),
        "{e}"
    );

    let e = err(&dir.path().join("absent.safetensors"));
    assert!(e.contains("absent.safetensors"), "{e}");
}

/// The layer-2 split with a threshold "array" is the Actor itself (T = 1), and the spikes
/// the closure returns are the ones fc3 reads.
#[test]
fn layer2_split_with_threshold_equals_act() {
    let mut actor = SpikingActor::with_seed(ActorConfig::default(), 3);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let obs = random_obs(&mut rng, 20);
    for o in obs.chunks_exact(OBS_DIM) {
        let taps = actor.act_with_taps(o);
        let split = actor.act_with_layer2(o, |u| {
            u.iter().map(|&x| if x > 1.0 { 1.0 } else { 0.0 }).collect()
        });
        assert_eq!(split, taps);
        // Silencing layer 2 leaves fc3 nothing to read: action tanh(0) = 0.
        let silent = actor.act_with_layer2(o, |u| vec![0.0; u.len()]);
        assert_eq!(silent.action, [0.0, 0.0]);
        assert_eq!(silent.layer2_current, taps.layer2_current);
    }
}

/// With T > 1 the closure is called once per step with that step's currents.
#[test]
fn layer2_split_calls_once_per_step() {
    let mut cfg = tiny_config(3);
    cfg.input_scale = snn::encoding::default_input_scale();
    let actor = SpikingActor::with_seed(
        ActorConfig {
            h1: 8,
            h2: 4,
            ..cfg
        },
        1,
    );
    let mut calls = 0;
    let obs = snn::bench::sample_observation();
    let taps = actor.act_with_layer2(&obs, |u| {
        calls += 1;
        assert_eq!(u.len(), 4);
        vec![1.0; 4]
    });
    assert_eq!(calls, 3);
    assert_eq!(taps.layer2_current.len(), 12);
    assert_eq!(taps.layer2_spikes, vec![1.0; 12]);
}

/// The stochastic layer 2 (`forward_noisy`), T = 1: obs = e₀ gives s1 = [1, 0] and layer-2
/// currents [1.003, 2.0] (V_th = 1). With every current scaled by 1 + σξ, σ = 0.003, neuron 0
/// fires when ξ > −0.003 / (1.003 · 0.003), with probability Φ(0.99701) = 0.8406; neuron 1
/// always. So the layer-2 rate over a batch is (0.8406 + 1) / 2 = 0.9203, with binomial
/// standard error √(0.8406 · 0.1594 / 4000) / 2 = 0.0029 at 4,000 samples.
#[test]
fn a_noisy_layer_two_fires_near_threshold_currents_at_the_gaussian_rate() {
    let mut w1 = vec![0.0; 2 * OBS_DIM];
    w1[0] = 1.2;
    w1[OBS_DIM] = 0.6;
    let fc1 = Dense::from_weights(w1, 2, OBS_DIM, None);
    let fc2 = Dense::from_weights(vec![1.003, 0.0, 2.0, 0.0], 2, 2, None);
    let fc3 = Dense::from_weights(vec![0.5, -1.0, 0.25, 0.75], 2, 2, None);
    let mut actor = SpikingActor::from_layers(tiny_config(1), fc1, fc2, fc3);
    let mut obs = [0.0; OBS_DIM];
    obs[0] = 1.0;
    let n = 4000;
    let batch: Vec<f32> = (0..n).flat_map(|_| obs).collect();
    let clean = actor.forward(&batch, n).to_vec();
    assert_eq!(actor.firing_rates().1, 1.0);
    // σ = 0 is the plain forward, to the bit.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    assert_eq!(actor.forward_noisy(&batch, n, 0.0, &mut rng), &clean[..]);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let noisy = actor.forward_noisy(&batch, n, 0.003, &mut rng).to_vec();
    let rate = actor.firing_rates().1;
    assert!((rate - 0.9203).abs() < 4.0 * 0.0029, "layer-2 rate {rate}");
    // Same seed, same draws.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    assert_eq!(actor.forward_noisy(&batch, n, 0.003, &mut rng), &noisy[..]);
    // Far from the threshold nothing changes: at σ = 0.003 a current of 2 V_th never drops
    // below V_th, so every action takes one of the two values a clean forward can give.
    let fired = tanh_action(&[1.0, 1.0]);
    let missed = tanh_action(&[0.0, 1.0]);
    for a in noisy.chunks(2) {
        assert!(a == fired || a == missed, "{a:?}");
    }
}

/// The action of the T = 1 test Actor above for layer-2 spikes `s2`.
fn tanh_action(s2: &[f32; 2]) -> [f32; 2] {
    let z = [0.5 * s2[0] - 1.0 * s2[1], 0.25 * s2[0] + 0.75 * s2[1]];
    [z[0].tanh(), z[1].tanh()]
}
