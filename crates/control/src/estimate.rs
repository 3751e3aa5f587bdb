//! What perception last told the controller: per robot point the nearest obstacle point,
//! its distance and velocity, and whether it asks for a stop.

use nalgebra::{Point3, Vector3};
use workcell_model::BodyId;

use crate::safe_stop::SafeStopReason;

/// One point of the robot and the obstacle nearest to it, as perception estimated them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlPointEstimate {
    /// The body the control point is fixed to.
    pub body: BodyId,
    /// The control point in the body's frame.
    pub offset: Point3<f64>,
    /// The obstacle point (world).
    pub obstacle: Point3<f64>,
    /// The distance to use (occlusion handling included; may be below the direct distance).
    pub distance: f64,
    /// The obstacle point's estimated velocity (m/s, world; zero when not estimated).
    pub obstacle_velocity: Vector3<f64>,
    /// What the obstacle point belongs to, as far as the source knows.
    pub kind: ObstacleKind,
}

/// What an estimated obstacle point belongs to: a depth camera cannot tell, the
/// simulation's ground truth can.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObstacleKind {
    Unknown,
    Person,
    /// An object that is not a person (a box, a fixture, a tool).
    Object,
    /// Space no camera sees where a person may be (the cell's occupancy).
    Unseen,
}

/// What perception last told the controller.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObstacleEstimate {
    /// Simulated time of the camera frame it came from (s).
    pub frame_time: f64,
    /// One entry per control point that has an obstacle in its zone.
    pub points: Vec<ControlPointEstimate>,
    /// Perception's own request to stop the arm (it cannot trust or see enough), if any.
    pub stop: Option<SafeStopReason>,
    /// For the speed and separation supervisor (the controllers act on `points`): from the
    /// whole cell's occupancy, when it is kept, per robot capsule its nearest voxel where a
    /// person may be; from the ground truth, every robot body against every person part.
    pub cell: Vec<ControlPointEstimate>,
}
