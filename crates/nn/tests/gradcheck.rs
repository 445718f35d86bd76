//! Every backward pass against central finite differences.
//!
//! The LIF checks run the smooth surrogate `σ` as the spike function (`smooth_forward`), and
//! with the reset not detached, so that forward is differentiable and its exact derivative is
//! what backward computes.

use nn::{Dense, Lif, Surrogate, activation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const EPS: f32 = 1e-3;

fn randn(rng: &mut impl Rng, n: usize, scale: f32) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-scale..scale)).collect()
}

/// Central difference of `loss` with respect to `values[i]`, for every `i`.
fn numeric_grad(values: &mut [f32], mut loss: impl FnMut(&[f32]) -> f64) -> Vec<f32> {
    (0..values.len())
        .map(|i| {
            let v0 = values[i];
            values[i] = v0 + EPS;
            let up = loss(values);
            values[i] = v0 - EPS;
            let down = loss(values);
            values[i] = v0;
            ((up - down) / (2.0 * EPS as f64)) as f32
        })
        .collect()
}

fn assert_close(what: &str, analytic: &[f32], numeric: &[f32]) {
    assert_eq!(analytic.len(), numeric.len());
    let scale = numeric.iter().fold(0.0f32, |m, x| m.max(x.abs())).max(1e-3);
    for (i, (a, n)) in analytic.iter().zip(numeric).enumerate() {
        assert!(
            (a - n).abs() <= 5e-3 * scale + 1e-3,
            "{what}[{i}]: backward {a}, finite difference {n}"
        );
    }
    assert!(
        scale > 1e-3,
        "{what}: gradient is all zero, the check proves nothing"
    );
}

fn weighted_sum(y: &[f32], c: &[f32]) -> f64 {
    y.iter().zip(c).map(|(&a, &b)| a as f64 * b as f64).sum()
}

/// Loss `Σ c ⊙ tanh(relu(x·Wᵀ + b))` through a dense layer, ReLU and tanh.
#[test]
fn dense_relu_tanh_backward_matches_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (batch, i, o) = (3, 5, 4);
    for bias in [true, false] {
        let mut layer = Dense::new(i, o, bias, &mut rng);
        let mut x = randn(&mut rng, batch * i, 2.0);
        let c = randn(&mut rng, batch * o, 1.0);
        let forward = |layer: &Dense, x: &[f32]| {
            let mut y = vec![0.0; batch * o];
            layer.forward(x, batch, &mut y);
            activation::relu(&mut y);
            let r = y.clone();
            activation::tanh(&mut y);
            (r, y)
        };
        let (r, y) = forward(&layer, &x);
        let mut dy = c.clone();
        activation::tanh_backward(&y, &mut dy);
        activation::relu_backward(&r, &mut dy);
        let mut dx = vec![0.0; batch * i];
        layer.zero_grad();
        layer.backward(&x, &dy, batch, Some(&mut dx));

        let num_dx = numeric_grad(&mut x.clone(), |x| weighted_sum(&forward(&layer, x).1, &c));
        assert_close("dx", &dx, &num_dx);
        let mut w = layer.weight.value.clone();
        let num_dw = numeric_grad(&mut w, |w| {
            let mut l = layer.clone();
            l.weight.value.copy_from_slice(w);
            weighted_sum(&forward(&l, &x).1, &c)
        });
        assert_close("dW", &layer.weight.grad, &num_dw);
        if bias {
            let mut b = layer.bias.as_ref().unwrap().value.clone();
            let num_db = numeric_grad(&mut b, |b| {
                let mut l = layer.clone();
                l.bias.as_mut().unwrap().value.copy_from_slice(b);
                weighted_sum(&forward(&l, &x).1, &c)
            });
            assert_close("db", &layer.bias.as_ref().unwrap().grad, &num_db);
        }
        // Input gradient restricted to columns 3..5 equals those columns of the full one.
        let mut cols = vec![0.0; batch * 2];
        layer.input_grad_cols(&dy, batch, 3..5, &mut cols);
        for r in 0..batch {
            assert_eq!(&cols[r * 2..r * 2 + 2], &dx[r * i + 3..r * i + 5]);
        }
        x.clear();
    }
}

/// Loss `Σ_t c_t ⊙ s_t` of LIF spikes driven by `x·Wᵀ`, the same current at every step.
fn lif_check(steps: usize, surrogate: Surrogate, repeated: bool) {
    let mut rng = ChaCha8Rng::seed_from_u64(7 + steps as u64);
    let (batch, i, n) = (2, 4, 5);
    let lif = Lif {
        beta: 0.7,
        v_th: 1.0,
        surrogate,
        detach_reset: false,
        smooth_forward: true,
    };
    let layer = Dense::new(i, n, false, &mut rng);
    let mut x = randn(&mut rng, batch * i, 3.0);
    let c = randn(&mut rng, steps * batch * n, 1.0);
    let rows = batch * n;
    // Non-repeated: the current at step t is x_t·Wᵀ with x_t = x·(1 + t/2), so each step differs.
    let currents = |w: &[f32], x: &[f32]| {
        let mut l = layer.clone();
        l.weight.value.copy_from_slice(w);
        let mut cur = vec![0.0; if repeated { rows } else { steps * rows }];
        for t in 0..if repeated { 1 } else { steps } {
            let xt: Vec<f32> = x.iter().map(|v| v * (1.0 + t as f32 / 2.0)).collect();
            l.forward(&xt, batch, &mut cur[t * rows..(t + 1) * rows]);
        }
        cur
    };
    let loss = |w: &[f32], x: &[f32]| {
        let cur = currents(w, x);
        let mut s = vec![0.0; steps * rows];
        let mut u = vec![0.0; steps * rows];
        lif.forward(&cur, steps, &mut s, &mut u);
        weighted_sum(&s, &c)
    };
    let w0 = layer.weight.value.clone();
    let cur = currents(&w0, &x);
    let mut s = vec![0.0; steps * rows];
    let mut u = vec![0.0; steps * rows];
    lif.forward(&cur, steps, &mut s, &mut u);
    let mut di = vec![0.0; cur.len()];
    lif.backward(&u, &c, steps, &mut di);
    let mut l = layer.clone();
    l.zero_grad();
    let mut dx = vec![0.0; batch * i];
    for t in 0..if repeated { 1 } else { steps } {
        let k = 1.0 + t as f32 / 2.0;
        let xt: Vec<f32> = x.iter().map(|v| v * k).collect();
        let mut dxt = vec![0.0; batch * i];
        l.backward(&xt, &di[t * rows..(t + 1) * rows], batch, Some(&mut dxt));
        dx.iter_mut().zip(&dxt).for_each(|(a, b)| *a += k * b);
    }
    let what = format!("T={steps} {} repeated={repeated}", surrogate.name());
    let num_dw = numeric_grad(&mut w0.clone(), |w| loss(w, &x));
    assert_close(&format!("{what} dW"), &l.weight.grad, &num_dw);
    let num_dx = numeric_grad(&mut x.clone(), |x| loss(&w0, x));
    assert_close(&format!("{what} dx"), &dx, &num_dx);
    x.clear();
}

#[test]
fn lif_bptt_matches_finite_differences_for_t_1_2_4() {
    for steps in [1, 2, 4] {
        for surrogate in [
            Surrogate::ArcTan { slope: 2.0 },
            Surrogate::FastSigmoid { slope: 1.5 },
        ] {
            lif_check(steps, surrogate, true);
            lif_check(steps, surrogate, false);
        }
    }
}

/// One neuron, two steps, numbers worked out by hand (reset detached, Heaviside forward):
/// β = 0.5, V_th = 1, I = [0.8, 0.9] → u = [0.8, 1.3], s = [0, 1];
/// loss = s₀ + s₁ → dI₁ = σ'(0.3), dI₀ = σ'(−0.2) + β·σ'(0.3), with arctan α = 2:
/// σ'(x) = 1 / (1 + (πx)²).
#[test]
fn lif_two_steps_by_hand() {
    let lif = Lif::new(0.5, 1.0, Surrogate::ArcTan { slope: 2.0 });
    let (mut s, mut u) = ([0.0; 2], [0.0; 2]);
    lif.forward(&[0.8, 0.9], 2, &mut s, &mut u);
    assert_eq!(s, [0.0, 1.0]);
    assert!(
        (u[0] - 0.8).abs() < 1e-6 && (u[1] - 1.3).abs() < 1e-6,
        "{u:?}"
    );
    let mut di = [0.0; 2];
    lif.backward(&u, &[1.0, 1.0], 2, &mut di);
    let pi = std::f32::consts::PI;
    let g1 = 1.0 / (1.0 + (0.3 * pi).powi(2));
    let g0 = 1.0 / (1.0 + (0.2 * pi).powi(2));
    assert!((di[1] - g1).abs() < 1e-5, "{di:?}");
    assert!((di[0] - (g0 + 0.5 * g1)).abs() < 1e-5, "{di:?}");
    // A third step after the spike starts from v = 1.3 − 1 = 0.3: u = 0.15 + 0.9.
    let (mut s, mut u) = ([0.0; 3], [0.0; 3]);
    lif.forward(&[0.8, 0.9, 0.9], 3, &mut s, &mut u);
    assert!((u[2] - 1.05).abs() < 1e-6 && s[2] == 1.0, "{u:?} {s:?}");
}

#[test]
fn surrogate_formulas_at_known_points() {
    let a = Surrogate::ArcTan { slope: 2.0 };
    assert!((a.grad(0.0) - 1.0).abs() < 1e-6);
    assert!((a.grad(1.0 / std::f32::consts::PI) - 0.5).abs() < 1e-6);
    let f = Surrogate::FastSigmoid { slope: 1.0 };
    assert!((f.grad(0.0) - 1.0).abs() < 1e-6);
    assert!((f.grad(-1.0) - 0.25).abs() < 1e-6);
    assert!((a.smooth(0.0) - 0.5).abs() < 1e-6 && (f.smooth(0.0) - 0.5).abs() < 1e-6);
}
