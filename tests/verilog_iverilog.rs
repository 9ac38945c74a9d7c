//! Icarus Verilog simulates the exported Verilog and must agree with glint's simulator to the
//! bit and to the cycle: on every shipped pipeline (built-ins and `pipelines/*.ron`), and on
//! synthetic pipelines that exercise every component kind, rounding and overflow mode over
//! mixed signed and unsigned formats.

mod common;

use common::netlists::{self, Profile};

use glint::export::verilog::Options;

use common::hdl::*;
use common::Stimuli;

#[test]
fn every_shipped_pipeline_matches_icarus_on_edge_values() {
    let Some(iverilog) = tool("iverilog") else {
        return;
    };
    for net in shipped() {
        let dir = scratch(&format!("iverilog-{}", net.name));
        let stimulus = Stimuli::new(3000, 11).edges_first().build(&net);
        assert!(stimulus.rows.len() >= 3000);
        let file = export(&net, &dir, &Options::default());
        let latency = check_results(&net, &stimulus, &dir, &iverilog, &[file]);
        eprintln!(
            "{}: {} rows identical in Icarus Verilog, latency {latency}",
            net.name,
            stimulus.rows.len()
        );
        // ROMs as modules of their own mean the same.
        let file = export(&net, &dir, &Options { rom_modules: true });
        check_results(&net, &stimulus, &dir, &iverilog, &[file]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn keywords_and_flattened_names_become_legal_and_distinct() {
    let Some(iverilog) = tool("iverilog") else {
        return;
    };
    let dir = scratch("iverilog-names");
    let net = awkward_names(&dir);
    let text = glint::export::verilog::verilog(&net, &Options::default());
    assert!(text.contains("module module_ ("), "{text}");
    for port in ["input_", "wire_", "output_", "begin_", "logic_"] {
        assert!(
            text.contains(&format!(" {port} /*")),
            "no port {port}:\n{text}"
        );
    }
    assert!(text.contains("exp2__mul_2") && text.contains("exp2__mul;"));
    let stimulus = common::random_stimulus(&net, 500, 4);
    let file = export(&net, &dir, &Options::default());
    check_every_cycle(&net, &stimulus, &dir, &iverilog, &[file], "awkward names");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The profile of random pipeline `seed` here: one in four wide.
fn profile(seed: u64) -> Profile {
    if seed % 4 == 3 {
        Profile::Wide
    } else {
        Profile::Narrow
    }
}

/// The pipelines the test below runs exercise every kind and mode (checked without Icarus, so
/// that a generator change cannot quietly stop testing one).
#[test]
fn the_random_pipelines_cover_every_kind_and_mode() {
    let mut coverage = netlists::Coverage::default();
    for seed in 0..96u64 {
        coverage.record(&netlists::netlist(seed, 50, profile(seed)));
    }
    coverage.assert_covers();
}

#[test]
fn random_pipelines_match_icarus_on_every_cycle() {
    let Some(iverilog) = tool("iverilog") else {
        return;
    };
    let dir = scratch("iverilog-random");
    for seed in 0..96u64 {
        let net = netlists::load(&dir, seed, 50, profile(seed));
        let stimulus = common::random_stimulus(&net, 400, seed);
        let file = export(&net, &dir, &Options::default());
        let context = format!(
            "random pipeline {seed} ({})",
            dir.join(format!("random_{seed}.ron")).display()
        );
        check_every_cycle(&net, &stimulus, &dir, &iverilog, &[file], &context);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
