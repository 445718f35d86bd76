//! The margin fit of layer 2 against hand-computed steps and its promise: the same
//! decisions, fewer currents near V_th.

use nn::Dense;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use snn::margin::{
    MarginError, MarginFit, band_stats, fit_layer2, layer1_spikes, layer2_decisions,
    near_threshold, round_to_grid,
};
use snn::{ActorConfig, OBS_DIM, SpikingActor};

/// h1 = 2, h2 = 1, V_th = 1, fc2 = [0.6, 0.5].
fn one_neuron() -> SpikingActor {
    let cfg = ActorConfig {
        h1: 2,
        h2: 1,
        input_scale: vec![1.0; OBS_DIM],
        ..ActorConfig::default()
    };
    SpikingActor::from_layers(
        cfg,
        Dense::from_weights(vec![0.0; 2 * OBS_DIM], 2, OBS_DIM, None),
        Dense::from_weights(vec![0.6, 0.5], 1, 2, None),
        Dense::from_weights(vec![1.0, -1.0], 2, 1, None),
    )
}

/// States s₁ = [1, 0], [0, 1], [1, 1] give u = 0.6, 0.5, 1.1: decisions no, no, yes, at
/// distances 0.4, 0.5 and 0.1 from V_th. With margin 0.2 only the third is in the band.
const S1: [f32; 6] = [1.0, 0.0, 0.0, 1.0, 1.0, 1.0];

#[test]
fn band_stats_count_by_hand() {
    let actor = one_neuron();
    let reference = layer2_decisions(&actor.fc2, &S1, 3, 1.0);
    assert_eq!(reference, [false, false, true]);
    let s = band_stats(&actor.fc2, &S1, 3, &reference, 1.0, 0.2);
    assert_eq!(
        (s.samples, s.in_band, s.flipped, s.states_changed),
        (3, 1, 0, 0)
    );
    assert!((s.firing - 1.0 / 3.0).abs() < 1e-12);
    // Against the opposite decisions every state has flipped.
    let flipped = band_stats(&actor.fc2, &S1, 3, &[true, true, false], 1.0, 0.2);
    assert_eq!((flipped.flipped, flipped.states_changed), (3, 3));
}

/// Only the third state is inside the band: hinge r = 0.2 − (1.1 − 1) = 0.1, y = +1, so
/// ∂L/∂u₃ = −2·0.1/3 and ∂L/∂w = ∂L/∂u₃·[1, 1] < 0. Adam's first step moves every weight by
/// lr against the sign of its gradient: fc2 = [0.61, 0.51].
#[test]
fn first_step_matches_hand_computation() {
    let mut actor = one_neuron();
    let fit = MarginFit {
        margin: 0.2,
        steps: 1,
        lr: 0.01,
        anchor: 0.0,
        quantize: 0,
    };
    let report = fit_layer2(&mut actor, &S1, 3, &fit, |_, _| {}).unwrap();
    let w = &actor.fc2.weight.value;
    assert!(
        (w[0] - 0.61).abs() < 1e-6 && (w[1] - 0.51).abs() < 1e-6,
        "{w:?}"
    );
    // Loss at step 0: r² = 0.01 on one of three states.
    assert!(
        (report.loss[0].1 - 0.01 / 3.0).abs() < 1e-7,
        "{:?}",
        report.loss
    );
}

/// Run to convergence the fit clears the band and keeps all three decisions: it needs
/// w₀ + w₁ ≥ 1.2 with w₀ ≤ 0.8 and w₁ ≤ 0.8, which exists (e.g. 0.6 + 0.6).
#[test]
fn converged_fit_clears_the_band_by_hand() {
    let mut actor = one_neuron();
    let fit = MarginFit {
        margin: 0.2,
        steps: 400,
        lr: 0.01,
        anchor: 0.0,
        quantize: 0,
    };
    let report = fit_layer2(&mut actor, &S1, 3, &fit, |_, _| {}).unwrap();
    assert_eq!(report.before.in_band, 1);
    assert_eq!((report.after.in_band, report.after.flipped), (0, 0));
    let w = &actor.fc2.weight.value;
    assert!(w[0] + w[1] >= 1.2 - 1e-3 && w[0] <= 0.8 + 1e-3 && w[1] <= 0.8 + 1e-3);
}

/// A random constrained Actor on random observations: the fit keeps almost every decision,
/// clears the inner quarter of the band (the currents a noisy laser gets wrong most often) on
/// its own states and on states it never saw, and keeps fc2 ≥ 0.
#[test]
fn fit_keeps_decisions_and_clears_the_inner_band_on_unseen_states() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut actor = SpikingActor::with_seed(ActorConfig::default(), 11);
    // States on a low-dimensional family like a robot's (a wall at some distance,
    // curvature and bearing, a goal tied to it), so that a fit on 3,000 can carry to others.
    let obs = |rng: &mut ChaCha8Rng, n: usize| -> Vec<f32> {
        (0..n)
            .flat_map(|_| {
                let (d, a, b) = (
                    rng.random_range(0.5..6.0f32),
                    rng.random_range(0.0..4.0f32),
                    rng.random_range(-3.1..3.1f32),
                );
                let mut o: Vec<f32> = (0..20)
                    .map(|k| (d + a * (k as f32 * 0.3 + b).cos()).clamp(0.2, 10.0))
                    .collect();
                o.extend([2.0 * d, b, 0.5, 0.25 * a]);
                o
            })
            .collect()
    };
    let (n, m) = (3000, 1000);
    let fit_obs = obs(&mut rng, n);
    actor.calibrate_firing(&fit_obs, n, 0.5);
    let s1 = layer1_spikes(&actor, &fit_obs, n).unwrap();
    let s1_new = layer1_spikes(&actor, &obs(&mut rng, m), m).unwrap();
    let v_th = actor.config.v_th;
    let margin = 0.02;
    let inner = [margin / 4.0];
    let near = |a: &SpikingActor, s: &[f32], k| near_threshold(&a.fc2, s, k, v_th, &inner)[0];
    let (fit_before, new_before) = (near(&actor, &s1, n), near(&actor, &s1_new, m));
    let fit = MarginFit {
        margin,
        steps: 300,
        lr: 1e-4,
        anchor: 0.0,
        quantize: 0,
    };
    let report = fit_layer2(&mut actor, &s1, n, &fit, |_, _| {}).unwrap();
    let (fit_after, new_after) = (near(&actor, &s1, n), near(&actor, &s1_new, m));
    assert!(
        fit_before > 1000 && new_before > 300,
        "{fit_before} {new_before}"
    );
    assert!(
        fit_after * 20 < fit_before,
        "fitted {fit_before} → {fit_after}"
    );
    assert!(
        new_after * 2 < new_before,
        "unseen {new_before} → {new_after}"
    );
    assert!(report.after.in_band < report.before.in_band);
    assert!(
        report.after.flipped * 100 < report.after.samples,
        "{:?}",
        report.after
    );
    assert!(actor.fc2.weight.value.iter().all(|&w| w >= 0.0));
    // The loss falls.
    let (first, last) = (report.loss[0].1, report.loss.last().unwrap().1);
    assert!(last < 0.5 * first, "{first} → {last}");
}

#[test]
fn bad_settings_and_multi_step_actors_are_errors() {
    let mut actor = one_neuron();
    for (fit, field) in [
        (
            MarginFit {
                margin: 0.0,
                ..MarginFit::default()
            },
            "margin",
        ),
        (
            MarginFit {
                margin: f32::NAN,
                ..MarginFit::default()
            },
            "margin",
        ),
        (
            MarginFit {
                lr: -1.0,
                ..MarginFit::default()
            },
            "lr",
        ),
        (
            MarginFit {
                anchor: f32::INFINITY,
                ..MarginFit::default()
            },
            "anchor",
        ),
        (
            MarginFit {
                quantize: 1_001,
                ..MarginFit::default()
            },
            "quantize",
        ),
    ] {
        match fit_layer2(&mut actor, &S1, 3, &fit, |_, _| {}) {
            Err(MarginError::Setting(f, _)) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    assert!(matches!(
        fit_layer2(&mut actor, &S1[..4], 3, &MarginFit::default(), |_, _| {}),
        Err(MarginError::Setting("states", _))
    ));
    let two_steps = SpikingActor::with_seed(
        ActorConfig {
            steps: 2,
            ..ActorConfig::default()
        },
        0,
    );
    assert_eq!(
        layer1_spikes(&two_steps, &[0.5; OBS_DIM], 1),
        Err(MarginError::NotOneStep(2))
    );
}

/// `quantize = 1`: q = V_th / 1.5 = 2/3. With no Adam step the fit only rounds, [0.6, 0.5]
/// → [2/3, 2/3], and the three states' currents 2/3, 2/3, 4/3 keep their decisions, each
/// q/2 = 1/3 from V_th — as does every other input (0, 2/3, 4/3 are all there are).
#[test]
fn a_grid_of_one_step_rounds_by_hand() {
    let mut actor = one_neuron();
    let fit = MarginFit {
        margin: 0.2,
        steps: 0,
        lr: 0.01,
        anchor: 0.0,
        quantize: 1,
    };
    assert_eq!(fit.quantum(1.0), Some(2.0 / 3.0));
    let report = fit_layer2(&mut actor, &S1, 3, &fit, |_, _| {}).unwrap();
    let w = &actor.fc2.weight.value;
    assert!(w.iter().all(|w| (w - 2.0 / 3.0).abs() < 1e-6), "{w:?}");
    assert_eq!((report.after.flipped, report.after.in_band), (0, 0));
}

/// A random constrained Actor fitted with `quantize = 33` (q = V_th/33.5): its weights are
/// whole multiples of q, no current of 2,000 random binary layer-1 patterns (inputs no state
/// produced) lies within q/2 of V_th, and training through the rounding flips at least a fifth
/// fewer decisions than rounding the original weights does (measured: 11,332 against 15,584
/// of 256,000).
#[test]
fn a_grid_keeps_every_input_clear_of_the_threshold() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut actor = SpikingActor::with_seed(ActorConfig::default(), 13);
    let n = 2000;
    let obs: Vec<f32> = (0..n * OBS_DIM)
        .map(|_| rng.random_range(0.2..6.0f32))
        .collect();
    actor.calibrate_firing(&obs, n, 0.5);
    let s1 = layer1_spikes(&actor, &obs, n).unwrap();
    let v_th = actor.config.v_th;
    let fit = MarginFit {
        margin: 0.03,
        steps: 300,
        lr: 1e-3,
        anchor: 0.0,
        quantize: 33,
    };
    let q = fit.quantum(v_th).unwrap();
    let reference = layer2_decisions(&actor.fc2, &s1, n, v_th);
    let mut naive = actor.fc2.clone();
    round_to_grid(&actor.fc2.weight.value, q, &mut naive.weight.value);
    let naive_flips = band_stats(&naive, &s1, n, &reference, v_th, 0.0).flipped;
    let report = fit_layer2(&mut actor, &s1, n, &fit, |_, _| {}).unwrap();
    for &w in &actor.fc2.weight.value {
        let k = w / q;
        assert!(
            w >= 0.0 && (k - k.round()).abs() < 1e-4,
            "{w} is not on the grid"
        );
    }
    let h1 = actor.config.h1;
    let patterns: Vec<f32> = (0..n * h1)
        .map(|_| f32::from(u8::from(rng.random_bool(0.5))))
        .collect();
    let clear = near_threshold(&actor.fc2, &patterns, n, v_th, &[0.5 * q - 1e-4])[0];
    assert_eq!(clear, 0, "currents within q/2 of V_th");
    assert!(
        report.after.flipped * 5 < naive_flips * 4,
        "fitted {} against rounded {naive_flips}",
        report.after.flipped
    );
}
