//! Reports of sweeps (docs/benchmarks.md, "Reports"): the rows of a folder's Parquet parts,
//! summed up per family and method, with intervals.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type, UInt64Type};
use arrow_array::{Array, RecordBatch};

use crate::sweep::{FAMILY_FILE, FAMILY_NAME, read_batches};

/// What a report needs of one row of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// The family file the sweep ran, and the family's name.
    pub family_file: PathBuf,
    pub family: String,
    pub run: u64,
    pub method: String,
    pub error: Option<String>,
    pub failed: bool,
    pub min_distance_m: Option<f64>,
    /// The smallest robot–person distance (`None` without people, or in a table from
    /// before the column).
    pub min_person_distance_m: Option<f64>,
    /// The family's runs are measured by their distance to people: every row of the
    /// family with a distance also has one to a person ([`read_sweep`] sets it).
    pub measured_to_people: bool,
    pub contacts: u64,
    pub first_contact_s: Option<f64>,
    pub pfl_failures: u64,
    /// Contacts with people the robot moved into (`None` in a table from before the column).
    pub robot_contacts: Option<u64>,
    pub ssm_violation_s: Option<f64>,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    /// The draw's numeric parameters (quantities, whole or not, and approaches), by column
    /// name.
    pub parameters: Vec<(String, f64)>,
}

impl SweepRow {
    /// The distance a report measures the run by: to the nearest person where the
    /// family's runs have people (a fixture beside the robot, such as its pedestal, does
    /// not hold it down), else to the nearest object; the same for every row of a family.
    pub fn closeness_m(&self) -> Option<f64> {
        if self.measured_to_people {
            self.min_person_distance_m
        } else {
            self.min_distance_m
        }
    }
}

/// Every row of the sweep parts (`*.parquet`) in `dir`.
pub fn read_sweep(dir: &Path) -> Result<Vec<SweepRow>, String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    let mut parts: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
        .collect();
    parts.sort();
    if parts.is_empty() {
        return Err(format!(
            "{} holds no sweep parts (*.parquet)",
            dir.display()
        ));
    }
    let mut rows: Vec<SweepRow> = Vec::new();
    for part in parts {
        for batch in read_batches(&part)? {
            rows.extend(rows_of(&batch).map_err(|why| format!("{}: {why}", part.display()))?);
        }
    }
    // Per family: to people only if every run with a distance has one to a person (parts
    // from before the column, or draws without people, keep the family on objects).
    let families: BTreeMap<String, bool> = rows.iter().fold(BTreeMap::new(), |mut m, r| {
        let to_people = r.min_distance_m.is_none() || r.min_person_distance_m.is_some();
        *m.entry(r.family.clone()).or_insert(true) &= to_people;
        m
    });
    for row in &mut rows {
        row.measured_to_people = families[&row.family];
    }
    Ok(rows)
}

/// The rows of one batch of a sweep table.
pub(crate) fn rows_of(batch: &RecordBatch) -> Result<Vec<SweepRow>, String> {
    let schema = batch.schema();
    let meta = |key: &str| {
        schema
            .metadata()
            .get(key)
            .cloned()
            .ok_or_else(|| format!("not a sweep table (no {key})"))
    };
    let (family_file, family) = (PathBuf::from(meta(FAMILY_FILE)?), meta(FAMILY_NAME)?);
    let column = |name: &str| {
        batch
            .column_by_name(name)
            .ok_or_else(|| format!("no `{name}` column"))
    };
    let floats = |name: &str| -> Result<Vec<Option<f64>>, String> {
        let c = column(name)?;
        let values = c
            .as_primitive_opt::<Float64Type>()
            .ok_or_else(|| format!("`{name}` is not a float column"))?;
        Ok((0..c.len())
            .map(|i| (!c.is_null(i)).then(|| values.value(i)))
            .collect())
    };
    let counts = |name: &str| -> Result<Vec<u64>, String> {
        let c = column(name)?;
        let values = c
            .as_primitive_opt::<UInt64Type>()
            .ok_or_else(|| format!("`{name}` is not a count column"))?;
        Ok((0..c.len())
            .map(|i| if c.is_null(i) { 0 } else { values.value(i) })
            .collect())
    };
    let texts = |name: &str| -> Result<Vec<Option<String>>, String> {
        let c = column(name)?;
        let values = c
            .as_string_opt::<i32>()
            .ok_or_else(|| format!("`{name}` is not a text column"))?;
        Ok((0..c.len())
            .map(|i| (!c.is_null(i)).then(|| values.value(i).to_string()))
            .collect())
    };
    let failed = column("failed")?
        .as_boolean_opt()
        .ok_or("`failed` is not a boolean column")?
        .clone();
    let (runs, methods, errors) = (counts("run")?, texts("method")?, texts("error")?);
    let (distances, first_contacts) = (floats("min_distance_m")?, floats("first_contact_s")?);
    // A table from before the column has none; one that has it must hold floats.
    let person_distances = match batch.column_by_name("min_person_distance_m") {
        Some(_) => Some(floats("min_person_distance_m")?),
        None => None,
    };
    let (contacts, pfl) = (counts("contacts")?, counts("pfl_failures")?);
    let robot_contacts = counts("robot_contacts").ok();
    let (ssm, sim, wall) = (
        floats("ssm_violation_s")?,
        floats("sim_time_s")?,
        floats("wall_time_s")?,
    );
    // The parameters are the numeric columns between `seed` and `error`.
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    let first = names.iter().position(|n| *n == "seed").map_or(0, |i| i + 1);
    let end = names.iter().position(|n| *n == "error").unwrap_or(first);
    let mut parameters: Vec<(String, Vec<Option<f64>>)> = Vec::new();
    for name in &names[first..end] {
        let whole = column(name)?.as_primitive_opt::<Int64Type>().map(|values| {
            (0..values.len())
                .map(|i| (!values.is_null(i)).then(|| values.value(i) as f64))
                .collect()
        });
        if let Some(values) = floats(name).ok().or(whole) {
            parameters.push((name.to_string(), values));
        }
    }
    Ok((0..batch.num_rows())
        .map(|i| SweepRow {
            family_file: family_file.clone(),
            family: family.clone(),
            run: runs[i],
            method: methods[i].clone().unwrap_or_default(),
            error: errors[i].clone(),
            failed: failed.value(i),
            min_distance_m: distances[i],
            min_person_distance_m: person_distances.as_ref().and_then(|d| d[i]),
            measured_to_people: false,
            contacts: contacts[i],
            first_contact_s: first_contacts[i],
            pfl_failures: pfl[i],
            robot_contacts: robot_contacts.as_ref().map(|c| c[i]),
            ssm_violation_s: ssm[i],
            sim_time_s: sim[i].unwrap_or(0.0),
            wall_time_s: wall[i].unwrap_or(0.0),
            parameters: parameters
                .iter()
                .filter_map(|(name, values)| values[i].map(|v| (name.clone(), v)))
                .collect(),
        })
        .collect())
}

/// Draws the report's plots of `family`'s rows as PNG files in `dir`: the distribution of
/// the minimum distance per method (its empirical CDF), and the minimum distance against
/// each numeric parameter of the draws, per method. Returns the files written.
pub fn plot(rows: &[SweepRow], family: &str, dir: &Path) -> Result<Vec<PathBuf>, String> {
    use plotters::prelude::*;
    register_font()?;
    let rows: Vec<&SweepRow> = rows.iter().filter(|r| r.family == family).collect();
    let mut methods: Vec<&str> = rows.iter().map(|r| r.method.as_str()).collect();
    methods.sort();
    methods.dedup();
    let colour = |k: usize| Palette99::pick(k).to_rgba();
    let distances: Vec<f64> = rows.iter().filter_map(|r| r.closeness_m()).collect();
    if distances.is_empty() {
        return Ok(Vec::new());
    }
    let axis = if rows.iter().any(|r| r.measured_to_people) {
        "minimum robot–person distance (m)"
    } else {
        "minimum robot–object distance (m)"
    };
    let (low, high) = distances
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &d| {
            (l.min(d), h.max(d))
        });
    let pad = ((high - low) * 0.05).max(1e-3);
    let (low, high) = (low.min(0.0) - pad, high + pad);
    let fail = |e: &dyn std::fmt::Display| format!("cannot draw the {family} plots: {e}");
    let mut written = Vec::new();

    let path = dir.join(format!("{family}_min_distance_cdf.png"));
    {
        let area = BitMapBackend::new(&path, (900, 600)).into_drawing_area();
        area.fill(&WHITE).map_err(|e| fail(&e))?;
        let mut chart = ChartBuilder::on(&area)
            .caption(
                format!("{family}: minimum distance per run"),
                ("sans-serif", 24),
            )
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(low..high, 0.0..1.0)
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc(axis)
            .y_desc("fraction of runs at most this close")
            .draw()
            .map_err(|e| fail(&e))?;
        for (k, method) in methods.iter().enumerate() {
            let mut mine: Vec<f64> = rows
                .iter()
                .filter(|r| r.method == *method)
                .filter_map(|r| r.closeness_m())
                .collect();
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
                .map_err(|e| fail(&e))?
                .label(*method)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|e| fail(&e))?;
        area.present().map_err(|e| fail(&e))?;
    }
    written.push(path);

    let mut names: Vec<&str> = rows
        .iter()
        .flat_map(|r| r.parameters.iter().map(|(n, _)| n.as_str()))
        .collect();
    names.sort();
    names.dedup();
    for name in names {
        let points = |method: &str| -> Vec<(f64, f64)> {
            rows.iter()
                .filter(|r| r.method == method)
                .filter_map(|r| {
                    let x = r.parameters.iter().find(|(n, _)| n == name)?.1;
                    Some((x, r.closeness_m()?))
                })
                .collect()
        };
        let xs: Vec<f64> = methods
            .iter()
            .flat_map(|m| points(m))
            .map(|p| p.0)
            .collect();
        let (x0, x1) = xs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
            continue; // a parameter that does not vary
        }
        let path = dir.join(format!(
            "{family}_min_distance_vs_{}.png",
            name.replace(['/', ' '], "_")
        ));
        {
            let area = BitMapBackend::new(&path, (900, 600)).into_drawing_area();
            area.fill(&WHITE).map_err(|e| fail(&e))?;
            let span = (x1 - x0) * 0.03;
            let mut chart = ChartBuilder::on(&area)
                .caption(
                    format!("{family}: minimum distance against {name}"),
                    ("sans-serif", 24),
                )
                .margin(16)
                .x_label_area_size(48)
                .y_label_area_size(64)
                .build_cartesian_2d((x0 - span)..(x1 + span), low..high)
                .map_err(|e| fail(&e))?;
            chart
                .configure_mesh()
                .x_desc(name)
                .y_desc(axis)
                .draw()
                .map_err(|e| fail(&e))?;
            // Contact: below zero.
            chart
                .draw_series(LineSeries::new(
                    [(x0 - span, 0.0), (x1 + span, 0.0)],
                    BLACK.mix(0.4),
                ))
                .map_err(|e| fail(&e))?;
            for (k, method) in methods.iter().enumerate() {
                let style = colour(k).filled();
                chart
                    .draw_series(points(method).into_iter().map(|p| Circle::new(p, 4, style)))
                    .map_err(|e| fail(&e))?
                    .label(*method)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, style));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| fail(&e))?;
            area.present().map_err(|e| fail(&e))?;
        }
        written.push(path);
    }
    Ok(written)
}

/// The font the plots' text is set in, bundled (assets/fonts), so that no system font is
/// needed.
pub(crate) fn register_font() -> Result<(), String> {
    static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT)
            .is_ok()
    });
    ok.then_some(())
        .ok_or_else(|| "the bundled plot font does not load".to_string())
}

/// The Wilson score interval at 95 % for `k` successes in `n` trials.
pub fn wilson(k: u64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    const Z: f64 = 1.959_963_984_540_054;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let denominator = 1.0 + Z * Z / n;
    let centre = (p + Z * Z / (2.0 * n)) / denominator;
    let half = Z * (p * (1.0 - p) / n + Z * Z / (4.0 * n * n)).sqrt() / denominator;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The `q` quantile (0..1) of sorted `values`, interpolated between ranks.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let position = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (low, high) = (position.floor() as usize, position.ceil() as usize);
    let t = position - low as f64;
    Some(sorted[low] + (sorted[high] - sorted[low]) * t)
}

/// One family's and method's rows, summed up.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub family: String,
    pub method: String,
    pub runs: u64,
    pub errors: u64,
    pub failed: u64,
    /// Runs with at least one contact, and those in which the robot moved into a person
    /// (`None` when a row does not tell).
    pub touched: u64,
    pub robot_touched: Option<u64>,
    /// Runs judged for SSM (with people), and those with time inside S_p.
    pub ssm_judged: u64,
    pub ssm_violated: u64,
    /// Runs with a contact over its PFL limit.
    pub pfl_failed: u64,
    /// Sorted minimum distances of the runs that had one.
    pub min_distances: Vec<f64>,
    /// Sorted times of the first contact of the runs that touched.
    pub first_contacts: Vec<f64>,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
}

/// The rows summed up per (family, method), in name order.
pub fn summarise(rows: &[SweepRow]) -> Vec<Summary> {
    let mut groups: BTreeMap<(String, String), Vec<&SweepRow>> = BTreeMap::new();
    for row in rows {
        groups
            .entry((row.family.clone(), row.method.clone()))
            .or_default()
            .push(row);
    }
    groups
        .into_iter()
        .map(|((family, method), rows)| {
            let count = |f: &dyn Fn(&SweepRow) -> bool| rows.iter().filter(|r| f(r)).count() as u64;
            let mut min_distances: Vec<f64> = rows.iter().filter_map(|r| r.closeness_m()).collect();
            min_distances.sort_by(f64::total_cmp);
            let mut first_contacts: Vec<f64> =
                rows.iter().filter_map(|r| r.first_contact_s).collect();
            first_contacts.sort_by(f64::total_cmp);
            Summary {
                family,
                method,
                runs: rows.len() as u64,
                errors: count(&|r| r.error.is_some()),
                failed: count(&|r| r.failed),
                touched: count(&|r| r.contacts > 0),
                robot_touched: rows
                    .iter()
                    .map(|r| r.robot_contacts.map(|c| u64::from(c > 0)))
                    .sum(),
                ssm_judged: count(&|r| r.ssm_violation_s.is_some()),
                ssm_violated: count(&|r| r.ssm_violation_s.is_some_and(|v| v > 0.0)),
                pfl_failed: count(&|r| r.pfl_failures > 0),
                min_distances,
                first_contacts,
                sim_time_s: rows.iter().map(|r| r.sim_time_s).sum(),
                wall_time_s: rows.iter().map(|r| r.wall_time_s).sum(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_intervals_match_published_values() {
        // Newcombe (1998), table I: 95 % Wilson intervals.
        for (k, n, low, high) in [
            (0, 10, 0.0, 0.2775),
            (1, 20, 0.0089, 0.2361),
            (5, 10, 0.2366, 0.7634),
            (81, 263, 0.2553, 0.3662),
        ] {
            let (l, h) = wilson(k, n);
            assert!(
                (l - low).abs() < 5e-5 && (h - high).abs() < 5e-5,
                "{k}/{n}: {l} {h}"
            );
        }
        assert_eq!(wilson(0, 0), (0.0, 1.0));
    }

    #[test]
    fn quantiles_interpolate_between_ranks() {
        let values = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&values, 0.5), Some(2.5));
        assert_eq!(quantile(&values, 0.0), Some(1.0));
        assert_eq!(quantile(&values, 1.0), Some(4.0));
        assert!((quantile(&values, 0.05).unwrap() - 1.15).abs() < 1e-12);
        assert_eq!(quantile(&[], 0.5), None);
    }
}
