//! The physics world of a scene: the robot as a rapier multibody driven by joint torques,
//! scripted obstacles and people as kinematic bodies (people also as bodies of mass pulled
//! along their scripts, `crate::people`), a fixed floor.

use nalgebra::{DVector, Point3, Vector3};
use rapier3d_f64::math::{Pose as EnginePose, Rotation as EngineRotation, Vector as EngineVector};
use rapier3d_f64::prelude::*;
use workcell_model::{BodyId, Capsule, JointKind, Model, Pose, PosedCapsule};
use workcell_scene::{
    BodyPart, ObjectId, PART_NAMES, Person, PersonBody, PosedMesh, PosedShape, RobotCollision,
    RobotSurface, Scene, Shape, Snapshot, VisualMesh,
};

use crate::convert;
use crate::distance::{Distances, PairDistance, PosedPart, capsule_shape_distance};
use crate::people::{PartDynamics, PartState, contact_force, pull};
use crate::self_collision::excluded_pairs;
use rapier3d_f64::parry::shape::ConvexPolyhedron;

/// What went wrong while stepping.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("{got} joint torques given, but the robot has {expected} joints")]
    TorqueCount { expected: usize, got: usize },
    #[error("torque on joint {joint} is not a finite number ({value})")]
    NonFiniteTorque { joint: String, value: f64 },
    #[error("the simulation diverged at tick {tick}: joint {joint} has a non-finite {what}")]
    Diverged {
        tick: u64,
        joint: String,
        what: &'static str,
    },
}

/// A robot body touching something at the end of a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    pub tick: u64,
    /// The robot body.
    pub body: BodyId,
    /// What it touches: the floor, an obstacle, a person part or another robot body.
    pub other: ObjectId,
    /// Penetration depth in metres (>= 0; 0 while the engine pushes the pair apart before
    /// the shapes meet).
    pub depth: f64,
    /// The deepest contact point in the world, on the robot.
    pub point: Point3<f64>,
    /// The force the engine applied at this step (N): its normal impulses over the pair's
    /// contact points, summed as vectors, per second of step (0 where it computes none).
    pub force: f64,
}

/// Half extents of the floor slab; its top face is the plane z = 0.
const FLOOR_HALF_EXTENTS: [f64; 3] = [10.0, 10.0, 0.05];
const FLOOR_COLOUR: [f64; 3] = [0.55, 0.55, 0.52];
const FLOOR_REFLECTIVITY: f64 = 0.6;
const ROBOT_REFLECTIVITY: f64 = 0.7;
const ROBOT_COLOUR: [f64; 3] = [0.9, 0.5, 0.1];
/// Stiffness of the motor that holds a mimic joint at its master's scaled position, as an
/// acceleration per unit of error (1/s²): a 60 Hz natural frequency, critically damped.
const MIMIC_STIFFNESS: f64 =
    (2.0 * std::f64::consts::PI * 60.0) * (2.0 * std::f64::consts::PI * 60.0);
/// Damping of that motor (1/s), critical for [`MIMIC_STIFFNESS`].
const MIMIC_DAMPING: f64 = 2.0 * 2.0 * std::f64::consts::PI * 60.0;

/// Coulomb friction coefficient of every collider.
const SURFACE_FRICTION: f64 = 0.5;

/// `person`'s parts one `step` before the run, continued back from its first step at the
/// script's starting speed (a script holds still before time 0), so that a figure of mass
/// set off at that speed is not pulled to it a second time.
fn script_before_start(person: &Person, step: f64) -> [BodyPart; 13] {
    let (start, later) = (person.parts_at(0.0), person.parts_at(step));
    let mut before = start;
    for ((part, s), l) in before.iter_mut().zip(&start).zip(&later) {
        part.a = s.a - (l.a - s.a);
        part.b = s.b - (l.b - s.b);
    }
    before
}

/// A scripted rigid object (obstacle) in the engine.
struct ObjectBody {
    handle: RigidBodyHandle,
    moving: bool,
}

/// One capsule part of a person, a kinematic body of its own (or a dynamic one).
struct PersonPartBody {
    handle: RigidBodyHandle,
    /// Orientation used at the last update (its z axis is the part's axis); kept so that
    /// successive orientations differ by the smallest rotation.
    rotation: EngineRotation,
    /// A dynamic part's mass, spring and pull (`None`: kinematic).
    dynamics: Option<PartDynamics>,
    /// Whether the (dynamic) part touched the robot at the last step.
    touching: bool,
}

/// A compliant contact's force, found after one step and applied during the next.
#[derive(Clone)]
struct CompliantPush {
    robot: RigidBodyHandle,
    person: RigidBodyHandle,
    point: EngineVector,
    /// The force on the person part (N); the robot body takes the opposite.
    on_person: EngineVector,
}

/// Drops contacts between robot body pairs excluded from self-collision, and reports the
/// fixed base touching scripted objects without impulses.
struct SelfContactFilter {
    excluded: Vec<(RigidBodyHandle, RigidBodyHandle)>,
}

impl PhysicsHooks for SelfContactFilter {
    fn filter_contact_pair(&self, context: &PairFilterContext) -> Option<SolverFlags> {
        let (Some(b1), Some(b2)) = (context.rigid_body1, context.rigid_body2) else {
            return Some(SolverFlags::COMPUTE_RIGID_IMPULSES);
        };
        // A dynamic person part touches the robot alone, through its own compliant force
        // (`crate::people`), not the engine's impulses.
        let object = |c: ColliderHandle| decode(context.colliders[c].user_data);
        let (o1, o2) = (object(context.collider1), object(context.collider2));
        let dynamic_person = |o: ObjectId, b: RigidBodyHandle| {
            matches!(o, ObjectId::Person { .. }) && context.bodies[b].is_dynamic()
        };
        if dynamic_person(o1, b1) || dynamic_person(o2, b2) {
            let robot = matches!(o1, ObjectId::Robot(_)) || matches!(o2, ObjectId::Robot(_));
            return robot.then_some(SolverFlags::empty());
        }
        if self
            .excluded
            .iter()
            .any(|&(x, y)| (x, y) == (b1, b2) || (y, x) == (b1, b2))
        {
            return None;
        }
        // With a dynamic body the contact pushes; otherwise this is the fixed base and a
        // scripted object (the only non-dynamic pair its collision types let through),
        // reported without impulses.
        let dynamic = context.bodies[b1].is_dynamic() || context.bodies[b2].is_dynamic();
        Some(if dynamic {
            SolverFlags::COMPUTE_RIGID_IMPULSES
        } else {
            SolverFlags::empty()
        })
    }
}

/// The simulated cell. Build it with [`Simulation::new`], drive it with
/// [`Simulation::step`].
pub struct Simulation {
    scene: Scene,
    world: PhysicsWorld,
    hooks: SelfContactFilter,
    /// The multibody link of each model body (body 0 is the fixed base).
    links: Vec<RigidBodyHandle>,
    multibody: MultibodyIndex,
    obstacles: Vec<ObjectBody>,
    people: Vec<Vec<PersonPartBody>>,
    /// Every person's parts at the current tick, and at the one before.
    person_parts: Vec<[BodyPart; 13]>,
    person_parts_before: Vec<[BodyPart; 13]>,
    /// Every person's scripted parts one step ago and now (what a dynamic figure is
    /// pulled along).
    scripted: Vec<[[BodyPart; 13]; 2]>,
    /// Compliant contacts' forces for the next step.
    compliant: Vec<CompliantPush>,
    /// Per person with a reflex, when it acts (after their first touch), and whether it has.
    reflexes: Vec<(Option<f64>, bool)>,
    tick: u64,
    q: DVector<f64>,
    qd: DVector<f64>,
    contacts: Vec<Contact>,
    distances: Distances,
    capsules: Vec<PosedCapsule>,
    /// Which of the model's capsules stand for the robot (all but those a convex hull
    /// replaces), and the hulls.
    capsule_in_use: Vec<bool>,
    hulls: Vec<RobotHull>,
    /// The engine's pose of every robot body, read back after each step.
    link_poses: Vec<Pose>,
}

/// A collision element of the robot as its convex hull, in its body's frame.
struct RobotHull {
    body: BodyId,
    /// The first capsule fitted to the same geometry (named in the distance pairs).
    capsule: usize,
    shape: ConvexPolyhedron,
}

/// Encodes what a collider belongs to in its user data.
fn encode(object: ObjectId) -> u128 {
    match object {
        ObjectId::Floor => 0,
        ObjectId::Robot(b) => (1 << 64) | b.0 as u128,
        ObjectId::Obstacle(i) => (2 << 64) | i as u128,
        ObjectId::Person { person, part } => (3 << 64) | ((person as u128) << 32) | part as u128,
    }
}

fn decode(data: u128) -> ObjectId {
    let low = (data & u64::MAX as u128) as u64;
    match data >> 64 {
        1 => ObjectId::Robot(BodyId(low as usize)),
        2 => ObjectId::Obstacle(low as usize),
        3 => ObjectId::Person {
            person: (low >> 32) as usize,
            part: (low & u32::MAX as u64) as usize,
        },
        _ => ObjectId::Floor,
    }
}

/// A robot capsule as a shape and its offset in the body: a sphere where the end points
/// coincide.
fn capsule_shape(capsule: &Capsule) -> (Shape, Pose) {
    let radius = capsule.radius;
    if capsule.a == capsule.b {
        let centre = capsule.a;
        (
            Shape::Sphere { radius },
            Pose::translation(centre.x, centre.y, centre.z),
        )
    } else {
        let (a, b) = (capsule.a, capsule.b);
        (Shape::Capsule { a, b, radius }, Pose::identity())
    }
}

/// A collider for a scene shape placed at `offset` in its body.
fn shape_collider(shape: &Shape, offset: &Pose) -> ColliderBuilder {
    let (builder, offset) = match *shape {
        Shape::Box { half_extents } => (
            ColliderBuilder::cuboid(half_extents.x, half_extents.y, half_extents.z),
            *offset,
        ),
        Shape::Sphere { radius } => (ColliderBuilder::ball(radius), *offset),
        Shape::Capsule { a, b, radius } => (
            ColliderBuilder::capsule_from_endpoints(convert::point(&a), convert::point(&b), radius),
            *offset,
        ),
        Shape::Cylinder {
            radius,
            half_length,
        } => (
            ColliderBuilder::cylinder(half_length, radius),
            offset * convert::cylinder_along_z(),
        ),
    };
    builder
        .position(convert::pose(&offset))
        .density(0.0)
        .friction(SURFACE_FRICTION)
}

/// The collision groups of a robot of `bodies` bodies: body i in group i, interacting with
/// every group but those of its `excluded` partners (obstacles, people and the floor are in
/// every group); `None` when there are more bodies than groups.
fn robot_groups(bodies: usize, excluded: &[(BodyId, BodyId)]) -> Option<Vec<InteractionGroups>> {
    if bodies > 32 {
        return None;
    }
    let bit = |i: usize| Group::from_bits_truncate(1 << i);
    Some(
        (0..bodies)
            .map(|i| {
                let mut filter = Group::ALL;
                for &(a, b) in excluded {
                    if a.0 == i {
                        filter &= !bit(b.0);
                    } else if b.0 == i {
                        filter &= !bit(a.0);
                    }
                }
                InteractionGroups::new(bit(i), filter, InteractionTestMode::And)
            })
            .collect(),
    )
}

/// The rotation taking the engine's x axis onto `axis`.
fn x_onto(axis: &Vector3<f64>) -> EngineRotation {
    EngineRotation::from_rotation_arc(EngineVector::X, convert::vector(axis))
}

impl Simulation {
    /// Builds the world of `scene`: the robot at its initial state, obstacles and people at
    /// time 0, the floor if the scene has one.
    pub fn new(scene: &Scene) -> Simulation {
        let model = &scene.robot.model;
        let mut world = PhysicsWorld::new();
        world.gravity = convert::vector(&model.gravity);
        world.integration_parameters.dt = scene.step;
        // One solver pass per step: at 1 ms steps the arm's dynamics need no substeps, and
        // each substep would rebuild and refactor the multibody mass matrix.
        world.integration_parameters.num_solver_iterations = 1;
        // Every contact is determined anew at every step (a recycled pair keeps points up to
        // 5 cm stale), and no body moves fast enough for continuous collision detection.
        world.integration_parameters.contact_recycling = false;
        world.integration_parameters.max_ccd_substeps = 0;

        // Robot bodies at q = 0; the initial posture is set through the multibody below.
        let links = robot_bodies(&mut world, model);
        // Robot body pairs that may not touch are kept apart by collision groups (one group
        // per body, filtering out its excluded partners); a robot of more bodies than there
        // are groups falls back to a contact-filter hook.
        let excluded = excluded_pairs(model);
        let groups = robot_groups(model.body_count(), &excluded);
        let (hulls, capsule_in_use) = robot_colliders(&mut world, scene, &links, groups.as_deref());
        let multibody = robot_joints(&mut world, model, &links);
        let excluded = excluded
            .into_iter()
            .map(|(a, b)| (links[a.0], links[b.0]))
            .collect();

        let mut sim = Simulation {
            scene: scene.clone(),
            world,
            hooks: SelfContactFilter { excluded },
            links,
            multibody,
            obstacles: Vec::new(),
            people: Vec::new(),
            person_parts: scene.people.iter().map(|p| p.parts_at(0.0)).collect(),
            person_parts_before: scene
                .people
                .iter()
                .map(|p| p.parts_at(-scene.step))
                .collect(),
            scripted: (scene.people.iter())
                .map(|p| [script_before_start(p, scene.step), p.parts_at(0.0)])
                .collect(),
            compliant: Vec::new(),
            reflexes: vec![(None, false); scene.people.len()],
            tick: 0,
            q: DVector::zeros(model.dof()),
            qd: DVector::zeros(model.dof()),
            contacts: Vec::new(),
            distances: Distances::default(),
            capsules: Vec::new(),
            capsule_in_use,
            hulls,
            link_poses: vec![Pose::identity(); model.body_count()],
        };
        sim.configure_multibody();
        sim.add_scene_objects();
        sim.set_state(&scene.robot.initial_q, &scene.robot.initial_qd);
        sim
    }

    /// Sets each mimic joint's motor target to its master's scaled position and rate now.
    fn drive_mimic_joints(&mut self) {
        let model = &self.scene.robot.model;
        if !model.has_mimic_joints() {
            return;
        }
        let mb = self
            .world
            .multibody_joints
            .get_multibody_mut(self.multibody)
            .expect("the robot multibody exists");
        for i in model.dof() + 1..model.body_count() {
            let free_axis = match model.bodies()[i].joint.as_ref().map(|j| j.kind) {
                Some(JointKind::Prismatic) => JointAxis::LinX,
                _ => JointAxis::AngX,
            };
            let target = model.body_joint_position(i, &self.q);
            let rate = model.body_joint_rate(i, &self.qd);
            mb.link_mut(i)
                .expect("one link per body")
                .joint
                .data
                .set_motor(free_axis, target, rate, MIMIC_STIFFNESS, MIMIC_DAMPING);
        }
    }

    /// Link order, joint damping, friction and rotor inertia of the multibody.
    fn configure_multibody(&mut self) {
        let dynamics = &self.scene.robot.joint_dynamics;
        let links = &self.links;
        let mb = self
            .world
            .multibody_joints
            .get_multibody_mut(self.multibody)
            .expect("the robot multibody exists");
        // Drops the six free coordinates the multibody starts with for its (fixed) root.
        mb.forward_kinematics(&self.world.bodies, true);
        for (i, handle) in links.iter().enumerate() {
            let link = mb.link(i).expect("one link per body");
            assert_eq!(link.rigid_body_handle(), *handle, "links follow body order");
            if i > 0 {
                assert_eq!(link.assembly_id(), i - 1, "coordinates follow body order");
            }
        }
        // Set explicitly: the engine otherwise damps every angular coordinate by 0.1 N·m·s/rad.
        // Mimic joints (the coordinates after the model's own) get none: their motor drives them.
        let n = dynamics.damping.len();
        mb.damping_mut().fill(0.0);
        mb.damping_mut().rows_mut(0, n).copy_from(&dynamics.damping);
        mb.frictions_mut().fill(0.0);
        mb.frictions_mut()
            .rows_mut(0, n)
            .copy_from(&dynamics.friction);
        mb.armature_mut().fill(0.0);
        mb.armature_mut()
            .rows_mut(0, n)
            .copy_from(&dynamics.rotor_inertia);
        mb.set_self_contacts_enabled(true);
    }

    fn add_scene_objects(&mut self) {
        let world = &mut self.world;
        if self.scene.floor {
            let [x, y, z] = FLOOR_HALF_EXTENTS;
            let floor = world.bodies.insert(
                RigidBodyBuilder::fixed()
                    .translation(EngineVector::new(0.0, 0.0, -z))
                    .user_data(encode(ObjectId::Floor)),
            );
            world.colliders.insert_with_parent(
                ColliderBuilder::cuboid(x, y, z)
                    .friction(SURFACE_FRICTION)
                    .user_data(encode(ObjectId::Floor)),
                floor,
                &mut world.bodies,
            );
        }
        for (index, obstacle) in self.scene.obstacles.iter().enumerate() {
            let moving = !obstacle.motion.is_static();
            let builder = if moving {
                RigidBodyBuilder::kinematic_position_based()
            } else {
                RigidBodyBuilder::fixed()
            };
            let handle = world.bodies.insert(
                builder
                    .pose(convert::pose(&obstacle.motion.pose_at(0.0)))
                    .user_data(encode(ObjectId::Obstacle(index))),
            );
            for part in &obstacle.parts {
                world.colliders.insert_with_parent(
                    shape_collider(&part.shape, &part.offset)
                        .user_data(encode(ObjectId::Obstacle(index))),
                    handle,
                    &mut world.bodies,
                );
            }
            self.obstacles.push(ObjectBody { handle, moving });
        }
        let step = self.scene.step;
        for (person_index, person) in self.scene.people.iter().enumerate() {
            let mut parts = Vec::with_capacity(PART_NAMES.len());
            let dynamic = person.body == PersonBody::Dynamic;
            let later = person.parts_at(step);
            for (part_index, part) in person.parts_at(0.0).iter().enumerate() {
                let (pose, rotation) = part_pose(&part.a, &part.b, None);
                let object = ObjectId::Person {
                    person: person_index,
                    part: part_index,
                };
                let half_length = (part.b - part.a).norm() / 2.0;
                let collider = ColliderBuilder::capsule_z(half_length, part.radius)
                    .friction(SURFACE_FRICTION)
                    .user_data(encode(object));
                let dynamics = dynamic.then(|| PartDynamics::of(part));
                let (body, collider) = match &dynamics {
                    None => (
                        RigidBodyBuilder::kinematic_position_based(),
                        collider.density(0.0),
                    ),
                    Some(d) => {
                        // Moving as its script does, weightless (the pull carries it).
                        let centre = |p: &BodyPart| nalgebra::center(&p.a, &p.b);
                        let velocity = (centre(&later[part_index]) - centre(part)) / step;
                        (
                            RigidBodyBuilder::dynamic()
                                .gravity_scale(0.0)
                                .can_sleep(false)
                                .linvel(convert::vector(&velocity)),
                            collider
                                .mass(d.mass)
                                .active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS),
                        )
                    }
                };
                let handle = world
                    .bodies
                    .insert(body.pose(pose).user_data(encode(object)));
                world
                    .colliders
                    .insert_with_parent(collider, handle, &mut world.bodies);
                parts.push(PersonPartBody {
                    handle,
                    rotation,
                    dynamics,
                    touching: false,
                });
            }
            self.people.push(parts);
        }
    }

    /// Puts the robot at joint positions `q` and velocities `qd` (without stepping) and
    /// refreshes distances; contacts are found by the next step.
    ///
    /// # Panics
    /// If the vectors do not have one entry per joint.
    pub fn set_state(&mut self, q: &DVector<f64>, qd: &DVector<f64>) {
        let n = self.model().dof();
        assert!(q.len() == n && qd.len() == n, "set_state needs {n} values");
        let model = &self.scene.robot.model;
        let mb = self
            .world
            .multibody_joints
            .get_multibody_mut(self.multibody)
            .expect("the robot multibody exists");
        // Mimic joints go straight to their masters' scaled positions and rates.
        let mut displacement: Vec<f64> = (0..n).map(|i| q[i] - self.q[i]).collect();
        let mut mimic_rates = Vec::new();
        for i in model.dof() + 1..model.body_count() {
            let link = mb.link(i).expect("one link per body");
            let coords = link.joint().coords();
            let now = match model.bodies()[i].joint.as_ref().map(|j| j.kind) {
                Some(JointKind::Prismatic) => coords[0],
                _ => coords[3],
            };
            displacement.push(model.body_joint_position(i, q) - now);
            mimic_rates.push(model.body_joint_rate(i, qd));
        }
        mb.apply_displacements(&displacement);
        mb.generalized_velocity_mut().rows_mut(0, n).copy_from(qd);
        for (k, rate) in mimic_rates.into_iter().enumerate() {
            mb.generalized_velocity_mut()[n + k] = rate;
        }
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        self.read_state();
        self.update_distances();
    }

    /// Reads the joint positions and velocities back from the multibody into `q`, `qd`.
    fn read_state(&mut self) {
        let mb = self
            .world
            .multibody_joints
            .get_multibody(self.multibody)
            .expect("the robot multibody exists");
        let model = &self.scene.robot.model;
        for (i, body) in model.bodies().iter().enumerate().skip(1).take(model.dof()) {
            let coords = mb.link(i).expect("one link per body").joint().coords();
            self.q[i - 1] = match body.joint.as_ref().map(|j| j.kind) {
                Some(JointKind::Prismatic) => coords[0],
                _ => coords[3],
            };
        }
        self.qd
            .copy_from(&mb.generalized_velocity().rows(0, model.dof()));
        for (pose, handle) in self.link_poses.iter_mut().zip(&self.links) {
            *pose = convert::to_pose(self.world.bodies[*handle].position());
        }
    }

    /// The scene this world was built from.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The robot model (mounted at the scene's base pose).
    pub fn model(&self) -> &Model {
        &self.scene.robot.model
    }

    /// Steps taken so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Simulated time in seconds.
    pub fn time(&self) -> f64 {
        self.scene.time_of(self.tick)
    }

    /// Measured joint positions (exact; encoder noise is added by the caller).
    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }

    /// Measured joint velocities.
    pub fn qd(&self) -> &DVector<f64> {
        &self.qd
    }

    /// Pose of a robot body in the engine.
    pub fn link_pose(&self, body: BodyId) -> Pose {
        self.link_poses[body.0]
    }

    /// Pose of obstacle `index` (in `Scene::obstacles`) in the engine.
    pub fn obstacle_pose(&self, index: usize) -> Pose {
        convert::to_pose(self.world.bodies[self.obstacles[index].handle].position())
    }

    /// Every person's capsule parts at the current tick.
    pub fn person_parts(&self) -> &[[BodyPart; 13]] {
        &self.person_parts
    }

    /// A person whose reflex is due now stops walking and withdraws the hand: their script
    /// from now on is [`workcell_scene::Person::reacting_at`] now.
    fn act_on_reflexes(&mut self) {
        let now = self.time();
        for (person, (due, done)) in self.scene.people.iter_mut().zip(&mut self.reflexes) {
            if let (Some(due), false, Some(reflex)) = (*due, *done, person.reflex)
                && now >= due - 1e-9
            {
                *person = person.reacting_at(now, reflex.withdraw_time);
                *done = true;
            }
        }
    }

    /// Whether person `person`'s reflex has acted (their script changed at that tick).
    pub fn reflex_acted(&self, person: usize) -> bool {
        self.reflexes[person].1
    }

    /// Every person's capsule parts one tick ago (for their velocities).
    pub fn person_parts_before(&self) -> &[[BodyPart; 13]] {
        &self.person_parts_before
    }

    /// The dynamics of the person part `object` (a dynamic figure's).
    fn person_part_dynamics(&self, object: ObjectId) -> PartDynamics {
        let ObjectId::Person { person, part } = object else {
            unreachable!("a person part");
        };
        self.people[person][part]
            .dynamics
            .expect("a dynamic figure's part")
    }

    /// Contacts of the robot at the end of the last step, deepest first per pair.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Ground-truth distances at the current tick.
    pub fn distances(&self) -> &Distances {
        &self.distances
    }

    /// Applies the joint torques `tau` for one step and advances the world.
    ///
    /// Each joint torque τᵢ acts as an equal and opposite pair on the two bodies the joint
    /// connects: +τᵢ aᵢ on the child, −τᵢ aᵢ on the parent (aᵢ the joint axis in the world).
    /// The engine maps body wrenches to joint space through the body Jacobians, Q = Σ Jᵦᵀ wᵦ.
    /// The angular Jacobian columns of the child and the parent are the same for every
    /// coordinate above joint i (ω_child = ω_parent + aᵢ q̇ᵢ), so the pair cancels there,
    /// leaves aᵢ·τᵢaᵢ = τᵢ on coordinate i and nothing below it. A prismatic joint gets
    /// ±fᵢ aᵢ at one common point, which cancels the same way.
    pub fn step(&mut self, tau: &DVector<f64>) -> Result<(), SimError> {
        let model = &self.scene.robot.model;
        let n = model.dof();
        if tau.len() != n {
            return Err(SimError::TorqueCount {
                expected: n,
                got: tau.len(),
            });
        }
        if let Some(i) = (0..n).find(|&i| !tau[i].is_finite()) {
            return Err(SimError::NonFiniteTorque {
                joint: model.joint(i).name.clone(),
                value: tau[i],
            });
        }
        for handle in &self.links {
            let rb = &mut self.world.bodies[*handle];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for (i, body) in model.bodies().iter().enumerate().skip(1).take(n) {
            let joint = body.joint.as_ref().expect("jointed body");
            let child_pose = *self.world.bodies[self.links[i]].position();
            let axis = child_pose.rotation * convert::vector(&joint.axis);
            let parent = self.links[body.parent.expect("jointed body").0];
            let t = tau[i - 1];
            match joint.kind {
                JointKind::Prismatic => {
                    let at = child_pose.translation;
                    self.world.bodies[self.links[i]].add_force_at_point(axis * t, at, true);
                    self.world.bodies[parent].add_force_at_point(-axis * t, at, true);
                }
                _ => {
                    self.world.bodies[self.links[i]].add_torque(axis * t, true);
                    self.world.bodies[parent].add_torque(-axis * t, true);
                }
            }
        }

        // Scripted objects go to where their scripts put them at the next tick.
        let next_time = self.scene.time_of(self.tick + 1);
        for (obstacle, body) in self.scene.obstacles.iter().zip(&self.obstacles) {
            if body.moving {
                let pose = convert::pose(&obstacle.motion.pose_at(next_time));
                self.world.bodies[body.handle].set_next_kinematic_position(pose);
            }
        }
        self.person_parts_before.clone_from(&self.person_parts);
        self.act_on_reflexes();
        for (((person, parts), posed), scripted) in (self.scene.people.iter())
            .zip(&mut self.people)
            .zip(&mut self.person_parts)
            .zip(&mut self.scripted)
        {
            let next = person.parts_at(next_time);
            if person.body == PersonBody::Kinematic {
                *posed = next;
                for (part, body) in posed.iter().zip(parts.iter_mut()) {
                    let (pose, rotation) = part_pose(&part.a, &part.b, Some(body.rotation));
                    body.rotation = rotation;
                    self.world.bodies[body.handle].set_next_kinematic_position(pose);
                }
                continue;
            }
            let step = self.scene.step;
            for (k, body) in parts.iter().enumerate() {
                let dynamics = body.dynamics.as_ref().expect("a dynamic figure's part");
                let rb = &mut self.world.bodies[body.handle];
                let state = PartState {
                    centre: convert::to_point(rb.translation()),
                    axis: convert::to_vector(rb.rotation() * EngineVector::Z),
                    velocity: convert::to_vector(rb.linvel()),
                    angular_velocity: convert::to_vector(rb.angvel()),
                };
                let [before, now] = &scripted;
                let scripts = [&before[k], &now[k], &next[k]];
                let (force, torque) = pull(dynamics, &state, scripts, step, body.touching);
                rb.reset_forces(false);
                rb.reset_torques(false);
                rb.add_force(convert::vector(&force), true);
                rb.add_torque(convert::vector(&torque), true);
            }
            *scripted = [scripted[1], next];
        }
        for push in self.compliant.drain(..) {
            let at = push.point;
            self.world.bodies[push.person].add_force_at_point(push.on_person, at, true);
            self.world.bodies[push.robot].add_force_at_point(-push.on_person, at, true);
        }

        self.drive_mimic_joints();
        self.world.step_with_events(&self.hooks, &());
        self.tick += 1;
        // A dynamic figure is where the engine has taken it.
        for ((person, parts), posed) in (self.scene.people.iter())
            .zip(&self.people)
            .zip(&mut self.person_parts)
        {
            if person.body == PersonBody::Kinematic {
                continue;
            }
            for (part, body) in posed.iter_mut().zip(parts) {
                let rb = &self.world.bodies[body.handle];
                let centre = convert::to_point(rb.translation());
                let axis = convert::to_vector(rb.rotation() * EngineVector::Z);
                let half = body.dynamics.as_ref().map_or(0.0, |d| d.half_length);
                part.a = centre - axis * half;
                part.b = centre + axis * half;
            }
        }

        self.read_state();
        for i in 0..n {
            let what = if !self.q[i].is_finite() {
                "position"
            } else if !self.qd[i].is_finite() {
                "velocity"
            } else {
                continue;
            };
            return Err(SimError::Diverged {
                tick: self.tick,
                joint: self.scene.robot.model.joint(i).name.clone(),
                what,
            });
        }
        self.update_contacts();
        self.update_distances();
        Ok(())
    }

    fn update_contacts(&mut self) {
        self.contacts.clear();
        // Compliant contacts with dynamic person parts, before one is kept per part.
        let mut candidates: Vec<(Contact, CompliantPush)> = Vec::new();
        for pair in self.world.narrow_phase.contact_pairs() {
            let (c1, c2) = (
                &self.world.colliders[pair.collider1],
                &self.world.colliders[pair.collider2],
            );
            let (o1, o2) = (decode(c1.user_data), decode(c2.user_data));
            let (robot_collider, body, other, flip) = match (o1, o2) {
                (ObjectId::Robot(b), other) => (c1, b, other, false),
                (other, ObjectId::Robot(b)) => (c2, b, other, true),
                _ => continue,
            };
            let Some((manifold, deepest)) = pair.find_deepest_contact() else {
                continue;
            };
            if let ObjectId::Person { .. } = other {
                let (person_collider, robot_body) = if flip { (c1, c2) } else { (c2, c1) };
                let (Some(person), Some(robot)) = (person_collider.parent(), robot_body.parent())
                else {
                    continue;
                };
                if self.world.bodies[person].is_dynamic() {
                    let depth = -deepest.dist;
                    if depth <= 0.0 {
                        continue;
                    }
                    // The normal from the robot towards the person part.
                    let normal = if flip {
                        -manifold.data.normal
                    } else {
                        manifold.data.normal
                    };
                    let p1 = c1.position() * deepest.local_p1;
                    let p2 = c2.position() * deepest.local_p2;
                    let point = (p1 + p2) * 0.5;
                    let closing = (self.world.bodies[robot].velocity_at_point(point)
                        - self.world.bodies[person].velocity_at_point(point))
                    .dot(normal);
                    let part = self.person_part_dynamics(other);
                    let force = contact_force(
                        depth + closing * self.scene.step / 2.0,
                        closing,
                        part.spring_constant,
                    );
                    let push = CompliantPush {
                        robot,
                        person,
                        point,
                        on_person: normal * force,
                    };
                    let on_robot = if flip { p2 } else { p1 };
                    let contact = Contact {
                        tick: self.tick,
                        body,
                        other,
                        depth,
                        point: convert::to_point(on_robot),
                        force,
                    };
                    candidates.push((contact, push));
                    continue;
                }
            }
            // The engine's contacts are speculative: it pushes a pair apart a step or two
            // before the shapes meet, once they would meet within the step. A pair it
            // pushes is touching as far as the robot is concerned.
            let force = pair.total_impulse().length() / self.scene.step;
            if deepest.dist > 0.0 && force == 0.0 {
                continue;
            }
            let local = if flip {
                deepest.local_p2
            } else {
                deepest.local_p1
            };
            let point = robot_collider.position() * local;
            self.contacts.push(Contact {
                tick: self.tick,
                body,
                other,
                depth: (-deepest.dist).max(0.0),
                point: convert::to_point(point),
                force,
            });
        }
        // A person part that overlaps several robot bodies (capsules overlap at the joints)
        // is pressed by the deepest alone: one spring per part, not one per robot capsule.
        for (i, (contact, push)) in candidates.iter().enumerate() {
            let deeper = |(j, (c, _)): (usize, &(Contact, CompliantPush))| {
                c.other == contact.other
                    && (c.depth > contact.depth || (c.depth == contact.depth && j < i))
            };
            if !candidates.iter().enumerate().any(deeper) {
                self.contacts.push(*contact);
                self.compliant.push(push.clone());
            }
        }
        // A first touch sets a reflex going.
        let now = self.time();
        for contact in &self.contacts {
            if let ObjectId::Person { person, .. } = contact.other
                && let Some(reflex) = self.scene.people[person].reflex
                && self.reflexes[person].0.is_none()
            {
                self.reflexes[person].0 = Some(now + reflex.reaction_time);
            }
        }
        for parts in &mut self.people {
            for part in parts.iter_mut() {
                part.touching = false;
            }
        }
        for (contact, _) in &candidates {
            if let ObjectId::Person { person, part } = contact.other {
                self.people[person][part].touching = true;
            }
        }
        self.contacts.sort_by_key(|c| (c.body, c.other));
    }

    fn update_distances(&mut self) {
        let model = &self.scene.robot.model;
        self.capsules.clear();
        for capsule in model.capsules() {
            let pose = &self.link_poses[capsule.body.0];
            self.capsules.push(PosedCapsule {
                body: capsule.body,
                a: pose * capsule.a,
                b: pose * capsule.b,
                radius: capsule.radius,
            });
        }
        let t = self.time();
        let pairs = &mut self.distances.pairs;
        pairs.clear();
        for (object, part) in posed_objects(&self.scene, &self.person_parts, t) {
            let posed = PosedPart::new(&object.shape, &object.pose);
            for (k, capsule) in self.capsules.iter().enumerate() {
                if !self.capsule_in_use[k] {
                    continue;
                }
                let (distance, on_robot, on_object) = posed.distance(capsule);
                pairs.push(PairDistance {
                    capsule: k,
                    body: capsule.body,
                    object: object.object,
                    part,
                    distance,
                    on_robot,
                    on_object,
                });
            }
            for hull in &self.hulls {
                let pose = &self.link_poses[hull.body.0];
                let (distance, on_robot, on_object) = posed.hull_distance(&hull.shape, pose);
                pairs.push(PairDistance {
                    capsule: hull.capsule,
                    body: hull.body,
                    object: object.object,
                    part,
                    distance,
                    on_robot,
                    on_object,
                });
            }
        }
    }

    /// Ground truth for perception: the distance from `point` to the nearest obstacle or
    /// person surface at the current tick (negative inside), and what that is; `None` in a
    /// cell without obstacles or people.
    pub fn obstacle_distance(&self, point: &Point3<f64>) -> Option<(f64, ObjectId)> {
        // A capsule of zero length and radius is the point itself.
        let probe = PosedCapsule {
            body: BodyId(0),
            a: *point,
            b: *point,
            radius: 0.0,
        };
        posed_objects(&self.scene, &self.person_parts, self.time())
            .map(|(object, _)| {
                let (d, _, _) = capsule_shape_distance(&probe, &object.shape, &object.pose);
                (d, object.object)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// The first collider along the ray `origin + t · direction` (t <= `max_t`), through the
    /// engine's bounding-volume tree: what it belongs to and t. Colliders are where the last
    /// step left them.
    pub fn cast_ray(
        &self,
        origin: &Point3<f64>,
        direction: &Vector3<f64>,
        max_t: f64,
    ) -> Option<(ObjectId, f64)> {
        let ray = Ray::new(convert::point(origin), convert::vector(direction));
        self.world
            .cast_ray(&ray, max_t, true, QueryFilter::default())
            .map(|(collider, t)| (decode(self.world.colliders[collider].user_data), t))
    }

    /// Every shape of the cell, posed at the current tick, for the synthetic camera.
    pub fn snapshot(&self) -> Snapshot {
        let mut shapes = Vec::new();
        if self.scene.floor {
            shapes.push(floor_shape());
        }
        let model = self.model();
        let robot = &self.scene.robot;
        let seen_meshes: &[VisualMesh] = match robot.seen_as {
            RobotSurface::Meshes => &robot.visual_meshes,
            RobotSurface::Capsules => &[],
        };
        let meshes: Vec<PosedMesh> = seen_meshes
            .iter()
            .map(|seen| PosedMesh {
                object: ObjectId::Robot(seen.body),
                mesh: seen.mesh.clone(),
                pose: self.link_poses[seen.body.0],
                colour: seen.rgba.map_or(ROBOT_COLOUR, |c| [c[0], c[1], c[2]]),
                reflectivity: ROBOT_REFLECTIVITY,
            })
            .collect();
        for capsule in model.capsules() {
            // A link seen as its meshes is not also seen as its capsules.
            if seen_meshes.iter().any(|m| m.body == capsule.body) {
                continue;
            }
            let colour = model
                .visuals()
                .iter()
                .find(|v| v.body == capsule.body)
                .and_then(|v| v.rgba)
                .map_or(ROBOT_COLOUR, |c| [c[0], c[1], c[2]]);
            let (shape, offset) = capsule_shape(capsule);
            let pose = self.link_poses[capsule.body.0] * offset;
            shapes.push(PosedShape {
                object: ObjectId::Robot(capsule.body),
                shape,
                pose,
                colour,
                reflectivity: ROBOT_REFLECTIVITY,
            });
        }
        shapes.extend(
            posed_objects(&self.scene, &self.person_parts, self.time()).map(|(shape, _)| shape),
        );
        Snapshot {
            tick: self.tick,
            shapes,
            meshes,
        }
    }
}

/// The floor as the sensor sees it: a thin box whose top face is z = 0.
fn floor_shape() -> PosedShape {
    let [x, y, z] = FLOOR_HALF_EXTENTS;
    PosedShape {
        object: ObjectId::Floor,
        shape: Shape::Box {
            half_extents: Vector3::new(x, y, z),
        },
        pose: Pose::translation(0.0, 0.0, -z),
        colour: FLOOR_COLOUR,
        reflectivity: FLOOR_REFLECTIVITY,
    }
}

/// The static part of a scene's cell: the floor (when the scene has one) and every obstacle
/// marked `static`, posed where they stand. Perception's declared background is this,
/// rendered.
pub fn static_snapshot(scene: &Scene) -> Snapshot {
    let mut shapes = Vec::new();
    if scene.floor {
        shapes.push(floor_shape());
    }
    shapes.extend(
        posed_objects(scene, &[], 0.0)
            .map(|(shape, _)| shape)
            .filter(|shape| match shape.object {
                ObjectId::Obstacle(i) => scene.obstacles[i].is_static,
                _ => false,
            }),
    );
    Snapshot {
        tick: 0,
        shapes,
        meshes: Vec::new(),
    }
}

/// Every obstacle part and person part at time `t` (people posed as `person_parts`), with
/// the part's index within its obstacle (0 for people, whose part is in the id).
fn posed_objects<'a>(
    scene: &'a Scene,
    person_parts: &'a [[BodyPart; 13]],
    t: f64,
) -> impl Iterator<Item = (PosedShape, usize)> + 'a {
    let obstacles = scene
        .obstacles
        .iter()
        .enumerate()
        .flat_map(move |(index, obstacle)| {
            let pose = obstacle.motion.pose_at(t);
            obstacle
                .parts
                .iter()
                .enumerate()
                .map(move |(part_index, part)| {
                    let shape = PosedShape {
                        object: ObjectId::Obstacle(index),
                        shape: part.shape,
                        pose: pose * part.offset,
                        colour: obstacle.colour,
                        reflectivity: obstacle.reflectivity,
                    };
                    (shape, part_index)
                })
        });
    let people = scene.people.iter().zip(person_parts).enumerate().flat_map(
        |(person_index, (person, parts))| {
            parts.iter().enumerate().map(move |(part_index, part)| {
                let shape = PosedShape {
                    object: ObjectId::Person {
                        person: person_index,
                        part: part_index,
                    },
                    shape: Shape::Capsule {
                        a: part.a,
                        b: part.b,
                        radius: part.radius,
                    },
                    pose: Pose::identity(),
                    colour: person.colour,
                    reflectivity: person.reflectivity,
                };
                (shape, 0)
            })
        },
    );
    obstacles.chain(people)
}

/// Engine pose of a person part from a → b: centred, with its z axis along the part.
/// Starting from `previous`, the orientation turns by the smallest rotation, so it never
/// jumps about the part's own axis.
fn part_pose(
    a: &Point3<f64>,
    b: &Point3<f64>,
    previous: Option<EngineRotation>,
) -> (EnginePose, EngineRotation) {
    let d = b - a;
    let direction = if d.norm() > 1e-12 {
        convert::vector(&d.normalize())
    } else {
        previous.map_or(EngineVector::Z, |r| r * EngineVector::Z)
    };
    let rotation = match previous {
        Some(r) => {
            (EngineRotation::from_rotation_arc(r * EngineVector::Z, direction) * r).normalize()
        }
        None => EngineRotation::from_rotation_arc(EngineVector::Z, direction),
    };
    let centre = nalgebra::center(a, b);
    (
        EnginePose::from_parts(convert::point(&centre), rotation),
        rotation,
    )
}

/// The robot's bodies at q = 0, inserted into `world` in the model's order: the base fixed,
/// every other body dynamic with its mass properties.
fn robot_bodies(world: &mut PhysicsWorld, model: &Model) -> Vec<RigidBodyHandle> {
    let zero = DVector::zeros(model.dof());
    let mut data = workcell_model::Data::new(model);
    model.forward_kinematics(&mut data, &zero);
    let mut links = Vec::with_capacity(model.body_count());
    for (i, body) in model.bodies().iter().enumerate() {
        let builder = if i == 0 {
            RigidBodyBuilder::fixed()
        } else {
            let inertia = &body.inertia;
            let mass_properties = MassProperties::with_inertia_matrix(
                convert::point(&inertia.com),
                inertia.mass,
                convert::matrix(&inertia.inertia_com),
            );
            RigidBodyBuilder::dynamic()
                .additional_mass_properties(mass_properties)
                .can_sleep(false)
        };
        let handle = world.bodies.insert(
            builder
                .pose(convert::pose(data.body_pose(BodyId(i))))
                .user_data(encode(ObjectId::Robot(BodyId(i)))),
        );
        links.push(handle);
    }
    links
}

/// The robot's colliders on its bodies `links`: its capsules or, with `robot.collision =
/// "convex"`, the convex hull of each box, cylinder and mesh in place of the capsules fitted
/// to it (a hull that cannot be built, from points all in one plane, keeps its capsules).
/// Bodies that may not touch are kept apart by `groups` (or a contact-filter hook without).
/// The hulls, and per capsule whether it is in use.
fn robot_colliders(
    world: &mut PhysicsWorld,
    scene: &Scene,
    links: &[RigidBodyHandle],
    groups: Option<&[InteractionGroups]>,
) -> (Vec<RobotHull>, Vec<bool>) {
    let model = &scene.robot.model;
    // With `robot.collision = "convex"`, each box, cylinder and mesh is its convex hull
    // and the capsules fitted to it step aside (a hull that cannot be built, from points
    // all in one plane, keeps its capsules).
    let mut hulls = Vec::new();
    let mut capsule_in_use = vec![true; model.capsules().len()];
    if scene.robot.collision == RobotCollision::Convex {
        for hull in model.collision_hulls() {
            let points: Vec<_> = hull.points.iter().map(convert::point).collect();
            let Some(shape) = ConvexPolyhedron::from_convex_hull(&points) else {
                continue;
            };
            for k in hull.capsules.clone() {
                capsule_in_use[k] = false;
            }
            hulls.push(RobotHull {
                body: hull.body,
                capsule: hull.capsules.start,
                shape,
            });
        }
    }
    let robot_colliders = model
        .capsules()
        .iter()
        .zip(&capsule_in_use)
        .filter(|(_, used)| **used)
        .map(|(capsule, _)| {
            let (shape, offset) = capsule_shape(capsule);
            (capsule.body, shape_collider(&shape, &offset))
        })
        .chain(hulls.iter().map(|hull| {
            (
                hull.body,
                ColliderBuilder::new(SharedShape::new(hull.shape.clone())),
            )
        }))
        .collect::<Vec<_>>();
    for (body, builder) in robot_colliders {
        let mut builder = builder.user_data(encode(ObjectId::Robot(body)));
        builder = match groups {
            Some(groups) => builder.collision_groups(groups[body.0]),
            None => builder.active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS),
        };
        if body.0 == 0 {
            // The fixed base still reports touching scripted objects (not the floor).
            builder = builder.active_collision_types(
                ActiveCollisionTypes::default() | ActiveCollisionTypes::KINEMATIC_FIXED,
            );
        }
        world
            .colliders
            .insert_with_parent(builder, links[body.0], &mut world.bodies);
    }
    (hulls, capsule_in_use)
}

/// One multibody joint per movable joint between the robot's bodies `links`; the
/// multibody they form.
fn robot_joints(
    world: &mut PhysicsWorld,
    model: &Model,
    links: &[RigidBodyHandle],
) -> MultibodyIndex {
    // One multibody joint per movable joint. Joint frames put the engine's x axis on the
    // model's joint axis: frame 1 = joint origin · R in the parent, frame 2 = R in the
    // child, so the relative pose is R · rot_x(q) · R⁻¹ = rot(axis, q) after the origin,
    // exactly the model's joint transform, and the engine coordinate equals q.
    let mut multibody = None;
    for (i, body) in model.bodies().iter().enumerate().skip(1) {
        let joint = body
            .joint
            .as_ref()
            .expect("every body but the base has a joint");
        let r = x_onto(&joint.axis);
        let (locked, free_axis) = match joint.kind {
            JointKind::Prismatic => (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX),
            _ => (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX),
        };
        let origin = convert::pose(&body.joint_origin);
        let mut builder = GenericJointBuilder::new(locked)
            .local_frame1(origin * EnginePose::from_rotation(r))
            .local_frame2(EnginePose::from_rotation(r))
            .contacts_enabled(false);
        if joint.lower.is_finite() && joint.upper.is_finite() {
            builder = builder.limits(free_axis, [joint.lower, joint.upper]);
        }
        if let Some(mimic) = &body.mimic {
            // A mimic joint is position-driven: a stiff motor holds it at its master's
            // scaled position (targets set every step, see `drive_mimic_joints`).
            builder = builder
                .motor_model(free_axis, MotorModel::AccelerationBased)
                .motor_position(free_axis, mimic.offset, MIMIC_STIFFNESS, MIMIC_DAMPING);
        }
        let parent = body.parent.expect("a jointed body has a parent");
        world
            .multibody_joints
            .insert(links[parent.0], links[i], builder.build(), true)
            .expect("a tree inserts without loops");
        multibody = world
            .multibody_joints
            .rigid_body_link(links[i])
            .map(|l| l.multibody);
    }
    multibody.expect("the model has at least one joint")
}
