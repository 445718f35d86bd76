//! Adam, Polyak and the projection on hand-derived numbers.

use nn::{Adam, Param, polyak, polyak_params};

/// β₁ = 0.9, β₂ = 0.999, gradients +1 then −1:
/// step 1: m = 0.1, v = 0.001, Δ = −lr·(0.1/0.1)/(√0.001/√0.001 + ε) ≈ −lr;
/// step 2: m = −0.01, v = 0.001999, bias corrections 0.19 and 0.001999,
/// Δ = −lr·(−0.01/0.19)/1 = +lr·0.0526316.
#[test]
fn adam_first_two_steps_by_hand() {
    let lr = 0.01;
    let mut p = Param::new(vec![1.0], &[1]);
    let mut adam = Adam::new([&p], lr);
    p.grad[0] = 1.0;
    adam.step([&mut p]);
    assert!((p.value[0] - (1.0 - lr)).abs() < 1e-6, "{}", p.value[0]);
    p.grad[0] = -1.0;
    adam.step([&mut p]);
    let want = 1.0 - lr + lr * 0.01 / 0.19;
    assert!((p.value[0] - want).abs() < 1e-6, "{} vs {want}", p.value[0]);
    assert_eq!(adam.steps(), 2);
}

#[test]
fn polyak_moves_a_fraction_tau() {
    let mut t = vec![1.0, -2.0];
    polyak(&mut t, &[3.0, 2.0], 0.25);
    assert_eq!(t, vec![1.5, -1.0]);
    let mut tp = [Param::new(vec![0.0; 3], &[3])];
    let sp = [Param::new(vec![1.0, 2.0, 4.0], &[3])];
    polyak_params(tp.iter_mut(), sp.iter(), 0.5);
    assert_eq!(tp[0].value, vec![0.5, 1.0, 2.0]);
}

#[test]
fn projection_clamps_only_negative_entries() {
    let mut p = Param::new(vec![-1.0, 0.0, 2.5, -1e-9], &[2, 2]);
    p.project_nonnegative();
    assert_eq!(p.value, vec![0.0, 0.0, 2.5, 0.0]);
}

/// A gradient that stops: m decays by β₁ per step and must reach exactly 0 instead of
/// lingering as a (slow) subnormal float.
#[test]
fn adam_moments_never_go_subnormal() {
    let mut p = Param::new(vec![0.5], &[1]);
    let mut adam = Adam::new([&p], 1e-3);
    p.grad[0] = 1e-3;
    adam.step([&mut p]);
    p.grad[0] = 0.0;
    for _ in 0..2000 {
        adam.step([&mut p]);
        let (_, m, v) = adam.state();
        assert!(!m[0][0].is_subnormal() && !v[0][0].is_subnormal());
    }
    assert_eq!(adam.state().1[0][0], 0.0);
    assert!(p.value[0].is_finite());
}
