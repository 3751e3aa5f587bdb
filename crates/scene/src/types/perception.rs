//! `[perception]` and `[perception.stick]`: the depth pipeline's and the stick detector's settings.

/// Perception settings (`[perception]`).
#[derive(Debug, Clone, PartialEq)]
pub struct PerceptionConfig {
    /// The cameras perception reads (indices into the scene's cameras, in the order given;
    /// every camera of the scene unless `camera` or `cameras` names some). With more than
    /// one, their estimates are fused (docs/perception.md, "Several cameras").
    pub cameras: Vec<usize>,
    pub stride: usize,
    pub self_filter_margin: f64,
    pub zone_diameter: f64,
    pub cluster_radius: f64,
    pub cluster_min: usize,
    pub acceleration_density: f64,
    pub measurement_std: f64,
    /// The safety contour R (m), and its speed-adaptive form when `adaptive_contour`.
    pub contour_radius: f64,
    pub adaptive_contour: bool,
    pub contour_horizon: f64,
    pub contour_max: f64,
    /// The gray-area baseline instead of the occlusion cases.
    pub gray_area: bool,
    /// The background model: where it comes from, the seconds learned at the start when it
    /// is learned, and the tolerance (m, plus a multiple of the sensor's σ_z) in front of it
    /// within which a reading is background.
    pub background: BackgroundSource,
    pub background_learn_s: f64,
    pub background_tolerance: f64,
    pub background_sigma_factor: f64,
    /// What unseen parts of a zone mean, and the unknown fraction that stops the arm.
    pub unknown: UnknownSetting,
    pub unknown_stop_fraction: f64,
    /// Sensor health: whether a fault stops the arm, the background mismatch that makes a
    /// camera blinded, and the identical frames in a row that make it frozen (0: unchecked).
    pub sensor_fault_stop: bool,
    pub mismatch_limit: f64,
    pub frozen_frames: usize,
    /// The calibration check and the residual (m) above which it fails.
    pub calibration_check: CalibrationSetting,
    pub calibration_threshold: f64,
    /// The stick detector of Wang et al. (seed 000; `[perception.stick]`).
    pub stick: StickConfig,
    /// The cell's occupancy over a monitored volume (`[perception.cell]`), when given.
    pub cell: Option<CellVolume>,
}

/// `[perception.cell]`: the monitored volume of the cell's occupancy (docs/perception.md,
/// "Cell occupancy"): its corners (m, world; `None`: about the robot's base, see
/// [`CellVolume::around`]) and its voxel edge (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellVolume {
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    pub voxel: f64,
}

impl CellVolume {
    pub const DEFAULT_VOXEL: f64 = 0.05;
    /// The voxel edges allowed (m).
    pub const VOXEL_RANGE: (f64, f64) = (0.02, 0.1);
    /// The default volume reaches this far (m) from the base on either side, and this high.
    pub const DEFAULT_HALF_WIDTH: f64 = 2.0;
    pub const DEFAULT_HEIGHT: f64 = 2.5;

    /// The corners, the missing ones about a robot base at `base` (x, y): the floor up to
    /// [`CellVolume::DEFAULT_HEIGHT`], [`CellVolume::DEFAULT_HALF_WIDTH`] to either side.
    pub fn around(&self, base: [f64; 2]) -> ([f64; 3], [f64; 3]) {
        let w = Self::DEFAULT_HALF_WIDTH;
        (
            self.min.unwrap_or([base[0] - w, base[1] - w, 0.0]),
            self.max
                .unwrap_or([base[0] + w, base[1] + w, Self::DEFAULT_HEIGHT]),
        )
    }
}

impl Default for CellVolume {
    fn default() -> Self {
        CellVolume {
            min: None,
            max: None,
            voxel: Self::DEFAULT_VOXEL,
        }
    }
}

/// `[perception.stick]`: the colour band (OpenCV HSV scales) and the endpoint search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StickConfig {
    /// Exclusive hue band, h ∈ [0, 180).
    pub hue: [f64; 2],
    pub min_saturation: f64,
    pub min_value: f64,
    /// N_TH: a candidate endpoint needs more points than this within `support_radius` (m).
    pub min_support: usize,
    pub support_radius: f64,
    /// The stick's radius (m), for the correction from its visible surface to its axis.
    pub radius: f64,
    /// A frame without a detection reuses the last one seen up to this long before (s), so
    /// one missed frame (the arm hiding the stick) does not drop the obstacle.
    pub hold: f64,
}

impl Default for StickConfig {
    fn default() -> Self {
        StickConfig {
            hue: [50.0, 75.0],
            min_saturation: 90.0,
            min_value: 50.0,
            min_support: 5,
            support_radius: 0.02,
            radius: 0.015,
            hold: 0.1,
        }
    }
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        PerceptionConfig {
            cameras: Vec::new(),
            stride: 2,
            self_filter_margin: 0.03,
            zone_diameter: 1.1,
            cluster_radius: 0.03,
            cluster_min: 5,
            acceleration_density: 4.0,
            measurement_std: 0.01,
            contour_radius: 0.15,
            adaptive_contour: false,
            contour_horizon: 0.1,
            contour_max: 0.4,
            gray_area: false,
            background: BackgroundSource::Declared,
            background_learn_s: 1.0,
            background_tolerance: 0.02,
            background_sigma_factor: 4.0,
            unknown: UnknownSetting::Conservative,
            unknown_stop_fraction: 0.5,
            sensor_fault_stop: true,
            mismatch_limit: 0.5,
            frozen_frames: 2,
            calibration_check: CalibrationSetting::Start,
            calibration_threshold: 0.01,
            stick: StickConfig::default(),
            cell: None,
        }
    }
}

/// `[perception] background`: what perception takes for the static cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackgroundSource {
    /// No background: every reading off the robot is an obstacle point (the papers' method).
    Off,
    /// The floor and the `static` obstacles, as the scene declares them.
    Declared,
    /// What the camera sees in the first `background_learn_s` seconds (everything standing
    /// in view then becomes background, also what moves later).
    Learned,
    /// The declared background, refined by learning.
    Both,
}

impl BackgroundSource {
    pub fn declared(self) -> bool {
        matches!(self, BackgroundSource::Declared | BackgroundSource::Both)
    }

    pub fn learned(self) -> bool {
        matches!(self, BackgroundSource::Learned | BackgroundSource::Both)
    }
}

/// `[perception] unknown`: what the parts of a zone the camera cannot see count as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnknownSetting {
    /// Free space (the papers' method).
    Off,
    /// Obstacle points where the unseen rays enter the zone.
    Conservative,
    /// A safe stop above `unknown_stop_fraction`.
    Stop,
}

/// `[perception] calibration_check`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationSetting {
    Off,
    /// Over the first frames; the verdict holds for the run.
    Start,
    /// On every frame.
    Continuous,
}
