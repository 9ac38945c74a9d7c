//! `glint stress` from the outside: the exit status gates on the checks, `--json` is one object
//! with the counts, the text names each violation with its inputs and cycles, and the bytes are
//! the same whatever the number of threads.

use std::process::{Command, Output};

fn glint(args: &[&str], threads: Option<&str>) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_glint"));
    command.args(args);
    if let Some(t) = threads {
        command.env("RAYON_NUM_THREADS", t);
    }
    command.output().expect("glint runs")
}

fn json_of(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

#[test]
fn a_clean_pipeline_exits_zero_with_the_counts() {
    let out = glint(&["stress", "exp2_pwl8", "--json"], None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json_of(&out);
    assert_eq!(v["inputs_checked"], 65537);
    for key in [
        "range_violations",
        "fixed_point_violations",
        "monotonic_violations",
        "overflow_events",
    ] {
        assert_eq!(v[key], 0, "{key}");
    }
    assert_eq!(v["passed"], true);
    assert_eq!(v["latency"], 3);
    assert_eq!(v["accuracy"][0]["figure"], "max_rel_highlight");
    assert_eq!(v["accuracy"][0]["holds"], true);
    let knobs = v["widths"]["knobs"].as_array().unwrap();
    assert!(!knobs.is_empty());
    assert!(v["signals"]
        .as_array()
        .unwrap()
        .iter()
        .any(|s| s["name"] == "p"));
}

#[test]
fn violations_exit_non_zero_and_are_named() {
    let out = glint(
        &["stress", "tests/fixtures/stress/wrap.ron", "--json"],
        None,
    );
    assert_eq!(out.status.code(), Some(1));
    let v = json_of(&out);
    assert_eq!(v["passed"], false);
    assert_eq!(v["overflow_events"], 17);
    assert_eq!(v["monotonic_violations"], 1);
    assert_eq!(v["monotonic_listed"][0]["to"]["inputs"]["x"], -1.0);
    assert_eq!(v["monotonic_listed"][0]["to"]["in_cycle"], 48);
    assert_eq!(v["monotonic_listed"][0]["to"]["out_cycle"], 50);
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.contains("tests/fixtures/stress/wrap.ron: stress checks failed: 1 fixed-point violations, 1 monotonic violations, 17 overflow events"),
        "{stderr}"
    );
    let text = glint(&["stress", "tests/fixtures/stress/wrap.ron"], None);
    assert_eq!(text.status.code(), Some(1));
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(text.contains("wrapped at x=-1 (cycles 48→50)"), "{text}");
    assert!(
        text.contains("x = 0 gives 1  x=0 (cycles 64→66)  0.25"),
        "{text}"
    );
    assert!(text.contains("FAIL: 1 fixed-point violations"), "{text}");
}

#[test]
fn same_bytes_whatever_the_thread_count() {
    let args = [
        "stress",
        "fig2_cosn",
        "--n",
        "0,1,36,37,1000",
        "--no-widths",
        "--json",
    ];
    let one = glint(&args, Some("1"));
    let two = glint(&args, Some("2"));
    assert!(
        one.status.success(),
        "{}",
        String::from_utf8_lossy(&one.stderr)
    );
    assert_eq!(one.stdout, two.stdout);
    let v = json_of(&one);
    assert_eq!(v["inputs_checked"], 5 * 32769);
    assert_eq!(v["widths_skipped"], "not asked for (--no-widths)");
    // The width search too (fig5_exp2: every code, 12 designs).
    let one = glint(&["stress", "fig5_exp2"], Some("1"));
    let two = glint(&["stress", "fig5_exp2"], Some("2"));
    assert!(one.status.success());
    assert_eq!(one.stdout, two.stdout);
    let text = String::from_utf8(one.stdout).unwrap();
    assert!(
        text.contains("width search on every code: 32769 x (12 designs"),
        "{text}"
    );
}

#[test]
fn no_reference_is_a_clear_error() {
    let out = glint(&["stress", "tests/fixtures/good/small.ron"], None);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(stderr.contains("names no exact function"), "{stderr}");
    assert!(out.stdout.is_empty());
}

#[test]
fn the_printed_fig5_table_exits_non_zero_with_its_violations() {
    let out = glint(&["stress", "fig5_paper", "--no-widths"], None);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("monotonic violations                         3"),
        "{text}"
    );
    assert!(
        text.contains("x=-0.5 (cycles 30720→30723)  0.702515"),
        "{text}"
    );
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        "error: <built-in>/fig5_paper.ron: stress checks failed: 1 fixed-point violations, 3 \
         monotonic violations, max_rel_visible 4.0120 % > 3.8160 %\n"
    );
}
