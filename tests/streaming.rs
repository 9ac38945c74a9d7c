//! Streaming runs give the bytes of the in-memory path: the same results table, summary
//! figures and waveform, on stimuli longer than a chunk (random, CSV, with bubbles), and the
//! command line's kernel (streamed) and reference (in memory) runs write the same files.

mod common;

use common::{glint, ok, temp_dir, Stimuli};
use glint::kernel::{Options, Program};
use glint::netlist::{self, Netlist};
use glint::output::{csv, vcd::VcdTrace};
use glint::reference::{cos_pow, cos_pow_log2_bound, exp2_log2_bound};
use glint::stimulus::{self, Stimulus};
use glint::streaming::{self, CsvRows, RandomRows, RowSource, StimulusRows, Totals, CHUNK_ROWS};
use proptest::prelude::*;
use std::path::Path;

/// The in-memory path: the whole stimulus into the kernel, then the table and the figures.
fn in_memory(net: &Netlist, stimulus: &Stimulus, traced: bool) -> (Vec<u8>, Vec<u8>, Totals) {
    let program = Program::new(net);
    let mut wave = Vec::new();
    let outcome = if traced {
        let mut trace = VcdTrace::new(&mut wave, net, "w.vcd").unwrap();
        program
            .run(stimulus, Some(&mut trace), None, Options::default())
            .unwrap()
    } else {
        program
            .run(stimulus, None, None, Options::default())
            .unwrap()
    };
    let mut table = Vec::new();
    csv::write_results(&mut table, net, stimulus, &outcome.results).unwrap();
    (table, wave, Totals::of_outcome(net, stimulus, &outcome))
}

fn streamed(net: &Netlist, source: &mut dyn RowSource, traced: bool) -> (Vec<u8>, Vec<u8>, Totals) {
    let program = Program::new(net);
    let mut wave = Vec::new();
    let mut table = Vec::new();
    let csv = Some((
        &mut table as &mut (dyn std::io::Write + Send),
        Path::new("t.csv"),
    ));
    let totals = if traced {
        let mut trace = VcdTrace::new(&mut wave, net, "w.vcd").unwrap();
        streaming::run(
            &program,
            net,
            source,
            csv,
            Some(&mut trace),
            None,
            Default::default(),
        )
        .unwrap()
    } else {
        streaming::run(&program, net, source, csv, None, None, Default::default()).unwrap()
    };
    (table, wave, totals)
}

fn assert_same(want: (Vec<u8>, Vec<u8>, Totals), got: (Vec<u8>, Vec<u8>, Totals)) {
    assert!(want.0 == got.0, "results tables differ");
    assert!(want.1 == got.1, "waveforms differ");
    assert_eq!(want.2, got.2);
    assert!(want.2.results > 0);
}

/// Random rows, valid in bursts with gaps of bubbles (some across chunk boundaries).
fn bursty(net: &Netlist, rows: usize, seed: u64) -> Stimulus {
    Stimuli::new(rows, seed)
        .in_range()
        .valid(|i| (i / 7) % 13 != 3 && i % 5000 > 300)
        .build(net)
}

#[test]
fn random_streams_match_the_in_memory_run() {
    for name in ["fig2_cosn", "fig5_exp2", "fig2_onepct"] {
        let net = netlist::load(name).unwrap();
        let rows = 2 * CHUNK_ROWS + 1234;
        let want = in_memory(&net, &stimulus::random(&net, rows, 9), false);
        let got = streamed(&net, &mut RandomRows::new(&net, rows, 9), false);
        assert_same(want, got);
    }
}

#[test]
fn bubbly_streams_match_with_and_without_a_waveform() {
    let net = netlist::load("fig2_cosn").unwrap();
    let s = bursty(&net, 3 * CHUNK_ROWS + 77, 4);
    for traced in [false, true] {
        assert_same(
            in_memory(&net, &s, traced),
            streamed(&net, &mut StimulusRows::new(&s), traced),
        );
    }
}

#[test]
fn streams_without_a_table_give_the_same_figures() {
    // With no table, one-output references are measured by a loop of their own.
    for name in ["fig2_cosn", "fig5_exp2", "shade_blinn"] {
        let net = netlist::load(name).unwrap();
        let program = Program::new(&net);
        let s = bursty(&net, 2 * CHUNK_ROWS + 555, 6);
        let run = |source: &mut dyn RowSource| {
            streaming::run(&program, &net, source, None, None, None, Default::default()).unwrap()
        };
        let want = in_memory(&net, &s, false).2;
        assert!(want.results > 0 && want.errors.is_some(), "{name}");
        assert_eq!(run(&mut StimulusRows::new(&s)), want, "{name}");
        let rows = CHUNK_ROWS + 99;
        let want = in_memory(&net, &stimulus::random(&net, rows, 3), false).2;
        assert_eq!(run(&mut RandomRows::new(&net, rows, 3)), want, "{name}");
    }
}

#[test]
fn dark_rows_skipped_give_the_same_figures() {
    // Rows whose exact cos^n is negligible against an output of 0 are measured without it:
    // first a run of them while the mean error is still 0 (where only an exact 0 may be
    // skipped), then random rows, then the dark rows again, then a row whose exact value
    // is in the visible zone.
    let net = netlist::load("fig2_cosn").unwrap();
    let program = Program::new(&net);
    let dark = |count: u64| (0..count).map(|i| vec![i % 40, 1000 - i % 3]);
    let mut s = stimulus::from_codes(&net, dark(3000).chain([vec![0, 1]]));
    s.rows.extend(stimulus::random(&net, CHUNK_ROWS, 5).rows);
    s.rows
        .extend(stimulus::from_codes(&net, dark(5000).chain([vec![32700, 2]])).rows);
    let want = in_memory(&net, &s, false).2;
    let got = streaming::run(
        &program,
        &net,
        &mut StimulusRows::new(&s),
        None,
        None,
        None,
        Default::default(),
    )
    .unwrap();
    assert_eq!(got, want);
    let errors = want.errors.unwrap();
    assert!(errors.mean_abs > 0.0 && errors.highlight_count > 0);
}

/// `exact` is at most 2^`bound`: a bound's own rounding is allowed for, and 2^bound's is at
/// most a unit in its last place.
fn at_most(exact: f64, bound: f64) -> bool {
    exact <= bound.exp2() * (1.0 + 1e-15)
}

fn cosine() -> impl Strategy<Value = f64> {
    prop_oneof![
        0.0..=1.0f64,
        (1.0 - 1e-3)..=1.0f64,
        0.0..=1e-6f64,
        (0u32..=32768).prop_map(|c| f64::from(c) / 32768.0),
    ]
}

fn exponent() -> impl Strategy<Value = f64> {
    prop_oneof![(0u32..=1000).prop_map(f64::from), 0.0..50.0f64, 0.0..1e5f64]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20000, failure_persistence: None, ..ProptestConfig::default() })]

    /// The bounds that let dark rows skip the exact function bound it.
    #[test]
    fn the_cheap_bounds_bound_the_exact_functions(cos in cosine(), n in exponent(), x in -1100.0..4.0f64) {
        let bound = cos_pow_log2_bound(cos, n);
        prop_assert!(at_most(cos_pow(cos, n), bound), "cos {cos:e} n {n:e}: {bound}");
        prop_assert!(at_most(x.exp2(), exp2_log2_bound(x)), "{x}");
    }
}

#[test]
fn the_cheap_bounds_hold_at_the_edges() {
    for (cos, n) in [
        (0.0, 0.0),
        (0.0, 1.0),
        (1.0, 1000.0),
        (1e-300, 3.0),
        (0.5, 1e6),
    ] {
        assert!(at_most(cos_pow(cos, n), cos_pow_log2_bound(cos, n)));
    }
    for x in [-1e4f64, -1074.5, -1022.0, -1.0, -1e-9, 0.0, 3.5] {
        assert!(at_most(x.exp2(), exp2_log2_bound(x)), "{x}");
    }
    // Outside [0, 1], or for a negative n, the cosine's bound bounds nothing.
    for cos in [-0.5, 1.0 + f64::EPSILON, f64::NAN] {
        assert!(cos_pow_log2_bound(cos, 7.0).is_infinite());
    }
    assert!(cos_pow_log2_bound(0.5, -3.0).is_infinite());
}

#[test]
fn csv_read_line_by_line_matches_parse_csv() {
    let net = netlist::load("fig2_cosn").unwrap();
    let s = bursty(&net, CHUNK_ROWS + 999, 5);
    let mut text = String::from("# a comment\n\nn, cos ,valid\r\n");
    for (i, r) in s.rows.iter().enumerate() {
        text.push_str(&format!(
            "{},{},{}\n",
            r.reals[1], r.reals[0], r.valid as u8
        ));
        if i % 1000 == 0 {
            text.push_str("  # between rows\n\n");
        }
    }
    let parsed = stimulus::parse_csv(&text, "s.csv", &net, false).unwrap();
    let reader = std::io::Cursor::new(text.as_bytes());
    let mut rows = CsvRows::open(reader, "s.csv", &net, Default::default()).unwrap();
    assert_same(
        in_memory(&net, &parsed, true),
        streamed(&net, &mut rows, true),
    );
    // Errors name the same line, column and row.
    let bad = format!("{text}0.5,2000\n");
    let want = stimulus::parse_csv(&bad, "s.csv", &net, false).unwrap_err();
    let mut rows = CsvRows::open(
        std::io::Cursor::new(bad.as_bytes()),
        "s.csv",
        &net,
        Default::default(),
    )
    .unwrap();
    let program = Program::new(&net);
    let got = streaming::run(
        &program,
        &net,
        &mut rows,
        None,
        None,
        None,
        Default::default(),
    )
    .unwrap_err();
    assert_eq!(want.to_string(), got.to_string());
    // Clamped rows are counted alike.
    let wide = "cos,n\n1.5,3\n0.5,2000\n0.7,4\n";
    let parsed = stimulus::parse_csv(wide, "w.csv", &net, true).unwrap();
    let mut rows = CsvRows::open(
        std::io::Cursor::new(wide.as_bytes()),
        "w.csv",
        &net,
        glint::stimulus::CsvOptions {
            clamp: true,
            round_inputs: false,
        },
    )
    .unwrap();
    let got = streamed(&net, &mut rows, false);
    assert_eq!(got.2.clamped, 2);
    assert_same(in_memory(&net, &parsed, false), got);
}

#[test]
fn the_command_line_streams_the_in_memory_bytes() {
    let dir = temp_dir("streaming-cli");
    let mut text = String::from("cos,n,valid\n");
    for i in 0..3000 {
        let cos = 0.9 + 0.1 * (i as f64 / 3000.0);
        text.push_str(&format!("{cos},{},{}\n", 1 + i % 200, (i % 11 != 0) as u8));
    }
    std::fs::write(dir.join("s.csv"), text).unwrap();
    for stimulus in [
        vec!["--stimulus", "s.csv"],
        vec!["--random", "5000", "--seed", "3"],
    ] {
        let mut outputs = Vec::new();
        for (backend, tag) in [("kernel", "k"), ("reference", "r")] {
            let csv = format!("{tag}.csv");
            let vcd = format!("{tag}.vcd");
            let mut args = vec![
                "sim",
                "--backend",
                backend,
                "--out",
                &csv,
                "--vcd",
                &vcd,
                "--json",
            ];
            args.extend(&stimulus);
            let json = ok(&glint(&dir, &args)).replace(&format!("\"{backend}\""), "\"backend\"");
            let json = json
                .replace(&format!("{tag}.csv"), "t.csv")
                .replace(&format!("{tag}.vcd"), "t.vcd");
            let csv = std::fs::read(dir.join(&csv)).unwrap();
            let vcd = std::fs::read(dir.join(&vcd)).unwrap();
            outputs.push((json, csv, vcd));
        }
        assert_eq!(outputs[0].0, outputs[1].0, "{stimulus:?}: summaries");
        assert!(outputs[0].1 == outputs[1].1, "{stimulus:?}: results tables");
        assert!(outputs[0].2 == outputs[1].2, "{stimulus:?}: waveforms");
    }
}

#[test]
fn a_stream_is_not_capped_at_2_pow_24_rows() {
    let dir = temp_dir("streaming-cap");
    let text = ok(&glint(
        &dir,
        &["sim", "--random", "16777217", "--no-vcd", "--json"],
    ));
    assert!(text.contains("\"rows\": 16777217"), "{text}");
    // The reference simulator holds the stimulus in memory: capped.
    let out = glint(
        &dir,
        &[
            "sim",
            "--random",
            "16777217",
            "--no-vcd",
            "--backend",
            "reference",
        ],
    );
    assert!(!out.status.success());
}

/// Takes `left` bytes, then fails every write.
struct FailingWriter {
    left: usize,
}

impl std::io::Write for FailingWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if buf.len() > self.left {
            return Err(std::io::Error::other("disk full"));
        }
        self.left -= buf.len();
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_failing_table_stops_the_run_with_its_error() {
    // The table is written by another thread than the kernel's: its error still ends the run
    // (whatever the rows left), names the file, and nothing waits forever.
    let net = netlist::load("fig2_cosn").unwrap();
    let program = Program::new(&net);
    for left in [0, 100_000, 5_000_000] {
        let mut out = FailingWriter { left };
        let mut rows = RandomRows::new(&net, 20 * CHUNK_ROWS, 3);
        let err = streaming::run(
            &program,
            &net,
            &mut rows,
            Some((&mut out, Path::new("full.csv"))),
            None,
            None,
            Default::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("full.csv") && err.contains("disk full"),
            "{err}"
        );
    }
}

#[test]
fn the_lane_engine_streams_the_same_bytes() {
    // The lane engine takes every chunk before the results: the measuring thread holds them.
    let net = netlist::load("fig2_cosn").unwrap();
    let s = bursty(&net, 2 * CHUNK_ROWS + 5, 8);
    let program = Program::new(&net);
    let mut table = Vec::new();
    let lanes = Options {
        backend: glint::kernel::Backend::Lanes,
        ..Options::default()
    };
    let totals = streaming::run(
        &program,
        &net,
        &mut StimulusRows::new(&s),
        Some((&mut table, Path::new("t.csv"))),
        None,
        None,
        lanes,
    )
    .unwrap();
    assert_same(in_memory(&net, &s, false), (table, Vec::new(), totals));
}
