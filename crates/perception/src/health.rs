//! Sensor health: is the camera's image still a picture of the cell? (docs/perception.md,
//! "Sensor health").

/// When a camera counts as faulty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HealthSettings {
    /// Blinded: more than this fraction of the pixels with a known background give no
    /// reading or read behind it.
    pub mismatch_limit: f64,
    /// Frozen: this many frames in a row bit for bit equal to the one before (0: not
    /// checked; only meaningful for a sensor with noise, whose frames always differ).
    pub frozen_frames: usize,
    /// Whether a fault stops the arm (else it is only reported).
    pub stop: bool,
}

impl Default for HealthSettings {
    fn default() -> Self {
        HealthSettings {
            mismatch_limit: 0.5,
            frozen_frames: 2,
            stop: true,
        }
    }
}

/// What is wrong with a camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorFault {
    /// The image no longer shows the background (covered lens, no returns).
    Blinded,
    /// The same image over and over.
    Frozen,
}

impl SensorFault {
    pub fn as_str(self) -> &'static str {
        match self {
            SensorFault::Blinded => "blinded",
            SensorFault::Frozen => "frozen",
        }
    }
}

/// One frame's health figures.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameHealth {
    /// Sampled pixels with a reading.
    pub valid_fraction: f64,
    /// Of the sampled pixels with a known background, those without a reading or reading
    /// behind it.
    pub background_mismatch: f64,
    /// Frames in a row identical to the one before, this one included.
    pub repeated_frames: usize,
    pub fault: Option<SensorFault>,
}

/// The state kept between frames: the last frame's fingerprint.
#[derive(Debug, Clone, Default)]
pub struct HealthMonitor {
    last: Option<[u64; LANES]>,
    repeated: usize,
}

/// Independent hash chains of a fingerprint: the multiplies of one overlap the others'.
const LANES: usize = 8;

/// A fingerprint of a depth image: FNV-1a over the bits of its values, value i into chain
/// i mod 8. A frame repeated bit for bit has the same fingerprint; any other, short of a
/// hash collision, a different one.
fn fingerprint(depth: &[f32]) -> [u64; LANES] {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut chains = [0xcbf2_9ce4_8422_2325u64; LANES];
    let mut values = depth.chunks_exact(LANES);
    for chunk in &mut values {
        for (h, z) in chains.iter_mut().zip(chunk) {
            *h = (*h ^ z.to_bits() as u64).wrapping_mul(PRIME);
        }
    }
    for (h, z) in chains.iter_mut().zip(values.remainder()) {
        *h = (*h ^ z.to_bits() as u64).wrapping_mul(PRIME);
    }
    chains
}

impl HealthMonitor {
    /// The health of a frame with `depth`, from the pipeline's counts: `sampled` pixels,
    /// `valid` with a reading, `known` with a known background, of which `mismatched` gave
    /// no reading or read behind it.
    pub fn assess(
        &mut self,
        settings: &HealthSettings,
        depth: &[f32],
        sampled: usize,
        valid: usize,
        known: usize,
        mismatched: usize,
    ) -> FrameHealth {
        let print = fingerprint(depth);
        self.repeated = if self.last == Some(print) {
            self.repeated + 1
        } else {
            0
        };
        self.last = Some(print);
        let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        let background_mismatch = ratio(mismatched, known);
        let fault = if known > 0 && background_mismatch > settings.mismatch_limit {
            Some(SensorFault::Blinded)
        } else if settings.frozen_frames > 0 && self.repeated >= settings.frozen_frames {
            Some(SensorFault::Frozen)
        } else {
            None
        };
        FrameHealth {
            valid_fraction: ratio(valid, sampled),
            background_mismatch,
            repeated_frames: self.repeated,
            fault,
        }
    }
}
