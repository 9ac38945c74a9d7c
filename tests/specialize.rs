//! `glint specialize`: the specialised pipeline gives the general one's output codes on every
//! input inside its declared ranges (exhaustive over small ranges, random over large ones, on
//! the reference simulator and the kernel), multipliers by a constant become shifts and adds
//! with exactly the multiplier's rounding and overflow, ROM entries never addressed go, and the
//! written file is a pipeline every command accepts.

mod common;

use common::{glint, ok, temp_dir};
use glint::builtin::BUILTINS;
use glint::component::Primitive;
use glint::netlist::{self, Netlist, PipelineSource};
use glint::specialize::csd::{csd_digits, MAX_DIGITS};
use glint::specialize::draft::Draft;
use glint::specialize::verify::{check, Backend, Equivalence};
use glint::specialize::{specialize, Constraints, Specialized};
use proptest::prelude::*;

fn load(name: &str) -> Netlist {
    glint::specialize::load_general(name).unwrap()
}

fn text(name: &str, ron: &str) -> Netlist {
    netlist::load_source(ron, &PipelineSource::Text(name.to_string()))
        .unwrap_or_else(|e| panic!("{e}\n{ron}"))
}

/// Specialises and checks on `rows` rows (every code combination when there are at most that
/// many) with `backend`, asserting that no result differs.
fn equivalent(
    general: &Netlist,
    c: &Constraints,
    rows: usize,
    backend: Backend,
) -> (Specialized, Equivalence) {
    let s = specialize(general, c).unwrap();
    let e = check(general, &s.netlist, rows, 7, backend).unwrap();
    assert_eq!(
        e.mismatches, 0,
        "{} {c:?}: {:?}\n{}",
        general.name, e.first_mismatch, s.ron
    );
    assert!(e.rows > 0);
    (s, e)
}

fn count(net: &Netlist, kind: &str) -> usize {
    net.nodes.iter().filter(|n| n.kind.name() == kind).count()
}

fn rom_entries(net: &Netlist, name: &str) -> usize {
    let node = net.nodes.iter().find(|n| n.name == name).unwrap();
    match &node.kind {
        Primitive::Rom(r) => r.words.len(),
        other => panic!("{name} is {other:?}"),
    }
}

#[test]
fn fig2_with_n_80_and_cos_in_half_to_one_is_exact_on_every_cosine_code() {
    let general = load("fig2_cosn");
    let c = Constraints::default()
        .constant("n", 80.0)
        .range("cos", 0.5, 1.0);
    let (s, e) = equivalent(&general, &c, 1 << 20, Backend::Reference);
    assert!(e.exhaustive);
    assert_eq!(e.rows, 16385, "every u1.15 code in [0.5, 1]");
    let net = &s.netlist;
    // The multiplier by n is gone (80 = 2^6 + 2^4: one adder); the 2^x block's stays.
    assert_eq!(count(&general, "Mul"), 2);
    assert_eq!(count(net, "Mul"), 1);
    assert!(net.nodes.iter().all(|n| n.name != "r1_n"));
    // d = 1 − cos ≤ 0.5 addresses coarse entries 0..=256 only, and from entry 34 on (cos <
    // 0.934) every word gives x = 80·log2 cos at the saturation of s4.12, −16: the address is
    // clamped to 34. Every fine entry stays.
    assert_eq!(rom_entries(&general, "rom_coarse"), 512);
    assert_eq!(rom_entries(net, "rom_coarse"), 35);
    assert_eq!(rom_entries(net, "rom_fine"), 256);
    assert_eq!(general.rom_bits(), 11264);
    assert_eq!(net.rom_bits(), 256 * 12 + 35 * 16);
    assert_eq!(
        general.flip_flops() - net.flip_flops(),
        10,
        "r1_n's 10 bits"
    );
    // The file declares what it is valid for.
    assert_eq!((net.inputs[0].min, net.inputs[0].max), (0.5, 1.0));
    assert_eq!((net.inputs[1].min, net.inputs[1].max), (80.0, 80.0));
    assert!(
        s.ron.contains("//   - n = 80 (code 80, u10.0)"),
        "{}",
        s.ron
    );
    assert!(s
        .ron
        .contains("`rom_coarse`: address in 0..=256, 257 entries kept of 512"));
    assert!(s
        .ron
        .contains("`rom_coarse`: every word from entry 34 to 256 is absorbed before any output"));
    assert!(s.ron.contains("by the constant 80 = +2^6 +2^4, 1 adder(s)"));
    // The kernel agrees too.
    equivalent(&general, &c, 1 << 20, Backend::Kernel);
}

#[test]
fn fig2_for_many_n_and_cosine_ranges() {
    let general = load("fig2_cosn");
    for n in [0.0, 1.0, 2.0, 3.0, 7.0, 36.0, 255.0, 511.0, 1000.0] {
        for (lo, hi) in [
            (0.0, 1.0),
            (0.9, 1.0),
            (0.0, 0.3),
            (0.99, 0.995),
            (0.25, 0.75),
        ] {
            let c = Constraints::default().constant("n", n).range("cos", lo, hi);
            let (_, e) = equivalent(&general, &c, 40_000, Backend::Kernel);
            assert!(
                e.rows >= 160,
                "n = {n}, cos in [{lo}, {hi}]: {} rows",
                e.rows
            );
        }
    }
    // Only ranges: a cosine near 1 leaves a quarter of the coarse ROM (and n free: 1001 × 656
    // codes, checked at random).
    let c = Constraints::default().range("cos", 0.99, 1.0);
    let (s, e) = equivalent(&general, &c, 100_000, Backend::Kernel);
    assert!(!e.exhaustive);
    assert!(rom_entries(&s.netlist, "rom_coarse") <= 6);
    assert_eq!(count(&s.netlist, "Mul"), 2);
    // A range of n and cos: exhaustive over 11 × 3278 codes.
    let c = Constraints::default()
        .range("n", 30.0, 40.0)
        .range("cos", 0.8, 0.9);
    let (_, e) = equivalent(&general, &c, 1 << 20, Backend::Reference);
    assert!(e.exhaustive);
    assert_eq!(e.rows, 11 * 3278);
}

#[test]
fn every_input_constant_leaves_a_constant_and_the_valid_chain() {
    let general = load("fig2_cosn");
    for (cos, n) in [(1.0, 80.0), (0.999, 36.0), (0.5, 1.0), (0.0, 0.0)] {
        let c = Constraints::default().constant("n", n).constant("cos", cos);
        let (s, _) = equivalent(&general, &c, 16, Backend::Reference);
        let kinds: Vec<&str> = s.netlist.nodes.iter().map(|n| n.kind.name()).collect();
        assert!(
            kinds.iter().all(|&k| k == "Reg" || k == "Const"),
            "{kinds:?}"
        );
        assert_eq!(s.netlist.flip_flops(), 5, "the five valid bits");
        assert_eq!(s.netlist.rom_bits(), 0);
    }
}

#[test]
fn fig5_with_x_ranges_drops_the_segments_never_selected() {
    let general = load("fig5_exp2");
    for (lo, hi, segments) in [
        (-2.0, 0.0, 4),
        (-0.25, 0.0, 2),
        (-8.0, -4.5, 2),
        (-5.0, -1.0, 4),
        (-3.5, -2.5, 2),
        (-8.0, 0.0, 6),
    ] {
        let c = Constraints::default().range("x", lo, hi);
        let (s, e) = equivalent(&general, &c, 1 << 20, Backend::Reference);
        assert!(e.exhaustive);
        let mux = s.netlist.nodes.iter().find(|n| n.name == "mux_a");
        let inputs = mux.map_or(1, |m| m.inputs.len() - 1);
        assert!(
            inputs <= segments,
            "x in [{lo}, {hi}]: mux_a keeps {inputs} inputs\n{}",
            s.ron
        );
    }
    // x in [-2, 0]: x > -3 and x > -4 are always true; the encoder stops at x > -2.
    let c = Constraints::default().range("x", -2.0, 0.0);
    let s = specialize(&general, &c).unwrap();
    assert!(s.ron.contains("`gt3` (Cmp) = 1"));
    assert!(s
        .ron
        .contains("`seg`: 5 requests cut to 3 (requests [0, 1, 2] kept; request 3 is always 1)"));
    assert!(s.ron.contains("`r1_x`: s4.12 → s2.12"));
}

#[test]
fn fig2_onepct_with_n_fixed_is_exact_on_every_cosine_code() {
    let general = load("fig2_onepct");
    for n in [1.0, 36.0, 80.0, 1000.0] {
        let c = Constraints::default().constant("n", n);
        let (s, e) = equivalent(&general, &c, 1 << 20, Backend::Kernel);
        assert!(e.exhaustive);
        assert!(e.rows > 60_000);
        assert_eq!(
            count(&s.netlist, "Mul"),
            count(&general, "Mul") - 1 + stays(n as i128)
        );
    }
    let c = Constraints::default()
        .constant("n", 80.0)
        .range("cos", 0.5, 1.0);
    equivalent(&general, &c, 1 << 20, Backend::Reference);
}

#[test]
fn every_shipped_pipeline_specialises_to_its_own_ranges_and_to_narrower_ones() {
    for b in BUILTINS {
        let general = load(b.name);
        // No constraint: the same pipeline (maybe narrower registers), checked at random.
        equivalent(&general, &Constraints::default(), 20_000, Backend::Kernel);
        // Each port narrowed to the middle half of its range.
        let mut c = Constraints::default();
        for p in &general.inputs {
            let q = (p.max - p.min) / 4.0;
            c = c.range(&p.name, p.min + q, p.max - q);
        }
        equivalent(&general, &c, 50_000, Backend::Kernel);
    }
}

#[test]
fn the_writer_round_trips_every_shipped_pipeline() {
    for b in BUILTINS {
        let general = load(b.name);
        let ron = Draft::of(&general).ron(&["a comment".to_string()]);
        let again = text(b.name, &ron);
        assert_eq!(again.nodes.len(), general.nodes.len());
        for (a, b) in general.nodes.iter().zip(&again.nodes) {
            assert_eq!(a.kind, b.kind, "{}", a.name);
        }
        assert_eq!(again.rom_bits(), general.rom_bits());
        let e = check(&general, &again, 5_000, 3, Backend::Kernel).unwrap();
        assert_eq!(e.mismatches, 0, "{}", b.name);
        // Written again, the same bytes.
        assert_eq!(Draft::of(&again).ron(&["a comment".to_string()]), ron);
    }
}

#[test]
fn the_check_finds_a_wrong_rom_entry() {
    let general = load("fig2_cosn");
    let c = Constraints::default()
        .constant("n", 80.0)
        .range("cos", 0.5, 1.0);
    let s = specialize(&general, &c).unwrap();
    // Entry 20 of the coarse ROM (cos ≈ 0.96, where 80·log2(cos) ≈ −4.7 does not saturate)
    // one LSB off.
    let needle = s.ron.find("Rom(name: \"rom_coarse\"").unwrap();
    let values = needle + s.ron[needle..].find("Values([").unwrap() + "Values([".len();
    let entries: Vec<&str> = s.ron[values..].split(',').take(21).collect();
    let offset: usize = entries[..20].iter().map(|e| e.len() + 1).sum();
    let entry = entries[20].trim();
    let value: f64 = entry.parse().unwrap();
    let wrong = format!("{}", value + 1.0 / 4096.0);
    let start = values + offset + entries[20].find(entry).unwrap();
    let mut bad = s.ron.clone();
    bad.replace_range(start..start + entry.len(), &wrong);
    let bad = text("bad", &bad);
    let e = check(&general, &bad, 1 << 20, 7, Backend::Kernel).unwrap();
    assert!(e.mismatches > 0, "an entry off by one LSB must show");
    assert!(e.first_mismatch.is_some());
}

#[test]
fn bad_constraints_are_errors() {
    let general = load("fig2_cosn");
    let err = |c: Constraints| specialize(&general, &c).unwrap_err().to_string();
    assert!(err(Constraints::default().constant("m", 3.0)).contains("no input port `m`"));
    assert!(err(Constraints::default().constant("n", 1001.0)).contains("not a range inside"));
    assert!(err(Constraints::default().range("cos", 0.7, 0.2)).contains("not a range inside"));
    assert!(err(Constraints::default()
        .constant("n", 3.0)
        .range("n", 1.0, 4.0))
    .contains("constrained twice"));
}

/// A pipeline of one multiplier by a constant, registered, the constant on side `a` or `b`.
fn mul_pipeline(
    x: &str,
    k: &str,
    value: f64,
    out: &str,
    round: &str,
    overflow: &str,
    const_first: bool,
) -> String {
    let (a, b) = if const_first { ("k", "x") } else { ("x", "k") };
    format!(
        r#"Pipeline(name: "m", inputs: [(name: "x", format: "{x}")],
    outputs: [(name: "y", format: "{out}", from: "r")], out_valid: "v",
    components: [
        Const(name: "k", format: "{k}", value: {value:?}),
        Mul(name: "p", a: "{a}", b: "{b}", format: "{out}", round: {round}, overflow: {overflow}),
        Reg(name: "r", d: "p", en: "in_valid"),
        Reg(name: "v", d: "in_valid"),
    ])"#
    )
}

/// Multipliers left by the pass for the constant `k`: one past [`MAX_DIGITS`] digits, else none.
fn stays(k: i128) -> usize {
    (csd_digits(k).len() > MAX_DIGITS) as usize
}

fn format_text(signed: bool, width: u32, frac: i32) -> String {
    format!(
        "{}{}.{frac}",
        if signed { "s" } else { "u" },
        width as i32 - frac
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, .. ProptestConfig::default() })]

    /// Shifts and adds give the multiplier's codes, rounding and overflow included, on every
    /// code of the other operand.
    #[test]
    fn a_multiplier_by_a_constant_as_shifts_and_adds_is_exact(
        xs in any::<bool>(), xw in 1u32..=10, xf in -3i32..=9,
        ks in any::<bool>(), kw in 1u32..=14, kf in -3i32..=12, kcode in any::<u64>(),
        os in any::<bool>(), ow in 1u32..=16, of in -4i32..=14,
        half_up in any::<bool>(), saturate in any::<bool>(), const_first in any::<bool>(),
    ) {
        let kfmt: glint::format::Format = format_text(ks, kw, kf).parse().unwrap();
        let kcode = kcode & kfmt.mask();
        let value = kfmt.real_of(kcode);
        let ron = mul_pipeline(
            &format_text(xs, xw, xf),
            &format_text(ks, kw, kf),
            value,
            &format_text(os, ow, of),
            if half_up { "HalfUp" } else { "Truncate" },
            if saturate { "Saturate" } else { "Wrap" },
            const_first,
        );
        let general = text("mul", &ron);
        let s = specialize(&general, &Constraints::default()).unwrap();
        // (Fewer when the analysis folds the product to a constant.)
        prop_assert!(count(&s.netlist, "Mul") <= stays(kfmt.int_of(kcode)), "{}", s.ron);
        let e = check(&general, &s.netlist, 1 << 12, 1, Backend::Reference).unwrap();
        prop_assert!(e.exhaustive);
        prop_assert_eq!(e.rows, 1usize << xw);
        prop_assert_eq!(e.mismatches, 0, "{:?}\n{}", e.first_mismatch, s.ron);
    }
}

#[test]
fn multipliers_by_awkward_constants_are_exact() {
    // Negative constants, powers of two (one shifter), zero, the most negative code.
    for (k, value) in [
        ("s4.4", -1.0),
        ("s4.4", -0.0625),
        ("s4.4", -8.0),
        ("s4.4", 0.0),
        ("u4.4", 4.0),
        ("s8.0", -85.0),
        ("u10.0", 1023.0),
        ("s1.11", -1.0),
    ] {
        for x in ["s4.12", "u8.0", "s1.7"] {
            for (round, overflow) in [("Truncate", "Wrap"), ("HalfUp", "Saturate")] {
                let ron = mul_pipeline(x, k, value, "s3.5", round, overflow, false);
                let general = text("mul", &ron);
                let (s, e) = equivalent(
                    &general,
                    &Constraints::default(),
                    1 << 16,
                    Backend::Reference,
                );
                assert!(e.exhaustive);
                let kf: glint::format::Format = k.parse().unwrap();
                let code = kf.code_of_real(value, false).unwrap();
                assert_eq!(
                    count(&s.netlist, "Mul"),
                    stays(kf.int_of(code)),
                    "{k} {value}"
                );
            }
        }
    }
}

#[test]
fn the_command_writes_a_pipeline_every_command_accepts() {
    let dir = temp_dir("specialize-cli");
    let d = dir.to_str().unwrap();
    let out = ok(&glint(
        &dir,
        &[
            "specialize",
            "fig2_cosn",
            "--const",
            "n=80",
            "--range",
            "cos=0.5:1",
            "-o",
            "s.ron",
        ],
    ));
    assert!(
        out.contains("ROM bits                     11264    3632"),
        "{out}"
    );
    assert!(out.contains("every input code in range"));
    let file = dir.join("s.ron");
    let written = std::fs::read_to_string(&file).unwrap();
    // The same command, the same bytes.
    ok(&glint(
        &dir,
        &[
            "specialize",
            "fig2_cosn",
            "--const",
            "n=80",
            "--range",
            "cos=0.5:1",
            "-o",
            "t.ron",
        ],
    ));
    assert_eq!(std::fs::read_to_string(dir.join("t.ron")).unwrap(), written);
    let json: serde_json::Value = serde_json::from_str(&ok(&glint(
        &dir,
        &[
            "specialize",
            "fig2_cosn",
            "--const",
            "n=80",
            "--range",
            "cos=0.5:1",
            "-o",
            "u.ron",
            "--json",
        ],
    )))
    .unwrap();
    assert_eq!(json["before"]["rom_bits"], 11264);
    assert_eq!(json["after"]["rom_bits"], 3632);
    assert_eq!(json["check"]["mismatches"], 0);
    let keys: Vec<&str> = json
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(
        keys,
        [
            "after",
            "before",
            "check",
            "constraints",
            "file",
            "notes",
            "output",
            "pipeline",
            "scene"
        ]
    );
    assert!(json["scene"].is_null());
    ok(&glint(&dir, &["check", "s.ron"]));
    let report = ok(&glint(
        &dir,
        &["report", "--no-yosys", "--compare", "fig2_cosn", "s.ron"],
    ));
    for row in ["gates (NAND2)", "ROM bits", "flip-flops", "critical path"] {
        assert!(report.contains(row), "{report}");
    }
    assert!(report.contains("fig2_cosn_specialized"));
    let v = ok(&glint(&dir, &["export", "verilog", "s.ron"]));
    assert!(v.contains("module fig2_cosn_specialized"));
    // Random rows inside the declared ranges simulate; outside, the stimulus is refused.
    let sim = ok(&glint(
        &dir,
        &["sim", "s.ron", "--random", "2000", "--no-vcd", "--json"],
    ));
    let sim: serde_json::Value = serde_json::from_str(&sim).unwrap();
    assert_eq!(sim["results"], 2000);
    std::fs::write(dir.join("out.csv"), "cos,n\n0.4,80\n").unwrap();
    let refused = glint(&dir, &["sim", "s.ron", "--stimulus", "out.csv", "--no-vcd"]);
    assert!(!refused.status.success());
    // Errors: a bad option, an unknown port, an unwritable path; nothing written.
    for (args, says) in [
        (vec!["--const", "n"], "expected PORT=VALUE"),
        (vec!["--range", "cos=0.5"], "expected PORT=MIN:MAX"),
        (vec!["--const", "k=1"], "no input port `k`"),
        (vec!["--const", "n=2000"], "not a range inside"),
    ] {
        let mut a = vec!["specialize", "fig2_cosn", "-o", "bad.ron"];
        a.extend(args);
        let r = glint(&dir, &a);
        assert!(!r.status.success());
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(says), "{err}");
        assert!(!dir.join("bad.ron").exists());
    }
    let r = glint(
        &dir,
        &[
            "specialize",
            "fig2_cosn",
            "-o",
            &format!("{d}/missing/x.ron"),
        ],
    );
    assert!(!r.status.success());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn specialised_pipelines_match_icarus_bit_for_bit() {
    let Some(iverilog) = common::hdl::tool("iverilog") else {
        return;
    };
    let cases = [
        (
            "fig2_cosn",
            Constraints::default()
                .constant("n", 80.0)
                .range("cos", 0.5, 1.0),
        ),
        ("fig5_exp2", Constraints::default().range("x", -2.0, 0.0)),
        ("fig2_onepct", Constraints::default().constant("n", 36.0)),
    ];
    for (name, c) in cases {
        let s = specialize(&load(name), &c).unwrap();
        let net = &s.netlist;
        let dir = common::hdl::scratch(&format!("specialize-iverilog-{name}"));
        let stimulus = common::Stimuli::new(3000, 5).edges_first().build(net);
        let file = common::hdl::export(net, &dir, &Default::default());
        common::hdl::check_results(net, &stimulus, &dir, &iverilog, &[file]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
