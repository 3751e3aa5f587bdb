//! Rigid-body quantities every part of the model uses: poses and mass properties.

use nalgebra::{IsometryMatrix3, Matrix3, Point3};

/// A rigid transform with a rotation matrix (cheap to apply to vectors).
pub type Pose = IsometryMatrix3<f64>;

/// Mass properties of a body in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidInertia {
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: Point3<f64>,
    /// Rotational inertia about the centre of mass, in body axes.
    pub inertia_com: Matrix3<f64>,
}

impl RigidInertia {
    /// No mass at all.
    pub fn zero() -> Self {
        RigidInertia {
            mass: 0.0,
            com: Point3::origin(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// Rotational inertia about the frame origin (parallel-axis theorem).
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        let c = self.com.coords;
        self.inertia_com + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * self.mass
    }

    /// These mass properties seen from a frame in which this body frame sits at `pose`.
    pub fn transformed(&self, pose: &Pose) -> Self {
        let r = pose.rotation.matrix();
        RigidInertia {
            mass: self.mass,
            com: pose * self.com,
            inertia_com: r * self.inertia_com * r.transpose(),
        }
    }

    /// The combined mass properties of two bodies expressed in the same frame.
    pub fn combined(&self, other: &Self) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return RigidInertia {
                mass: 0.0,
                com: Point3::origin(),
                inertia_com: self.inertia_com + other.inertia_com,
            };
        }
        let com =
            Point3::from((self.com.coords * self.mass + other.com.coords * other.mass) / mass);
        let shift = |part: &RigidInertia| {
            let d = part.com - com;
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * part.mass
        };
        RigidInertia {
            mass,
            com,
            inertia_com: self.inertia_com + shift(self) + other.inertia_com + shift(other),
        }
    }
}
