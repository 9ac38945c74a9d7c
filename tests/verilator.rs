//! Verilator lints the exported Verilog with every warning on and no waivers: every shipped
//! pipeline, flat and with ROMs as modules, and random pipelines of every component kind.

mod common;

use common::hdl::*;
use common::netlists::{self, Profile};
use glint::export::verilog::Options;
use glint::netlist::Netlist;
use std::path::Path;
use std::process::Command;

/// Lints `net`'s export in `dir`, as SystemVerilog (Verilator's default) and as Verilog-2005.
fn lint(verilator: &Path, net: &Netlist, dir: &Path, options: &Options, context: &str) {
    let file = export(net, dir, options);
    for language in [None, Some("1364-2005")] {
        let mut cmd = Command::new(verilator);
        cmd.current_dir(dir).args(["--lint-only", "-Wall"]);
        if let Some(l) = language {
            cmd.args(["--default-language", l]);
        }
        cmd.arg(&file);
        let out = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success() && stderr.trim().is_empty(),
            "{context}: verilator --lint-only -Wall{} {}:\n{stderr}",
            language.map_or(String::new(), |l| format!(" --default-language {l}")),
            file.display()
        );
    }
}

#[test]
fn shipped_pipelines_lint_clean() {
    let Some(verilator) = tool("verilator") else {
        return;
    };
    for net in shipped() {
        let dir = scratch(&format!("verilator-{}", net.name));
        lint(&verilator, &net, &dir, &Options::default(), &net.name);
        let roms = Options { rom_modules: true };
        lint(
            &verilator,
            &net,
            &dir,
            &roms,
            &format!("{} with ROM modules", net.name),
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn awkward_names_lint_clean() {
    let Some(verilator) = tool("verilator") else {
        return;
    };
    let dir = scratch("verilator-names");
    let net = awkward_names(&dir);
    lint(&verilator, &net, &dir, &Options::default(), "awkward names");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn random_pipelines_lint_clean() {
    let Some(verilator) = tool("verilator") else {
        return;
    };
    let dir = scratch("verilator-random");
    for seed in 0..24u64 {
        let profile = if seed % 3 == 2 {
            Profile::Wide
        } else {
            Profile::Narrow
        };
        let net = netlists::load(&dir, seed, 50, profile);
        let context = format!("random pipeline {seed}");
        lint(&verilator, &net, &dir, &Options::default(), &context);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
