//! Forward kinematics, geometric Jacobians and the Jacobian-derivative product J̇q̇.
//!
//! All Jacobians are world-aligned with the linear rows first: `[v; ω] = J q̇`, where `v`
//! is the velocity of the chosen point and `ω` the angular velocity of its body, both in
//! world coordinates.

use nalgebra::{DVector, Matrix3, Matrix6xX, Point3, Rotation3, Translation3, Vector3, Vector6};

use crate::model::{
    AxisKind, BodyId, FrameId, Joint, JointKind, Model, OriginRotation, Pose, PosedCapsule,
};
use crate::spatial::{Force, Motion, SpatialInertia, mat_vec};

/// Everything that changes with the robot's state, for one [`Model`]: link poses at the
/// last `q` given to [`Model::forward_kinematics`] and the work buffers of the dynamics
/// algorithms. Create one per model with [`Data::new`]; the algorithms never allocate.
#[derive(Debug, Clone)]
pub struct Data {
    /// Pose of each body in its parent body's frame.
    pub(crate) local: Vec<Pose>,
    /// Pose of each body in the world.
    pub(crate) world: Vec<Pose>,
    pub(crate) velocity: Vec<Motion>,
    pub(crate) acceleration: Vec<Motion>,
    pub(crate) force: Vec<Force>,
    /// The force or torque along each body's joint axis (Sᵀ f), before mimic joints' shares
    /// are gathered onto their masters.
    pub(crate) joint_force: Vec<f64>,
    pub(crate) composite: Vec<SpatialInertia>,
    /// World-frame (ω, v of origin, α, a of origin) per body, for J̇q̇.
    pub(crate) world_motion: Vec<[Vector3<f64>; 4]>,
    pub(crate) subtree_mass: Vec<f64>,
    pub(crate) subtree_moment: Vec<Vector3<f64>>,
}

impl Data {
    /// Buffers sized for `model`, with every body at its q = 0 pose.
    pub fn new(model: &Model) -> Self {
        let n = model.body_count();
        let mut data = Data {
            local: vec![Pose::identity(); n],
            world: vec![Pose::identity(); n],
            velocity: vec![Motion::zero(); n],
            acceleration: vec![Motion::zero(); n],
            force: vec![Force::zero(); n],
            joint_force: vec![0.0; n],
            composite: vec![SpatialInertia::zero(); n],
            world_motion: vec![[Vector3::zeros(); 4]; n],
            subtree_mass: vec![0.0; n],
            subtree_moment: vec![Vector3::zeros(); n],
        };
        model.forward_kinematics(&mut data, &DVector::zeros(model.dof()));
        data
    }

    /// World pose of a body, as of the last [`Model::forward_kinematics`].
    pub fn body_pose(&self, body: BodyId) -> &Pose {
        &self.world[body.0]
    }

    /// World poses of all bodies, as of the last [`Model::forward_kinematics`].
    pub fn body_poses(&self) -> &[Pose] {
        &self.world
    }
}

/// Rotation about a coordinate axis or a general unit axis by `angle`.
#[inline]
fn axis_rotation(joint: &Joint, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    match joint.axis_kind {
        AxisKind::X => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        AxisKind::Y => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        AxisKind::Z => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
        AxisKind::General => {
            let k = joint.axis.into_inner();
            let kx = Matrix3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
            Matrix3::identity() + kx * s + kx * kx * (1.0 - c)
        }
    }
}

/// Pose of a body in its parent frame for joint position `q`.
#[inline]
pub(crate) fn joint_transform(origin: &Pose, joint: &Joint, q: f64) -> Pose {
    let r0 = origin.rotation.matrix();
    match joint.kind {
        JointKind::Revolute | JointKind::Continuous => {
            let r = match joint.axis_kind {
                // Columns of R0·Rz(q): only the first two mix.
                AxisKind::Z => {
                    let (s, c) = q.sin_cos();
                    let c0 = r0.column(0);
                    let c1 = r0.column(1);
                    Matrix3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, r0.column(2).into()])
                }
                _ => r0 * axis_rotation(joint, q),
            };
            Pose::from_parts(origin.translation, Rotation3::from_matrix_unchecked(r))
        }
        JointKind::Prismatic => {
            let shift = r0 * joint.axis.into_inner() * q;
            Pose::from_parts(
                Translation3::from(origin.translation.vector + shift),
                origin.rotation,
            )
        }
    }
}

/// World pose of `body` from its parent's world pose and its joint position.
#[inline]
fn child_world_pose(parent: &Pose, body: &crate::model::Body, q: f64) -> Pose {
    let joint = body.joint.as_ref().expect("non-base bodies have joints");
    let rp = parent.rotation.matrix();
    let origin = &body.joint_origin;
    // Columns of R_parent · R_origin; a signed permutation only shuffles them.
    let a = match body.origin_rotation {
        OriginRotation::SignedPermutation { axis, sign } => [
            rp.column(axis[0]) * sign[0],
            rp.column(axis[1]) * sign[1],
            rp.column(axis[2]) * sign[2],
        ],
        OriginRotation::General => {
            let ro = origin.rotation.matrix();
            let (c0, c1, c2) = (ro.column(0), ro.column(1), ro.column(2));
            [
                mat_vec(rp, &c0.into_owned()),
                mat_vec(rp, &c1.into_owned()),
                mat_vec(rp, &c2.into_owned()),
            ]
        }
    };
    let t = parent.translation.vector + mat_vec(rp, &origin.translation.vector);
    let (rotation, translation) = match (joint.kind, joint.axis_kind) {
        (JointKind::Prismatic, _) => (
            Matrix3::from_columns(&a),
            t + Matrix3::from_columns(&a) * joint.axis.into_inner() * q,
        ),
        (_, AxisKind::Z) => {
            let (s, c) = q.sin_cos();
            (
                Matrix3::from_columns(&[a[0] * c + a[1] * s, a[1] * c - a[0] * s, a[2]]),
                t,
            )
        }
        _ => (Matrix3::from_columns(&a) * axis_rotation(joint, q), t),
    };
    Pose::from_parts(
        Translation3::from(translation),
        Rotation3::from_matrix_unchecked(rotation),
    )
}

impl Model {
    fn check_len(&self, what: &str, len: usize) {
        assert_eq!(
            len,
            self.dof(),
            "{what} has {len} entries but the model has {} joints",
            self.dof()
        );
    }

    /// Poses of every body at `q` (stored in `data`).
    pub fn forward_kinematics(&self, data: &mut Data, q: &DVector<f64>) {
        self.check_len("q", q.len());
        data.world[0] = self.base_pose;
        for (i, (body, &qi)) in self.bodies[1..=self.dof].iter().zip(q.iter()).enumerate() {
            let parent = body.parent.expect("non-base bodies have parents").0;
            let pose = child_world_pose(&data.world[parent], body, qi);
            data.world[i + 1] = pose;
        }
        for i in self.dof + 1..self.bodies.len() {
            let body = &self.bodies[i];
            let parent = body.parent.expect("non-base bodies have parents").0;
            let qi = self.body_joint_position(i, q);
            data.world[i] = child_world_pose(&data.world[parent], body, qi);
        }
    }

    /// World pose of a named frame, as of the last [`Model::forward_kinematics`].
    pub fn frame_pose(&self, data: &Data, frame: FrameId) -> Pose {
        let f = &self.frames[frame.0];
        data.world[f.body.0] * f.offset
    }

    /// World pose of the end-effector frame.
    pub fn ee_pose(&self, data: &Data) -> Pose {
        self.frame_pose(data, self.ee_frame)
    }

    /// World-aligned axis and origin of joint coordinate `i` at the current poses.
    pub fn joint_axis_world(&self, data: &Data, i: usize) -> (Vector3<f64>, Point3<f64>) {
        let pose = &data.world[i + 1];
        (
            pose.rotation * self.joint(i).axis.into_inner(),
            Point3::from(pose.translation.vector),
        )
    }

    /// Geometric Jacobian of the point `point` (world coordinates) rigidly attached to
    /// `body`, at the poses of the last [`Model::forward_kinematics`]. Columns of joints that
    /// do not move the body are zero.
    pub fn point_jacobian(
        &self,
        data: &Data,
        body: BodyId,
        point: &Point3<f64>,
        jacobian: &mut Matrix6xX<f64>,
    ) {
        self.check_len("the Jacobian", jacobian.ncols());
        jacobian.fill(0.0);
        // With mimic joints a column may get shares from two joints of the chain (a mimic
        // joint and its master): they add up, each scaled by its factor.
        let mimic = self.has_mimic_joints();
        let mut current = body.0;
        while current != 0 {
            let (linear, angular) = self.unit_joint_motion(data, current, point);
            let (column, factor) = self.body_coordinate(current);
            if mimic {
                let mut top = jacobian.fixed_view_mut::<3, 1>(0, column);
                top += linear * factor;
                let mut bottom = jacobian.fixed_view_mut::<3, 1>(3, column);
                bottom += angular * factor;
            } else {
                jacobian
                    .fixed_view_mut::<3, 1>(0, column)
                    .copy_from(&linear);
                jacobian
                    .fixed_view_mut::<3, 1>(3, column)
                    .copy_from(&angular);
            }
            current = self.bodies[current]
                .parent
                .expect("non-base bodies have parents")
                .0;
        }
    }

    /// The linear velocity of `point` and the angular velocity that body `i`'s joint gives
    /// at unit rate, world-aligned, at the poses of the last forward kinematics.
    #[inline]
    fn unit_joint_motion(
        &self,
        data: &Data,
        i: usize,
        point: &Point3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let joint = self.bodies[i]
            .joint
            .as_ref()
            .expect("non-base bodies have joints");
        let pose = &data.world[i];
        let axis = pose.rotation * joint.axis.into_inner();
        if joint.kind.is_rotational() {
            (axis.cross(&(point.coords - pose.translation.vector)), axis)
        } else {
            (axis, Vector3::zeros())
        }
    }

    /// The velocity (world) of the point `point` rigidly attached to `body` at joint speeds
    /// `qd`: the positional rows of [`Model::point_jacobian`] times `qd`, summed column by
    /// column in the order a matrix product sums them (the same value to the bit), without
    /// building the Jacobian.
    pub fn point_velocity(
        &self,
        data: &Data,
        body: BodyId,
        point: &Point3<f64>,
        qd: &DVector<f64>,
    ) -> Vector3<f64> {
        self.check_len("the joint velocities", qd.len());
        if self.has_mimic_joints() {
            // Walk the chain: each joint's share at its own rate.
            let mut velocity = Vector3::zeros();
            let mut current = body.0;
            while current != 0 {
                let (linear, _) = self.unit_joint_motion(data, current, point);
                velocity += linear * self.body_joint_rate(current, qd);
                current = self.bodies[current]
                    .parent
                    .expect("non-base bodies have parents")
                    .0;
            }
            return velocity;
        }
        let mut velocity = Vector3::zeros();
        for column in 0..qd.len() {
            let moving = BodyId(column + 1);
            let linear = if self.is_ancestor(moving, body) {
                self.unit_joint_motion(data, moving.0, point).0
            } else {
                Vector3::zeros()
            };
            velocity = if column == 0 {
                linear * qd[0]
            } else {
                linear * qd[column] + velocity
            };
        }
        velocity
    }

    /// Geometric Jacobian of a named frame's origin.
    pub fn frame_jacobian(&self, data: &Data, frame: FrameId, jacobian: &mut Matrix6xX<f64>) {
        let pose = self.frame_pose(data, frame);
        let point = Point3::from(pose.translation.vector);
        self.point_jacobian(data, self.frames[frame.0].body, &point, jacobian);
    }

    /// Geometric Jacobian of the end-effector frame's origin.
    pub fn ee_jacobian(&self, data: &Data, jacobian: &mut Matrix6xX<f64>) {
        self.frame_jacobian(data, self.ee_frame, jacobian);
    }

    /// J̇(q, q̇)·q̇ for the point `point` (world coordinates) on `body`: the linear and
    /// angular acceleration of that point when q̈ = 0, world-aligned, linear part first.
    /// Uses the poses of the last [`Model::forward_kinematics`], which must be at the same q.
    pub fn point_jdot_qdot(
        &self,
        data: &mut Data,
        qd: &DVector<f64>,
        body: BodyId,
        point: &Point3<f64>,
    ) -> Vector6<f64> {
        self.check_len("qd", qd.len());
        data.world_motion[0] = [Vector3::zeros(); 4];
        // Bodies are in depth-first order: every ancestor of `body` has a smaller index.
        for i in 1..=body.0 {
            if i > self.dof && !self.is_ancestor(BodyId(i), body) {
                continue;
            }
            let b = &self.bodies[i];
            let joint = b.joint.as_ref().expect("non-base bodies have joints");
            let parent = b.parent.expect("non-base bodies have parents").0;
            let [w_p, v_p, alpha_p, a_p] = data.world_motion[parent];
            let pose = &data.world[i];
            let axis = pose.rotation * joint.axis.into_inner();
            let d = pose.translation.vector - data.world[parent].translation.vector;
            let rate = self.body_joint_rate(i, qd);
            let mut w = w_p;
            let mut v = v_p + w_p.cross(&d);
            let mut alpha = alpha_p;
            let mut a = a_p + alpha_p.cross(&d) + w_p.cross(&w_p.cross(&d));
            if joint.kind.is_rotational() {
                w += axis * rate;
                alpha += w_p.cross(&axis) * rate;
            } else {
                v += axis * rate;
                a += w_p.cross(&axis) * (2.0 * rate);
            }
            data.world_motion[i] = [w, v, alpha, a];
        }
        let [w, _, alpha, a] = data.world_motion[body.0];
        let r = point.coords - data.world[body.0].translation.vector;
        let linear = a + alpha.cross(&r) + w.cross(&w.cross(&r));
        Vector6::new(linear.x, linear.y, linear.z, alpha.x, alpha.y, alpha.z)
    }

    /// J̇q̇ of a named frame's origin (see [`Model::point_jdot_qdot`]).
    pub fn frame_jdot_qdot(
        &self,
        data: &mut Data,
        qd: &DVector<f64>,
        frame: FrameId,
    ) -> Vector6<f64> {
        let pose = self.frame_pose(data, frame);
        let point = Point3::from(pose.translation.vector);
        self.point_jdot_qdot(data, qd, self.frames[frame.0].body, &point)
    }
}

/// Posed collision capsules.
impl Model {
    /// Collision capsules in world coordinates at the last [`Model::forward_kinematics`],
    /// written into `out` (resized to the number of capsules).
    pub fn posed_capsules(&self, data: &Data, out: &mut Vec<PosedCapsule>) {
        out.clear();
        out.extend(self.capsules.iter().map(|c| {
            let pose = &data.world[c.body.0];
            PosedCapsule {
                body: c.body,
                a: pose * c.a,
                b: pose * c.b,
                radius: c.radius,
            }
        }));
    }
}
