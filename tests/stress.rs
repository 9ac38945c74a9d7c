//! `glint stress`: each kind of violation found, with its inputs and cycles, on pipelines broken
//! on purpose (tests/fixtures/stress/*.ron, each file says how); observation counts each row once; the
//! width search finds a missing bit and the bits a shipped block wastes; every shipped pipeline
//! runs clean (the cos^n pipelines on a sample of n here; `glint stress` runs them whole).

use glint::accuracy::SimBackend;
use glint::netlist::{load_source, PipelineSource};
use glint::stress::{self, headroom, Options, Point, Report};

fn stressed(spec: &str, options: &Options) -> Report {
    stress::stress(spec, &SimBackend, options, None, None).unwrap()
}

fn no_widths() -> Options {
    Options {
        widths: false,
        ..Options::default()
    }
}

fn point(x: f64, in_cycle: u64, latency: u64) -> Point {
    Point {
        inputs: vec![x],
        in_cycle,
        out_cycle: in_cycle + latency,
    }
}

/// The s3.4 test pipelines sweep x from −4 to 0: 65 codes, x = −4 + row/16 enters at cycle row.
fn row(x: f64) -> u64 {
    ((x + 4.0) * 16.0) as u64
}

#[test]
fn an_output_above_its_declared_range() {
    let r = stressed("tests/fixtures/stress/range.ron", &no_widths());
    assert!(r.exhaustive);
    assert_eq!(r.inputs_checked, 65);
    assert_eq!(r.latency, 1);
    assert_eq!(r.range_violations, 2);
    let listed: Vec<(f64, u64, u64, f64)> = r
        .range_listed
        .iter()
        .map(|v| (v.at.inputs[0], v.at.in_cycle, v.at.out_cycle, v.value))
        .collect();
    assert_eq!(listed, [(-0.0625, 63, 64, 1.0625), (0.0, 64, 65, 1.0625)]);
    assert_eq!(r.range_listed[0].port, "y");
    // 17/16 at x = 0 is within one code of 1: not a fixed-point violation.
    assert_eq!(r.fixed_point_violations, 0);
    assert_eq!(r.fixed_points, [("x = 0 gives 1".to_string(), 1)]);
    assert_eq!(r.monotonic_violations, 0);
    assert_eq!(r.overflow_events, 0);
    assert!(!r.passed());
}

#[test]
fn a_fixed_point_two_codes_off() {
    let r = stressed("tests/fixtures/stress/fixed_point.ron", &no_widths());
    assert_eq!(r.fixed_point_violations, 1);
    let v = &r.fixed_point_listed[0];
    assert_eq!(v.rule, "x = 0 gives 1");
    assert_eq!(v.at, point(0.0, 64, 1));
    assert_eq!((v.exact, v.value), (1.0, 0.875));
    assert_eq!(
        (
            r.range_violations,
            r.monotonic_violations,
            r.overflow_events
        ),
        (0, 0, 0)
    );
    assert!(!r.passed());
}

#[test]
fn a_step_up_as_x_falls() {
    let r = stressed("tests/fixtures/stress/monotonic.ron", &no_widths());
    assert_eq!(r.monotonic_violations, 1);
    let v = &r.monotonic_listed[0];
    assert_eq!(v.along, "x");
    assert_eq!(v.from, point(-1.0, row(-1.0), 1));
    assert_eq!(v.to, point(-0.9375, row(-0.9375), 1));
    assert_eq!((v.from_output, v.to_output), (0.625, 0.5625));
    assert_eq!(
        (
            r.range_violations,
            r.fixed_point_violations,
            r.overflow_events
        ),
        (0, 0, 0)
    );
}

#[test]
fn a_wrapping_adder() {
    let r = stressed("tests/fixtures/stress/wrap.ron", &no_widths());
    assert_eq!(r.latency, 2);
    // t = x + 5 wraps for the 17 codes x >= −1; the first is x = −1, which enters at cycle 48.
    assert_eq!(r.overflow_events, 17);
    let t = r.signals.iter().find(|s| s.name == "t").unwrap();
    assert_eq!((t.kind.as_str(), t.format.as_str()), ("Add", "u2.4"));
    assert_eq!((t.wrapped, t.saturated, t.unmapped), (17, 0, 0));
    assert_eq!((t.min, t.max), (Some(0.0), Some(3.9375)));
    assert_eq!(t.headroom_bits, Some(0));
    let (at, how) = t.first_event.as_ref().unwrap();
    assert_eq!((at, how.as_str()), (&point(-1.0, 48, 2), "wrapped"));
    // What the wrap does downstream: y falls from 1 to 0 at x = −1, and x = 0 gives 1/4.
    assert_eq!(r.monotonic_violations, 1);
    assert_eq!(r.monotonic_listed[0].from, point(-1.0625, 47, 2));
    assert_eq!(
        (
            r.monotonic_listed[0].from_output,
            r.monotonic_listed[0].to_output
        ),
        (1.0, 0.0)
    );
    assert_eq!(r.fixed_point_violations, 1);
    assert_eq!(r.fixed_point_listed[0].value, 0.25);
    let q = r.signals.iter().find(|s| s.name == "q").unwrap();
    assert_eq!((q.wrapped, q.saturated), (0, 0));
    assert!(!r.passed());
}

#[test]
fn a_table_one_bit_too_narrow() {
    let r = stressed("tests/fixtures/stress/narrow_rom.ron", &Options::default());
    // Every other check holds; the declared accuracy does not.
    assert_eq!(
        (
            r.range_violations,
            r.fixed_point_violations,
            r.monotonic_violations,
            r.overflow_events
        ),
        (0, 0, 0, 0)
    );
    let figures: Vec<(&str, bool)> = r
        .accuracy
        .iter()
        .map(|a| (a.figure.as_str(), a.holds))
        .collect();
    assert_eq!(
        figures,
        [("max_rel_highlight", false), ("max_rel_visible", false)]
    );
    assert!((r.accuracy[0].measured - 0.031_103_902_718).abs() < 1e-9);
    assert!(!r.passed());
    let w = r.widths.as_ref().unwrap();
    assert!(!w.original_holds);
    // `wide` drives the output (the interface) and `four` is an integer constant; the others
    // are searched: one more fraction bit in the table meets the target.
    let knobs: Vec<(&str, Option<i32>, Option<i32>)> = w
        .knobs
        .iter()
        .map(|k| (k.members[0].as_str(), k.missing_frac, k.missing_int))
        .collect();
    assert_eq!(knobs, [("a", None, None), ("table", Some(1), None)]);
}

#[test]
fn the_bits_fig5_wastes() {
    let r = stressed("fig5_exp2", &Options::default());
    assert!(r.passed(), "{:?}", r.accuracy);
    let w = r.widths.as_ref().unwrap();
    assert!(w.original_holds);
    let find = |name: &str| w.knobs.iter().find(|k| k.members[0] == name).unwrap();
    // The product a·x lies in [−0.496, 0]: s0.17 holds it, and 14 fraction bits still meet
    // 0.75 % and 5 %.
    let mul = find("mul");
    assert_eq!(
        (mul.format.as_str(), mul.min_frac, mul.min_int),
        ("s1.17", 14, 0)
    );
    assert_eq!(
        (mul.narrowest_frac.as_str(), mul.narrowest_int.as_str()),
        ("s1.14", "s0.17")
    );
    assert_eq!(mul.wasted_bits, 4);
    // The slopes need all 16 bits; the intercepts 14. Each multiplexer's inputs go together.
    let a = find("a0");
    assert_eq!(a.members, ["a0", "a1", "a2", "a3", "a4", "a5"]);
    assert_eq!((a.min_frac, a.min_int, a.wasted_bits), (16, 0, 0));
    let b = find("b0");
    assert_eq!((b.min_frac, b.min_int, b.wasted_bits), (14, 0, 2));
    // The adder and the constant 1 drive the output: the interface, not searched; the
    // comparators' thresholds are values, not widths.
    let searched: Vec<&str> = w.knobs.iter().map(|k| k.members[0].as_str()).collect();
    assert_eq!(searched, ["a0", "b0", "mul"]);
    // All three narrowings at once still meet both bounds.
    let together = w.together.as_ref().unwrap();
    assert!(together.holds);
    assert_eq!(together.violations, 0);
    assert!(
        (together.accuracy[0].1 - 0.007_118).abs() < 1e-6,
        "{together:?}"
    );
    // The original on the sample, each narrowing tried, and all of them at once.
    assert_eq!(w.designs, 12);
}

#[test]
fn observation_counts_each_row_once_and_never_power_on_values() {
    // s = r + 0 sees only 1..=3, never the register's power-on 0; t = r + 4 saturates for
    // every row, three times, not again while the pipeline drains.
    let text = r#"Pipeline(
        name: "observed",
        inputs: [(name: "x", format: "u2.0", min: 1.0, max: 3.0)],
        outputs: [(name: "y", format: "u2.0", from: "r_t")],
        out_valid: "v2",
        reference: Exp2(x: "x", out: "y"),
        components: [
            Reg(name: "r", d: "x", en: "in_valid"),
            Reg(name: "v1", d: "in_valid"),
            Const(name: "zero", format: "u1.0", value: 0.0),
            Const(name: "four", format: "u3.0", value: 4.0),
            Add(name: "s", a: "r", b: "zero", format: "u3.0", round: Truncate, overflow: Saturate),
            Add(name: "t", a: "r", b: "four", format: "u2.0", round: Truncate, overflow: Saturate),
            Reg(name: "r_t", d: "t", en: "v1"),
            Reg(name: "v2", d: "v1"),
        ],
    )"#;
    let net = load_source(text, &PipelineSource::Text("observed.ron".into())).unwrap();
    let r = stress::check(&net, &SimBackend, &no_widths(), None).unwrap();
    assert_eq!(r.inputs_checked, 3);
    let s = r.signals.iter().find(|s| s.name == "s").unwrap();
    assert_eq!((s.min, s.max), (Some(1.0), Some(3.0)));
    assert_eq!(s.headroom_bits, Some(1));
    let t = r.signals.iter().find(|s| s.name == "t").unwrap();
    assert_eq!((t.saturated, t.min, t.max), (3, Some(3.0), Some(3.0)));
    let (at, how) = t.first_event.as_ref().unwrap();
    assert_eq!(
        (at.inputs.as_slice(), at.in_cycle, how.as_str()),
        (&[1.0][..], 0, "saturated")
    );
    assert_eq!(r.saturations, 3);
}

#[test]
fn headroom_in_bits() {
    let f = |s: &str| s.parse().unwrap();
    assert_eq!(headroom(f("u1.15"), 0, 32768), 0);
    assert_eq!(headroom(f("u1.15"), 0, 32767), 1);
    assert_eq!(headroom(f("s1.17"), -65006, 0), 1);
    assert_eq!(headroom(f("s1.17"), -131072, 0), 0);
    assert_eq!(headroom(f("s4.12"), -1, 1), 14);
    assert_eq!(headroom(f("u8.0"), 0, 0), 8);
}

#[test]
fn every_shipped_2x_block_runs_clean_over_every_code() {
    for name in [
        "fig5_exp2",
        "exp2_cheb2",
        "exp2_rangered",
        "exp2_cubic",
        "exp2_pwl8",
    ] {
        let r = stressed(name, &no_widths());
        assert!(r.exhaustive, "{name}");
        assert!(
            r.passed(),
            "{name}: {:?}",
            (
                r.range_violations,
                r.fixed_point_violations,
                r.monotonic_violations,
                r.overflow_events,
                &r.accuracy
            )
        );
        assert_eq!(r.fixed_points, [("x = 0 gives 1".to_string(), 1)], "{name}");
    }
}

/// n at the edges, where the exhaustive runs found each pipeline's worst highlight error, and a
/// spread.
const N: [f64; 10] = [
    0.0, 1.0, 2.0, 29.0, 36.0, 133.0, 500.0, 998.0, 999.0, 1000.0,
];

#[test]
fn every_shipped_cos_pow_pipeline_runs_clean_on_a_sample_of_n() {
    for name in ["fig2_cosn", "fig2_cheb2", "fig2_rangered", "fig2_onepct"] {
        let options = Options {
            outer: Some(N.to_vec()),
            ..no_widths()
        };
        let r = stressed(name, &options);
        assert!(
            r.passed(),
            "{name}: {:?}",
            (
                r.range_violations,
                r.fixed_point_violations,
                r.monotonic_violations,
                r.overflow_events,
                &r.accuracy
            )
        );
        let cos_codes = if name == "fig2_onepct" { 65537 } else { 32769 };
        assert_eq!(r.inputs_checked, 10 * cos_codes, "{name}");
        let covered: Vec<u64> = r.fixed_points.iter().map(|f| f.1).collect();
        assert_eq!(covered, [cos_codes, 9, 9], "{name}");
    }
}

#[test]
fn a_seeded_sample_past_the_limit_keeps_the_edges() {
    let options = Options {
        limit: 20_000,
        seed: 7,
        ..no_widths()
    };
    let r = stressed("fig2_cosn", &options);
    assert!(!r.exhaustive);
    assert!(r.plan.starts_with("sample (seed 7): "), "{}", r.plan);
    // Every fixed point is still reached: cos = 0 and 1, n = 0 and 1000 are always sampled.
    assert!(
        r.fixed_points.iter().all(|f| f.1 > 0),
        "{:?}",
        r.fixed_points
    );
    assert!(r.passed());
    let again = stressed("fig2_cosn", &options);
    assert_eq!(again.inputs_checked, r.inputs_checked);
    assert_eq!(again.plan, r.plan);
    let other = stressed("fig2_cosn", &Options { seed: 8, ..options });
    assert_ne!(other.plan, r.plan);
}

#[test]
fn bad_output_ranges_and_targets_are_clear_errors() {
    let pipeline = |output: &str, reference: &str| {
        format!(
            r#"Pipeline(
        name: "p",
        inputs: [(name: "x", format: "s3.4", min: -4.0, max: 0.0)],
        outputs: [{output}],
        out_valid: "v",
        reference: {reference},
        components: [
            Reg(name: "r", d: "x", en: "in_valid"),
            Reg(name: "v", d: "in_valid"),
        ],
    )"#
        )
    };
    let error = |text: String| {
        load_source(&text, &PipelineSource::Text("p.ron".into()))
            .unwrap_err()
            .to_string()
    };
    let e = error(pipeline(
        r#"(name: "y", format: "s3.4", from: "r", min: 0.0, max: 9.0)"#,
        r#"Exp2(x: "x", out: "y")"#,
    ));
    assert!(
        e.contains("p.ron:4:")
            && e.contains("output `y`")
            && e.contains("range [0, 9] must be ordered and inside the format's [-4, 3.9375]"),
        "{e}"
    );
    let e = error(pipeline(
        r#"(name: "y", format: "s3.4", from: "r")"#,
        r#"Exp2(x: "x", out: "y", max_rel_highlight: -0.01)"#,
    ));
    assert!(
        e.contains("p.ron:6:")
            && e.contains("`max_rel_highlight` must be a finite relative error ≥ 0"),
        "{e}"
    );
    let e = error(pipeline(
        r#"(name: "y", format: "s3.4", from: "r")"#,
        r#"Exp2(x: "x", out: "y", max_rel: 0.01)"#,
    ));
    assert!(e.contains("max_rel"), "{e}");
}

/// The paper's tables as printed fail `glint stress` by design: the steps of the printed lines,
/// and 0.993 (no zero detect) where 2^0 and cos^0 are 1.
#[test]
fn the_printed_tables_fail_where_the_paper_does() {
    let r = stressed("fig5_paper", &no_widths());
    assert!(r.exhaustive && !r.passed());
    assert_eq!(r.monotonic_violations, 3);
    let along: Vec<(f64, f64)> = r
        .monotonic_listed
        .iter()
        .map(|v| (v.from.inputs[0], v.to.inputs[0]))
        .collect();
    assert_eq!(
        along,
        [
            (-3.0, -2.999755859375),
            (-2.0, -1.999755859375),
            (-0.5, -0.499755859375)
        ]
    );
    assert_eq!(r.fixed_point_violations, 1);
    assert_eq!(r.fixed_point_listed[0].value, 0.993011474609375);
    let holds: Vec<(&str, bool)> = r
        .accuracy
        .iter()
        .map(|a| (a.figure.as_str(), a.holds))
        .collect();
    assert_eq!(
        holds,
        [("max_rel_highlight", true), ("max_rel_visible", false)]
    );
    // End to end: the same steps ring in cos^n; fig2_cosn passes on the same sample.
    let options = Options {
        outer: Some(vec![1.0, 2.0, 500.0]),
        ..no_widths()
    };
    let r = stressed("fig2_paper", &options);
    assert!(!r.passed());
    assert_eq!(r.monotonic_violations, 4);
    assert!(stressed("fig2_cosn", &options).passed());
}
