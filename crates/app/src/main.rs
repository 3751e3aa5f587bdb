//! `workcell`: the command-line program.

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
}

/// Exit code for bad input (files, arguments), as for clap's own usage errors.
const EXIT_BAD_INPUT: u8 = 2;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(args) => inspect::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
    }
}
