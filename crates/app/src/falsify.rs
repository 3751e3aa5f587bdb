//! Falsification (docs/falsification.md): a run's robustness, the table of a search's
//! evaluations, the region where the method fails described in words, and the plot of the
//! best robustness found against the evaluations spent.

use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use workcell_scene::Scene;
use workcell_study::{Draw, Family, Point, Robustness, Sampler, Space};

use crate::metrics::Metrics;
use crate::sweep::{self, Row};

/// One evaluated point of a search.
#[derive(Debug, Clone)]
pub struct Evaluation {
    pub sampler: Sampler,
    /// Its place in its search (from 0) and its batch (from 1).
    pub index: u64,
    pub generation: u64,
    pub point: Point,
    pub draw: Draw,
    pub row: Row,
    /// `None` when the run could not be made or judged (the row's error says why).
    pub robustness: Option<f64>,
}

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

/// The smallest distance between the robot and any of the scene's people (m).
pub fn distance_to_people(scene: &Scene, metrics: &Metrics) -> Option<f64> {
    metrics
        .min_distance_m
        .iter()
        .filter(|(pair, _)| {
            pair.split_once('|')
                .is_some_and(|(_, object)| scene.people.iter().any(|p| p.name == object))
        })
        .map(|(_, d)| *d)
        .reduce(f64::min)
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
            let ratio = |force: f64, limit: f64| {
                if limit > 0.0 {
                    force / limit
                } else if force > 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                }
            };
            let worst = metrics
                .pfl
                .iter()
                .map(|e| {
                    let transient = if e.person_initiated {
                        0.0
                    } else {
                        ratio(e.force_n, e.limit_n)
                    };
                    let sustained = e
                        .sustained_force_n
                        .map_or(0.0, |f| ratio(f, e.quasi_static_limit_n));
                    transient.max(sustained)
                })
                .reduce(f64::max);
            match worst {
                Some(worst) => Ok(1.0 - worst),
                None => Ok(1.0 + distance_to_people(scene, metrics).unwrap_or(f64::INFINITY)),
            }
        }
        Robustness::EeError { at_most } => Ok(at_most - metrics.ee_error_m.max),
        Robustness::Auto => unreachable!("resolved above"),
    }
}

/// The table of `evaluations`: the search's columns (`sampler`, `evaluation`,
/// `generation`, `robustness`), a sweep row's (docs/benchmarks.md, "Sweeps"), and the point
/// (`point.<dimension>`).
pub fn table(
    family: &Family,
    space: &Space,
    evaluations: &[Evaluation],
) -> Result<RecordBatch, String> {
    let rows: Vec<Row> = evaluations.iter().map(|e| e.row.clone()).collect();
    let rows_batch = sweep::batch(family, &rows)?;
    let schema = rows_batch.schema();
    let mut fields = vec![
        Field::new("sampler", DataType::Utf8, false),
        Field::new("evaluation", DataType::UInt64, false),
        Field::new("generation", DataType::UInt64, false),
        Field::new("robustness", DataType::Float64, true),
    ];
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from_iter_values(
            evaluations.iter().map(|e| e.sampler.as_str()),
        )),
        Arc::new(UInt64Array::from_iter_values(
            evaluations.iter().map(|e| e.index),
        )),
        Arc::new(UInt64Array::from_iter_values(
            evaluations.iter().map(|e| e.generation),
        )),
        Arc::new(Float64Array::from_iter(
            evaluations.iter().map(|e| e.robustness),
        )),
    ];
    for (field, column) in schema.fields().iter().zip(rows_batch.columns()) {
        fields.push(field.as_ref().clone());
        columns.push(column.clone());
    }
    for (d, dimension) in space.dimensions.iter().enumerate() {
        fields.push(Field::new(
            format!("point.{}", dimension.name),
            DataType::Float64,
            false,
        ));
        columns.push(Arc::new(Float64Array::from_iter_values(
            evaluations.iter().map(|e| e.point[d]),
        )));
    }
    let schema = Schema::new_with_metadata(fields, schema.metadata().clone());
    RecordBatch::try_new(Arc::new(schema), columns)
        .map_err(|e| format!("cannot build the evaluations table: {e}"))
}

/// The evaluation (its index, from 1) at which `sampler` first found a failure.
pub fn first_failure(evaluations: &[Evaluation], sampler: Sampler) -> Option<u64> {
    evaluations
        .iter()
        .filter(|e| e.sampler == sampler)
        .find(|e| e.robustness.is_some_and(|r| r < 0.0))
        .map(|e| e.index + 1)
}

/// The best robustness `sampler` had found after each of its evaluations (1, 2, …).
pub fn running_best(evaluations: &[Evaluation], sampler: Sampler) -> Vec<(u64, f64)> {
    let mut best = f64::INFINITY;
    evaluations
        .iter()
        .filter(|e| e.sampler == sampler)
        .map(|e| {
            if let Some(r) = e.robustness {
                best = best.min(r);
            }
            (e.index + 1, best)
        })
        .collect()
}

/// The span of `values` as (from, to); an angle parameter (`*_deg` over most of the circle)
/// as the shortest arc that holds them, which may wrap through 360°.
fn span(values: &mut [f64], circular: bool) -> (f64, f64) {
    values.sort_by(f64::total_cmp);
    let (first, last) = (values[0], values[values.len() - 1]);
    if !circular || values.len() < 2 {
        return (first, last);
    }
    let wrapped: Vec<f64> = values.iter().map(|v| v.rem_euclid(360.0)).collect();
    let mut sorted = wrapped.clone();
    sorted.sort_by(f64::total_cmp);
    // The arc is the circle less its widest gap between neighbours.
    let mut widest = (
        360.0 - sorted[sorted.len() - 1] + sorted[0],
        sorted.len() - 1,
    );
    for k in 0..sorted.len() - 1 {
        let gap = sorted[k + 1] - sorted[k];
        if gap > widest.0 {
            widest = (gap, k);
        }
    }
    let start = sorted[(widest.1 + 1) % sorted.len()];
    let end = sorted[widest.1];
    (start, end)
}

/// The region the failures (robustness < 0) lie in, in words: for each parameter whose
/// failing values cover less than 60 % of the range searched, where they lie.
pub fn failing_region(evaluations: &[Evaluation]) -> String {
    let failing: Vec<&Evaluation> = evaluations
        .iter()
        .filter(|e| e.robustness.is_some_and(|r| r < 0.0))
        .collect();
    if failing.is_empty() {
        return format!("No failure in {} evaluations.", evaluations.len());
    }
    let names: Vec<String> = failing[0]
        .row
        .parameters
        .iter()
        .map(|(name, _)| name.clone())
        .collect();
    let number = |value: &workcell_study::Value| match value {
        workcell_study::Value::Number(x) => Some(*x),
        workcell_study::Value::Integer(k) => Some(*k as f64),
        workcell_study::Value::Toml(_) => None,
    };
    let values_of = |set: &[&Evaluation], k: usize| -> Vec<f64> {
        set.iter()
            .filter_map(|e| e.row.parameters.get(k).and_then(|(_, v)| number(v)))
            .collect()
    };
    let all: Vec<&Evaluation> = evaluations.iter().collect();
    let mut clauses = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let (mut searched, mut failed) = (values_of(&all, k), values_of(&failing, k));
        if searched.is_empty() || failed.is_empty() {
            continue;
        }
        let (low, high) = span(&mut searched, false);
        // A parameter that does not vary (to rounding) says nothing of where failures lie.
        if high - low <= 1e-9 * (1.0 + low.abs().max(high.abs())) {
            continue;
        }
        let circular = name.ends_with("_deg") && high - low > 300.0;
        let (from, to) = span(&mut failed, circular);
        let width = if circular && to < from {
            to + 360.0 - from
        } else {
            to - from
        };
        let range = if circular { 360.0 } else { high - low };
        if width < 0.6 * range {
            clauses.push(format!(
                "`{name}` {} to {} (searched {} to {})",
                short(from),
                short(to),
                short(low),
                short(high)
            ));
        }
    }
    let head = format!(
        "{} of {} evaluations fail",
        failing.len(),
        evaluations.len()
    );
    if clauses.is_empty() {
        format!("{head}, spread over most of every parameter's range.")
    } else {
        format!("{head}, with {}.", clauses.join(", "))
    }
}

/// A number shown with three significant figures or so.
fn short(x: f64) -> String {
    if x.abs() >= 100.0 {
        format!("{x:.0}")
    } else if x.abs() >= 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.3}")
    }
}

/// Plots the best robustness found against the evaluations spent, per sampler, to `path`.
pub fn plot_progress(
    path: &Path,
    title: &str,
    series: &[(&str, Vec<(u64, f64)>)],
) -> Result<(), String> {
    use plotters::prelude::*;
    crate::report::register_font()?;
    let values: Vec<f64> = series
        .iter()
        .flat_map(|(_, s)| s.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .collect();
    if values.is_empty() {
        return Ok(());
    }
    let (low, high) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let pad = ((high - low) * 0.05).max(1e-3);
    let (low, high) = (low.min(0.0) - pad, high.max(0.0) + pad);
    let count = series
        .iter()
        .map(|(_, s)| s.len() as u64)
        .max()
        .unwrap_or(1);
    let fail = |e: &dyn std::fmt::Display| format!("cannot draw {}: {e}", path.display());
    let area = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    area.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut chart = ChartBuilder::on(&area)
        .caption(title, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(0u64..count + 1, low..high)
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("evaluations")
        .y_desc("best robustness so far")
        .draw()
        .map_err(|e| fail(&e))?;
    chart
        .draw_series(LineSeries::new(
            [(0, 0.0), (count + 1, 0.0)],
            BLACK.mix(0.4),
        ))
        .map_err(|e| fail(&e))?;
    for (k, (name, points)) in series.iter().enumerate() {
        let style = Palette99::pick(k).to_rgba().stroke_width(2);
        let finite: Vec<(u64, f64)> = points.iter().copied().filter(|p| p.1.is_finite()).collect();
        chart
            .draw_series(LineSeries::new(finite, style))
            .map_err(|e| fail(&e))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| fail(&e))?;
    area.present().map_err(|e| fail(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_arc_of_angles_may_wrap_through_zero() {
        assert_eq!(span(&mut [350.0, 10.0, 5.0, 355.0], true), (350.0, 10.0));
        assert_eq!(span(&mut [150.0, 200.0, 170.0], true), (150.0, 200.0));
        assert_eq!(span(&mut [3.0, 1.0, 2.0], false), (1.0, 3.0));
    }
}
