//! A fuzz suite that keeps bad input a clear error: structure-aware mutations of every
//! scene in `scenes/`, every URDF in `assets/robots/`, every family in `benchmarks/` and
//! mesh files (COLLADA, OBJ, ASCII STL), through the loaders `workcell check`, `workcell
//! inspect` and `workcell sweep` use. For every case:
//!
//! - nothing panics;
//! - a refusal names a position inside the input (or the setting);
//! - what loads assembles, runs a few ticks, and no check passes on a value that is not a
//!   number; a model that loads has finite kinematics and dynamics; a family that loads
//!   builds the scenes of its first draws under every method; a mesh that loads has finite
//!   vertices and triangles that name them.
//!
//! `cargo test` runs a fixed, seeded budget of cases. The long mode runs as many as
//! `WORKCELL_FUZZ_CASES` says (a million by default):
//!
//! ```sh
//! WORKCELL_FUZZ_CASES=1000000 cargo test --release -p workcell-run --test fuzz -- --ignored
//! ```

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use workcell_model::{Data, Model, TriangleMesh};
use workcell_run::{Assembly, run_assembled};
use workcell_scene::{Scene, SceneErrors, parse_scene_with};
use workcell_study::parse_family;

/// The seed of the suite's mutations.
const SEED: u64 = 0x5eed_f022;

/// Cases per input kind in the quick mode (`cargo test`).
const QUICK_CASES: u64 = 250;

/// Ticks a scene that loads is run for.
const TICKS: u64 = 5;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every file of `dir` ending in `extension`, with its text.
fn inputs(dir: &str, extension: &str) -> Vec<(PathBuf, String)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
        .expect("the folder exists")
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|p| p.extension().is_some_and(|x| x == extension))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("readable");
            (p, text)
        })
        .collect()
}

/// Values of other types and numbers at the edges, for scenes.
const TOML_VALUES: &[&str] = &[
    "true",
    "\"text\"",
    "\"\"",
    "\"../../x\"",
    "[]",
    "[1, 2]",
    "[[1.0, 2.0], [3.0]]",
    "{ a = 1 }",
    "0",
    "-0.0",
    "-1",
    "1",
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "65535",
    "4294967296",
    "99999999999999999999",
    "0x7fffffffffffffff",
    "1979-05-27",
];

/// Numbers at the edges, for attributes and numbers inside values.
const NUMBERS: &[&str] = &[
    "0", "-0", "-1", "1e300", "-1e300", "1e-300", "nan", "inf", "-inf", "1e6", "1e7", "65535",
    "2.5", "x",
];

/// A random index below `n` (n > 0).
fn pick(rng: &mut ChaCha8Rng, n: usize) -> usize {
    rng.random_range(0..n)
}

/// Cuts `text` at a random character boundary.
fn truncated(rng: &mut ChaCha8Rng, text: &str) -> String {
    let mut at = pick(rng, text.len().max(1));
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    text[..at].to_string()
}

/// The lines of `text` with the block of the table header at `line` (to the next header).
fn table_block(lines: &[String], line: usize) -> std::ops::Range<usize> {
    let start = (0..=line)
        .rev()
        .find(|&i| lines[i].trim_start().starts_with('['))
        .unwrap_or(0);
    let end = (start + 1..lines.len())
        .find(|&i| lines[i].trim_start().starts_with('['))
        .unwrap_or(lines.len());
    start..end
}

/// Replaces one number in `line` with an edge value; false when it has none.
fn perturb_number(rng: &mut ChaCha8Rng, line: &mut String) -> bool {
    let bytes = line.as_bytes();
    let starts: Vec<usize> = (0..bytes.len())
        .filter(|&i| bytes[i].is_ascii_digit() && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric()))
        .collect();
    if starts.is_empty() {
        return false;
    }
    let start = starts[pick(rng, starts.len())];
    let end = (start..bytes.len())
        .find(|&i| !(bytes[i].is_ascii_digit() || b".eE+-_".contains(&bytes[i])))
        .unwrap_or(bytes.len());
    let value = NUMBERS[pick(rng, NUMBERS.len())];
    line.replace_range(start..end, value);
    true
}

/// One structure-aware mutation of a scene file; `donors` are lines of the other scenes.
fn mutate_scene(rng: &mut ChaCha8Rng, text: &str, donors: &[&str]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        return text.to_string();
    }
    let i = pick(rng, lines.len());
    match pick(rng, 10) {
        // A value of another type, or at the edges.
        0 | 1 => {
            if let Some((key, _)) = lines[i].split_once('=') {
                lines[i] = format!("{key}= {}", TOML_VALUES[pick(rng, TOML_VALUES.len())]);
            }
        }
        // A number at the edges.
        2 | 3 => {
            perturb_number(rng, &mut lines[i]);
        }
        // A line deleted.
        4 => {
            lines.remove(i);
        }
        // A table duplicated.
        5 => {
            let block = table_block(&lines, i);
            let copy: Vec<String> = lines[block.clone()].to_vec();
            let at = block.end;
            lines.splice(at..at, copy);
        }
        // A line from another scene.
        6 => lines.insert(i, donors[pick(rng, donors.len())].to_string()),
        // A key misspelt.
        7 => {
            if let Some(eq) = lines[i].find('=') {
                lines[i].insert(eq.saturating_sub(1), 'x');
            }
        }
        // Deep nesting.
        8 => {
            let depth = 1 + pick(rng, 3000);
            lines.insert(
                i,
                format!("deep = {}1{}", "[".repeat(depth), "]".repeat(depth)),
            );
        }
        // Cut short.
        _ => return truncated(rng, text),
    }
    lines.join("\n") + "\n"
}

/// One structure-aware mutation of a URDF.
fn mutate_urdf(rng: &mut ChaCha8Rng, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        return text.to_string();
    }
    let i = pick(rng, lines.len());
    match pick(rng, 10) {
        // A number of an attribute at the edges.
        0..=2 => {
            perturb_number(rng, &mut lines[i]);
        }
        // An attribute's value replaced.
        3 => {
            if let Some(start) = lines[i].find("=\"")
                && let Some(len) = lines[i][start + 2..].find('"')
            {
                let value = ["", "abc", "1 2", "nan", "revolute", "0 0 0 0"][pick(rng, 6)];
                lines[i].replace_range(start + 2..start + 2 + len, value);
            }
        }
        // An element line deleted, or duplicated.
        4 => {
            lines.remove(i);
        }
        5 => {
            let copy = lines[i].clone();
            lines.insert(i, copy);
        }
        // A joint type changed.
        6 => {
            for line in lines.iter_mut().filter(|l| l.contains("type=\"")) {
                if pick(rng, 3) == 0 {
                    let kind = [
                        "revolute",
                        "continuous",
                        "prismatic",
                        "fixed",
                        "floating",
                        "x",
                    ][pick(rng, 6)];
                    let start = line.find("type=\"").unwrap() + 6;
                    let len = line[start..].find('"').unwrap_or(0);
                    line.replace_range(start..start + len, kind);
                }
            }
        }
        // Two lines swapped.
        7 => {
            let j = pick(rng, lines.len());
            lines.swap(i, j);
        }
        // Deep nesting.
        8 => {
            let depth = 1 + pick(rng, 30_000);
            lines.insert(
                i,
                format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth)),
            );
        }
        // Cut short.
        _ => return truncated(rng, text),
    }
    lines.join("\n") + "\n"
}

/// The 1-based position `(line, column)` is inside `text` (or just past its end).
fn inside(text: &str, line: usize, column: usize) -> bool {
    let lines = text.lines().count().max(1);
    line >= 1 && line <= lines + 1 && column >= 1
}

/// What went wrong with one case.
type Finding = String;

/// Loads, assembles and briefly runs one mutated scene: whether it loaded, and the
/// problem, if there is one.
fn scene_case(path: &Path, text: &str, settings: &[String], run: bool) -> (bool, Option<Finding>) {
    let mut scene: Scene = match parse_scene_with(text, path, settings) {
        Err(errors) => return (false, unplaced(&errors, text)),
        Ok(scene) => scene,
    };
    let assembly = match Assembly::new(&scene) {
        Ok(assembly) => assembly,
        Err(e) if e.is_empty() => {
            return (true, Some("an assembly error without a message".into()));
        }
        Err(_) => return (true, None),
    };
    if !run {
        return (true, None);
    }
    scene.ticks = scene.ticks.min(TICKS);
    let finding = match run_assembled(&scene, assembly, &mut ()) {
        Err(e) if e.to_string().is_empty() => Some("a run error without a message".into()),
        Err(_) => None,
        Ok(metrics) => metrics
            .expectations
            .iter()
            .find(|e| e.passed && !e.value.is_finite())
            .map(|e| format!("check {:?} passed on {}", e.name, e.value)),
    };
    (true, finding)
}

/// Loads one mutated URDF as `inspect` does and checks what a model reports.
fn urdf_case(text: &str) -> Option<Finding> {
    match Model::from_urdf_str(text, "fuzz.urdf") {
        Err(e) => {
            let at = e.location();
            match (at.line, at.column) {
                (Some(line), Some(column)) if inside(text, line, column) => None,
                _ => Some(format!("an error without a place in the input: {e}")),
            }
        }
        Ok(model) => {
            let n = model.dof();
            let q = DVector::zeros(n);
            let mut data = Data::new(&model);
            model.forward_kinematics(&mut data, &q);
            let ee = model.ee_pose(&data);
            let mut jacobian = Matrix6xX::zeros(n);
            model.ee_jacobian(&data, &mut jacobian);
            let mut mass = DMatrix::zeros(n, n);
            model.mass_matrix(&mut data, &q, &mut mass);
            let mut gravity = DVector::zeros(n);
            model.gravity_torques(&mut data, &q, &mut gravity);
            let finite = ee.translation.vector.iter().all(|v| v.is_finite())
                && jacobian
                    .iter()
                    .chain(mass.iter())
                    .chain(gravity.iter())
                    .all(|v| v.is_finite());
            (!finite).then(|| "a model with non-finite kinematics or dynamics".to_string())
        }
    }
}

/// The first error of `errors` that does not name a place inside `text` (or a setting).
fn unplaced(errors: &SceneErrors, text: &str) -> Option<Finding> {
    if errors.0.is_empty() {
        return Some("refused without an error".into());
    }
    errors
        .0
        .iter()
        .find(|e| {
            let placed = e.setting.is_some() || inside(text, e.line, e.column);
            !placed || e.message.is_empty() || e.to_string().len() > 2000
        })
        .map(|e| format!("an error without a place in the input: {e}"))
}

/// Draws whose scenes a family that loads must build.
const FAMILY_DRAWS: u64 = 3;

/// Loads one mutated family file (at `path`, so its base scene resolves) as `workcell
/// sweep` does; a family that loads must build its first draws' scenes under every method,
/// and (when `assemble`) the first of them must assemble or be refused with a message.
fn family_case(path: &Path, text: &str, assemble: bool) -> Option<Finding> {
    let family = match parse_family(text, path) {
        Err(errors) => return unplaced(&errors, text),
        Ok(family) => family,
    };
    for method in &family.methods {
        for run in 0..FAMILY_DRAWS {
            let scene = match family.scene(run, method) {
                Ok(scene) => scene,
                Err(e) => {
                    return Some(format!(
                        "the family loaded but run {run} under {:?} does not build: {e}",
                        method.name
                    ));
                }
            };
            if assemble
                && run == 0
                && let Err(e) = Assembly::new(&scene)
                && e.is_empty()
            {
                return Some("an assembly error without a message".into());
            }
        }
    }
    None
}

/// A small closed mesh (a tetrahedron and a box face) in each format the mesh reader
/// takes, by file extension.
fn mesh_templates() -> Vec<(&'static str, String)> {
    let vertices = [
        [0.0, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.0, 0.1, 0.0],
        [0.0, 0.0, 0.1],
        [0.1, 0.1, 0.1],
    ];
    let triangles: [[usize; 3]; 5] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3], [1, 4, 2]];
    let number = |x: f64| format!("{x}");
    let positions: Vec<String> = triangles
        .iter()
        .flat_map(|t| t.iter().flat_map(|&v| vertices[v].map(number)))
        .collect();
    let indices: Vec<String> = (0..3 * triangles.len()).map(|k| k.to_string()).collect();
    let collada = format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="shape" name="shape">
      <mesh>
        <source id="shape-positions">
          <float_array id="shape-positions-array" count="{count}">{positions}</float_array>
          <technique_common>
            <accessor source="#shape-positions-array" count="{corners}" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="shape-vertices"><input semantic="POSITION" source="#shape-positions"/></vertices>
        <triangles count="{faces}">
          <input semantic="VERTEX" source="#shape-vertices" offset="0"/>
          <p>{indices}</p>
        </triangles>
        <polylist count="1">
          <input semantic="VERTEX" source="#shape-vertices" offset="0"/>
          <vcount>3</vcount>
          <p>0 1 2</p>
        </polylist>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene">
      <node id="node">
        <matrix>1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1</matrix>
        <instance_geometry url="#shape"/>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##,
        count = positions.len(),
        positions = positions.join(" "),
        corners = 3 * triangles.len(),
        faces = triangles.len(),
        indices = indices.join(" "),
    );
    let mut obj = String::from("# a tetrahedron\no shape\n");
    for v in &vertices {
        obj += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    obj += "vn 0 0 1\nvt 0 0\n";
    for t in &triangles {
        obj += &format!("f {}/1/1 {}/1/1 {}/1/1\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let mut stl = String::from("solid shape\n");
    for t in &triangles {
        stl += "  facet normal 0 0 1\n    outer loop\n";
        for &v in t {
            let [x, y, z] = vertices[v];
            stl += &format!("      vertex {x} {y} {z}\n");
        }
        stl += "    endloop\n  endfacet\n";
    }
    stl += "endsolid shape\n";
    vec![("dae", collada), ("obj", obj), ("stl", stl)]
}

/// Reads one mutated mesh file as a URDF's mesh is read: a refusal has a message, and a
/// mesh that loads has finite vertices and triangles that name them.
fn mesh_case(file: &Path, text: &str) -> Option<Finding> {
    if std::fs::write(file, text).is_err() {
        return Some(format!("cannot write {}", file.display()));
    }
    let outcome = TriangleMesh::load(file, &Vector3::new(1.0, 2.0, 0.5));
    let _ = std::fs::remove_file(file);
    match outcome {
        Err(message) if message.is_empty() => Some("refused without a message".into()),
        Err(_) => None,
        Ok(mesh) => {
            let finite = mesh
                .vertices
                .iter()
                .all(|v| v.coords.iter().all(|x| x.is_finite()));
            let named =
                (mesh.triangles.iter().flatten()).all(|&i| (i as usize) < mesh.vertices.len());
            (!finite || !named || mesh.triangles.is_empty())
                .then(|| "a mesh with non-finite vertices or dangling triangles".to_string())
        }
    }
}

/// Runs `f`; a panic is a finding too.
fn guarded<T>(f: impl FnOnce() -> (T, Option<Finding>), on_panic: T) -> (T, Option<Finding>) {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|panic| {
        let message = panic
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        (on_panic, Some(format!("panic: {message}")))
    })
}

/// Settings as `--set` gives them, some with problems of their own.
const SETTINGS: &[&str] = &[
    "scene.seed=3",
    "scene.duration=0.001",
    "controller.kind=none",
    "camera.0.rate_hz=1e9",
    "person.0.stature=9",
    "record.rate_hz=nan",
    "scene.name=\"../x\"",
    "obstacle.nosuch.colour=[1,0,0]",
];

/// The inputs the cases mutate.
struct Corpus {
    scenes: Vec<(PathBuf, String)>,
    urdfs: Vec<(PathBuf, String)>,
    families: Vec<(PathBuf, String)>,
    /// Mesh files by extension.
    meshes: Vec<(&'static str, String)>,
    /// A folder for the mutated mesh files.
    scratch: PathBuf,
}

/// Case `case`: a mutated scene (run when `run`), URDF, family (its first scene assembled
/// when `run`) and mesh file; whether the scene loaded, and the findings with their
/// inputs.
fn case(corpus: &Corpus, donors: &[&str], case: u64, run: bool) -> (bool, Vec<String>) {
    let mut rng = ChaCha8Rng::seed_from_u64(SEED ^ case.wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let mut findings = Vec::new();
    let (path, text) = &corpus.scenes[pick(&mut rng, corpus.scenes.len())];
    let mut mutated = text.clone();
    for _ in 0..1 + pick(&mut rng, 3) {
        mutated = mutate_scene(&mut rng, &mutated, donors);
    }
    let settings: Vec<String> = (0..pick(&mut rng, 3))
        .map(|_| SETTINGS[pick(&mut rng, SETTINGS.len())].to_string())
        .collect();
    let (loaded, finding) = guarded(|| scene_case(path, &mutated, &settings, run), false);
    if let Some(finding) = finding {
        findings.push(format!(
            "scene case {case} ({}; settings {settings:?}): {finding}\n{mutated}",
            path.display()
        ));
    }
    let (_, urdf) = &corpus.urdfs[pick(&mut rng, corpus.urdfs.len())];
    let mut mutated = urdf.clone();
    for _ in 0..1 + pick(&mut rng, 3) {
        mutated = mutate_urdf(&mut rng, &mutated);
    }
    if let (_, Some(finding)) = guarded(|| ((), urdf_case(&mutated)), ()) {
        findings.push(format!("URDF case {case}: {finding}\n{mutated}"));
    }
    let (path, family) = &corpus.families[pick(&mut rng, corpus.families.len())];
    let mut mutated = family.clone();
    for _ in 0..1 + pick(&mut rng, 3) {
        mutated = mutate_scene(&mut rng, &mutated, donors);
    }
    if let (_, Some(finding)) = guarded(|| ((), family_case(path, &mutated, run)), ()) {
        findings.push(format!(
            "family case {case} ({}): {finding}\n{mutated}",
            path.display()
        ));
    }
    let (extension, mesh) = &corpus.meshes[pick(&mut rng, corpus.meshes.len())];
    let mut mutated = mesh.clone();
    for _ in 0..1 + pick(&mut rng, 3) {
        mutated = mutate_urdf(&mut rng, &mutated);
    }
    let file = corpus.scratch.join(format!("case{case}.{extension}"));
    if let (_, Some(finding)) = guarded(|| ((), mesh_case(&file, &mutated)), ()) {
        findings.push(format!(
            "mesh case {case} (.{extension}): {finding}\n{mutated}"
        ));
    }
    (loaded, findings)
}

/// Runs cases `0..cases` on both cores (each case is seeded by its number, so the results
/// do not depend on the order), the scenes of every `run_every`-th case run briefly;
/// returns how many scenes loaded and the findings in case order.
fn fuzz(cases: u64, run_every: u64) -> (u64, Vec<String>) {
    let scratch = std::env::temp_dir().join(format!("workcell-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("a scratch folder");
    let corpus = Corpus {
        scenes: inputs("scenes", "toml"),
        urdfs: inputs("assets/robots", "urdf"),
        families: inputs("benchmarks", "toml"),
        meshes: mesh_templates(),
        scratch,
    };
    let donors: Vec<&str> = corpus
        .scenes
        .iter()
        .flat_map(|(_, t)| t.lines())
        .filter(|l| !l.trim().is_empty())
        .collect();
    let results: Vec<(bool, Vec<String>)> = (0..cases)
        .into_par_iter()
        .map(|c| case(&corpus, &donors, c, c % run_every == 0))
        .collect();
    let _ = std::fs::remove_dir_all(&corpus.scratch);
    let loaded = results.iter().filter(|(l, _)| *l).count() as u64;
    (loaded, results.into_iter().flat_map(|(_, f)| f).collect())
}

fn report(cases: u64, loaded: u64, findings: &[String]) {
    for finding in findings {
        eprintln!("finding: {}", finding.lines().next().unwrap_or_default());
    }
    eprintln!(
        "fuzz: {cases} cases each of scenes, URDFs, families and meshes, {loaded} scenes \
         loaded, {} findings",
        findings.len()
    );
    assert!(
        findings.is_empty(),
        "{} findings; the first:\n{}",
        findings.len(),
        findings[0]
    );
}

#[test]
fn mutated_inputs_are_refused_clearly_or_load_and_run() {
    // Panics are caught and reported as findings; their default message would only repeat
    // them.
    std::panic::set_hook(Box::new(|_| {}));
    let (loaded, findings) = fuzz(QUICK_CASES, 5);
    let _ = std::panic::take_hook();
    report(QUICK_CASES, loaded, &findings);
    assert!(
        loaded > QUICK_CASES / 20,
        "the mutations are not all refusals"
    );
}

#[test]
#[ignore = "the long mode: WORKCELL_FUZZ_CASES cases (a million by default)"]
fn many_mutated_inputs() {
    let cases = std::env::var("WORKCELL_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000);
    std::panic::set_hook(Box::new(|_| {}));
    let (loaded, findings) = fuzz(cases, 1000);
    let _ = std::panic::take_hook();
    report(cases, loaded, &findings);
}
