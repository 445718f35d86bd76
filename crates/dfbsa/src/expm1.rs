//! e^z − 1 without branches or library calls, so that a loop over lanes of it vectorises
//! ([`crate::lanes`]). (The one-laser integrator keeps the library's `exp_m1`; the two agree
//! to a few ulp, so lanes and one laser agree to rounding, not to the bit.)
//!
//! The series is evaluated with fused multiply-adds (`mul_add`, exactly rounded, so every
//! CPU gives the same bits; the lanes' kernels are compiled where the CPU has FMA units).
//!
//! Range reduction z = k·ln 2 + r with k = round(z / ln 2) and |r| ≤ ln 2 / 2 (Cody–Waite:
//! ln 2 split in two so k·ln2_hi is exact), then e^r − 1 by its Taylor series to r¹³
//! (truncation below 10⁻¹⁷ relative at |r| = ln 2 / 2; Estrin's scheme, a shallow tree of
//! fused multiply-adds, not Horner's chain) and e^z − 1 = 2^k·(e^r − 1) + (2^k − 1);
//! for |z| < ln 2 / 2, k = 0 and the result is the series itself, so small arguments keep
//! their relative accuracy. Below −50 the result is −1 to the last bit; above 709 it is +∞
//! (e^z overflows at 709.78; every step that large is rejected anyway); NaN stays NaN. Agrees with the C library's `expm1` to a few ulp
//! (tested below).

/// ln 2 to 32 bits: k·LN2_HI is exact for |k| < 2¹¹.
const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000);
/// ln 2 − LN2_HI.
const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76);
/// 1.5·2⁵²: adding and subtracting it rounds to the nearest integer, and the integer sits in
/// the low bits of the sum.
const ROUND: f64 = 6_755_399_441_055_744.0;

/// e^z − 1 (see the module docs).
#[inline(always)]
pub(crate) fn exp_m1(z: f64) -> f64 {
    let x = z.clamp(-50.0, 709.0);
    let shifted = x * std::f64::consts::LOG2_E + ROUND;
    let k = shifted - ROUND;
    // The rounded k as an integer, from the sum's low bits (no float-to-int conversion,
    // which AVX2 lacks for 64-bit lanes).
    let ki = (shifted.to_bits() as i64).wrapping_sub(ROUND.to_bits() as i64);
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // e^r − 1 = r·p(r), p(r) = Σ_{k=0}^{12} r^k/(k+1)!, by Estrin's scheme: pairs, quads and
    // octets of terms combined with r², r⁴, r⁸, so the chain of dependent operations is five
    // deep instead of Horner's twelve (the kernel of `crate::lanes` waits on it twice a step).
    const C: [f64; 13] = [
        1.0,
        0.5,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let q01 = C[1].mul_add(r, C[0]);
    let q23 = C[3].mul_add(r, C[2]);
    let q45 = C[5].mul_add(r, C[4]);
    let q67 = C[7].mul_add(r, C[6]);
    let q89 = C[9].mul_add(r, C[8]);
    let q1011 = C[11].mul_add(r, C[10]);
    let q0_3 = q23.mul_add(r2, q01);
    let q4_7 = q67.mul_add(r2, q45);
    let q8_11 = q1011.mul_add(r2, q89);
    let q8_12 = C[12].mul_add(r4, q8_11);
    let q0_7 = q4_7.mul_add(r4, q0_3);
    let p = q8_12.mul_add(r8, q0_7);
    let q = p * r;
    let two_k = f64::from_bits(((ki + 1023) as u64) << 52);
    let v = two_k * q + (two_k - 1.0);
    // A NaN z needs no test of its own: it made x, r and so v NaN.
    if z > 709.0 { f64::INFINITY } else { v }
}

#[cfg(test)]
mod tests {
    use super::exp_m1;

    /// Distance in units of the last place (same-signed values; 0 for ±0).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            0
        } else {
            (a.to_bits() as i64).abs_diff(b.to_bits() as i64)
        }
    }

    #[test]
    fn agrees_with_the_c_library_to_a_few_ulp() {
        let mut worst = 0;
        // Logarithmic sweep of both signs from 1e-300 to 700, plus the reduction's edges.
        let mut zs = vec![
            0.0,
            -0.0,
            0.5 * std::f64::consts::LN_2,
            -0.3465,
            0.3466,
            1e-8,
        ];
        let mut m = 1e-300;
        while m < 700.0 {
            zs.push(m);
            zs.push(-m);
            m *= 1.013;
        }
        for z in zs {
            let (a, b) = (exp_m1(z), z.exp_m1());
            let d = ulps(a, b);
            assert!(d <= 4, "z = {z:e}: {a:e} vs {b:e} ({d} ulp)");
            worst = worst.max(d);
        }
        eprintln!("worst {worst} ulp");
    }

    #[test]
    fn ends_of_the_range_are_exact() {
        assert_eq!(exp_m1(0.0), 0.0);
        assert_eq!(exp_m1(-60.0), -1.0);
        assert_eq!(exp_m1(-1e300), -1.0);
        assert_eq!(exp_m1(709.5), f64::INFINITY);
        assert_eq!(exp_m1(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp_m1(f64::NEG_INFINITY), -1.0);
        assert!(exp_m1(f64::NAN).is_nan());
        // 1e-20: e^z − 1 = z to the last bit.
        assert_eq!(exp_m1(1e-20), 1e-20);
        // 709: just below overflow, finite and close to e^709.
        let big = exp_m1(709.0);
        assert!(big.is_finite() && (big / 709f64.exp() - 1.0).abs() < 1e-14);
    }
}
