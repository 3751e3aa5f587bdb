//! Input a careless or hostile user gives the commands: bounds that keep memory and paths in
//! check, options refused with the right message, outputs that cannot overwrite the scene or
//! each other (docs/robustness.md).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::workcell;

/// A scratch folder of this test process.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("workcell-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn scene(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name)
        .display()
        .to_string()
}

/// A family over a 0.3 s walk-in named `name`, with methods `methods`, in `dir`.
fn family(dir: &Path, name: &str, methods: &[&str], runs: &str) -> PathBuf {
    let mut text = format!(
        "[family]\nname = {name:?}\nbase = {:?}\nruns = {runs}\n\n\
         [[vary]]\nkey = \"scene.duration\"\nchoice = [0.3]\n",
        scene("s018_walk_in.toml")
    );
    for method in methods {
        text += &format!("\n[[method]]\nname = {method:?}\nset = [\"ssm.enabled=true\"]\n");
    }
    let path = dir.join("fam.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_family_asking_for_more_runs_than_any_sweep_makes_is_refused_at_once() {
    // A trillion draws were built in memory before the first run (6 GB, then a crash).
    let dir = scratch("runs");
    let fam = family(&dir, "big", &["on"], "1000000000000");
    let (code, _, stderr) = workcell(&["sweep", fam.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("fam.toml:4:") && stderr.contains("at most 1000000000 runs"),
        "{stderr}"
    );
    let fam = family(&dir, "big", &["on"], "3");
    let (code, _, stderr) = workcell(&["sweep", fam.to_str().unwrap(), "--runs", "1000000000000"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--runs"), "{stderr}");
}

#[test]
fn a_method_given_twice_is_refused() {
    let dir = scratch("twice");
    let fam = family(&dir, "twice", &["on", "off"], "2");
    let out = dir.join("out");
    let (code, _, stderr) = workcell(&[
        "sweep",
        fam.to_str().unwrap(),
        "--methods",
        "on,on",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("\"on\" is given twice"), "{stderr}");
    assert!(!out.exists(), "nothing was written");
}

#[test]
fn family_and_method_names_are_plain_file_names() {
    // A family named ../../../x wrote its parts outside --out; a method named with `..`
    // made falsify write outside out/falsify; `a/b` ran every row and then failed to write.
    let dir = scratch("names");
    for (family_name, method, wrong) in [
        (
            "../../../x",
            "on",
            "`name` = \"../../../x\" holds a path separator",
        ),
        ("a/b", "on", "`name` = \"a/b\" holds a path separator"),
        ("fine", "..", "`name` = \"..\" starts with a dot"),
        ("fine", "x/../../y", "holds a path separator"),
    ] {
        let fam = family(&dir, family_name, &[method], "1");
        for command in ["sweep", "falsify"] {
            let mut args = vec![command, fam.to_str().unwrap()];
            if command == "falsify" {
                args.extend(["--method", method, "--budget", "2"]);
            }
            let (code, _, stderr) = workcell(&args);
            assert_eq!(code, 2, "{command} {family_name} {method}: {stderr}");
            assert!(
                stderr.contains("fam.toml:") && stderr.contains(wrong),
                "{command} {family_name} {method}: {stderr}"
            );
        }
    }
}

#[test]
fn bench_frame_counts_are_capped() {
    // A billion frames reserved 16 GB up front.
    for command in ["bench", "bench-sensor"] {
        let (code, _, stderr) = workcell(&[command, "--frames", "1000000000"]);
        assert_eq!(code, 2, "{stderr}");
        assert!(
            stderr.contains("--frames") && stderr.contains("1..=10000"),
            "{stderr}"
        );
    }
}

#[test]
fn negative_numbers_are_values_refused_for_what_they_are() {
    // They were taken for options, with a tip to write `-- -1`.
    let dir = scratch("negative");
    let fam = family(&dir, "neg", &["on"], "1");
    let fam = fam.to_str().unwrap();
    let walk = scene("s002_hand_approach.toml");
    let sweep_dir = dir.to_str().unwrap();
    for args in [
        vec!["sweep", fam, "--shard", "-1/4"],
        vec!["report", sweep_dir, "--worst", "-1"],
        vec!["falsify", fam, "--method", "on", "--budget", "-5"],
        vec![
            "falsify", fam, "--method", "on", "--budget", "4", "--seed", "-1",
        ],
        vec![
            "falsify", fam, "--method", "on", "--budget", "4", "--best", "-2",
        ],
        vec!["coverage", &walk, "--radius", "-1"],
        vec!["coverage", &walk, "--spacing", "-0.1"],
        vec!["coverage", &walk, "--height", "-2"],
        vec!["bench", "--frames", "-3"],
        vec!["bench", "--seconds", "-1"],
        vec!["bench-sensor", "--frames", "-3"],
    ] {
        let (code, _, stderr) = workcell(&args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(!stderr.contains("'-- -"), "{args:?}: {stderr}");
        let option = args.iter().rev().nth(1).unwrap();
        assert!(stderr.contains(option), "{args:?}: {stderr}");
        // What the option takes, not how a parser failed.
        assert!(!stderr.contains("invalid digit"), "{args:?}: {stderr}");
    }
    for (args, takes) in [
        (
            vec!["report", sweep_dir, "--worst", "-1"],
            "a whole number in 0..=10000",
        ),
        (
            vec!["falsify", fam, "--method", "on", "--budget", "-5"],
            "a whole number in 2..=1000000",
        ),
        (
            vec![
                "falsify", fam, "--method", "on", "--budget", "4", "--seed", "-1",
            ],
            "a whole number of at least 0",
        ),
        (
            vec!["sweep", fam, "--runs", "2.5"],
            "a whole number in 1..=1000000000",
        ),
        (
            vec!["run", &walk, "--seed", "-1"],
            "a whole number of at least 0",
        ),
    ] {
        let (code, _, stderr) = workcell(&args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains(takes), "{args:?}: {stderr}");
    }
}

#[test]
fn a_coverage_grid_with_no_point_is_refused() {
    // A 10 m grid measured no point and said "seen 0 %, unseen 0 %", exit 0.
    let walk = scene("s002_hand_approach.toml");
    let (code, stdout, stderr) = workcell(&["coverage", &walk, "--spacing", "10"]);
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(
        stderr.contains("has no point") && stderr.contains("--spacing"),
        "{stderr}"
    );
}

#[test]
fn the_metrics_may_not_be_written_through_a_hard_link_to_the_scene() {
    let dir = scratch("hardlink");
    let path = dir.join("scene.toml");
    std::fs::copy(scene("s003_planar.toml"), &path).unwrap();
    let linked = dir.join("metrics.json");
    std::fs::hard_link(&path, &linked).unwrap();
    let before = std::fs::read_to_string(&path).unwrap();
    let (code, _, stderr) = workcell(&[
        "run",
        path.to_str().unwrap(),
        "--no-record",
        "--metrics",
        linked.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("that is the scene file"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), before);
}

#[test]
fn two_runs_writing_one_recording_leave_a_whole_one() {
    // Two runs writing one .rrd at once corrupted it in 6 of 10 tries, both exiting 0.
    let dir = scratch("rrd");
    let out = dir.join("both.rrd");
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_workcell"))
            .args([
                "run",
                &scene("s003_planar.toml"),
                "--duration",
                "0.5",
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .expect("runs")
    };
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(spawn);
        let b = s.spawn(spawn);
        (a.join().unwrap(), b.join().unwrap())
    });
    assert!(a.status.success() && b.status.success());
    let decoded = common::decode_rrd(&out);
    assert!(decoded > 0, "the recording decodes, {decoded} messages");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "no partial file is left beside it: {left:?}");
}
