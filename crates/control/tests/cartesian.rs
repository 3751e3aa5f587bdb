//! Cartesian impedance with repulsion: the intensity law, the dodging direction, the
//! stiffness an external force meets, and an arm pushed away by an obstacle estimate.

use nalgebra::{DVector, Matrix6xX, Point3, Vector3};
use workcell_control::{
    CartesianImpedance, ControlInput, ControlOutput, ControlPointEstimate, Controller,
    ImpedanceGains, ObstacleEstimate, ObstacleKind, ReferencePhase, Repulsion, SafeStopReason,
    Strategy, saturate,
};
use workcell_model::{Data, Model};
use workcell_scene::parse_scene;
use workcell_sim::Simulation;

const POSTURE: [f64; 7] = [0.0, 0.5, 0.0, -1.3, 0.0, 0.9, 0.0];

fn simulation() -> Simulation {
    let q: Vec<String> = POSTURE.iter().map(|v| format!("{v:?}")).collect();
    let text = format!(
        "[scene]\nduration = 5.0\nfloor = false\n[robot]\nmodel = \"iiwa14\"\nq = [{}]\n",
        q.join(", ")
    );
    Simulation::new(&parse_scene(&text, std::path::Path::new("t.toml")).unwrap())
}

/// Runs `ticks` steps; `external` is a force (N) on the EE origin, applied as Jᵀ F;
/// `obstacles` is handed to the controller as if perception had just seen it (its frame
/// time follows the clock) unless `fresh` is false.
fn run(
    sim: &mut Simulation,
    controller: &mut CartesianImpedance,
    ticks: u64,
    external: Vector3<f64>,
    obstacles: Option<&ObstacleEstimate>,
    fresh: bool,
) -> (Point3<f64>, ControlOutput) {
    let model: Model = sim.model().clone();
    let mut data = Data::new(&model);
    let mut jacobian = Matrix6xX::zeros(model.dof());
    let mut out = ControlOutput::new(model.dof());
    for _ in 0..ticks {
        let (q, qd) = (sim.q().clone(), sim.qd().clone());
        let estimate = obstacles.map(|o| ObstacleEstimate {
            frame_time: if fresh { sim.time() } else { o.frame_time },
            ..o.clone()
        });
        let input = ControlInput {
            tick: sim.tick(),
            time: sim.time(),
            q: &q,
            qd: &qd,
            obstacles: estimate.as_ref(),
            reference: ReferencePhase::real_time(sim.time()),
        };
        controller.step(&input, &mut out).unwrap();
        let mut tau = out.torques.clone();
        saturate(&model, &mut tau);
        model.forward_kinematics(&mut data, &q);
        model.ee_jacobian(&data, &mut jacobian);
        tau += jacobian.fixed_rows::<3>(0).transpose() * external;
        sim.step(&tau).unwrap();
    }
    model.forward_kinematics(&mut data, sim.q());
    (Point3::from(model.ee_pose(&data).translation.vector), out)
}

#[test]
fn the_intensity_is_an_inverted_sigmoid() {
    let r = Repulsion::default();
    let at = |d: f64| r.intensity(d);
    assert!((at(0.0) - 45.0 / (1.0 + (-5.0f64).exp())).abs() < 1e-12);
    assert!((at(0.0) - 44.70).abs() < 0.01);
    assert!((at(r.rho / 2.0) - 22.5).abs() < 1e-12);
    assert!((at(r.rho) - 45.0 / (1.0 + 5.0f64.exp())).abs() < 1e-12);
    assert!(at(r.rho) < 0.31 && at(1.0) < at(r.rho));
}

#[test]
fn dodging_pushes_sideways_in_the_ee_plane_and_falls_back_on_its_axis() {
    let dodge = Repulsion {
        strategy: Strategy::Dodging,
        ..Repulsion::default()
    };
    let z = Vector3::z();
    let ee = Point3::new(0.5, 0.0, 0.5);
    // Obstacle below and to the side: the push has no z component, full intensity.
    let push = dodge.force(&ee, &Point3::new(0.5, -0.1, 0.3), 0.2, &z);
    assert!(!push.dodge_fallback);
    assert!(push.force.z.abs() < 1e-12);
    assert!((push.force.norm() - dodge.intensity(0.2)).abs() < 1e-9);
    assert!(
        push.force.y > 0.0,
        "away from the obstacle's side: {}",
        push.force
    );
    // Straight below, along z: undefined, so it distances instead and says so.
    let push = dodge.force(&ee, &Point3::new(0.5, 0.0, 0.3), 0.2, &z);
    assert!(push.dodge_fallback);
    assert!((push.force - Vector3::z() * dodge.intensity(0.2)).norm() < 1e-9);
    let combined = Repulsion {
        strategy: Strategy::Combined {
            beta1: 1.8,
            beta2: 1.0,
        },
        ..Repulsion::default()
    };
    let obstacle = Point3::new(0.5, -0.1, 0.3);
    let both = combined.force(&ee, &obstacle, 0.2, &z).force;
    let f1 = (ee - obstacle).normalize() * combined.intensity(0.2);
    let f2 = dodge.force(&ee, &obstacle, 0.2, &z).force;
    assert!((both - (f1 * 1.8 + f2)).norm() < 1e-9);
}

#[test]
fn the_impedance_holds_the_pose_and_yields_f_over_k_to_a_force() {
    let mut sim = simulation();
    let model = sim.model().clone();
    let posture = DVector::from_row_slice(&POSTURE);
    let mut controller = CartesianImpedance::new(&model, posture, ImpedanceGains::default(), None);
    let home = Point3::from(controller.target().translation.vector);
    let (held, _) = run(
        &mut sim,
        &mut controller,
        1500,
        Vector3::zeros(),
        None,
        true,
    );
    assert!(
        (held - home).norm() < 1e-3,
        "drifted {} m",
        (held - home).norm()
    );
    for (axis, force) in [(0, 10.0), (1, -8.0), (2, 6.0)] {
        let mut f = Vector3::zeros();
        f[axis] = force;
        let (pushed, _) = run(&mut sim, &mut controller, 3000, f, None, true);
        let deflection = pushed - home;
        let expected = force / 300.0;
        assert!(
            (deflection[axis] - expected).abs() < 0.05 * expected.abs(),
            "axis {axis}: {} m, expected F/K = {expected} m",
            deflection[axis]
        );
        let across = (0..3).filter(|&k| k != axis).map(|k| deflection[k].abs());
        assert!(
            across.fold(0.0, f64::max) < 0.1 * expected.abs(),
            "{deflection}"
        );
    }
}

/// The arm under Cartesian impedance with distancing, the EE position it holds, and an
/// estimate of an obstacle 0.15 m from the EE along +y (seen at time 0).
fn avoiding(sim: &Simulation) -> (CartesianImpedance, Point3<f64>, ObstacleEstimate) {
    let model = sim.model().clone();
    let posture = DVector::from_row_slice(&POSTURE);
    let controller = CartesianImpedance::new(
        &model,
        posture,
        ImpedanceGains::default(),
        Some(Repulsion::default()),
    );
    let home = Point3::from(controller.target().translation.vector);
    let ee = model.frame(model.ee_frame());
    let estimate = ObstacleEstimate {
        frame_time: 0.0,
        points: vec![ControlPointEstimate {
            body: ee.body,
            offset: Point3::from(ee.offset.translation.vector),
            obstacle: home + Vector3::new(0.0, 0.15, 0.0),
            distance: 0.15,
            obstacle_velocity: Vector3::zeros(),
            kind: ObstacleKind::Unknown,
        }],
        stop: None,
        cell: Vec::new(),
    };
    (controller, home, estimate)
}

#[test]
fn an_obstacle_estimate_pushes_the_ee_away() {
    let mut sim = simulation();
    let (mut controller, home, estimate) = avoiding(&sim);
    let (pushed, out) = run(
        &mut sim,
        &mut controller,
        2000,
        Vector3::zeros(),
        Some(&estimate),
        true,
    );
    // The one control point's force, where the EE is now.
    let applied = &out.applied_forces;
    assert_eq!(applied.len(), 1);
    let f = applied[0].force;
    assert!(f.y < -20.0 && f.x.abs() < 1.0, "force {f}");
    assert!(
        (applied[0].point - pushed).norm() < 1e-3,
        "at {}",
        applied[0].point
    );
    // A constant push of |F| against 300 N/m: the EE settles |F|/K away, along −y.
    assert!(
        ((home.y - pushed.y) - f.norm() / 300.0).abs() < 0.005,
        "moved {} m",
        home.y - pushed.y
    );
}

#[test]
fn stale_or_invalid_perception_stops_the_arm_where_it_is() {
    let mut sim = simulation();
    let (mut controller, home, estimate) = avoiding(&sim);
    // Fresh for 0.5 s: the EE is pushed away and no stop is needed.
    let (pushed, out) = run(
        &mut sim,
        &mut controller,
        500,
        Vector3::zeros(),
        Some(&estimate),
        true,
    );
    assert_eq!(out.safe_stop, None);
    assert!(home.y - pushed.y > 0.02, "pushed {} m", home.y - pushed.y);
    // Then perception goes silent: after 0.2 s the arm stops and holds where it was,
    // although the impedance alone would pull it back home.
    let silent = ObstacleEstimate {
        frame_time: sim.time(),
        ..estimate.clone()
    };
    let (before, _) = run(
        &mut sim,
        &mut controller,
        200,
        Vector3::zeros(),
        Some(&silent),
        false,
    );
    let (held, out) = run(
        &mut sim,
        &mut controller,
        1500,
        Vector3::zeros(),
        Some(&silent),
        false,
    );
    assert_eq!(out.safe_stop, Some(SafeStopReason::StalePerception));
    assert!(out.applied_forces.is_empty());
    assert!(
        (held - before).norm() < 0.01,
        "moved {} m while stopped",
        (held - before).norm()
    );
    assert!((held - home).norm() > 0.02, "it did not return home");
    // A non-finite estimate stops it too, with finite torques.
    let mut broken = estimate.clone();
    broken.points[0].distance = f64::NAN;
    let (_, out) = run(
        &mut sim,
        &mut controller,
        10,
        Vector3::zeros(),
        Some(&broken),
        true,
    );
    assert_eq!(out.safe_stop, Some(SafeStopReason::InvalidEstimate));
    // A fresh estimate in which perception asks for a stop gives that stop, with its reason.
    for reason in [
        SafeStopReason::SensorFault,
        SafeStopReason::UnknownZone,
        SafeStopReason::Calibration,
    ] {
        let asking = ObstacleEstimate {
            stop: Some(reason),
            ..estimate.clone()
        };
        let (_, out) = run(
            &mut sim,
            &mut controller,
            10,
            Vector3::zeros(),
            Some(&asking),
            true,
        );
        assert_eq!(out.safe_stop, Some(reason));
        assert!(out.applied_forces.is_empty());
    }
    // A fresh valid estimate resumes the task.
    let (_, out) = run(
        &mut sim,
        &mut controller,
        10,
        Vector3::zeros(),
        Some(&estimate),
        true,
    );
    assert_eq!(out.safe_stop, None);
}
