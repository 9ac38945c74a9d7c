//! Verilator runs glint's exported Verilog and must give the kernel's results, code for code and
//! cycle for cycle: every shipped pipeline and random pipelines of every component kind, in one
//! combined model (one build). The ROMs-as-arrays export `glint bench --verilator` uses is held
//! to Icarus Verilog and to Verilator's lint too, and `glint bench --verilator` itself is run.

mod common;

use common::hdl::*;
use common::netlists::{self, Profile};
use common::Stimuli;
use glint::bench::verilator::{compare, Model};
use glint::export::verilog::{self, Options, RomStyle};
use glint::kernel::{Options as KernelOptions, Program, Stream};
use glint::netlist::Netlist;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Writes `net`'s export with ROMs as arrays to `dir/<module>.v`.
fn export_arrays(net: &Netlist, dir: &Path, options: &Options) -> PathBuf {
    let path = dir.join(format!("{}.v", verilog::module_name(net)));
    std::fs::write(
        &path,
        verilog::verilog_with_roms(net, options, RomStyle::Array),
    )
    .unwrap();
    path
}

fn random_nets(dir: &Path, seeds: std::ops::Range<u64>) -> Vec<Netlist> {
    seeds
        .map(|seed| {
            let profile = if seed % 3 == 2 {
                Profile::Wide
            } else {
                Profile::Narrow
            };
            netlists::load(dir, seed, 50, profile)
        })
        .collect()
}

#[test]
fn shipped_and_random_pipelines_match_verilator() {
    let Some(verilator) = tool("verilator") else {
        return;
    };
    let dir = scratch("verilator-model");
    let mut nets = shipped();
    let shipped_count = nets.len();
    nets.extend(random_nets(&dir, 0..12));
    let streams: Vec<Stream> = nets
        .iter()
        .enumerate()
        .map(|(k, net)| {
            let stimulus = if k < shipped_count {
                Stimuli::new(3000, 11).edges_first().build(net)
            } else {
                common::random_stimulus(net, 400, k as u64)
            };
            Stream::from_stimulus(&stimulus)
        })
        .collect();
    let runs: Vec<_> = nets
        .iter()
        .zip(&streams)
        .map(|(net, s)| {
            Program::new(net)
                .run_stream(s, KernelOptions::default())
                .unwrap_or_else(|e| panic!("{}: {e}", net.name))
        })
        .collect();
    let refs: Vec<&Netlist> = nets.iter().collect();
    let model = Model::build(&verilator, &refs, RomStyle::Array, false).unwrap();
    assert_eq!(model.pipelines().len(), nets.len());
    let cycles = runs.iter().map(|r| r.cycles).max().unwrap();
    let stream_refs: Vec<&Stream> = streams.iter().collect();
    let run = model.run(&stream_refs, cycles, 1).unwrap();
    assert_eq!(run.seconds.len(), 1);
    assert!(run.vcd_bytes.is_none());
    for (k, net) in nets.iter().enumerate() {
        assert!(
            !runs[k].out_cycles.is_empty(),
            "{}: no results to compare",
            net.name
        );
        compare(net, &streams[k], &runs[k], &run.results[k])
            .unwrap_or_else(|e| panic!("{}: {e}", net.name));
    }
    // The comparison can fail: one result changed is named.
    let mut wrong = run.results[0].clone();
    wrong.outputs[7] ^= 1;
    let e = compare(&nets[0], &streams[0], &runs[0], &wrong)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("Verilator differs from glint at result 7 (row "),
        "{e}"
    );
    drop(model);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rom_arrays_match_icarus() {
    let Some(iverilog) = tool("iverilog") else {
        return;
    };
    let dir = scratch("iverilog-rom-arrays");
    for net in shipped() {
        let stimulus = Stimuli::new(3000, 11).edges_first().build(&net);
        for options in [Options::default(), Options { rom_modules: true }] {
            let file = export_arrays(&net, &dir, &options);
            check_results(&net, &stimulus, &dir, &iverilog, &[file]);
        }
    }
    for (seed, net) in (0..).zip(random_nets(&dir, 0..24)) {
        let stimulus = common::random_stimulus(&net, 400, seed);
        let file = export_arrays(&net, &dir, &Options::default());
        let context = format!("random pipeline {seed}, ROMs as arrays");
        check_every_cycle(&net, &stimulus, &dir, &iverilog, &[file], &context);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rom_arrays_lint_clean() {
    let Some(verilator) = tool("verilator") else {
        return;
    };
    let dir = scratch("verilator-rom-arrays-lint");
    let mut nets = shipped();
    nets.extend(random_nets(&dir, 0..24));
    for net in &nets {
        for options in [Options::default(), Options { rom_modules: true }] {
            let file = export_arrays(net, &dir, &options);
            let (_, stderr) = run(Command::new(&verilator)
                .current_dir(&dir)
                .args(["--lint-only", "-Wall"])
                .arg(&file));
            assert!(
                stderr.trim().is_empty(),
                "{} (ROMs as arrays, modules {}): verilator --lint-only -Wall:\n{stderr}",
                net.name,
                options.rom_modules
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A ROM with fewer words than its address reaches reads 0 past the end, as a case statement
/// does; with exactly as many, the index is the address.
#[test]
fn rom_array_text() {
    let net = glint::netlist::load("fig2_onepct").unwrap();
    let text = verilog::verilog_with_roms(&net, &Options::default(), RomStyle::Array);
    assert!(text.contains("reg [14:0] rom_g__words [0:256];"), "{text}");
    assert!(
        text.contains("assign rom_g = addr < 9'd257 ? rom_g__words[addr] : 15'h0000;"),
        "{text}"
    );
    assert!(!text.contains("case (rom"), "{text}");
    let net = glint::netlist::load("fig2_cosn").unwrap();
    let text = verilog::verilog_with_roms(&net, &Options::default(), RomStyle::Array);
    assert!(
        text.contains("assign rom_coarse = rom_coarse__words[addr_coarse];"),
        "{text}"
    );
    assert!(text.contains("        rom_fine__words[255] = 12'ha3b;"));
    // The default export is unchanged: case statements.
    assert_eq!(
        verilog::verilog(&net, &Options::default()),
        verilog::verilog_with_roms(&net, &Options::default(), RomStyle::Case)
    );
}

fn glint() -> Command {
    Command::new(env!("CARGO_BIN_EXE_glint"))
}

#[test]
fn bench_with_verilator() {
    let Some(_) = tool("verilator") else {
        return;
    };
    let out = glint()
        .args([
            "bench",
            "fig5_exp2",
            "--rows",
            "3000",
            "--reps",
            "2",
            "--verilator",
            "--json",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for key in [
        "verilator_cycles_per_s",
        "verilator_vcd_cycles_per_s",
        "verilator_vcd_bytes_per_cycle",
    ] {
        assert!(json[key].as_f64().unwrap() > 0.0, "{key}: {}", json[key]);
    }
    for key in [
        "single_lane_vs_verilator",
        "lanes_vs_verilator",
        "lanes_one_thread_vs_verilator",
        "vcd_vs_verilator_vcd",
        "vcd_bytes_vs_verilator",
        "vcd_registers_vs_verilator_vcd",
        "vcd_registers_bytes_vs_verilator",
    ] {
        assert!(json["ratios"][key].as_f64().unwrap() > 0.0, "{key}");
    }
    let v = &json["verilator"];
    // Every result of both runs (3000 rows, and the traced tenth) compared.
    assert_eq!(v["results_compared"], 3300);
    assert_eq!(v["roms"], "arrays");
    assert!(v["version"].as_str().unwrap().starts_with("Verilator"));
    assert!(v["flags"].as_str().unwrap().contains("-O3"));
    assert_eq!(v["cycles_per_s"]["reps"].as_array().unwrap().len(), 2);
    let names: Vec<&str> = json["baselines"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["name"].as_str().unwrap())
        .collect();
    assert_eq!(names.len(), 2);
    assert!(names[1].starts_with("Verilator"), "{names:?}");
}

#[test]
fn bench_without_verilator() {
    // Not asked for: null.
    let out = glint()
        .args([
            "bench",
            "fig5_exp2",
            "--rows",
            "100",
            "--reps",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(json["verilator_cycles_per_s"].is_null());
    assert!(json["verilator"].is_null());
    assert!(json["ratios"]["single_lane_vs_verilator"].is_null());
    // Asked for but not installed: an error before anything runs.
    let out = glint()
        .args(["bench", "fig5_exp2", "--rows", "100", "--verilator"])
        .env("PATH", "")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("`verilator` is not on PATH"), "{stderr}");
    assert!(out.stdout.is_empty());
    // The ROM style only means something with --verilator.
    let out = glint()
        .args(["bench", "--verilator-roms", "case"])
        .output()
        .unwrap();
    assert!(!out.status.success());
}
