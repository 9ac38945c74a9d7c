//! Icarus Verilog simulates the exported Verilog and must agree with glint's simulator to the
//! bit and to the cycle: on every shipped pipeline (built-ins and `pipelines/*.ron`), and on
//! synthetic pipelines that exercise every component kind, rounding and overflow mode over
//! mixed signed and unsigned formats.

mod common;
mod hdl_support;

use hdl_support::random::{self, Profile};

use glint::export::verilog::Options;
use glint::netlist::Netlist;

use hdl_support::*;

#[test]
fn every_shipped_pipeline_matches_icarus_on_edge_values() {
    let Some(iverilog) = tool("iverilog") else {
        return;
    };
    for net in shipped() {
        let dir = scratch(&format!("iverilog-{}", net.name));
        let stimulus = edge_stimulus(&net, 3000, 11);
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

/// What the random pipelines exercised, so that a generator change cannot quietly stop testing
/// a kind or a mode.
#[derive(Default)]
struct Coverage {
    seen: std::collections::BTreeSet<String>,
}

impl Coverage {
    fn record(&mut self, net: &Netlist) {
        use glint::component::Primitive;
        for node in &net.nodes {
            let sign = |f: glint::format::Format| if f.signed { "s" } else { "u" };
            let mut tags = vec![node.kind.name().to_string()];
            match &node.kind {
                Primitive::Add(a) => tags.push(format!(
                    "Add {:?} {:?} {:?} {}{}",
                    a.op,
                    a.round,
                    a.overflow,
                    sign(a.a),
                    sign(a.b)
                )),
                Primitive::Mul(m) => tags.push(format!(
                    "Mul {:?} {:?} {}{}",
                    m.round,
                    m.overflow,
                    sign(m.a),
                    sign(m.b)
                )),
                Primitive::Shift(s) => tags.push(format!(
                    "Shift {:?} {} {:?} {:?}",
                    s.dir,
                    if s.by.is_some() { "const" } else { "var" },
                    s.round,
                    s.overflow
                )),
                Primitive::Sat(s) => tags.push(format!("Sat {:?}", s.round)),
                Primitive::Cmp(c) => {
                    tags.push(format!("Cmp {:?} {}{}", c.op, sign(c.a), sign(c.b)))
                }
                Primitive::Mux(m)
                    if (m.count as u64)
                        < 1 << net.signals[node.inputs[0] as usize].format.width =>
                {
                    tags.push("Mux past the end".into())
                }
                Primitive::Rom(r) if (r.words.len() as u64) < 1 << r.addr_width => {
                    tags.push("Rom past the end".into())
                }
                Primitive::Reg(r) if r.has_enable => tags.push("Reg enable".into()),
                _ => {}
            }
            self.seen.extend(tags);
        }
    }

    fn assert_covers(&self) {
        let mut want: Vec<String> = [
            "Const",
            "Rom",
            "Cmp",
            "Mux",
            "Mul",
            "Add",
            "Reg",
            "Shift",
            "Slice",
            "Concat",
            "Sat",
            "Priority",
            "Mux past the end",
            "Rom past the end",
            "Reg enable",
            "Sat Truncate",
            "Sat HalfUp",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for round in ["Truncate", "HalfUp"] {
            for overflow in ["Wrap", "Saturate"] {
                for signs in ["uu", "us", "su", "ss"] {
                    want.push(format!("Mul {round} {overflow} {signs}"));
                    for op in ["Add", "Sub"] {
                        want.push(format!("Add {op} {round} {overflow} {signs}"));
                    }
                }
                for dir in ["Left", "Right"] {
                    for amount in ["const", "var"] {
                        want.push(format!("Shift {dir} {amount} {round} {overflow}"));
                    }
                }
            }
        }
        for op in ["Lt", "Le", "Gt", "Ge", "Eq", "Ne"] {
            for signs in ["uu", "us", "su", "ss"] {
                want.push(format!("Cmp {op} {signs}"));
            }
        }
        let missing: Vec<&String> = want.iter().filter(|w| !self.seen.contains(*w)).collect();
        assert!(
            missing.is_empty(),
            "the random pipelines never had: {missing:?}"
        );
    }
}

#[test]
fn random_pipelines_match_icarus_on_every_cycle() {
    let Some(iverilog) = tool("iverilog") else {
        return;
    };
    let dir = scratch("iverilog-random");
    let mut coverage = Coverage::default();
    for seed in 0..96u64 {
        let profile = if seed % 4 == 3 {
            Profile::Wide
        } else {
            Profile::Narrow
        };
        let net = random::load(&dir, seed, 50, profile);
        coverage.record(&net);
        let stimulus = common::random_stimulus(&net, 400, seed);
        let file = export(&net, &dir, &Options::default());
        let context = format!(
            "random pipeline {seed} ({})",
            dir.join(format!("random_{seed}.ron")).display()
        );
        check_every_cycle(&net, &stimulus, &dir, &iverilog, &[file], &context);
    }
    coverage.assert_covers();
    std::fs::remove_dir_all(&dir).unwrap();
}
