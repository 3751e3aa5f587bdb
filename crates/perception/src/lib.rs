//! workcell-perception: what the controller knows about obstacles, from depth frames alone.
//!
//! The pipeline of Nascimento et al. (seed 002; docs/perception.md, steps 1–5), as plain
//! functions and small explicit state: [`Cloud::from_frame`] back-projects a depth frame
//! through the camera pose perception *believes*; [`SelfFilter`] removes the robot from it
//! using the measured joint angles; [`SupervisedZone`] finds the nearest point to the end
//! effector that a cluster of points supports; [`ConstantVelocityKalman`] smooths it and
//! estimates its velocity; [`occlusion_distance`] turns it into a distance that allows for what
//! the camera cannot see. Beyond the paper: a [`Background`] (declared and learned) keeps the
//! static cell out of the obstacles, [`unknown_zone`] measures what the camera cannot see of
//! a zone (and the [`UnknownPolicy`] acts on it), a [`HealthMonitor`] watches for a blinded or
//! frozen camera, and [`calibration_estimate`] checks the believed camera pose against the
//! robot's own image. [`CellOccupancy`] fuses every camera into a voxel grid of the whole
//! monitored volume, with the hazard of where a person may be. The [`StickDetector`] of Wang et al. (seed 000) finds a coloured
//! stick in the registered colour image and [`stick_to_skeleton`] measures it against the
//! robot's skeleton.
//!
//! Frames: everything is in the model's world frame (the frame of forward kinematics and the
//! controller's Jacobians), which is the robot base frame when the base sits at the origin.

mod background;
mod calibration;
mod cloud;
mod distance;
mod fusion;
mod health;
mod kalman;
mod occupancy;
mod pipeline;
mod self_filter;
mod stick;
mod tracks;
mod unknown;
mod zone;

pub use background::{
    Background, BackgroundPixel, BackgroundSettings, Comparison, DeclaredBackground,
};
pub use calibration::{
    CalibrationCheck, CalibrationEstimate, CalibrationSettings, RobotMeshes, calibration_estimate,
    calibration_estimate_on_meshes,
};
pub use fusion::{CameraView, FusedOutput, FusionSettings, fuse};
pub use health::{FrameHealth, HealthMonitor, HealthSettings, SensorFault};
pub use unknown::{PixelState, SampledImage, UnknownZone, unknown_zone};

pub use cloud::Cloud;
pub use distance::{
    ContourRadius, DistanceEstimate, Occlusion, gray_area_distance, occlusion_distance,
};
pub use kalman::{ConstantVelocityKalman, KalmanSettings};
pub use occupancy::{CellOccupancy, MonitoredVolume, OccupancySettings, OccupancyView, Voxel};
pub use pipeline::{
    ControlPoint, DistanceMode, Perception, PerceptionOutput, PerceptionSettings, PerceptionStop,
    PointEstimate, UnknownPolicy, control_points,
};
pub use self_filter::SelfFilter;
pub use stick::{
    Bone, HsvBand, Stick, StickDetector, hsv, skeleton, skeleton_into, stick_to_bones,
    stick_to_skeleton,
};
pub use tracks::{Track, TrackClass, Tracker, TrackerSettings, VoxelCluster, clusters};
pub use zone::{Nearest, SupervisedZone};
