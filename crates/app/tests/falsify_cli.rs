//! `workcell falsify` as a user runs it: a search that repeats whatever the number of jobs,
//! a counterexample that reruns to its robustness, and bad input refused.

mod common;

use std::path::{Path, PathBuf};

use common::workcell;
use workcell_app::studies::table;

/// A short walk-in family judged by the minimum distance: a worker from any direction, fast
/// enough to meet the arm within the 1.5 s each run lasts.
fn family(name: &str) -> PathBuf {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/s018_walk_in.toml");
    common::scene_file(
        name,
        &format!(
            "[family]\nname = \"short_walk_in\"\nbase = {base:?}\nseed = 5\n\n\
             [robustness]\nkind = \"min_distance\"\n\n\
             [[vary]]\nkey = \"scene.duration\"\nchoice = [1.5]\n\n\
             [[approach]]\nkind = \"walk_in\"\nperson = \"worker\"\nstart_distance = [1.6, 2.0]\n\
             closest = [0.5, 0.9]\nspeed = [1.5, 2.0]\nstart = 0.0\n\n\
             [[method]]\nname = \"unsupervised\"\nset = [\"ssm.enabled=false\"]\n",
            base = base.display().to_string()
        ),
    )
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("workcell-falsify-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn falsify(family: &Path, out: &Path, extra: &[&str]) -> (i32, String, String) {
    let method = if extra.contains(&"--method") {
        &[][..]
    } else {
        &["--method", "unsupervised"][..]
    };
    let mut args = vec!["falsify", family.to_str().expect("a UTF-8 path")];
    args.extend_from_slice(method);
    args.extend_from_slice(&[
        "--budget",
        "8",
        "--batch",
        "4",
        "--out",
        out.to_str().expect("a UTF-8 path"),
    ]);
    args.extend_from_slice(extra);
    workcell(&args)
}

fn evaluations(dir: &Path) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for batch in table::read_batches(&dir.join("evaluations.parquet")).expect("the table reads") {
        rows.extend(common::cells(&batch));
    }
    rows
}

#[test]
fn a_search_gives_the_same_rows_on_one_job_and_two_and_its_counterexample_reruns() {
    let family = family("jobs");
    let (one, two) = (out_dir("one"), out_dir("two"));
    let (code, stdout, stderr) = falsify(&family, &one, &["--jobs", "1"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("cross_entropy: "), "{stdout}");
    assert!(stdout.contains("random: "), "{stdout}");
    assert_eq!(falsify(&family, &two, &["--jobs", "2"]).0, 0);
    let rows = evaluations(&one);
    assert_eq!(rows.len(), 16, "8 runs of the search and 8 of the baseline");
    assert_eq!(rows, evaluations(&two));
    let report = std::fs::read_to_string(one.join("falsify.md")).expect("falsify.md");
    assert!(report.contains("| cross_entropy | 8 |"), "{report}");
    assert!(report.contains("## Where it fails"), "{report}");
    let png = std::fs::read(one.join("plots/progress.png")).expect("the plot is written");
    assert!(png.starts_with(b"\x89PNG"));
    // The best counterexample, rerun as a scene, gives its row's robustness to the bit.
    let robustness: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] == "sampler=cross_entropy")
        .map(|r| {
            let cell = r
                .iter()
                .find(|c| c.starts_with("robustness="))
                .expect("a robustness");
            f64::from_bits(cell["robustness=".len()..].parse().expect("bits"))
        })
        .collect();
    let best = robustness.iter().copied().fold(f64::INFINITY, f64::min);
    let scene = one.join("counterexamples/short_walk_in_unsupervised_1.toml");
    let metrics = one.join("rerun.json");
    let rerun = common::rerun_min_distance(&scene, &metrics);
    assert_eq!(rerun.to_bits(), best.to_bits(), "{rerun} against {best}");
}

#[test]
fn bad_searches_are_refused_with_the_reason() {
    let family = family("bad");
    let out = out_dir("bad");
    for (args, words) in [
        (
            vec!["--sampler", "annealing"],
            "`annealing` is not a sampler",
        ),
        (
            vec!["--baseline", "grid"],
            "--baseline: `grid` is not a sampler",
        ),
        (
            vec!["--method", "gentle"],
            "no method \"gentle\" (it has: unsupervised)",
        ),
    ] {
        let (code, _, stderr) = falsify(&family, &out, &args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains(words), "{args:?}: {stderr}");
    }
    let broken = common::scene_file(
        "broken_robustness",
        &std::fs::read_to_string(&family)
            .unwrap()
            .replace("kind = \"min_distance\"", "kind = \"closeness\""),
    );
    let (code, _, stderr) = falsify(&broken, &out, &[]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("broken_robustness.toml:7:8") && stderr.contains("closeness"),
        "{stderr}"
    );
}
