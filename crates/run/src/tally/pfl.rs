//! Power and force limiting from the physics: every contact of the robot with a person,
//! scored at its onset against the body region it hits, and, while it lasts, the engine's
//! contact force against the region's quasi-static limit (docs/safety.md, "Power and force
//! limiting").

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6xX, Point3, Vector3};
use workcell_model::{BodyId, Data, Model};
use workcell_safety::{BodyRegion, effective_mass, region_of_part, transient_contact};
use workcell_scene::{BodyPart, ObjectId, PART_NAMES, PersonBody, Scene};
use workcell_sim::{Contact, Simulation};

use crate::metrics::PflEvent;

/// The window (s) over which the engine's contact force is averaged before it is held to
/// the quasi-static limit: long enough to smooth the solver's step-to-step impulses, short
/// against a clamping contact.
pub(crate) const FORCE_WINDOW: f64 = 0.02;

/// Where a contact touches a person part: the part's capsule, the point of its axis
/// nearest the contact, the normal from there to the contact point on the robot, and the
/// part's velocity at that point from its motion over the last step.
struct PartContact {
    capsule: BodyPart,
    axis_point: Point3<f64>,
    normal: Vector3<f64>,
    part_velocity: Vector3<f64>,
}

/// The part `part` of person `person` where `contact` touches it, after the step of `sim`
/// that ended at `now`.
fn part_contact(
    scene: &Scene,
    sim: &Simulation,
    (person, part): (usize, usize),
    contact: &Contact,
    now: f64,
) -> PartContact {
    let capsule = sim.person_parts()[person][part];
    // Where the part was a step ago: on its script, or where the engine had a figure of
    // mass.
    // (A reflex changes the script during the run: the simulation's record then.)
    let before = match scene.people[person].body {
        PersonBody::Kinematic if !sim.reflex_acted(person) => {
            scene.people[person].parts_at(now - scene.step)[part]
        }
        _ => sim.person_parts_before()[person][part],
    };
    let (axis_point, part_velocity) =
        capsule.axis_point_motion(&before, &contact.point, scene.step);
    let offset = contact.point - axis_point;
    let normal = if offset.norm() > 1e-9 {
        offset.normalize()
    } else {
        Vector3::z()
    };
    PartContact {
        capsule,
        axis_point,
        normal,
        part_velocity,
    }
}

/// The robot's joint positions and velocities at one instant.
pub(crate) struct JointState {
    pub q: DVector<f64>,
    pub qd: DVector<f64>,
}

impl JointState {
    /// Takes `sim`'s state without allocating.
    pub fn copy_from(&mut self, sim: &Simulation) {
        self.q.copy_from(sim.q());
        self.qd.copy_from(sim.qd());
    }
}

/// A robot moving into a person part no faster than this (m/s) along the contact normal
/// does not drive the contact: the person runs into it.
const ROBOT_STILL: f64 = 0.01;

/// A person part moving along the contact normal faster than this (m/s) is not at rest
/// against the robot: moving in, it drives the contact itself; moving out, it springs back
/// from an impact.
const PERSON_MOVING: f64 = 0.01;

/// A contact with a person that goes on: its event, the part scored and its region, and
/// the forces of the last window.
struct Touch {
    event: usize,
    part: usize,
    region: BodyRegion,
    forces: VecDeque<f64>,
}

/// Scores contact onsets with people and the forces of the contacts that last; keeps its
/// own model buffers.
pub(crate) struct PflAssessment {
    data: Data,
    jacobian: Matrix6xX<f64>,
    mass: DMatrix<f64>,
    pub events: Vec<PflEvent>,
    /// The touches going on, per robot body and person.
    touching: BTreeMap<(BodyId, usize), Touch>,
}

impl PflAssessment {
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        PflAssessment {
            data: Data::new(model),
            jacobian: Matrix6xX::zeros(n),
            mass: DMatrix::zeros(n, n),
            events: Vec::new(),
            touching: BTreeMap::new(),
        }
    }

    /// Takes in the contact forces of the step at `now`: per robot body and person
    /// touching, the force on the part the touch was scored for (each part against its own
    /// region's limit; forces on other parts are not added to it), averaged over [`FORCE_WINDOW`];
    /// once a touch has lasted a window, its largest average is its sustained force, held
    /// to the region's quasi-static limit. A quasi-static contact is one at rest: while the
    /// part moves along the normal (a scripted person pushing on, which does not yield, or a
    /// person of mass springing back from an impact) the force is a push or an impact's, not
    /// a sustained one, and the window starts again.
    pub fn forces(&mut self, scene: &Scene, sim: &Simulation, now: f64) {
        // Per (body, person): the force on the part scored (each part against its own
        // region's limit), and whether the part moves along the normal; a touch whose part has let go
        // while another part of the person still touches the body goes on unmeasured.
        let mut forces: BTreeMap<(BodyId, usize), (f64, bool)> = BTreeMap::new();
        let mut touching: BTreeSet<(BodyId, usize)> = BTreeSet::new();
        for contact in sim.contacts() {
            if let ObjectId::Person { person, part } = contact.other {
                let key = (contact.body, person);
                touching.insert(key);
                if self.touching.get(&key).is_none_or(|t| t.part != part) {
                    continue;
                }
                let touch = part_contact(scene, sim, (person, part), contact, now);
                let moving = touch.part_velocity.dot(&touch.normal).abs() > PERSON_MOVING;
                let entry = forces.entry(key).or_insert((0.0, false));
                entry.0 += contact.force;
                entry.1 |= moving;
            }
        }
        self.touching.retain(|key, _| touching.contains(key));
        let window = ((FORCE_WINDOW / scene.step).round() as usize).max(1);
        for (key, (force, moving)) in forces {
            let Some(touch) = self.touching.get_mut(&key) else {
                continue;
            };
            if moving {
                touch.forces.clear();
                continue;
            }
            touch.forces.push_back(force);
            if touch.forces.len() > window {
                touch.forces.pop_front();
            }
            if touch.forces.len() < window {
                continue;
            }
            let mean = touch.forces.iter().sum::<f64>() / window as f64;
            let event = &mut self.events[touch.event];
            if event.sustained_force_n.is_none_or(|f| mean > f) {
                let limit = touch.region.limits().quasi_static_force;
                event.sustained_force_n = Some(mean);
                event.quasi_static_limit_n = limit;
                event.passed = (event.transient_passed || event.person_initiated) && mean <= limit;
            }
        }
    }

    /// Scores `contact`, which began at this step of `sim` (at time `now`), if it is with a
    /// person part: the region it hits, the approach speed along the contact normal, the
    /// robot's effective mass there, and the estimated peak force against the transient
    /// limit. The robot's motion is the one it came in with, `before` (q and q̇ at the start
    /// of the step): after the step the engine has already resolved the impact, and the arm
    /// moves with the part along the normal.
    pub fn onset(
        &mut self,
        scene: &Scene,
        sim: &Simulation,
        contact: &Contact,
        now: f64,
        before: &JointState,
    ) {
        let ObjectId::Person { person, part } = contact.other else {
            return;
        };
        let model = &scene.robot.model;
        // The person as the simulation has them now (a reflex may have changed the script).
        let figure = &sim.scene().people[person];
        let PartContact {
            capsule,
            axis_point,
            normal,
            part_velocity,
        } = part_contact(scene, sim, (person, part), contact, now);
        // The robot's velocity at the contact point as it came in.
        model.forward_kinematics(&mut self.data, &before.q);
        model.point_jacobian(&self.data, contact.body, &contact.point, &mut self.jacobian);
        let positional: Matrix3xX<f64> = self.jacobian.fixed_rows::<3>(0).into_owned();
        let robot_velocity = &positional * &before.qd;
        // Approaching: the robot moves against the normal relative to the part.
        let approach = -(robot_velocity - part_velocity).dot(&normal);
        model.mass_matrix(&mut self.data, &before.q, &mut self.mass);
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
        let robot_approach = -robot_velocity.dot(&normal);
        let person_initiated = robot_approach <= ROBOT_STILL;
        self.touching.insert(
            (contact.body, person),
            Touch {
                event: self.events.len(),
                part,
                region,
                forces: VecDeque::new(),
            },
        );
        self.events.push(PflEvent {
            time_s: now,
            point_m: contact.point.coords.into(),
            robot_link: model.bodies()[contact.body.0].name.clone(),
            person: figure.name.clone(),
            part: name.to_string(),
            region: region.as_str().to_string(),
            relative_speed_m_s: score.relative_speed,
            robot_approach_m_s: robot_approach,
            person_approach_m_s: part_velocity.dot(&normal),
            robot_mass_kg: score.robot_mass,
            energy_j: score.energy,
            force_n: score.force,
            limit_n: score.limit,
            transient_passed: score.passed,
            person_initiated,
            sustained_force_n: None,
            quasi_static_limit_n: region.limits().quasi_static_force,
            passed: score.passed || person_initiated,
        });
    }
}
