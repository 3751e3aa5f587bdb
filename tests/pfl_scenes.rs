//! Power and force limiting from the physics (docs/safety.md, "Power and force limiting"):
//! every contact of the arm with a person is scored at its onset.

mod common;

use common::*;

#[test]
fn a_hand_reaching_an_arm_that_does_not_avoid_is_scored_at_each_touch() {
    // The worker as a kinematic figure: the engine's rigid contact, which knocks the arm
    // away for a rebound (people with mass are in tests/people.rs of workcell-sim).
    let slow = run_with(
        "s002_hand_approach.toml",
        &[
            "controller.avoidance.enabled=false",
            "person.worker.body=\"kinematic\"",
        ],
    );
    let touches = slow
        .contacts
        .iter()
        .filter(|c| c.object == "worker")
        .count();
    assert!(touches > 0, "the hand reaches the arm");
    assert_eq!(slow.pfl.len(), touches, "one score per touch of the worker");
    for e in &slow.pfl {
        assert_eq!(
            (e.part.as_str(), e.region.as_str()),
            ("right_hand", "hand_and_fingers")
        );
        assert!((1.0..20.0).contains(&e.robot_mass_kg), "{e:?}");
        // F = v √(μ k) with the hand's 0.6 kg and 75 N/mm.
        let mu = 1.0 / (1.0 / 0.6 + 1.0 / e.robot_mass_kg);
        let force = e.relative_speed_m_s * (mu * 75_000.0).sqrt();
        assert!((e.force_n - force).abs() < 1e-9, "{e:?}");
        assert_eq!(e.limit_n, 280.0);
        assert!(e.passed, "{e:?}");
        // The approach speed is the sum of the robot's share and the hand's.
        let sum = e.robot_approach_m_s + e.person_approach_m_s;
        assert!((e.relative_speed_m_s - sum.max(0.0)).abs() < 1e-9, "{e:?}");
    }
    // The first touch: the hand, on its minimum-jerk path, runs into the arm holding its
    // pose. It is scored with the motion both came in with: the arm still (after the step,
    // the engine has it moving with the hand), the hand at about its scripted speed.
    let first = &slow.pfl[0];
    let worker = &scene("s002_hand_approach.toml").people[0];
    let dt = 1e-4;
    let palm_speed =
        (worker.right_palm_at(first.time_s) - worker.right_palm_at(first.time_s - dt)).norm() / dt;
    assert!(first.robot_approach_m_s.abs() < 1e-3, "{first:?}");
    assert!(
        (0.8 * palm_speed..=1.01 * palm_speed).contains(&first.person_approach_m_s),
        "{first:?} against the palm's {palm_speed} m/s"
    );
    assert!(first.person_initiated && first.passed, "{first:?}");
    // Knocked away, the arm springs back into the hand now at rest: its own touch.
    let rebound = slow
        .pfl
        .iter()
        .find(|e| !e.person_initiated)
        .expect("a rebound");
    assert!(rebound.robot_approach_m_s > 0.01, "{rebound:?}");
    assert!(rebound.person_approach_m_s.abs() < 1e-3, "{rebound:?}");
    // The same reach in 0.08 s instead of 0.3 s arrives faster and hits harder.
    let fast = run_with(
        "s002_hand_approach.toml",
        &[
            "controller.avoidance.enabled=false",
            "person.worker.reach.0.duration=0.08",
            "person.worker.body=\"kinematic\"",
        ],
    );
    let (first_slow, first_fast) = (&slow.pfl[0], &fast.pfl[0]);
    assert!(
        first_fast.relative_speed_m_s > 2.0 * first_slow.relative_speed_m_s
            && first_fast.force_n > 2.0 * first_slow.force_n,
        "{first_slow:?} vs {first_fast:?}"
    );
    // With avoidance the arm keeps clear: nothing to score.
    let avoiding = run("s002_hand_approach.toml");
    assert!(avoiding.pfl.is_empty());
}

#[test]
fn a_worker_of_mass_walking_into_the_stopped_arm_is_not_the_robots_quasi_static_contact() {
    // The worker of s018_walk_in walks on through the arm's base: the supervisor has stopped
    // the arm, and the legs (75 kg each) hit it at walking speed. The impacts are the
    // person's own; the forces just after them, while the legs spring back, are not
    // sustained ones, and each part is held to its own region's limit.
    let m = run_with(
        "s018_walk_in.toml",
        &["person.worker.walk.waypoints=[[0.35, 0.0], [2.8, 1.2]]"],
    );
    assert!(m.pfl.len() > 3, "{}", m.pfl.len());
    assert!(
        m.pfl
            .iter()
            .any(|e| !e.transient_passed && e.person_initiated),
        "the legs hit over the transient limit"
    );
    for e in &m.pfl {
        assert!(e.passed, "{e:?}");
        if let Some(f) = e.sustained_force_n {
            assert!(f <= e.quasi_static_limit_n, "{e:?}");
        }
    }
}
