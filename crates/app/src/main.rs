//! `workcell`: the command-line program.

mod bench_sensor;
mod check;
mod inspect;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Collaborative-robot safety simulator.
#[derive(Debug, Parser)]
#[command(name = "workcell", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print a robot's joints, masses and, at a configuration, its EE pose, Jacobian,
    /// mass matrix and gravity torques.
    Inspect(inspect::InspectArgs),
    /// Validate a scene file: print a summary, or every error with file:line:column.
    Check(check::CheckArgs),
    /// Time one camera frame of a scene: the renderer, ideal and with the scene's noise,
    /// on 1 and 2 threads, against a per-pixel ray cast through the physics engine.
    BenchSensor(bench_sensor::BenchSensorArgs),
}

/// Exit code for bad input (files, arguments), as for clap's own usage errors.
const EXIT_BAD_INPUT: u8 = 2;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(args) => inspect::run(&args),
        Command::Check(args) => check::run(&args),
        Command::BenchSensor(args) => bench_sensor::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            for line in message.lines() {
                eprintln!("error: {line}");
            }
            ExitCode::from(EXIT_BAD_INPUT)
        }
    }
}
