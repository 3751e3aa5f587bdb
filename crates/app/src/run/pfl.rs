//! Power and force limiting from the physics: every contact of the robot with a person,
//! scored at its onset against the body region it hits (docs/safety.md, "Power and force
//! limiting").

use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6xX, Vector3};
use workcell_model::{Data, Model, closest_on_segment};
use workcell_safety::{effective_mass, region_of_part, transient_contact};
use workcell_scene::{ObjectId, PART_NAMES, Scene};
use workcell_sim::{Contact, Simulation};

use crate::metrics::PflEvent;

/// Scores contact onsets with people; keeps its own model buffers.
pub(crate) struct PflAssessment {
    data: Data,
    jacobian: Matrix6xX<f64>,
    mass: DMatrix<f64>,
    pub events: Vec<PflEvent>,
}

impl PflAssessment {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        PflAssessment {
            data: Data::new(model),
            jacobian: Matrix6xX::zeros(n),
            mass: DMatrix::zeros(n, n),
            events: Vec::new(),
        }
    }

    /// Scores `contact`, which began at this step of `sim` (at time `now`), if it is with a
    /// person part: the region it hits, the approach speed along the contact normal, the
    /// robot's effective mass there, and the estimated peak force against the transient
    /// limit.
    pub fn onset(&mut self, scene: &Scene, sim: &Simulation, contact: &Contact, now: f64) {
        let ObjectId::Person { person, part } = contact.other else {
            return;
        };
        let model = &scene.robot.model;
        let figure = &scene.people[person];
        let capsule = figure.parts_at(now)[part];
        let before = figure.parts_at(now - scene.step)[part];
        // The normal from the person part's axis to the contact point on the robot.
        let axis_point = closest_on_segment(&contact.point, &capsule.a, &capsule.b);
        let offset = contact.point - axis_point;
        let length = (capsule.b - capsule.a).norm();
        let along = if length > 1e-12 {
            (axis_point - capsule.a).norm() / length
        } else {
            0.0
        };
        let normal = if offset.norm() > 1e-9 {
            offset.normalize()
        } else {
            Vector3::z()
        };
        // The part's velocity at that point, from its motion over the last step.
        let earlier = before.a + (before.b - before.a) * along;
        let part_velocity = (axis_point - earlier) / scene.step;
        // The robot's velocity at the contact point.
        model.forward_kinematics(&mut self.data, sim.q());
        model.point_jacobian(&self.data, contact.body, &contact.point, &mut self.jacobian);
        let positional: Matrix3xX<f64> = self.jacobian.fixed_rows::<3>(0).into_owned();
        let qd: &DVector<f64> = sim.qd();
        let robot_velocity = &positional * qd;
        // Approaching: the robot moves against the normal relative to the part.
        let approach = -(robot_velocity - part_velocity).dot(&normal);
        model.mass_matrix(&mut self.data, sim.q(), &mut self.mass);
        let robot_mass = effective_mass(&positional, &self.mass, &normal).unwrap_or(f64::INFINITY);
        let heading = figure.heading_at(now);
        let facing = Vector3::new(heading.cos(), heading.sin(), 0.0);
        let front = normal.dot(&facing) > 0.0;
        let upper = axis_point.z > 0.5 * (capsule.a.z + capsule.b.z);
        let name = PART_NAMES[part];
        let Some(region) = region_of_part(name, front, upper) else {
            return;
        };
        let score = transient_contact(region, approach, robot_mass);
        self.events.push(PflEvent {
            time_s: now,
            point_m: contact.point.coords.into(),
            robot_link: model.bodies()[contact.body.0].name.clone(),
            person: figure.name.clone(),
            part: name.to_string(),
            region: region.as_str().to_string(),
            relative_speed_m_s: score.relative_speed,
            robot_mass_kg: score.robot_mass,
            energy_j: score.energy,
            force_n: score.force,
            limit_n: score.limit,
            passed: score.passed,
        });
    }
}
