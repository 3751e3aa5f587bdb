//! The demo scenes as regression tests.

mod common;

use common::*;
use nalgebra::{DVector, Point3};
use workcell::model::{Data, PosedCapsule};

/// Distance from `p` to the segment a–b.
fn point_segment(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let t = if ab.norm_squared() > 0.0 {
        ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// Distance between two segments: the distance from a point moving along the first to the
/// second is convex in its position, so a golden-section search finds the minimum.
fn segment_segment(a1: &Point3<f64>, b1: &Point3<f64>, a2: &Point3<f64>, b2: &Point3<f64>) -> f64 {
    let f = |s: f64| point_segment(&(a1 + (b1 - a1) * s), a2, b2);
    let (mut lo, mut hi) = (0.0, 1.0);
    let r = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..80 {
        let (m1, m2) = (hi - r * (hi - lo), lo + r * (hi - lo));
        if f(m1) < f(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    f(0.5 * (lo + hi)).min(f(0.0)).min(f(1.0))
}

#[test]
fn the_walk_by_keeps_clear_and_its_minimum_distance_is_the_scripted_one() {
    let scene = scene("demo_person_walkby.toml");
    let metrics = run("demo_person_walkby.toml");
    assert_expectations_passed(&metrics);
    assert!(metrics.contacts.is_empty(), "{:?}", metrics.contacts);
    assert!(metrics.joint_error_max_rad < 1e-4, "the arm held its pose");

    // Independently: the arm where it is held, the person where the script puts them, at
    // every tick, with our own segment distances.
    let model = &scene.robot.model;
    let mut data = Data::new(model);
    model.forward_kinematics(
        &mut data,
        &DVector::from_column_slice(scene.robot.initial_q.as_slice()),
    );
    let mut capsules: Vec<PosedCapsule> = Vec::new();
    model.posed_capsules(&data, &mut capsules);
    let person = &scene.people[0];
    let mut closest = f64::INFINITY;
    for tick in 1..=scene.ticks {
        for part in person.parts_at(scene.time_of(tick)) {
            for c in &capsules {
                let d = segment_segment(&c.a, &c.b, &part.a, &part.b) - c.radius - part.radius;
                closest = closest.min(d);
            }
        }
    }
    let reported = metrics
        .min_distance_m
        .iter()
        .filter(|(pair, _)| pair.object == "visitor")
        .map(|(_, d)| *d);
    let reported = reported.fold(f64::INFINITY, f64::min);
    println!("reported {reported:.6} m, scripted closest approach {closest:.6} m");
    assert!(
        (reported - closest).abs() < 1e-3,
        "reported {reported} m, scripted closest approach {closest} m"
    );
    assert!(
        metrics.camera_frames >= 150,
        "{} frames",
        metrics.camera_frames
    );
}

#[test]
fn the_benchmark_cell_holds_the_arm_still() {
    let metrics = run("bench_workcell.toml");
    assert_expectations_passed(&metrics);
    assert!(
        metrics.joint_error_max_rad < 1e-4,
        "{} rad",
        metrics.joint_error_max_rad
    );
    assert_eq!(metrics.camera_frames, 30);
    assert!(metrics.contacts.is_empty(), "{:?}", metrics.contacts);
}

#[test]
fn the_same_seed_gives_the_same_metrics() {
    let strip = |mut m: workcell::run::metrics::Metrics| {
        m.wall_time_s = 0.0;
        m.real_time_factor = 0.0;
        m.timing_us = workcell::run::metrics::Timing {
            physics_step: None,
            controller: None,
            sensor_frame: None,
            perception_frame: None,
            fusion: None,
            recording: None,
        };
        m
    };
    let mut scene = scene("demo_person_walkby.toml");
    scene.ticks = 600;
    let a = strip(workcell::run::run_scene(&scene).unwrap());
    let b = strip(workcell::run::run_scene(&scene).unwrap());
    assert_eq!(a, b);
}
