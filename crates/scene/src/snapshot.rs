//! The posed geometry of the cell at one instant: what a camera sees and what distances are
//! measured against. The simulator fills it; the sensor renders it without knowing the
//! physics engine.

use std::sync::Arc;

use workcell_model::{BodyId, Pose, TriangleMesh};

use crate::types::Shape;

/// What a shape belongs to. The sensor writes it per pixel as the ground-truth label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ObjectId {
    /// The floor plane z = 0.
    Floor,
    /// A body of the robot.
    Robot(BodyId),
    /// An obstacle, by its index in `Scene::obstacles`.
    Obstacle(usize),
    /// One part (index into `PART_NAMES`) of a person (index in `Scene::people`).
    Person { person: usize, part: usize },
}

impl ObjectId {
    /// True for the robot's own bodies.
    pub fn is_robot(self) -> bool {
        matches!(self, ObjectId::Robot(_))
    }
}

/// A shape posed in the world, with what it belongs to and how it looks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosedShape {
    pub object: ObjectId,
    pub shape: Shape,
    /// Pose of the shape's own frame in the world.
    pub pose: Pose,
    /// RGB in 0..1.
    pub colour: [f64; 3],
    /// Fraction of infrared light returned, 0..1.
    pub reflectivity: f64,
}

/// A triangle mesh posed in the world (a robot link's surface), with what it belongs to
/// and how it looks.
#[derive(Debug, Clone, PartialEq)]
pub struct PosedMesh {
    pub object: ObjectId,
    /// The triangles in the mesh's own frame, counter-clockwise seen from outside.
    pub mesh: Arc<TriangleMesh>,
    /// Pose of the mesh's frame in the world.
    pub pose: Pose,
    /// RGB in 0..1.
    pub colour: [f64; 3],
    /// Fraction of infrared light returned, 0..1.
    pub reflectivity: f64,
}

/// Every shape in the cell at one tick.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    pub tick: u64,
    pub shapes: Vec<PosedShape>,
    /// Triangle meshes, rendered like the shapes (`[robot] seen_as = "meshes"`).
    pub meshes: Vec<PosedMesh>,
}
