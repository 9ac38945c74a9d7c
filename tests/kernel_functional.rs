//! The speed ceilings compute the simulated bits: the functional evaluator (registers as
//! wires) on every shipped pipeline, and the hand-written Fig. 2 and Fig. 5 functions, against
//! the reference simulator's results.

use glint::bench::plain::Plain;
use glint::kernel::functional::Functional;
use glint::netlist::{self, Netlist, PipelineSource};
use glint::sim;
use glint::stimulus::{self, Stimulus};

fn simulated(net: &Netlist, stimulus: &Stimulus) -> Vec<u64> {
    let out = sim::run(net, stimulus, &mut sim::NoTrace, None).unwrap();
    out.results.iter().flat_map(|r| r.outputs.clone()).collect()
}

fn codes(stimulus: &Stimulus) -> Vec<u64> {
    stimulus.rows.iter().flat_map(|r| r.codes.clone()).collect()
}

/// Random rows plus every input code at the edges of each format (and every cosine code near
/// the fine/coarse boundary for Fig. 2).
fn rows_for(net: &Netlist) -> Stimulus {
    let mut rows: Vec<Vec<u64>> = stimulus::random(net, 30_000, 2)
        .rows
        .into_iter()
        .map(|r| r.codes)
        .collect();
    let edges = |p: &glint::netlist::Port| {
        let mask = p.format.mask();
        let mut e = vec![0, 1, 2, mask, mask - 1, mask / 2, mask / 2 + 1];
        e.extend((0..=mask.min(4096)).step_by(3));
        e
    };
    match net.inputs.len() {
        1 => rows.extend(edges(&net.inputs[0]).into_iter().map(|c| vec![c])),
        2 => {
            let (a, b) = (edges(&net.inputs[0]), edges(&net.inputs[1]));
            for &x in &a {
                for &y in b.iter().step_by(37) {
                    rows.push(vec![x, y]);
                }
            }
        }
        _ => {}
    }
    if net.name == "fig2_cosn" {
        for cos in (32768 - 300)..=32768u64 {
            for n in [0u64, 1, 2, 36, 999, 1000, 1023] {
                rows.push(vec![cos, n]);
            }
        }
    }
    stimulus::from_codes(net, rows)
}

#[test]
fn the_functional_evaluator_gives_the_simulated_bits() {
    for b in glint::builtin::BUILTINS {
        let net = netlist::load(b.name).unwrap();
        let f = Functional::new(&net).expect("shipped pipelines are feed-forward");
        let stimulus = rows_for(&net);
        let mut out = Vec::new();
        f.eval_rows(&codes(&stimulus), &mut out);
        assert_eq!(out, simulated(&net, &stimulus), "{}", b.name);
    }
}

#[test]
fn the_hand_written_functions_give_the_simulated_bits() {
    for b in glint::builtin::BUILTINS {
        let net = netlist::load(b.name).unwrap();
        let Some(plain) = Plain::of(&net) else {
            continue;
        };
        let stimulus = rows_for(&net);
        let mut out = vec![0; stimulus.rows.len()];
        plain.eval_rows(&codes(&stimulus), &mut out);
        assert_eq!(out, simulated(&net, &stimulus), "{}", b.name);
    }
    assert!(Plain::of(&netlist::load("fig2_cosn").unwrap()).is_some());
    assert!(Plain::of(&netlist::load("fig5_exp2").unwrap()).is_some());
}

#[test]
fn a_pipeline_whose_outputs_feed_back_has_no_function_of_its_row() {
    let text = r#"Pipeline(name: "acc", inputs: [(name: "x", format: "u4.0")],
        outputs: [(name: "sum", format: "u8.0", from: "r")], out_valid: "v",
        components: [Add(name: "next", a: "r", b: "x", format: "u8.0", round: Truncate, overflow: Wrap),
                     Reg(name: "r", d: "next", en: "in_valid"), Reg(name: "v", d: "in_valid")])"#;
    let net = netlist::load_source(text, &PipelineSource::Text("acc.ron".into())).unwrap();
    assert!(Functional::new(&net).is_none());
}
