//! Polyak (soft) target updates.

use crate::param::Param;

/// `target ← (1 − τ)·target + τ·source`, element-wise (at the widest SIMD level of this CPU,
/// [`crate::simd_level`]; the numbers do not depend on it).
pub fn polyak(target: &mut [f32], source: &[f32], tau: f32) {
    assert_eq!(target.len(), source.len(), "polyak: lengths differ");
    #[cfg(target_arch = "x86_64")]
    match crate::simd_level() {
        // SAFETY: the level says this CPU has the instructions the function is built for.
        crate::SimdLevel::Avx512 => return unsafe { polyak_avx512(target, source, tau) },
        crate::SimdLevel::Avx2 => return unsafe { polyak_avx2(target, source, tau) },
        crate::SimdLevel::Baseline => {}
    }
    polyak_generic(target, source, tau)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn polyak_avx512(target: &mut [f32], source: &[f32], tau: f32) {
    polyak_generic(target, source, tau)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn polyak_avx2(target: &mut [f32], source: &[f32], tau: f32) {
    polyak_generic(target, source, tau)
}

#[inline(always)]
fn polyak_generic(target: &mut [f32], source: &[f32], tau: f32) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simd_average_matches_the_plain_loop_bit_for_bit() {
        for n in [3, 16, 33, 1000] {
            let source: Vec<f32> = (0..n).map(|k| (k as f32 * 0.37).cos()).collect();
            let mut a: Vec<f32> = (0..n).map(|k| (k as f32 * 0.11).sin()).collect();
            let mut b = a.clone();
            polyak(&mut a, &source, 0.005);
            polyak_generic(&mut b, &source, 0.005);
            assert_eq!(
                a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                b.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            );
        }
        // Hand value: 0.995 · 1 + 0.005 · 3 = 1.01.
        let mut t = [1.0f32];
        polyak(&mut t, &[3.0], 0.005);
        assert!((t[0] - 1.01).abs() < 1e-6);
    }
}
