//! Running the `workcell` binary as a user does.

#![allow(dead_code)]

use std::process::Command;

/// Runs `workcell` with `args`; returns (exit code, stdout, stderr).
pub fn workcell(args: &[&str]) -> (i32, String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_workcell"))
        .args(args)
        .output()
        .expect("run workcell");
    (
        output.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// Writes `text` as the scene file `<name>.toml` in a folder of this test process.
pub fn scene_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("workcell-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}
