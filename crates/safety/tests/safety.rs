//! The safety layer's pure parts against hand-computed cases and an independent
//! computation of the effective mass.

use nalgebra::{DMatrix, DVector, Matrix3xX, Vector3};
use workcell_model::{Data, Model};
use workcell_safety::{
    BodyRegion, BrakeEstimate, HumanSpeed, MeasuredStop, ProtectiveStop, Separation, SsmParameters,
    Stopping, StoppingTable, Supervisor, SupervisorSettings, TimeScaling, effective_mass,
    protective_distance, quasi_static_contact, region_of_part, speed_scale, transient_contact,
};
use workcell_scene::SsmSettings;

/// The person's speeds a scene assumes unless told otherwise: ISO 13855's walking speed,
/// the reaching hand's within its range (workcell-scene's `SsmSettings`, the one home of
/// these defaults; the tests below hold them to the standard's numbers).
fn standard_speed() -> HumanSpeed {
    let s = SsmSettings::default();
    HumanSpeed {
        walking: s.walking_speed,
        reaching: s.reaching_speed,
        reach_range: s.reach_range,
        measured: s.measured_speed,
    }
}

fn nothing() -> SsmParameters {
    SsmParameters {
        human_speed: HumanSpeed {
            walking: 0.0,
            reaching: 0.0,
            reach_range: 0.5,
            measured: false,
        },
        reaction_time: 0.0,
        stopping_time: 0.0,
        stopping_distance: Some(0.0),
        intrusion: 0.0,
        sensing_uncertainty: 0.0,
        robot_uncertainty: 0.0,
    }
}

#[test]
fn a_scene_assumes_the_standards_human_speeds_by_default() {
    // ISO 13855: a walking body at 1.6 m/s, a hand or arm at 2.0 m/s; the reach within
    // which the hand's speed is assumed, 0.5 m (docs/safety.md, "Speed and separation
    // monitoring").
    let s = standard_speed();
    assert_eq!((s.walking, s.reaching, s.reach_range), (1.6, 2.0, 0.5));
    assert!(!s.measured, "directed speed is opt-in");
}

#[test]
fn each_term_of_the_protective_distance_alone() {
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    // S_h = v_h (T_r + T_s): walking 1.6 m/s, 0.1 + 0.3 s.
    let p = SsmParameters {
        human_speed: standard_speed(),
        reaction_time: 0.1,
        stopping_time: 0.3,
        ..nothing()
    };
    let far = protective_distance(&p, 2.0, None, 0.0);
    assert!(
        close(far.human, 1.6 * 0.4) && close(far.total, 0.64),
        "{far:?}"
    );
    // Within reach range the hand's 2.0 m/s; and ahead of it, as soon as a walk at
    // 1.6 m/s could bring the person within reach during T_r + T_s (0.5 + 1.6 · 0.4 m).
    let near = protective_distance(&p, 0.4, None, 0.0);
    assert!(close(near.human, 2.0 * 0.4), "{near:?}");
    let ahead = protective_distance(&p, 1.14, None, 0.0);
    assert!(close(ahead.human, 2.0 * 0.4), "{ahead:?}");
    let beyond = protective_distance(&p, 1.15, None, 0.0);
    assert!(close(beyond.human, 1.6 * 0.4), "{beyond:?}");
    // Directed speed: a measured 2.5 m/s is larger and used; a measured 1 m/s is not.
    let directed = SsmParameters {
        human_speed: HumanSpeed {
            measured: true,
            ..standard_speed()
        },
        ..p
    };
    assert!(close(
        protective_distance(&directed, 2.0, Some(2.5), 0.0).human,
        1.0
    ));
    assert!(close(
        protective_distance(&directed, 2.0, Some(1.0), 0.0).human,
        0.64
    ));
    // S_r = v_r T_r, and S_s = v_r T_s / 2 by default: 0.5 m/s, T_r 0.1 s, T_s 0.3 s.
    let robot = SsmParameters {
        reaction_time: 0.1,
        stopping_time: 0.3,
        stopping_distance: None,
        ..nothing()
    };
    let t = protective_distance(&robot, 1.0, None, 0.5);
    assert!(
        close(t.robot_reaction, 0.05) && close(t.robot_stopping, 0.075),
        "{t:?}"
    );
    assert!(close(t.total, 0.125));
    // Moving away adds nothing.
    assert!(close(
        protective_distance(&robot, 1.0, None, -0.5).total,
        0.0
    ));
    // A measured stopping distance replaces the linear deceleration.
    let measured = SsmParameters {
        stopping_distance: Some(0.2),
        ..robot
    };
    assert!(close(
        protective_distance(&measured, 1.0, None, 0.5).robot_stopping,
        0.2
    ));
    // C, Z_d and Z_r add as they are.
    let constant = SsmParameters {
        intrusion: 0.2,
        sensing_uncertainty: 0.03,
        robot_uncertainty: 0.001,
        ..nothing()
    };
    assert!(close(
        protective_distance(&constant, 1.0, None, 0.0).total,
        0.231
    ));
}

#[test]
fn the_hand_tolerates_about_1_5_m_per_s_against_a_2_kg_robot_mass() {
    // μ = (1/0.6 + 1/2)⁻¹ = 0.4615 kg, k = 75 000 N/m, F_max = 280 N:
    // v_max = 280 / √(0.4615 · 75 000) = 1.505 m/s.
    let score = transient_contact(BodyRegion::HandAndFingers, 1.0, 2.0);
    let mu: f64 = 1.0 / (1.0 / 0.6 + 1.0 / 2.0);
    assert!((score.reduced_mass - mu).abs() < 1e-12);
    assert!((score.max_speed - 280.0 / (mu * 75_000.0).sqrt()).abs() < 1e-9);
    assert!(
        (score.max_speed - 1.505).abs() < 1e-3,
        "{}",
        score.max_speed
    );
    assert!((score.force - (mu * 75_000.0).sqrt()).abs() < 1e-9);
    assert!((score.energy - 0.5 * mu).abs() < 1e-12);
    assert!(score.passed);
    assert!(!transient_contact(BodyRegion::HandAndFingers, 1.6, 2.0).passed);
    // No transient contact with the face at any speed; a standstill touch passes.
    assert!(!transient_contact(BodyRegion::Face, 0.01, 2.0).passed);
    assert!(transient_contact(BodyRegion::Face, 0.0, 2.0).passed);
    // Clamping: the quasi-static column.
    assert!(quasi_static_contact(BodyRegion::Chest, 139.0, 5.0).passed);
    assert!(!quasi_static_contact(BodyRegion::Chest, 141.0, 5.0).passed);
}

#[test]
fn the_effective_mass_of_a_point_on_one_free_link_is_the_analytic_one() {
    // A point mass m at the end of a massless link of length l about a revolute joint:
    // along the tangent the point feels m + I_joint / l²; with one joint, M = m l² (+ rotor),
    // J = l along the tangent, so m_R = M / l².
    let (m, l) = (3.0, 0.8);
    let mass = DMatrix::from_element(1, 1, m * l * l);
    let jacobian = Matrix3xX::from_columns(&[Vector3::new(0.0, l, 0.0)]);
    let along = effective_mass(&jacobian, &mass, &Vector3::y()).unwrap();
    assert!((along - m).abs() < 1e-12, "{along}");
    // At 60° off the tangent the point moves half as much along n: four times the mass.
    let n = Vector3::new(60f64.to_radians().sin(), 60f64.to_radians().cos(), 0.0);
    let oblique = effective_mass(&jacobian, &mass, &n).unwrap();
    assert!((oblique - 4.0 * m).abs() < 1e-9, "{oblique}");
    // Along the link the point cannot move: no finite effective mass.
    assert_eq!(effective_mass(&jacobian, &mass, &Vector3::x()), None);
}

#[test]
fn the_effective_mass_on_the_iiwa14_equals_the_explicit_inverse() {
    let model = Model::from_robot_name("iiwa14").unwrap();
    let n = model.dof();
    let mut data = Data::new(&model);
    let q = DVector::from_column_slice(&[0.3, 0.6, -0.2, -1.2, 0.4, 0.9, 0.1]);
    let mut mass = DMatrix::zeros(n, n);
    model.mass_matrix(&mut data, &q, &mut mass);
    model.forward_kinematics(&mut data, &q);
    let ee = model.frame(model.ee_frame());
    let point = data.body_pose(ee.body) * nalgebra::Point3::from(ee.offset.translation.vector);
    let mut jacobian = nalgebra::Matrix6xX::zeros(n);
    model.point_jacobian(&data, ee.body, &point, &mut jacobian);
    // Rows 0–2 are the point's linear velocity.
    let positional = Matrix3xX::from_fn(n, |r, c| jacobian[(r, c)]);
    let inverse = mass.clone().try_inverse().unwrap();
    for normal in [
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
        Vector3::new(1.0, -2.0, 0.5).normalize(),
    ] {
        let explicit = 1.0
            / (normal.transpose() * &positional * &inverse * positional.transpose() * normal)
                [(0, 0)];
        let m = effective_mass(&positional, &mass, &normal).unwrap();
        assert!((m - explicit).abs() < 1e-9 * explicit, "{m} vs {explicit}");
        assert!(m > 0.5 && m < 50.0, "{m} kg at the EE");
    }
}

#[test]
fn the_scale_is_smooth_and_the_phase_never_runs_backwards() {
    assert_eq!(speed_scale(-0.1, 0.3), 0.0);
    assert_eq!(speed_scale(0.0, 0.3), 0.0);
    assert_eq!(speed_scale(0.3, 0.3), 1.0);
    assert_eq!(speed_scale(f64::NAN, 0.3), 0.0);
    assert!((speed_scale(0.15, 0.3) - 0.5).abs() < 1e-12);
    let mut last = 0.0;
    for i in 0..=300 {
        let s = speed_scale(i as f64 * 0.001, 0.3);
        assert!(s >= last);
        last = s;
    }
    // The phase: rate limited, monotone, whatever the targets.
    let mut scaling = TimeScaling::new(5.0);
    let mut phase = 0.0;
    for i in 0..2000 {
        let target = [1.0, -3.0, 0.2, f64::NAN, 2.0][i / 400];
        let before = scaling.rate;
        let now = scaling.advance(0.001, target);
        assert!(now >= phase);
        assert!((scaling.rate - before).abs() <= 5.0 * 0.001 + 1e-12);
        assert!((0.0..=1.0).contains(&scaling.rate));
        phase = now;
    }
    // From full rate to standstill takes 1 / max_rate_change = 0.2 s.
    let mut scaling = TimeScaling::new(5.0);
    let mut ticks = 0;
    while scaling.rate > 0.0 {
        scaling.advance(0.001, 0.0);
        ticks += 1;
    }
    assert_eq!(ticks, 200);
}

#[test]
fn the_protective_stop_engages_at_zero_margin_and_resumes_after_the_hold() {
    let mut stop = ProtectiveStop::new(0.05, 0.5);
    assert!(!stop.update(0.0, 0.2));
    assert!(stop.update(0.1, 0.0), "at S = S_p");
    assert_eq!(stop.stops, 1);
    // Clear, but within the hysteresis: still stopped however long.
    assert!(stop.update(0.2, 0.04));
    assert!(stop.update(2.0, 0.04));
    // Above it for less than the hold: stopped; a dip restarts the hold.
    assert!(stop.update(2.1, 0.1));
    assert!(stop.update(2.4, 0.1));
    assert!(stop.update(2.5, 0.01));
    assert!(stop.update(2.6, 0.1));
    assert!(stop.update(3.0, 0.1));
    assert!(!stop.update(3.1, 0.1), "0.5 s clear");
    assert!(stop.update(3.2, f64::NAN), "no margin is no margin");
    assert_eq!(stop.stops, 2);
}

#[test]
fn every_part_of_the_capsule_figure_has_a_region() {
    for part in workcell_scene::PART_NAMES {
        for (front, upper) in [(true, true), (true, false), (false, true), (false, false)] {
            assert!(region_of_part(part, front, upper).is_some(), "{part}");
        }
    }
    assert_eq!(region_of_part("tail", true, true), None);
    assert_eq!(
        region_of_part("torso", true, false),
        Some(BodyRegion::Abdomen)
    );
    assert_eq!(
        region_of_part("torso", false, true),
        Some(BodyRegion::BackAndShoulders)
    );
    assert_eq!(region_of_part("head", true, true), Some(BodyRegion::Face));
    assert_eq!(
        region_of_part("right_forearm", true, true),
        Some(BodyRegion::LowerArmAndWrist)
    );
}

#[test]
fn stopping_figures_are_interpolated_in_speed() {
    let stop = |speed, time, distance| MeasuredStop {
        speed,
        time,
        distance,
    };
    // The iiwa14's joint 2 at the s002 posture (docs/safety.md): speed (rad/s), time (s) and
    // angle (rad), given out of order.
    let table = StoppingTable::new(vec![
        stop(0.979, 0.023, 0.0162),
        stop(0.490, 0.014, 0.0040),
        stop(1.484, 0.032, 0.0382),
    ])
    .unwrap();
    let close =
        |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
    assert!(close(table.at(0.490), (0.014, 0.0040)));
    assert!(close(table.at(1.484), (0.032, 0.0382)));
    // Halfway between two measured speeds, halfway between their figures.
    let mid = (0.490 + 0.979) / 2.0;
    assert!(close(
        table.at(mid),
        ((0.014 + 0.023) / 2.0, (0.0040 + 0.0162) / 2.0)
    ));
    // From standstill below the slowest; a constant deceleration beyond the fastest.
    assert!(close(table.at(0.0), (0.0, 0.0)));
    assert!(close(table.at(-1.0), (0.0, 0.0)));
    assert!(close(table.at(0.245), (0.007, 0.0020)));
    let (t, d) = table.at(2.968);
    assert!((t - 0.064).abs() < 1e-12 && (d - 4.0 * 0.0382).abs() < 1e-12);
    // Monotone in speed.
    let mut last = (0.0, 0.0);
    for i in 0..400 {
        let now = table.at(i as f64 * 0.01);
        assert!(now.0 >= last.0 && now.1 >= last.1);
        last = now;
    }
    // With each joint's ramp bounded, a faster point stops no later than the longest
    // stop: at twice the fastest speed in the same 0.032 s (a bound under the measured
    // time is raised to it), twice as far; a looser bound is reached at 2.5 times.
    let bounded = table.clone().with_longest(0.02);
    let (t, d) = bounded.at(2.968);
    assert!(
        (t - 0.032).abs() < 1e-12 && (d - 2.0 * 0.0382).abs() < 1e-12,
        "{t} {d}"
    );
    let looser = table.clone().with_longest(0.08);
    assert!(close(looser.at(2.968), table.at(2.968)));
    let (t, d) = looser.at(4.0 * 1.484);
    assert!(
        (t - 0.08).abs() < 1e-12 && (d - 4.0 * 2.5 * 0.0382).abs() < 1e-12,
        "{t} {d}"
    );
    assert_eq!(StoppingTable::new(Vec::new()), None);
    assert_eq!(StoppingTable::new(vec![stop(1.0, f64::NAN, 0.1)]), None);
    assert_eq!(StoppingTable::new(vec![stop(1.0, 0.1, -0.1)]), None);
}

/// A supervisor with the standard's walking speed, T_r 0.1 s and the stop-test table of a
/// robot that stops in 0.02 s and 5 mm from 1 m/s.
fn supervisor() -> Supervisor {
    Supervisor::new(SupervisorSettings {
        parameters: SsmParameters {
            human_speed: standard_speed(),
            reaction_time: 0.1,
            ..nothing()
        },
        stopping: Stopping::Measured(
            StoppingTable::new(vec![MeasuredStop {
                speed: 1.0,
                time: 0.02,
                distance: 0.005,
            }])
            .unwrap(),
        ),
        slow_band: 0.2,
        rate_change: 5.0,
        hysteresis: 0.05,
        hold: 0.5,
    })
}

#[test]
fn the_supervisor_takes_t_s_and_s_s_from_the_stop_test_at_the_robot_speed() {
    let s = supervisor().settings;
    let moving = |towards: f64| Separation {
        distance: 1.0,
        robot_speed: 0.5,
        robot_speed_towards: towards,
        human_speed: None,
        brake: None,
    };
    // Straight at the person at 0.5 m/s: T_s 0.01 s, S_s 2.5 mm; S_h = 1.6 (0.1 + 0.01),
    // S_r = 0.5 · 0.1.
    let terms = s.terms(&moving(0.5));
    assert!((terms.robot_stopping - 0.0025).abs() < 1e-12, "{terms:?}");
    assert!((terms.human - 1.6 * 0.11).abs() < 1e-12, "{terms:?}");
    assert!((terms.robot_reaction - 0.05).abs() < 1e-12, "{terms:?}");
    // At 0.5 m/s with 0.3 m/s of it towards the person: the same T_s, three fifths of S_s.
    let oblique = s.terms(&moving(0.3));
    assert!((oblique.human - 1.6 * 0.11).abs() < 1e-12, "{oblique:?}");
    assert!(
        (oblique.robot_stopping - 0.0015).abs() < 1e-12,
        "{oblique:?}"
    );
    assert!((oblique.robot_reaction - 0.03).abs() < 1e-12, "{oblique:?}");
    // Moving away: no robot terms, but the person still comes on while the robot stops.
    let away = s.terms(&moving(-0.5));
    assert!((away.total - 1.6 * 0.11).abs() < 1e-12, "{away:?}");
    assert_eq!(s.stopping_time(0.5, None), 0.01);
    // Joints behind the point turning fast: the brake needs 0.03 s to react and 0.2 s to
    // ramp them down, longer than the table's stop at the point's speed; T_s is the brake's
    // 0.23 s and the point goes 0.5 (0.03 + 0.1) before it stands.
    let brake = BrakeEstimate {
        reaction_time: 0.03,
        ramp_time: 0.2,
    };
    let braked = s.terms(&Separation {
        brake: Some(brake),
        ..moving(0.5)
    });
    // In the 0.33 s a walk brings the person 1 m away within reach: the hand's 2 m/s.
    assert!((braked.human - 2.0 * 0.33).abs() < 1e-12, "{braked:?}");
    assert!(
        (braked.robot_stopping - 0.5 * 0.13).abs() < 1e-12,
        "{braked:?}"
    );
    assert!((s.stopping_time(0.5, Some(brake)) - 0.23).abs() < 1e-12);
    // A brake quicker than the table's stop leaves the table's figures.
    let quick = BrakeEstimate {
        reaction_time: 0.0,
        ramp_time: 0.001,
    };
    assert_eq!(s.stopping_at(0.5, Some(quick)), s.stopping_at(0.5, None));
    // Given figures: a linear deceleration when S_s is not given.
    let given = Stopping::Given {
        time: 0.3,
        distance: None,
    };
    assert_eq!(given.at(2.0), (0.3, None));
}

#[test]
fn the_supervisor_slows_stops_and_resumes_with_a_phase_that_never_runs_backwards() {
    let mut s = supervisor();
    let dt = 0.001;
    let still = |distance: f64| Separation {
        brake: None,
        distance,
        robot_speed: 0.0,
        robot_speed_towards: 0.0,
        human_speed: None,
    };
    // S_p for a robot standing: 1.6 m/s · 0.1 s, or 2.0 m/s · 0.1 s once a walk could bring
    // the person within reach (0.5 m) in the 0.1 s.
    let mut last_phase = 0.0;
    let mut stopped_at = None;
    let mut resumed_at = None;
    let mut slowest_running = 1.0_f64;
    for k in 0..4000 {
        let t = k as f64 * dt;
        // A person walks in from 1 m to 0.1 m in 1.8 s (0.5 m/s), stays 0.2 s, leaves.
        let distance = if t < 1.8 {
            1.0 - 0.5 * t
        } else if t < 2.0 {
            0.1
        } else {
            (0.1 + 0.5 * (t - 2.0)).min(1.0)
        };
        let verdict = s.update(t, &[still(distance)]);
        assert!(
            verdict.phase >= last_phase,
            "the phase ran backwards at {t}"
        );
        assert!((0.0..=1.0).contains(&verdict.rate));
        last_phase = verdict.phase;
        // The hand's speed from where a walk could reach 0.5 m within T_r (0.1 s).
        let margin = distance
            - if distance <= 0.5 + 1.6 * 0.1 {
                0.2
            } else {
                0.16
            };
        assert!((verdict.margin - margin).abs() < 1e-12, "at {t}");
        if k == 0 {
            assert_eq!(verdict.rate, 1.0);
        }
        if verdict.stopped {
            // The reference stands at once: its phase does not move while stopped.
            assert_eq!(verdict.rate, 0.0, "at {t}");
            stopped_at.get_or_insert(t);
        } else {
            slowest_running = slowest_running.min(verdict.rate);
            if stopped_at.is_some() {
                resumed_at.get_or_insert(t);
            }
        }
    }
    // The stop engages where the margin reaches 0 (0.2 m, at 1.6 s) and resumes once it has
    // stayed above the hysteresis (0.05 m, passed at 2.3 s) for the hold (0.5 s).
    let stopped_at = stopped_at.expect("stopped");
    assert!((stopped_at - 1.6).abs() < 2e-3, "stopped at {stopped_at}");
    let resumed_at = resumed_at.expect("resumed");
    assert!((resumed_at - 2.8).abs() < 3e-3, "resumed at {resumed_at}");
    assert_eq!(s.stops(), 1);
    // Before the stop the rate had come down smoothly, below a fifth of full speed.
    assert!(slowest_running < 0.2, "{slowest_running}");
    // After resuming the rate ramps up at 5 /s: full speed 0.2 s later.
    let verdict = s.update(4.0, &[still(1.0)]);
    assert_eq!(verdict.rate, 1.0);
}

#[test]
fn a_margin_that_is_not_a_number_or_a_blind_supervisor_stops_and_nothing_in_sight_runs_free() {
    let mut s = supervisor();
    let free = s.update(0.0, &[]);
    assert!(!free.stopped && free.rate == 1.0 && free.margin == f64::INFINITY);
    let nan = s.update(
        0.001,
        &[Separation {
            brake: None,
            distance: f64::NAN,
            robot_speed: 0.0,
            robot_speed_towards: 0.0,
            human_speed: None,
        }],
    );
    assert!(nan.stopped && nan.rate == 0.0);
    let mut s = supervisor();
    let blind = s.update(0.0, &[Separation::BLIND]);
    assert!(blind.stopped && blind.margin == f64::NEG_INFINITY);
}
