//! A run's robustness (docs/falsification.md, "Robustness"): how far it was from failing,
//! negative exactly when it failed, by the kind the family names.

use workcell_run::Metrics;
use workcell_run::metrics::PflEvent;
use workcell_scene::Scene;
use workcell_study::Robustness;

use crate::studies::table::distance_to_people;

/// The robustness kind a run is judged by: `Auto` resolved by whether the supervisor acted.
pub fn resolved(kind: Robustness, metrics: &Metrics) -> Robustness {
    match kind {
        Robustness::Auto if metrics.ssm.as_ref().is_some_and(|s| s.enabled) => {
            Robustness::SsmMargin
        }
        Robustness::Auto => Robustness::MinDistance,
        other => other,
    }
}

/// The robustness of a run of `scene` that ended with `metrics`: negative exactly when it
/// fails (docs/falsification.md, "Robustness").
pub fn robustness(kind: Robustness, scene: &Scene, metrics: &Metrics) -> Result<f64, String> {
    let no_people = || "the robustness needs a person in the scene".to_string();
    match resolved(kind, metrics) {
        Robustness::MinDistance => metrics
            .min_distance_overall_m
            .ok_or_else(|| "no obstacle or person to measure a distance to".to_string()),
        Robustness::PersonDistance => distance_to_people(scene, metrics).ok_or_else(no_people),
        Robustness::SsmMargin => {
            let ssm = metrics.ssm.as_ref().ok_or_else(no_people)?;
            // A robot that never moved towards a person is as far from failing as the
            // person was from it.
            match ssm.min_moving_margin_m {
                Some(margin) => Ok(margin),
                None => distance_to_people(scene, metrics).ok_or_else(no_people),
            }
        }
        Robustness::PflMargin => {
            if scene.people.is_empty() {
                return Err(no_people());
            }
            match metrics
                .pfl
                .iter()
                .map(PflEvent::force_ratio)
                .reduce(f64::max)
            {
                Some(worst) => Ok(1.0 - worst),
                None => Ok(1.0 + distance_to_people(scene, metrics).unwrap_or(f64::INFINITY)),
            }
        }
        Robustness::EeError { at_most } => Ok(at_most - metrics.ee_error_m.max),
        Robustness::Auto => unreachable!("resolved above"),
    }
}
