//! workcell-app: what the `workcell` commands do, as a library the thin commands of
//! `src/cli/` call: the [`studies`] over many runs (sweeps, reports, falsification, around
//! one table and one plot module), a robot model at a glance ([`inspect`]), the speed
//! measurements ([`bench`]) and the scene listing ([`listing`]). Running one scene is
//! `workcell-run`'s.

pub mod bench;
pub mod inspect;
pub mod listing;
pub mod signals;
pub mod studies;

use std::path::Path;

use workcell_scene::{Scene, load_scene_with};

/// Loads a scene with `key=value` settings, or gives every error and their count as the
/// message.
pub fn load_scene(path: &Path, settings: &[String]) -> Result<Scene, String> {
    load_scene_with(path, settings).map_err(|errors| {
        let count = errors.0.len();
        format!(
            "{errors}\n{count} error{} in {}",
            if count == 1 { "" } else { "s" },
            path.display()
        )
    })
}
