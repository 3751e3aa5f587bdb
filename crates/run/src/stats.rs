//! The small running sums a run keeps beside its tallies: how long each part of the loop
//! takes, how far perception's estimates were off, and each camera's health over its
//! frames.

use std::collections::BTreeMap;
use std::time::Instant;

use crate::metrics::{PerceptionError, SensorHealth};

/// Running sums of a timed part of the loop.
#[derive(Default)]
pub(crate) struct Stopwatch {
    total_s: f64,
    calls: u64,
}

impl Stopwatch {
    pub fn time<T>(&mut self, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        self.total_s += start.elapsed().as_secs_f64();
        self.calls += 1;
        out
    }

    pub fn add(&mut self, seconds: f64) {
        self.total_s += seconds;
        self.calls += 1;
    }

    pub fn mean_us(&self) -> Option<f64> {
        (self.calls > 0).then(|| self.total_s / self.calls as f64 * 1e6)
    }
}

/// Sum and largest of a series of absolute errors.
#[derive(Default)]
pub(crate) struct ErrorStats {
    sum: f64,
    max: f64,
    count: u64,
}

impl ErrorStats {
    pub fn add(&mut self, error: f64) {
        self.sum += error;
        self.max = self.max.max(error);
        self.count += 1;
    }

    pub fn summary(&self) -> Option<PerceptionError> {
        (self.count > 0).then(|| PerceptionError {
            mean: self.sum / self.count as f64,
            max: self.max,
            frames: self.count,
        })
    }
}

/// One frame's health, as the camera's reader judged it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HealthSample {
    pub valid_fraction: f64,
    pub background_mismatch: f64,
    /// The fault found in this frame (`blinded`, `frozen`), if any.
    pub fault: Option<&'static str>,
    /// The largest unknown fraction over the control points (0 when not measured).
    pub unknown_max: f64,
    /// The calibration residual and the image offset (m) this frame measured.
    pub calibration: Option<(f64, f64)>,
    pub calibration_fault: bool,
}

/// A camera's health over the run.
#[derive(Debug, Default)]
pub(crate) struct HealthStats {
    frames: u64,
    /// Exposures the sensor dropped.
    pub dropped: u64,
    valid_min: f64,
    valid_sum: f64,
    mismatch_max: f64,
    unknown_max: f64,
    faults: BTreeMap<&'static str, u64>,
    residuals: Vec<f64>,
    /// The newest offset of the robot's image (m).
    offset: Option<f64>,
    calibration_fault: bool,
    /// The previous frame's exposure time and the longest gap between two frames (s).
    last_time: Option<f64>,
    longest_gap: f64,
}

impl HealthStats {
    pub fn add(&mut self, time: f64, sample: &HealthSample) {
        self.valid_min = if self.frames == 0 {
            sample.valid_fraction
        } else {
            self.valid_min.min(sample.valid_fraction)
        };
        self.frames += 1;
        self.valid_sum += sample.valid_fraction;
        self.mismatch_max = self.mismatch_max.max(sample.background_mismatch);
        self.unknown_max = self.unknown_max.max(sample.unknown_max);
        if let Some(fault) = sample.fault {
            *self.faults.entry(fault).or_insert(0) += 1;
        }
        if let Some((residual, offset)) = sample.calibration {
            self.residuals.push(residual);
            self.offset = Some(offset);
        }
        self.calibration_fault |= sample.calibration_fault;
        if let Some(last) = self.last_time {
            self.longest_gap = self.longest_gap.max(time - last);
        }
        self.last_time = Some(time);
    }

    pub fn summary(&self, camera: &str) -> Option<SensorHealth> {
        (self.frames > 0).then(|| {
            let mut residuals = self.residuals.clone();
            residuals.sort_by(f64::total_cmp);
            SensorHealth {
                camera: camera.to_string(),
                frames: self.frames,
                frames_dropped: self.dropped,
                longest_frame_gap_s: self.longest_gap,
                valid_fraction_min: self.valid_min,
                valid_fraction_mean: self.valid_sum / self.frames as f64,
                background_mismatch_max: self.mismatch_max,
                unknown_fraction_max: self.unknown_max,
                fault_frames: self
                    .faults
                    .iter()
                    .map(|(k, v)| (k.to_string(), *v))
                    .collect(),
                calibration_residual_m: residuals.get(residuals.len() / 2).copied(),
                calibration_offset_m: self.offset,
                calibration_fault: self.calibration_fault,
            }
        })
    }
}

/// The loop's own timed parts: the physics step, the controller, and the observers' work
/// on the recording events they take.
#[derive(Default)]
pub(crate) struct LoopTimes {
    pub physics: Stopwatch,
    pub control: Stopwatch,
    pub observers: Stopwatch,
}

/// What the frame pipeline counted and timed, for the metrics.
#[derive(Default)]
pub(crate) struct FrameStats {
    /// Frames captured (dropped ones not counted).
    pub captured: u64,
    pub sensing: Stopwatch,
    pub reading: Stopwatch,
    /// Fusing the cameras' newest readings, when several are read.
    pub fusing: Stopwatch,
    /// |estimated − true distance| over the frames that had both.
    pub error: ErrorStats,
    /// Each read camera's health over its frames, by camera index.
    pub health: BTreeMap<usize, HealthStats>,
}

impl FrameStats {
    /// The health of the first camera read, and with several read, each one's (else
    /// none).
    pub fn health_of(
        &self,
        scene: &workcell_scene::Scene,
    ) -> (Option<SensorHealth>, Vec<SensorHealth>) {
        let summary = |(&c, health): (&usize, &HealthStats)| health.summary(&scene.cameras[c].name);
        let first = self.health.iter().next().and_then(summary);
        let each = if self.health.len() > 1 {
            self.health.iter().filter_map(summary).collect()
        } else {
            Vec::new()
        };
        (first, each)
    }
}
