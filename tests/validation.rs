//! Good netlists load and flatten; validation errors through the command line (every broken
//! netlist's exact error is checked in tests/fixtures.rs).

mod common;

use std::path::Path;
use std::process::Command;

#[test]
fn good_netlists_load_and_flatten() {
    let small = glint::netlist::load("tests/fixtures/good/small.ron").unwrap();
    assert_eq!(small.nodes.len(), 5);
    assert_eq!(small.registers.len(), 2);
    let parent = glint::netlist::load("tests/fixtures/good/parent.ron").unwrap();
    let names: Vec<&str> = parent.nodes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(
        names,
        ["sub.half", "sub.mul", "sub.mux", "sub.v1", "sub.r_y"]
    );
    // The instance's inputs are the parent's signals, under their instance names.
    let alias = |name: &str| {
        parent
            .aliases
            .iter()
            .find(|a| a.name == name)
            .unwrap()
            .signal
    };
    assert_eq!(alias("sub.x"), parent.input("x").unwrap().signal);
    assert_eq!(alias("sub.in_valid"), parent.in_valid);
    assert_eq!(parent.output("y").unwrap().signal, alias("sub.y"));
}

fn glint(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

#[test]
fn the_command_line_fails_cleanly_and_writes_nothing() {
    let dir = common::temp_dir("validation");
    let bad = std::fs::canonicalize("tests/fixtures/bad/unknown_signal.ron").unwrap();
    let out = glint(
        &[
            "sim",
            bad.to_str().unwrap(),
            "--vcd",
            "w.vcd",
            "--out",
            "r.csv",
        ],
        &dir,
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty(), "nothing on stdout");
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.starts_with("error: ")
            && stderr.contains("unknown_signal.ron:13:37: component `mul` port `b`"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "no output file, not even a temporary"
    );
    // --json does not change where errors go.
    let out = glint(&["check", bad.to_str().unwrap(), "--json"], &dir);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}
