//! Reports of sweeps (docs/benchmarks.md, "Reports"): a folder's table parts read back and
//! summed up per family and method, with intervals, in `report.md` beside its plots, and
//! the worst draws written out as scene files.

mod summary;
mod worst;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::table::{FamilyRows, number, read_sweep};
use super::{plot, write_file};
use summary::{methods, summarise, write_family};
use worst::export_worst;

pub use summary::Summary;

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
        let worst = export_worst(family, request.worst, &worst_dir)?;
        if let Some(note) = &worst.note {
            eprintln!("warning: {note}");
            let _ = write!(text, "\n{note}\n");
        }
        let exported = worst.exported;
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
