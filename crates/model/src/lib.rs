//! workcell-model: robot models from URDF and the rigid-body algorithms every other
//! workcell crate builds on.
//!
//! * [`Model`]: the immutable kinematic tree (bodies, joints, inertias, limits, frames,
//!   collision capsules), built from URDF by [`Model::from_urdf_file`]. Fixed joints are merged
//!   into their parent body; every URDF link stays addressable as a [`LinkFrame`].
//! * [`Data`]: everything that changes with the state (link poses, work buffers). The
//!   algorithms take `q`, `q̇`, `q̈` explicitly and write into caller-owned outputs; they do
//!   not allocate.
//! * Kinematics: [`Model::forward_kinematics`], [`Model::point_jacobian`] (world-aligned,
//!   linear rows first), [`Model::point_jdot_qdot`].
//! * Dynamics: [`Model::inverse_dynamics`] (RNEA), [`Model::mass_matrix`] (CRBA),
//!   [`Model::gravity_torques`], [`Model::coriolis_torques`].
//! * [`linalg`]: damped pseudo-inverse, null-space projectors, task-space inertia.
//! * Segment queries: [`closest_on_segment`], [`closest_between_segments`].
//!
//! ```
//! use nalgebra::{DMatrix, DVector, Matrix6xX};
//! use workcell_model::{Data, Model};
//!
//! let model = Model::from_robot_name("iiwa14").unwrap();
//! let mut data = Data::new(&model);
//! let q = DVector::from_vec(vec![0.0, 0.5, 0.0, -1.0, 0.0, 0.8, 0.0]);
//! model.forward_kinematics(&mut data, &q);
//! let ee = model.ee_pose(&data);
//! let mut jacobian = Matrix6xX::zeros(model.dof());
//! model.ee_jacobian(&data, &mut jacobian);
//! let mut mass = DMatrix::zeros(7, 7);
//! model.mass_matrix(&mut data, &q, &mut mass);
//! assert!(ee.translation.vector.z > 0.5 && mass[(0, 0)] > 0.0);
//! ```

mod dynamics;
mod error;
mod geometry;
mod input;
mod kinematics;
pub mod linalg;
mod mesh;
mod model;
mod rigid;
pub mod robots;
mod spatial;
mod urdf;

use std::path::{Path, PathBuf};

pub use error::{Location, ModelError};
pub use geometry::{closest_between_segments, closest_on_segment};
pub use input::{read_text_input, shown_number};
pub use kinematics::Data;
pub use mesh::{
    TriangleMesh, capsule_volume, covering_capsule, covering_capsules,
    package_path_from_environment, resolve_mesh_path,
};
pub use model::{
    Body, BodyId, Capsule, CapsuleFit, CollisionHull, FrameId, Joint, JointKind, LinkFrame, Mimic,
    Model, Pose, PosedCapsule, RigidInertia, Visual, VisualShape,
};
pub use urdf::{
    MAX_CAPSULES_PER_MESH, MAX_MIMIC_MULTIPLIER, MINIMUM_LINK_MASS, MINIMUM_LINK_RADIUS,
};

impl Model {
    /// The largest URDF file read (bytes).
    pub const MAX_URDF_BYTES: u64 = 64 << 20;

    /// Loads a URDF file (a regular file of at most [`Model::MAX_URDF_BYTES`]).
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Model, ModelError> {
        Model::from_urdf_file_with_packages(path, &[])
    }

    /// Loads a URDF file, looking for `package://` meshes in `packages` (folders, in order)
    /// before `ROS_PACKAGE_PATH` and the URDF's own folders (docs/robots.md, "Meshes").
    pub fn from_urdf_file_with_packages(
        path: impl AsRef<Path>,
        packages: &[PathBuf],
    ) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let text =
            read_text_input(path, Self::MAX_URDF_BYTES).map_err(|message| ModelError::Io {
                location: Location {
                    source: path.to_path_buf(),
                    line: None,
                    column: None,
                },
                message,
            })?;
        urdf::load(&text, path, packages, &[])
    }

    /// Builds a model from URDF text; `source` names it in error messages and is the
    /// folder relative mesh paths start from.
    pub fn from_urdf_str(text: &str, source: impl AsRef<Path>) -> Result<Model, ModelError> {
        urdf::load(text, source.as_ref(), &[], &[])
    }

    /// This robot with the joints named in `fixed` taken as fixed (a gripper's fingers
    /// closed, say): its URDF read again from its file, with the same `package://` folders,
    /// base pose and gravity. An error when the model was not read from a file.
    pub fn with_joints_fixed(&self, fixed: &[String]) -> Result<Model, ModelError> {
        let text = read_text_input(&self.source, Self::MAX_URDF_BYTES).map_err(|message| {
            ModelError::Io {
                location: Location {
                    source: self.source.clone(),
                    line: None,
                    column: None,
                },
                message,
            }
        })?;
        Ok(urdf::load(&text, &self.source, &self.packages, fixed)?
            .with_base_pose(self.base_pose)
            .with_gravity(self.gravity))
    }

    /// Loads one of the robots in `assets/robots/` by name (`iiwa14`, `planar3`, …) or a
    /// URDF file by path; see [`robots::resolve`].
    pub fn from_robot_name(name_or_path: &str) -> Result<Model, ModelError> {
        Model::from_urdf_file(robots::resolve(name_or_path)?)
    }

    /// [`Model::from_robot_name`] with folders to search for `package://` meshes first.
    pub fn from_robot_name_with_packages(
        name_or_path: &str,
        packages: &[PathBuf],
    ) -> Result<Model, ModelError> {
        Model::from_urdf_file_with_packages(robots::resolve(name_or_path)?, packages)
    }
}
