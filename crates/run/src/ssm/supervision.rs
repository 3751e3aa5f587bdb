//! The supervisor acting on the run: every control point's separation from what the
//! controller's estimate says may be a person, the verdict, and the protective stop's brake
//! in place of the controller's torques.

use nalgebra::{DVector, Vector3};
use workcell_control::{
    ControlOutput, ObstacleEstimate, ObstacleKind, ProtectiveBrake, ReferencePhase,
};
use workcell_model::{Data, Model};
use workcell_safety::{Separation, Supervisor, Verdict};
use workcell_scene::SsmSource;

use super::SsmPlan;

/// The speed of a point moving at `velocity` along `direction` (towards the other point),
/// or its whole speed when the direction is undefined (the points coincide).
pub(super) fn speed_towards(velocity: &Vector3<f64>, direction: &Vector3<f64>) -> f64 {
    let length = direction.norm();
    if length > 1e-9 {
        velocity.dot(direction) / length
    } else {
        velocity.norm()
    }
}

/// The supervisor acting on the run: the reference's phase for the controller, and the
/// protective stop's brake in place of the controller's torques.
pub(crate) struct Supervision {
    supervisor: Supervisor,
    brake: ProtectiveBrake,
    plan: SsmPlan,
    data: Data,
    separations: Vec<Separation>,
    /// Per separation, whether it is from space no camera sees.
    unseen: Vec<bool>,
    limited_by_unseen: bool,
}

impl Supervision {
    /// The supervision of `plan`, its protective stop braking as the plan's profile says.
    pub fn new(model: &Model, step: f64, plan: &SsmPlan) -> Self {
        Supervision {
            supervisor: Supervisor::new(plan.settings.clone()),
            brake: ProtectiveBrake::new(model, step, plan.profile.clone()),
            plan: plan.clone(),
            data: Data::new(model),
            separations: Vec::new(),
            unseen: Vec::new(),
            limited_by_unseen: false,
        }
    }

    /// The verdict at `time` for the estimate seen from the measured joints: every control
    /// point's separation from an obstacle point that may be a person, its speed and its
    /// speed towards that point and, when measured, the obstacle's speed towards it. A
    /// camera's estimate that has not arrived yet or is stale leaves the supervisor blind,
    /// and the robot stops.
    pub fn supervise(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        estimate: Option<&ObstacleEstimate>,
        time: f64,
    ) -> Verdict {
        self.separations.clear();
        self.unseen.clear();
        let measured = self.supervisor.settings.parameters.human_speed.measured;
        let blind = self.plan.stale_after.is_some_and(|limit| {
            estimate.is_none_or(|e| {
                // An age that is not a number is stale too.
                let age = time - e.frame_time;
                age.is_nan() || age > limit
            })
        });
        if blind {
            self.separations.push(Separation::BLIND);
        } else if let Some(estimate) = estimate {
            let brake = Some(self.plan.brake_estimate(qd));
            model.forward_kinematics(&mut self.data, q);
            // The ground truth gives every robot body against every person part.
            let truth = self.plan.stale_after.is_none() && !estimate.cell.is_empty();
            let points = match self.plan.source {
                SsmSource::Cell => &estimate.cell,
                SsmSource::Zones if truth => &estimate.cell,
                SsmSource::Zones => &estimate.points,
            };
            for p in points.iter().filter(|p| p.kind != ObstacleKind::Object) {
                let point = self.data.body_pose(p.body) * p.offset;
                let v = model.point_velocity(&self.data, p.body, &point, qd);
                let towards = p.obstacle - point;
                self.separations.push(Separation {
                    distance: p.distance,
                    robot_speed: v.norm(),
                    robot_speed_towards: speed_towards(&v, &towards),
                    human_speed: measured.then(|| speed_towards(&p.obstacle_velocity, &-towards)),
                    brake,
                });
                self.unseen.push(p.kind == ObstacleKind::Unseen);
            }
        }
        let verdict = self.supervisor.update(time, &self.separations);
        // What sets the margin: unseen space, or something seen (blind: neither).
        self.limited_by_unseen = verdict
            .limiting
            .and_then(|i| self.unseen.get(i).copied())
            .unwrap_or(false);
        verdict
    }

    /// The last verdict's margin came from space no camera sees (the cell's occupancy).
    pub fn limited_by_unseen(&self) -> bool {
        self.limited_by_unseen
    }

    /// Acts on the controller's `output` for `verdict`: while the protective stop holds,
    /// the brake's torques replace the controller's (no force of its own is applied),
    /// once the robot's controller has reacted to the stop.
    pub fn act(
        &mut self,
        verdict: &Verdict,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        output: &mut ControlOutput,
    ) {
        if verdict.stopped {
            let reacting = self.brake.reacting();
            self.brake.torques(q, qd, &mut output.torques);
            if !reacting {
                output.applied_forces.clear();
            }
        } else {
            self.brake.release();
        }
    }

    pub fn stops(&self) -> u64 {
        self.supervisor.stops()
    }
}

/// The phase for the controller from a verdict.
pub(crate) fn phase_of(verdict: &Verdict) -> ReferencePhase {
    ReferencePhase {
        time: verdict.phase,
        rate: verdict.rate,
    }
}
