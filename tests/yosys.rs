//! Yosys against glint: the cost model agrees with Yosys's synthesis within 25 % on every
//! shipped pipeline (and tracks it per component kind), and Yosys's gate-level netlist, simulated
//! by Icarus Verilog, computes exactly what glint simulates: so Yosys reads the exported Verilog
//! (signedness, rounding, power-on values) as glint means it.

mod common;

use common::netlists::{self, Profile};
use glint::report::{self, yosys};

use common::hdl::*;
use common::Stimuli;

/// How far the cost model may be from Yosys on a shipped pipeline (the issue's bound).
const PIPELINE_TOLERANCE: f64 = 0.25;
/// How far it may be on one component of a datapath kind at a mid width.
const COMPONENT_TOLERANCE: f64 = 0.30;
/// How far the model's critical path may be from Yosys's longest path (in cells).
const DEPTH_TOLERANCE: f64 = 0.35;

#[test]
fn shipped_pipelines_agree_with_yosys_and_its_netlist_means_what_glint_simulates() {
    let Some(yosys_path) = tool("yosys") else {
        return;
    };
    let iverilog = tool("iverilog");
    // The shading pipelines (some 150 k NAND2 of multipliers) take Yosys minutes each, too long
    // for every CI run, so they are left out here (`glint report shade_blinn` runs Yosys on one
    // by hand); every other shipped pipeline, the cos^n blocks among them, is synthesised.
    let blocks = shipped()
        .into_iter()
        .filter(|net| report::report(net, report::DEFAULT_GATE_DELAY_PS).logic_gates() < 40_000.0);
    for net in blocks {
        let dir = scratch(&format!("yosys-{}", net.name));
        let started = std::time::Instant::now();
        let figures = yosys::synthesize_in(&net, &yosys_path, &dir).unwrap();
        let seconds = started.elapsed().as_secs_f64();
        let model = report::report(&net, report::DEFAULT_GATE_DELAY_PS);
        let ratio = model.logic_gates() / figures.gates_nand2();
        eprintln!(
            "{}: model {:.1} NAND2 outside ROMs, Yosys {:.1} ({:+.1} %); flip-flops {} / {}; critical path {} / {:?} cells; ROMs as logic {:?}; Yosys took {seconds:.1} s",
            net.name,
            model.logic_gates(),
            figures.gates_nand2(),
            100.0 * (ratio - 1.0),
            model.flip_flops,
            figures.flip_flops,
            model.critical_path_gates(),
            figures.longest_path,
            figures.roms,
        );
        assert!(
            (ratio - 1.0).abs() <= PIPELINE_TOLERANCE,
            "{}: the cost model gives {:.1} NAND2 equivalents outside ROMs, Yosys {:.1}: off by {:+.1} %",
            net.name,
            model.logic_gates(),
            figures.gates_nand2(),
            100.0 * (ratio - 1.0)
        );
        // Synthesis only ever removes flip-flops (constant or duplicate bits).
        assert!(figures.flip_flops <= model.flip_flops);
        assert!(figures.flip_flops > 0 || model.flip_flops == 0);
        let depth = figures.longest_path.expect("ltp reports a path") as f64;
        let depth_ratio = model.critical_path_gates() as f64 / depth;
        assert!(
            (depth_ratio - 1.0).abs() <= DEPTH_TOLERANCE,
            "{}: critical path {} gate delays by the model, {depth} cells by Yosys",
            net.name,
            model.critical_path_gates()
        );
        assert_eq!(
            figures.roms.len(),
            net.nodes.iter().filter(|n| n.kind.name() == "Rom").count()
        );
        if let Some(iverilog) = &iverilog {
            let stimulus = Stimuli::new(2000, 23).edges_first().build(&net);
            check_results(&net, &stimulus, &dir, iverilog, &[dir.join("synth.v")]);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// One-component pipelines of the datapath kinds at mid widths: RON components, the output
/// signal and its format, and inputs.
fn single_components() -> Vec<(&'static str, String)> {
    let pipeline = |name: &str,
                    inputs: &[(&str, &str)],
                    comps: &[&str],
                    out: &str,
                    format: &str| {
        let inputs: Vec<String> = inputs
            .iter()
            .map(|(n, f)| format!("(name: \"{n}\", format: \"{f}\")"))
            .collect();
        format!(
            "Pipeline(name: \"{name}\", inputs: [{}], outputs: [(name: \"o\", format: \"{format}\", from: \"{out}\")], out_valid: \"in_valid\", components: [{}])",
            inputs.join(", "),
            comps.join(", ")
        )
    };
    vec![
        (
            "adder",
            pipeline(
                "adder",
                &[("a", "u16.0"), ("b", "u16.0")],
                &[
                    r#"Add(name: "s", a: "a", b: "b", format: "u16.0", round: Truncate, overflow: Wrap)"#,
                ],
                "s",
                "u16.0",
            ),
        ),
        (
            "rounding saturating adder",
            pipeline(
                "sat_adder",
                &[("a", "s12.4"), ("b", "s12.4")],
                &[
                    r#"Add(name: "s", a: "a", b: "b", format: "s12.0", round: HalfUp, overflow: Saturate)"#,
                ],
                "s",
                "s12.0",
            ),
        ),
        (
            "mixed-sign subtractor",
            pipeline(
                "subtractor",
                &[("a", "u16.0"), ("b", "s12.4")],
                &[
                    r#"Add(name: "s", op: Sub, a: "a", b: "b", format: "s16.2", round: Truncate, overflow: Saturate)"#,
                ],
                "s",
                "s16.2",
            ),
        ),
        (
            "subtraction from a constant",
            pipeline(
                "sub_const",
                &[("a", "u16.0")],
                &[
                    r#"Const(name: "k", format: "u16.0", value: 21845.0)"#,
                    r#"Add(name: "s", op: Sub, a: "k", b: "a", format: "u16.0", round: Truncate, overflow: Wrap)"#,
                ],
                "s",
                "u16.0",
            ),
        ),
        (
            "signed multiplier",
            pipeline(
                "mul_ss",
                &[("a", "s12.0"), ("b", "s12.0")],
                &[
                    r#"Mul(name: "p", a: "a", b: "b", format: "s25.0", round: Truncate, overflow: Wrap)"#,
                ],
                "p",
                "s25.0",
            ),
        ),
        (
            "fig. 2's multiplier",
            pipeline(
                "mul_fig2",
                &[("a", "u10.0"), ("b", "s4.16")],
                &[
                    r#"Mul(name: "p", a: "a", b: "b", format: "s4.12", round: HalfUp, overflow: Saturate)"#,
                ],
                "p",
                "s4.12",
            ),
        ),
        (
            "multiplier, low half",
            pipeline(
                "mul_low",
                &[("a", "u16.0"), ("b", "u16.0")],
                &[
                    r#"Mul(name: "p", a: "a", b: "b", format: "u16.0", round: Truncate, overflow: Wrap)"#,
                ],
                "p",
                "u16.0",
            ),
        ),
        (
            "multiplier by a constant",
            pipeline(
                "mul_const",
                &[("a", "s4.12")],
                &[
                    r#"Const(name: "k", format: "u0.16", value: 0.585)"#,
                    r#"Mul(name: "p", a: "k", b: "a", format: "s1.17", round: Truncate, overflow: Saturate)"#,
                ],
                "p",
                "s1.17",
            ),
        ),
        (
            "comparator",
            pipeline(
                "cmp",
                &[("a", "s16.0"), ("b", "s16.0")],
                &[r#"Cmp(name: "c", op: Gt, a: "a", b: "b")"#],
                "c",
                "u1.0",
            ),
        ),
        (
            "comparator, mixed formats",
            pipeline(
                "cmp_mixed",
                &[("a", "u16.0"), ("b", "s16.3")],
                &[r#"Cmp(name: "c", op: Lt, a: "a", b: "b")"#],
                "c",
                "u1.0",
            ),
        ),
        (
            "comparison with a constant",
            pipeline(
                "cmp_const",
                &[("a", "s4.12")],
                &[
                    r#"Const(name: "k", format: "s4.12", value: 0.3719)"#,
                    r#"Cmp(name: "c", op: Le, a: "a", b: "k")"#,
                ],
                "c",
                "u1.0",
            ),
        ),
        (
            "multiplexer",
            pipeline(
                "mux",
                &[
                    ("s", "u3.0"),
                    ("d0", "u16.0"),
                    ("d1", "u16.0"),
                    ("d2", "u16.0"),
                    ("d3", "u16.0"),
                    ("d4", "u16.0"),
                    ("d5", "u16.0"),
                    ("d6", "u16.0"),
                    ("d7", "u16.0"),
                ],
                &[
                    r#"Mux(name: "m", sel: "s", inputs: ["d0", "d1", "d2", "d3", "d4", "d5", "d6", "d7"])"#,
                ],
                "m",
                "u16.0",
            ),
        ),
        (
            "priority encoder",
            pipeline(
                "priority",
                &[
                    ("r0", "u1.0"),
                    ("r1", "u1.0"),
                    ("r2", "u1.0"),
                    ("r3", "u1.0"),
                    ("r4", "u1.0"),
                    ("r5", "u1.0"),
                    ("r6", "u1.0"),
                    ("r7", "u1.0"),
                    ("r8", "u1.0"),
                    ("r9", "u1.0"),
                    ("r10", "u1.0"),
                    ("r11", "u1.0"),
                ],
                &[
                    r#"Priority(name: "p", inputs: ["r0", "r1", "r2", "r3", "r4", "r5", "r6", "r7", "r8", "r9", "r10", "r11"])"#,
                ],
                "p",
                "u4.0",
            ),
        ),
        (
            "barrel shifter",
            pipeline(
                "barrel",
                &[("a", "s16.0"), ("k", "u3.0")],
                &[r#"Shift(name: "s", a: "a", dir: Right, amount: "k", format: "s16.0")"#],
                "s",
                "s16.0",
            ),
        ),
        (
            "saturating narrowing",
            pipeline(
                "narrow",
                &[("a", "s32.0")],
                &[r#"Sat(name: "s", a: "a", format: "s16.0")"#],
                "s",
                "s16.0",
            ),
        ),
        (
            "clamp to a range",
            pipeline(
                "clamp",
                &[("a", "s16.0")],
                &[r#"Sat(name: "s", a: "a", format: "s16.0", min: -5.0, max: 100.0)"#],
                "s",
                "s16.0",
            ),
        ),
        (
            "register with enable",
            pipeline(
                "register",
                &[("a", "u16.0"), ("e", "u1.0")],
                &[r#"Reg(name: "r", d: "a", en: "e")"#],
                "r",
                "u16.0",
            ),
        ),
    ]
}

#[test]
fn cost_model_tracks_yosys_per_component_kind() {
    let Some(yosys_path) = tool("yosys") else {
        return;
    };
    let dir = scratch("yosys-kinds");
    let mut failures = Vec::new();
    for (what, text) in single_components() {
        let net = load_text(&dir, what.split(' ').next().unwrap(), &text);
        let figures = yosys::synthesize(&net, &yosys_path, &dir).unwrap();
        let model = report::report(&net, report::DEFAULT_GATE_DELAY_PS).logic_gates();
        let ratio = model / figures.gates_nand2();
        eprintln!(
            "{what}: model {model:.1}, Yosys {:.1} ({:+.1} %)",
            figures.gates_nand2(),
            100.0 * (ratio - 1.0)
        );
        if (ratio - 1.0).abs() > COMPONENT_TOLERANCE {
            failures.push(format!(
                "{what}: model {model:.1}, Yosys {:.1}",
                figures.gates_nand2()
            ));
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(failures.is_empty(), "off by more than 30 %: {failures:?}");
}

#[test]
fn yosys_netlists_of_random_pipelines_match_glint_on_every_cycle() {
    let (Some(yosys_path), Some(iverilog)) = (tool("yosys"), tool("iverilog")) else {
        return;
    };
    let dir = scratch("yosys-random");
    // Narrow formats only: Yosys needs minutes for the 64-bit multipliers of the wide profile
    // (Icarus checks those in tests/verilog_iverilog.rs).
    for seed in 1000..1006u64 {
        let net = netlists::load(&dir, seed, 30, Profile::Narrow);
        let started = std::time::Instant::now();
        yosys::synthesize_in(&net, &yosys_path, &dir).unwrap();
        eprintln!(
            "random pipeline {seed}: Yosys took {:.1} s",
            started.elapsed().as_secs_f64()
        );
        let stimulus = common::random_stimulus(&net, 300, seed);
        let context = format!("Yosys's netlist of random pipeline {seed}");
        check_every_cycle(
            &net,
            &stimulus,
            &dir,
            &iverilog,
            &[dir.join("synth.v")],
            &context,
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
