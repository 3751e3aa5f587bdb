//! KinematicControl in the simulated cell: an unreachable target stretches the arm into its
//! singularity without leaving the joint limits or producing bad torques, and a silent
//! camera source stops the arm where it is.

use nalgebra::{DVector, Point3, UnitQuaternion, Vector3};
use workcell_control::{
    ControlInput, ControlOutput, Controller, EeTask, JointTracking, KinematicControl,
    KinematicSettings, ObstacleEstimate, RedundancyMethod, ReferencePhase, SafeStopReason,
    saturate,
};
use workcell_model::linalg::Damping;
use workcell_model::{Data, Pose};
use workcell_scene::parse_scene;
use workcell_sim::Simulation;

const CELL: &str = r#"
[scene]
name = "kinematic"
duration = 4.0
floor = false
[robot]
model = "anthro7"
q = [0.0, 0.6, 0.0, 1.4, 0.0, 0.8, 0.0]
"#;

fn settings(stale_after: Option<f64>) -> KinematicSettings {
    KinematicSettings {
        task: EeTask::Position,
        task_gain: 10.0,
        method: RedundancyMethod::Tracking,
        tracking: JointTracking::ComputedTorque {
            kp: DVector::from_element(7, 400.0),
            kd: DVector::from_element(7, 40.0),
        },
        damping: Damping::default(),
        limit_margin: 0.05,
        max_acceleration: 20.0,
        soft_min: 0.01,
        stale_after,
    }
}

/// Runs `ticks` steps; `estimate` is handed over unchanged (so it ages).
fn run(
    sim: &mut Simulation,
    controller: &mut KinematicControl,
    ticks: u64,
    estimate: Option<&ObstacleEstimate>,
    mut each: impl FnMut(&KinematicControl, &ControlOutput),
) {
    let model = sim.model().clone();
    let mut out = ControlOutput::new(model.dof());
    for _ in 0..ticks {
        let (q, qd) = (sim.q().clone(), sim.qd().clone());
        let input = ControlInput {
            tick: sim.tick(),
            time: sim.time(),
            q: &q,
            qd: &qd,
            obstacles: estimate,
            reference: ReferencePhase::real_time(sim.time()),
        };
        controller.step(&input, &mut out).unwrap();
        each(controller, &out);
        saturate(&model, &mut out.torques);
        sim.step(&out.torques).unwrap();
    }
}

#[test]
fn an_unreachable_target_stretches_the_arm_within_its_limits() {
    let scene = parse_scene(CELL, std::path::Path::new("k.toml")).unwrap();
    let model = scene.robot.model.clone();
    let mut sim = Simulation::new(&scene);
    // 2 m out along x: the arm (reach 1.05 m from the shoulder) ends stretched, singular.
    let target = Pose::from_parts(
        Vector3::new(2.0, 0.0, 0.45).into(),
        UnitQuaternion::identity().to_rotation_matrix(),
    );
    let mut controller = KinematicControl::new(
        &model,
        scene.robot.initial_q.clone(),
        settings(None),
        Some(Box::new(move |_| {
            (target, Vector3::zeros(), Vector3::zeros())
        })),
    );
    let limits: Vec<(f64, f64)> = model.position_limits().collect();
    let mut damped = false;
    run(&mut sim, &mut controller, 3000, None, |c, out| {
        assert!(out.torques.iter().all(|t| t.is_finite()));
        for (i, (lo, hi)) in limits.iter().enumerate() {
            let q = c.commanded()[i];
            assert!(
                q >= lo + 0.05 - 1e-12 && q <= hi - 0.05 + 1e-12,
                "joint {i}: {q}"
            );
        }
        let damping = out.signals.iter().find(|s| s.name == "pinv_damping");
        damped |= damping.expect("reported every call").value > 0.0;
    });
    assert!(
        damped,
        "the stretched arm is singular: damping must have switched on"
    );
    // It points at the target: the EE is on the line from the shoulder towards it.
    let mut data = Data::new(&model);
    model.forward_kinematics(&mut data, sim.q());
    let ee = model.ee_pose(&data).translation.vector;
    let shoulder = Point3::new(0.0, 0.0, 0.45);
    let towards = (Point3::from(target.translation.vector) - shoulder).normalize();
    let off_line = (ee - shoulder.coords) - towards * (ee - shoulder.coords).dot(&towards);
    assert!(
        off_line.norm() < 0.05,
        "EE {ee} is {} m off the line",
        off_line.norm()
    );
}

#[test]
fn a_silent_camera_source_stops_the_arm_where_it_is() {
    let scene = parse_scene(CELL, std::path::Path::new("k.toml")).unwrap();
    let model = scene.robot.model.clone();
    let mut sim = Simulation::new(&scene);
    // A reference moving at 5 cm/s, and one estimate from t = 0 that is never renewed.
    let start = {
        let mut data = Data::new(&model);
        model.forward_kinematics(&mut data, &scene.robot.initial_q);
        model.ee_pose(&data)
    };
    let mut controller = KinematicControl::new(
        &model,
        scene.robot.initial_q.clone(),
        settings(Some(0.2)),
        Some(Box::new(move |t: f64| {
            let mut pose = start;
            pose.translation.vector.y += 0.05 * t;
            (pose, Vector3::new(0.0, 0.05, 0.0), Vector3::zeros())
        })),
    );
    let estimate = ObstacleEstimate {
        frame_time: 0.0,
        points: Vec::new(),
        stop: None,
        cell: Vec::new(),
    };
    let mut moving = 0.0;
    run(&mut sim, &mut controller, 201, Some(&estimate), |c, out| {
        assert_eq!(out.safe_stop, None);
        moving = c.commanded()[0];
    });
    assert!(moving.abs() > 1e-4, "the arm followed the reference");
    // Past 0.2 s without a new frame: q̇_d ramps down within the acceleration limit (a few
    // milliseconds), then q_d stays frozen and the arm settles there.
    let mut held = None;
    let mut tick = 0;
    run(&mut sim, &mut controller, 800, Some(&estimate), |c, out| {
        assert_eq!(out.safe_stop, Some(SafeStopReason::StalePerception));
        tick += 1;
        if tick < 20 {
            return;
        }
        let q = c.commanded().clone();
        if let Some(first) = &held {
            assert_eq!(&q, first, "q_d moved during the stop");
        }
        held.get_or_insert(q);
    });
    let held = held.unwrap();
    assert!(
        (sim.q() - &held).amax() < 2e-3,
        "arm {} vs held {}",
        sim.q(),
        held
    );
}

#[test]
fn a_held_arm_is_commanded_from_where_it_stands() {
    let scene = parse_scene(CELL, std::path::Path::new("k.toml")).unwrap();
    let model = scene.robot.model.clone();
    let mut sim = Simulation::new(&scene);
    // A target 20 cm away: q_d runs ahead of the arm.
    let mut data = Data::new(&model);
    model.forward_kinematics(&mut data, &scene.robot.initial_q);
    let mut target = model.ee_pose(&data);
    target.translation.vector.y += 0.2;
    let mut controller = KinematicControl::new(
        &model,
        scene.robot.initial_q.clone(),
        settings(None),
        Some(Box::new(move |_| {
            (target, Vector3::zeros(), Vector3::zeros())
        })),
    );
    run(&mut sim, &mut controller, 50, None, |_, _| {});
    assert!((controller.commanded() - sim.q()).amax() > 1e-4);
    // Held where it stands (a protective stop), it resumes from there, at rest.
    let held = sim.q().clone();
    controller.hold(&held);
    assert_eq!(controller.commanded(), &held);
    let mut out = ControlOutput::new(model.dof());
    let still = DVector::zeros(model.dof());
    let input = ControlInput {
        tick: sim.tick(),
        time: sim.time(),
        q: &held,
        qd: &still,
        obstacles: None,
        reference: ReferencePhase::real_time(sim.time()),
    };
    controller.step(&input, &mut out).unwrap();
    // One step on, q_d has moved by at most one step of the largest acceleration.
    let moved = (controller.commanded() - &held).amax();
    assert!(moved <= 20.0 * 0.001 * 0.001 + 1e-12, "{moved}");
}
