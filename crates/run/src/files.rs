//! Output files: their folders made, and a clear message when a path cannot hold a file.

use std::fs::File;
use std::path::Path;

/// Makes the folders `path` goes in. A folder that cannot be made because a part of the
/// path is a file says which part.
pub fn make_parent_dirs(path: &Path) -> Result<(), String> {
    let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) else {
        return Ok(());
    };
    std::fs::create_dir_all(dir).map_err(|e| match dir.ancestors().find(|a| a.is_file()) {
        Some(file) => format!(
            "cannot make the folder {}: {} is a file",
            dir.display(),
            file.display()
        ),
        None => format!("cannot make the folder {}: {e}", dir.display()),
    })
}

/// Creates (or empties) the file at `path`, with its folders.
pub fn create_file(path: &Path) -> Result<File, String> {
    make_parent_dirs(path)?;
    if path.is_dir() {
        return Err(format!("{} is a folder, not a file", path.display()));
    }
    File::create(path).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// True when `a` and `b` name the same existing file: through a symbolic link, or a hard
/// link (the same file under two names).
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Where a file is written before it is renamed to `path`: beside it, hidden, named for
/// this process, so that `path` is whole whenever it exists and two writers never share one.
pub fn writing_path(path: &Path) -> std::path::PathBuf {
    static WRITERS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let writer = WRITERS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("output");
    path.with_file_name(format!(".{name}.{}-{writer}.writing", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_below_a_file_names_the_file() {
        let dir = std::env::temp_dir().join(format!("workcell-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("scene.toml");
        std::fs::write(&file, "x").unwrap();
        let error = create_file(&file.join("out/run.rrd")).unwrap_err();
        assert!(error.contains("scene.toml is a file"), "{error}");
        assert!(same_file(&file, &dir.join(".").join("scene.toml")));
        assert!(!same_file(&file, &dir.join("absent.toml")));
        // A hard link is the same file under another name.
        let linked = dir.join("linked.json");
        std::fs::hard_link(&file, &linked).unwrap();
        assert!(same_file(&file, &linked));
        assert!(create_file(&dir.join("sub/m.json")).is_ok());
        std::fs::remove_dir_all(&dir).ok();
    }
}
