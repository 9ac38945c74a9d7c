//! Native code (Cranelift) for one stream against the reference simulator: a fuzz of random
//! synthetic netlists (seeds outside the fixed corpus the equivalence tests use) on random
//! stimuli with bubbles and long idle stretches, every signal of every cycle traced, and the
//! untraced run (bubble stretches fast-forwarded) giving the same outcome; and the native
//! backend really running where the host has a Cranelift backend.

mod common;

use common::netlists::{self, Profile};
use common::Recorder;
use common::{random_stimulus, Stimuli};
use glint::kernel::{Backend, Options, Program, Stream};
use glint::netlist;
use glint::sim;
use proptest::prelude::*;

/// Whether Cranelift has a backend for this host (the architectures it supports).
fn host_has_cranelift() -> bool {
    cfg!(any(
        target_arch = "x86_64",
        target_arch = "aarch64",
        target_arch = "riscv64",
        target_arch = "s390x"
    ))
}

#[test]
fn streams_run_natively_where_cranelift_can_compile() {
    let net = netlist::load("fig2_cosn").unwrap();
    let program = Program::new(&net);
    let native = program.single_backend(Options::default());
    let lanes = program.single_backend(Options {
        backend: Backend::Lanes,
        ..Options::default()
    });
    assert_eq!(lanes, Backend::Lanes);
    if host_has_cranelift() {
        assert_eq!(native, Backend::Native);
        let ms = program.native_compile_ms().expect("compiled");
        assert!(ms > 0.0, "a compile takes some time: {ms}");
    } else {
        assert_eq!(native, Backend::Lanes);
        assert_eq!(program.native_compile_ms(), None);
    }
}

/// A stream longer than one run of rows the native loop steps between interrupt checks
/// (2^16), with bubbles here and there: its results, cycles and misfits are the lane engine's.
#[test]
fn long_streams_with_bubbles_match_the_lane_engine() {
    let net = netlist::load("fig2_cosn").unwrap();
    let program = Program::new(&net);
    let stimulus = Stimuli::new(150_000, 3)
        .valid(|i| i % 7_919 > 40)
        .build(&net);
    let stream = Stream::from_stimulus(&stimulus);
    let lanes = Options {
        backend: Backend::Lanes,
        ..Options::default()
    };
    let want = program.run_stream(&stream, lanes).unwrap();
    let got = program.run_stream(&stream, Options::default()).unwrap();
    assert_eq!(got, want);
    assert_eq!(
        want.out_cycles.len(),
        stream.valid.iter().filter(|&&v| v).count()
    );
}

/// Native and lane engine give the same compact run (cycles, stepped cycles, ops evaluated,
/// results, misfits) on a stimulus; and the native trace is the reference's.
fn check(seed: u64, rows: usize, stimulus_seed: u64) {
    let net = netlists::netlist(seed, 36, Profile::Boundaries);
    let stimulus = random_stimulus(&net, rows, stimulus_seed);
    let mut want_trace = Recorder::default();
    let want = sim::run(&net, &stimulus, &mut want_trace, None);
    let program = Program::new(&net);
    let mut got_trace = Recorder::default();
    let got = program.run(&stimulus, Some(&mut got_trace), None, Options::default());
    match (&want, &got) {
        (Ok(w), Ok(g)) => {
            assert_eq!(w.cycles, g.cycles, "synthetic {seed}: cycles");
            assert_eq!(w.results, g.results, "synthetic {seed}: results");
            assert_eq!(w.misfits, g.misfits, "synthetic {seed}: misfits");
        }
        (Err(w), Err(g)) => assert_eq!(w, g, "synthetic {seed}: errors"),
        _ => panic!("synthetic {seed}: reference {want:?}, native {got:?}"),
    }
    assert_eq!(
        want_trace.cycles, got_trace.cycles,
        "synthetic {seed}: trace"
    );
    assert_eq!(want_trace.finished, got_trace.finished);
    let stream = Stream::from_stimulus(&stimulus);
    let native = program.run_stream(&stream, Options::default());
    let lanes = program.run_stream(
        &stream,
        Options {
            backend: Backend::Lanes,
            ..Options::default()
        },
    );
    assert_eq!(native, lanes, "synthetic {seed}: native against lanes");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]
    #[test]
    fn random_netlists_run_natively_as_the_reference_does(
        seed in 100_000u64..1_000_000_000,
        rows in 0usize..600,
        stimulus_seed in any::<u64>(),
    ) {
        check(seed, rows, stimulus_seed);
    }
}
