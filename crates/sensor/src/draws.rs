//! Fast random draws for the noise model: a ChaCha8 stream whose 32-bit words become
//! standard normals through a quantile table, and chances through integer thresholds.
//!
//! A frame needs several normals per pixel. The table turns each 16-bit half of a word into
//! Φ⁻¹((k + ½) / 2¹⁶), the midpoint quantile of one of 2¹⁶ equally likely bins: the
//! distribution is the standard normal resolved to 2⁻¹⁶ in probability, cut at ±4.32σ
//! (its variance is 0.99998). That is several times cheaper than drawing each normal
//! exactly, and it consumes a fixed number of words per draw, so streams stay aligned.

use std::sync::OnceLock;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

const LEVELS: usize = 1 << 16;

/// Φ⁻¹ at the midpoints of the 2¹⁶ equally likely bins.
fn quantiles() -> &'static [f32] {
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    TABLE.get_or_init(|| {
        (0..LEVELS)
            .map(|k| inverse_normal_cdf((k as f64 + 0.5) / LEVELS as f64) as f32)
            .collect()
    })
}

/// Φ⁻¹(p) for 0 < p < 1: Acklam's rational approximation (relative error below 1.2e-9).
pub(crate) fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - LOW {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Draws from one seeded stream.
pub(crate) struct Draws {
    rng: ChaCha8Rng,
    table: &'static [f32],
    /// The unused half of the last word drawn for normals.
    spare: Option<u16>,
}

impl Draws {
    pub(crate) fn new(rng: ChaCha8Rng) -> Self {
        Draws {
            rng,
            table: quantiles(),
            spare: None,
        }
    }

    /// A standard normal (see the module notes).
    #[inline]
    pub(crate) fn normal(&mut self) -> f64 {
        let level = match self.spare.take() {
            Some(level) => level,
            None => {
                let word = self.rng.next_u32();
                self.spare = Some((word >> 16) as u16);
                word as u16
            }
        };
        self.table[level as usize] as f64
    }

    /// Two standard normals from one word: the same as two calls of [`Draws::normal`] when
    /// no half word is left over, without the bookkeeping.
    #[inline]
    pub(crate) fn normal_pair(&mut self) -> (f64, f64) {
        debug_assert!(self.spare.is_none(), "a half word is left over");
        let word = self.rng.next_u32();
        (
            self.table[(word & 0xffff) as usize] as f64,
            self.table[(word >> 16) as usize] as f64,
        )
    }

    /// True with probability `p` (to 2⁻³²).
    #[inline]
    pub(crate) fn chance(&mut self, p: f64) -> bool {
        (self.rng.next_u32() as f64) < p * 4_294_967_296.0
    }

    /// Uniform in [0, 1) (to 2⁻²⁴).
    #[inline]
    pub(crate) fn unit(&mut self) -> f32 {
        (self.rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_inverse_cdf_matches_known_quantiles() {
        for (p, x) in [
            (0.5, 0.0),
            (0.975, 1.959_963_984_540_054),
            (0.841_344_746_068_542_9, 1.0),
            (0.001, -3.090_232_306_167_813_5),
            (1e-6, -4.753_424_308_822_899),
        ] {
            let got = inverse_normal_cdf(p);
            assert!(
                (got - x).abs() < 1e-8 * x.abs().max(1.0),
                "Φ⁻¹({p}) = {got}, not {x}"
            );
        }
    }

    #[test]
    fn table_normals_have_the_moments_of_the_standard_normal() {
        let mut draws = Draws::new(ChaCha8Rng::seed_from_u64(7));
        let n = 400_000;
        let samples: Vec<f64> = (0..n).map(|_| draws.normal()).collect();
        let mean = samples.iter().sum::<f64>() / n as f64;
        let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let beyond_two = samples.iter().filter(|x| x.abs() > 2.0).count() as f64 / n as f64;
        assert!(mean.abs() < 0.005, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
        // P(|X| > 2) = 0.0455 for the standard normal.
        assert!(
            (beyond_two - 0.0455).abs() < 0.002,
            "P(|X| > 2) = {beyond_two}"
        );
        let chances = (0..n).filter(|_| draws.chance(0.25)).count() as f64 / n as f64;
        assert!((chances - 0.25).abs() < 0.003, "{chances}");
        let units: Vec<f32> = (0..1000).map(|_| draws.unit()).collect();
        assert!(units.iter().all(|u| (0.0..1.0).contains(u)));
    }
}
