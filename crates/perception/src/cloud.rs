//! Depth frame → 3-D points.

use nalgebra::Point3;
use workcell_sensor::{CameraModel, Frame};

/// Points seen by a camera, with the pixel each came from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cloud {
    pub points: Vec<Point3<f64>>,
    /// Row-major pixel index of each point in its frame.
    pub pixels: Vec<usize>,
}

impl Cloud {
    /// The points of every `stride`-th pixel of every `stride`-th row that has a reading
    /// (depth > 0), back-projected through `camera`: the camera model with the pose
    /// perception believes, which may differ from the true one by a calibration error.
    pub fn from_frame(frame: &Frame, camera: &CameraModel, stride: usize) -> Cloud {
        let mut cloud = Cloud::default();
        cloud.fill_from_frame(frame, camera, stride);
        cloud
    }

    /// [`Cloud::from_frame`] into an existing cloud, reusing its memory.
    pub fn fill_from_frame(&mut self, frame: &Frame, camera: &CameraModel, stride: usize) {
        assert!(stride >= 1, "a stride of at least one pixel");
        assert_eq!(
            (frame.width, frame.height),
            (camera.width(), camera.height()),
            "the frame comes from this camera"
        );
        self.points.clear();
        self.pixels.clear();
        for v in (0..frame.height).step_by(stride) {
            for u in (0..frame.width).step_by(stride) {
                let i = frame.index(u, v);
                let z = frame.depth[i];
                if z > 0.0 {
                    self.points.push(camera.back_project_pixel(u, v, z as f64));
                    self.pixels.push(i);
                }
            }
        }
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Keeps the points for which `keep` is true (with their pixels).
    pub fn retain(&mut self, mut keep: impl FnMut(&Point3<f64>) -> bool) {
        let mut kept = 0;
        for i in 0..self.points.len() {
            if keep(&self.points[i]) {
                self.points[kept] = self.points[i];
                self.pixels[kept] = self.pixels[i];
                kept += 1;
            }
        }
        self.points.truncate(kept);
        self.pixels.truncate(kept);
    }
}
