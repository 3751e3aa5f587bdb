//! `[perception]` and `[perception.stick]`: which camera perception reads, the depth
//! pipeline's parameters, and the stick detector's.

use crate::reader::Table;
use crate::types::{
    BackgroundSource, CalibrationSetting, Camera, CellVolume, PerceptionConfig, StickConfig,
    UnknownSetting,
};

/// `[perception]` (every key at its default when absent); `declared` names every
/// `[[camera]]` table, also those in error.
pub(super) fn section(
    root: &Table<'_, '_>,
    cameras: &[Camera],
    declared: &[String],
) -> Option<PerceptionConfig> {
    let Some(t) = root.opt_table("perception", "[perception]") else {
        return Some(PerceptionConfig {
            cameras: (0..cameras.len()).collect(),
            ..PerceptionConfig::default()
        });
    };
    let p = perception(&t, cameras, declared);
    t.finish();
    p
}

/// `[perception]`: the camera by name and the pipeline's parameters.
fn perception(
    t: &Table<'_, '_>,
    cameras: &[Camera],
    declared: &[String],
) -> Option<PerceptionConfig> {
    let d = PerceptionConfig::default();
    let camera_list = camera_list(t, cameras, declared);
    let count = |key: &str, default: usize| -> Option<usize> {
        match t.opt_u64(key) {
            Some((0, span)) => {
                t.error(&span, format!("`{key}` must be at least 1"));
                None
            }
            Some((v, _)) => Some(v as usize),
            None => Some(default),
        }
    };
    // Every key is read before any `?`, so none is reported as unknown after an error.
    let stride = count("stride", d.stride);
    let self_filter_margin = t.non_negative("self_filter_margin", d.self_filter_margin);
    let zone_diameter = t.positive("zone_diameter", Some(d.zone_diameter));
    let cluster_radius = t.positive("cluster_radius", Some(d.cluster_radius));
    let cluster_min = count("cluster_min", d.cluster_min);
    let acceleration_density = t.positive("acceleration_density", Some(d.acceleration_density));
    let measurement_std = t.positive("measurement_std", Some(d.measurement_std));
    let contour_radius = t.non_negative("contour_radius", d.contour_radius);
    let adaptive_contour = t.bool_or("adaptive_contour", d.adaptive_contour);
    let contour_horizon = t.non_negative("contour_horizon", d.contour_horizon);
    let contour_max = t.non_negative("contour_max", d.contour_max);
    let gray_area = t.choice(
        "distance_mode",
        Some(d.gray_area),
        &[("occlusion_cases", false), ("gray_area", true)],
    );
    let background = t.choice(
        "background",
        Some(d.background),
        &[
            ("declared", BackgroundSource::Declared),
            ("learned", BackgroundSource::Learned),
            ("both", BackgroundSource::Both),
            ("off", BackgroundSource::Off),
        ],
    );
    let background_learn_s = t.positive("background_learn_s", Some(d.background_learn_s));
    let background_tolerance = t.non_negative("background_tolerance", d.background_tolerance);
    let background_sigma_factor =
        t.non_negative("background_sigma_factor", d.background_sigma_factor);
    let unknown = t.choice(
        "unknown",
        Some(d.unknown),
        &[
            ("stop", UnknownSetting::Stop),
            ("conservative", UnknownSetting::Conservative),
            ("off", UnknownSetting::Off),
        ],
    );
    let unknown_stop_fraction = t.in_range(
        "unknown_stop_fraction",
        Some(d.unknown_stop_fraction),
        0.0,
        1.0,
    );
    let sensor_fault_stop = t.bool_or("sensor_fault_stop", d.sensor_fault_stop);
    let mismatch_limit = t.in_range("mismatch_limit", Some(d.mismatch_limit), 0.0, 1.0);
    let frozen_frames = match t.opt_u64("frozen_frames") {
        Some((v, _)) => Some(v as usize),
        None => (!t.contains("frozen_frames")).then_some(d.frozen_frames),
    };
    let calibration_check = t.choice(
        "calibration_check",
        Some(d.calibration_check),
        &[
            ("start", CalibrationSetting::Start),
            ("continuous", CalibrationSetting::Continuous),
            ("off", CalibrationSetting::Off),
        ],
    );
    let calibration_threshold = t.positive("calibration_threshold", Some(d.calibration_threshold));
    let stick = t
        .sub_table("stick", "[perception.stick]", stick_config)
        .map(|s| s.unwrap_or(d.stick));
    let cell = t.sub_table("cell", "[perception.cell]", cell_volume);
    Some(PerceptionConfig {
        cameras: camera_list?,
        stride: stride?,
        self_filter_margin: self_filter_margin?,
        zone_diameter: zone_diameter?,
        cluster_radius: cluster_radius?,
        cluster_min: cluster_min?,
        acceleration_density: acceleration_density?,
        measurement_std: measurement_std?,
        contour_radius: contour_radius?,
        adaptive_contour,
        contour_horizon: contour_horizon?,
        contour_max: contour_max?,
        gray_area: gray_area?,
        background: background?,
        background_learn_s: background_learn_s?,
        background_tolerance: background_tolerance?,
        background_sigma_factor: background_sigma_factor?,
        unknown: unknown?,
        unknown_stop_fraction: unknown_stop_fraction?,
        sensor_fault_stop,
        mismatch_limit: mismatch_limit?,
        frozen_frames: frozen_frames?,
        calibration_check: calibration_check?,
        calibration_threshold: calibration_threshold?,
        stick: stick?,
        cell: cell?,
    })
}

/// `[perception.cell]`: the monitored volume's corners (both or neither) and voxel edge.
fn cell_volume(t: &Table<'_, '_>) -> Option<CellVolume> {
    let d = CellVolume::default();
    let (lo, hi) = CellVolume::VOXEL_RANGE;
    let voxel = t.in_range("voxel", Some(d.voxel), lo, hi);
    let corner = |key: &str| match t.opt_fixed(key, 3) {
        Some((v, _)) => Some(Some([v[0], v[1], v[2]])),
        None if t.contains(key) => None,
        None => Some(None),
    };
    let (min, max) = (corner("min"), corner("max"));
    let (min, max) = (min?, max?);
    match (min, max) {
        (Some(a), Some(b)) if (0..3).any(|k| b[k] <= a[k]) => {
            let span = t.raw("max").map_or(t.span(), |v| v.1);
            t.error(&span, "`max` must lie above `min` on every axis");
            return None;
        }
        (Some(_), None) | (None, Some(_)) => {
            t.error(
                &t.span(),
                "give both `min` and `max`, or neither (a volume about the robot's base)",
            );
            return None;
        }
        _ => {}
    }
    Some(CellVolume {
        min,
        max,
        voxel: voxel?,
    })
}

/// `camera` (one) or `cameras` (a list) by name as indices into the scene's `cameras`
/// (every camera when neither is given); `declared` names every `[[camera]]` table, also
/// those in error.
fn camera_list(t: &Table<'_, '_>, cameras: &[Camera], declared: &[String]) -> Option<Vec<usize>> {
    // A camera by name: its index, or `None` (reported) when there is none of that name.
    let find = |name: &str, span: &std::ops::Range<usize>| -> Option<usize> {
        match cameras.iter().position(|c| c.name == name) {
            Some(i) => Some(i),
            // That camera is in error: its own message says why.
            None if declared.iter().any(|n| n == name) => None,
            None => {
                t.error(
                    span,
                    format!(
                        "no camera named `{name}` (the cameras: {})",
                        if declared.is_empty() {
                            "none".to_string()
                        } else {
                            declared.join(", ")
                        }
                    ),
                );
                None
            }
        }
    };
    let one = t.opt_str("camera");
    let several = t.opt_array("cameras");
    match (one, several) {
        (Some(_), Some((_, span))) => {
            t.error(
                &span,
                "give `camera` (one) or `cameras` (a list), not both".to_string(),
            );
            None
        }
        (Some((name, span)), None) => find(name, &span).map(|i| vec![i]),
        (None, Some((items, span))) => {
            let mut list = Vec::new();
            let mut ok = true;
            for (value, item_span) in items {
                match value {
                    toml::de::DeValue::String(name) => match find(name.as_ref(), &item_span) {
                        Some(i) if list.contains(&i) => {
                            t.error(&item_span, format!("camera `{name}` is listed twice"));
                            ok = false;
                        }
                        Some(i) => list.push(i),
                        None => ok = false,
                    },
                    _ => {
                        t.error(
                            &item_span,
                            "`cameras` lists camera names, e.g. [\"kinect_front\", \"kinect_back\"]",
                        );
                        ok = false;
                    }
                }
            }
            if ok && list.is_empty() {
                t.error(&span, "`cameras` must name at least one camera".to_string());
                ok = false;
            }
            ok.then_some(list)
        }
        // Every camera of the scene.
        (None, None) => Some((0..cameras.len()).collect()),
    }
}

/// `[perception.stick]`.
fn stick_config(t: &Table<'_, '_>) -> Option<StickConfig> {
    let d = StickConfig::default();
    let hue = match t.opt_fixed("hue", 2) {
        Some((h, span)) => {
            if !(0.0..=180.0).contains(&h[0]) || !(0.0..=180.0).contains(&h[1]) || h[0] >= h[1] {
                t.error(
                    &span,
                    "`hue` must be [low, high] with 0 <= low < high <= 180",
                );
                None
            } else {
                Some([h[0], h[1]])
            }
        }
        None => (!t.contains("hue")).then_some(d.hue),
    };
    let min_saturation = t.in_range("min_saturation", Some(d.min_saturation), 0.0, 255.0);
    let min_value = t.in_range("min_value", Some(d.min_value), 0.0, 255.0);
    let min_support = match t.opt_u64("min_support") {
        Some((v, _)) => Some(v as usize),
        None => (!t.contains("min_support")).then_some(d.min_support),
    };
    let support_radius = t.positive("support_radius", Some(d.support_radius));
    let radius = t.non_negative("radius", d.radius);
    let hold = t.non_negative("hold", d.hold);
    Some(StickConfig {
        hue: hue?,
        min_saturation: min_saturation?,
        min_value: min_value?,
        min_support: min_support?,
        support_radius: support_radius?,
        radius: radius?,
        hold: hold?,
    })
}
