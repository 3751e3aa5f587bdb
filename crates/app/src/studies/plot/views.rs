//! A search's progress, and the top view of what no camera sees.

use std::path::Path;

use nalgebra::Vector3;
use plotters::prelude::*;
use workcell_run::coverage::{Coverage, measured_cameras};
use workcell_scene::Scene;

use super::frame::{Frame, chart, colour, failed, span};

/// Plots the best robustness found against the evaluations spent, per sampler, to `path`.
pub fn search_progress(
    path: &Path,
    title: &str,
    series: &[(&str, Vec<(u64, f64)>)],
) -> Result<(), String> {
    let values: Vec<f64> = series
        .iter()
        .flat_map(|(_, s)| s.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .collect();
    if values.is_empty() {
        return Ok(());
    }
    let (low, high) = span(values.iter().copied());
    let pad = ((high - low) * 0.05).max(1e-3);
    let count = series.iter().map(|(_, s)| s.len()).max().unwrap_or(1) as f64;
    let mut frame = Frame::standard(
        title,
        ("evaluations", 0.0..count + 1.0),
        (
            "best robustness so far",
            (low.min(0.0) - pad)..(high.max(0.0) + pad),
        ),
        SeriesLabelPosition::UpperRight,
    );
    frame.whole_x = true;
    frame.zero_line = true;
    chart(path, &frame, |chart| {
        for (k, (name, points)) in series.iter().enumerate() {
            let style = colour(k).stroke_width(2);
            let finite = points
                .iter()
                .filter(|p| p.1.is_finite())
                .map(|&(x, y)| (x as f64, y));
            chart
                .draw_series(LineSeries::new(finite, style))
                .map_err(|e| failed(path)(&e))?
                .label(*name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style));
        }
        Ok(())
    })
}

/// A top view of the unseen region: per grid column, the fraction of its points no camera
/// sees (white none, dark red all), with the robot's base and the cameras marked.
pub fn coverage_top_view(coverage: &Coverage, scene: &Scene, path: &Path) -> Result<(), String> {
    let s = coverage.settings;
    let [cx, cy] = coverage.centre;
    let reach = s.radius * 1.15;
    let title = format!(
        "{}: unseen by every camera ({:.1} % of the cylinder)",
        scene.name,
        100.0 * coverage.unseen()
    );
    let frame = Frame {
        size: (800, 800),
        title: &title,
        x: ("x (m)", cx - reach..cx + reach),
        y: ("y (m)", cy - reach..cy + reach),
        whole_x: false,
        legend: None,
        zero_line: false,
        fine_grid: false,
    };
    let fail = failed(path);
    chart(path, &frame, |chart| {
        let half = s.spacing / 2.0;
        chart
            .draw_series(
                coverage
                    .columns()
                    .into_iter()
                    .map(|([x, y], total, unseen)| {
                        let f = unseen as f64 / total.max(1) as f64;
                        let shade = |full: u8| (255.0 - f * (255.0 - full as f64)).round() as u8;
                        Rectangle::new(
                            [(x - half, y - half), (x + half, y + half)],
                            RGBColor(shade(140), shade(20), shade(20)).filled(),
                        )
                    }),
            )
            .map_err(|e| fail(&e))?;
        chart
            .draw_series(std::iter::once(Circle::new((cx, cy), 6, BLACK.filled())))
            .map_err(|e| fail(&e))?;
        for camera in measured_cameras(scene) {
            let position = camera.pose.translation.vector;
            let forward = camera.pose.rotation * Vector3::z();
            let tip = (position.x + 0.3 * forward.x, position.y + 0.3 * forward.y);
            let at = (position.x, position.y);
            chart
                .draw_series([PathElement::new([at, tip], BLUE.stroke_width(3))])
                .map_err(|e| fail(&e))?;
            chart
                .draw_series(std::iter::once(Circle::new(at, 5, BLUE.filled())))
                .map_err(|e| fail(&e))?;
            chart
                .draw_series(std::iter::once(Text::new(
                    camera.name.clone(),
                    at,
                    ("sans-serif", 16),
                )))
                .map_err(|e| fail(&e))?;
        }
        Ok(())
    })
}
