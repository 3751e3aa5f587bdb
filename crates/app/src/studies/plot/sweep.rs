//! A sweep's plots: the distribution of each method's distances, and the distances against
//! each parameter that varies.

use std::ops::Range;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::frame::{Frame, chart, colour, distance_axis, failed, span};

/// One method's figures in a sweep's plots.
pub struct Series<'a> {
    pub method: &'a str,
    /// Per run with a distance: the distance and the run's numeric parameters.
    pub runs: Vec<(f64, Vec<(&'a str, f64)>)>,
}

/// Draws a family's sweep plots into `dir`: the empirical CDF of the distance per method,
/// and the distance against each numeric parameter that varies, per method. `axis` names
/// the distance. Returns the files written.
pub fn sweep_plots(
    family: &str,
    axis: &str,
    series: &[Series<'_>],
    dir: &Path,
) -> Result<Vec<PathBuf>, String> {
    let distances: Vec<f64> = series
        .iter()
        .flat_map(|s| s.runs.iter().map(|r| r.0))
        .collect();
    if distances.is_empty() {
        return Ok(Vec::new());
    }
    let range = distance_axis(&distances);
    let mut written = vec![distance_cdf(family, axis, series, range.clone(), dir)?];
    let mut names: Vec<&str> = series
        .iter()
        .flat_map(|s| s.runs.iter().flat_map(|r| r.1.iter().map(|p| p.0)))
        .collect();
    names.sort();
    names.dedup();
    for name in names {
        if let Some(path) = distance_against(family, axis, series, name, range.clone(), dir)? {
            written.push(path);
        }
    }
    Ok(written)
}

/// The fraction of runs at most each distance close, per method.
fn distance_cdf(
    family: &str,
    axis: &str,
    series: &[Series<'_>],
    range: Range<f64>,
    dir: &Path,
) -> Result<PathBuf, String> {
    let path = dir.join(format!("{family}_min_distance_cdf.png"));
    let title = format!("{family}: minimum distance per run");
    let high = range.end;
    let frame = Frame::standard(
        &title,
        (axis, range),
        ("fraction of runs at most this close", 0.0..1.0),
        SeriesLabelPosition::LowerRight,
    );
    chart(&path, &frame, |chart| {
        for (k, s) in series.iter().enumerate() {
            let mut mine: Vec<f64> = s.runs.iter().map(|r| r.0).collect();
            mine.sort_by(f64::total_cmp);
            let n = mine.len() as f64;
            let steps: Vec<(f64, f64)> = mine
                .iter()
                .enumerate()
                .flat_map(|(i, &d)| [(d, i as f64 / n), (d, (i + 1) as f64 / n)])
                .chain(std::iter::once((high, 1.0)))
                .collect();
            let style = colour(k).stroke_width(2);
            chart
                .draw_series(LineSeries::new(steps, style))
                .map_err(|e| failed(&path)(&e))?
                .label(s.method)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style));
        }
        Ok(())
    })?;
    Ok(path)
}

/// The distance against parameter `name`, per method; `None` when it does not vary.
fn distance_against(
    family: &str,
    axis: &str,
    series: &[Series<'_>],
    name: &str,
    range: Range<f64>,
    dir: &Path,
) -> Result<Option<PathBuf>, String> {
    let points = |s: &Series<'_>| -> Vec<(f64, f64)> {
        s.runs
            .iter()
            .filter_map(|(d, parameters)| {
                let x = parameters.iter().find(|(n, _)| *n == name)?.1;
                Some((x, *d))
            })
            .collect()
    };
    let (x0, x1) = span(series.iter().flat_map(&points).map(|p| p.0));
    if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
        return Ok(None);
    }
    let path = dir.join(format!(
        "{family}_min_distance_vs_{}.png",
        name.replace(['/', ' '], "_")
    ));
    let title = format!("{family}: minimum distance against {name}");
    let margin = (x1 - x0) * 0.03;
    let mut frame = Frame::standard(
        &title,
        (name, (x0 - margin)..(x1 + margin)),
        (axis, range),
        SeriesLabelPosition::UpperRight,
    );
    frame.zero_line = true;
    chart(&path, &frame, |chart| {
        for (k, s) in series.iter().enumerate() {
            let style = colour(k).filled();
            chart
                .draw_series(points(s).into_iter().map(|p| Circle::new(p, 4, style)))
                .map_err(|e| failed(&path)(&e))?
                .label(s.method)
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, style));
        }
        Ok(())
    })?;
    Ok(Some(path))
}
