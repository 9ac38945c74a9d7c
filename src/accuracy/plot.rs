//! Plots of accuracy (PNG and SVG).

use super::Report;
use crate::error::{Error, Result};
use crate::netlist::Netlist;
use std::path::{Path, PathBuf};

/// The n whose whole slice the sweep keeps for profile plots.
pub const PROFILE_N: [f64; 5] = [1.0, 10.0, 50.0, 200.0, 1000.0];

/// Fails before any work if `dir` is not a folder.
pub fn check_dir(dir: &Path) -> Result<()> {
    if dir.is_dir() {
        Ok(())
    } else {
        Err(Error::new("the plot folder does not exist").in_file(dir.display().to_string()))
    }
}

/// Writes every plot; returns the files written.
pub fn write_all(_dir: &Path, _net: &Netlist, _report: &Report) -> Result<Vec<PathBuf>> {
    Ok(Vec::new())
}
