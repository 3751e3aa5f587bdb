//! Philox4x32-10 (Salmon, Moraes, Dror and Shaw, "Parallel random numbers: as easy as 1, 2,
//! 3", SC 2011): a counter-based generator. Four 32-bit words of output are a keyed
//! bijection of a 128-bit counter, so the noise of any pixel is computed from its own
//! coordinates, in any order, on any thread, and many pixels at a time (docs/sensor.md,
//! "Random streams").
//!
//! [`philox_lanes`] evaluates 32 counters side by side, in AVX2 where the CPU has it.

/// The round multipliers and the Weyl key increments of Philox4x32.
const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;

/// Rounds: the authors' recommended count, with a margin over the fewest that pass their
/// statistical tests.
const ROUNDS: usize = 10;

/// The high and low halves of the 64-bit product a · b.
#[inline(always)]
fn mul_hi_lo(a: u32, b: u32) -> (u32, u32) {
    let product = u64::from(a) * u64::from(b);
    ((product >> 32) as u32, product as u32)
}

/// Philox4x32-10 of one counter under `key`.
#[inline(always)]
pub(crate) fn philox(counter: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    let [mut x0, mut x1, mut x2, mut x3] = counter;
    let [mut k0, mut k1] = key;
    for round in 0..ROUNDS {
        if round > 0 {
            k0 = k0.wrapping_add(W0);
            k1 = k1.wrapping_add(W1);
        }
        let (hi0, lo0) = mul_hi_lo(M0, x0);
        let (hi1, lo1) = mul_hi_lo(M1, x2);
        (x0, x1, x2, x3) = (hi1 ^ x1 ^ k0, lo1, hi0 ^ x3 ^ k1, lo0);
    }
    [x0, x1, x2, x3]
}

/// Blocks computed side by side by [`philox_lanes`]: four AVX2 registers of eight, so that
/// the multiplies of one register overlap the others' (a round's chain of multiply, blend
/// and xor is several times longer than the multiplier's issue interval).
pub(crate) const LANES: usize = 32;

/// Philox4x32-10 of `LANES` counters at once: lane j's counter is `(c0[j], c1, c2, c3)`
/// (the first word per lane, the others shared), its output words `out[0][j]` to
/// `out[3][j]`. With AVX2 the lanes go through the rounds eight to a register; without
/// it, one after the other. The words are the same either way.
#[inline]
pub(crate) fn philox_lanes(c0: &[u32; LANES], tail: [u32; 3], key: [u32; 2]) -> [[u32; LANES]; 4] {
    #[cfg(target_arch = "x86_64")]
    if crate::vector_units::wide_vector_units() {
        // SAFETY: the CPU has AVX2.
        return unsafe { philox_lanes_avx2(c0, tail, key) };
    }
    let mut out = [[0; LANES]; 4];
    for (j, &c) in c0.iter().enumerate() {
        let [a, b, c, d] = philox([c, tail[0], tail[1], tail[2]], key);
        (out[0][j], out[1][j], out[2][j], out[3][j]) = (a, b, c, d);
    }
    out
}

/// [`philox_lanes`] in AVX2: `_mm256_mul_epu32` multiplies the even 32-bit lanes into
/// 64-bit products; the odd lanes, shifted down, give the other four.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn philox_lanes_avx2(
    c0: &[u32; LANES],
    [c1, c2, c3]: [u32; 3],
    key: [u32; 2],
) -> [[u32; LANES]; 4] {
    use std::arch::x86_64::*;
    const REGISTERS: usize = LANES / 8;
    /// The high and low halves of m · x per 32-bit lane.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn mul_hi_lo(m: __m256i, x: __m256i) -> (__m256i, __m256i) {
        let even = _mm256_mul_epu32(m, x);
        let odd = _mm256_mul_epu32(m, _mm256_srli_epi64::<32>(x));
        let lo = _mm256_blend_epi32::<0b1010_1010>(even, _mm256_slli_epi64::<32>(odd));
        let hi = _mm256_blend_epi32::<0b1010_1010>(_mm256_srli_epi64::<32>(even), odd);
        (hi, lo)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn splat(x: u32) -> __m256i {
        _mm256_set1_epi32(x as i32)
    }
    // SAFETY: unaligned loads of eight u32 each from within an array of LANES.
    let mut x0: [__m256i; REGISTERS] =
        std::array::from_fn(|r| unsafe { _mm256_loadu_si256(c0[8 * r..].as_ptr().cast()) });
    let (mut x1, mut x2, mut x3) = (
        [splat(c1); REGISTERS],
        [splat(c2); REGISTERS],
        [splat(c3); REGISTERS],
    );
    let (m0, m1) = (splat(M0), splat(M1));
    let [mut k0, mut k1] = key;
    for round in 0..ROUNDS {
        if round > 0 {
            k0 = k0.wrapping_add(W0);
            k1 = k1.wrapping_add(W1);
        }
        let (k0v, k1v) = (splat(k0), splat(k1));
        for r in 0..REGISTERS {
            let (hi0, lo0) = mul_hi_lo(m0, x0[r]);
            let (hi1, lo1) = mul_hi_lo(m1, x2[r]);
            (x0[r], x1[r], x2[r], x3[r]) = (
                _mm256_xor_si256(_mm256_xor_si256(hi1, x1[r]), k0v),
                lo1,
                _mm256_xor_si256(_mm256_xor_si256(hi0, x3[r]), k1v),
                lo0,
            );
        }
    }
    let mut out = [[0u32; LANES]; 4];
    for (row, x) in out.iter_mut().zip([x0, x1, x2, x3]) {
        for (r, x) in x.iter().enumerate() {
            // SAFETY: an unaligned store of eight u32 within an array of LANES.
            unsafe { _mm256_storeu_si256(row[8 * r..].as_mut_ptr().cast(), *x) };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn philox_gives_the_published_known_answers() {
        // The known-answer vectors of the authors' Random123 distribution for
        // Philox4x32-10.
        for (counter, key, expected) in [
            (
                [0, 0, 0, 0],
                [0, 0],
                [0x6627_e8d5, 0xe169_c58d, 0xbc57_ac4c, 0x9b00_dbd8],
            ),
            (
                [u32::MAX; 4],
                [u32::MAX; 2],
                [0x408f_276d, 0x41c8_3b0e, 0xa20b_c7c6, 0x6d54_51fd],
            ),
            (
                [0x243f_6a88, 0x85a3_08d3, 0x1319_8a2e, 0x0370_7344],
                [0xa409_3822, 0x299f_31d0],
                [0xd16c_fe09, 0x94fd_cceb, 0x5001_e420, 0x2412_6ea1],
            ),
        ] {
            assert_eq!(philox(counter, key), expected, "counter {counter:x?}");
        }
    }

    #[test]
    fn lanes_give_what_one_counter_at_a_time_gives() {
        let c0: [u32; LANES] = std::array::from_fn(|j| 1000 + 37 * j as u32);
        let (rest, key) = ([7, 0xdead_beef, 3], [0x1234_5678, 0x9abc_def0]);
        let wide = crate::vector_units::wide_vector_units();
        let out = philox_lanes(&c0, rest, key);
        crate::vector_units::allow_wide_vector_units(false);
        let narrow = philox_lanes(&c0, rest, key);
        crate::vector_units::allow_wide_vector_units(true);
        assert_eq!(out, narrow, "AVX2 ({wide}) and one lane at a time agree");
        for j in 0..LANES {
            let one = philox([c0[j], rest[0], rest[1], rest[2]], key);
            assert_eq!(
                [out[0][j], out[1][j], out[2][j], out[3][j]],
                one,
                "lane {j}"
            );
        }
    }
}
