//! `--json` outputs held byte for byte: the typed reports must keep every key, value and
//! number as the hand-built JSON gave them (the files under tests/fixtures/json/ were written
//! by the build before the reports were typed; `list.json` adds the two paper pipelines).
//! `GLINT_BLESS=1 cargo test --test json_outputs` rewrites them after an intended change.

use std::process::Command;

fn check(file: &str, args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let path = format!("tests/fixtures/json/{file}");
    if std::env::var("GLINT_BLESS").is_ok_and(|v| v == "1") {
        std::fs::write(&path, &out.stdout).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path).unwrap();
    assert_eq!(String::from_utf8(out.stdout).unwrap(), want, "{path}");
}

#[test]
fn check_json_is_unchanged() {
    check("check_fig5_exp2.json", &["check", "fig5_exp2", "--json"]);
    check("check_fig2_cosn.json", &["check", "fig2_cosn", "--json"]);
}

#[test]
fn list_json_is_unchanged() {
    check("list.json", &["list", "--json"]);
}

#[test]
fn report_json_is_unchanged() {
    check(
        "report_fig5_exp2.json",
        &["report", "fig5_exp2", "--no-yosys", "--json"],
    );
}
