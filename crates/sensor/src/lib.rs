//! workcell-sensor: a synthetic Kinect V2.
//!
//! [`CameraModel`] is the pinhole camera with radial distortion (projection, back-projection,
//! the ray of every pixel). [`render_ideal`] casts every pixel's ray against a
//! [`workcell_scene::Snapshot`] of posed shapes and returns the first surface: depth, normal,
//! incidence angle, the object hit and a shaded colour. [`DepthSensor::capture`] adds the
//! time-of-flight effects (axial and lateral noise, cut-offs, flying pixels, edge filter,
//! offset, dropout, frame drops, millimetre quantisation), seeded per frame and row so that
//! results do not depend on the thread count. The crate knows nothing of the physics engine;
//! of the geometry library it uses one thing, the tree of a large mesh's triangles.

mod camera;
mod draws;
mod mesh_tree;
mod philox;
mod render;
mod sensor;
mod shapes;
mod vector_units;

pub use camera::{CameraModel, distort, undistort};
pub use render::{Frame, render_ideal, render_ideal_into};
pub use sensor::{DepthSensor, axial_sigma};
pub use vector_units::{allow_wide_vector_units, wide_vector_units};
