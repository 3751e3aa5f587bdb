//! Scenario families: deterministic draws, scenes that carry them, and errors at their place.

use std::path::{Path, PathBuf};

use workcell_study::{ApproachDraw, Distribution, Family, Value, load_family, parse_family};

fn benchmarks() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../benchmarks")
}

fn walk_past_text() -> String {
    std::fs::read_to_string(benchmarks().join("walk_past.toml")).expect("the family file reads")
}

/// The walk-past family's text with `change` applied, parsed as if it were in benchmarks/.
fn walk_past_with(change: impl Fn(String) -> String) -> Result<Family, String> {
    parse_family(
        &change(walk_past_text()),
        &benchmarks().join("changed.toml"),
    )
    .map_err(|e| e.to_string())
}

fn number(value: &Value) -> f64 {
    match value {
        Value::Number(x) => *x,
        other => panic!("not a number: {other:?}"),
    }
}

#[test]
fn the_same_seed_and_run_give_the_same_draw_and_another_seed_another() {
    let family = load_family(benchmarks().join("walk_past.toml")).expect("the family loads");
    let again = load_family(benchmarks().join("walk_past.toml")).expect("the family loads");
    for run in 0..50 {
        assert_eq!(family.draw(run), again.draw(run), "run {run}");
    }
    let draws: Vec<_> = (0..50).map(|run| family.draw(run)).collect();
    assert!(draws.windows(2).all(|w| w[0].values != w[1].values));
    let reseeded = walk_past_with(|t| t.replace("seed = 1", "seed = 2")).expect("it loads");
    for run in 0..50 {
        let (a, b) = (family.draw(run), reseeded.draw(run));
        assert_ne!(a.seed, b.seed, "run {run}");
        assert_ne!(a.values, b.values, "run {run}");
    }
}

#[test]
fn draws_fall_in_their_ranges_and_spread_over_them() {
    let family = load_family(benchmarks().join("walk_past.toml")).expect("the family loads");
    let speeds: Vec<f64> = (0..400)
        .map(|run| number(&family.draw(run).values[0].value))
        .collect();
    assert!(speeds.iter().all(|s| (0.8..=2.0).contains(s)));
    let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    // Uniform on [0.8, 2.0]: mean 1.4, standard error 0.35 / √400.
    assert!((mean - 1.4).abs() < 0.06, "mean speed {mean}");
    let Distribution::Choice(items) = &family.quantities[2].distribution else {
        panic!("the third quantity is a choice");
    };
    let mut counts = vec![0; items.len()];
    for run in 0..300 {
        let Value::Toml(text) = &family.draw(run).values[2].value else {
            panic!("a choice draws TOML text");
        };
        counts[items
            .iter()
            .position(|i| i == text)
            .expect("one of the items")] += 1;
    }
    assert!(counts.iter().all(|&c| c > 60), "choice counts {counts:?}");
}

#[test]
fn a_new_quantity_leaves_the_others_draws_as_they_were() {
    let family = load_family(benchmarks().join("walk_past.toml")).expect("the family loads");
    let more = walk_past_with(|t| {
        t.replace(
            "[[method]]\nname = \"supervised\"",
            "[[vary]]\nkey = \"ssm.stopping_time\"\nlog_uniform = [0.2, 0.8]\n\n\
             [[method]]\nname = \"supervised\"",
        )
    })
    .expect("it loads");
    for run in 0..20 {
        let (a, b) = (family.draw(run), more.draw(run));
        assert_eq!(a.seed, b.seed);
        assert_eq!(a.values[..], b.values[..3]);
        let stopping = number(&b.values[3].value);
        assert!((0.2..=0.8).contains(&stopping), "{stopping}");
    }
}

#[test]
fn a_draws_scene_carries_its_values_under_each_method() {
    let family = load_family(benchmarks().join("walk_past.toml")).expect("the family loads");
    assert_eq!(family.runs, 100);
    let names: Vec<&str> = family.methods.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["supervised", "unsupervised"]);
    for run in [0, 7, 31] {
        let draw = family.draw(run);
        let (speed, start) = (number(&draw.values[0].value), number(&draw.values[1].value));
        for method in &family.methods {
            let scene = family.scene(run, method).expect("the draw's scene loads");
            assert_eq!(scene.seed, draw.seed);
            assert_eq!(scene.ssm.enabled, method.name == "supervised");
            // The walk sets off at `start` and walks every leg at `speed`.
            let waypoints = scene.people[0].walk.waypoints();
            let first_move = waypoints
                .windows(2)
                .find(|w| w[0].position != w[1].position)
                .expect("the worker walks");
            assert!((first_move[0].time - start).abs() < 1e-12, "run {run}");
            for leg in waypoints
                .windows(2)
                .filter(|w| w[0].position != w[1].position)
            {
                let leg_speed =
                    (leg[1].position - leg[0].position).norm() / (leg[1].time - leg[0].time);
                assert!(
                    (leg_speed - speed).abs() < 1e-9,
                    "run {run}: {leg_speed} vs {speed}"
                );
            }
        }
    }
}

#[test]
fn bad_families_are_refused_at_the_line_that_is_wrong() {
    let cases: [(&str, &str, &str, &str); 8] = [
        (
            "uniform = [0.8, 2.0]",
            "uniform = [nan, 2.0]",
            ":15:",
            "finite",
        ),
        (
            "uniform = [0.0, 2.0]",
            "normal = { mean = 1.0, std = 0.0 }",
            ":19:",
            "std",
        ),
        // A key the base scene does not have: at the quantity's key.
        (
            "key = \"person.worker.walk.speed\"",
            "key = \"person.worker.walk.sped\"",
            ":14:7",
            "unknown key `sped`",
        ),
        (
            "uniform = [0.8, 2.0]",
            "uniform = [2.0, 0.8]",
            ":15:11",
            "low < high",
        ),
        // A speed of zero or less is refused by the scene: found at the range's end.
        (
            "uniform = [0.8, 2.0]",
            "uniform = [-0.5, 2.0]",
            ":14:7",
            "person.worker.walk.speed=-0.5",
        ),
        (
            "set = [\"ssm.enabled=false\"]",
            "set = [\"ssm.enabled=maybe\"]",
            ":35:8",
            "ssm.enabled=maybe",
        ),
        (
            "uniform = [0.0, 2.0]",
            "uniform = [0.0, 2.0]\nchoice = [1.0]",
            ":17:1",
            "not uniform and choice",
        ),
        (
            "base = \"../scenes/s018_walk_in.toml\"",
            "base = \"nowhere.toml\"",
            ":9:8",
            "cannot read the base scene",
        ),
    ];
    for (old, new, place, words) in cases {
        let text = walk_past_text();
        assert!(text.contains(old), "the family has {old}");
        let changed = text.replacen(old, new, 1);
        let message = parse_family(&changed, &benchmarks().join("changed.toml"))
            .expect_err(&format!("{new} is refused"))
            .to_string();
        assert!(
            message.contains(&format!("changed.toml{place}")),
            "{new}: not at {place}:\n{message}"
        );
        assert!(
            message.contains(words),
            "{new}: no `{words}` in:\n{message}"
        );
    }
    let missing = parse_family(
        "[[vary]]\nkey = \"a\"\nuniform = [0, 1]\n",
        Path::new("f.toml"),
    )
    .expect_err("no [family]")
    .to_string();
    assert!(missing.contains("[family]"), "{missing}");
    let unreadable = load_family(benchmarks().join("no_such_family.toml"))
        .expect_err("no file")
        .to_string();
    assert!(
        unreadable.contains("no_such_family.toml:1:1"),
        "{unreadable}"
    );
}

#[test]
fn a_walk_in_comes_from_its_drawn_direction_turns_at_its_distance_and_walks_at_its_speed() {
    let family = load_family(benchmarks().join("walk_in.toml")).expect("the family loads");
    assert_eq!(family.approaches[0].name(), "worker");
    let mut angles = Vec::new();
    for run in 0..40 {
        let draw = family.draw(run);
        let ApproachDraw::WalkIn(walk) = &draw.approaches[0] else {
            panic!("a walk-in");
        };
        angles.push(walk.angle_deg);
        assert!((0.0..=360.0).contains(&walk.angle_deg));
        assert!((2.5..=3.5).contains(&walk.start_distance));
        assert!((0.6..=1.2).contains(&walk.closest));
        let scene = family
            .scene(run, &family.methods[0])
            .expect("the draw's scene loads");
        let waypoints = scene.people[0].walk.waypoints();
        let (from, turn) = (waypoints[0].position, waypoints[1].position);
        let direction = walk.angle_deg.to_radians();
        let along = |p: nalgebra::Vector3<f64>| p.x * direction.cos() + p.y * direction.sin();
        let across = |p: nalgebra::Vector3<f64>| p.y * direction.cos() - p.x * direction.sin();
        assert!(
            (along(from) - walk.start_distance).abs() < 1e-9,
            "run {run}"
        );
        assert!((along(turn) - walk.closest).abs() < 1e-9, "run {run}");
        assert!(
            across(from).abs() < 1e-9 && across(turn).abs() < 1e-9,
            "run {run}"
        );
        assert!((waypoints[0].time - walk.start).abs() < 1e-12);
        let leg = (turn - from).norm() / (waypoints[1].time - waypoints[0].time);
        assert!((leg - walk.speed).abs() < 1e-9, "run {run}");
        // And back to where it started.
        assert!((waypoints.last().expect("a walk").position - from).norm() < 1e-9);
    }
    // Draws come from all around the robot.
    angles.sort_by(f64::total_cmp);
    let widest_gap = angles
        .windows(2)
        .map(|w| w[1] - w[0])
        .chain([360.0 - angles[angles.len() - 1] + angles[0]])
        .fold(0.0, f64::max);
    assert!(widest_gap < 60.0, "no draw within {widest_gap}°");
}

#[test]
fn a_walk_in_of_someone_the_scene_lacks_is_refused_at_its_table() {
    let text = std::fs::read_to_string(benchmarks().join("walk_in.toml")).expect("it reads");
    let message = parse_family(
        &text.replace("person = \"worker\"", "person = \"visitor\""),
        &benchmarks().join("changed.toml"),
    )
    .expect_err("no visitor in the base scene")
    .to_string();
    assert!(message.contains("changed.toml:16:10"), "{message}");
    assert!(
        message.contains("no [[person]] \"visitor\" (it has: worker)"),
        "{message}"
    );
    let message = parse_family(
        &text.replace("closest = [0.6, 1.2]", "closest = [0.6, 3.0]"),
        &benchmarks().join("changed.toml"),
    )
    .expect_err("turning beyond the start")
    .to_string();
    assert!(
        message.contains("nearer the base than it starts"),
        "{message}"
    );
}

#[test]
fn every_shipped_family_loads_and_its_first_draws_build_under_every_method() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(benchmarks())
        .expect("benchmarks/ lists")
        .map(|entry| entry.expect("an entry").path())
        .filter(|path| path.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 3, "{files:?}");
    for path in files {
        let family = load_family(&path).unwrap_or_else(|e| panic!("{}:\n{e}", path.display()));
        assert!(family.runs >= 1 && !family.methods.is_empty());
        for run in 0..3 {
            for method in &family.methods {
                family.scene(run, method).unwrap_or_else(|e| {
                    panic!("{} run {run} {}:\n{e}", path.display(), method.name)
                });
            }
        }
    }
}

#[test]
fn a_hand_reach_stands_where_drawn_and_reaches_for_a_point_of_the_robot() {
    let family = load_family(benchmarks().join("hand_reach.toml")).expect("the family loads");
    let model = workcell_model::Model::from_robot_name("iiwa14").expect("the robot loads");
    let mut targets = std::collections::BTreeSet::new();
    for run in 0..40 {
        let draw = family.draw(run);
        let ApproachDraw::Reach(reach) = &draw.approaches[0] else {
            panic!("a reach");
        };
        assert!((0.7..=1.1).contains(&reach.distance) && (1.0..=2.0).contains(&reach.arrival));
        targets.insert(reach.target.clone());
        let scene = family
            .scene(run, &family.methods[0])
            .expect("the draw's scene loads");
        let person = &scene.people[0];
        let stand = person.walk.waypoints()[0].position;
        let angle = reach.angle_deg.to_radians();
        assert!(
            (stand.x - reach.distance * angle.cos()).abs() < 1e-9,
            "run {run}"
        );
        assert!(
            (stand.y - reach.distance * angle.sin()).abs() < 1e-9,
            "run {run}"
        );
        let first = &person.reaches[0];
        assert!((first.arrive - reach.arrival).abs() < 1e-12);
        assert!((first.start - (reach.arrival - reach.duration)).abs() < 1e-9);
        // The point lies on the drawn target at the robot's starting posture: the EE, or
        // the axis of one of the robot's link capsules.
        let mut data = workcell_model::Data::new(&model);
        model.forward_kinematics(&mut data, &scene.robot.initial_q);
        let p = nalgebra::Point3::from(reach.point);
        let on_target = if reach.target == "ee" {
            (model.ee_pose(&data).translation.vector - p.coords).norm() < 1e-9
        } else {
            let mut capsules = Vec::new();
            model.posed_capsules(&data, &mut capsules);
            capsules.iter().any(|c| {
                model.bodies()[c.body.0].name == reach.target
                    && (workcell_model::closest_on_segment(&p, &c.a, &c.b) - p).norm() < 1e-9
            })
        };
        assert!(
            on_target,
            "run {run}: {:?} is not on {}",
            reach.point, reach.target
        );
    }
    assert!(targets.len() >= 4, "the draws reached for {targets:?}");
}

/// The smallest gap between the figure of `person` at `t` and the robot's capsules at `q`.
fn gap_to_robot(
    person: &workcell_scene::Person,
    t: f64,
    model: &workcell_model::Model,
    q: &nalgebra::DVector<f64>,
) -> f64 {
    let mut data = workcell_model::Data::new(model);
    model.forward_kinematics(&mut data, q);
    let mut capsules = Vec::new();
    model.posed_capsules(&data, &mut capsules);
    let mut gap = f64::INFINITY;
    for part in person.parts_at(t) {
        for c in &capsules {
            let (p, r) = workcell_model::closest_between_segments(&part.a, &part.b, &c.a, &c.b);
            gap = gap.min((p - r).norm() - part.radius - c.radius);
        }
    }
    gap
}

#[test]
fn a_hand_reach_never_starts_with_the_person_against_the_robot() {
    let family = load_family(benchmarks().join("hand_reach.toml")).expect("the family loads");
    let mut closest = f64::INFINITY;
    for run in 0..120 {
        let scene = family
            .scene(run, &family.methods[0])
            .expect("the draw's scene loads");
        let gap = gap_to_robot(
            &scene.people[0],
            0.0,
            &scene.robot.model,
            &scene.robot.initial_q,
        );
        assert!(gap >= 0.05 - 1e-9, "run {run}: {gap} m from the robot");
        // Nor straddling the base: the body's column (the torso's radius, 0.16 m) is clear
        // of the base link (0.08 m) too.
        let ground = scene.people[0].walk.waypoints()[0].position;
        assert!(
            ground.x.hypot(ground.y) >= 0.16 + 0.08 + 0.05 - 1e-9,
            "run {run}"
        );
        closest = closest.min(gap);
    }
    // The rule bites: stances as near as the clearance are drawn.
    assert!(closest < 0.15, "closest stance {closest} m");
    // Ranges with no stance clear of the robot are refused at the approach.
    let text = std::fs::read_to_string(benchmarks().join("hand_reach.toml")).expect("it reads");
    let message = parse_family(
        &text.replace("distance = [0.7, 1.1]", "distance = [0.05, 0.1]"),
        &benchmarks().join("changed.toml"),
    )
    .expect_err("inside the robot")
    .to_string();
    assert!(
        message.contains("changed.toml:14:1") && message.contains("stand further out"),
        "{message}"
    );
}

#[test]
fn a_walk_in_with_a_reach_stands_at_the_turn_while_the_hand_goes_out_and_back() {
    let family = load_family(benchmarks().join("walk_in_reach.toml")).expect("the family loads");
    let mut targets = std::collections::BTreeSet::new();
    for run in 0..30 {
        let draw = family.draw(run);
        let ApproachDraw::WalkIn(walk) = &draw.approaches[0] else {
            panic!("a walk-in");
        };
        let reach = walk.reach.as_ref().expect("the family reaches");
        assert!((1.0..=2.0).contains(&reach.speed) && reach.hold == 0.5);
        targets.insert(reach.target.clone());
        let scene = family
            .scene(run, &family.methods[0])
            .expect("the draw's scene loads");
        let person = &scene.people[0];
        let w = person.walk.waypoints();
        assert_eq!(w.len(), 4, "in, standing, out: {w:?}");
        let direction = walk.angle_deg.to_radians();
        let turn = nalgebra::Vector3::new(
            walk.closest * direction.cos(),
            walk.closest * direction.sin(),
            0.0,
        );
        assert!((w[1].position - turn).norm() < 1e-9 && w[2].position == w[1].position);
        assert!((w[3].position - w[0].position).norm() < 1e-9);
        // The hand sets off when the walk arrives, reaches the drawn point at the drawn mean
        // speed, holds it, and is back at rest when the walk goes on.
        let (out, back) = (&person.reaches[0], &person.reaches[1]);
        assert!((out.start - w[1].time).abs() < 1e-9, "run {run}");
        let workcell_scene::HandGoal::Point(point) = out.goal else {
            panic!("the first reach goes for a point");
        };
        assert!((point - nalgebra::Vector3::from(reach.point)).norm() < 1e-12);
        let rest = person.right_palm_at(out.start);
        let mean_speed = (point - rest.coords).norm() / (out.arrive - out.start);
        assert!(
            (mean_speed - reach.speed).abs() < 1e-6,
            "run {run}: {mean_speed}"
        );
        assert_eq!(back.goal, workcell_scene::HandGoal::Rest);
        assert!((back.start - (out.arrive + reach.hold)).abs() < 1e-9);
        assert!((back.arrive - w[2].time).abs() < 1e-9, "run {run}");
        let standing = person.walk.pose_at(0.5 * (out.arrive + back.start));
        assert!((standing.translation.vector - turn).norm() < 1e-9);
    }
    assert!(targets.len() >= 4, "the reaches went for {targets:?}");
}

#[test]
fn an_object_approach_comes_from_its_direction_at_its_speed_to_short_of_its_target_and_back() {
    let family = load_family(benchmarks().join("box_approach.toml")).expect("the family loads");
    let base = workcell_scene::load_scene(&family.base).expect("the base scene loads");
    let base_orientation = base.obstacles[0].motion.waypoints()[0].orientation;
    let mut bowed = 0;
    for run in 0..30 {
        let draw = family.draw(run);
        let ApproachDraw::Object(approach) = &draw.approaches[0] else {
            panic!("an object approach");
        };
        let scene = family
            .scene(run, &family.methods[0])
            .expect("the draw's scene loads");
        let motion = &scene.obstacles[0].motion;
        let w = motion.waypoints();
        let target = nalgebra::Vector3::from(approach.point);
        let (az, el) = (
            approach.azimuth_deg.to_radians(),
            approach.elevation_deg.to_radians(),
        );
        let out = nalgebra::Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let start = w[0].position;
        assert!((start - (target + out * approach.start_distance)).norm() < 1e-9);
        assert!((w[0].time - approach.start).abs() < 1e-12);
        // It arrives `closest` short of the target, along the drawn direction, having kept
        // the drawn speed on every segment of the way.
        let arrival = w.len() / 2 - 1;
        assert!((w[arrival].position - (target + out * approach.closest)).norm() < 1e-9);
        let mut length = 0.0;
        for pair in w[..=arrival].windows(2) {
            let leg = (pair[1].position - pair[0].position).norm();
            assert!((leg / (pair[1].time - pair[0].time) - approach.speed).abs() < 1e-9);
            length += leg;
        }
        let straight = approach.start_distance - approach.closest;
        bowed += usize::from(length > straight * 1.01);
        assert!(length >= straight - 1e-9);
        // It waits, then goes back to where it came from, keeping the base's orientation.
        assert!((w[arrival + 1].time - w[arrival].time - approach.dwell).abs() < 1e-9);
        assert!((w[w.len() - 1].position - start).norm() < 1e-9);
        let at_target = motion.pose_at(w[arrival].time);
        assert!(
            at_target
                .rotation
                .angle_to(&base_orientation.to_rotation_matrix())
                < 1e-9
        );
    }
    assert!(bowed > 20, "{bowed} of 30 paths bowed");
}

#[test]
fn approaches_that_name_what_the_base_scene_lacks_are_refused_at_the_key() {
    let text = std::fs::read_to_string(benchmarks().join("box_approach.toml")).expect("it reads");
    for (from, to, place, words) in [
        (
            "obstacle = \"box\"",
            "obstacle = \"crate\"",
            "changed.toml:16:12",
            "no [[obstacle]] \"crate\" (it has: box)",
        ),
        (
            "\"iiwa_link_4\"",
            "\"iiwa_link_9\"",
            "changed.toml:17:10",
            "\"iiwa_link_9\" is not one of: any, ee, iiwa_link_0",
        ),
        (
            "bend = [0.0, 0.3]",
            "bend = [0.0, 3.0]",
            "changed.toml:24:8",
            "`bend` is a number or [low, high] with low <= high, in 0..1",
        ),
    ] {
        let message = parse_family(&text.replace(from, to), &benchmarks().join("changed.toml"))
            .expect_err("refused")
            .to_string();
        assert!(
            message.contains(place) && message.contains(words),
            "{to}: {message}"
        );
    }
    let text = std::fs::read_to_string(benchmarks().join("walk_in.toml")).expect("it reads");
    let message = parse_family(
        &text.replace(
            "start = [0.0, 1.0]",
            "start = [0.0, 1.0]\nreach_speed = 1.5",
        ),
        &benchmarks().join("changed.toml"),
    )
    .expect_err("a reach speed without a reach")
    .to_string();
    assert!(
        message.contains("`reach_speed` needs `reach_target`"),
        "{message}"
    );
}

#[test]
fn approach_quantities_are_bounded_so_that_no_draw_makes_an_absurd_time() {
    // A speed of 1e-300 m/s is positive, but the approach it makes would arrive after
    // 1e299 s: refused at the key, with its bounds.
    for (file, from, to, words) in [
        (
            "box_approach.toml",
            "speed = [0.3, 0.8]",
            "speed = [1e-300, 0.8]",
            "`speed` is a number or [low, high] with low <= high, in [0.01, 100] (m/s)",
        ),
        (
            "box_approach.toml",
            "start_distance = [0.6, 1.0]",
            "start_distance = [0.6, 1e300]",
            "in (0, 100] (m)",
        ),
        (
            "walk_in.toml",
            "start = [0.0, 1.0]",
            "start = [0.0, 1e200]",
            "in [0, 1e5] (s)",
        ),
        (
            "walk_in.toml",
            "speed = [0.8, 2.0]",
            "speed = [0.8, 1e9]",
            "in [0.01, 100] (m/s)",
        ),
    ] {
        let text = std::fs::read_to_string(benchmarks().join(file)).expect("it reads");
        assert!(text.contains(from), "{file} has {from}");
        let message = parse_family(&text.replace(from, to), &benchmarks().join("changed.toml"))
            .expect_err("refused")
            .to_string();
        let line = text.lines().position(|l| l.starts_with(from)).unwrap() + 1;
        assert!(
            message.contains(&format!("changed.toml:{line}:")) && message.contains(words),
            "{to}: {message}"
        );
    }
}

#[test]
fn the_two_camera_family_searches_the_distance_to_people() {
    let family =
        load_family(benchmarks().join("walk_in_two_cameras.toml")).expect("the family loads");
    assert_eq!(
        family.robustness,
        workcell_study::Robustness::PersonDistance
    );
    assert_eq!(family.robustness.as_str(), "person_distance");
    let methods: Vec<&str> = family.methods.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(methods, ["front_camera", "two_cameras"]);
}

#[test]
fn a_quantity_that_makes_a_table_a_value_is_blamed_for_the_methods_setting_it_breaks() {
    // The method's `ssm.enabled=true` was blamed, though the [[vary]] made `ssm` a value.
    let message = walk_past_with(|text| {
        text.replace(
            "[[vary]]\nkey = \"person.worker.walk.speed\"\nuniform = [0.8, 2.0]",
            "[[vary]]\nkey = \"ssm\"\nchoice = [1.0]",
        )
    })
    .expect_err("the vary breaks the method");
    assert!(
        message.contains("changed.toml:14:7: [[vary]] #1: `ssm` makes a value")
            && message.contains("has no table to go into"),
        "{message}"
    );
    assert!(!message.contains("method \"supervised\": ssm"), "{message}");
}

#[test]
fn family_and_method_names_are_refused_where_they_cannot_name_files() {
    for (from, to, place) in [
        ("name = \"walk_past\"", "name = \"../../x\"", ":7:8"),
        ("name = \"supervised\"", "name = \"on/off\"", ":"),
    ] {
        let message = walk_past_with(|text| text.replacen(from, to, 1)).expect_err(to);
        assert!(
            message.contains(place) && message.contains("holds a path separator"),
            "{to}: {message}"
        );
    }
    let message = walk_past_with(|text| text.replace("runs = 100", "runs = 2000000000"))
        .expect_err("too many runs");
    assert!(message.contains("at most 1000000000 runs"), "{message}");
}
