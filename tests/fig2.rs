//! Fig. 2 against exact cos^n, within the bound its formats imply, at every cosine code where
//! cos^n ≥ 1/16 for every n from 0 to 1000, each also half an LSB either side (the worst reals
//! the input can round from).

use glint::netlist;
use glint::reference::cos_pow;
use glint::sim::{run, NoTrace};
use glint::stimulus::{Row, Stimulus};

const LN2: f64 = std::f64::consts::LN_2;

/// The corrected table's coefficient pairs (the paper's slopes and b0, the other intercepts
/// set so that the lines meet; see pipelines/fig5_exp2.ron), with their segments' lower bounds.
const PAIRS: [(f64, f64, f64); 6] = [
    (0.585, 0.993, -0.5),
    (0.413, 0.907, -1.0),
    (0.248, 0.742, -2.0),
    (0.124, 0.494, -3.0),
    (0.062, 0.308, -4.0),
    (0.031, 0.184, -5.9),
];

/// Largest relative error of line `i` against 2^x over its segment.
fn line_error(i: usize) -> f64 {
    let (a, b, lo) = PAIRS[i];
    let hi = if i == 0 { 0.0 } else { PAIRS[i - 1].2 };
    (0..=4000)
        .map(|k| lo + (hi - lo) * k as f64 / 4000.0)
        .map(|x| ((a * x + b) / x.exp2() - 1.0).abs())
        .fold(0.0, f64::max)
}

fn segment(x: f64) -> usize {
    PAIRS.iter().position(|p| x > p.2).unwrap_or(5)
}

/// The bound on |spec/cos^n − 1| the formats imply, for a real cosine `c` and exponent `n`:
/// - the cosine rounds to u1.15 (≤ 2^-16); a fine ROM entry is the log2 of the code itself, a
///   coarse entry the log2 at the middle of its 2^-9 interval (≤ 2^-10 further);
/// - the entry itself is rounded to its format (half an LSB: 2^-18 fine, 2^-13 coarse);
/// - x = n·log2 is rounded half up to s4.12 (2^-13);
/// - the line's own error on the segments x can fall in, and ≤ 12·2^-17 absolute from rounding
///   the coefficients, the product and the sum (tests/fig5.rs holds that).
fn bound(c: f64, n: f64, line_errors: &[f64; 6]) -> f64 {
    let code_lsb = 2f64.powi(-15);
    let d = 1.0 - (c / code_lsb).round() * code_lsb;
    let fine = d < 2f64.powi(-7);
    let dc = 2f64.powi(-16) + if fine { 0.0 } else { 2f64.powi(-10) };
    let rom_half_lsb = if fine { 2f64.powi(-18) } else { 2f64.powi(-13) };
    let c_min = (c - dc).max(1e-9);
    let dx = n * ((c / c_min).log2() + rom_half_lsb) + 2f64.powi(-13);
    let x = n * c.log2();
    let (lo, hi) = (segment(x + dx), segment(x - dx));
    let line = (lo..=hi).map(|s| line_errors[s]).fold(0.0, f64::max);
    (dx * LN2).exp() * (1.0 + line) - 1.0 + 12.0 * 2f64.powi(-17) / cos_pow(c, n)
}

#[test]
fn every_visible_result_is_within_the_bound_and_the_highlight_within_four_percent() {
    let net = netlist::load("fig2_cosn").unwrap();
    let lsb = net.inputs[0].format.lsb();
    let mut rows = Vec::new();
    for n in 0..=1000u64 {
        let lowest = if n == 0 {
            0.0
        } else {
            (1.0f64 / 16.0).powf(1.0 / n as f64)
        };
        for code in ((lowest / lsb).floor() as u64).max(1)..=32768 {
            for offset in [-0.4999, 0.0, 0.4999] {
                let real = ((code as f64 + offset) * lsb).min(1.0);
                rows.push(Row {
                    codes: vec![code, n],
                    reals: vec![real, n as f64],
                    valid: true,
                });
            }
        }
    }
    let stim = Stimulus { rows, clamped: 0 };
    let out = run(&net, &stim, &mut NoTrace, None).unwrap();
    assert_eq!(out.results.len(), stim.rows.len());
    let line_errors: [f64; 6] = std::array::from_fn(line_error);
    let spec = net.outputs[0].format;
    let (mut worst, mut worst_at) = (0.0f64, (0.0, 0.0));
    let mut checked = 0;
    for r in &out.results {
        let (c, n) = (stim.rows[r.row].reals[0], stim.rows[r.row].reals[1]);
        let exact = cos_pow(c, n);
        if exact < 1.0 / 16.0 {
            continue;
        }
        checked += 1;
        let rel = (spec.real_of(r.outputs[0]) / exact - 1.0).abs();
        let b = bound(c, n, &line_errors);
        assert!(
            rel <= b,
            "cos = {c}, n = {n}: error {rel} above the bound {b}"
        );
        if exact >= 0.75 && rel > worst {
            (worst, worst_at) = (rel, (c, n));
        }
    }
    assert!(checked > 1_000_000, "{checked} results checked");
    // The paper's claim: below 4 % wherever cos^n ≥ 0.75, for every n up to 1000. The worst
    // case is where the coarse ROM starts (see pipelines/fig2_cosn.ron).
    assert!(worst < 0.04, "{worst} at {worst_at:?}");
    assert!(
        (worst - 0.03818).abs() < 5e-5,
        "the measured worst case moved: {worst} at {worst_at:?}"
    );
    assert_eq!(worst_at.1, 36.0);
}

#[test]
fn the_latency_is_five_and_the_ends_are_right() {
    let net = netlist::load("fig2_cosn").unwrap();
    let cases: [(f64, u64); 5] = [(1.0, 1000), (1.0, 0), (0.0, 0), (0.0, 1), (0.5, 1)];
    let rows = cases
        .iter()
        .map(|&(c, n)| Row {
            codes: vec![net.inputs[0].format.code_of_real(c, false).unwrap(), n],
            reals: vec![c, n as f64],
            valid: true,
        })
        .collect();
    let out = run(&net, &Stimulus { rows, clamped: 0 }, &mut NoTrace, None).unwrap();
    assert_eq!(out.latency(), Some((5, 5)));
    let y: Vec<f64> = out
        .results
        .iter()
        .map(|r| net.outputs[0].format.real_of(r.outputs[0]))
        .collect();
    // x = 0 (cos = 1, or n = 0) gives exactly 1 (the zero detect; the paper's b0 is 0.993);
    // cos = 0 with n ≥ 1 saturates x to −8, where the output is 0; 0.5^1 is x = −1.
    assert!(y[0] == 1.0 && y[1] == 1.0 && y[2] == 1.0, "{y:?}");
    assert_eq!(y[3], 0.0);
    assert!(
        (y[4] - 0.494).abs() < 1e-3,
        "x = -1 belongs to the line below it, which meets the one above: {y:?}"
    );
}
