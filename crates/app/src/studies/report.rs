//! Reports of sweeps (docs/benchmarks.md, "Reports"): a folder's table parts read back and
//! summed up per family and method, with intervals, in `report.md` beside its plots, and
//! the worst draws written out as scene files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use workcell_study::load_family;

use super::stats::{quantile, wilson};
use super::table::{FamilyRows, Row, number, read_sweep};
use super::{plot, write_file};

/// One family's and method's rows, summed up.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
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
    /// Sorted distances of the runs that had one ([`FamilyRows::closeness_m`]).
    pub min_distances: Vec<f64>,
    /// Sorted times of the first contact of the runs that touched.
    pub first_contacts: Vec<f64>,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
}

/// The methods of `family`'s rows, in name order.
fn methods(family: &FamilyRows) -> Vec<&str> {
    let mut methods: Vec<&str> = family.rows.iter().map(|r| r.method.as_str()).collect();
    methods.sort();
    methods.dedup();
    methods
}

/// A family's rows summed up per method, in name order.
pub fn summarise(family: &FamilyRows) -> Vec<Summary> {
    methods(family)
        .into_iter()
        .map(|method| {
            let rows: Vec<&Row> = family.rows.iter().filter(|r| r.method == method).collect();
            let count = |f: &dyn Fn(&Row) -> bool| rows.iter().filter(|r| f(r)).count() as u64;
            let mut min_distances: Vec<f64> =
                rows.iter().filter_map(|r| family.closeness_m(r)).collect();
            min_distances.sort_by(f64::total_cmp);
            let mut first_contacts: Vec<f64> =
                rows.iter().filter_map(|r| r.first_contact_s).collect();
            first_contacts.sort_by(f64::total_cmp);
            Summary {
                method: method.to_string(),
                runs: rows.len() as u64,
                errors: count(&|r| r.error.is_some()),
                failed: count(&Row::failed),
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

/// What to report on a sweep folder.
#[derive(Debug, Clone)]
pub struct ReportRequest {
    /// The folder a sweep wrote its parts to (shards may share it).
    pub dir: PathBuf,
    /// Where `report.md`, `plots/` and `worst/` go.
    pub out: PathBuf,
    /// How many of the worst draws of each family and method to write out as scenes.
    pub worst: usize,
}

/// Writes the report of a sweep folder: `report.md`, its plots, and the worst draws as
/// scenes. Returns the report's text.
pub fn report(request: &ReportRequest) -> Result<String, String> {
    let families = read_sweep(&request.dir)?;
    let out = &request.out;
    let (plots_dir, worst_dir) = (out.join("plots"), out.join("worst"));
    for dir in [&plots_dir, &worst_dir] {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let mut text = format!("# Sweep report: {}\n", request.dir.display());
    let shown = |path: &Path| path.strip_prefix(out).unwrap_or(path).display().to_string();
    for family in &families {
        write_family(&mut text, family, &summarise(family));
        let plots = plot::sweep_plots(
            &family.family,
            distance_axis(family),
            &plot_series(family),
            &plots_dir,
        )?;
        if !plots.is_empty() {
            text += "\n";
            for path in plots {
                let _ = writeln!(text, "![{}]({})", shown(&path), shown(&path));
            }
        }
        let exported = export_worst(family, request.worst, &worst_dir)?;
        if !exported.is_empty() {
            text += "\n### The worst draws, as scenes\n\n\
                     The runs that came closest (or touched), written out so that \
                     `workcell run <file>` repeats them exactly.\n\n\
                     | method | run | minimum distance (m) | contacts | scene |\n|---|---|---|---|---|\n";
            for (row, path) in exported {
                let distance = family
                    .closeness_m(row)
                    .map_or("-".to_string(), |d| format!("{d:.4}"));
                let _ = writeln!(
                    text,
                    "| {} | {} | {distance} | {} | `{}` |",
                    row.method,
                    row.run,
                    row.contacts,
                    shown(&path)
                );
            }
        }
    }
    write_file(&out.join("report.md"), &text)?;
    Ok(text)
}

/// What the distance axis of `family`'s plots measures.
fn distance_axis(family: &FamilyRows) -> &'static str {
    if family.to_people {
        "minimum robot–person distance (m)"
    } else {
        "minimum robot–object distance (m)"
    }
}

/// `family`'s runs with a distance, per method, for the plots.
fn plot_series(family: &FamilyRows) -> Vec<plot::Series<'_>> {
    methods(family)
        .into_iter()
        .map(|method| plot::Series {
            method,
            runs: (family.rows.iter())
                .filter(|r| r.method == method)
                .filter_map(|r| {
                    let numbers =
                        (r.parameters.iter()).filter_map(|(n, v)| Some((n.as_str(), number(v)?)));
                    Some((family.closeness_m(r)?, numbers.collect()))
                })
                .collect(),
        })
        .collect()
}

fn percent((low, high): (f64, f64)) -> String {
    format!("{:.1}–{:.1} %", low * 100.0, high * 100.0)
}

/// `k` of `n` as a rate with its Wilson 95 % interval.
fn rate(k: u64, n: u64) -> String {
    if n == 0 {
        return "-".to_string();
    }
    format!(
        "{k}/{n}, {:.1} % ({})",
        k as f64 / n as f64 * 100.0,
        percent(wilson(k, n))
    )
}

/// A family's section of the report: its table of rates and distances.
fn write_family(text: &mut String, family: &FamilyRows, summaries: &[Summary]) {
    let _ = write!(
        text,
        "\n## Family `{}`\n\n{}\n\n\
         Rates with their Wilson 95 % intervals; distances over the runs that had one, to \
         the nearest person where the runs have people, else to the nearest object.\n\n\
         | method | runs | errors | failed | touched | robot moved into a person | \
         SSM: time inside S_p | PFL over the limit | \
         minimum distance 5th pct / median (m) | first contact, median (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        family.family,
        family.family_file.display()
    );
    for s in summaries {
        let distance = match (
            quantile(&s.min_distances, 0.05),
            quantile(&s.min_distances, 0.5),
        ) {
            (Some(p5), Some(median)) => format!("{p5:.3} / {median:.3}"),
            _ => "-".to_string(),
        };
        let contact =
            quantile(&s.first_contacts, 0.5).map_or("-".to_string(), |t| format!("{t:.2}"));
        let _ = writeln!(
            text,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {distance} | {contact} |",
            s.method,
            s.runs,
            s.errors,
            rate(s.failed, s.runs),
            rate(s.touched, s.runs),
            s.robot_touched.map_or("-".to_string(), |k| rate(k, s.runs)),
            rate(s.ssm_violated, s.ssm_judged),
            rate(s.pfl_failed, s.runs),
        );
    }
    let runs: u64 = summaries.iter().map(|s| s.runs).sum();
    let simulated: f64 = summaries.iter().map(|s| s.sim_time_s).sum();
    let wall: f64 = summaries.iter().map(|s| s.wall_time_s).sum();
    let _ = writeln!(
        text,
        "\n{runs} runs, {simulated:.0} simulated s in {wall:.0} s of run time ({:.1}× real \
         time per run; a sweep runs several at once)",
        simulated / wall.max(1e-9)
    );
}

/// Writes the `n` worst runs of each method of `family` as scene files in `dir`: those that
/// errored are left out, the rest ordered by their distance.
fn export_worst<'r>(
    family: &'r FamilyRows,
    n: usize,
    dir: &Path,
) -> Result<Vec<(&'r Row, PathBuf)>, String> {
    if n == 0 {
        return Ok(Vec::new());
    }
    let file = &family.family_file;
    let loaded = load_family(file).map_err(|e| {
        format!("cannot rebuild the worst draws: the family file no longer loads:\n{e}")
    })?;
    let name = &family.family;
    let mut exported = Vec::new();
    for method_name in methods(family) {
        let Some(method) = loaded.method(method_name) else {
            return Err(format!(
                "{}: the family has no method \"{method_name}\" any more",
                file.display()
            ));
        };
        let mut candidates: Vec<(&Row, f64)> = (family.rows.iter())
            .filter(|r| r.method == method_name && r.error.is_none())
            .filter_map(|r| Some((r, family.closeness_m(r)?)))
            .collect();
        candidates.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.run.cmp(&b.0.run)));
        for (k, (row, distance)) in candidates.into_iter().take(n).enumerate() {
            let scene = loaded
                .scene_text(row.run, method)
                .map_err(|e| e.to_string())?;
            let path = dir.join(format!("{name}_{method_name}_{}.toml", k + 1));
            let header = format!(
                "# Draw {} of the scenario family \"{name}\" ({}), method \"{method_name}\":\n\
                 # minimum distance {distance} m, {} contacts in its sweep. Written by `workcell report`;\n\
                 # it loads to the scene the sweep ran, so `workcell run` on this file repeats it.\n\n",
                row.run,
                file.display(),
                row.contacts,
            );
            write_file(&path, &(header + &scene))?;
            exported.push((row, path));
        }
    }
    Ok(exported)
}
