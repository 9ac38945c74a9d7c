//! Lanes: `L` streams in lockstep give exactly what `L` runs of their own give (results, cycle
//! numbers, misfit counts, errors), whatever the lane count, and many streams split across
//! threads come back in stream order, the same for every thread count.

mod common;

use common::netlists::{self, Profile};
use common::random_stimulus;
use glint::kernel::{Options, Program, Run, Stream};
use glint::netlist::{self, PipelineSource};
use glint::sim;

/// Streams of different lengths (including empty ones) with bubbles.
fn streams_for(net: &glint::netlist::Netlist, count: usize, seed: u64) -> Vec<Stream> {
    (0..count)
        .map(|i| {
            let rows = [0, 1, 7, 150, 333, 600][(i + seed as usize) % 6];
            Stream::from_stimulus(&random_stimulus(net, rows, seed * 100 + i as u64))
        })
        .collect()
}

fn single_runs(program: &Program, streams: &[Stream]) -> Vec<glint::Result<Run>> {
    streams
        .iter()
        .map(|s| program.run_stream(s, Options::default()))
        .collect()
}

/// Cycles, out cycles, output codes and misfit counts of a run, or its error.
type Essence = Result<(u64, Vec<u64>, Vec<u64>, Vec<glint::sim::MisfitCounts>), String>;

/// The parts of a run a lane must reproduce: `stepped` is shared bookkeeping of the lockstep
/// group (stretches are skipped only when every lane rests), so it is left out.
fn essence(r: &glint::Result<Run>) -> Essence {
    r.as_ref()
        .map(|r| {
            (
                r.cycles,
                r.out_cycles.clone(),
                r.outputs.clone(),
                r.misfits.clone(),
            )
        })
        .map_err(|e| e.to_string())
}

fn assert_lanes_match(program: &Program, streams: &[Stream], what: &str) {
    let want: Vec<_> = single_runs(program, streams).iter().map(essence).collect();
    let refs: Vec<&Stream> = streams.iter().collect();
    let by_4: Vec<_> = program
        .run_lanes::<4>(&refs, Options::default())
        .iter()
        .map(essence)
        .collect();
    let by_16: Vec<_> = program
        .run_lanes::<16>(&refs, Options::default())
        .iter()
        .map(essence)
        .collect();
    let batch: Vec<_> = program
        .run_batch(streams, Options::default())
        .iter()
        .map(essence)
        .collect();
    assert_eq!(want, by_4, "{what}: 4 lanes");
    assert_eq!(want, by_16, "{what}: 16 lanes");
    assert_eq!(want, batch, "{what}: batch");
}

#[test]
fn lanes_give_the_runs_of_their_own() {
    for b in glint::builtin::BUILTINS {
        let net = netlist::load(b.name).unwrap();
        let program = Program::new(&net);
        let streams = streams_for(&net, 37, 1);
        assert_lanes_match(&program, &streams, b.name);
        // and each single run is the reference simulator's
        for s in &streams[..6] {
            let stimulus = glint::stimulus::Stimulus {
                rows: (0..s.rows())
                    .map(|r| glint::stimulus::Row {
                        codes: s.codes[r * net.inputs.len()..(r + 1) * net.inputs.len()].to_vec(),
                        reals: vec![0.0; net.inputs.len()],
                        valid: s.valid[r],
                    })
                    .collect(),
                clamped: 0,
            };
            let want = sim::run(&net, &stimulus, &mut sim::NoTrace, None).unwrap();
            let got = program
                .run_stream(s, Options::default())
                .unwrap()
                .into_outcome(s, net.outputs.len());
            assert_eq!(want.results, got.results);
            assert_eq!(want.cycles, got.cycles);
            assert_eq!(want.misfits, got.misfits);
        }
    }
    for seed in 0..30 {
        let net = netlists::netlist(seed, 36, Profile::Boundaries);
        let program = Program::new(&net);
        assert_lanes_match(
            &program,
            &streams_for(&net, 9, seed),
            &format!("synthetic {seed}"),
        );
    }
}

/// A lane whose run fails fails alone, with the error its own run gives.
#[test]
fn a_failing_lane_fails_alone() {
    // out_valid follows bit 0 of x: a row with that bit set and no valid input is an error;
    // and `never` never delivers, so valid rows end in the drain error.
    let echo = r#"Pipeline(name: "echo", inputs: [(name: "x", format: "u4.0")],
        outputs: [(name: "y", format: "u4.0", from: "r")], out_valid: "odd",
        components: [Reg(name: "r", d: "x", en: "in_valid"), Slice(name: "odd", a: "r", hi: 0, lo: 0)])"#;
    let never = r#"Pipeline(name: "never", inputs: [(name: "x", format: "u4.0")],
        outputs: [(name: "y", format: "u4.0", from: "r")], out_valid: "zero",
        components: [Reg(name: "r", d: "x"), Const(name: "zero", format: "u1.0", value: 0.0)])"#;
    for text in [echo, never] {
        let net = netlist::load_source(text, &PipelineSource::Text("t.ron".into())).unwrap();
        let program = Program::new(&net);
        let streams = streams_for(&net, 20, 3);
        let runs = single_runs(&program, &streams);
        assert!(runs.iter().any(|r| r.is_err()), "some lane fails");
        assert!(runs.iter().any(|r| r.is_ok()), "some lane succeeds");
        assert_lanes_match(&program, &streams, &net.name);
    }
}

#[test]
fn the_batch_order_does_not_depend_on_the_thread_count() {
    let net = netlist::load("fig2_cosn").unwrap();
    let program = Program::new(&net);
    let streams = streams_for(&net, 70, 5);
    let in_pool = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| program.run_batch(&streams, Options::default()))
            .iter()
            .map(essence)
            .collect::<Vec<_>>()
    };
    let one = in_pool(1);
    assert_eq!(one.len(), streams.len());
    assert_eq!(one, in_pool(2));
    assert_eq!(one, in_pool(3));
    assert_eq!(one, in_pool(8));
    let want: Vec<_> = single_runs(&program, &streams)
        .iter()
        .map(essence)
        .collect();
    assert_eq!(one, want);
}
