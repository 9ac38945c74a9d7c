//! Stimulus CSV: every bad row is an error naming the file, line, row and column; `--clamp`
//! counts what it clamps; bubbles keep their place.

mod common;

use glint::netlist;
use glint::stimulus::{parse_csv, parse_csv_with, CsvOptions};

fn fig2() -> netlist::Netlist {
    netlist::load("fig2_cosn").unwrap()
}

fn error(text: &str) -> String {
    parse_csv(text, "s.csv", &fig2(), false)
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_rows_name_line_row_and_column() {
    let cases = [
        ("cos,n\n0.5,3\n0.5\n", "s.csv:3:1: row 2: 1 fields, the header has 2"),
        ("cos,n\n0.5,three\n", "s.csv:2:5: row 1 column `n`: `three` is not a number"),
        ("cos,n\nNaN,3\n", "s.csv:2:1: row 1 column `cos`: NaN is not a number"),
        ("cos,n\ninf,3\n", "s.csv:2:1: row 1 column `cos`: `inf` is infinite"),
        ("cos,n\n0.5, 1001\n", "s.csv:2:6: row 1 column `n`: 1001 is outside the port's range [0, 1000] (--clamp clamps it)"),
        ("cos,n\n-0.25,3\n", "s.csv:2:1: row 1 column `cos`: -0.25 is outside the port's range [0, 1] (--clamp clamps it)"),
        ("cos,m\n", "s.csv:1:5: unknown column `m`: `fig2_cosn` has inputs cos, n (and an optional `valid` column)"),
        ("cos\n0.5\n", "s.csv:1:1: the header has no column for input `n`"),
        ("cos,n,cos\n", "s.csv:1:7: column `cos` appears twice"),
        ("n,cos,valid\n3,0.5,2\n", "s.csv:2:7: row 1 column `valid`: `2` is not a valid bit (0 or 1)"),
        ("# only a comment\n", "s.csv: the stimulus is empty: it needs a header naming the inputs"),
    ];
    for (text, want) in cases {
        assert_eq!(error(text), want, "for {text:?}");
    }
}

#[test]
fn columns_in_any_order_comments_and_bubbles() {
    let net = fig2();
    let s = parse_csv(
        "# a comment\nn,valid,cos\n3,1,0.5\n\n7,0,1.0\n",
        "s.csv",
        &net,
        false,
    )
    .unwrap();
    assert_eq!(s.rows.len(), 2);
    assert_eq!(s.rows[0].codes, vec![16384, 3]);
    assert_eq!(s.rows[0].reals, vec![0.5, 3.0]);
    assert!(s.rows[0].valid && !s.rows[1].valid);
    assert_eq!(s.rows[1].codes, vec![32768, 7]);
    assert_eq!(s.valid_rows(), 1);
}

#[test]
fn clamping_counts_rows_and_keeps_the_given_value() {
    let net = fig2();
    let s = parse_csv("cos,n\n1.5,2000\n0.5,3\n-1,0\n", "s.csv", &net, true).unwrap();
    assert_eq!(s.clamped, 2);
    assert_eq!(s.rows[0].codes, vec![32768, 1000]);
    assert_eq!(s.rows[2].codes, vec![0, 0]);
    // The error is still measured against the value given.
    assert_eq!(s.rows[0].reals, vec![1.5, 2000.0]);
}

#[test]
fn random_rows_are_reproducible_and_in_range() {
    let net = fig2();
    let a = glint::stimulus::random(&net, 5000, 42);
    assert_eq!(a, glint::stimulus::random(&net, 5000, 42));
    assert_ne!(a, glint::stimulus::random(&net, 5000, 43));
    for row in &a.rows {
        assert!((0.0..=1.0).contains(&row.reals[0]));
        assert!(row.reals[1].fract() == 0.0 && (0.0..=1000.0).contains(&row.reals[1]));
        assert_eq!(row.codes[1] as f64, row.reals[1]);
    }
    let ns: std::collections::BTreeSet<u64> = a.rows.iter().map(|r| r.codes[1]).collect();
    assert!(
        ns.contains(&0) && ns.contains(&1000),
        "both ends of n are drawn"
    );
}

#[test]
fn wide_inputs_are_read_exactly_from_their_decimals() {
    // A 64-bit input: 2^39 + 3·2^-24 has more significant bits than an f64 holds.
    let text = r#"Pipeline(
        name: "wide",
        inputs: [(name: "x", format: "u40.24")],
        outputs: [(name: "y", format: "u40.24", from: "x")],
        out_valid: "in_valid",
        components: [],
    )"#;
    let net = glint::netlist::load_source(
        text,
        &glint::netlist::PipelineSource::Text("wide.ron".into()),
    )
    .unwrap();
    let s = parse_csv(
        "x\n549755813888.000000178813934326171875\n1e-3\n",
        "s.csv",
        &net,
        false,
    )
    .unwrap();
    assert_eq!(s.rows[0].codes, vec![(1u64 << 63) | 3]);
    assert_eq!(s.rows[1].codes, vec![16777], "0.001·2^24 = 16777.2");
}

#[test]
fn a_fraction_for_an_integer_port_is_refused_unless_rounding_is_asked_for() {
    let want = "s.csv:2:5: row 1 column `n`: `2.5` is not a code of `n`'s format u10.0, which \
                takes whole numbers only (--round-inputs rounds it to the nearest, 3)";
    assert_eq!(error("cos,n\n0.5,2.5\n"), want);
    // Not a code even though an f64 reads it as 7.
    assert!(error("cos,n\n0.5,7.0000000000000000001\n").contains("is not a code of `n`'s format"));
    assert!(error("n,cos\n0.999,0.5\n").starts_with("s.csv:2:1: row 1 column `n`: `0.999`"));
    // Codes written any way are codes; a fraction for a fractional port is rounded as before.
    let net = fig2();
    let s = parse_csv("cos,n\n0.3,2.0\n0.3,1e1\n0.3,+7\n", "s.csv", &net, false).unwrap();
    let n: Vec<f64> = s.rows.iter().map(|r| r.reals[1]).collect();
    assert_eq!(n, [2.0, 10.0, 7.0]);
    // Asked for, rounding gives the nearest code, and the row's value is the code's, so the
    // error is measured against what ran (0.5^3, not 0.5^2.5).
    let options = CsvOptions {
        clamp: false,
        round_inputs: true,
    };
    let s = parse_csv_with("cos,n\n0.5,2.5\n0.5,2.4\n", "s.csv", &net, options).unwrap();
    let n_port = &net.inputs[1];
    let ran: Vec<f64> = s
        .rows
        .iter()
        .map(|r| n_port.format.real_of(r.codes[1]))
        .collect();
    assert_eq!(ran, [3.0, 2.0]);
    assert_eq!(s.rows[0].reals[1], 3.0);
    assert_eq!(s.rows[1].reals[1], 2.0);
}

#[test]
fn sim_refuses_a_fractional_n_and_says_how_to_round() {
    let dir = common::temp_dir("round");
    std::fs::write(dir.join("s.csv"), "cos,n\n0.5,2.5\n").unwrap();
    let run = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
            .args([
                "sim",
                "fig2_cosn",
                "--stimulus",
                "s.csv",
                "--no-vcd",
                "--json",
            ])
            .args(extra)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let out = run(&[]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        "error: s.csv:2:5: row 1 column `n`: `2.5` is not a code of `n`'s format u10.0, which \
         takes whole numbers only (--round-inputs rounds it to the nearest, 3)\n"
    );
    let out = run(&["--round-inputs"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let worst = &v["error"]["worst_abs"];
    assert_eq!(worst["inputs"]["n"], 3.0);
    assert_eq!(worst["exact"], 0.125);
    let help = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(["sim", "--help"])
        .output()
        .unwrap();
    assert!(String::from_utf8(help.stdout)
        .unwrap()
        .contains("--round-inputs"));
    std::fs::remove_dir_all(&dir).unwrap();
}
