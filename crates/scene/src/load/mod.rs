//! TOML → [`Scene`], with every problem reported at its position. One file per section of
//! the format (docs/scenes.md, "Sections"); each reads its keys with the defaults the scene
//! types define.

mod camera;
mod controller;
mod expect;
mod motion;
mod objects;
mod people;
mod perception;
mod record;
mod robot;
mod ssm;

use std::collections::HashSet;
use std::path::Path;

use workcell_model::read_text_input;

use crate::reader::{Reader, SceneError, SceneErrors, Table, file_name_problem, read_with};
use crate::settings::Setting;
use crate::types::Scene;

/// Reads and validates a scene file.
pub fn load_scene(path: impl AsRef<Path>) -> Result<Scene, SceneErrors> {
    load_scene_with(path, &[])
}

/// Reads a scene file with `key=value` settings overriding its keys (see
/// [`parse_scene_with`]).
pub fn load_scene_with(path: impl AsRef<Path>, settings: &[String]) -> Result<Scene, SceneErrors> {
    let path = path.as_ref();
    let text = read_text_input(path, Scene::MAX_FILE_BYTES).map_err(|e| {
        SceneErrors(vec![SceneError {
            source: path.to_path_buf(),
            line: 1,
            column: 1,
            context: String::new(),
            message: format!("cannot read scene file: {e}"),
            setting: None,
        }])
    })?;
    parse_scene_with(&text, path, settings)
}

/// Validates scene text; `source` names it in messages and anchors relative robot paths.
pub fn parse_scene(text: &str, source: &Path) -> Result<Scene, SceneErrors> {
    parse_scene_with(text, source, &[])
}

/// Validates scene text after applying `key=value` settings (the CLI's `--set`): a dotted
/// key path (`controller.stiffness=400`; an array of tables takes an element's name or
/// index, `camera.kinect.noise.axial=false`) and a TOML value (a value that is not TOML is
/// taken as a string). Settings are validated like keys in the file; their errors name the
/// setting.
pub fn parse_scene_with(
    text: &str,
    source: &Path,
    settings: &[String],
) -> Result<Scene, SceneErrors> {
    let mut errors = match validate(text, source, settings) {
        Ok(scene) => return Ok(scene),
        Err(errors) => errors,
    };
    // A problem at a place in the file that the file alone does not have follows from the
    // settings: say which.
    if !settings.is_empty() {
        let alone = validate(text, source, &[])
            .err()
            .map_or(Vec::new(), |e| e.0);
        let named: Vec<String> = settings.iter().map(|s| format!("--set {s}")).collect();
        for error in errors.0.iter_mut() {
            if error.setting.is_none() && !alone.contains(error) {
                error.message += &format!(" (after {})", named.join(", "));
            }
        }
    }
    Err(errors)
}

/// Parses and validates `text` with `settings` applied.
fn validate(text: &str, source: &Path, settings: &[String]) -> Result<Scene, SceneErrors> {
    let settings = Setting::prepare(settings, text.len());
    let mut reader = Reader::new(text, source);
    for s in &settings {
        reader.add_setting(s.region.clone(), s.argument.clone());
    }
    read_with(
        reader,
        text,
        |document, reader| crate::settings::apply(document, &settings, reader),
        |root| build(root, source),
        "the scene",
    )
}

/// The whole scene: its sections in the order the format lists them.
fn build(root: &Table<'_, '_>, source: &Path) -> Option<Scene> {
    if let Some((_, span)) = root.raw("family") {
        // A scenario family has its own format and commands: say so, not that its every
        // table is an unknown key.
        root.error(
            &span,
            "this is a scenario family, not a scene: `workcell sweep` runs it and `workcell \
             falsify` searches it (docs/benchmarks.md)",
        );
        root.skip_unknown_keys();
        return None;
    }
    let header = header(root, source);
    let robot = robot::section(root, source);
    // Entries in error are left out; cross-checks know their names, so that an entry's
    // own error is not echoed by the checks that refer to it.
    let step = header.as_ref().and_then(|h| h.step);
    let (cameras, camera_names) = camera::section(root, step);
    let mut names: HashSet<String> = HashSet::new();
    let obstacles = named_entries(root, "obstacle", &mut names, objects::obstacle);
    let people = named_entries(root, "person", &mut names, people::person);
    let controller = controller::section(root, robot.as_ref(), &camera_names);
    let perception = perception::section(root, &cameras, &camera_names);
    let record = record::section(root);
    let ssm = ssm::section(root);
    let model = robot.as_ref().map(|r| &r.model);
    let expectations = expect::section(root, model, &obstacles, &people, &names);
    let header = header?;
    Some(Scene {
        source: source.to_path_buf(),
        name: header.name,
        description: header.description,
        step: header.step?,
        ticks: header.ticks?,
        seed: header.seed,
        floor: header.floor,
        robot: robot?,
        cameras,
        obstacles,
        people,
        controller: controller?,
        perception: perception?,
        record,
        ssm: ssm?,
        expectations,
    })
}

/// What `[scene]` says.
struct Header {
    name: String,
    description: String,
    step: Option<f64>,
    ticks: Option<u64>,
    seed: u64,
    floor: bool,
}

/// `[scene]` (required): name, description, duration and step, seed, floor. The name
/// defaults to the file's stem.
fn header(root: &Table<'_, '_>, source: &Path) -> Option<Header> {
    let default_name = || {
        source
            .file_stem()
            .map_or("scene".into(), |s| s.to_string_lossy().into_owned())
    };
    let Some(s) = root.opt_table("scene", "[scene]") else {
        root.error(
            &(0..0),
            "missing required table [scene] (name, duration, step, seed)",
        );
        return Some(Header {
            name: default_name(),
            description: String::new(),
            step: None,
            ticks: None,
            seed: Scene::DEFAULT_SEED,
            floor: Scene::DEFAULT_FLOOR,
        });
    };
    let name = s.opt_str("name").and_then(|(name, span)| {
        let problem = file_name_problem(name);
        if let Some(problem) = &problem {
            s.error(
                &span,
                format!("`name` = {name:?} {problem}: it names the run's files (out/<name>.rrd)"),
            );
        }
        problem.is_none().then(|| name.to_string())
    });
    let description = s.opt_str("description").map(|v| v.0.trim().to_string());
    let floor = s.bool_or("floor", Scene::DEFAULT_FLOOR);
    let duration = s.positive("duration", None);
    let step = s.positive("step", Some(Scene::DEFAULT_STEP));
    let seed = s.opt_u64("seed").map_or(Scene::DEFAULT_SEED, |v| v.0);
    let ticks = match (duration, step) {
        (Some(d), Some(h)) => match Scene::ticks_for(d, h) {
            Ok(ticks) => Some(ticks),
            Err(message) => {
                let span = s.raw("duration").map_or(s.span(), |v| v.1);
                s.error(&span, message);
                None
            }
        },
        _ => None,
    };
    s.finish();
    Some(Header {
        name: name.unwrap_or_else(default_name),
        description: description.unwrap_or_default(),
        step,
        ticks,
        seed,
        floor,
    })
}

/// Reads every `[[kind]]` table: a required, unique `name` (shared between obstacles and
/// people), then the entry itself.
fn named_entries<'r, 'i, T>(
    root: &Table<'r, 'i>,
    kind: &str,
    names: &mut HashSet<String>,
    build: impl Fn(&Table<'r, 'i>, &str) -> Option<T>,
) -> Vec<T> {
    let mut entries = Vec::new();
    for mut t in root.tables(kind, kind) {
        let name = t.str("name", "a unique name");
        if let Some(n) = name {
            t.set_context(format!("{kind} \"{n}\""));
            if !names.insert(n.to_string()) {
                let span = t.raw("name").map_or(t.span(), |v| v.1);
                t.error(
                    &span,
                    format!(
                        "another object is already named \"{n}\" ({kind} names must be unique \
                         among obstacles and people)"
                    ),
                );
            }
        }
        let entry = build(&t, name.unwrap_or(""));
        t.finish();
        entries.extend(entry);
    }
    entries
}
