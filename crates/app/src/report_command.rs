//! `workcell report`: a sweep folder's rows summed up per family and method in `report.md`,
//! and the worst draws written out as scene files (docs/benchmarks.md, "Reports").

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use workcell_app::report::{Summary, SweepRow, plot, quantile, read_sweep, summarise, wilson};
use workcell_study::load_family;

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The folder a sweep wrote its Parquet parts to (shards may share it).
    pub dir: PathBuf,
    /// Where `report.md` and `worst/` go (default: the sweep's folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// How many of the worst draws of each family and method to write out as scenes.
    #[arg(long, default_value_t = 3)]
    pub worst: usize,
}

pub fn run(args: &ReportArgs) -> Result<(), String> {
    let rows = read_sweep(&args.dir)?;
    let out = args.out.clone().unwrap_or_else(|| args.dir.clone());
    let worst_dir = out.join("worst");
    std::fs::create_dir_all(&worst_dir)
        .map_err(|e| format!("cannot create {}: {e}", worst_dir.display()))?;
    let summaries = summarise(&rows);
    let mut text = format!("# Sweep report: {}\n", args.dir.display());
    let mut families: Vec<(&str, &Path)> = rows
        .iter()
        .map(|r| (r.family.as_str(), r.family_file.as_path()))
        .collect();
    families.sort();
    families.dedup();
    for (family, file) in families {
        let mine: Vec<&Summary> = summaries.iter().filter(|s| s.family == family).collect();
        write_family(&mut text, family, file, &mine);
        let plots_dir = out.join("plots");
        std::fs::create_dir_all(&plots_dir)
            .map_err(|e| format!("cannot create {}: {e}", plots_dir.display()))?;
        let plots = plot(&rows, family, &plots_dir)?;
        if !plots.is_empty() {
            text += "\n";
            for path in plots {
                let shown = path
                    .strip_prefix(&out)
                    .unwrap_or(&path)
                    .display()
                    .to_string();
                let _ = writeln!(text, "![{shown}]({shown})");
            }
        }
        let exported = export_worst(&rows, family, file, args.worst, &worst_dir)?;
        if !exported.is_empty() {
            text += "\n### The worst draws, as scenes\n\n\
                     The runs that came closest (or touched), written out so that \
                     `workcell run <file>` repeats them exactly.\n\n\
                     | method | run | minimum distance (m) | contacts | scene |\n|---|---|---|---|---|\n";
            for (row, path) in exported {
                let distance = row
                    .closeness_m()
                    .map_or("-".to_string(), |d| format!("{d:.4}"));
                let shown = path
                    .strip_prefix(&out)
                    .unwrap_or(&path)
                    .display()
                    .to_string();
                let _ = writeln!(
                    text,
                    "| {} | {} | {distance} | {} | `{shown}` |",
                    row.method, row.run, row.contacts
                );
            }
        }
    }
    let report = out.join("report.md");
    std::fs::write(&report, &text)
        .map_err(|e| format!("cannot write {}: {e}", report.display()))?;
    println!("{text}");
    eprintln!("report written to {}", report.display());
    Ok(())
}

fn percent((low, high): (f64, f64)) -> String {
    format!("{:.1}–{:.1} %", low * 100.0, high * 100.0)
}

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

fn write_family(text: &mut String, family: &str, file: &Path, summaries: &[&Summary]) {
    let _ = write!(
        text,
        "\n## Family `{family}`\n\n{}\n\n\
         Rates with their Wilson 95 % intervals; distances over the runs that had one, to \
         the nearest person where the runs have people, else to the nearest object.\n\n\
         | method | runs | errors | failed | touched | robot moved into a person | \
         SSM: time inside S_p | PFL over the limit | \
         minimum distance 5th pct / median (m) | first contact, median (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        file.display()
    );
    let mut runs = 0;
    let (mut simulated, mut wall) = (0.0, 0.0);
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
        runs += s.runs;
        simulated += s.sim_time_s;
        wall += s.wall_time_s;
    }
    let _ = writeln!(
        text,
        "\n{runs} runs, {simulated:.0} simulated s in {wall:.0} s of run time ({:.1}× real \
         time per run; a sweep runs several at once)",
        simulated / wall.max(1e-9)
    );
}

/// Writes the `n` worst runs of each method of `family` as scene files in `dir`: those that
/// errored are left out, the rest ordered by their minimum distance.
fn export_worst<'r>(
    rows: &'r [SweepRow],
    family_name: &str,
    file: &Path,
    n: usize,
    dir: &Path,
) -> Result<Vec<(&'r SweepRow, PathBuf)>, String> {
    if n == 0 {
        return Ok(Vec::new());
    }
    let family = load_family(file).map_err(|e| {
        format!("cannot rebuild the worst draws: the family file no longer loads:\n{e}")
    })?;
    let mut methods: Vec<&str> = rows
        .iter()
        .filter(|r| r.family == family_name)
        .map(|r| r.method.as_str())
        .collect();
    methods.sort();
    methods.dedup();
    let mut exported = Vec::new();
    for method_name in methods {
        let Some(method) = family.method(method_name) else {
            return Err(format!(
                "{}: the family has no method \"{method_name}\" any more",
                file.display()
            ));
        };
        let mut candidates: Vec<&SweepRow> = rows
            .iter()
            .filter(|r| r.family == family_name && r.method == method_name && r.error.is_none())
            .filter(|r| r.closeness_m().is_some())
            .collect();
        candidates.sort_by(|a, b| {
            a.closeness_m()
                .unwrap_or(f64::INFINITY)
                .total_cmp(&b.closeness_m().unwrap_or(f64::INFINITY))
                .then(a.run.cmp(&b.run))
        });
        for (k, row) in candidates.into_iter().take(n).enumerate() {
            let scene = family
                .scene_text(row.run, method)
                .map_err(|e| e.to_string())?;
            let path = dir.join(format!("{family_name}_{method_name}_{}.toml", k + 1));
            let header = format!(
                "# Draw {} of the scenario family \"{family_name}\" ({}), method \"{method_name}\":\n\
                 # minimum distance {} m, {} contacts in its sweep. Written by `workcell report`;\n\
                 # it loads to the scene the sweep ran, so `workcell run` on this file repeats it.\n\n",
                row.run,
                file.display(),
                row.closeness_m().map_or("-".to_string(), |d| d.to_string()),
                row.contacts,
            );
            std::fs::write(&path, header + &scene)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            exported.push((row, path));
        }
    }
    Ok(exported)
}
