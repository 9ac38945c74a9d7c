//! Skipping idle work: bubbles give the reference simulator's results, cycle numbers and misfit
//! counts while stages whose inputs did not change are not evaluated and stretches of bubbles
//! into a resting pipeline are not stepped; a netlist whose registers may take data while
//! `in_valid` is low is never fast-forwarded.

mod common;

use glint::kernel::{Options, Program, Stream};
use glint::netlist::{self, PipelineSource};
use glint::sim;
use glint::stimulus::Stimulus;

/// `rows` random rows, valid in bursts of `burst` separated by `gap` bubbles.
fn bursts(net: &glint::netlist::Netlist, rows: usize, burst: usize, gap: usize) -> Stimulus {
    common::Stimuli::new(rows, 3)
        .in_range()
        .valid(move |i| i % (burst + gap) < burst)
        .build(net)
}

fn same_as_reference(net: &glint::netlist::Netlist, stimulus: &Stimulus) -> glint::kernel::Run {
    let want = sim::run(net, stimulus, &mut sim::NoTrace, None).unwrap();
    let program = Program::new(net);
    let stream = Stream::from_stimulus(stimulus);
    let run = program.run_stream(&stream, Options::default()).unwrap();
    let got = run.clone().into_outcome(&stream, net.outputs.len());
    assert_eq!(want.results, got.results, "results and their cycles");
    assert_eq!(want.cycles, got.cycles);
    assert_eq!(want.misfits, got.misfits);
    run
}

#[test]
fn bubble_stretches_are_counted_not_stepped() {
    let net = netlist::load("fig2_cosn").unwrap();
    assert!(Program::new(&net).can_skip_stretches());
    let stimulus = bursts(&net, 20_000, 10, 90);
    let run = same_as_reference(&net, &stimulus);
    // each burst is stepped, plus the pipeline's drain; the rest of each gap is skipped
    assert!(
        run.stepped * 4 < run.cycles,
        "stepped {} of {}",
        run.stepped,
        run.cycles
    );
    assert_eq!(run.out_cycles.len(), 2000);
}

#[test]
fn idle_stages_are_not_evaluated() {
    let net = netlist::load("fig2_cosn").unwrap();
    let program = Program::new(&net);
    // one valid row in four: each stage is stale three cycles in four
    let stimulus = bursts(&net, 4000, 1, 3);
    let run = same_as_reference(&net, &stimulus);
    let full = program.ops() as u64 * (run.stepped + 1);
    assert!(
        run.ops_evaluated * 2 < full,
        "{} of {full}",
        run.ops_evaluated
    );
    every_op_runs_without_skipping(&program, &stimulus, &run);
}

/// Without skipping, every op runs every cycle, with `run`'s results and misfits.
fn every_op_runs_without_skipping(
    program: &Program,
    stimulus: &Stimulus,
    run: &glint::kernel::Run,
) {
    let stream = Stream::from_stimulus(stimulus);
    let off = Options {
        skip_stages: false,
        skip_stretches: false,
        ..Options::default()
    };
    let all = program.run_stream(&stream, off).unwrap();
    assert_eq!(all.ops_evaluated, program.ops() as u64 * (all.cycles + 1));
    assert_eq!(all.out_cycles, run.out_cycles);
    assert_eq!(all.outputs, run.outputs);
    assert_eq!(all.misfits, run.misfits);
}

/// Without skipping every op runs every cycle also in long runs of valid rows, where native
/// code steps a copy of its loop that knows the stages' valid bits high.
#[test]
fn without_skipping_long_valid_runs_evaluate_every_op() {
    let net = netlist::load("fig2_cosn").unwrap();
    let program = Program::new(&net);
    let stimulus = bursts(&net, 4000, 500, 3);
    let run = same_as_reference(&net, &stimulus);
    every_op_runs_without_skipping(&program, &stimulus, &run);
}

#[test]
fn registers_that_take_data_while_idle_forbid_fast_forwarding() {
    // `last` loads x every clock, valid or not: a bubble row changes the state.
    let text = r#"Pipeline(name: "last", inputs: [(name: "x", format: "u8.0")],
        outputs: [(name: "y", format: "u8.0", from: "hold")], out_valid: "v",
        components: [Reg(name: "last", d: "x"), Reg(name: "hold", d: "last", en: "v"),
                     Reg(name: "v", d: "in_valid")])"#;
    let net = netlist::load_source(text, &PipelineSource::Text("last.ron".into())).unwrap();
    assert!(!Program::new(&net).can_skip_stretches());
    let run = same_as_reference(&net, &bursts(&net, 3000, 3, 40));
    assert_eq!(run.stepped, run.cycles);
}

#[test]
fn misfits_on_bubble_rows_are_still_counted() {
    // The input side saturates on out-of-range codes whether the row is valid or not, as the
    // reference counts it; the stretch skip must evaluate it per bubble row.
    let text = r#"Pipeline(name: "sat", inputs: [(name: "x", format: "s8.0")],
        outputs: [(name: "y", format: "s4.0", from: "r")], out_valid: "v",
        components: [Sat(name: "s", a: "x", format: "s4.0"), Reg(name: "r", d: "s", en: "in_valid"),
                     Reg(name: "v", d: "in_valid")])"#;
    let net = netlist::load_source(text, &PipelineSource::Text("sat.ron".into())).unwrap();
    let program = Program::new(&net);
    assert!(program.can_skip_stretches());
    let stimulus = common::random_stimulus(&net, 5000, 8);
    let run = same_as_reference(&net, &stimulus);
    assert!(run.stepped < run.cycles);
    assert!(run.misfits.iter().any(|f| f.saturated > 0));
}
