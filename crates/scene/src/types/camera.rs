//! `[[camera]]`: a depth camera's intrinsics, pose, rate, latency, sensor effects and faults.

use workcell_model::Pose;

/// Pinhole intrinsics and optional radial distortion k₁, k₂, k₃.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub distortion: [f64; 3],
}

impl Intrinsics {
    /// The most pixels a camera may have (2048 × 2048; the Kinect V2 has 217 088).
    pub const MAX_PIXELS: u64 = 2048 * 2048;

    /// The Kinect V2 depth camera: 512 × 424, f = 365.456, c = (254.878, 205.395).
    pub const KINECT_V2: Intrinsics = Intrinsics {
        width: 512,
        height: 424,
        fx: 365.456,
        fy: 365.456,
        cx: 254.878,
        cy: 205.395,
        distortion: [0.0; 3],
    };
}

/// Which sensor effects a camera simulates, and their parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseSettings {
    /// Axial (depth) Gaussian noise σ_z(z, θ).
    pub axial: bool,
    /// Lateral jitter of the ray, standard deviation in mm.
    pub lateral_mm: f64,
    /// Mixed depths at discontinuities.
    pub flying_pixels: bool,
    /// Drop pixels whose 3×3 neighbourhood jumps by more than `edge_threshold_m`.
    pub edge_filter: bool,
    pub edge_threshold_m: f64,
    /// Constant depth offset in metres.
    pub offset_m: f64,
    /// Probability that a pixel has no reading.
    pub pixel_dropout: f64,
    /// Probability that a whole frame is lost.
    pub frame_drop: f64,
    /// No reading beyond this incidence angle (degrees).
    pub grazing_limit_deg: f64,
    /// No reading on surfaces less reflective than this.
    pub min_reflectivity: f64,
    /// Round depths to whole millimetres.
    pub quantize: bool,
}

impl NoiseSettings {
    /// These settings with every effect that varies or biases a reading off (no noise,
    /// jitter, flying pixels, edge filter, offset, dropout, frame drops or millimetre
    /// steps); the cut-offs (range, grazing, reflectivity) stay.
    pub fn without_noise(self) -> NoiseSettings {
        NoiseSettings {
            axial: false,
            lateral_mm: 0.0,
            flying_pixels: false,
            edge_filter: false,
            offset_m: 0.0,
            pixel_dropout: 0.0,
            frame_drop: 0.0,
            quantize: false,
            ..self
        }
    }
}

impl Default for NoiseSettings {
    fn default() -> Self {
        NoiseSettings {
            axial: true,
            lateral_mm: 1.6,
            flying_pixels: true,
            edge_filter: false,
            edge_threshold_m: 0.05,
            offset_m: 0.0,
            pixel_dropout: 0.0,
            frame_drop: 0.0,
            grazing_limit_deg: 80.0,
            min_reflectivity: 0.05,
            quantize: true,
        }
    }
}

/// A depth camera in the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub name: String,
    pub intrinsics: Intrinsics,
    /// Pose of the optical frame (x right, y down, z forward) in the world.
    pub pose: Pose,
    /// Pose the perception believes (differs from `pose` by the calibration error).
    pub believed_pose: Pose,
    pub rate_hz: f64,
    /// Delay between exposure and delivery, in ticks.
    pub latency_ticks: u64,
    /// Valid depth range (m).
    pub range: (f64, f64),
    pub noise: NoiseSettings,
    /// Faults scheduled during the run (`[[camera.fault]]`).
    pub faults: Vec<CameraFault>,
}

/// A camera fault over an interval of simulated time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraFault {
    pub kind: CameraFaultKind,
    /// Start and end (s); frames exposed in [start, end) are affected.
    pub start: f64,
    pub end: f64,
}

/// What a camera fault does to the frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraFaultKind {
    /// The lens is covered: no pixel gives a reading.
    Covered,
    /// The camera keeps sending the last frame it took before the fault.
    Frozen,
}

impl Camera {
    /// The fault affecting a frame exposed at `time`, if any.
    pub fn fault_at(&self, time: f64) -> Option<CameraFaultKind> {
        self.faults
            .iter()
            .find(|f| f.start <= time && time < f.end)
            .map(|f| f.kind)
    }

    /// The longest age (s) of a camera's newest frame in normal operation: two frame
    /// intervals (one frame may be lost) plus the latency, at least 0.2 s. The default of
    /// the controllers' `stale_after`.
    pub fn stale_limit(&self, step: f64) -> f64 {
        (2.0 / self.rate_hz + self.latency_ticks as f64 * step).max(Self::MIN_STALE_LIMIT)
    }

    /// The least [`Camera::stale_limit`] (s).
    pub const MIN_STALE_LIMIT: f64 = 0.2;

    /// Frames per second (the Kinect V2's depth stream).
    pub const DEFAULT_RATE_HZ: f64 = 30.0;
    /// Exposure to delivery, in ticks.
    pub const DEFAULT_LATENCY_TICKS: u64 = 0;
    /// Valid depth range (m): the Kinect V2's.
    pub const DEFAULT_RANGE: (f64, f64) = (0.5, 4.5);
    /// The world direction `look_at` keeps up in the image.
    pub const DEFAULT_UP: [f64; 3] = [0.0, 0.0, 1.0];
}
