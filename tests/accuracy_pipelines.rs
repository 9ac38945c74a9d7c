//! Every shipped pipeline's accuracy, measured bit-exactly and held to the figures measured when
//! it was designed, so that a regression in a component's semantics, a format or a coefficient
//! fails here.
//!
//! The 2^x blocks are swept over every x code. The cos^n pipelines are swept over every cosine
//! code for a set of n that contains the n where the exhaustive sweep (`glint accuracy`, every
//! n from 0 to 1000) found each worst case, so their maxima here are the exhaustive maxima.

use glint::accuracy::{measure, Options, Report, SimBackend};

fn sweep(name: &str, n: Option<&[f64]>) -> Report {
    let net = glint::netlist::load(name).unwrap();
    let options = Options {
        outer: n.map(<[f64]>::to_vec),
        ..Options::default()
    };
    measure(&net, &SimBackend, &options, None).unwrap()
}

#[track_caller]
fn assert_figure(got: f64, want: f64, what: &str) {
    assert!(
        (got - want).abs() <= 1e-9 * want.abs() + 1e-12,
        "{what}: measured {got:.12}, held {want:.12}"
    );
}

/// The held figures: max relative error (≥ 0.75, ≥ 1/16) and max absolute error over reals
/// (each code and code ± ½ LSB), and the number of monotonicity violations.
#[track_caller]
fn assert_figures(r: &Report, highlight: f64, visible: f64, abs: f64, violations: u64) {
    assert_figure(
        r.over_reals.max_rel_highlight.error,
        highlight,
        "max rel err >= 0.75",
    );
    assert_figure(
        r.over_reals.max_rel_visible.error,
        visible,
        "max rel err >= 1/16",
    );
    assert_figure(r.over_reals.max_abs.error, abs, "max abs err");
    assert_eq!(r.monotonic_violations, violations, "monotonic violations");
}

/// n where the exhaustive sweeps found the worst cases of the four cos^n pipelines, and a spread.
const N: [f64; 14] = [
    0.0, 1.0, 2.0, 29.0, 36.0, 79.0, 133.0, 134.0, 282.0, 500.0, 992.0, 998.0, 999.0, 1000.0,
];

#[test]
fn fig5_exp2_every_code() {
    let r = sweep("fig5_exp2", None);
    assert_eq!(r.evaluations, 32769);
    assert_figures(
        &r,
        0.007_062_530_172,
        0.047_254_226_855,
        0.016_516_561_900,
        0,
    );
}

#[test]
fn exp2_cheb2_every_code() {
    let r = sweep("exp2_cheb2", None);
    assert_figures(
        &r,
        0.015_824_976_188,
        0.020_664_974_113,
        0.013_306_887_473,
        0,
    );
    // The paper's 2.4 % for two quadratic segments on [−4, 0], bit-exact.
    assert!(r.over_reals.max_rel_visible.error < 0.024);
}

#[test]
fn exp2_rangered_every_code() {
    let r = sweep("exp2_rangered", None);
    assert_eq!(r.evaluations, 65537);
    assert_figures(
        &r,
        0.002_741_749_446,
        0.002_935_181_002,
        0.002_288_411_033,
        0,
    );
    // Range reduction keeps the relative error flat far below the visible zone too.
    assert!(r.at_codes.max_rel_visible.error < 0.003);
}

#[test]
fn exp2_cubic_every_code() {
    let r = sweep("exp2_cubic", None);
    assert_figures(
        &r,
        0.000_174_679_743,
        0.000_381_299_159,
        0.000_170_825_971,
        0,
    );
}

#[test]
fn exp2_pwl8_every_code() {
    let r = sweep("exp2_pwl8", None);
    assert_figures(
        &r,
        0.000_572_763_671,
        0.000_785_680_134,
        0.000_556_260_027,
        0,
    );
}

#[test]
fn fig2_cosn_worst_cases() {
    let r = sweep("fig2_cosn", Some(&N));
    assert_eq!(r.evaluations, 14 * 32769);
    // The paper's 4 % holds: 3.818 % at n = 36, cos just below 1 − 2^−7.
    assert_figures(
        &r,
        0.038_184_804_677,
        0.363_943_755_007,
        0.051_601_360_562,
        0,
    );
    assert!(r.over_reals.max_rel_highlight.error < 0.04);
    assert_eq!(r.over_reals.max_rel_highlight.inputs[1], 36.0);
}

#[test]
fn fig2_cheb2_worst_cases() {
    let r = sweep("fig2_cheb2", Some(&N));
    assert_figures(
        &r,
        0.043_709_066_452,
        0.303_968_923_226,
        0.048_837_340_971,
        0,
    );
}

#[test]
fn fig2_rangered_worst_cases() {
    let r = sweep("fig2_rangered", Some(&N));
    assert_figures(
        &r,
        0.032_966_561_829,
        0.325_250_315_148,
        0.043_307_292_197,
        0,
    );
}

#[test]
fn fig2_onepct_worst_cases() {
    let r = sweep("fig2_onepct", Some(&N));
    assert_eq!(r.evaluations, 14 * 65537);
    assert_figures(
        &r,
        0.008_393_172_563,
        0.025_509_581_350,
        0.007_759_952_650,
        0,
    );
    // The design's target: below 1 % wherever cos^n >= 0.75, with at most 8 820 ROM bits.
    assert!(r.over_reals.max_rel_highlight.error < 0.01);
    let net = glint::netlist::load("fig2_onepct").unwrap();
    assert_eq!(net.rom_bits(), 257 * 15);
    assert!(net.rom_bits() <= 8820);
    // Most of it is the input's own rounding: at the codes the datapath is within 0.09 %.
    assert!(r.at_codes.max_rel_highlight.error < 0.0009);
}

/// The exhaustive sweeps behind the figures above (every n 0..=1000): slow in the test profile,
/// so not run by default; `cargo test --release -- --ignored` runs them.
#[test]
#[ignore]
fn exhaustive_cos_pow_sweeps() {
    for (name, highlight, violations) in [
        ("fig2_cosn", 0.038_184_804_677, 0),
        ("fig2_cheb2", 0.043_709_066_452, 0),
        ("fig2_rangered", 0.032_966_561_829, 0),
        ("fig2_onepct", 0.008_393_172_563, 0),
    ] {
        let r = sweep(name, None);
        assert!(r.exhaustive);
        assert_figure(r.over_reals.max_rel_highlight.error, highlight, name);
        assert_eq!(r.monotonic_violations, violations, "{name}");
    }
}

/// The paper's Fig. 5 table as printed (pipelines/fig5_paper.ron): the first line's error is
/// fig5_exp2's, the fifth line misses the paper's 3.816 % at x = −4 (4.01 %), and the lines'
/// upward steps at −0.5, −2 and −3 are three monotonicity violations.
#[test]
fn fig5_paper_every_code() {
    let r = sweep("fig5_paper", None);
    assert_eq!(r.evaluations, 32769);
    assert_figures(
        &r,
        0.007_062_530_172,
        0.040_120_283_944,
        0.016_356_864_601,
        3,
    );
    let at: Vec<f64> = r.violations.iter().map(|v| v.from[0]).collect();
    assert_eq!(at, [-3.0, -2.0, -0.5]);
}
