//! Rigid-body dynamics of the tree: inverse dynamics (RNEA), the joint-space mass matrix
//! (CRBA), gravity and Coriolis/centrifugal torques.
//!
//! Conventions: `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`, where `g` is the torque that holds the
//! robot still against gravity. Rigid bodies only: no friction, damping or rotor inertia.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::kinematics::{Data, joint_transform};
use crate::model::{AxisKind, Body, Joint, JointKind, Model};
use crate::spatial::{Force, Motion, SpatialInertia, dot3};

/// The joint's motion subspace (unit velocity) in the child frame.
#[inline]
fn subspace(joint: &Joint) -> Motion {
    let axis = joint.axis.into_inner();
    match joint.kind {
        JointKind::Prismatic => Motion {
            angular: Vector3::zeros(),
            linear: axis,
        },
        _ => Motion {
            angular: axis,
            linear: Vector3::zeros(),
        },
    }
}

/// `Sᵀ f` for the joint's subspace.
#[inline]
fn project(joint: &Joint, f: &Force) -> f64 {
    let axis = joint.axis.into_inner();
    match joint.kind {
        JointKind::Prismatic => dot3(&axis, &f.force),
        _ => dot3(&axis, &f.moment),
    }
}

#[inline]
fn parts(body: &Body) -> (&Joint, usize) {
    (
        body.joint.as_ref().expect("non-base bodies have joints"),
        body.parent.expect("non-base bodies have parents").0,
    )
}

#[inline]
fn scaled(m: &Motion, s: f64) -> Motion {
    Motion {
        angular: m.angular * s,
        linear: m.linear * s,
    }
}

#[inline]
fn add(a: &Motion, b: &Motion) -> Motion {
    Motion {
        angular: a.angular + b.angular,
        linear: a.linear + b.linear,
    }
}

impl Model {
    fn check_vector(&self, what: &str, v: &DVector<f64>) {
        assert_eq!(
            v.len(),
            self.dof(),
            "{what} has {} entries but the model has {} joints",
            v.len(),
            self.dof()
        );
    }

    fn update_local_transforms(&self, data: &mut Data, q: &DVector<f64>) {
        self.check_vector("q", q);
        for (i, body) in self.bodies.iter().enumerate().skip(1) {
            let (joint, _) = parts(body);
            data.local[i] =
                joint_transform(&body.joint_origin, joint, self.body_joint_position(i, q));
        }
    }

    /// Recursive Newton–Euler inverse dynamics: `τ = M q̈ + C q̇ + g`. `None` velocities or
    /// accelerations count as zero; `with_gravity = false` drops the gravity term.
    fn newton_euler(
        &self,
        data: &mut Data,
        q: &DVector<f64>,
        qd: Option<&DVector<f64>>,
        qdd: Option<&DVector<f64>>,
        with_gravity: bool,
        tau: &mut DVector<f64>,
    ) {
        self.update_local_transforms(data, q);
        self.check_vector("tau", tau);
        if let Some(qd) = qd {
            self.check_vector("qd", qd);
        }
        if let Some(qdd) = qdd {
            self.check_vector("qdd", qdd);
        }
        // Gravity enters as an upward acceleration of the fixed base (Featherstone's trick).
        let gravity_base = self.base_pose.rotation.inverse() * self.gravity;
        data.velocity[0] = Motion::zero();
        data.acceleration[0] = Motion {
            angular: Vector3::zeros(),
            linear: if with_gravity {
                -gravity_base
            } else {
                Vector3::zeros()
            },
        };
        for (i, body) in self.bodies.iter().enumerate().skip(1) {
            let (joint, parent) = parts(body);
            let local = &data.local[i];
            let s = subspace(joint);
            let rate = qd.map_or(0.0, |v| self.body_joint_rate(i, v));
            let accel = qdd.map_or(0.0, |v| self.body_joint_rate(i, v));
            let joint_velocity = scaled(&s, rate);
            let v = add(
                &data.velocity[parent].in_child_frame(local),
                &joint_velocity,
            );
            let a = add(
                &add(
                    &data.acceleration[parent].in_child_frame(local),
                    &scaled(&s, accel),
                ),
                &v.cross_motion(&joint_velocity),
            );
            let inertia = &self.spatial_inertia[i];
            let mut f = inertia.apply(&a);
            f += v.cross_force(&inertia.apply(&v));
            data.velocity[i] = v;
            data.acceleration[i] = a;
            data.force[i] = f;
        }
        for (i, body) in self.bodies.iter().enumerate().skip(1).rev() {
            let (joint, parent) = parts(body);
            data.joint_force[i] = project(joint, &data.force[i]);
            if parent != 0 {
                let transmitted = data.force[i].in_parent_frame(&data.local[i]);
                data.force[parent] += transmitted;
            }
        }
        self.gather_joint_forces(data, tau);
    }

    /// The coordinates' generalized forces from the per-body joint forces in
    /// `data.joint_force`: a mimic joint's force reaches its master scaled by the multiplier
    /// (the principle of virtual work, q̇_mimic = multiplier · q̇_master).
    fn gather_joint_forces(&self, data: &Data, tau: &mut DVector<f64>) {
        for i in 1..=self.dof {
            tau[i - 1] = data.joint_force[i];
        }
        for i in self.dof + 1..self.bodies.len() {
            let (master, factor) = self.body_coordinate(i);
            tau[master] += factor * data.joint_force[i];
        }
    }

    /// Inverse dynamics by the recursive Newton–Euler algorithm: the joint torques
    /// `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)` that produce accelerations `qdd`.
    pub fn inverse_dynamics(
        &self,
        data: &mut Data,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        qdd: &DVector<f64>,
        tau: &mut DVector<f64>,
    ) {
        self.newton_euler(data, q, Some(qd), Some(qdd), true, tau);
    }

    /// Coriolis and centrifugal torques `C(q, q̇) q̇` (no gravity).
    pub fn coriolis_torques(
        &self,
        data: &mut Data,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        tau: &mut DVector<f64>,
    ) {
        self.newton_euler(data, q, Some(qd), None, false, tau);
    }

    /// Nonlinear effects `C(q, q̇) q̇ + g(q)`.
    pub fn nonlinear_effects(
        &self,
        data: &mut Data,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        tau: &mut DVector<f64>,
    ) {
        self.newton_euler(data, q, Some(qd), None, true, tau);
    }

    /// Potential energy in gravity, −Σ mᵢ g·cᵢ (J), at the poses of the last
    /// [`Model::forward_kinematics`]; zero with the centres of mass at the world origin.
    pub fn potential_energy(&self, data: &Data) -> f64 {
        self.bodies
            .iter()
            .zip(data.body_poses())
            .map(|(body, pose)| {
                let com = pose * body.inertia.com;
                -body.inertia.mass * self.gravity.dot(&com.coords)
            })
            .sum()
    }

    /// Gravity torques `g(q)`: the joint torques that hold the robot still at `q`.
    ///
    /// Computed from the world-frame centre of mass of each subtree: the torque at a joint
    /// balances the moment of the subtree's weight about the joint axis. Also updates the
    /// body poses in `data`, as [`Model::forward_kinematics`] does.
    pub fn gravity_torques(&self, data: &mut Data, q: &DVector<f64>, tau: &mut DVector<f64>) {
        self.check_vector("tau", tau);
        self.forward_kinematics(data, q);
        for (i, body) in self.bodies.iter().enumerate() {
            let m = body.inertia.mass;
            data.subtree_mass[i] = m;
            data.subtree_moment[i] = (data.world[i] * body.inertia.com).coords * m;
        }
        for (i, body) in self.bodies.iter().enumerate().skip(1).rev() {
            let (joint, parent) = parts(body);
            let pose = &data.world[i];
            let axis = pose.rotation * joint.axis.into_inner();
            let mass = data.subtree_mass[i];
            let moment = data.subtree_moment[i];
            data.joint_force[i] = match joint.kind {
                JointKind::Prismatic => -axis.dot(&(self.gravity * mass)),
                _ => {
                    let lever = moment - pose.translation.vector * mass;
                    -axis.dot(&lever.cross(&self.gravity))
                }
            };
            if parent != 0 {
                data.subtree_mass[parent] += mass;
                data.subtree_moment[parent] += moment;
            }
        }
        self.gather_joint_forces(data, tau);
    }

    /// The joint-space mass matrix `M(q)` by the composite-rigid-body algorithm. Writes
    /// the full symmetric matrix; also updates the body poses in `data`, as
    /// [`Model::forward_kinematics`] does.
    ///
    /// Works in world coordinates: composite inertias about the world origin are plain sums,
    /// and `M_ij = S_jᵀ I_i^c S_i` with each joint's world motion subspace `S`.
    pub fn mass_matrix(&self, data: &mut Data, q: &DVector<f64>, mass: &mut DMatrix<f64>) {
        let n = self.dof();
        assert!(
            mass.nrows() == n && mass.ncols() == n,
            "the mass matrix is {}x{} but the model has {n} joints",
            mass.nrows(),
            mass.ncols()
        );
        self.forward_kinematics(data, q);
        // Entries of joints on different branches of a tree stay zero.
        mass.fill(0.0);
        for i in 1..self.bodies.len() {
            let body = &self.bodies[i];
            let pose = &data.world[i];
            data.composite[i] = SpatialInertia::of_posed_body(&body.inertia, pose);
            let (joint, _) = parts(body);
            let axis = match joint.axis_kind {
                AxisKind::Z => pose.rotation.matrix().column(2).into_owned(),
                _ => pose.rotation * joint.axis.into_inner(),
            };
            data.velocity[i] = match joint.kind {
                JointKind::Prismatic => Motion {
                    angular: Vector3::zeros(),
                    linear: axis,
                },
                _ => Motion {
                    angular: axis,
                    linear: pose.translation.vector.cross(&axis),
                },
            };
        }
        for (i, body) in self.bodies.iter().enumerate().skip(1).rev() {
            let (_, parent) = parts(body);
            if parent != 0 {
                let child = data.composite[i];
                data.composite[parent] += child;
            }
        }
        let power = |s: &Motion, f: &Force| dot3(&s.angular, &f.moment) + dot3(&s.linear, &f.force);
        // With mimic joints M = Gᵀ M_bodies G, G taking the coordinates' rates to every body
        // joint's rate: each pair of body joints adds to the pair of coordinates that drive
        // them (a pair may share one). Without, each entry is written once.
        let mimic = self.has_mimic_joints();
        let put = |mass: &mut DMatrix<f64>, row: usize, column: usize, value: f64| {
            if mimic {
                mass[(row, column)] += value;
            } else {
                mass[(row, column)] = value;
            }
        };
        for i in 1..self.bodies.len() {
            let subspace_i = data.velocity[i];
            let f = data.composite[i].apply(&subspace_i);
            let (ci, fi) = self.body_coordinate(i);
            put(mass, ci, ci, fi * fi * power(&subspace_i, &f));
            let mut j = i;
            while let Some(parent) = self.bodies[j].parent {
                j = parent.0;
                if j == 0 {
                    break;
                }
                let (cj, fj) = self.body_coordinate(j);
                let value = fi * fj * power(&data.velocity[j], &f);
                put(mass, ci, cj, value);
                put(mass, cj, ci, value);
            }
        }
    }
}
