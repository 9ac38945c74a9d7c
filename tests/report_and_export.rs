//! `glint report` and `glint export verilog` from the outside: the latency the report derives
//! from the netlist is the one the simulator measures, the JSON holds what the issue asks for
//! and adds up, the output is deterministic, and bad input gets an error, not a file.

mod common;

use common::hdl::*;
use common::netlists::{self, Profile};
use glint::report;
use glint::sim::{self, NoTrace};
use glint::stimulus;
use serde_json::Value;
use std::process::{Command, Output};

fn glint(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(args)
        .output()
        .unwrap()
}

fn json(args: &[&str]) -> Value {
    let out = glint(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

#[test]
fn latency_from_the_netlist_is_what_the_simulator_measures() {
    let dir = scratch("report-latency");
    let mut nets = shipped();
    nets.extend((0..16).map(|seed| netlists::load(&dir, seed, 30, Profile::Narrow)));
    for net in nets {
        let r = report::report(&net, report::DEFAULT_GATE_DELAY_PS);
        let stimulus = stimulus::random(&net, 200, 3);
        let outcome = sim::run(&net, &stimulus, &mut NoTrace, None).unwrap();
        let (lo, hi) = outcome.latency().unwrap();
        assert_eq!(lo, hi, "{}", net.name);
        assert_eq!(r.latency, Some(hi as u32), "{}", net.name);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn shipped_latencies_are_the_documented_ones() {
    let latency = |name: &str| {
        let net = glint::netlist::load(name).unwrap();
        report::report(&net, 50.0).latency
    };
    assert_eq!(latency("fig2_cosn"), Some(5));
    assert_eq!(latency("fig5_exp2"), Some(3));
}

#[test]
fn stage_depths_are_the_delays_along_their_paths() {
    let dir = scratch("report-paths");
    let mut nets = shipped();
    nets.extend((0..32).map(|seed| {
        let profile = if seed % 2 == 0 {
            Profile::Narrow
        } else {
            Profile::Wide
        };
        netlists::load(&dir, seed, 40, profile)
    }));
    for net in nets {
        let r = report::report(&net, 50.0);
        assert!(r.gates.is_finite() && r.gates >= 0.0);
        let total: f64 = r.components.iter().map(|c| c.cost.gates).sum();
        assert!((total - r.gates).abs() < 1e-6);
        assert_eq!(
            r.rom_bits,
            r.components.iter().map(|c| c.cost.rom_bits).sum::<u64>()
        );
        for stage in &r.stages {
            // The path names signals: its components' delays, plus an enable's MUX2 when the
            // path ends in a register with one, make the stage's depth.
            let delay_of = |name: &str| {
                r.components
                    .iter()
                    .find(|c| c.name == name && c.kind != "Reg")
                    .map_or(0, |c| c.cost.delay)
            };
            let along: u32 = stage.path.iter().map(|n| delay_of(n)).sum();
            let end = stage.path.last().unwrap();
            let enable = net.nodes.iter().find(|n| &n.name == end).is_some_and(
                |n| matches!(&n.kind, glint::component::Primitive::Reg(reg) if reg.has_enable),
            );
            let expected = along + if enable { glint::cost::ENABLE_DELAY } else { 0 };
            assert_eq!(
                stage.depth, expected,
                "{} {}: {:?}",
                net.name, stage.label, stage.path
            );
        }
        let worst = r.stages.iter().map(|s| s.depth).max().unwrap_or(0);
        assert_eq!(r.critical_path_gates(), worst, "{}", net.name);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn json_report_holds_the_figures_and_they_add_up() {
    let j = json(&["report", "fig2_cosn", "--json", "--no-yosys"]);
    for key in [
        "gates_nand2",
        "flip_flops",
        "rom_bits",
        "latency_cycles",
        "critical_path_gates",
        "components",
        "clock_mhz",
        "stages",
    ] {
        assert!(!j[key].is_null(), "missing {key}");
    }
    // 150 before fig5's zero detect, which carries its flag through two one-bit registers.
    assert_eq!(j["flip_flops"], 152);
    assert_eq!(j["rom_bits"], 256 * 12 + 512 * 16);
    assert_eq!(j["latency_cycles"], 5);
    assert!(j["yosys"].is_null());
    let components = j["components"].as_array().unwrap();
    assert_eq!(components.len(), 59);
    let sum: f64 = components
        .iter()
        .map(|c| c["gates_nand2"].as_f64().unwrap())
        .sum();
    assert!((sum - j["gates_nand2"].as_f64().unwrap()).abs() < 1e-6);
    for c in components {
        for key in ["name", "kind", "gates_nand2", "rom_bits", "delay_gates"] {
            assert!(!c[key].is_null(), "component without {key}: {c}");
        }
    }
    let rom = components
        .iter()
        .find(|c| c["name"] == "rom_coarse")
        .unwrap();
    assert_eq!(rom["rom_bits"], 512 * 16);
    // 512 words from 9 address bits: 1.5 · (512 + 32 + 16) + 0.5 · 9.
    assert_eq!(rom["gates_nand2"], 844.5);
    let table = &j["direct_table"];
    assert_eq!(
        table["same_formats"]["bits"].as_f64().unwrap(),
        (32769u64 * 1001 * 16) as f64
    );
    assert!(table["same_accuracy"]["bits"].as_f64().unwrap() > 4.0 * 8.0 * 1024.0 * 1024.0);
    // The clock follows from the critical path and the gate delay.
    let slow = json(&[
        "report",
        "fig2_cosn",
        "--json",
        "--no-yosys",
        "--gate-delay-ps",
        "100",
    ]);
    let cp = j["critical_path_gates"].as_u64().unwrap() as f64;
    let overhead = glint::cost::REGISTER_OVERHEAD as f64;
    assert_eq!(
        slow["clock_period_ps"].as_f64().unwrap(),
        (cp + overhead) * 100.0
    );
    assert!(j["direct_table"].is_object());
    let fig5 = json(&["report", "fig5_exp2", "--json", "--no-yosys"]);
    assert!(fig5["direct_table"].is_null());
}

#[test]
fn compare_puts_variants_side_by_side() {
    let out = glint(&[
        "report",
        "--no-yosys",
        "--compare",
        "fig2_cosn",
        "fig5_exp2",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let header = text.lines().find(|l| l.contains("fig2_cosn")).unwrap();
    assert!(header.contains("fig5_exp2"), "{text}");
    assert!(text.contains("latency (cycles)"));
    let j = json(&[
        "report",
        "--json",
        "--no-yosys",
        "--compare",
        "fig2_cosn",
        "fig5_exp2",
    ]);
    let variants = j["variants"].as_array().unwrap();
    assert_eq!(variants.len(), 2);
    assert_eq!(variants[0]["pipeline"], "fig2_cosn");
    assert_eq!(variants[1]["latency_cycles"], 3);
}

#[test]
fn output_is_deterministic() {
    for args in [
        &["report", "--json", "--no-yosys"][..],
        &["report", "--no-yosys"][..],
        &["export", "verilog", "fig2_cosn"][..],
    ] {
        let a = glint(args);
        let b = glint(args);
        assert!(a.status.success());
        assert_eq!(a.stdout, b.stdout, "{args:?}");
    }
}

#[test]
fn export_writes_a_file_or_an_error() {
    let dir = scratch("export-cli");
    let file = dir.join("fig5_exp2.v");
    let out = glint(&[
        "export",
        "verilog",
        "fig5_exp2",
        "-o",
        file.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert!(out.stdout.is_empty());
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("module fig5_exp2 ("));
    assert_eq!(
        text.as_bytes(),
        &glint(&["export", "verilog", "fig5_exp2"]).stdout[..]
    );
    let missing = dir.join("no/such/folder/x.v");
    let out = glint(&[
        "export",
        "verilog",
        "fig5_exp2",
        "-o",
        missing.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not exist"));
    let out = glint(&["export", "verilog", "no_such_pipeline"]);
    assert!(!out.status.success());
    assert!(out.stdout.is_empty());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no_such_pipeline"));
    let out = glint(&["report", "--gate-delay-ps", "0"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("gate-delay-ps"));
    // Nothing half-written is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(leftovers.len(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn report_with_yosys_shows_both_figures() {
    if tool("yosys").is_none() {
        return;
    }
    let dir = scratch("report-yosys");
    let file = dir.join("adder.ron");
    std::fs::write(
        &file,
        r#"Pipeline(name: "adder", inputs: [(name: "a", format: "u12.4"), (name: "b", format: "s8.8")],
            outputs: [(name: "s", format: "s12.4", from: "r")], out_valid: "v",
            components: [
                Add(name: "sum", a: "a", b: "b", format: "s12.4", round: HalfUp, overflow: Saturate),
                Reg(name: "r", d: "sum", en: "in_valid"),
                Reg(name: "v", d: "in_valid"),
            ])"#,
    )
    .unwrap();
    let path = file.to_str().unwrap();
    let j = json(&["report", path, "--json"]);
    let y = &j["yosys"];
    assert!(y["gates_nand2"].as_f64().unwrap() > 0.0);
    assert_eq!(y["flip_flops"], 17);
    let ratio = y["model_over_yosys"].as_f64().unwrap();
    assert!((0.75..=1.25).contains(&ratio), "{ratio}");
    let text = String::from_utf8(glint(&["report", path]).stdout).unwrap();
    assert!(text.contains("logic outside ROMs (NAND2)"), "{text}");
    assert!(text.contains("Yosys"), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}
