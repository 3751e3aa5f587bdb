//! The noise model's random numbers: a counter-based stream (Philox4x32-10, see
//! [`crate::philox`]) whose words are a function of the camera's seed, the frame, the
//! pixel and what the draw is for (docs/sensor.md, "Random streams"). Every pixel's draws
//! are thus the same whatever thread makes them, in whatever order, and a row's are made
//! many pixels at a time.
//!
//! A 32-bit word becomes a chance through an integer threshold, a uniform number through
//! its top 24 bits, and standard normals through a quantile table: each 16-bit half of a
//! word is Φ⁻¹((k + ½) / 2¹⁶), the midpoint quantile of one of 2¹⁶ equally likely bins, so
//! the distribution is the standard normal resolved to 2⁻¹⁶ in probability, cut at ±4.32σ
//! (its variance is 0.99998), several times cheaper than an exact normal.

use std::sync::OnceLock;

use crate::philox::{LANES, philox, philox_lanes};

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

/// What a draw is for: the last word of its counter, so that the effects' draws are
/// independent of each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub(crate) enum Draw {
    /// Whether the whole frame is dropped (pixel 0 only).
    FrameDrop = 0,
    /// The two normals of a ray's lateral jitter.
    Lateral = 1,
    /// The normal of the axial noise.
    Axial = 2,
    /// Whether the pixel drops out.
    Dropout = 3,
    /// Whether a pixel at a depth edge returns a mixed depth, and where between the two.
    FlyingChance = 4,
    FlyingMix = 5,
}

/// Pixels whose words one call of [`philox_lanes`] gives: four words of each block.
const PIXELS_PER_CALL: usize = 4 * LANES;

/// A camera's noise stream. The pixels are taken 128 at a time: pixel i's word for draw d
/// in frame f is word (i mod 128) div 32 of the Philox4x32-10 block of counter
/// ((i div 128)·32 + i mod 32, f's low and high 32 bits, d), under the key the camera's
/// seed gives. So 128 consecutive pixels from a multiple of 128 are the four words of 32
/// blocks, word by word.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NoiseStream {
    key: [u32; 2],
    table: &'static [f32],
}

impl NoiseStream {
    /// The stream of a camera whose seed is `seed`.
    pub(crate) fn new(seed: u64) -> Self {
        NoiseStream {
            key: [seed as u32, (seed >> 32) as u32],
            table: quantiles(),
        }
    }

    /// The counter words after the first: the frame and the draw.
    #[inline(always)]
    fn counter_tail(frame: u64, draw: Draw) -> [u32; 3] {
        [frame as u32, (frame >> 32) as u32, draw as u32]
    }

    /// Pixel `pixel`'s word for `draw` in frame `frame`.
    #[inline(always)]
    pub(crate) fn word(&self, frame: u64, draw: Draw, pixel: usize) -> u32 {
        let [c1, c2, c3] = Self::counter_tail(frame, draw);
        let counter = (pixel / PIXELS_PER_CALL * LANES + pixel % LANES) as u32;
        philox([counter, c1, c2, c3], self.key)[pixel % PIXELS_PER_CALL / LANES]
    }

    /// The words for `draw` in frame `frame` of the pixels from `first` on: `out[j]` is
    /// pixel `first + j`'s, as [`NoiseStream::word`] gives it.
    #[inline(always)]
    pub(crate) fn words(&self, frame: u64, draw: Draw, first: usize, out: &mut [u32]) {
        let end = first + out.len();
        let tail = Self::counter_tail(frame, draw);
        let mut call = first / PIXELS_PER_CALL;
        while call * PIXELS_PER_CALL < end {
            let counters: [u32; LANES] = std::array::from_fn(|j| (call * LANES + j) as u32);
            let blocks = philox_lanes(&counters, tail, self.key);
            let covered = blocks.as_flattened();
            let start = call * PIXELS_PER_CALL;
            let (from, to) = (first.max(start), end.min(start + PIXELS_PER_CALL));
            out[from - first..to - first].copy_from_slice(&covered[from - start..to - start]);
            call += 1;
        }
    }

    /// The standard normals of a word's low and high halves (see the module notes).
    #[inline(always)]
    pub(crate) fn normal_pair(&self, word: u32) -> (f64, f64) {
        (
            self.table[(word & 0xffff) as usize] as f64,
            self.table[(word >> 16) as usize] as f64,
        )
    }

    /// The standard normal of a word's low half.
    #[inline(always)]
    pub(crate) fn normal(&self, word: u32) -> f64 {
        self.table[(word & 0xffff) as usize] as f64
    }
}

/// Whether a word says yes to a chance `p` (to 2⁻³²).
#[inline(always)]
pub(crate) fn chance(word: u32, p: f64) -> bool {
    (word as f64) < p * 4_294_967_296.0
}

/// A word as a uniform number in [0, 1) (to 2⁻²⁴).
#[inline(always)]
pub(crate) fn unit(word: u32) -> f32 {
    (word >> 8) as f32 * (1.0 / 16_777_216.0)
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn a_row_of_words_is_what_each_pixel_draws_alone() {
        let stream = NoiseStream::new(0x0123_4567_89ab_cdef);
        for (first, n) in [(0, 512), (3, 1), (5, 70), (1021, 3), (4096, 0)] {
            let mut out = vec![0; n];
            stream.words(9, Draw::Axial, first, &mut out);
            for (j, &word) in out.iter().enumerate() {
                assert_eq!(
                    word,
                    stream.word(9, Draw::Axial, first + j),
                    "pixel {}",
                    first + j
                );
            }
        }
    }

    /// The sample correlation of `a` and `b`.
    fn correlation(a: &[f64], b: &[f64]) -> f64 {
        let n = a.len() as f64;
        let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
        let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
        let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
        let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
        cov / (va * vb).sqrt()
    }

    #[test]
    fn table_normals_have_the_moments_of_the_standard_normal() {
        let stream = NoiseStream::new(7);
        let n = 400_000;
        let mut words = vec![0; n];
        stream.words(0, Draw::Lateral, 0, &mut words);
        let samples: Vec<f64> = words
            .iter()
            .flat_map(|&w| {
                let (a, b) = stream.normal_pair(w);
                [a, b]
            })
            .collect();
        let m = samples.len() as f64;
        let mean = samples.iter().sum::<f64>() / m;
        let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / m;
        let beyond_two = samples.iter().filter(|x| x.abs() > 2.0).count() as f64 / m;
        assert!(mean.abs() < 0.005, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
        // P(|X| > 2) = 0.0455 for the standard normal.
        assert!(
            (beyond_two - 0.0455).abs() < 0.002,
            "P(|X| > 2) = {beyond_two}"
        );
        let chances = words.iter().filter(|&&w| chance(w, 0.25)).count() as f64 / n as f64;
        assert!((chances - 0.25).abs() < 0.003, "{chances}");
        assert!(words.iter().all(|&w| (0.0..1.0).contains(&unit(w))));
    }

    #[test]
    fn neighbours_frames_and_effects_draw_independently() {
        // 3σ of a correlation over n pairs is 3 / √n.
        let (stream, n) = (NoiseStream::new(11), 100_000);
        let normals = |frame: u64, draw: Draw, first: usize| -> Vec<f64> {
            let mut words = vec![0; n];
            stream.words(frame, draw, first, &mut words);
            words.iter().map(|&w| stream.normal(w)).collect()
        };
        let here = normals(4, Draw::Axial, 0);
        let limit = 3.0 / (n as f64).sqrt();
        for (what, other) in [
            ("the next pixel", normals(4, Draw::Axial, 1)),
            ("the pixel a row of 512 on", normals(4, Draw::Axial, 512)),
            ("the next frame", normals(5, Draw::Axial, 0)),
            ("another effect", normals(4, Draw::Lateral, 0)),
        ] {
            let r = correlation(&here, &other);
            assert!(r.abs() < limit, "correlation with {what}: {r}");
        }
        let other_camera = NoiseStream::new(12);
        let mut words = vec![0; n];
        other_camera.words(4, Draw::Axial, 0, &mut words);
        let there: Vec<f64> = words.iter().map(|&w| stream.normal(w)).collect();
        let r = correlation(&here, &there);
        assert!(r.abs() < limit, "correlation with another camera: {r}");
    }
}
