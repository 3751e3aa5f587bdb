//! What a search leaves behind: its evaluations as a table (a sweep row's columns and the
//! search's own), the best counterexamples as scene files, the progress plot and
//! `falsify.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use workcell_study::{Family, Method, Robustness, Sampler, Space};

use super::evaluate::Evaluation;
use super::parts::table;
use super::region::{failing_region, first_failure, running_best};
use super::request::{FalsifyDone, FalsifyRequest};
use crate::studies::table::write_table;
use crate::studies::{plot, write_file};

/// A finished search, to be written out.
pub(super) struct Searched<'a> {
    pub family: &'a Family,
    pub method: &'a Method,
    pub request: &'a FalsifyRequest,
    pub space: &'a Space,
    pub samplers: &'a [Sampler],
    pub evaluations: &'a [Evaluation],
    pub out: &'a Path,
    pub wall_s: f64,
    pub jobs: usize,
    /// A signal stopped the search early.
    pub stopped: bool,
}

impl Searched<'_> {
    /// Writes the table, the counterexamples, the plot and the report.
    pub fn write(&self) -> Result<FalsifyDone, String> {
        let (family, method, out) = (self.family, self.method, self.out);
        let table = table(family, self.space, self.evaluations)?;
        write_table(&out.join("evaluations.parquet"), &table)?;
        let exported = self.export_counterexamples()?;
        let series: Vec<(&str, Vec<(u64, f64)>)> = (self.samplers.iter())
            .map(|&s| (s.as_str(), running_best(self.evaluations, s)))
            .collect();
        plot::search_progress(
            &out.join("plots").join("progress.png"),
            &format!("{} / {}: best robustness found", family.name, method.name),
            &series,
        )?;
        let (text, summary) = self.report(&exported);
        let report = out.join("falsify.md");
        write_file(&report, &text)?;
        Ok(FalsifyDone {
            summary,
            report,
            stopped: self.stopped,
        })
    }

    /// `falsify.md`, and one summary line per sampler.
    fn report(&self, exported: &[(&Evaluation, PathBuf)]) -> (String, Vec<String>) {
        let (family, method, request) = (self.family, self.method, self.request);
        let dimensions = &self.space.dimensions;
        let mut text = format!(
            "# Falsification of `{}` on `{}`\n\n{}\n\nFamily file `{}`; robustness `{}` (negative is a \
             failure); {} runs per sampler in batches of {}, seed {}; {} dimensions searched: {}.\n\n\
             | sampler | runs | failures | first failure at run | best robustness | at run |\n\
             |---|---|---|---|---|---|\n",
            method.name,
            family.name,
            family.description,
            family.source.display(),
            family.robustness.as_str(),
            request.budget,
            request.batch,
            request.seed,
            dimensions.len(),
            (dimensions.iter())
                .map(|d| format!("`{}`", d.name))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let mut summary = Vec::new();
        for &sampler in self.samplers {
            let mine: Vec<&Evaluation> = (self.evaluations.iter())
                .filter(|e| e.sampler == sampler)
                .collect();
            let failures = (mine.iter())
                .filter(|e| e.robustness.is_some_and(|r| r < 0.0))
                .count();
            let first = first_failure(self.evaluations, sampler);
            let best = (mine.iter())
                .filter_map(|e| e.robustness.map(|r| (r, e.index + 1)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let shown = |x: Option<u64>| x.map_or("-".to_string(), |x| x.to_string());
            let _ = writeln!(
                text,
                "| {} | {} | {failures} | {} | {} | {} |",
                sampler.as_str(),
                mine.len(),
                shown(first),
                best.map_or("-".to_string(), |b| format!("{:.4}", b.0)),
                shown(best.map(|b| b.1)),
            );
            summary.push(format!(
                "{}: {failures} failures in {} runs, the first at run {}, best robustness {}",
                sampler.as_str(),
                mine.len(),
                shown(first),
                best.map_or("-".to_string(), |b| format!("{:.6} (run {})", b.0, b.1)),
            ));
        }
        let _ = write!(
            text,
            "\n![best robustness against runs](plots/progress.png)\n\n## Where it fails\n\n{}\n",
            failing_region(self.evaluations)
        );
        if !exported.is_empty() {
            text.push_str(
                "\n## Counterexamples\n\nOrdinary scene files: `workcell run` on one repeats its run \
                 exactly.\n\n| file | sampler | run | robustness |\n|---|---|---|---|\n",
            );
            for (evaluation, path) in exported {
                let shown = path.strip_prefix(self.out).unwrap_or(path).display();
                let _ = writeln!(
                    text,
                    "| `{shown}` | {} | {} | {:.6} |",
                    evaluation.sampler.as_str(),
                    evaluation.index + 1,
                    evaluation.robustness.unwrap_or(f64::NAN)
                );
            }
        }
        if self.stopped {
            let _ = write!(
                text,
                "\n**Stopped** after {} of {} runs: every finished batch is kept \
                 (`evaluations.part-*.parquet`); `workcell falsify … --resume` continues the \
                 search to the same end.\n",
                self.evaluations.len(),
                request.budget * self.samplers.len() as u64
            );
        }
        let _ = write!(
            text,
            "\n{} runs in {:.1} s on {} thread{}; table `evaluations.parquet`.\n",
            self.evaluations.len(),
            self.wall_s,
            self.jobs,
            if self.jobs == 1 { "" } else { "s" }
        );
        (text, summary)
    }

    /// Writes the lowest-robustness evaluations of the main sampler as scene files.
    fn export_counterexamples(&self) -> Result<Vec<(&Evaluation, PathBuf)>, String> {
        let (family, method, request) = (self.family, self.method, self.request);
        let mut candidates: Vec<&Evaluation> = (self.evaluations.iter())
            .filter(|e| e.sampler == request.sampler && e.robustness.is_some())
            .collect();
        candidates.sort_by(|a, b| {
            (a.robustness.unwrap_or(f64::INFINITY))
                .total_cmp(&b.robustness.unwrap_or(f64::INFINITY))
                .then(a.index.cmp(&b.index))
        });
        let kind = match family.robustness {
            Robustness::Auto => {
                "auto (the SSM margin with the supervisor on, else the minimum distance)"
            }
            other => other.as_str(),
        };
        let mut written = Vec::new();
        for (k, evaluation) in candidates.into_iter().take(request.best).enumerate() {
            let scene = family
                .scene_text_of(&evaluation.draw, method)
                .map_err(|e| e.to_string())?;
            let path = self.out.join("counterexamples").join(format!(
                "{}_{}_{}.toml",
                family.name,
                method.name,
                k + 1
            ));
            let header = format!(
                "# Counterexample {} of the scenario family \"{}\" ({}), method \"{}\": run {} of the\n\
                 # {} search (seed {}), robustness {} = {}. Written by `workcell falsify`;\n\
                 # `workcell run` on this file repeats that run exactly.\n\n",
                k + 1,
                family.name,
                family.source.display(),
                method.name,
                evaluation.index + 1,
                evaluation.sampler.as_str(),
                request.seed,
                kind,
                evaluation.robustness.unwrap_or(f64::NAN),
            );
            write_file(&path, &(header + &scene))?;
            written.push((evaluation, path));
        }
        Ok(written)
    }
}
