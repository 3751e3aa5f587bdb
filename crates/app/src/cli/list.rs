//! `workcell list`: the scenes in a folder ([`workcell_app::listing`]).

use std::path::PathBuf;

use clap::Args;

#[derive(Debug, Args)]
pub struct ListArgs {
    /// The folder to list.
    #[arg(long, default_value = "scenes")]
    pub dir: PathBuf,
}

pub fn run(args: &ListArgs) -> Result<(), String> {
    for line in workcell_app::listing::list(&args.dir)? {
        say!("{line}");
    }
    Ok(())
}
