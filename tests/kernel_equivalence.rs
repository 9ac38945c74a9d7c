//! The kernel against the reference simulator: the same code on every signal at every cycle,
//! the same results, cycle numbers and misfit counts, on every shipped pipeline and on random
//! synthetic netlists covering every component kind and every round and overflow mode, with
//! and without skipping, on stimuli with bubbles; and the kernel as the accuracy sweeps'
//! backend, giving the reference backend's codes row for row.

mod common;

use common::netlists::{self, Profile};
use common::random_stimulus;
use common::Recorder;
use glint::accuracy::{self, Backend, KernelBackend, SimBackend};
use glint::kernel::{self, Isa, Options, Program};
use glint::netlist::{self, Netlist};
use glint::sim::{self, Outcome};
use glint::stimulus::Stimulus;

const ALL_OFF: Options = Options {
    skip_stages: false,
    skip_stretches: false,
    isa: Isa::Baseline,
    backend: kernel::Backend::Native,
};

fn assert_same_outcome(what: &str, want: &Outcome, got: &Outcome) {
    assert_eq!(want.cycles, got.cycles, "{what}: cycles");
    assert_eq!(want.results, got.results, "{what}: results");
    assert_eq!(want.misfits, got.misfits, "{what}: misfit counts");
}

/// Reference and kernel on one stimulus: every signal of every cycle, and the outcomes, with
/// each skipping option; untraced runs (where stretches are skipped) give the same outcome.
fn check(net: &Netlist, stimulus: &Stimulus, what: &str) {
    let mut reference_trace = Recorder::default();
    let want = sim::run(net, stimulus, &mut reference_trace, None);
    let program = Program::new(net);
    // Native code, and the lane engine on one lane with every instruction set this CPU has,
    // each also with no skipping at all.
    let lanes = Options {
        backend: kernel::Backend::Lanes,
        ..Options::default()
    };
    let mut all = vec![
        Options::default(),
        ALL_OFF,
        Options {
            backend: kernel::Backend::Lanes,
            ..ALL_OFF
        },
    ];
    all.extend(
        Isa::available()
            .into_iter()
            .map(|isa| Options { isa, ..lanes }),
    );
    for options in all {
        let mut trace = Recorder::default();
        let got = program.run(stimulus, Some(&mut trace), None, options);
        match (&want, &got) {
            (Ok(w), Ok(g)) => assert_same_outcome(what, w, g),
            (Err(w), Err(g)) => assert_eq!(w, g, "{what}: errors"),
            _ => panic!("{what}: reference {want:?}, kernel {got:?}"),
        }
        assert_eq!(
            reference_trace.cycles.len(),
            trace.cycles.len(),
            "{what}: traced cycles"
        );
        for ((c, want_values), (d, got_values)) in reference_trace.cycles.iter().zip(&trace.cycles)
        {
            assert_eq!(c, d);
            if want_values != got_values {
                let diff: Vec<String> = want_values
                    .iter()
                    .zip(got_values)
                    .enumerate()
                    .filter(|(_, (a, b))| a != b)
                    .map(|(s, (a, b))| {
                        format!(
                            "{} ({}): reference {a:#x}, kernel {b:#x}",
                            net.signals[s].name, net.signals[s].format
                        )
                    })
                    .collect();
                panic!(
                    "{what}: cycle {c} differs ({options:?}):\n{}",
                    diff.join("\n")
                );
            }
        }
        assert_eq!(reference_trace.finished, trace.finished, "{what}: finish");
        let untraced = program.run(stimulus, None, None, options);
        match (&want, &untraced) {
            (Ok(w), Ok(g)) => assert_same_outcome(&format!("{what} untraced"), w, g),
            (Err(w), Err(g)) => assert_eq!(w, g, "{what}: errors"),
            _ => panic!("{what} untraced: reference {want:?}, kernel {untraced:?}"),
        }
    }
}

#[test]
fn every_shipped_pipeline_matches_the_reference_on_every_signal() {
    for b in glint::builtin::BUILTINS {
        let net = netlist::load(b.name).unwrap();
        for seed in 0..4 {
            let stimulus = random_stimulus(&net, 3000, seed);
            check(&net, &stimulus, &format!("{} seed {seed}", b.name));
        }
        // in-range random rows, all valid, as `glint sim --random` drives them
        let stimulus = glint::stimulus::random(&net, 3000, 9);
        check(&net, &stimulus, &format!("{} all valid", b.name));
        check(&net, &Stimulus::default(), &format!("{} empty", b.name));
    }
}

/// The kernel's backend against the reference's on the rows accuracy sweeps send (every row
/// valid, one per clock): the same codes, or both an error.
fn check_backend(net: &Netlist, rows: usize, seed: u64, what: &str) {
    let codes: Vec<u64> = random_stimulus(net, rows, seed)
        .rows
        .into_iter()
        .flat_map(|r| r.codes)
        .collect();
    match (
        SimBackend.eval(net, &codes),
        KernelBackend.eval(net, &codes),
    ) {
        (Ok(want), Ok(got)) => {
            assert_eq!(want.len(), rows * net.outputs.len(), "{what}: results");
            assert_eq!(want, got, "{what}: codes");
        }
        (Err(_), Err(_)) => {}
        (want, got) => panic!("{what}: reference backend {want:?}, kernel backend {got:?}"),
    }
}

#[test]
fn the_kernel_backend_gives_the_reference_backends_codes() {
    for b in glint::builtin::BUILTINS {
        let net = netlist::load(b.name).unwrap();
        check_backend(&net, 5000, 1, b.name);
        check_backend(&net, 0, 1, &format!("{} no rows", b.name));
    }
    for seed in 0..200 {
        check_backend(&synthetic(seed), 300, seed, &format!("synthetic {seed}"));
    }
    // A whole sweep: the same report through either backend.
    let net = netlist::load("fig5_exp2").unwrap();
    let options = accuracy::Options::default();
    let report = |backend: &dyn Backend| {
        format!(
            "{:?}",
            accuracy::measure(&net, backend, &options, None).unwrap()
        )
    };
    assert_eq!(report(&SimBackend), report(&KernelBackend));
}

/// Random pipeline `seed` of the tests here: formats at the kernel's word boundaries, one in
/// four narrow (which the kernel may run on 32-bit lanes).
fn synthetic(seed: u64) -> Netlist {
    let profile = if seed % 4 == 3 {
        Profile::Narrow
    } else {
        Profile::Boundaries
    };
    netlists::netlist(seed, 36, profile)
}

#[test]
fn synthetic_netlists_match_the_reference_on_every_signal() {
    for seed in 0..400 {
        let net = synthetic(seed);
        for run in 0..2 {
            let stimulus = random_stimulus(&net, 400, seed * 7 + run);
            check(&net, &stimulus, &format!("synthetic {seed} run {run}"));
        }
    }
}

/// The synthetic corpus reaches every op the kernel has, the register loop that needs a
/// second buffer, misfit counters, and skipped stretches: a test above that passes without
/// them would prove less than it says.
#[test]
fn the_synthetic_corpus_covers_every_op_and_skip() {
    let mut seen = std::collections::BTreeSet::new();
    let (mut two_phase, mut counters, mut skipped) = (false, false, false);
    let mut coverage = netlists::Coverage::default();
    for seed in 0..60 {
        let net = synthetic(seed);
        let program = Program::new(&net);
        seen.extend(program.op_names());
        two_phase |= program.two_phase();
        counters |= program.counters() > 0;
        let stimulus = random_stimulus(&net, 300, seed * 7);
        let stream = glint::kernel::Stream::from_stimulus(&stimulus);
        let run = program
            .run_stream(&stream, Options::default())
            .expect("synthetic netlists deliver every result");
        assert!(run.cycles >= 300, "the whole stimulus ran");
        skipped |= run.stepped < run.cycles;
        coverage.record(&net);
    }
    coverage.assert_covers();
    let all = [
        "Slice",
        "Concat",
        "Cmp",
        "AddSub",
        "Mul",
        "Convert",
        "Table",
        "Mux2",
        "MuxN",
        "Priority",
        "WideAdd",
        "WideMul",
        "WideCmp",
        "WideSat",
        "WideShift",
    ];
    let missing: Vec<&str> = all.iter().copied().filter(|n| !seen.contains(n)).collect();
    assert!(missing.is_empty(), "ops never compiled: {missing:?}");
    assert!(
        two_phase && counters && skipped,
        "two-phase {two_phase}, counters {counters}, skipped {skipped}"
    );
}
