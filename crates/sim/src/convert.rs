//! Conversions between the nalgebra types of the model and the glam types of the engine.

use nalgebra::{Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose as EnginePose, Rotation as EngineRotation, Vector as EngineVector};
use workcell_model::Pose;

pub(crate) fn vector(v: &Vector3<f64>) -> EngineVector {
    EngineVector::new(v.x, v.y, v.z)
}

pub(crate) fn point(p: &Point3<f64>) -> EngineVector {
    EngineVector::new(p.x, p.y, p.z)
}

pub(crate) fn to_point(v: EngineVector) -> Point3<f64> {
    Point3::new(v.x, v.y, v.z)
}

pub(crate) fn to_vector(v: EngineVector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// A 3×3 matrix (both libraries store columns first).
pub(crate) fn matrix(m: &nalgebra::Matrix3<f64>) -> rapier3d_f64::math::Matrix {
    rapier3d_f64::math::Matrix::from_cols_slice(m.as_slice())
}

pub(crate) fn rotation(r: &UnitQuaternion<f64>) -> EngineRotation {
    EngineRotation::from_xyzw(r.i, r.j, r.k, r.w)
}

pub(crate) fn pose(p: &Pose) -> EnginePose {
    let q = UnitQuaternion::from_rotation_matrix(&p.rotation);
    EnginePose::from_parts(vector(&p.translation.vector), rotation(&q))
}

/// Turns the engine's cylinders, which lie along their local y, onto the scene's local z:
/// a scene cylinder at `pose` is an engine cylinder at `pose · cylinder_along_z()`.
pub(crate) fn cylinder_along_z() -> Pose {
    Pose::from_parts(
        Translation3::identity(),
        nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    )
}

pub(crate) fn to_pose(p: &EnginePose) -> Pose {
    let r = p.rotation;
    let q = UnitQuaternion::new_normalize(Quaternion::new(r.w, r.x, r.y, r.z));
    Pose::from_parts(
        Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        q.to_rotation_matrix(),
    )
}
