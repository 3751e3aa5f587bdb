//! One row of the table: the figures of one (draw, method) run.

use workcell_run::Metrics;
use workcell_scene::Scene;
use workcell_study::{Draw, Value};

/// The figures of one (draw, method) run.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub run: u64,
    pub method: String,
    pub seed: u64,
    /// The draw's values by column name.
    pub parameters: Vec<(String, Value)>,
    /// Why the run did not happen (a scene the draw makes that does not load, a run that
    /// failed), else `None`.
    pub error: Option<String>,
    pub completed: bool,
    /// Every `[[expect]]` of the scene passed.
    pub passed: bool,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub real_time_factor: f64,
    pub min_distance_m: Option<f64>,
    pub min_distance_time_s: Option<f64>,
    /// The smallest robot–person distance (m; `None` without people, or in a table from
    /// before the column): unlike `min_distance_m`, not held down by a fixture next to the
    /// robot (its pedestal).
    pub min_person_distance_m: Option<f64>,
    pub contacts: u64,
    pub first_contact_s: Option<f64>,
    /// The deepest the robot went into the floor or a static obstacle (a fixture; m, 0
    /// without such a contact; `None` in a table from before the column).
    pub fixture_depth_m: Option<f64>,
    /// Contacts with people over their body region's PFL limits.
    pub pfl_failures: u64,
    /// The fastest approach of a contact with a person (m/s; 0 without one; `None` in a
    /// table from before the column).
    pub pfl_max_speed_m_s: Option<f64>,
    /// Contacts with people the robot moved into (PFL's `person_initiated` false; `None`
    /// in a table from before the column).
    pub robot_contacts: Option<u64>,
    pub ssm_violation_s: Option<f64>,
    pub ssm_min_margin_m: Option<f64>,
    pub ssm_stops: Option<u64>,
    /// Time SSM left out because the robot was pushed (`None` without SSM, or in a table
    /// from before the column).
    pub ssm_pushed_s: Option<f64>,
    /// Time in a protective stop, of it the time its margin came from unseen space, the
    /// reference's mean rate, and when the task reached its end (s; `None` when it did not,
    /// without SSM, or in a table from before the columns).
    pub ssm_stopped_s: Option<f64>,
    pub ssm_stopped_unseen_s: Option<f64>,
    pub ssm_mean_speed_scale: Option<f64>,
    pub task_completed_s: Option<f64>,
    pub safe_stop_s: f64,
    pub max_torque_ratio: f64,
}

/// The draw's parameters as table columns.
pub fn parameters(draw: &Draw) -> Vec<(String, Value)> {
    let mut out: Vec<(String, Value)> = draw
        .values
        .iter()
        .map(|d| (d.key.clone(), d.value.clone()))
        .collect();
    for approach in &draw.approaches {
        out.extend(
            approach
                .parameters()
                .into_iter()
                .map(|(name, x)| (name, Value::Number(x))),
        );
    }
    out
}

/// The smallest distance between the robot and any of the scene's people (m).
pub fn distance_to_people(scene: &Scene, metrics: &Metrics) -> Option<f64> {
    metrics
        .min_distance_m
        .iter()
        .filter(|(pair, _)| scene.people.iter().any(|p| p.name == pair.object))
        .map(|(_, d)| *d)
        .reduce(f64::min)
}

/// The deepest contact of the robot with the floor or a static obstacle (m; 0 without one).
pub fn fixture_depth(scene: &Scene, metrics: &Metrics) -> f64 {
    let is_fixture = |name: &str| {
        name == "floor"
            || scene
                .obstacles
                .iter()
                .any(|o| o.is_static && o.name == name)
    };
    metrics
        .contacts
        .iter()
        .filter(|c| is_fixture(&c.object))
        .map(|c| c.depth_m)
        .fold(0.0, f64::max)
}

impl Row {
    /// The row of a run of `scene` that ended with `metrics`.
    pub fn of_run(draw: &Draw, method: &str, scene: &Scene, metrics: &Metrics) -> Row {
        let ssm = metrics.ssm.as_ref();
        Row {
            error: None,
            completed: metrics.completed,
            passed: metrics.passed(),
            sim_time_s: metrics.sim_time_s,
            wall_time_s: metrics.wall_time_s,
            real_time_factor: metrics.real_time_factor,
            min_distance_m: metrics.min_distance_overall_m,
            min_distance_time_s: metrics.min_distance_time_s,
            min_person_distance_m: distance_to_people(scene, metrics),
            contacts: metrics.contacts.len() as u64,
            first_contact_s: metrics.contacts.iter().map(|c| c.time_s).reduce(f64::min),
            fixture_depth_m: Some(fixture_depth(scene, metrics)),
            pfl_failures: metrics.pfl.iter().filter(|e| !e.passed).count() as u64,
            pfl_max_speed_m_s: Some(
                (metrics.pfl.iter())
                    .map(|e| e.relative_speed_m_s)
                    .fold(0.0, f64::max),
            ),
            robot_contacts: Some(metrics.pfl.iter().filter(|e| !e.person_initiated).count() as u64),
            ssm_violation_s: ssm.map(|s| s.violation_s),
            ssm_min_margin_m: ssm.and_then(|s| s.min_margin_m),
            ssm_stops: ssm.map(|s| s.stops),
            ssm_pushed_s: ssm.map(|s| s.pushed_s),
            ssm_stopped_s: ssm.map(|s| s.stopped_s),
            ssm_stopped_unseen_s: ssm.map(|s| s.stopped_unseen_s),
            ssm_mean_speed_scale: ssm.map(|s| s.mean_speed_scale),
            task_completed_s: ssm.and_then(|s| s.task_completed_s),
            safe_stop_s: metrics.safe_stop_s,
            max_torque_ratio: metrics.max_torque_ratio,
            ..Row::blank(draw.run, method, draw.seed, parameters(draw))
        }
    }

    /// The row of a run that could not be made or failed, with why.
    pub fn of_error(draw: &Draw, method: &str, error: String) -> Row {
        Row {
            error: Some(error),
            ..Row::blank(draw.run, method, draw.seed, parameters(draw))
        }
    }

    /// A row with no figures yet.
    pub(super) fn blank(
        run: u64,
        method: &str,
        seed: u64,
        parameters: Vec<(String, Value)>,
    ) -> Row {
        Row {
            run,
            method: method.to_string(),
            seed,
            parameters,
            error: None,
            completed: false,
            passed: false,
            sim_time_s: 0.0,
            wall_time_s: 0.0,
            real_time_factor: 0.0,
            min_distance_m: None,
            min_distance_time_s: None,
            min_person_distance_m: None,
            contacts: 0,
            first_contact_s: None,
            fixture_depth_m: Some(0.0),
            pfl_failures: 0,
            pfl_max_speed_m_s: Some(0.0),
            robot_contacts: Some(0),
            ssm_violation_s: None,
            ssm_min_margin_m: None,
            ssm_stops: None,
            ssm_pushed_s: None,
            ssm_stopped_s: None,
            ssm_stopped_unseen_s: None,
            ssm_mean_speed_scale: None,
            task_completed_s: None,
            safe_stop_s: 0.0,
            max_torque_ratio: 0.0,
        }
    }

    /// Whether the run broke the cell's safety: it errored, touched something or failed
    /// an `[[expect]]`.
    pub fn failed(&self) -> bool {
        self.error.is_some() || self.contacts > 0 || !self.passed
    }

    /// A numeric parameter's value (quantities, whole or not, and approaches).
    pub fn number(&self, name: &str) -> Option<f64> {
        self.parameters
            .iter()
            .find(|(n, _)| n == name)
            .and_then(|(_, v)| number(v))
    }
}

/// A parameter value as a number, if it is one.
pub fn number(value: &Value) -> Option<f64> {
    match value {
        Value::Number(x) => Some(*x),
        Value::Integer(k) => Some(*k as f64),
        Value::Toml(_) => None,
    }
}
