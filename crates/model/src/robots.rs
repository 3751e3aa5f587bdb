//! Where robot descriptions live: `assets/robots/<name>.urdf`.

use std::path::{Path, PathBuf};

use crate::error::{Location, ModelError};

/// The robots shipped in `assets/robots/`.
pub const BUILTIN: [&str; 4] = ["iiwa14", "baxter_right_arm", "anthro7", "planar3"];

/// The robot asset directory: `$WORKCELL_ASSETS/robots` if that variable is set, else the
/// `assets/robots` folder of the workspace this crate was built in.
pub fn asset_dir() -> PathBuf {
    let dir = match std::env::var_os("WORKCELL_ASSETS") {
        Some(dir) => PathBuf::from(dir).join("robots"),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/robots"),
    };
    let dir = dir.canonicalize().unwrap_or(dir);
    // Shown relative to the working directory when it lies below it.
    match std::env::current_dir() {
        Ok(cwd) => dir.strip_prefix(&cwd).map(Path::to_path_buf).unwrap_or(dir),
        Err(_) => dir,
    }
}

/// Turns a robot name or a path into a URDF path.
///
/// Anything that ends in `.urdf` or contains a path separator is a path; anything else is
/// a name looked up as `<asset_dir>/<name>.urdf`. An unknown name is an error that lists
/// the robots that exist.
pub fn resolve(name_or_path: &str) -> Result<PathBuf, ModelError> {
    let looks_like_path = name_or_path.ends_with(".urdf")
        || name_or_path.contains('/')
        || name_or_path.contains(std::path::MAIN_SEPARATOR);
    if looks_like_path {
        return Ok(PathBuf::from(name_or_path));
    }
    let dir = asset_dir();
    let path = dir.join(format!("{name_or_path}.urdf"));
    if path.is_file() {
        return Ok(path);
    }
    let mut known: Vec<String> = std::fs::read_dir(&dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .filter_map(|e| {
                    let p = e.path();
                    if p.extension()? != "urdf" {
                        return None;
                    }
                    Some(p.file_stem()?.to_string_lossy().into_owned())
                })
                .collect()
        })
        .unwrap_or_default();
    known.sort();
    Err(ModelError::Io {
        location: Location {
            source: path,
            line: None,
            column: None,
        },
        message: format!(
            "no robot named \"{name_or_path}\" (known robots: {}; or give a path to a .urdf file)",
            if known.is_empty() {
                "none found".to_string()
            } else {
                known.join(", ")
            }
        ),
    })
}
