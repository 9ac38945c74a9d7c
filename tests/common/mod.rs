//! Helpers shared by the integration tests: external tools, the `glint` binary, traces, and
//! (in [`netlists`] and [`stimuli`]) the one random netlist generator and the one random
//! stimulus.
#![allow(dead_code)]

pub mod hdl;
pub mod netlists;
pub mod stimuli;

#[allow(unused_imports)] // each test file uses its own part
pub use stimuli::{edge_codes, random_stimulus, Stimuli};

use glint::error::Result;
use glint::sim::Trace;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The tool's path, or `None` (after saying so) when it is not on PATH. With
/// `GLINT_REQUIRE_TOOLS=1` (as CI sets) a missing tool fails the test instead, so a CI run can
/// never skip a cross-check silently.
pub fn tool(name: &str) -> Option<PathBuf> {
    let found = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|dir| dir.join(name))
            .find(|p| p.is_file())
    });
    if found.is_none() {
        if std::env::var("GLINT_REQUIRE_TOOLS").as_deref() == Ok("1") {
            panic!("`{name}` is not on PATH and GLINT_REQUIRE_TOOLS=1");
        }
        eprintln!("skipped: `{name}` is not on PATH");
    }
    found
}

/// Whether an external tool is on PATH (see [`tool`]).
pub fn have_tool(name: &str) -> bool {
    tool(name).is_some()
}

/// Runs the `glint` binary in `dir`.
pub fn glint(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// The stdout of a run that must have succeeded.
pub fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// A fresh, empty temporary folder for one test, removed with what it holds when dropped (a
/// failing test's folder goes too: its assertion names what it needs).
pub fn temp_dir(test: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("glint-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// A test's temporary folder (see [`temp_dir`]).
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Records every signal's code at every cycle.
#[derive(Default)]
pub struct Recorder {
    /// (cycle, values) per traced cycle.
    pub cycles: Vec<(u64, Vec<u64>)>,
    /// The cycle count `finish` was given.
    pub finished: Option<u64>,
}

impl Trace for Recorder {
    fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()> {
        self.cycles.push((cycle, values.to_vec()));
        Ok(())
    }
    fn finish(&mut self, cycles: u64) -> Result<()> {
        self.finished = Some(cycles);
        Ok(())
    }
}

/// Feeds two traces at once.
pub struct Tee<'a>(pub &'a mut dyn Trace, pub &'a mut dyn Trace);

impl Trace for Tee<'_> {
    fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()> {
        self.0.cycle(cycle, values)?;
        self.1.cycle(cycle, values)
    }
    fn finish(&mut self, cycles: u64) -> Result<()> {
        self.0.finish(cycles)?;
        self.1.finish(cycles)
    }
}
