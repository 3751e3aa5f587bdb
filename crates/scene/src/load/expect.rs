//! `[[expect]]`: outcome checks on the robot's parts and the scene's objects.

use std::collections::HashSet;

use workcell_model::Model;

use crate::person::Person;
use crate::reader::Table;
use crate::types::{Check, Expectation, ObjectRef, Obstacle, RobotPart, SAFE_STOP_REASONS};

/// Every `[[expect]]`, with unique names; `object` names an obstacle or a person.
/// `declared` holds the names of every obstacle and person table, also of those in error.
pub(super) fn section(
    root: &Table<'_, '_>,
    model: Option<&Model>,
    obstacles: &[Obstacle],
    people: &[Person],
    declared: &HashSet<String>,
) -> Vec<Expectation> {
    let objects = Objects {
        valid: obstacles
            .iter()
            .map(|o| o.name.clone())
            .chain(people.iter().map(|p| p.name.clone()))
            .collect(),
        declared,
    };
    let mut expectations = Vec::new();
    let mut names = HashSet::new();
    for mut t in root.tables("expect", "expect") {
        let name = t.str("name", "a name for the check");
        if let Some(n) = name {
            t.set_context(format!("expect \"{n}\""));
            if !names.insert(n.to_string()) {
                let span = t.raw("name").map_or(t.span(), |v| v.1);
                t.error(&span, format!("another check is already named \"{n}\""));
            }
        }
        let check = expectation(&t, model, &objects);
        t.finish();
        if let (Some(name), Some(check)) = (name, check) {
            expectations.push(Expectation {
                name: name.to_string(),
                check,
            });
        }
    }
    expectations
}

fn robot_part(t: &Table<'_, '_>, model: Option<&Model>) -> Option<RobotPart> {
    let Some((text, span)) = t.opt_str("part") else {
        return (!t.contains("part")).then_some(RobotPart::Robot);
    };
    match text {
        "robot" => Some(RobotPart::Robot),
        "ee" => Some(RobotPart::EndEffector),
        link => match model {
            Some(m) if m.frame_id(link).is_none() => {
                let links: Vec<&str> = m.frames().iter().map(|f| f.name.as_str()).collect();
                t.error(
                    &span,
                    format!(
                        "`part` = \"{link}\" is not \"robot\", \"ee\" or a link of {} ({})",
                        m.name,
                        links.join(", ")
                    ),
                );
                None
            }
            _ => Some(RobotPart::Link(link.to_string())),
        },
    }
}

/// The obstacles and people a check may name.
struct Objects<'a> {
    /// Those that loaded.
    valid: Vec<String>,
    /// Every name given, also to entries in error.
    declared: &'a HashSet<String>,
}

fn object_ref(t: &Table<'_, '_>, objects: &Objects<'_>) -> Option<ObjectRef> {
    let Some((text, span)) = t.opt_str("object") else {
        return (!t.contains("object")).then_some(ObjectRef::Any);
    };
    if text == "any" {
        return Some(ObjectRef::Any);
    }
    if objects.valid.iter().any(|o| o == text) {
        return Some(ObjectRef::Named(text.to_string()));
    }
    // An entry in error has its own message.
    if !objects.declared.contains(text) {
        let mut names: Vec<&str> = objects.declared.iter().map(String::as_str).collect();
        names.sort_unstable();
        t.error(
            &span,
            format!(
                "`object` = \"{text}\" is not \"any\" or an obstacle or person of this scene ({})",
                if names.is_empty() {
                    "it has none".to_string()
                } else {
                    names.join(", ")
                }
            ),
        );
    }
    None
}

fn expectation(t: &Table<'_, '_>, model: Option<&Model>, objects: &Objects<'_>) -> Option<Check> {
    #[derive(Clone, Copy)]
    enum Kind {
        MinDistance,
        NoContact,
        FinalEeError,
        MaxEeError,
        MaxTorqueRatio,
        MaxRepulsiveForce,
        SafeStopTime,
        PflOk,
        SsmOk,
        TaskCompleted,
    }
    let kind = t.kind_choice(
        "kind",
        None,
        &[
            ("min_distance", Kind::MinDistance),
            ("no_contact", Kind::NoContact),
            ("final_ee_error", Kind::FinalEeError),
            ("max_ee_error", Kind::MaxEeError),
            ("max_torque_ratio", Kind::MaxTorqueRatio),
            ("max_repulsive_force", Kind::MaxRepulsiveForce),
            ("safe_stop_time", Kind::SafeStopTime),
            ("pfl_ok", Kind::PflOk),
            ("ssm_ok", Kind::SsmOk),
            ("task_completed", Kind::TaskCompleted),
        ],
    )?;
    match kind {
        Kind::MinDistance => {
            let part = robot_part(t, model);
            let object = object_ref(t, objects);
            let (at_least, at_most) = bounds(t, "min_distance", "m")?;
            Some(Check::MinDistance {
                part: part?,
                object: object?,
                at_least,
                at_most,
            })
        }
        Kind::NoContact => Some(Check::NoContact {
            part: robot_part(t, model)?,
            object: object_ref(t, objects)?,
        }),
        Kind::FinalEeError => Some(Check::FinalEeError {
            at_most: t.positive("at_most", None)?,
        }),
        Kind::MaxEeError => Some(Check::MaxEeError {
            at_most: t.positive("at_most", None)?,
        }),
        Kind::MaxTorqueRatio => Some(Check::MaxTorqueRatio {
            at_most: t.positive("at_most", None)?,
        }),
        Kind::MaxRepulsiveForce => Some(Check::MaxRepulsiveForce {
            at_most: t.checked_f64("at_most", None, |v| v >= 0.0, "must be >= 0")?,
        }),
        Kind::PflOk => Some(Check::PflOk),
        Kind::TaskCompleted => {
            if !t.contains("at_most") {
                // Known to the table, for the list of unknown keys.
                t.raw("at_most");
                return Some(Check::TaskCompleted { at_most: None });
            }
            Some(Check::TaskCompleted {
                at_most: Some(t.positive("at_most", None)?),
            })
        }
        Kind::SsmOk => Some(Check::SsmOk {
            at_most: t.non_negative("at_most", 0.0)?,
        }),
        Kind::SafeStopTime => {
            let mut choices: Vec<(&str, Option<&str>)> = vec![("any", None)];
            choices.extend(SAFE_STOP_REASONS.iter().map(|r| (*r, Some(*r))));
            let reason = t.choice("reason", Some(None), &choices);
            let (at_least, at_most) = bounds(t, "safe_stop_time", "s")?;
            Some(Check::SafeStopTime {
                reason: reason?.map(str::to_string),
                at_least,
                at_most,
            })
        }
    }
}

/// The `at_least` and `at_most` of a `kind` check, at least one of them, in `unit`.
fn bounds(t: &Table<'_, '_>, kind: &str, unit: &str) -> Option<(Option<f64>, Option<f64>)> {
    let at_least = t.opt_f64("at_least").map(|v| v.0);
    let at_most = t.opt_f64("at_most").map(|v| v.0);
    if at_least.is_none() && at_most.is_none() {
        t.error(
            &t.span(),
            format!("a {kind} check needs `at_least` or `at_most` ({unit})"),
        );
        return None;
    }
    Some((at_least, at_most))
}
