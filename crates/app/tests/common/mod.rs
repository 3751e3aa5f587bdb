//! Running the `workcell` binary as a user does.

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
