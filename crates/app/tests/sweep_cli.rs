//! `workcell sweep` as a user runs it: shards that add up to the whole sweep, a sweep that
//! resumes, a Slurm task's shard, and bad input refused.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::workcell;
use workcell_app::studies::table;

/// A short walk-in family: a worker from any direction, close and fast enough to meet the
/// arm within the 1.5 s each run lasts.
fn family(name: &str) -> PathBuf {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/s018_walk_in.toml");
    common::scene_file(
        name,
        &format!(
            "[family]\nname = \"short_walk_in\"\nbase = {base:?}\nseed = 5\nruns = 4\n\n\
             [[vary]]\nkey = \"scene.duration\"\nchoice = [1.5]\n\n\
             [[approach]]\nkind = \"walk_in\"\nperson = \"worker\"\nstart_distance = [1.6, 2.0]\n\
             closest = [0.5, 0.9]\nspeed = [1.5, 2.0]\nstart = 0.0\n\n\
             [[method]]\nname = \"supervised\"\nset = [\"ssm.enabled=true\"]\n\n\
             [[method]]\nname = \"unsupervised\"\nset = [\"ssm.enabled=false\"]\n",
            base = base.display().to_string()
        ),
    )
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("workcell-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Every row of the parts in `dir`, each as its cells' text (the wall-clock columns left
/// out), sorted by run and method.
fn rows(dir: &Path) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    let mut parts: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("the output folder lists")
        .map(|e| e.expect("an entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
        .collect();
    parts.sort();
    for part in parts {
        for batch in table::read_batches(&part).expect("a part reads") {
            rows.extend(common::cells(&batch));
        }
    }
    rows.sort();
    rows
}

fn sweep_into(family: &Path, out: &Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "sweep",
        family.to_str().expect("a UTF-8 path"),
        "--out",
        out.to_str().expect("a UTF-8 path"),
    ];
    args.extend_from_slice(extra);
    workcell(&args)
}

#[test]
fn shards_run_as_separate_processes_add_up_to_the_whole_sweep() {
    let family = family("shards");
    let whole = out_dir("whole");
    let (code, stdout, stderr) = sweep_into(&family, &whole, &[]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("8 rows"), "{stdout}");
    let whole_rows = rows(&whole);
    assert_eq!(whole_rows.len(), 8);
    // Every draw under both methods, with its parameters and figures.
    assert!(
        whole_rows
            .iter()
            .all(|r| r.iter().any(|c| c.starts_with("worker.angle_deg=")))
    );
    let sharded = out_dir("sharded");
    for shard in ["0/3", "1/3", "2/3"] {
        let (code, stdout, stderr) = sweep_into(&family, &sharded, &["--shard", shard]);
        assert_eq!(code, 0, "shard {shard}: {stdout}{stderr}");
    }
    assert_eq!(
        rows(&sharded),
        whole_rows,
        "the shards' rows differ from the whole sweep's"
    );
    // A Slurm array task finds its shard in the environment.
    let slurm = out_dir("slurm");
    let output = Command::new(env!("CARGO_BIN_EXE_workcell"))
        .args([
            "sweep",
            family.to_str().unwrap(),
            "--out",
            slurm.to_str().unwrap(),
        ])
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "3")
        .output()
        .expect("run workcell");
    assert!(output.status.success(), "{output:?}");
    assert!(
        slurm
            .join("short_walk_in.shard-1-of-3.part-00000.parquet")
            .exists()
    );
    let task_rows = rows(&slurm);
    let runs: Vec<&String> = task_rows.iter().map(|r| &r[0]).collect();
    assert_eq!(
        runs,
        ["run=1", "run=1"],
        "shard 1 of 3 holds draw 1 of 0..4"
    );
}

#[test]
fn a_resumed_sweep_holds_the_rows_of_one_that_ran_through() {
    let family = family("resume");
    let through = out_dir("through");
    assert_eq!(sweep_into(&family, &through, &[]).0, 0);
    // Stopped after two draws, then continued over all four.
    let resumed = out_dir("resumed");
    assert_eq!(sweep_into(&family, &resumed, &["--runs", "2"]).0, 0);
    let (code, _, stderr) = sweep_into(&family, &resumed, &[]);
    assert_eq!(code, 2, "a folder with rows needs --resume");
    assert!(stderr.contains("--resume"), "{stderr}");
    let (code, stdout, stderr) = sweep_into(&family, &resumed, &["--resume"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stderr.contains("4 rows to run (4 done)"), "{stderr}");
    assert_eq!(rows(&resumed), rows(&through));
}

#[test]
fn a_sweep_killed_mid_run_resumes_to_the_rows_of_one_that_ran_through() {
    let family = family("killed");
    let through = out_dir("killed-through");
    assert_eq!(sweep_into(&family, &through, &[]).0, 0);
    let killed = out_dir("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_workcell"))
        .args(["sweep", "--jobs", "1", "--part-rows", "1", "--out"])
        .arg(&killed)
        .arg(&family)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("workcell starts");
    // SIGKILL as soon as two parts are on disk: no chance to finish or clean up.
    let stem = "short_walk_in.shard-0-of-1";
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(300);
    while table::parts(&killed, stem).map_or(0, |p| p.len()) < 2 {
        assert!(std::time::Instant::now() < deadline, "no parts written");
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended first");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().expect("the sweep is killed");
    child.wait().unwrap();
    let left = rows(&killed).len();
    assert!(
        (2..8).contains(&left),
        "{left} of 8 rows written before the kill"
    );
    let (code, stdout, stderr) = sweep_into(&family, &killed, &["--resume"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        stderr.contains(&format!("{} rows to run ({left} done)", 8 - left)),
        "{stderr}"
    );
    assert_eq!(rows(&killed), rows(&through));
}

#[test]
fn bad_sweeps_are_refused_with_the_reason() {
    let family = family("bad");
    let out = out_dir("bad");
    let broken = common::scene_file(
        "broken",
        &std::fs::read_to_string(&family)
            .unwrap()
            .replace("closest = [0.5, 0.9]", "closest = [0.5, 9.0]"),
    );
    let (code, _, stderr) = sweep_into(&broken, &out, &[]);
    assert_eq!(code, 2);
    assert!(stderr.contains("broken.toml:11:1"), "{stderr}");
    for (args, words) in [
        (vec!["--shard", "3/3"], "0 <= i < n"),
        (vec!["--shard", "one/3"], "not a whole number"),
        (vec!["--methods", "gentle"], "no method \"gentle\""),
    ] {
        let (code, _, stderr) = sweep_into(&family, &out, &args);
        assert_eq!(code, 2, "{args:?}");
        assert!(stderr.contains(words), "{args:?}: {stderr}");
    }
}

#[test]
fn a_report_sums_the_sweep_up_and_its_worst_scene_repeats_its_run_exactly() {
    let family = family("report");
    let out = out_dir("report");
    assert_eq!(sweep_into(&family, &out, &[]).0, 0);
    // The worker is the cell's only object: its distance is the run's smallest distance.
    for row in rows(&out) {
        let value = |name: &str| {
            let prefix = format!("{name}=");
            let cell = row.iter().find(|c| c.starts_with(&prefix)).expect(name);
            cell[prefix.len()..].to_string()
        };
        assert_eq!(value("min_person_distance_m"), value("min_distance_m"));
    }
    let (code, stdout, stderr) = workcell(&["report", out.to_str().unwrap(), "--worst", "1"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md is written");
    assert!(report.contains("## Family `short_walk_in`"), "{report}");
    for method in ["supervised", "unsupervised"] {
        assert!(
            report
                .lines()
                .any(|l| l.starts_with(&format!("| {method} | 4 | 0 | "))),
            "no row for {method}:\n{report}"
        );
    }
    // The plots: the distribution of the minimum distance, and it against each parameter
    // that varies (the approach's five).
    let cdf = out.join("plots/short_walk_in_min_distance_cdf.png");
    let png = std::fs::read(&cdf).expect("the CDF plot is written");
    assert_eq!(&png[1..4], b"PNG");
    assert!(report.contains("plots/short_walk_in_min_distance_cdf.png"));
    for parameter in ["angle_deg", "start_distance", "closest", "speed"] {
        let path = out.join(format!(
            "plots/short_walk_in_min_distance_vs_worker.{parameter}.png"
        ));
        assert!(path.exists(), "no plot against {parameter}");
    }
    // The closest supervised run, written out, runs to the same minimum distance.
    let families = workcell_app::studies::table::read_sweep(&out).expect("the sweep reads");
    let closest = families[0]
        .rows
        .iter()
        .filter(|r| r.method == "supervised")
        .filter_map(|r| r.min_distance_m)
        .fold(f64::INFINITY, f64::min);
    let scene = out.join("worst/short_walk_in_supervised_1.toml");
    let metrics = out.join("worst.json");
    let rerun = common::rerun_min_distance(&scene, &metrics);
    assert_eq!(rerun.to_bits(), closest.to_bits(), "{rerun} vs {closest}");
    // A folder without a sweep is refused.
    let empty = out_dir("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let (code, _, stderr) = workcell(&["report", empty.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(stderr.contains("no sweep parts"), "{stderr}");
}
