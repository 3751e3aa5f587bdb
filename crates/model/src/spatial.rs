//! Spatial (6-D) vectors and inertias in body coordinates, after Featherstone's
//! *Rigid Body Dynamics Algorithms* (2008), with angular parts first internally.
//!
//! A body frame's pose in its parent frame is `(R, r)`: `x_parent = R x_child + r`.

use nalgebra::{Matrix3, Vector3};

use crate::rigid::{Pose, RigidInertia};

/// `m v` for a 3×3 matrix, written out: nalgebra's generic product does not unroll as well
/// in these hot loops.
#[inline(always)]
pub(crate) fn mat_vec(m: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        m.m11 * v.x + m.m12 * v.y + m.m13 * v.z,
        m.m21 * v.x + m.m22 * v.y + m.m23 * v.z,
        m.m31 * v.x + m.m32 * v.y + m.m33 * v.z,
    )
}

/// `a · b`, written out for the same reason as [`mat_vec`].
#[inline(always)]
pub(crate) fn dot3(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// `mᵀ v` for a 3×3 matrix, written out.
#[inline(always)]
pub(crate) fn mat_t_vec(m: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        m.m11 * v.x + m.m21 * v.y + m.m31 * v.z,
        m.m12 * v.x + m.m22 * v.y + m.m32 * v.z,
        m.m13 * v.x + m.m23 * v.y + m.m33 * v.z,
    )
}

/// A spatial motion vector: angular velocity and the velocity of the point at the frame
/// origin (or their derivatives).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Motion {
    pub angular: Vector3<f64>,
    pub linear: Vector3<f64>,
}

/// A spatial force vector: moment about the frame origin and force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Force {
    pub moment: Vector3<f64>,
    pub force: Vector3<f64>,
}

/// A spatial inertia about the frame origin: mass, first moment `h = m c` and rotational
/// inertia about the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SpatialInertia {
    pub mass: f64,
    pub first_moment: Vector3<f64>,
    pub rotational: Matrix3<f64>,
}

impl Motion {
    pub fn zero() -> Self {
        Motion {
            angular: Vector3::zeros(),
            linear: Vector3::zeros(),
        }
    }

    /// This motion (given in the parent frame) expressed in the child frame at `local`.
    #[inline]
    pub fn in_child_frame(self, local: &Pose) -> Motion {
        let rot = local.rotation.matrix();
        let r = local.translation.vector;
        Motion {
            angular: mat_t_vec(rot, &self.angular),
            linear: mat_t_vec(rot, &(self.linear + self.angular.cross(&r))),
        }
    }

    /// The motion cross product `self ×ₘ other`.
    #[inline]
    pub fn cross_motion(&self, other: &Motion) -> Motion {
        Motion {
            angular: self.angular.cross(&other.angular),
            linear: self.angular.cross(&other.linear) + self.linear.cross(&other.angular),
        }
    }

    /// The force cross product `self ×f force`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            moment: self.angular.cross(&f.moment) + self.linear.cross(&f.force),
            force: self.angular.cross(&f.force),
        }
    }
}

impl Force {
    pub fn zero() -> Self {
        Force {
            moment: Vector3::zeros(),
            force: Vector3::zeros(),
        }
    }

    /// This force (given in the child frame at `local`) expressed in the parent frame.
    #[inline]
    pub fn in_parent_frame(self, local: &Pose) -> Force {
        let rot = local.rotation.matrix();
        let force = mat_vec(rot, &self.force);
        Force {
            moment: mat_vec(rot, &self.moment) + local.translation.vector.cross(&force),
            force,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, other: Force) {
        self.moment += other.moment;
        self.force += other.force;
    }
}

impl SpatialInertia {
    pub fn zero() -> Self {
        SpatialInertia {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    pub fn from_rigid(inertia: &RigidInertia) -> Self {
        SpatialInertia {
            mass: inertia.mass,
            first_moment: inertia.com.coords * inertia.mass,
            rotational: inertia.inertia_origin(),
        }
    }

    /// The spatial inertia, about the world origin in world axes, of a body with mass
    /// properties `inertia` (in its own frame) posed at `pose`:
    /// `I_o = R I_c Rᵀ + m (|c|² 1 − c cᵀ)` with `c` the world centre of mass. Bodies whose
    /// inertia is diagonal in their own axes (the common case) take a shorter path.
    #[inline]
    pub fn of_posed_body(inertia: &RigidInertia, pose: &Pose) -> SpatialInertia {
        let rot = pose.rotation.matrix();
        let m = inertia.mass;
        let c = pose.translation.vector + mat_vec(rot, &inertia.com.coords);
        let ic = &inertia.inertia_com;
        let rotated = |i: usize, j: usize| -> f64 {
            if ic[(0, 1)] == 0.0 && ic[(0, 2)] == 0.0 && ic[(1, 2)] == 0.0 {
                // Σ_k d_k R_ik R_jk
                ic[(0, 0)] * rot[(i, 0)] * rot[(j, 0)]
                    + ic[(1, 1)] * rot[(i, 1)] * rot[(j, 1)]
                    + ic[(2, 2)] * rot[(i, 2)] * rot[(j, 2)]
            } else {
                (rot.row(i) * ic).dot(&rot.row(j))
            }
        };
        let cc = dot3(&c, &c);
        let entry = |i: usize, j: usize| {
            let mut v = rotated(i, j) - m * c[i] * c[j];
            if i == j {
                v += m * cc;
            }
            v
        };
        let (xx, yy, zz) = (entry(0, 0), entry(1, 1), entry(2, 2));
        let (xy, xz, yz) = (entry(0, 1), entry(0, 2), entry(1, 2));
        SpatialInertia {
            mass: m,
            first_moment: c * m,
            rotational: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }

    /// The momentum-like product `I v`.
    #[inline]
    pub fn apply(&self, v: &Motion) -> Force {
        Force {
            moment: mat_vec(&self.rotational, &v.angular) + self.first_moment.cross(&v.linear),
            force: v.linear * self.mass - self.first_moment.cross(&v.angular),
        }
    }
}

impl std::ops::AddAssign for SpatialInertia {
    #[inline]
    fn add_assign(&mut self, other: SpatialInertia) {
        self.mass += other.mass;
        self.first_moment += other.first_moment;
        self.rotational += other.rotational;
    }
}
