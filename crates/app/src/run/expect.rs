//! The scene's `[[expect]]` checks, evaluated on what the run counted.

use std::collections::BTreeMap;

use workcell_model::BodyId;
use workcell_scene::{Check, ObjectRef, RobotPart, Scene};

use super::tally::Thing;
use crate::metrics::{EeError, ExpectationResult, PflEvent, SsmMetrics};

/// What the checks are judged on.
pub(crate) struct Outcome<'a> {
    /// The smallest distance per (robot body, thing) over the run.
    pub min_by_pair: &'a BTreeMap<(BodyId, Thing), f64>,
    /// (robot body, thing) of every contact episode.
    pub contacts: &'a [(BodyId, Thing)],
    pub ee_error: &'a EeError,
    pub max_torque_ratio: f64,
    pub max_repulsive_force: f64,
    /// The person contacts' PFL scores.
    pub pfl: &'a [PflEvent],
    /// Speed and separation monitoring, when measured.
    pub ssm: Option<&'a SsmMetrics>,
    /// When the reference trajectory reached its end (none without one, or not reached).
    pub task_completed: Option<f64>,
    /// Ticks in a safe stop per reason, and the step (s).
    pub safe_stop_ticks: &'a BTreeMap<&'static str, u64>,
    pub step: f64,
}

/// Every `[[expect]]` check of `scene` against `outcome`, in the scene's order.
pub(crate) fn evaluate(scene: &Scene, outcome: &Outcome<'_>) -> Vec<ExpectationResult> {
    let model = &scene.robot.model;
    let ee_body = model.frame(model.ee_frame()).body;
    let part_matches = |part: &RobotPart, body: BodyId| match part {
        RobotPart::Robot => true,
        RobotPart::EndEffector => body == ee_body,
        RobotPart::Link(link) => model.body_of_link(link) == Some(body),
    };
    // `any` means any obstacle or person for distances, and anything at all for contacts.
    let object_matches = |object: &ObjectRef, thing: Thing| match object {
        ObjectRef::Any => true,
        ObjectRef::Named(name) => Thing::named(scene, name) == Some(thing),
    };
    scene
        .expectations
        .iter()
        .map(|e| {
            let (passed, value, bound) = match &e.check {
                Check::MinDistance {
                    part,
                    object,
                    at_least,
                    at_most,
                } => {
                    let value = outcome
                        .min_by_pair
                        .iter()
                        .filter(|((b, t), _)| part_matches(part, *b) && object_matches(object, *t))
                        .map(|(_, d)| *d)
                        .fold(f64::INFINITY, f64::min);
                    // A distance never measured (or not finite) passes no bound.
                    let ok = value.is_finite()
                        && at_least.is_none_or(|l| value >= l)
                        && at_most.is_none_or(|m| value <= m);
                    (ok, value, at_least.or(*at_most).unwrap_or(f64::NAN))
                }
                Check::NoContact { part, object } => {
                    let count = outcome
                        .contacts
                        .iter()
                        .filter(|(b, t)| part_matches(part, *b) && object_matches(object, *t))
                        .count();
                    (count == 0, count as f64, 0.0)
                }
                // `<=` is false for NaN: a value that is not a number passes nothing.
                Check::FinalEeError { at_most } => {
                    let last = outcome.ee_error.last;
                    (last <= *at_most, last, *at_most)
                }
                Check::MaxEeError { at_most } => {
                    let max = outcome.ee_error.max;
                    (max <= *at_most, max, *at_most)
                }
                Check::MaxTorqueRatio { at_most } => {
                    let ratio = outcome.max_torque_ratio;
                    (ratio <= *at_most, ratio, *at_most)
                }
                // The value is the largest force as a fraction of its limit, transient (of
                // the contacts the robot moved into) or sustained (0 without contact;
                // infinite for a contact where none is acceptable).
                Check::PflOk => {
                    let ratio = |force: f64, limit: f64, passed: bool| {
                        if limit > 0.0 {
                            force / limit
                        } else if passed {
                            0.0
                        } else {
                            f64::INFINITY
                        }
                    };
                    let worst = outcome
                        .pfl
                        .iter()
                        .map(|e| {
                            let sustained = e.sustained_force_n.map_or(0.0, |f| {
                                ratio(f, e.quasi_static_limit_n, f <= e.quasi_static_limit_n)
                            });
                            let transient = if e.person_initiated {
                                0.0
                            } else {
                                ratio(e.force_n, e.limit_n, e.transient_passed)
                            };
                            transient.max(sustained)
                        })
                        .fold(0.0, f64::max);
                    (outcome.pfl.iter().all(|e| e.passed), worst, 1.0)
                }
                // The value is the time the task was done (infinite when it was not).
                Check::TaskCompleted { at_most } => {
                    let done = outcome.task_completed.unwrap_or(f64::INFINITY);
                    let ok = done.is_finite() && at_most.is_none_or(|m| done <= m);
                    (ok, done, at_most.unwrap_or(scene.duration()))
                }
                // Without a person there is nothing to violate; with people but nothing
                // measured (a robot the stop test cannot brake), nothing passes.
                Check::SsmOk { at_most } => {
                    let violation = match outcome.ssm {
                        Some(s) => s.violation_s,
                        None if scene.people.is_empty() => 0.0,
                        None => f64::NAN,
                    };
                    (violation <= *at_most, violation, *at_most)
                }
                Check::MaxRepulsiveForce { at_most } => {
                    let force = outcome.max_repulsive_force;
                    (force <= *at_most, force, *at_most)
                }
                Check::SafeStopTime {
                    reason,
                    at_least,
                    at_most,
                } => {
                    let ticks: u64 = outcome
                        .safe_stop_ticks
                        .iter()
                        .filter(|(r, _)| reason.as_deref().is_none_or(|want| want == **r))
                        .map(|(_, t)| t)
                        .sum();
                    let value = ticks as f64 * outcome.step;
                    let ok =
                        at_least.is_none_or(|l| value >= l) && at_most.is_none_or(|m| value <= m);
                    (ok, value, at_least.or(*at_most).unwrap_or(f64::NAN))
                }
            };
            ExpectationResult {
                name: e.name.clone(),
                passed,
                value,
                bound,
            }
        })
        .collect()
}
