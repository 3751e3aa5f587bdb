//! `[[camera]]`: intrinsics (a preset or custom), pose, rate, latency, range, the sensor's
//! noise and the calibration error perception is unaware of.

use std::collections::HashSet;

use nalgebra::{Rotation3, Translation3, Vector3};
use workcell_model::Pose;

use crate::reader::{Table, rotation_from_rpy_deg, shown};
use crate::types::{Camera, CameraFault, CameraFaultKind, Intrinsics, NoiseSettings};

/// Every `[[camera]]` (with unique names: `camera1`, `camera2`, … when unnamed), and the
/// names of all the tables, also of those in error (which are left out of the cameras);
/// `step` is the scene's, when valid.
pub(super) fn section(root: &Table<'_, '_>, step: Option<f64>) -> (Vec<Camera>, Vec<String>) {
    let mut cameras = Vec::new();
    let mut names = HashSet::new();
    let mut declared = Vec::new();
    for mut t in root.tables("camera", "camera") {
        declared.push(t.opt_str("name").map_or_else(
            || format!("camera{}", cameras.len() + 1),
            |(n, _)| n.to_string(),
        ));
        if let Some((n, span)) = t.opt_str("name") {
            t.set_context(format!("camera \"{n}\""));
            if !names.insert(n.to_string()) {
                t.error(&span, format!("another camera is already named \"{n}\""));
            }
        }
        if let Some(c) = camera(&t, cameras.len(), step) {
            cameras.push(c);
        }
        t.finish();
    }
    (cameras, declared)
}

fn camera(t: &Table<'_, '_>, index: usize, step: Option<f64>) -> Option<Camera> {
    let name = t
        .opt_str("name")
        .map_or_else(|| format!("camera{}", index + 1), |v| v.0.to_string());
    let intrinsics = intrinsics(t);
    let pose = camera_pose(t);
    let rate_hz = t.positive("rate_hz", Some(Camera::DEFAULT_RATE_HZ));
    if let (Some(rate), Some(step)) = (rate_hz, step)
        && rate * step > 1.0
    {
        let span = t.raw("rate_hz").map_or(t.span(), |v| v.1);
        t.error(
            &span,
            format!(
                "rate_hz {} is more frames than steps ({} per second at a step of {} s): a \
                 camera exposes at most one frame per step",
                shown(rate),
                shown(1.0 / step),
                shown(step)
            ),
        );
    }
    let latency_ticks = t
        .opt_u64("latency_ticks")
        .map_or(Camera::DEFAULT_LATENCY_TICKS, |v| v.0);
    let (near, far) = Camera::DEFAULT_RANGE;
    let range_min = t.positive("range_min", Some(near));
    let range_max = t.positive("range_max", Some(far));
    if let (Some(lo), Some(hi)) = (range_min, range_max)
        && lo >= hi
    {
        let span = t.raw("range_max").map_or(t.span(), |v| v.1);
        t.error(
            &span,
            format!("range_max ({hi}) must be above range_min ({lo})"),
        );
    }
    // Calibration error: what perception believes differs from the true pose.
    let believed = t
        .opt_table("calibration_error", "camera calibration_error")
        .map(|c| {
            let error = c.pose();
            c.finish();
            error
        });
    let noise = match t.opt_table("noise", format!("camera \"{name}\" noise")) {
        Some(n) => {
            let settings = noise(&n);
            n.finish();
            settings
        }
        None => NoiseSettings::default(),
    };
    let mut faults = Vec::new();
    let mut faults_valid = true;
    for f in t.tables("fault", &format!("camera \"{name}\" fault")) {
        match fault(&f) {
            Some(fault) => faults.push(fault),
            None => faults_valid = false,
        }
        f.finish();
    }
    let pose = pose?;
    if !faults_valid {
        return None;
    }
    Some(Camera {
        name,
        intrinsics,
        pose,
        believed_pose: believed.map_or(pose, |e| pose * e),
        rate_hz: rate_hz?,
        latency_ticks,
        range: (range_min?, range_max?),
        noise,
        faults,
    })
}

/// The camera's intrinsics: a preset (the Kinect V2's, focal length and centre
/// overridable) or `custom` ones, and the radial distortion.
fn intrinsics(t: &Table<'_, '_>) -> Intrinsics {
    let mut intrinsics = Intrinsics::KINECT_V2;
    match t.choice(
        "preset",
        Some("kinect_v2"),
        &[("kinect_v2", "kinect_v2"), ("custom", "custom")],
    ) {
        Some("custom") => {
            let width = t.opt_u64("width");
            let height = t.opt_u64("height");
            let (fx, fy) = (t.positive("fx", None), t.positive("fy", None));
            let (cx, cy) = (
                t.f64("cx", "principal point x (pixels)"),
                t.f64("cy", "principal point y (pixels)"),
            );
            for (key, value) in [("width", &width), ("height", &height)] {
                if let Some((v, span)) = value
                    && !(1..=65535).contains(v)
                {
                    t.error(
                        span,
                        format!("{key} must be between 1 and 65535 pixels (got {v})"),
                    );
                }
            }
            if width.is_none() || height.is_none() {
                t.error(
                    &t.span(),
                    "a custom camera needs `width` and `height` (pixels)",
                );
            }
            if let (Some((w, span)), Some((h, _))) = (&width, &height)
                && w * h > Intrinsics::MAX_PIXELS
            {
                t.error(
                    span,
                    format!(
                        "a {w} × {h} camera has {} pixels; a camera may have at most {} \
                         (2048 × 2048): each pixel takes about 150 bytes per frame in flight",
                        w * h,
                        Intrinsics::MAX_PIXELS
                    ),
                );
            }
            intrinsics = Intrinsics {
                width: width.map_or(0, |v| v.0 as u32),
                height: height.map_or(0, |v| v.0 as u32),
                fx: fx.unwrap_or(1.0),
                fy: fy.unwrap_or(1.0),
                cx: cx.unwrap_or(0.0),
                cy: cy.unwrap_or(0.0),
                distortion: [0.0; 3],
            };
        }
        _ => {
            // A preset may still have its focal length or centre overridden.
            for (key, slot) in [("fx", &mut intrinsics.fx), ("fy", &mut intrinsics.fy)] {
                if let Some(v) = t.positive(key, Some(*slot)) {
                    *slot = v;
                }
            }
            for (key, slot) in [("cx", &mut intrinsics.cx), ("cy", &mut intrinsics.cy)] {
                *slot = t.f64_or(key, *slot);
            }
        }
    }
    if let Some((k, _)) = t.opt_fixed("distortion", 3) {
        intrinsics.distortion = [k[0], k[1], k[2]];
    }
    intrinsics
}

/// The camera's pose: its `position` and either `look_at` (with `up`) or `rpy_deg`.
fn camera_pose(t: &Table<'_, '_>) -> Option<Pose> {
    let position = t.vec3("position", "camera position in the world (m)");
    let look_at = t.opt_vec3("look_at");
    let rpy = t.opt_vec3("rpy_deg");
    // `look_at` turns the camera about the world's up unless told otherwise.
    let up = t
        .opt_vec3("up")
        .map_or(Vector3::from(Camera::DEFAULT_UP), |v| v.0);
    match (position, look_at, rpy) {
        (Some(p), Some((target, span)), None) => {
            let forward = target - p;
            let right = forward.cross(&up);
            if forward.norm() < 1e-9 || right.norm() < 1e-9 * forward.norm() {
                t.error(
                    &span,
                    "`look_at` must differ from `position` and not lie along `up`",
                );
                None
            } else {
                let z = forward.normalize();
                let x = right.normalize();
                let y = z.cross(&x);
                let rotation =
                    Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z]));
                Some(Pose::from_parts(Translation3::from(p), rotation))
            }
        }
        (Some(p), None, Some((rpy, _))) => Some(Pose::from_parts(
            Translation3::from(p),
            rotation_from_rpy_deg(&rpy),
        )),
        (Some(_), Some(_), Some((_, span))) => {
            t.error(
                &span,
                "give either `look_at` (with optional `up`) or `rpy_deg`, not both",
            );
            None
        }
        // A `look_at` or `rpy_deg` in error has said so already.
        (Some(_), None, None) if !t.contains("look_at") && !t.contains("rpy_deg") => {
            t.error(
                &t.span(),
                "missing the camera orientation: `look_at = [x, y, z]` or `rpy_deg = [r, p, y]`",
            );
            None
        }
        _ => None,
    }
}

/// `[[camera.fault]]`: what goes wrong with the camera, from when and for how long.
fn fault(f: &Table<'_, '_>) -> Option<CameraFault> {
    let kind = f.choice(
        "kind",
        None,
        &[
            ("covered", CameraFaultKind::Covered),
            ("frozen", CameraFaultKind::Frozen),
        ],
    );
    let start = f.non_negative("start", 0.0);
    let duration = f.positive("duration", None);
    Some(CameraFault {
        kind: kind?,
        start: start?,
        end: start? + duration?,
    })
}

/// `[camera.noise]`. A value in error falls back to its default (the error is reported).
fn noise(n: &Table<'_, '_>) -> NoiseSettings {
    let d = NoiseSettings::default();
    let within = |key: &str, default: f64, lo: f64, hi: f64| {
        n.in_range(key, Some(default), lo, hi).unwrap_or(default)
    };
    NoiseSettings {
        axial: n.bool_or("axial", d.axial),
        lateral_mm: n
            .non_negative("lateral_mm", d.lateral_mm)
            .unwrap_or(d.lateral_mm),
        flying_pixels: n.bool_or("flying_pixels", d.flying_pixels),
        edge_filter: n.bool_or("edge_filter", d.edge_filter),
        edge_threshold_m: n
            .positive("edge_threshold_m", Some(d.edge_threshold_m))
            .unwrap_or(d.edge_threshold_m),
        offset_m: n.f64_or("offset_m", d.offset_m),
        pixel_dropout: within("pixel_dropout", d.pixel_dropout, 0.0, 1.0),
        frame_drop: within("frame_drop", d.frame_drop, 0.0, 1.0),
        grazing_limit_deg: within("grazing_limit_deg", d.grazing_limit_deg, 0.0, 90.0),
        min_reflectivity: within("min_reflectivity", d.min_reflectivity, 0.0, 1.0),
        quantize: n.bool_or("quantize", d.quantize),
    }
}
