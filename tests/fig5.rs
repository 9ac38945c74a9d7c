//! Fig. 5 against two independent computations at every input code of x in [−8, 0]:
//! the same datapath written with the `fixed` crate's types (bit-exact), and the corrected
//! table's piecewise-linear formula in real arithmetic (within the rounding its formats allow).
//! The correction (pipelines/fig5_exp2.ron): the paper's slopes and b0, the other intercepts
//! set so that neighbouring lines meet, and exactly 1 at x = 0.

use fixed::types::{I15F17, I17F15, I32F32, I4F12, U0F16};
use glint::netlist;
use glint::sim::{run, NoTrace};
use glint::stimulus;

/// The corrected coefficient pairs (a, b), with glint's sixth pair for x ≤ −4. The paper
/// printed b1 = 0.909, b2 = 0.736, b3 = 0.492.
const PAIRS: [(f64, f64); 6] = [
    (0.585, 0.993),
    (0.413, 0.907),
    (0.248, 0.742),
    (0.124, 0.494),
    (0.062, 0.308),
    (0.031, 0.184),
];
/// Interval boundaries: segment i holds x > BOUNDS[i] (first that holds), else segment 5.
const BOUNDS: [f64; 5] = [-0.5, -1.0, -2.0, -3.0, -4.0];

fn segment(x: f64) -> usize {
    BOUNDS.iter().position(|&b| x > b).unwrap_or(5)
}

/// The Fig. 5 datapath in `fixed` arithmetic: coefficients rounded to u0.16, the product
/// truncated to 17 fraction bits, the sum rounded half up to u1.15 and clamped at 0 and 2;
/// exactly 1 at x = 0.
fn fixed_model(x: I4F12) -> u64 {
    if x == 0 {
        return 1 << 15;
    }
    let (a, b) = PAIRS[segment(x.to_num())];
    let (a, b) = (U0F16::from_num(a), U0F16::from_num(b));
    let product = I32F32::from_num(a) * I32F32::from_num(x); // 28 fraction bits: exact
    let product = I15F17::from_num(product); // drops bits: toward −∞
    let sum = I15F17::from_num(b) + product;
    let rounded = I17F15::from_num(sum + I15F17::from_bits(2)); // + half an LSB of 2^-15, then floor
    rounded.to_bits().clamp(0, 0xFFFF) as u64
}

#[test]
fn every_code_matches_the_fixed_point_model_and_the_paper() {
    let net = netlist::load("fig5_exp2").unwrap();
    // x from −8 (code 0x8000) to 0, every code.
    let codes: Vec<Vec<u64>> = (0x8000u64..=0x10000).map(|c| vec![c & 0xFFFF]).collect();
    let stim = stimulus::from_codes(&net, codes);
    let out = run(&net, &stim, &mut NoTrace, None).unwrap();
    assert_eq!(out.results.len(), 32769);
    let y_format = net.outputs[0].format;
    let mut worst_formula_gap = 0.0f64;
    for r in &out.results {
        let code = stim.rows[r.row].codes[0];
        let x = I4F12::from_bits(code as u16 as i16);
        let got = r.outputs[0];
        assert_eq!(got, fixed_model(x), "x = {x} (code {code:#06x})");
        // The paper's formula in real arithmetic, with the adder's clamp at 0.
        let xr: f64 = x.to_num();
        let (a, b) = PAIRS[segment(xr)];
        let formula = if xr == 0.0 {
            1.0
        } else {
            (a * xr + b).max(0.0)
        };
        worst_formula_gap = worst_formula_gap.max((y_format.real_of(got) - formula).abs());
    }
    // Coefficients rounded to 2^-17 each (≤ 9·2^-17 at |x| ≤ 8), the product truncated
    // (< 2^-17) and the sum rounded (≤ 2^-16): at most 12·2^-17 ≈ 9.2e-5 from the formula.
    assert!(
        worst_formula_gap <= 12.0 * 2f64.powi(-17),
        "gap {worst_formula_gap}"
    );
    assert!(
        worst_formula_gap > 2f64.powi(-17),
        "the check sees rounding at all"
    );
}

#[test]
fn the_latency_is_three_and_one_result_per_clock() {
    let net = netlist::load("fig5_exp2").unwrap();
    let stim = stimulus::random(&net, 100, 3);
    let out = run(&net, &stim, &mut NoTrace, None).unwrap();
    assert_eq!(out.latency(), Some((3, 3)));
    assert_eq!(out.cycles, 103);
    for (i, r) in out.results.iter().enumerate() {
        assert_eq!(
            (r.row, r.in_cycle, r.out_cycle),
            (i, i as u64, i as u64 + 3)
        );
    }
}

#[test]
fn below_minus_four_the_output_falls_continuously_to_zero() {
    let net = netlist::load("fig5_exp2").unwrap();
    let xs = [-4.0, -4.0 - 1.0 / 4096.0, -5.0, -5.9, -6.0, -8.0];
    let codes = xs
        .iter()
        .map(|&x| vec![net.inputs[0].format.code_of_real(x, false).unwrap()]);
    let stim = stimulus::from_codes(&net, codes);
    let out = run(&net, &stim, &mut NoTrace, None).unwrap();
    let y: Vec<f64> = out
        .results
        .iter()
        .map(|r| net.outputs[0].format.real_of(r.outputs[0]))
        .collect();
    // Row 5 and the sixth pair meet at x = −4 (0.06); the line reaches 0 at x = −5.94.
    assert!(
        (y[0] - 0.06).abs() < 1e-4 && (y[1] - 0.06).abs() < 1e-4,
        "{y:?}"
    );
    assert!((y[2] - 0.029).abs() < 1e-4, "{y:?}");
    assert!(y[3] > 0.0 && y[4] == 0.0 && y[5] == 0.0, "{y:?}");
}

#[test]
fn the_corrected_lines_meet_and_never_step_up() {
    // In real arithmetic each line meets its neighbour at the boundary between them.
    for (i, &bound) in BOUNDS.iter().enumerate() {
        let (upper, lower) = (PAIRS[i], PAIRS[i + 1]);
        let gap = (upper.0 * bound + upper.1) - (lower.0 * bound + lower.1);
        assert!(
            gap.abs() < 1e-12,
            "lines {i} and {} at {bound}: {gap}",
            i + 1
        );
    }
    // Bit-exact: y never decreases as x increases, over every code.
    let ys: Vec<u64> = (-32768i32..=0)
        .map(|c| fixed_model(I4F12::from_bits(c as i16)))
        .collect();
    assert!(ys.windows(2).all(|w| w[0] <= w[1]));
    // The paper's printed table steps up by 0.002, 0.004 and 0.002 at −0.5, −2 and −3.
    let printed = [
        (0.585, 0.993),
        (0.413, 0.909),
        (0.248, 0.736),
        (0.124, 0.492),
        (0.062, 0.308),
    ];
    let steps: Vec<f64> = [(0, -0.5), (2, -2.0), (3, -3.0)]
        .iter()
        .map(|&(i, x)| {
            let (u, l): ((f64, f64), (f64, f64)) = (printed[i], printed[i + 1]);
            (l.0 * x + l.1) - (u.0 * x + u.1)
        })
        .collect();
    for (step, want) in steps.iter().zip([0.002, 0.004, 0.002]) {
        assert!((step - want).abs() < 1e-9, "{steps:?}");
    }
}
