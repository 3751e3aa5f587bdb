//! Spatial (6-D) vectors and inertias in body coordinates, after Featherstone's
//! *Rigid Body Dynamics Algorithms* (2008), with angular parts first internally.
//!
//! A body frame's pose in its parent frame is `(R, r)`: `x_parent = R x_child + r`.

use nalgebra::{Matrix3, Vector3};

use crate::model::{Pose, RigidInertia};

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
    pub fn to_child(&self, local: &Pose) -> Motion {
        let rt = local.rotation.matrix().transpose();
        let r = local.translation.vector;
        Motion {
            angular: rt * self.angular,
            linear: rt * (self.linear + self.angular.cross(&r)),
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
    pub fn to_parent(&self, local: &Pose) -> Force {
        let rot = local.rotation.matrix();
        let force = rot * self.force;
        Force {
            moment: rot * self.moment + local.translation.vector.cross(&force),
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

    /// The momentum-like product `I v`.
    #[inline]
    pub fn apply(&self, v: &Motion) -> Force {
        Force {
            moment: self.rotational * v.angular + self.first_moment.cross(&v.linear),
            force: v.linear * self.mass - self.first_moment.cross(&v.angular),
        }
    }

    /// This inertia (given in the child frame at `local`) expressed in the parent frame.
    #[inline]
    pub fn to_parent(&self, local: &Pose) -> SpatialInertia {
        let rot = local.rotation.matrix();
        let r = local.translation.vector;
        let h = rot * self.first_moment;
        // I' = R I Rᵀ − ([r]ₓ[h]ₓ + [h]ₓ[r]ₓ) − m [r]ₓ², written with outer products.
        let rr = r.dot(&h);
        let rot_part = rot * self.rotational * rot.transpose();
        let cross_terms = -(h * r.transpose() + r * h.transpose()) + Matrix3::identity() * (2.0 * rr);
        let shift = (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * self.mass;
        SpatialInertia {
            mass: self.mass,
            first_moment: h + r * self.mass,
            rotational: rot_part + cross_terms + shift,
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
