//! The engine and the model agree: the same gravity, the same accelerations, the same link
//! poses; damping is only what the scene asks for.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector};
use workcell_model::{BodyId, Data, Model};
use workcell_sim::Simulation;

fn gravity(model: &Model, data: &mut Data, q: &DVector<f64>) -> DVector<f64> {
    let mut g = DVector::zeros(model.dof());
    model.gravity_torques(data, q, &mut g);
    g
}

#[test]
fn gravity_torques_hold_random_postures_still() {
    let model = model("iiwa14");
    let mut data = Data::new(&model);
    let mut rng = rng(7);
    let mut held = 0;
    while held < 4 {
        let q0 = random_q(&model, &mut rng, 0.8);
        let mut sim = Simulation::new(&scene("iiwa14", q0.as_slice(), ""));
        sim.step(&gravity(&model, &mut data, &q0)).unwrap();
        if !sim.contacts().is_empty() {
            continue; // a folded posture touching itself is not a test of gravity
        }
        for _ in 1..5000 {
            let tau = gravity(&model, &mut data, sim.q());
            sim.step(&tau).unwrap();
        }
        let drift = (sim.q() - &q0).amax();
        assert!(drift < 1e-4, "drifted {drift} rad from {}", q0.transpose());
        assert!(sim.contacts().is_empty());
        held += 1;
    }
}

#[test]
fn accelerations_match_the_equations_of_motion() {
    for robot in ["iiwa14", "anthro7", "planar3"] {
        let model = model(robot);
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut rng = rng(11);
        let mut sim = Simulation::new(&scene(robot, &vec![0.0; n], ""));
        let mut mass = DMatrix::zeros(n, n);
        let mut bias = DVector::zeros(n);
        let mut checked = 0;
        while checked < 10 {
            let q = random_q(&model, &mut rng, 0.8);
            let qd = random_q(&model, &mut rng, 0.8).map(|v| v.clamp(-1.5, 1.5));
            let tau = DVector::from_iterator(
                n,
                (0..n).map(|_| rand::RngExt::random_range(&mut rng, -20.0..20.0)),
            ) + gravity(&model, &mut data, &q);
            sim.set_state(&q, &qd);
            sim.step(&tau).unwrap();
            if !sim.contacts().is_empty() {
                continue;
            }
            model.mass_matrix(&mut data, &q, &mut mass);
            model.nonlinear_effects(&mut data, &q, &qd, &mut bias);
            let expected = mass.clone().lu().solve(&(&tau - &bias)).unwrap();
            let measured = (sim.qd() - &qd) / sim.scene().step;
            let error = (&measured - &expected).norm() / expected.norm();
            assert!(
                error < 0.01,
                "{robot}: q̈ off by {:.3}%\nengine {}\nmodel  {}",
                error * 100.0,
                measured.transpose(),
                expected.transpose()
            );
            checked += 1;
        }
    }
}

#[test]
fn a_prismatic_joint_is_driven_by_its_force_alone() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/slider.urdf");
    let model = Model::from_urdf_file(path).unwrap();
    let n = model.dof();
    let mut data = Data::new(&model);
    let mut rng = rng(5);
    let mut sim = Simulation::new(&scene(path, &vec![0.0; n], ""));
    let (mut mass, mut bias) = (DMatrix::zeros(n, n), DVector::zeros(n));
    for _ in 0..10 {
        let q = random_q(&model, &mut rng, 0.8);
        let qd = random_q(&model, &mut rng, 0.8).map(|v| v.clamp(-1.0, 1.0));
        let tau = DVector::from_iterator(
            n,
            (0..n).map(|_| rand::RngExt::random_range(&mut rng, -10.0..10.0)),
        );
        sim.set_state(&q, &qd);
        sim.step(&tau).unwrap();
        model.mass_matrix(&mut data, &q, &mut mass);
        model.nonlinear_effects(&mut data, &q, &qd, &mut bias);
        let expected = mass.clone().lu().solve(&(&tau - &bias)).unwrap();
        let measured = (sim.qd() - &qd) / sim.scene().step;
        let error = (&measured - &expected).norm() / expected.norm();
        assert!(error < 0.01, "q̈ off by {:.3}%", error * 100.0);
    }
}

#[test]
fn engine_link_poses_equal_forward_kinematics_at_every_step() {
    let model = model("iiwa14");
    let mut data = Data::new(&model);
    let q0 = [0.2, 0.5, -0.3, -1.1, 0.4, 0.9, 0.1];
    let mut sim = Simulation::new(&scene("iiwa14", &q0, ""));
    let mut worst: f64 = 0.0;
    for k in 0..1500 {
        // Gravity compensation plus a swinging torque: a fast, non-trivial motion.
        let mut tau = gravity(&model, &mut data, sim.q());
        let t = k as f64 * 1e-3;
        for i in 0..7 {
            tau[i] += 8.0 * (3.0 * t + i as f64).sin();
        }
        sim.step(&tau).unwrap();
        model.forward_kinematics(&mut data, sim.q());
        for b in 0..model.body_count() {
            let engine = sim.link_pose(BodyId(b));
            let fk = data.body_pose(BodyId(b));
            let dp = (engine.translation.vector - fk.translation.vector).amax();
            let dr = (engine.rotation.matrix() - fk.rotation.matrix()).amax();
            worst = worst.max(dp).max(dr);
        }
    }
    assert!(sim.qd().amax() > 0.5, "the arm should have moved");
    assert!(worst < 1e-9, "engine and FK differ by {worst:e}");
}

/// Kinetic plus potential energy of the arm.
fn energy(model: &Model, data: &mut Data, q: &DVector<f64>, qd: &DVector<f64>) -> f64 {
    let n = model.dof();
    let mut mass = DMatrix::zeros(n, n);
    model.mass_matrix(data, q, &mut mass);
    let kinetic = 0.5 * (qd.transpose() * &mass * qd)[0];
    model.forward_kinematics(data, q);
    kinetic + model.potential_energy(data)
}

#[test]
fn an_undamped_arm_keeps_its_energy_and_a_damped_one_loses_it() {
    // Weightless and spinning, away from the joint limits: only kinetic energy.
    let model = model("iiwa14").with_gravity(nalgebra::Vector3::zeros());
    let mut data = Data::new(&model);
    let q0 = [0.0, 0.6, 0.0, -1.0, 0.0, 0.5, 0.0];
    let qd0 = DVector::from_vec(vec![0.5, -0.4, 0.6, 0.5, -0.7, 0.6, 0.8]);
    let zero = DVector::zeros(7);
    let mut run = |damping: f64| {
        let mut scene = scene("iiwa14", &q0, "");
        scene.robot.model = model.clone();
        scene.robot.initial_qd = qd0.clone();
        scene.robot.joint_dynamics.damping.fill(damping);
        let mut sim = Simulation::new(&scene);
        let e0 = energy(&model, &mut data, sim.q(), sim.qd());
        for _ in 0..1000 {
            sim.step(&zero).unwrap();
            assert!(sim.contacts().is_empty());
        }
        let (q, qd) = (sim.q().clone(), sim.qd().clone());
        (e0, energy(&model, &mut data, &q, &qd))
    };
    let (e0, e1) = run(0.0);
    assert!(
        ((e1 - e0) / e0).abs() < 0.005,
        "undamped energy went from {e0} J to {e1} J"
    );
    // The engine's default of 0.1 N·m·s/rad per joint alone would remove several per cent.
    let (d0, d1) = run(0.1);
    assert!(
        (d0 - d1) / d0 > 0.05,
        "damping removed only {} J of {d0} J",
        d0 - d1
    );
}

#[test]
fn joint_limits_stop_the_arm() {
    let model = model("iiwa14");
    let mut data = Data::new(&model);
    let mut sim = Simulation::new(&scene("iiwa14", &[0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0], ""));
    for _ in 0..1500 {
        let mut tau = gravity(&model, &mut data, sim.q());
        tau[3] -= 40.0; // drive joint 4 into its lower limit
        sim.step(&tau).unwrap();
    }
    let lower = model.joint(3).lower;
    assert!(
        (sim.q()[3] - lower).abs() < 0.01,
        "joint 4 at {} rad, limit {lower}",
        sim.q()[3]
    );
}

#[test]
fn bad_torques_are_refused() {
    let mut sim = Simulation::new(&scene("planar3", &[0.0; 3], ""));
    let err = sim.step(&DVector::zeros(2)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "2 joint torques given, but the robot has 3 joints"
    );
    let err = sim
        .step(&DVector::from_vec(vec![0.0, f64::NAN, 0.0]))
        .unwrap_err();
    assert!(err.to_string().starts_with("torque on joint"), "{err}");
    assert!(err.to_string().contains("NaN"), "{err}");
    assert_eq!(sim.tick(), 0, "a refused step does not advance time");
}

#[test]
fn a_mimic_finger_follows_its_master_in_the_engine_as_in_the_model() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../model/tests/data/gripper.urdf"
    );
    let model = Model::from_urdf_file(path).unwrap();
    assert_eq!(model.dof(), 3, "shoulder, wrist and the left finger");
    let mut data = Data::new(&model);
    let mut sim = Simulation::new(&scene(path, &[0.3, -0.4, 0.02], ""));
    let right = model.body_of_link("right_finger").unwrap();
    let thumb = model.body_of_link("thumb_link").unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..1500 {
        // Hold against gravity, swing the arm, and close then open the fingers, all within
        // the joints' limits.
        let mut tau = gravity(&model, &mut data, sim.q());
        let t = k as f64 * 1e-3;
        tau[0] += 1.0 * (4.0 * t).sin();
        tau[1] += 0.3 * (5.0 * t).cos();
        tau[2] += 0.05 * (6.0 * t).sin();
        sim.step(&tau).unwrap();
        model.forward_kinematics(&mut data, sim.q());
        for body in [right, thumb] {
            let engine = sim.link_pose(body);
            let fk = data.body_pose(body);
            worst = worst.max((engine.translation.vector - fk.translation.vector).amax());
        }
    }
    assert!(
        sim.qd()[2].abs() > 1e-3 || (sim.q()[2] - 0.01).abs() > 1e-3,
        "the left finger should have moved"
    );
    assert!(
        worst < 2e-4,
        "the engine's followers stray {worst:e} m from the model's kinematics"
    );
}
