//! Power and force limiting from the physics (docs/safety.md, "Power and force limiting"):
//! every contact of the arm with a person is scored at its onset.

mod common;

use common::*;

#[test]
fn a_hand_reaching_an_arm_that_does_not_avoid_is_scored_at_each_touch() {
    let slow = run_with(
        "s002_hand_approach.toml",
        &["controller.avoidance.enabled=false"],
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
    }
    // The same reach in 0.08 s instead of 0.3 s arrives faster and hits harder.
    let fast = run_with(
        "s002_hand_approach.toml",
        &[
            "controller.avoidance.enabled=false",
            "person.worker.reach.0.duration=0.08",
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
