//! Sharded runs: `--shard K/N` runs the K-th of N deterministic parts of a command's work and
//! prints a part file (one JSON object) on stdout; `glint merge` reads every part and prints
//! exactly what the unsharded command prints.
//!
//! A command's work is a list of units (chunks of slices, streams of pixels, grid points) that
//! the unsharded run already folds in order; shard K of N takes the units
//! `⌊(K−1)·U/N⌋..⌊K·U/N⌋`. A part carries the command, its arguments (without `--shard`), its
//! shard and the number of units, and its partial aggregates per unit where the fold's order
//! matters (floating-point sums), so that the merge folds the same values in the same order.

use crate::error::{Error, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Version of the part file layout.
pub const PART_FORMAT: u32 = 1;

/// `--shard K/N`: the K-th (from 1) of N parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, from 1.
    pub index: usize,
    /// N.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> std::result::Result<Shard, String> {
        let bad = || format!("`{text}` is not K/N with whole numbers 1 <= K <= N (e.g. 2/8)");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// The units of `units` this shard runs: `⌊(K−1)·U/N⌋..⌊K·U/N⌋` (empty when N > U and
    /// this shard gets none).
    pub fn range(&self, units: usize) -> Range<usize> {
        let at = |k: usize| (k as u128 * units as u128 / self.count as u128) as usize;
        at(self.index - 1)..at(self.index)
    }
}

/// One part file: what ran and what it found.
#[derive(Debug, Serialize, Deserialize)]
pub struct Part<T> {
    /// [`PART_FORMAT`].
    pub glint_part: u32,
    /// The glint version that wrote it.
    pub version: String,
    /// The subcommand (`accuracy`, `stress`, `sweep`, `render`).
    pub command: String,
    /// Its arguments as given, without `--shard`.
    pub args: Vec<String>,
    /// Which part this is.
    pub shard: Shard,
    /// The number of units the whole run has.
    pub units: usize,
    /// What this part's units found.
    pub data: T,
}

/// The arguments of this process after the subcommand, without `--shard K/N` and
/// `--part FILE`.
pub fn invocation() -> Vec<String> {
    let mut out = Vec::new();
    let mut args = std::env::args().skip(2);
    while let Some(a) = args.next() {
        if a == "--shard" || a == "--part" {
            args.next();
        } else if !(a.starts_with("--shard=") || a.starts_with("--part=")) {
            out.push(a);
        }
    }
    out
}

/// Writes the part of `command` for `shard`, one JSON object, to `file` (whole or not at all)
/// or else on stdout.
pub fn write_part<T: Serialize>(
    command: &str,
    shard: Shard,
    units: usize,
    data: T,
    file: Option<&Path>,
) -> Result<()> {
    let part = Part {
        glint_part: PART_FORMAT,
        version: env!("CARGO_PKG_VERSION").to_string(),
        command: command.to_string(),
        args: invocation(),
        shard,
        units,
        data,
    };
    let mut text = serde_json::to_string(&part).expect("part files serialise");
    text.push('\n');
    match file {
        Some(path) => crate::output::atomic::write(path, text.as_bytes()),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

/// Every part of one sharded run, checked to belong together, in shard order.
#[derive(Debug)]
pub struct Parts {
    /// The subcommand.
    pub command: String,
    /// Its arguments, without `--shard`.
    pub args: Vec<String>,
    /// The number of units of the whole run.
    pub units: usize,
    /// Each part's file and data, shard 1 first.
    pub parts: Vec<(PathBuf, serde_json::Value)>,
}

impl Parts {
    /// Reads the part files; they must be of one command with the same arguments, and hold
    /// every shard 1..=N once. Errors name the file.
    pub fn read(paths: &[PathBuf]) -> Result<Parts> {
        let mut read: Vec<(PathBuf, Part<serde_json::Value>)> = Vec::new();
        for path in paths {
            let err = |m: String| Error::new(m).in_file(path.display().to_string());
            let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read", e))?;
            let part: Part<serde_json::Value> = serde_json::from_str(&text).map_err(|e| {
                err(format!(
                    "not a part file of `glint … --shard K/N` ({e}; was the run interrupted?)"
                ))
            })?;
            if part.glint_part != PART_FORMAT || part.version != env!("CARGO_PKG_VERSION") {
                return Err(err(format!(
                    "written by glint {} (part format {}); this is glint {} (part format {PART_FORMAT})",
                    part.version,
                    part.glint_part,
                    env!("CARGO_PKG_VERSION")
                )));
            }
            if let Some((first, p)) = read.first() {
                let differs = if p.command != part.command {
                    Some(format!(
                        "is a part of `glint {}`, {} of `glint {}`",
                        part.command,
                        first.display(),
                        p.command
                    ))
                } else if p.args != part.args {
                    Some(format!(
                        "was run with the arguments `{}`, {} with `{}`",
                        part.args.join(" "),
                        first.display(),
                        p.args.join(" ")
                    ))
                } else if p.shard.count != part.shard.count || p.units != part.units {
                    Some(format!(
                        "is shard {} of {} units, {} is shard {} of {} units",
                        part.shard,
                        part.units,
                        first.display(),
                        p.shard,
                        p.units
                    ))
                } else {
                    None
                };
                if let Some(m) = differs {
                    return Err(err(m));
                }
            }
            if let Some((other, _)) = read.iter().find(|(_, p)| p.shard == part.shard) {
                return Err(err(format!(
                    "is shard {}, as is {}: each shard once",
                    part.shard,
                    other.display()
                )));
            }
            read.push((path.clone(), part));
        }
        let Some((_, first)) = read.first() else {
            return Err(Error::new("no part files given"));
        };
        let count = first.shard.count;
        let missing: Vec<String> = (1..=count)
            .filter(|&k| !read.iter().any(|(_, p)| p.shard.index == k))
            .map(|k| format!("{k}/{count}"))
            .collect();
        if !missing.is_empty() {
            return Err(Error::new(format!(
                "shard{} {} of `glint {}` missing (given: {})",
                if missing.len() > 1 { "s" } else { "" },
                missing.join(", "),
                first.command,
                read.iter()
                    .map(|(f, p)| format!("{} = {}", f.display(), p.shard))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        let (command, args, units) = (first.command.clone(), first.args.clone(), first.units);
        read.sort_by_key(|(_, p)| p.shard.index);
        Ok(Parts {
            command,
            args,
            units,
            parts: read.into_iter().map(|(f, p)| (f, p.data)).collect(),
        })
    }

    /// Each part's data as `T`, shard 1 first; `units` is what the merging command counts,
    /// checked against the parts' (the pipeline or scene may have changed since).
    pub fn data<T: DeserializeOwned>(&self, units: usize) -> Result<Vec<T>> {
        if units != self.units {
            return Err(Error::new(format!(
                "the parts cover {} units of work, `glint {}` with these arguments now has {} (did the pipeline or scene change?)",
                self.units, self.command, units
            ))
            .in_file(self.parts[0].0.display().to_string()));
        }
        self.parts
            .iter()
            .map(|(path, data)| {
                T::deserialize(data).map_err(|e| {
                    Error::new(format!("part data of `glint {}`: {e}", self.command))
                        .in_file(path.display().to_string())
                })
            })
            .collect()
    }
}
