//! `[[person]]`: a capsule figure that stands, walks (`[person.walk]`) and reaches with its
//! right hand (`[[person.reach]]`).

use nalgebra::{UnitQuaternion, Vector3};
use toml::de::DeValue;

use super::motion::AFTER;
use crate::motion::{MotionScript, Walk, WalkError};
use crate::person::{HandGoal, Person, PersonBody, Reach, Reflex};
use crate::reader::{Table, raw_fixed};

pub(super) fn person(t: &Table<'_, '_>, name: &str) -> Option<Person> {
    let stature = t.in_range("stature", Some(Person::DEFAULT_STATURE), 1.0, 2.3);
    let colour = t.colour(Person::DEFAULT_COLOUR);
    let reflectivity = t.in_range("reflectivity", Some(Person::DEFAULT_REFLECTIVITY), 0.0, 1.0);
    let start = match t.opt_fixed("position", 2) {
        Some((p, _)) => Some(Vector3::new(p[0], p[1], 0.0)),
        None if t.contains("position") => None,
        None => {
            t.raw("position");
            t.error(
                &t.span(),
                "missing required key `position` ([x, y] of the spot under the pelvis)",
            );
            None
        }
    };
    let body = t.choice(
        "body",
        Some(PersonBody::Dynamic),
        &[
            ("kinematic", PersonBody::Kinematic),
            ("dynamic", PersonBody::Dynamic),
        ],
    );
    let reflex = t.sub_table("reflex", &format!("person \"{name}\" reflex"), |r| {
        let reaction_time = r.non_negative("reaction_time", Reflex::DEFAULT_REACTION_TIME);
        let withdraw_time = r.positive("withdraw_time", Some(Reflex::DEFAULT_WITHDRAW_TIME));
        Some(Reflex {
            reaction_time: reaction_time?,
            withdraw_time: withdraw_time?,
        })
    });
    let heading = t
        .f64_or("heading_deg", Person::DEFAULT_HEADING_DEG)
        .to_radians();
    let walk = match t.opt_table("walk", format!("person \"{name}\" walk")) {
        Some(w) => {
            let script = walk(&w, start);
            w.finish();
            script
        }
        None => start.map(|s| MotionScript::fixed(s, UnitQuaternion::identity())),
    };
    let mut reaches: Vec<Reach> = Vec::new();
    let mut complete = true;
    for r in t.tables("reach", &format!("person \"{name}\" reach")) {
        let arrive = r.positive("t", None);
        let duration = r.positive("duration", Some(Reach::DEFAULT_DURATION));
        let goal = match r.raw("point") {
            Some((DeValue::String(s), span)) => {
                if s.as_ref() == "rest" {
                    Some(HandGoal::Rest)
                } else {
                    r.error(
                        &span,
                        format!("`point` must be [x, y, z] or \"rest\" (got \"{s}\")"),
                    );
                    None
                }
            }
            Some((value, span)) => match raw_fixed(value, 3) {
                Some(p) => Some(HandGoal::Point(Vector3::new(p[0], p[1], p[2]))),
                None => {
                    r.error(&span, "`point` must be [x, y, z] or \"rest\"");
                    None
                }
            },
            None => {
                r.error(
                    &r.span(),
                    "missing required key `point` ([x, y, z] for the right palm, or \"rest\")",
                );
                None
            }
        };
        match (arrive, duration, goal) {
            (Some(arrive), Some(duration), Some(goal)) => {
                let previous = reaches.last().map_or(0.0, |p| p.arrive);
                if arrive <= previous {
                    let span = r.raw("t").map_or(r.span(), |v| v.1);
                    r.error(&span, format!("reach at t = {arrive} must come after the previous reach (t = {previous})"));
                    complete = false;
                }
                reaches.push(Reach {
                    start: (arrive - duration).max(previous),
                    arrive,
                    goal,
                });
            }
            _ => complete = false,
        }
        r.finish();
    }
    Some(Person {
        name: name.to_string(),
        stature: stature?,
        colour,
        reflectivity: reflectivity?,
        walk: walk?,
        heading,
        reaches: if complete { reaches } else { return None },
        body: body?,
        reflex: reflex?,
    })
}

/// A walk waypoint: `[x, y]`, or `{ point = [x, y], wait = s }` to stand there `s` seconds
/// before walking on.
fn walk_point(
    w: &Table<'_, '_>,
    item: &DeValue<'_>,
    span: &std::ops::Range<usize>,
    number: usize,
) -> Option<([f64; 2], Option<f64>)> {
    let point = |value: &DeValue<'_>| {
        let p = raw_fixed(value, 2);
        if p.is_none() {
            w.error(
                span,
                format!(
                    "walk waypoint {number} must be [x, y] or {{ point = [x, y], wait = s }}: \
                     two finite numbers of at most {} m",
                    crate::reader::MAX_MAGNITUDE
                ),
            );
        }
        p.map(|p| [p[0], p[1]])
    };
    let DeValue::Table(table) = item else {
        return point(item).map(|p| (p, None));
    };
    let mut ok = true;
    for (key, _) in table.iter() {
        if !matches!(key.get_ref().as_ref(), "point" | "wait") {
            w.error(
                span,
                format!(
                    "walk waypoint {number}: unknown key `{}` (expected point, wait)",
                    key.get_ref()
                ),
            );
            ok = false;
        }
    }
    let Some(p) = table.get("point") else {
        w.error(
            span,
            format!("walk waypoint {number}: missing `point` ([x, y])"),
        );
        return None;
    };
    let p = point(p.get_ref());
    let wait = match table
        .get("wait")
        .map(|v| crate::reader::raw_number(v.get_ref()))
    {
        None => None,
        Some(Some(s)) if s.is_finite() && s > 0.0 => Some(s),
        Some(_) => {
            w.error(
                span,
                format!("walk waypoint {number}: `wait` must be a number of seconds > 0"),
            );
            ok = false;
            None
        }
    };
    (ok && p.is_some()).then(|| (p.expect("checked"), wait))
}

/// `[person.walk]`: from `start` (the person's `position`, if valid) through `waypoints`
/// at `speed`, from the time `start` on.
fn walk(w: &Table<'_, '_>, start: Option<Vector3<f64>>) -> Option<MotionScript> {
    let speed = w.positive("speed", Some(Person::DEFAULT_WALK_SPEED));
    let begin = w.non_negative("start", Person::DEFAULT_WALK_START);
    let after = w.choice("after", Some(MotionScript::DEFAULT_AFTER), &AFTER);
    let points = w.opt_array("waypoints");
    let (start, speed, begin, after) = (start?, speed?, begin?, after?);
    let mut walk = Walk::new(start, begin, speed);
    let mut complete = true;
    match points {
        Some((items, _)) if !items.is_empty() => {
            for (i, (item, span)) in items.iter().enumerate() {
                let Some((p, wait)) = walk_point(w, item, span, i + 1) else {
                    complete = false;
                    continue;
                };
                let reached = walk.to(Vector3::new(p[0], p[1], 0.0));
                if let (Ok(()), Some(wait)) = (&reached, wait) {
                    walk.wait(wait);
                }
                match reached {
                    Ok(()) => {}
                    Err(WalkError::Repeats) => {
                        w.error(
                            span,
                            format!("walk waypoint {} repeats the previous point", i + 1),
                        );
                        complete = false;
                    }
                    Err(WalkError::NotLater { arrival, last }) => {
                        w.error(
                            span,
                            format!(
                                "walk waypoint {}: arrival time {arrival} s is not after {last} s \
                                 (check `start`, `speed` and the distances)",
                                i + 1
                            ),
                        );
                        complete = false;
                    }
                }
            }
        }
        Some((_, span)) => {
            w.error(&span, "`waypoints` needs at least one [x, y] point");
            complete = false;
        }
        None => {
            w.error(
                &w.span(),
                "missing required key `waypoints` ([[x, y], ..] to walk through)",
            );
            complete = false;
        }
    }
    complete.then(|| walk.into_script(after))
}
