//! Polyak (soft) target updates.

use crate::param::Param;

/// `target ← (1 − τ)·target + τ·source`, element-wise.
pub fn polyak(target: &mut [f32], source: &[f32], tau: f32) {
    assert_eq!(target.len(), source.len(), "polyak: lengths differ");
    for (t, &s) in target.iter_mut().zip(source) {
        *t = (1.0 - tau) * *t + tau * s;
    }
}

/// [`polyak`] over matching lists of tensors (a target network and its online network).
pub fn polyak_params<'a, 'b>(
    target: impl IntoIterator<Item = &'a mut Param>,
    source: impl IntoIterator<Item = &'b Param>,
    tau: f32,
) {
    let mut source = source.into_iter();
    for t in target {
        let s = source
            .next()
            .expect("polyak: target has more tensors than source");
        polyak(&mut t.value, &s.value, tau);
    }
    assert!(
        source.next().is_none(),
        "polyak: source has more tensors than target"
    );
}
