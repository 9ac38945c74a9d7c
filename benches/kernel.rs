//! Criterion benchmarks of the kernel on the shipped pipelines, each as throughput per element
//! (a cycle or a result) so that the rates compare directly: the reference simulator, the
//! kernel on one lane, on many lanes (one thread), with a VCD of every signal, and the two
//! ceilings (the functional evaluator and the hand-written function). `glint bench` reports the
//! same measurements with their ratios in one run.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glint::bench::plain::Plain;
use glint::kernel::functional::Functional;
use glint::kernel::{Options, Program, Stream};
use glint::output::vcd::VcdTrace;
use glint::sim::{self, NoTrace};
use glint::stimulus;
use std::hint::black_box;

const ROWS: usize = 200_000;

fn pipelines(c: &mut Criterion) {
    for name in ["fig2_cosn", "fig5_exp2"] {
        let net = glint::netlist::load(name).unwrap();
        let program = Program::new(&net);
        let stim = stimulus::random(&net, ROWS, 1);
        let stream = Stream::from_stimulus(&stim);
        let cycles = program
            .run_stream(&stream, Options::default())
            .unwrap()
            .cycles;
        let width = net.inputs.len();
        let streams: Vec<Stream> = stream
            .codes
            .chunks(4096 * width)
            .map(|c| Stream {
                codes: c.to_vec(),
                valid: vec![true; c.len() / width],
            })
            .collect();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut g = c.benchmark_group(name);
        g.sample_size(10);
        g.throughput(Throughput::Elements(cycles));
        g.bench_function(BenchmarkId::new("cycles", "reference"), |b| {
            b.iter(|| sim::run(&net, &stim, &mut NoTrace, None).unwrap())
        });
        g.bench_function(BenchmarkId::new("cycles", "kernel one lane"), |b| {
            b.iter(|| {
                program
                    .run_stream(black_box(&stream), Options::default())
                    .unwrap()
            })
        });
        g.bench_function(
            BenchmarkId::new("cycles", "kernel one lane with VCD"),
            |b| {
                b.iter(|| {
                    let mut out = Vec::with_capacity(64 << 20);
                    let mut trace = VcdTrace::new(&mut out, &net, "bench").unwrap();
                    program
                        .run(&stim, Some(&mut trace), None, Options::default())
                        .unwrap();
                })
            },
        );
        g.throughput(Throughput::Elements(ROWS as u64));
        g.bench_function(
            BenchmarkId::new("results", "kernel lanes one thread"),
            |b| {
                b.iter(|| {
                    one.install(|| program.run_batch(black_box(&streams), Options::default()))
                })
            },
        );
        if let Some(f) = Functional::new(&net) {
            let mut out = Vec::with_capacity(ROWS);
            g.bench_function(BenchmarkId::new("results", "functional evaluator"), |b| {
                b.iter(|| {
                    out.clear();
                    f.eval_rows(black_box(&stream.codes), &mut out)
                })
            });
        }
        if let Some(p) = Plain::of(&net) {
            let mut out = vec![0; ROWS];
            g.bench_function(BenchmarkId::new("results", "plain function"), |b| {
                b.iter(|| p.eval_rows(black_box(&stream.codes), &mut out))
            });
        }
        g.finish();
    }
}

criterion_group!(benches, pipelines);
criterion_main!(benches);
