//! `[ssm]`: speed and separation monitoring.

use crate::reader::Table;
use crate::types::{SsmSettings, SsmSource};

/// `[ssm]` (every key at its default when absent); `None` after an error.
pub(super) fn section(root: &Table<'_, '_>) -> Option<SsmSettings> {
    let d = SsmSettings::default();
    let Some(t) = root.opt_table("ssm", "[ssm]") else {
        return Some(d);
    };
    // A key without a default: absent is `Some(None)`, in error `None`.
    let optional = |key: &str| -> Option<Option<f64>> {
        if t.contains(key) {
            t.non_negative(key, 0.0).map(Some)
        } else {
            // Marks the key as one this table knows, for the list of unknown keys.
            t.raw(key);
            Some(None)
        }
    };
    let human_speed = t.choice(
        "human_speed",
        Some(false),
        &[("standard", false), ("measured", true)],
    );
    // Every key is read (and its error reported) before any is required.
    let enabled = t.bool_or("enabled", d.enabled);
    let walking_speed = t.positive("walking_speed", Some(d.walking_speed));
    let reaching_speed = t.positive("reaching_speed", Some(d.reaching_speed));
    let reach_range = t.non_negative("reach_range", d.reach_range);
    let reaction_time = optional("reaction_time");
    let stopping_time = optional("stopping_time");
    let stopping_distance = optional("stopping_distance");
    let intrusion = optional("intrusion");
    let sensing_uncertainty = optional("sensing_uncertainty");
    let robot_uncertainty = t.non_negative("robot_uncertainty", d.robot_uncertainty);
    let slow_band = t.non_negative("slow_band", d.slow_band);
    let rate_change = t.positive("rate_change", Some(d.rate_change));
    let hysteresis = t.non_negative("hysteresis", d.hysteresis);
    let hold = t.non_negative("hold", d.hold);
    let violation_speed = t.non_negative("violation_speed", d.violation_speed);
    let source = t.choice(
        "source",
        Some(d.source),
        &[("zones", SsmSource::Zones), ("cell", SsmSource::Cell)],
    );
    t.finish();
    if let (Some(Some(_)), Some(None)) = (stopping_distance, stopping_time) {
        let span = t.raw("stopping_distance").map_or(t.span(), |v| v.1);
        t.error(
            &span,
            "`stopping_distance` needs `stopping_time` (T_s and S_s come from the stop test \
             together, or are given together)",
        );
        return None;
    }
    Some(SsmSettings {
        enabled,
        walking_speed: walking_speed?,
        reaching_speed: reaching_speed?,
        reach_range: reach_range?,
        measured_speed: human_speed?,
        reaction_time: reaction_time?,
        stopping_time: stopping_time?,
        stopping_distance: stopping_distance?,
        intrusion: intrusion?,
        sensing_uncertainty: sensing_uncertainty?,
        robot_uncertainty: robot_uncertainty?,
        slow_band: slow_band?,
        rate_change: rate_change?,
        hysteresis: hysteresis?,
        hold: hold?,
        violation_speed: violation_speed?,
        source: source?,
    })
}
