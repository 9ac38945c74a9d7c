//! Every validation error, from a broken netlist in `tests/bad/` whose first line says the exact
//! error text glint must give; and the same errors through the command line.

use std::path::Path;
use std::process::Command;

const EXPECT: &str = "// error: ";

fn bad_files() -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir("tests/bad")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_broken_netlist_gives_its_error() {
    let files = bad_files();
    assert!(files.len() >= 25, "the corpus shrank to {}", files.len());
    let mut failures = Vec::new();
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let want = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix(EXPECT))
            .unwrap_or_else(|| panic!("{} must start with `{EXPECT}<the error>`", path.display()));
        match glint::netlist::load(path.to_str().unwrap()) {
            Ok(_) => failures.push(format!("{}: loaded, expected: {want}", path.display())),
            Err(e) if e.to_string() != want => {
                failures.push(format!("{}:\n  got:  {e}\n  want: {want}", path.display()))
            }
            Err(_) => {}
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn good_netlists_load_and_flatten() {
    let small = glint::netlist::load("tests/good_small.ron").unwrap();
    assert_eq!(small.nodes.len(), 5);
    assert_eq!(small.registers.len(), 2);
    let parent = glint::netlist::load("tests/good_parent.ron").unwrap();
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
    let dir = std::env::temp_dir().join(format!("glint-validation-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = std::fs::canonicalize("tests/bad/unknown_signal.ron").unwrap();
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
            && stderr.contains("unknown_signal.ron:14:37: component `mul` port `b`"),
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
