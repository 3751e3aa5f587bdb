//! The scenes in a folder with their one-line descriptions (`workcell list`).

use std::path::{Path, PathBuf};

use workcell_scene::{Scene, load_scene};

/// The first comment line of a scene file, for scenes without a `description`.
fn leading_comment(text: &str) -> Option<String> {
    text.lines()
        .map(str::trim)
        .take_while(|l| l.starts_with('#') || l.is_empty())
        .find_map(|l| l.strip_prefix('#').map(str::trim).filter(|l| !l.is_empty()))
        .map(str::to_string)
}

/// The scene files of `dir`, one line each: the file, then its description and duration
/// (or why it does not load), in columns.
pub fn list(dir: &Path) -> Result<Vec<String>, String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(format!("{}: no scene files (*.toml)", dir.display()));
    }
    let rows: Vec<(String, String)> = files
        .iter()
        .map(|path| {
            let file = path.display().to_string();
            let line = match load_scene(path) {
                Ok(scene) if !scene.description.is_empty() => format!(
                    "{} ({:.1} s)",
                    scene.description,
                    scene.ticks as f64 * scene.step
                ),
                Ok(scene) => {
                    let text = workcell_model::read_text_input(path, Scene::MAX_FILE_BYTES)
                        .unwrap_or_default();
                    format!(
                        "{} ({:.1} s)",
                        leading_comment(&text).unwrap_or_else(|| "(no description)".into()),
                        scene.ticks as f64 * scene.step
                    )
                }
                Err(errors) => format!(
                    "INVALID ({} error{}: workcell check {file})",
                    errors.0.len(),
                    if errors.0.len() == 1 { "" } else { "s" }
                ),
            };
            (file, line)
        })
        .collect();
    let width = rows
        .iter()
        .map(|(f, _)| f.chars().count())
        .max()
        .unwrap_or(0);
    Ok(rows
        .into_iter()
        .map(|(file, line)| format!("{file:<width$}  {line}"))
        .collect())
}
