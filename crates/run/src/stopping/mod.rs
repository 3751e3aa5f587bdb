//! Stopping times and distances of a robot at a posture, measured in the simulator as
//! ISO 10218-1 Annex B asks (docs/safety.md, "Stop test"), and the table the safety
//! supervisor takes T_s and S_s from.

use nalgebra::{DVector, Matrix6xX};
use serde::Serialize;
use workcell_control::{ProtectiveBrake, StopProfile, saturate};
use workcell_model::{Data, Model};
use workcell_safety::{MeasuredStop, StoppingTable};
use workcell_scene::{Braking, EncoderNoise, JointDynamics, RobotCollision, Scene};
use workcell_sim::Simulation;

use crate::shared::Kept;

mod extension;

/// The fractions of each joint's speed limit tested.
const SPEEDS: [f64; 3] = [0.33, 0.66, 1.0];
/// The longest a stop may take before the test gives up (s).
const GIVE_UP: f64 = 5.0;

/// The stop categories of IEC 60204-1 (docs/safety.md, "Braking").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopCategory {
    /// The power cut after the reaction time; the brakes stop the arm.
    Zero,
    /// A controlled stop, then the brakes engaged and the power cut.
    One,
    /// A controlled stop, the power kept and the posture held: the protective stop.
    Two,
}

impl StopCategory {
    pub const ALL: [StopCategory; 3] = [StopCategory::Zero, StopCategory::One, StopCategory::Two];

    pub fn number(self) -> u8 {
        match self {
            StopCategory::Zero => 0,
            StopCategory::One => 1,
            StopCategory::Two => 2,
        }
    }
}

/// One stop: a joint moving at a fraction of its limit, then braked.
#[derive(Debug, Clone, Serialize)]
pub struct StopRow {
    pub joint: String,
    /// The stop category (IEC 60204-1): 0, 1 or 2.
    pub category: u8,
    /// The payload carried (kg).
    pub payload_kg: f64,
    /// How far the EE stands from the joint's axis, as a share of the farthest the joints
    /// beyond it can put it (Annex B's extension; `None` for a prismatic joint or one with
    /// no rotational joint beyond it).
    pub extension: Option<f64>,
    /// The posture the stop began at (rad or m per joint of the arm).
    pub posture: Vec<f64>,
    pub speed_fraction: f64,
    /// The joint's speed when the stop was commanded (rad/s or m/s), and the EE's (m/s).
    pub speed: f64,
    pub ee_speed_m_s: f64,
    /// Time until every joint moves slower than [`ProtectiveBrake::STANDING`] (s); `None`
    /// when it did not stop within 5 s.
    pub stopping_time_s: Option<f64>,
    /// How far the joint went after the stop was commanded (deg, or m for a prismatic
    /// joint), and how far the EE went (m).
    pub stopping_angle: f64,
    pub ee_travel_m: f64,
}

/// The stop test of `scene`'s robot at its initial posture: for the three joints that move
/// the EE most there, each at 33, 66 and 100 % of its speed limit, braked by the protective
/// stop's [`ProtectiveBrake`] (every joint as hard as its effort limit allows) until every
/// joint of the arm stands (a gripper's fingers left out).
pub fn stop_test(scene: &Scene) -> Result<Vec<StopRow>, String> {
    let robot_only = arm_alone(scene)?;
    let robot = &robot_only.robot;
    let inputs = StopTestInputs {
        model: robot.model.clone(),
        initial_q: robot.initial_q.clone(),
        initial_qd: robot.initial_qd.clone(),
        joint_dynamics: robot.joint_dynamics.clone(),
        encoder_noise: robot.encoder_noise,
        collision: robot.collision,
        braking: robot.braking.clone(),
        payload: robot.payload.mass,
        step: robot_only.step,
        seed: robot_only.seed,
        floor: robot_only.floor,
    };
    // Eighteen simulated stops: a sweep's draws share them.
    STOP_TESTS
        .get_or_make(inputs, |_| stops_of(&robot_only))
        .as_ref()
        .clone()
}

/// The fractions of the rated payload the Annex B stop test adds.
const PAYLOADS: [f64; 3] = [0.33, 0.66, 1.0];

/// [`stop_test`] at the scene's payload, then, for a robot whose rated payload is known, at
/// 33, 66 and 100 % of it (ISO 10218-1 Annex B), each carried where the scene's payload is;
/// then each tested joint at full speed with the arm at 33, 66 and 100 % of its extension
/// (the scene's payload).
pub fn annex_b_stop_test(scene: &Scene) -> Result<Vec<StopRow>, String> {
    let mut rows = stop_test(scene)?;
    let extended = extension_stops(&arm_alone(scene)?)?;
    let payload = scene.robot.payload;
    let Some(rated) = payload.rated else {
        rows.extend(extended);
        return Ok(rows);
    };
    for fraction in PAYLOADS {
        let mut loaded = scene.clone();
        let mass = fraction * rated;
        loaded.robot.payload.mass = mass;
        loaded.robot.model =
            (scene.robot.unloaded_model.clone()).with_payload(mass, &payload.offset);
        rows.extend(stop_test(&loaded)?);
    }
    rows.extend(extended);
    Ok(rows)
}

/// Everything the stop test of a scene depends on: the arm alone in its cell.
#[derive(PartialEq)]
struct StopTestInputs {
    model: Model,
    initial_q: DVector<f64>,
    initial_qd: DVector<f64>,
    joint_dynamics: JointDynamics,
    encoder_noise: EncoderNoise,
    collision: RobotCollision,
    braking: Braking,
    /// The payload's mass (its mass properties are in the model).
    payload: f64,
    step: f64,
    seed: u64,
    floor: bool,
}

/// Stop tests made so far.
static STOP_TESTS: Kept<StopTestInputs, Result<Vec<StopRow>, String>> = Kept::new(8);

/// The stop test of `robot_only`, the arm alone in its cell.
fn stops_of(robot_only: &Scene) -> Result<Vec<StopRow>, String> {
    let q0 = &robot_only.robot.initial_q;
    let mut rows = Vec::new();
    for j in tested_joints(&robot_only.robot.model, q0) {
        rows.extend(stops_at(robot_only, q0, j, &SPEEDS)?);
    }
    Ok(rows)
}

/// The three joints that move the EE of `model` most at posture `q`, in joint order.
fn tested_joints(model: &Model, q: &DVector<f64>) -> Vec<usize> {
    let mut data = Data::new(model);
    model.forward_kinematics(&mut data, q);
    let mut jacobian = Matrix6xX::zeros(model.dof());
    model.ee_jacobian(&data, &mut jacobian);
    let lever = |j: usize| jacobian.fixed_view::<3, 1>(0, j).norm();
    let mut joints: Vec<usize> = (0..model.dof()).collect();
    joints.sort_by(|&a, &b| lever(b).total_cmp(&lever(a)));
    joints.truncate(3);
    joints.sort_unstable();
    joints
}

/// The stops of joint `j` of `robot_only`'s arm from posture `q0`, at each of `speeds`
/// (fractions of its limit), in the three categories.
fn stops_at(
    robot_only: &Scene,
    q0: &DVector<f64>,
    j: usize,
    speeds: &[f64],
) -> Result<Vec<StopRow>, String> {
    let model = &robot_only.robot.model;
    let n = model.dof();
    let mut data = Data::new(model);
    let extension = extension::farthest(model, &mut data, q0, j)
        .map(|(_, far)| extension::axis_distance(model, &mut data, q0, j) / far);
    model.forward_kinematics(&mut data, q0);
    let mut jacobian = Matrix6xX::zeros(n);
    model.ee_jacobian(&data, &mut jacobian);
    let lever = jacobian.fixed_view::<3, 1>(0, j).norm();
    let start_ee = model.ee_pose(&data).translation.vector;
    let braking = &robot_only.robot.braking;
    let joint = model.joint(j);
    if !joint.velocity_limit.is_finite() {
        return Err(format!(
            "joint {} of {} has no velocity limit to test at",
            joint.name, model.name
        ));
    }
    let mut rows = Vec::new();
    for &fraction in speeds {
        let speed = fraction * joint.velocity_limit;
        let mut qd = DVector::zeros(n);
        qd[j] = speed;
        // Categories 1 and 2 make the same controlled stop: it is simulated once.
        let stop = |uncontrolled: bool| -> Result<_, String> {
            let mut sim = Simulation::new(robot_only);
            sim.set_state(q0, &qd);
            let stopped_at = if uncontrolled {
                uncontrolled_stop(&mut sim, braking)?
            } else {
                controlled_stop(&mut sim, braking)?
            };
            Ok((stopped_at, sim.q().clone()))
        };
        let (uncontrolled, controlled) = (stop(true)?, stop(false)?);
        for category in StopCategory::ALL {
            let (stopped_at, q_end) = match category {
                StopCategory::Zero => &uncontrolled,
                _ => &controlled,
            };
            // A category-1 stop then engages the brakes, the drives holding meanwhile.
            let stopped_at = match category {
                StopCategory::One => stopped_at.map(|t| t + braking.brake_engagement),
                _ => *stopped_at,
            };
            model.forward_kinematics(&mut data, q_end);
            let travel = (q_end[j] - q0[j]).abs();
            rows.push(StopRow {
                joint: joint.name.clone(),
                category: category.number(),
                payload_kg: robot_only.robot.payload.mass,
                extension,
                posture: q0.as_slice().to_vec(),
                speed_fraction: fraction,
                speed,
                ee_speed_m_s: lever * speed,
                stopping_time_s: stopped_at,
                stopping_angle: if joint.kind.is_rotational() {
                    travel.to_degrees()
                } else {
                    travel
                },
                ee_travel_m: (model.ee_pose(&data).translation.vector - start_ee).norm(),
            });
        }
    }
    Ok(rows)
}

/// The fractions of the arm's extension the Annex B stop test brakes at.
const EXTENSIONS: [f64; 3] = [0.33, 0.66, 1.0];
/// How far a posture of the extension test keeps from the floor (m).
const FLOOR_CLEARANCE: f64 = 0.02;

/// Whether the arm of `robot_only` at rest at `q` touches nothing (itself, the floor) and
/// keeps [`FLOOR_CLEARANCE`] from the floor.
fn clear_at(robot_only: &Scene, q: &DVector<f64>) -> Result<bool, String> {
    let mut sim = Simulation::new(robot_only);
    sim.set_state(q, &DVector::zeros(q.len()));
    if (sim.distances().minimum()).is_some_and(|d| d.distance < FLOOR_CLEARANCE) {
        return Ok(false);
    }
    let model = &robot_only.robot.model;
    let mut hold = DVector::zeros(q.len());
    model.gravity_torques(&mut Data::new(model), q, &mut hold);
    sim.step(&hold).map_err(|e| e.to_string())?;
    Ok(sim.contacts().is_empty())
}

/// The stops at full speed of each tested joint of `robot_only`'s arm (those of
/// [`stop_test`]) with the arm at 33, 66 and 100 % of its extension for that joint: the
/// joints beyond it turned to put the EE farthest from its axis, then the elbow bent
/// ([`extension::at_share`]; a share the elbow cannot reach comes as near as it can, a
/// posture touching itself or the floor is passed over). A prismatic joint and one whose
/// extension no joint beyond it changes have no such rows.
fn extension_stops(robot_only: &Scene) -> Result<Vec<StopRow>, String> {
    let model = &robot_only.robot.model;
    let q0 = &robot_only.robot.initial_q;
    let mut data = Data::new(model);
    let mut rows = Vec::new();
    for j in tested_joints(model, q0) {
        let Some((far_q, far_d)) = extension::farthest(model, &mut data, q0, j) else {
            continue;
        };
        if far_d < 1e-6 {
            continue;
        }
        let mut done: Vec<DVector<f64>> = Vec::new();
        for share in EXTENSIONS {
            let candidates = extension::at_share(model, &mut data, (&far_q, far_d), j, share);
            let mut chosen = None;
            for (posture, _) in candidates {
                if clear_at(robot_only, &posture)? {
                    chosen = Some(posture);
                    break;
                }
            }
            // A share the elbow cannot reach gives the posture of a nearer share again.
            let Some(posture) = chosen.filter(|p| !done.contains(p)) else {
                continue;
            };
            rows.extend(stops_at(robot_only, &posture, j, &[1.0])?);
            done.push(posture);
        }
    }
    Ok(rows)
}

/// The torques that keep the arm of `sim` moving as it moves (q̈ = 0, `zero`): the command
/// it had when the stop signal came.
fn moving_on(sim: &Simulation, data: &mut Data, zero: &DVector<f64>, tau: &mut DVector<f64>) {
    let model = sim.model();
    model.inverse_dynamics(data, sim.q(), sim.qd(), zero, tau);
    saturate(model, tau);
}

/// A controlled stop of `sim`'s arm from its state (categories 1 and 2): the protective
/// brake with the robot's braking. The time from the signal until every joint stands, or
/// `None` after [`GIVE_UP`].
fn controlled_stop(sim: &mut Simulation, braking: &Braking) -> Result<Option<f64>, String> {
    let model = sim.model().clone();
    let mut data = Data::new(&model);
    let mut brake = ProtectiveBrake::new(&model, sim.scene().step, stop_profile(braking));
    let (mut tau, zero) = (DVector::zeros(model.dof()), DVector::zeros(model.dof()));
    while sim.time() < GIVE_UP {
        if !brake.reacting() && sim.qd().iter().all(|v| v.abs() < ProtectiveBrake::STANDING) {
            return Ok(Some(sim.time()));
        }
        // The brake keeps the command while it reacts, and replaces it after.
        if brake.reacting() {
            moving_on(sim, &mut data, &zero, &mut tau);
        }
        brake.torques(sim.q(), sim.qd(), &mut tau);
        saturate(&model, &mut tau);
        sim.step(&tau).map_err(|e| e.to_string())?;
    }
    Ok(None)
}

/// A category-0 stop of `sim`'s arm: after the reaction time the power is cut and the arm
/// coasts under gravity until the brakes engage; each brake then opposes its joint's motion
/// with at most its torque (and holds the joint once it stands, as far as it can). The
/// time from the signal until every joint stands, or `None` after [`GIVE_UP`].
fn uncontrolled_stop(sim: &mut Simulation, braking: &Braking) -> Result<Option<f64>, String> {
    let model = sim.model().clone();
    let mut data = Data::new(&model);
    let n = model.dof();
    let step = sim.scene().step;
    let steps = |t: f64| (t / step - 1e-6).ceil().max(0.0) as u64;
    let (power_cut, brakes_hold) = (
        steps(braking.reaction_time),
        steps(braking.reaction_time + braking.brake_engagement),
    );
    let (mut tau, mut stop_now, zero) = (DVector::zeros(n), DVector::zeros(n), DVector::zeros(n));
    let mut tick = 0u64;
    while sim.time() < GIVE_UP {
        if tick >= brakes_hold && sim.qd().iter().all(|v| v.abs() < ProtectiveBrake::STANDING) {
            return Ok(Some(sim.time()));
        }
        if tick < power_cut {
            moving_on(sim, &mut data, &zero, &mut tau);
        } else if tick < brakes_hold {
            tau.fill(0.0);
        } else {
            // What would stand the joints within the step, as far as each brake can.
            stop_now.copy_from(sim.qd());
            stop_now /= -step;
            model.inverse_dynamics(&mut data, sim.q(), sim.qd(), &stop_now, &mut tau);
            for (t, limit) in tau.iter_mut().zip(braking.brake_torque.iter()) {
                *t = t.clamp(-limit, *limit);
            }
        }
        sim.step(&tau).map_err(|e| e.to_string())?;
        tick += 1;
    }
    Ok(None)
}

/// The protective brake's stop profile of a robot's braking.
pub fn stop_profile(braking: &Braking) -> StopProfile {
    StopProfile {
        reaction_time: braking.reaction_time,
        deceleration: braking.deceleration.clone(),
    }
}

/// The scene's robot alone in the cell, its gripper's fingers (if any) fixed where their
/// joints' origins put them: the fingers are not the arm, and their slides, held by small
/// effort limits beside the arm's brake, would keep the arm from standing.
fn arm_alone(scene: &Scene) -> Result<Scene, String> {
    let mut alone = scene.clone();
    alone.obstacles.clear();
    alone.people.clear();
    let model = &scene.robot.model;
    let fingers = model.finger_joints();
    if fingers.is_empty() {
        return Ok(alone);
    }
    let arm = model
        .with_joints_fixed(&fingers)
        .map_err(|e| format!("the arm without its fingers: {e}"))?;
    let robot = &mut alone.robot;
    // The arm's coordinates, by joint name, in the robot's.
    let kept: Vec<usize> = arm
        .joints()
        .map(|j| {
            model
                .joint_index(&j.name)
                .expect("the arm's joints are the robot's")
        })
        .collect();
    let pick = |v: &DVector<f64>| DVector::from_iterator(kept.len(), kept.iter().map(|&i| v[i]));
    robot.initial_q = pick(&robot.initial_q);
    robot.initial_qd = pick(&robot.initial_qd);
    let dynamics = &mut robot.joint_dynamics;
    dynamics.damping = pick(&dynamics.damping);
    dynamics.friction = pick(&dynamics.friction);
    dynamics.rotor_inertia = pick(&dynamics.rotor_inertia);
    robot.braking.deceleration = pick(&robot.braking.deceleration);
    robot.braking.brake_torque = pick(&robot.braking.brake_torque);
    robot.visual_meshes.clear();
    robot.model = arm;
    Ok(alone)
}

/// T_s and S_s from stop-test rows, in the EE's speed: each stop at the EE speed it began
/// with, its time and EE travel, made monotone (no faster stop is shorter or quicker than a
/// slower one) so that interpolation stays on the safe side. A stop that never ended counts
/// as the test's give-up time. Beyond the fastest stop the time is held to `longest`
/// ([`longest_controlled_stop`]). `None` without rows.
pub fn stopping_table(rows: &[StopRow], longest: f64) -> Option<StoppingTable> {
    let mut stops: Vec<MeasuredStop> = rows
        .iter()
        .filter(|r| r.category == StopCategory::Two.number())
        .map(|r| MeasuredStop {
            speed: r.ee_speed_m_s,
            time: r.stopping_time_s.unwrap_or(GIVE_UP),
            distance: r.ee_travel_m,
        })
        .collect();
    stops.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    let (mut time, mut distance) = (0.0_f64, 0.0_f64);
    for s in &mut stops {
        time = time.max(s.time);
        distance = distance.max(s.distance);
        s.time = time;
        s.distance = distance;
    }
    StoppingTable::new(stops).map(|t| t.with_longest(longest))
}

/// The longest controlled stop `braking` makes of `model`'s arm (s): the reaction time, then
/// the slowest joint's ramp from its speed limit (the protective brake ramps every joint
/// down together, in the time its slowest one needs). A joint without a finite speed limit
/// gives no bound (infinite).
pub fn longest_controlled_stop(model: &Model, braking: &Braking) -> f64 {
    let ramp = (model.joints().zip(braking.deceleration.iter()))
        .map(|(joint, a)| joint.velocity_limit / a)
        .fold(0.0, f64::max);
    braking.reaction_time + ramp
}
