//! `[record]`: what a recording logs and how often.

/// What the recorder logs and how often.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordSettings {
    /// Geometry and scalar plots, per second of simulated time.
    pub rate_hz: f64,
    /// Depth images, per second of simulated time (0 = none).
    pub depth_rate_hz: f64,
    /// With each depth image, a point cloud coloured by ground-truth label from every
    /// `cloud_stride`-th pixel of every `cloud_stride`-th row (1 = full resolution, 0 = none).
    pub cloud_stride: u64,
}

impl Default for RecordSettings {
    fn default() -> Self {
        RecordSettings {
            rate_hz: 30.0,
            depth_rate_hz: 5.0,
            cloud_stride: 4,
        }
    }
}
