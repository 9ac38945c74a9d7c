//! Helpers shared by the integration tests.
#![allow(dead_code)]

use glint::error::Result;
use glint::sim::Trace;
use std::path::PathBuf;
use std::process::Command;

/// Whether an external tool is on PATH. When it is not and `GLINT_REQUIRE_TOOLS=1` (as CI
/// sets), that is a failure, so a CI run can never skip a cross-check silently.
pub fn have_tool(name: &str) -> bool {
    let found = Command::new("sh")
        .args(["-c", &format!("command -v {name}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !found && std::env::var("GLINT_REQUIRE_TOOLS").is_ok_and(|v| v == "1") {
        panic!("{name} is not installed, and GLINT_REQUIRE_TOOLS=1");
    }
    if !found {
        eprintln!("skipping: {name} is not installed");
    }
    found
}

/// A fresh, empty temporary folder for one test.
pub fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("glint-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Records every signal's code at every cycle.
#[derive(Default)]
pub struct Recorder {
    pub cycles: Vec<Vec<u64>>,
}

impl Trace for Recorder {
    fn cycle(&mut self, _: u64, values: &[u64]) -> Result<()> {
        self.cycles.push(values.to_vec());
        Ok(())
    }
    fn finish(&mut self, _: u64) -> Result<()> {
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
