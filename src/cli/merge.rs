//! `glint merge`: the part files of a sharded run (`--shard K/N`) combined into exactly what
//! the unsharded command prints and writes.

use super::{accuracy, render, stress, sweep, Cli, Command};
use crate::error::{Error, Result};
use crate::shard::Parts;
use clap::{Args, Parser};
use std::path::PathBuf;

/// Arguments of `glint merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The part files of one sharded run, each shard once, in any order.
    #[arg(required = true, value_name = "PART")]
    pub parts: Vec<PathBuf>,
}

/// Runs `glint merge`.
pub fn run(args: MergeArgs) -> Result<()> {
    let parts = Parts::read(&args.parts)?;
    let first = parts.parts[0].0.display().to_string();
    let argv = ["glint".to_string(), parts.command.clone()]
        .into_iter()
        .chain(parts.args.iter().cloned());
    let cli = Cli::try_parse_from(argv).map_err(|e| {
        Error::new(format!(
            "the parts' command line `glint {} {}` does not parse: {}",
            parts.command,
            parts.args.join(" "),
            e.to_string().lines().next().unwrap_or_default()
        ))
        .in_file(first.clone())
    })?;
    match cli.command {
        Command::Accuracy(a) => accuracy::merge(a, &parts),
        Command::Render(a) => render::merge(a, &parts),
        Command::Stress(a) => stress::merge(a, &parts),
        Command::Sweep(a) => sweep::merge(a, &parts),
        _ => Err(Error::new(format!(
            "`glint {}` has no sharded runs to merge",
            parts.command
        ))
        .in_file(first)),
    }
}
