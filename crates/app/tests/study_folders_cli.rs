//! The study folder as a database (docs/robustness.md, "The sweep folder"): what belongs
//! together, what `--resume` and `report` refuse, and what a stopped `falsify` leaves.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::workcell;
use workcell_app::studies::table;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("workcell-folders-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A short walk-in family in `dir` (named `walk`, seed `seed`) over its own copy of the
/// walk-in scene, 0.3 s long.
fn family(dir: &Path, seed: u64) -> PathBuf {
    let base = dir.join("base.toml");
    if !base.exists() {
        let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/s018_walk_in.toml");
        std::fs::copy(scene, &base).unwrap();
    }
    let path = dir.join("fam.toml");
    std::fs::write(
        &path,
        format!(
            "[family]\nname = \"walk\"\nbase = \"base.toml\"\nseed = {seed}\nruns = 4\n\n\
             [robustness]\nkind = \"min_distance\"\n\n\
             [[vary]]\nkey = \"scene.duration\"\nchoice = [0.3]\n\n\
             [[approach]]\nkind = \"walk_in\"\nperson = \"worker\"\nstart_distance = [1.0, 1.5]\n\
             closest = [0.5, 0.9]\nspeed = [1.5, 2.0]\nstart = 0.0\n\n\
             [[method]]\nname = \"on\"\nset = [\"ssm.enabled=true\"]\n\n\
             [[method]]\nname = \"off\"\nset = [\"ssm.enabled=false\"]\n"
        ),
    )
    .unwrap();
    path
}

fn sweep(fam: &Path, out: &Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "sweep",
        fam.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    workcell(&args)
}

fn rows(dir: &Path) -> Vec<Vec<String>> {
    let mut rows: Vec<Vec<String>> = Vec::new();
    for part in std::fs::read_dir(dir).unwrap() {
        let part = part.unwrap().path();
        if part.extension().is_some_and(|e| e == "parquet") {
            for batch in table::read_batches(&part).unwrap() {
                rows.extend(common::cells(&batch));
            }
        }
    }
    rows.sort();
    rows
}

#[test]
fn a_deleted_part_leaves_its_number_unused_instead_of_an_overwritten_part() {
    // Resume numbered new parts by counting the old ones: with a part deleted it overwrote
    // another, and each further resume lost more rows.
    let dir = scratch("deleted");
    let fam = family(&dir, 1);
    let out = dir.join("out");
    assert_eq!(sweep(&fam, &out, &["--part-rows", "1"]).0, 0);
    let stem = "walk.shard-0-of-1";
    let parts = table::parts(&out, stem).unwrap();
    assert_eq!(parts.len(), 8, "{parts:?}");
    std::fs::remove_file(&parts[2]).unwrap();
    let (code, _, stderr) = sweep(&fam, &out, &["--resume", "--part-rows", "1"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("1 rows to run (7 done)"), "{stderr}");
    assert_eq!(rows(&out).len(), 8, "every row once");
    assert_eq!(table::next_part(&out, stem).unwrap(), 9);
}

#[test]
fn a_folder_holds_one_sweep_and_resume_refuses_another() {
    let dir = scratch("one_sweep");
    let fam = family(&dir, 1);
    let out = dir.join("out");
    assert_eq!(sweep(&fam, &out, &["--runs", "2"]).0, 0);
    // A changed family of the same name (another seed) cannot resume into it.
    family(&dir, 2);
    let (code, _, stderr) = sweep(&fam, &out, &["--resume"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("another version of \"walk\"") && stderr.contains("another --out"),
        "{stderr}"
    );
    // Nor can a sweep of the family as it was in another number of shards.
    family(&dir, 1);
    let (code, _, stderr) = sweep(&fam, &out, &["--resume", "--shard", "0/2"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("other settings") && stderr.contains("\"shards\":1"),
        "{stderr}"
    );
    // The family as it was resumes.
    let (code, _, stderr) = sweep(&fam, &out, &["--resume"]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(rows(&out).len(), 8);
    // A part of another sweep moved in is refused by the report, at the part.
    let other = dir.join("other");
    family(&dir, 3);
    assert_eq!(sweep(&fam, &other, &["--runs", "1"]).0, 0);
    let stranger = table::parts(&other, "walk.shard-0-of-1").unwrap().remove(0);
    let moved = out.join("walk.shard-0-of-1.part-00077.parquet");
    std::fs::copy(&stranger, &moved).unwrap();
    let (code, _, stderr) = workcell(&["report", out.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("part-00077") && stderr.contains("another version of the family"),
        "{stderr}"
    );
}

#[test]
fn a_report_says_when_its_worst_draws_no_longer_repeat_the_sweep() {
    let dir = scratch("stale");
    let fam = family(&dir, 1);
    let out = dir.join("out");
    assert_eq!(sweep(&fam, &out, &["--runs", "2"]).0, 0);
    let (code, _, stderr) = workcell(&["report", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let worst = std::fs::read_to_string(out.join("worst/walk_on_1.toml")).unwrap();
    assert!(worst.contains("repeats it"), "{worst}");
    // The base scene edited after the sweep: the worst draws are said to be stale.
    let base = dir.join("base.toml");
    let text = std::fs::read_to_string(&base).unwrap();
    std::fs::write(&base, text.replacen("[scene]", "[scene]\n# edited", 1)).unwrap();
    let (code, _, stderr) = workcell(&["report", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("has changed since this sweep"), "{stderr}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("has changed since this sweep"), "{report}");
    let worst = std::fs::read_to_string(out.join("worst/walk_on_1.toml")).unwrap();
    assert!(worst.contains("STALE"), "{worst}");
    // The family file moved away: the report is still written, and says why it has no
    // worst draws.
    std::fs::rename(&fam, dir.join("moved.toml")).unwrap();
    std::fs::remove_file(out.join("report.md")).unwrap();
    let (code, _, stderr) = workcell(&["report", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md is written");
    assert!(
        report.contains("cannot be written out") && report.contains("no longer loads"),
        "{report}"
    );
}

fn falsify(fam: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_workcell"));
    command.args([
        "falsify",
        fam.to_str().unwrap(),
        "--method",
        "off",
        "--budget",
        "12",
        "--batch",
        "3",
        "--jobs",
        "1",
        "--baseline",
        "none",
        "--out",
        out.to_str().unwrap(),
    ]);
    command.args(extra);
    command
}

fn evaluations(dir: &Path) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for batch in table::read_batches(&dir.join("evaluations.parquet")).unwrap() {
        rows.extend(common::cells(&batch));
    }
    rows
}

#[test]
fn a_stopped_search_keeps_its_batches_and_resumes_to_the_end_of_one_that_ran_through() {
    // Falsify had no signal handler and wrote nothing until it finished.
    let dir = scratch("stopped");
    let fam = family(&dir, 1);
    let through = dir.join("through");
    let output = falsify(&fam, &through, &[]).output().unwrap();
    assert!(output.status.success(), "{output:?}");
    let stopped = dir.join("stopped");
    let mut child = falsify(&fam, &stopped, &[])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(300);
    while table::parts(&stopped, "evaluations").map_or(0, |p| p.len()) < 1 {
        assert!(Instant::now() < deadline, "no batch written");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the search ended first"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let interrupt = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(interrupt.success());
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(130), "{output:?}");
    let report = std::fs::read_to_string(stopped.join("falsify.md")).unwrap();
    assert!(report.contains("**Stopped** after"), "{report}");
    let kept = evaluations(&stopped).len();
    assert!(
        (3..12).contains(&kept) && kept.is_multiple_of(3),
        "{kept} evaluations kept"
    );
    // A second search into the folder is refused; --resume continues this one.
    let output = falsify(&fam, &stopped, &[]).output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("add --resume"), "{stderr}");
    let output = falsify(&fam, &stopped, &["--resume"]).output().unwrap();
    assert!(output.status.success(), "{output:?}");
    assert_eq!(evaluations(&stopped), evaluations(&through));
    // Another search (another budget) into the folder is refused too.
    let output = falsify(&fam, &stopped, &["--resume", "--seed", "7"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("other settings"), "{stderr}");
    // A search's folder is no sweep for report.
    let (code, _, stderr) = workcell(&["report", stopped.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("holds a falsify search"), "{stderr}");
}
