//! `[[obstacle]]`: shapes, their parts and kinds, and the obstacles made of them.

use nalgebra::{Point3, Vector3};
use workcell_model::Pose;

use crate::motion::MotionScript;

/// A primitive shape in its own frame. Capsules and cylinders are given by their axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    Box {
        half_extents: Vector3<f64>,
    },
    Sphere {
        radius: f64,
    },
    /// A sphere-swept segment from `a` to `b`.
    Capsule {
        a: Point3<f64>,
        b: Point3<f64>,
        radius: f64,
    },
    /// A cylinder along the local z axis, centred on the origin.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
}

impl Shape {
    /// The radius of a `stick` when none is given (m): the sticks of Wang et al. (seed 000).
    pub const DEFAULT_STICK_RADIUS: f64 = 0.015;
}

/// One part of an obstacle, posed in the obstacle's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapePart {
    pub offset: Pose,
    pub shape: Shape,
}

impl ShapePart {
    /// The wall thickness of a `container` when none is given (m).
    pub const DEFAULT_CONTAINER_WALL: f64 = 0.01;

    /// A shape in the obstacle's frame.
    pub fn at_origin(shape: Shape) -> Self {
        ShapePart {
            offset: Pose::identity(),
            shape,
        }
    }

    /// An open box: a floor and four walls of thickness `wall` around an inner space of
    /// `inner` (x, y, z), open at +z. The frame's origin is the centre of the outer bottom
    /// face.
    pub fn container(inner: Vector3<f64>, wall: f64) -> Vec<ShapePart> {
        let part = |x: f64, y: f64, z: f64, hx: f64, hy: f64, hz: f64| ShapePart {
            offset: Pose::translation(x, y, z),
            shape: Shape::Box {
                half_extents: Vector3::new(hx, hy, hz),
            },
        };
        let (hx, hy, h) = (inner.x / 2.0, inner.y / 2.0, inner.z);
        let w = wall;
        let wall_z = w + h / 2.0;
        vec![
            part(0.0, 0.0, w / 2.0, hx + w, hy + w, w / 2.0),
            part(hx + w / 2.0, 0.0, wall_z, w / 2.0, hy + w, h / 2.0),
            part(-hx - w / 2.0, 0.0, wall_z, w / 2.0, hy + w, h / 2.0),
            part(0.0, hy + w / 2.0, wall_z, hx, w / 2.0, h / 2.0),
            part(0.0, -hy - w / 2.0, wall_z, hx, w / 2.0, h / 2.0),
        ]
    }
}

/// The `shape` of an obstacle, as the file names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShapeKind {
    Box,
    Sphere,
    Capsule,
    /// A capsule with a default radius, which the stick detector looks for.
    Stick,
    Cylinder,
    /// An open box: a floor and four walls.
    Container,
    /// Parts of the other kinds (but containers).
    Compound,
}

impl ShapeKind {
    /// Every kind, in the order the format lists them.
    pub const ALL: [ShapeKind; 7] = [
        ShapeKind::Box,
        ShapeKind::Sphere,
        ShapeKind::Capsule,
        ShapeKind::Stick,
        ShapeKind::Cylinder,
        ShapeKind::Container,
        ShapeKind::Compound,
    ];

    /// The scene file's spelling.
    pub fn name(self) -> &'static str {
        match self {
            ShapeKind::Box => "box",
            ShapeKind::Sphere => "sphere",
            ShapeKind::Capsule => "capsule",
            ShapeKind::Stick => "stick",
            ShapeKind::Cylinder => "cylinder",
            ShapeKind::Container => "container",
            ShapeKind::Compound => "compound",
        }
    }
}

/// A rigid object that moves as scripted (or stands still).
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    pub name: String,
    /// What the `shape` key said.
    pub kind: ShapeKind,
    pub parts: Vec<ShapePart>,
    pub colour: [f64; 3],
    /// Fraction of infrared light returned, 0..1 (low values give no depth reading).
    pub reflectivity: f64,
    pub motion: MotionScript,
    /// Part of the static cell (`static = true`): perception's declared background.
    pub is_static: bool,
}

impl Obstacle {
    /// A neutral grey.
    pub const DEFAULT_COLOUR: [f64; 3] = [0.6, 0.6, 0.6];
    pub const DEFAULT_REFLECTIVITY: f64 = 0.5;
}
