//! The scene's `[[expect]]` checks, evaluated on what the run counted.

use std::collections::BTreeMap;

use workcell_model::BodyId;
use workcell_scene::{Check, ObjectRef, RobotPart, Scene};

use crate::metrics::{EeError, ExpectationResult, PflEvent, SsmMetrics};
use crate::tally::{BodyPair, Counterpart};

/// What the checks are judged on.
pub(crate) struct Counted<'a> {
    /// The smallest distance per pair over the run.
    pub min_by_pair: &'a BTreeMap<BodyPair, f64>,
    /// The pair of every contact episode.
    pub contacts: &'a [BodyPair],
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

/// Every `[[expect]]` check of `scene` against what the run counted, in the scene's order.
pub(crate) fn evaluate(scene: &Scene, counted: &Counted<'_>) -> Vec<ExpectationResult> {
    scene
        .expectations
        .iter()
        .map(|e| {
            let (passed, value, bound) = judge(scene, &e.check, counted);
            ExpectationResult {
                name: e.name.clone(),
                passed,
                value,
                bound,
            }
        })
        .collect()
}

/// Whether the robot body `body` is `part`.
fn part_matches(scene: &Scene, part: &RobotPart, body: BodyId) -> bool {
    let model = &scene.robot.model;
    match part {
        RobotPart::Robot => true,
        RobotPart::EndEffector => body == model.frame(model.ee_frame()).body,
        RobotPart::Link(link) => model.body_of_link(link) == Some(body),
    }
}

/// Whether `counterpart` is `object`: `any` means any obstacle or person for distances, and
/// anything at all for contacts.
fn object_matches(scene: &Scene, object: &ObjectRef, counterpart: Counterpart) -> bool {
    match object {
        ObjectRef::Any => true,
        ObjectRef::Named(name) => Counterpart::named(scene, name) == Some(counterpart),
    }
}

/// One check: whether it passed, the measured value and the bound it was held to.
fn judge(scene: &Scene, check: &Check, counted: &Counted<'_>) -> (bool, f64, f64) {
    let pair_matches = |part: &RobotPart, object: &ObjectRef, (body, counterpart): BodyPair| {
        part_matches(scene, part, body) && object_matches(scene, object, counterpart)
    };
    match check {
        Check::MinDistance {
            part,
            object,
            at_least,
            at_most,
        } => {
            let value = counted
                .min_by_pair
                .iter()
                .filter(|(pair, _)| pair_matches(part, object, **pair))
                .map(|(_, d)| *d)
                .fold(f64::INFINITY, f64::min);
            // A distance never measured (or not finite) passes no bound.
            let ok = value.is_finite()
                && at_least.is_none_or(|l| value >= l)
                && at_most.is_none_or(|m| value <= m);
            (ok, value, at_least.or(*at_most).unwrap_or(f64::NAN))
        }
        Check::NoContact { part, object } => {
            let count = counted
                .contacts
                .iter()
                .filter(|pair| pair_matches(part, object, **pair))
                .count();
            (count == 0, count as f64, 0.0)
        }
        // `<=` is false for NaN: a value that is not a number passes nothing.
        Check::FinalEeError { at_most } => at_most_check(counted.ee_error.last, *at_most),
        Check::MaxEeError { at_most } => at_most_check(counted.ee_error.max, *at_most),
        Check::MaxTorqueRatio { at_most } => at_most_check(counted.max_torque_ratio, *at_most),
        Check::MaxRepulsiveForce { at_most } => {
            at_most_check(counted.max_repulsive_force, *at_most)
        }
        // The value is the largest force as a fraction of its limit (0 without contact).
        Check::PflOk => {
            let worst = counted
                .pfl
                .iter()
                .map(PflEvent::force_ratio)
                .fold(0.0, f64::max);
            (counted.pfl.iter().all(|e| e.passed), worst, 1.0)
        }
        // The value is the time the task was done (infinite when it was not).
        Check::TaskCompleted { at_most } => {
            let done = counted.task_completed.unwrap_or(f64::INFINITY);
            let ok = done.is_finite() && at_most.is_none_or(|m| done <= m);
            (ok, done, at_most.unwrap_or(scene.duration()))
        }
        // Without a person there is nothing to violate; with people but nothing measured
        // (a robot the stop test cannot brake), nothing passes.
        Check::SsmOk { at_most } => {
            let violation = match counted.ssm {
                Some(s) => s.violation_s,
                None if scene.people.is_empty() => 0.0,
                None => f64::NAN,
            };
            at_most_check(violation, *at_most)
        }
        Check::SafeStopTime {
            reason,
            at_least,
            at_most,
        } => {
            let ticks: u64 = counted
                .safe_stop_ticks
                .iter()
                .filter(|(r, _)| reason.as_deref().is_none_or(|want| want == **r))
                .map(|(_, t)| t)
                .sum();
            let value = ticks as f64 * counted.step;
            let ok = at_least.is_none_or(|l| value >= l) && at_most.is_none_or(|m| value <= m);
            (ok, value, at_least.or(*at_most).unwrap_or(f64::NAN))
        }
    }
}

/// `value` held to at most `bound`.
fn at_most_check(value: f64, bound: f64) -> (bool, f64, f64) {
    (value <= bound, value, bound)
}
