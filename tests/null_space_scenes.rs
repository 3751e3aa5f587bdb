//! The experiments of Meharikebede (seed 003) and Shen et al. (seed 004), and of Wang et al.
//! (seed 000, with perception), as regression scenes: each strategy against its baseline on
//! the simulation's ground-truth distances.

mod common;

use common::*;

#[test]
fn task_transition_leaves_the_path_around_a_sphere_where_the_baseline_collides() {
    let transition = run("s004_spheres.toml");
    assert_expectations_passed(&transition);
    // The issue's bound is 5 mm; the scene keeps 57 mm, so a regression shows well before.
    let clearance = transition.min_distance_overall_m.unwrap();
    assert!(clearance >= 0.03, "came within {clearance} m");
    assert!(transition.contacts.is_empty(), "{:?}", transition.contacts);
    assert!(
        transition.ee_error_m.last < 0.005,
        "{:?}",
        transition.ee_error_m
    );
    // Avoidance took over for a while: the EE left its path, then came back.
    assert!(
        transition.ee_error_m.max > 0.02,
        "{:?}",
        transition.ee_error_m
    );
    // The traditional approach keeps the EE on its path and so into the sphere.
    let baseline = run_with(
        "s004_spheres.toml",
        &["controller.strategy=maciejewski_klein"],
    );
    let closest = baseline.min_distance_overall_m.unwrap();
    assert!(
        closest < 0.005 || !baseline.contacts.is_empty(),
        "the baseline kept {closest} m"
    );
    assert!(
        baseline.contacts.iter().any(|c| c.object == "on_path"),
        "{:?}",
        baseline.contacts
    );
}

#[test]
fn task_transition_avoids_the_spheres_as_the_kinect_sees_them() {
    // The spheres scene without its floor (whole-arm control points near the base would
    // otherwise keep the floor in view), watched by a Kinect V2 from the front. Seen
    // through the camera the detour is wider (up to 0.48 m off the line, against 0.13 m
    // with ground truth) and the way back to the target slower: 8 s instead of 6 reach it
    // within 1.3 mm for every seed from 1 to 8, where 6 s leave some seeds short.
    let text = std::fs::read_to_string(scene_path("s004_spheres.toml"))
        .unwrap()
        .replace("seed = 4\n", "seed = 4\nfloor = false\n")
        .replace("duration = 6.0\n", "duration = 8.0\n")
        + r#"
[[camera]]
name = "kinect"
preset = "kinect_v2"
position = [1.9, 0.0, 1.3]
look_at = [0.4, 0.0, 0.4]
up = [0.0, 0.0, 1.0]
latency_ticks = 33
"#;
    let seen = |strategy: &str| {
        let text = text.replace(
            "strategy = \"task_transition\"",
            &format!("strategy = \"{strategy}\"\nobstacles = \"perception\""),
        );
        let scene = workcell::scene::parse_scene(&text, &scene_path("s004_spheres.toml"))
            .unwrap_or_else(|e| panic!("{e}"));
        workcell::run::run_scene(&scene).unwrap()
    };
    let transition = seen("task_transition");
    assert_expectations_passed(&transition);
    assert_eq!(transition.safe_stop_s, 0.0);
    let accuracy = transition.perception_error_m.unwrap();
    assert!(accuracy.frames > 100, "{accuracy:?}");
    let baseline = seen("maciejewski_klein");
    assert!(
        !baseline.contacts.is_empty(),
        "{:?}",
        baseline.min_distance_overall_m
    );
}

#[test]
fn task_transition_clears_the_container_walls_and_reaches_the_target() {
    let transition = run("s004_container.toml");
    assert_expectations_passed(&transition);
    let walls = expectation_value(&transition, "clear of the container");
    assert!(
        walls >= 0.03,
        "came within {walls} m of a wall (58 mm expected)"
    );
    assert!(transition.ee_error_m.last < 0.005);
    let tracking = run_with("s004_container.toml", &["controller.strategy=tracking"]);
    assert!(
        tracking.contacts.iter().any(|c| c.object == "container"),
        "without avoidance the tool crosses the walls: {:?}",
        tracking.contacts
    );
}

#[test]
fn gradient_projection_bends_the_planar_arm_away_and_keeps_the_ee_on_its_path() {
    let gradient = run("s003_planar.toml");
    assert_expectations_passed(&gradient);
    let clearance = expectation_value(&gradient, "clear of the point");
    assert!(clearance > 0.02, "{clearance} m (37 mm expected)");
    assert!(gradient.ee_error_m.max < 0.002, "{:?}", gradient.ee_error_m);
    // The minimum-norm solution alone sweeps the first link through the point.
    let tracking = run_with("s003_planar.toml", &["controller.strategy=tracking"]);
    assert!(
        !tracking.contacts.is_empty(),
        "tracking kept {:?} m",
        tracking.min_distance_overall_m
    );
    // PD + gravity compensation (joint impedance) follows q_d too, less tightly.
    let impedance = run_with(
        "s003_planar.toml",
        &["controller.inner_loop=joint_impedance"],
    );
    assert!(impedance.contacts.is_empty());
    assert!(
        impedance.ee_error_m.max < 0.01,
        "{:?}",
        impedance.ee_error_m
    );
}

/// Records the controller's signals over a run.
#[derive(Default)]
struct SignalLog {
    /// (time, elbow error, obstacle distance) per tick.
    samples: Vec<(f64, Option<f64>, Option<f64>)>,
}

impl workcell::run::Observer for SignalLog {
    fn after_tick(&mut self, progress: &workcell::run::observer::Progress<'_>) {
        let signals = &progress.output.signals;
        let get = |name: &str| signals.iter().find(|s| s.name == name).map(|s| s.value);
        self.samples.push((
            progress.started_at,
            get("elbow_error_m"),
            get("obstacle_distance_m"),
        ));
    }
}

#[test]
fn the_parallel_system_lets_the_elbow_dodge_the_seen_stick_and_restores_it() {
    let scene = common::scene("s000_stick.toml");
    let mut log = SignalLog::default();
    let metrics = workcell::run::run_observed(&scene, &mut log).unwrap();
    assert_expectations_passed(&metrics);
    assert!(metrics.contacts.is_empty(), "{:?}", metrics.contacts);
    // The stick detector saw the stick, and measured its skeleton distance closely.
    let accuracy = metrics.perception_error_m.expect("stick frames");
    assert!(accuracy.frames > 100 && accuracy.max < 0.02, "{accuracy:?}");
    // d_o = 0.5 m: the stick is "in" while the detected distance is below it.
    let influence = 0.5;
    let inside: Vec<f64> = log
        .samples
        .iter()
        .filter(|(_, _, d)| d.is_some_and(|d| d < influence))
        .map(|s| s.0)
        .collect();
    let (entered, left) = (inside[0], *inside.last().unwrap());
    let elbow = |from: f64, to: f64| {
        log.samples
            .iter()
            .filter(|s| s.0 >= from && s.0 < to)
            .filter_map(|s| s.1)
            .fold(0.0f64, f64::max)
    };
    // Before the stick comes the elbow follows the copy's (once the start-up transient of the
    // sinusoid, which begins at full speed, is over); during the approach it gives way;
    // within 2 s after the stick has left it is back within 5 mm.
    let before = elbow(1.0, entered);
    assert!(before < 0.002, "elbow off by {before} m before the stick");
    let dodge = elbow(entered, left);
    assert!(
        dodge > 0.2,
        "the elbow moved only {dodge} m (0.30 m expected)"
    );
    let after = elbow(left + 2.0, f64::INFINITY);
    assert!(
        after < 0.005,
        "{after} m off 2 s after the stick left at {left} s"
    );
    let soon = elbow(left + 1.0, f64::INFINITY);
    assert!(
        soon < 0.002,
        "{soon} m off 1 s after the stick left (0.6 mm expected)"
    );
    // The minimum-norm solution alone lets the stick hit the arm.
    let tracking = run_with("s000_stick.toml", &["controller.strategy=tracking"]);
    assert!(
        !tracking.contacts.is_empty(),
        "{:?}",
        tracking.min_distance_overall_m
    );
}
