//! Kinematic control with a torque-level inner loop (docs/methods.md,
//! "What all strategies share"): a redundancy-resolution strategy turns the EE task and the
//! obstacle estimate into joint velocities q̇_d; they are clamped to the velocity limits and
//! integrated to q_d (kept inside the joint limits); a joint controller (computed torque or
//! joint impedance) makes the torque-driven arm follow.
//!
//! The strategy works on the commanded configuration q_d (closed-loop inverse kinematics on
//! q_d); the inner loop closes the loop on the measured joints.

use nalgebra::{DMatrix, DVector, Matrix6xX, Point3, Vector3};
use workcell_model::linalg::Damping;
use workcell_model::{BodyId, Data, Model, Pose};

use crate::controller::{
    ControlError, ControlInput, ControlOutput, Controller, Reference, ReferencePhase, Signal,
    check_torques, critical_joint_damping, estimate_stop_reason, leave_out_fingers,
    orientation_error,
};
use crate::estimate::ObstacleEstimate;
use crate::fuzzy::FuzzyBlend;
use crate::redundancy::{
    self, ObstacleTask, Resolved, Task, Transition, gradient_projection, maciejewski_klein,
    parallel_system, task_transition,
};
use crate::safe_stop::SafeStopReason;

/// What the EE task controls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EeTask {
    /// The EE position (3 rows).
    Position,
    /// The EE position along two orthonormal world directions (2 rows): a planar arm's
    /// task, whose third row would be identically zero.
    Plane([Vector3<f64>; 2]),
    /// Position and orientation (6 rows; the orientation error is the rotation vector of
    /// R_d Rᵀ, the reference orientation given as roll-pitch-yaw in scenes).
    Pose,
}

impl EeTask {
    pub fn rows(self) -> usize {
        match self {
            EeTask::Position => 3,
            EeTask::Plane(_) => 2,
            EeTask::Pose => 6,
        }
    }
}

/// The parallel system of Wang et al. (seed 000): the avoidance speed law, the elbow restoring
/// gain and the fuzzy blend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParallelSystem {
    /// d_o (m): no avoidance speed beyond it.
    pub influence: f64,
    /// d_c (m): full speed below it; v_max·d_c/d between d_c and d_o.
    pub close: f64,
    /// v_max (m/s).
    pub max_speed: f64,
    /// K_r (1/s): how fast the elbow returns to the copy's elbow.
    pub restore_gain: f64,
    /// The body whose origin is the elbow (the middle joint's child).
    pub elbow: BodyId,
    pub blend: FuzzyBlend,
    /// Time constant (s) of the low-pass filter on ḋ.
    pub rate_filter: f64,
}

impl ParallelSystem {
    /// The speed v(d) of the critical point away from the obstacle (eq. 34 of Wang et al.,
    /// seed 000).
    pub fn avoidance_speed(&self, distance: f64) -> f64 {
        if distance >= self.influence {
            0.0
        } else if distance <= self.close {
            self.max_speed
        } else {
            self.max_speed * self.close / distance
        }
    }
}

/// How the strategy resolves the redundancy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RedundancyMethod {
    /// q̇ = J⁺ẋ, obstacles ignored.
    Tracking,
    /// The gradient projection of Meharikebede (seed 003), with the gain K₀.
    GradientProjection { gain: f64 },
    /// Maciejewski–Klein, the traditional baseline of Shen et al. (seed 004).
    MaciejewskiKlein(Transition),
    /// The task transition of Shen et al. (seed 004).
    TaskTransition(Transition),
    /// The parallel system of Wang et al. (seed 000).
    ParallelSystem(ParallelSystem),
}

impl RedundancyMethod {
    pub fn name(&self) -> &'static str {
        match self {
            RedundancyMethod::Tracking => "tracking",
            RedundancyMethod::GradientProjection { .. } => "gradient_projection",
            RedundancyMethod::MaciejewskiKlein(_) => "maciejewski_klein",
            RedundancyMethod::TaskTransition(_) => "task_transition",
            RedundancyMethod::ParallelSystem(_) => "parallel_system",
        }
    }
}

/// The joint controller that makes the arm follow q_d.
#[derive(Debug, Clone, PartialEq)]
pub enum JointTracking {
    /// τ = M(q)(q̈_d + K_d(q̇_d − q̇) + K_p(q_d − q)) + C(q, q̇)q̇ + g(q) (Meharikebede,
    /// seed 003).
    ComputedTorque { kp: DVector<f64>, kd: DVector<f64> },
    /// τ = K(q_d − q) + D(q̇_d − q̇) + g(q).
    Impedance {
        stiffness: DVector<f64>,
        damping: DVector<f64>,
    },
}

impl JointTracking {
    /// Joint impedance with per-joint `stiffness`; without `damping`, each joint critically
    /// damped for its own inertia at `posture` ([`critical_joint_damping`]).
    pub fn impedance(
        model: &Model,
        posture: &DVector<f64>,
        stiffness: DVector<f64>,
        damping: Option<DVector<f64>>,
    ) -> Self {
        let damping =
            damping.unwrap_or_else(|| critical_joint_damping(model, posture, |i| stiffness[i]));
        JointTracking::Impedance { stiffness, damping }
    }
}

/// Everything a [`KinematicControl`] is set up with.
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicSettings {
    pub task: EeTask,
    /// K (1/s) on the EE error.
    pub task_gain: f64,
    pub method: RedundancyMethod,
    pub tracking: JointTracking,
    pub damping: Damping,
    /// q_d stays this far (rad or m) inside the joint limits.
    pub limit_margin: f64,
    /// Largest |q̈_d| (rad/s² or m/s²): changes of q̇_d are scaled down to it, so that steps
    /// in the strategy's output (a new camera frame, a switch) do not become torque spikes.
    pub max_acceleration: f64,
    /// Temperature (m) of the soft minimum that merges several obstacles into one distance;
    /// 0 takes the nearest.
    pub soft_min: f64,
    /// With perception as the obstacle source: the largest age (s) of an estimate before the
    /// arm stops where it is (`None`: never stop, e.g. ground truth).
    pub stale_after: Option<f64>,
}

/// What a call computed, handed back as signals.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct KinematicReport {
    /// The obstacle distance the strategy used (soft minimum), if any obstacle was known.
    pub distance: Option<f64>,
    /// α_h (Shen et al., seed 004), λ (Wang et al., seed 000), 0 otherwise.
    pub priority: f64,
    /// Damping factor of the EE task's pseudo-inverse (0 away from its singularities).
    pub damping: f64,
    /// Distance (m) between the measured elbow and the parallel system's elbow.
    pub elbow_error: Option<f64>,
}

/// The software copy of the arm that tracks the EE task without obstacles.
struct ParallelCopy {
    q: DVector<f64>,
    data: Data,
    /// Last raw distance and the filtered rate ḋ.
    last_distance: Option<f64>,
    rate: f64,
}

/// A redundancy-resolution strategy on q_d with a joint-level inner loop.
pub struct KinematicControl {
    model: Model,
    settings: KinematicSettings,
    reference: Option<Reference>,
    /// The EE pose held when no reference moves it.
    home: Pose,
    /// Kinematics at q_d and at the measured q.
    commanded: Data,
    measured: Data,
    q_d: DVector<f64>,
    qd_d: DVector<f64>,
    qdd_d: DVector<f64>,
    last_time: Option<f64>,
    parallel: Option<ParallelCopy>,
    jacobian: Matrix6xX<f64>,
    point_jacobian: Matrix6xX<f64>,
    /// Coordinates of a gripper's fingers ([`Model::finger_coordinates`]), left out of the
    /// critical points' Jacobians.
    fingers: Vec<usize>,
    /// What the current call computed so far (the elbow error carries over from the last
    /// call that ran the parallel system).
    report: KinematicReport,
}

/// The commanded task velocity ẋ_d + K e and the task Jacobian at `data`'s configuration.
fn task_at(
    model: &Model,
    data: &Data,
    task: EeTask,
    gain: f64,
    target: &(Pose, Vector3<f64>, Vector3<f64>),
    jacobian: &mut Matrix6xX<f64>,
) -> (DMatrix<f64>, DVector<f64>) {
    model.ee_jacobian(data, jacobian);
    let ee = model.ee_pose(data);
    let (pose, linear, angular) = target;
    let position_error = pose.translation.vector - ee.translation.vector;
    let velocity = linear + position_error * gain;
    match task {
        EeTask::Position => (
            top_rows(jacobian, 3),
            DVector::from_column_slice(velocity.as_slice()),
        ),
        EeTask::Plane(basis) => (
            DMatrix::from_fn(2, jacobian.ncols(), |r, c| {
                (0..3).map(|k| basis[r][k] * jacobian[(k, c)]).sum()
            }),
            DVector::from_fn(2, |r, _| basis[r].dot(&velocity)),
        ),
        EeTask::Pose => {
            let rotation_error = orientation_error(&pose.rotation, &ee.rotation);
            let omega = angular + rotation_error * gain;
            (
                top_rows(jacobian, 6),
                DVector::from_iterator(6, velocity.iter().chain(omega.iter()).copied()),
            )
        }
    }
}

/// The first `rows` rows of a 6×n Jacobian as a dynamic matrix.
fn top_rows(jacobian: &Matrix6xX<f64>, rows: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, jacobian.ncols(), |r, c| jacobian[(r, c)])
}

/// Position of `offset` on `body` at `data`'s configuration.
fn point_on(data: &Data, body: BodyId, offset: &Point3<f64>) -> Point3<f64> {
    data.body_pose(body) * offset
}

/// The nearest obstacle at q_d as a critical point: distance, 3×n positional Jacobian and
/// the unit direction from the obstacle to the robot point.
struct Critical {
    distance: f64,
    jacobian: DMatrix<f64>,
    normal: Vector3<f64>,
}

impl KinematicControl {
    /// Starts at `posture` (the measured one at the first call replaces it) holding the EE
    /// pose it gives, or following `reference`.
    ///
    /// # Panics
    /// If a gain vector does not have one entry per joint (the scene loader checks this).
    pub fn new(
        model: &Model,
        posture: DVector<f64>,
        settings: KinematicSettings,
        reference: Option<Reference>,
    ) -> Self {
        let n = model.dof();
        assert_eq!(posture.len(), n, "one value per joint");
        match &settings.tracking {
            JointTracking::ComputedTorque { kp, kd } => {
                assert!(kp.len() == n && kd.len() == n, "one gain per joint")
            }
            JointTracking::Impedance { stiffness, damping } => {
                assert!(
                    stiffness.len() == n && damping.len() == n,
                    "one gain per joint"
                )
            }
        }
        let mut commanded = Data::new(model);
        model.forward_kinematics(&mut commanded, &posture);
        let home = model.ee_pose(&commanded);
        let parallel =
            matches!(settings.method, RedundancyMethod::ParallelSystem(_)).then(|| ParallelCopy {
                q: posture.clone(),
                data: Data::new(model),
                last_distance: None,
                rate: 0.0,
            });
        KinematicControl {
            model: model.clone(),
            settings,
            reference,
            home,
            commanded,
            measured: Data::new(model),
            q_d: posture,
            qd_d: DVector::zeros(n),
            qdd_d: DVector::zeros(n),
            last_time: None,
            parallel,
            jacobian: Matrix6xX::zeros(n),
            point_jacobian: Matrix6xX::zeros(n),
            fingers: model.finger_coordinates(),
            report: KinematicReport::default(),
        }
    }

    /// The commanded joint positions q_d.
    pub fn commanded(&self) -> &DVector<f64> {
        &self.q_d
    }

    fn target_at(&self, phase: &ReferencePhase) -> (Pose, Vector3<f64>, Vector3<f64>) {
        match &self.reference {
            Some(reference) => phase.sample(reference),
            None => (self.home, Vector3::zeros(), Vector3::zeros()),
        }
    }

    /// Critical points at q_d from an estimate: each point's distance corrected by how far
    /// q_d has moved it relative to the measured arm.
    fn critical_points(&mut self, estimate: &ObstacleEstimate) -> Vec<Critical> {
        let mut out = Vec::with_capacity(estimate.points.len());
        for p in &estimate.points {
            let at_command = point_on(&self.commanded, p.body, &p.offset);
            let at_measured = point_on(&self.measured, p.body, &p.offset);
            let away = at_command - p.obstacle;
            let length = away.norm();
            if length <= 1e-9 {
                continue;
            }
            let distance = p.distance + length - (at_measured - p.obstacle).norm();
            self.model.point_jacobian(
                &self.commanded,
                p.body,
                &at_command,
                &mut self.point_jacobian,
            );
            leave_out_fingers(&mut self.point_jacobian, &self.fingers);
            out.push(Critical {
                distance,
                jacobian: top_rows(&self.point_jacobian, 3),
                normal: away / length,
            });
        }
        out
    }

    /// The 1-D obstacle task on the soft minimum of the distances.
    fn obstacle_task(&self, points: &[Critical]) -> Option<ObstacleTask> {
        let nearest = points
            .iter()
            .map(|c| c.distance)
            .fold(f64::INFINITY, f64::min);
        if !nearest.is_finite() {
            return None;
        }
        let tau = self.settings.soft_min;
        let weights: Vec<f64> = points
            .iter()
            .map(|c| {
                if tau > 0.0 {
                    (-(c.distance - nearest) / tau).exp()
                } else if c.distance == nearest {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        let total: f64 = weights.iter().sum();
        let n = self.model.dof();
        let mut jacobian = DMatrix::zeros(1, n);
        for (c, w) in points.iter().zip(&weights) {
            jacobian += c.normal.transpose() * &c.jacobian * (w / total);
        }
        let distance = if tau > 0.0 {
            nearest - tau * total.ln()
        } else {
            nearest
        };
        Some(ObstacleTask { jacobian, distance })
    }

    /// q̇_d at q_d for the current task and obstacles.
    fn resolve(&mut self, input: &ControlInput<'_>, dt: f64) -> Result<DVector<f64>, ControlError> {
        let target = self.target_at(&input.reference);
        let s = &self.settings;
        let (task, gain, damping) = (s.task, s.task_gain, s.damping);
        let (jacobian, velocity) = task_at(
            &self.model,
            &self.commanded,
            task,
            gain,
            &target,
            &mut self.jacobian,
        );
        let task_now = Task {
            jacobian: &jacobian,
            velocity: &velocity,
        };
        let points = input
            .obstacles
            .map(|e| self.critical_points(e))
            .unwrap_or_default();
        let obstacle = self.obstacle_task(&points);
        self.report.distance = obstacle.as_ref().map(|o| o.distance);
        let resolved: Resolved = match self.settings.method {
            RedundancyMethod::Tracking => redundancy::tracking(task_now, damping)?,
            RedundancyMethod::GradientProjection { gain } => {
                gradient_projection(task_now, obstacle.as_ref(), gain, damping)?
            }
            RedundancyMethod::MaciejewskiKlein(transition) => {
                self.report.priority = obstacle
                    .as_ref()
                    .map_or(0.0, |o| transition.priority(o.distance));
                maciejewski_klein(task_now, obstacle.as_ref(), &transition, damping)?
            }
            RedundancyMethod::TaskTransition(transition) => {
                self.report.priority = obstacle
                    .as_ref()
                    .map_or(0.0, |o| transition.priority(o.distance));
                task_transition(task_now, obstacle.as_ref(), &transition, damping)?
            }
            RedundancyMethod::ParallelSystem(parallel) => {
                self.parallel_step(task_now, &target, &points, &parallel, dt)?
            }
        };
        self.report.damping = resolved.damping;
        Ok(resolved.qd)
    }

    /// Advances the parallel copy by `dt` and blends avoiding and restoring for the real arm.
    fn parallel_step(
        &mut self,
        task: Task<'_>,
        target: &(Pose, Vector3<f64>, Vector3<f64>),
        points: &[Critical],
        settings: &ParallelSystem,
        dt: f64,
    ) -> Result<Resolved, ControlError> {
        let s = &self.settings;
        let (task_kind, gain, damping, margin) = (s.task, s.task_gain, s.damping, s.limit_margin);
        let model = &self.model;
        let copy = self.parallel.as_mut().expect("made with the method");
        // The copy: pure tracking on its own configuration.
        model.forward_kinematics(&mut copy.data, &copy.q);
        let (copy_jacobian, copy_velocity) = task_at(
            model,
            &copy.data,
            task_kind,
            gain,
            target,
            &mut self.jacobian,
        );
        let copy_qd = redundancy::tracking(
            Task {
                jacobian: &copy_jacobian,
                velocity: &copy_velocity,
            },
            damping,
        )?
        .qd;
        let elbow_copy = Point3::from(copy.data.body_pose(settings.elbow).translation.vector);
        model.point_jacobian(
            &copy.data,
            settings.elbow,
            &elbow_copy,
            &mut self.point_jacobian,
        );
        let elbow_copy_velocity = self.point_jacobian.fixed_rows::<3>(0) * &copy_qd;
        copy.q += &copy_qd * dt;
        clamp_to_limits(model, &mut copy.q, None, margin);

        // Restoring: the real (commanded) elbow towards the copy's.
        let elbow = Point3::from(self.commanded.body_pose(settings.elbow).translation.vector);
        model.point_jacobian(
            &self.commanded,
            settings.elbow,
            &elbow,
            &mut self.point_jacobian,
        );
        let elbow_jacobian = top_rows(&self.point_jacobian, 3);
        let restore_velocity = elbow_copy_velocity + (elbow_copy - elbow) * settings.restore_gain;
        let restore_velocity = DVector::from_column_slice(restore_velocity.as_slice());
        let measured_elbow = self.measured.body_pose(settings.elbow).translation.vector;
        self.report.elbow_error = Some((elbow_copy.coords - measured_elbow).norm());

        // Avoiding: the nearest critical point away from its obstacle at v(d).
        let nearest = points
            .iter()
            .min_by(|a, b| a.distance.total_cmp(&b.distance));
        let blend = match nearest {
            Some(c) => {
                if dt > 0.0
                    && let Some(last) = copy.last_distance
                {
                    let raw = (c.distance - last) / dt;
                    let k = dt / (settings.rate_filter + dt);
                    copy.rate += k * (raw - copy.rate);
                }
                copy.last_distance = Some(c.distance);
                settings.blend.weight(c.distance, copy.rate)
            }
            None => {
                copy.last_distance = None;
                copy.rate = 0.0;
                0.0
            }
        };
        self.report.priority = blend;
        let avoid_velocity = nearest.map(|c| {
            DVector::from_column_slice((c.normal * settings.avoidance_speed(c.distance)).as_slice())
        });
        parallel_system(
            task,
            nearest
                .zip(avoid_velocity.as_ref())
                .map(|(c, v)| (&c.jacobian, v)),
            (&elbow_jacobian, &restore_velocity),
            blend,
            damping,
        )
    }

    /// The inner loop's torques for the measured state.
    fn joint_torques(&mut self, input: &ControlInput<'_>, tau: &mut DVector<f64>) {
        let (q, qd) = (input.q, input.qd);
        match &self.settings.tracking {
            JointTracking::ComputedTorque { kp, kd } => {
                let n = q.len();
                let acceleration = DVector::from_iterator(
                    n,
                    (0..n).map(|i| {
                        self.qdd_d[i]
                            + kd[i] * (self.qd_d[i] - qd[i])
                            + kp[i] * (self.q_d[i] - q[i])
                    }),
                );
                self.model
                    .inverse_dynamics(&mut self.measured, q, qd, &acceleration, tau);
            }
            JointTracking::Impedance { stiffness, damping } => {
                self.model.gravity_torques(&mut self.measured, q, tau);
                for i in 0..q.len() {
                    tau[i] +=
                        stiffness[i] * (self.q_d[i] - q[i]) + damping[i] * (self.qd_d[i] - qd[i]);
                }
            }
        }
    }

    /// Why the arm must hold still now, if it must.
    fn stop_reason(&self, input: &ControlInput<'_>) -> Option<SafeStopReason> {
        estimate_stop_reason(input, self.settings.stale_after?)
    }
}

/// Clamps `q` inside the joint limits less `margin`; zeroes the velocity of every joint it
/// clamped.
fn clamp_to_limits(
    model: &Model,
    q: &mut DVector<f64>,
    mut velocity: Option<&mut DVector<f64>>,
    margin: f64,
) {
    for (i, (lower, upper)) in model.position_limits().enumerate() {
        if !(lower.is_finite() && upper.is_finite()) {
            continue;
        }
        let (lo, hi) = if upper - lower > 2.0 * margin {
            (lower + margin, upper - margin)
        } else {
            let mid = 0.5 * (lower + upper);
            (mid, mid)
        };
        if q[i] < lo || q[i] > hi {
            q[i] = q[i].clamp(lo, hi);
            if let Some(v) = velocity.as_deref_mut() {
                v[i] = 0.0;
            }
        }
    }
}

/// Scales `qd` uniformly so no joint exceeds its velocity limit.
fn clamp_velocity(model: &Model, qd: &mut DVector<f64>) {
    let ratio = model
        .joints()
        .zip(qd.iter())
        .filter(|(j, _)| j.velocity_limit.is_finite() && j.velocity_limit > 0.0)
        .map(|(j, v)| v.abs() / j.velocity_limit)
        .fold(0.0, f64::max);
    if ratio > 1.0 {
        *qd /= ratio;
    }
}

impl Controller for KinematicControl {
    fn name(&self) -> &'static str {
        self.settings.method.name()
    }

    /// q_d (and the parallel copy) where the arm is held, at rest.
    fn hold(&mut self, q: &DVector<f64>) {
        self.q_d.copy_from(q);
        self.qd_d.fill(0.0);
        self.qdd_d.fill(0.0);
        if let Some(copy) = self.parallel.as_mut() {
            copy.q.copy_from(q);
        }
    }

    fn compute(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        let dt = match self.last_time {
            None => {
                // Start from where the arm is (the parallel copy too).
                self.q_d.copy_from(input.q);
                if let Some(copy) = self.parallel.as_mut() {
                    copy.q.copy_from(input.q);
                }
                0.0
            }
            Some(last) => (input.time - last).max(0.0),
        };
        self.last_time = Some(input.time);
        self.model.forward_kinematics(&mut self.measured, input.q);
        self.model
            .forward_kinematics(&mut self.commanded, &self.q_d);
        self.report = KinematicReport {
            elbow_error: self.report.elbow_error,
            ..KinematicReport::default()
        };
        out.safe_stop = self.stop_reason(input);
        let mut qd_new = if out.safe_stop.is_some() {
            DVector::zeros(self.q_d.len())
        } else {
            let qd = self.resolve(input, dt)?;
            if qd.iter().any(|v| !v.is_finite()) {
                return Err(ControlError::Numerical(
                    "the strategy produced a non-finite joint velocity".into(),
                ));
            }
            qd
        };
        clamp_velocity(&self.model, &mut qd_new);
        // q̇_d changes by at most max_acceleration · dt: on the first call (dt = 0) it stays
        // at rest.
        let change = &qd_new - &self.qd_d;
        let allowed = self.settings.max_acceleration * dt;
        let largest = change.amax();
        if largest > allowed {
            qd_new = &self.qd_d + change * (allowed / largest);
        }
        self.q_d += &qd_new * dt;
        clamp_to_limits(
            &self.model,
            &mut self.q_d,
            Some(&mut qd_new),
            self.settings.limit_margin,
        );
        // The feed-forward acceleration, bounded too (a joint stopped at its limit would
        // otherwise ask for its whole velocity change in one step).
        let a = self.settings.max_acceleration;
        self.qdd_d = if dt > 0.0 {
            ((&qd_new - &self.qd_d) / dt).map(|v| v.clamp(-a, a))
        } else {
            DVector::zeros(qd_new.len())
        };
        self.qd_d = qd_new;
        self.joint_torques(input, &mut out.torques);
        let r = &self.report;
        let mut signal = |name, value| out.signals.push(Signal { name, value });
        if let Some(d) = r.distance {
            signal("obstacle_distance_m", d);
        }
        signal("priority", r.priority);
        signal("pinv_damping", r.damping);
        if let Some(e) = r.elbow_error {
            signal("elbow_error_m", e);
        }
        check_torques(&out.torques)
    }
}
