//! Speed measurements of one pipeline, all in the same run so that their ratios mean
//! something on a shared, noisy machine: the reference simulator, the kernel on one lane, the
//! kernel on many lanes over every core, the kernel writing a VCD, the functional evaluator and
//! (for the shipped Fig. 2 and Fig. 5) a hand-written Rust function of the same bits. Each is
//! timed several times and the median kept.
//!
//! Other simulators slot in as further [`Baseline`]s measured on the same stimulus: Verilator
//! on glint's exported Verilog is [`verilator`] (`glint bench --verilator`).

pub mod plain;
pub mod scene;
pub mod verilator;

use crate::error::Result;
use crate::kernel::functional::Functional;
use crate::kernel::{Backend, Options, Program, Stream};
use crate::netlist::Netlist;
use crate::output::atomic::AtomicFile;
use crate::output::fst::FstTrace;
use crate::output::offload::Offload;
use crate::output::scope::WaveOptions;
use crate::output::vcd::VcdTrace;
use crate::output::wave::WaveFormat;
use crate::sim::{self, NoTrace, Trace};
use crate::stimulus;
use plain::Plain;
use std::cell::Cell;
use std::io::{Seek, SeekFrom, Write};
use std::time::Instant;

/// How much to measure.
#[derive(Clone, Copy, Debug)]
pub struct Plan {
    /// Rows per measurement of the kernel (the reference and VCD runs use a tenth).
    pub rows: usize,
    /// Timed repetitions of each measurement; the median is reported.
    pub reps: usize,
    /// Seed of the random stimulus.
    pub seed: u64,
    /// What runs the one-lane measurements.
    pub backend: Backend,
}

/// One measured rate: the median of its repetitions, and the repetitions themselves.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Rate {
    /// Median per second.
    pub median: f64,
    /// Each repetition's rate per second.
    pub reps: Vec<f64>,
}

impl Rate {
    /// The median of `reps`, which it keeps in the order run.
    pub(crate) fn of(reps: Vec<f64>) -> Rate {
        Rate {
            median: median(reps.clone()),
            reps,
        }
    }

    /// This rate over `base`, round by round: the median of the ratios of the repetitions
    /// taken in the same round (see [`Rounds`]), which holds where the machine's speed drifts
    /// between rounds.
    pub fn paired(&self, base: &Rate) -> f64 {
        median(
            self.reps
                .iter()
                .zip(&base.reps)
                .map(|(a, b)| a / b)
                .collect(),
        )
    }
}

/// The median of `xs` (0 of none).
fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    match n {
        0 => 0.0,
        _ if n % 2 == 1 => xs[n / 2],
        _ => (xs[n / 2 - 1] + xs[n / 2]) / 2.0,
    }
}

/// Another simulator's speed on the same pipeline and stimulus.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Baseline {
    /// What was measured, e.g. "reference simulator".
    pub name: String,
    /// Cycles per second.
    pub cycles_per_s: Rate,
}

/// Everything `glint bench` reports.
#[derive(Clone, Debug)]
pub struct Report {
    /// Pipeline name.
    pub pipeline: String,
    /// Rows per kernel measurement.
    pub rows: usize,
    /// Repetitions.
    pub reps: usize,
    /// Threads the many-lane and functional measurements used.
    pub threads: usize,
    /// Lanes simulated in lockstep per core.
    pub lanes: usize,
    /// What ran the one-lane measurements (the lane engine where native code was not asked
    /// for or cannot be had).
    pub backend: Backend,
    /// Time Cranelift took to compile the pipeline to native code, milliseconds, the median of
    /// `reps` compiles (when the native backend ran).
    pub jit_compile_ms: Option<f64>,
    /// Kernel, one lane: cycles per second.
    pub cycles_per_s: Rate,
    /// `glint sim --random N --no-vcd` end to end (rows drawn, simulated, measured against the
    /// exact function, streamed): rows per second.
    pub end_to_end_rows_per_s: Rate,
    /// The same writing the results table (`--out`, bytes counted, not stored): rows per second.
    pub end_to_end_csv_rows_per_s: Rate,
    /// Kernel, many streams as `Program::run_batch` runs them (each in native code unless the
    /// lanes were asked for), one thread: results per second.
    pub batch_results_per_s_one_thread: Rate,
    /// The same on every thread: results per second.
    pub batch_results_per_s: Rate,
    /// Kernel, many lanes, one thread: results per second.
    pub lane_results_per_s_one_thread: Rate,
    /// Kernel, many lanes, every thread: results per second.
    pub lane_results_per_s: Rate,
    /// Kernel, one lane, writing a VCD of every signal: cycles per second.
    pub vcd_cycles_per_s: Rate,
    /// Bytes of VCD per cycle.
    pub vcd_bytes_per_cycle: f64,
    /// Kernel, one lane, writing a VCD of the ports and the registers only: cycles per second.
    pub vcd_registers_cycles_per_s: Rate,
    /// Bytes of that VCD per cycle.
    pub vcd_registers_bytes_per_cycle: f64,
    /// Kernel, one lane, writing an FST of every signal: cycles per second.
    pub fst_cycles_per_s: Rate,
    /// Bytes of FST per cycle.
    pub fst_bytes_per_cycle: f64,
    /// The VCD of every signal written to a file, as `glint sim` writes it: cycles per second.
    pub vcd_file_cycles_per_s: Rate,
    /// The FST of every signal written to a file: cycles per second.
    pub fst_file_cycles_per_s: Rate,
    /// Functional evaluator (registers as wires), one thread: results per second.
    pub functional_results_per_s_one_thread: Option<Rate>,
    /// Functional evaluator, every thread: results per second.
    pub functional_results_per_s: Option<Rate>,
    /// Hand-written Rust function, one thread: results per second.
    pub plain_results_per_s_one_thread: Option<Rate>,
    /// Hand-written Rust function, every thread: results per second.
    pub plain_results_per_s: Option<Rate>,
    /// Other simulators on the same stimulus (the reference simulator always).
    pub baselines: Vec<Baseline>,
    /// Verilator on the exported Verilog, when measured.
    pub verilator: Option<verilator::Figures>,
}

/// Counts the bytes written to it and keeps none: VCD encoding measured without the disk.
#[derive(Default)]
struct Counter(u64);

impl Write for Counter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0 += buf.len() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Keeps the length of what is written to it, and no byte: FST encoding (which seeks back to
/// fill in lengths) measured without the disk.
#[derive(Default)]
struct SeekCounter {
    position: u64,
    len: u64,
}

impl Write for SeekCounter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.position += buf.len() as u64;
        self.len = self.len.max(self.position);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for SeekCounter {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        self.position = match to {
            SeekFrom::Start(p) => p,
            SeekFrom::End(d) => self.len.saturating_add_signed(d),
            SeekFrom::Current(d) => self.position.saturating_add_signed(d),
        };
        Ok(self.position)
    }
}

/// One measurement: does its work once and gives its rate, work per second.
type Measure<'a> = Box<dyn FnMut() -> Result<f64> + 'a>;

/// `f` timed by the clock: `work` over the seconds of one call.
fn timed<'a>(work: f64, mut f: impl FnMut() + 'a) -> Measure<'a> {
    timed_or_error(work, move || {
        f();
        Ok(())
    })
}

/// [`timed`] of work that may fail (writing a file): its error ends the bench.
fn timed_or_error<'a>(work: f64, mut f: impl FnMut() -> Result<()> + 'a) -> Measure<'a> {
    Box::new(move || {
        let start = Instant::now();
        f()?;
        Ok(work / start.elapsed().as_secs_f64())
    })
}

/// Measurements taken in rounds: each once to warm up, then `reps` rounds of every one in
/// turn. Any two measurements' repetitions of a round are seconds apart, so that their ratio
/// round by round ([`Rate::paired`]) holds on a machine whose speed drifts by 2–4× over
/// minutes, where blocks of repetitions one after another did not.
#[derive(Default)]
struct Rounds<'a> {
    measures: Vec<Measure<'a>>,
}

impl<'a> Rounds<'a> {
    /// Adds a measurement; returns its index among the rates [`Rounds::run`] gives.
    fn add(&mut self, measure: Measure<'a>) -> usize {
        self.measures.push(measure);
        self.measures.len() - 1
    }

    /// Every measurement's rates, in the order added, each repetition in round order.
    fn run(mut self, reps: usize) -> Result<Vec<Rate>> {
        for measure in &mut self.measures {
            measure()?;
        }
        let mut rates = vec![Vec::with_capacity(reps); self.measures.len()];
        for _ in 0..reps {
            crate::interrupt::check()?;
            for (measure, rates) in self.measures.iter_mut().zip(&mut rates) {
                rates.push(measure()?);
            }
        }
        Ok(rates.into_iter().map(Rate::of).collect())
    }
}

/// Splits `codes` (`rows × width`) into streams of `per` rows each.
fn streams_of(codes: &[u64], width: usize, per: usize) -> Vec<Stream> {
    let rows = codes.len() / width.max(1);
    (0..rows)
        .step_by(per)
        .map(|start| {
            let end = (start + per).min(rows);
            Stream {
                codes: codes[start * width..end * width].to_vec(),
                valid: vec![true; end - start],
            }
        })
        .collect()
}

/// Measures a pipeline, and Verilator's models of it where given, every measurement in the
/// same rounds.
pub fn run(net: &Netlist, plan: Plan, verilator: Option<&verilator::Bench>) -> Result<Report> {
    let program = Program::new(net);
    let width = net.inputs.len();
    let stimulus = stimulus::random(net, plan.rows, plan.seed);
    let stream = Stream::from_stimulus(&stimulus);
    let small = stimulus::Stimulus {
        rows: stimulus.rows[..plan.rows.div_ceil(10)].to_vec(),
        clamped: 0,
    };
    let small_stream = Stream::from_stimulus(&small);
    let threads = rayon::current_num_threads();
    let options = Options {
        backend: plan.backend,
        ..Options::default()
    };
    // Compiled before anything is timed; the median of `reps` compiles of fresh programs.
    let backend = program.single_backend(options);
    let jit_compile_ms = match backend {
        Backend::Native => (0..plan.reps)
            .map(|_| Program::new(net).native_compile_ms())
            .collect::<Option<Vec<f64>>>()
            .map(median),
        Backend::Lanes => None,
    };
    let program = &program;
    // Everything the measurements borrow, and every check that may fail, before the rounds.
    let ref_cycles = sim::run(net, &small, &mut NoTrace, None)?.cycles as f64;
    let cycles = program.run_stream(&stream, options)?.cycles as f64;
    let small_cycles = program.run_stream(&small_stream, options)?.cycles as f64;
    let checked = verilator
        .map(|v| v.check(net, program, &stream, &small_stream))
        .transpose()?;
    // Many lanes: the same rows split into streams, LANES per core in lockstep.
    let streams = streams_of(&stream.codes, width, 4096);
    let results = plan.rows as f64;
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a thread pool");
    let lanes = Options {
        backend: Backend::Lanes,
        ..options
    };
    // A waveform as `glint sim` writes one, on a thread of its own; the bytes written are
    // counted, not kept. Every signal, then only the ports and the registers' outputs (an RTL
    // designer's trace of the pipeline's state).
    let traced = |trace: &mut (dyn Trace + Send)| {
        std::thread::scope(|scope| {
            let mut offload = Offload::new(scope, trace, net.signals.len());
            program
                .trace_stream(&small_stream, &mut offload, options)
                .expect("runs");
        })
    };
    let every_signal = WaveOptions::default();
    let registers_only = WaveOptions {
        signals: Some(registers_pattern(net)),
    };
    let files = WaveFiles::new(net)?;
    let (vcd_bytes, register_vcd_bytes, fst_bytes) = (Cell::new(0), Cell::new(0), Cell::new(0));
    // The functional evaluator and the hand-written function, on the same chunks of rows on
    // one thread and on every thread.
    let functional = Functional::new(net);
    let plain = Plain::of(net);
    let chunk = 1 << 14;
    let functional_rows = functional.as_ref().map(|f| {
        move |codes: &[u64]| {
            let mut out = Vec::with_capacity(chunk * net.outputs.len());
            f.eval_rows(codes, &mut out);
        }
    });
    let plain_rows = plain.as_ref().map(|p| {
        move |codes: &[u64]| {
            let mut out = vec![0; codes.len() / width.max(1)];
            p.eval_rows(codes, &mut out);
        }
    });

    let mut rounds = Rounds::default();
    // The reference simulator, on a tenth of the rows.
    let reference = rounds.add(timed(ref_cycles, || {
        sim::run(net, &small, &mut NoTrace, None).expect("the reference runs");
    }));
    // One lane.
    let single_lane = rounds.add(timed(cycles, || {
        program.run_stream(&stream, options).expect("runs");
    }));
    // End to end, as `glint sim --random N --no-vcd` (and `--out`) runs: the rows drawn in
    // chunks as they are needed, not the stimulus above.
    let end_to_end = |csv: bool| {
        timed(plan.rows as f64, move || {
            let mut source = crate::streaming::RandomRows::new(net, plan.rows, plan.seed);
            let mut sink = Counter::default();
            let csv = csv.then_some((
                &mut sink as &mut (dyn Write + Send),
                std::path::Path::new("bench.csv"),
            ));
            crate::streaming::run(
                program,
                net,
                &mut source,
                csv,
                None,
                None,
                Default::default(),
            )
            .expect("runs");
        })
    };
    let end_to_end_plain = rounds.add(end_to_end(false));
    let end_to_end_csv = rounds.add(end_to_end(true));
    // As batches run them (each stream in native code), and on the lanes.
    let batch_one = rounds.add(timed(results, || {
        one.install(|| program.run_batch(&streams, options));
    }));
    let batch_all = rounds.add(timed(results, || {
        program.run_batch(&streams, options);
    }));
    let lanes_one = rounds.add(timed(results, || {
        one.install(|| program.run_batch(&streams, lanes));
    }));
    let lanes_all = rounds.add(timed(results, || {
        program.run_batch(&streams, lanes);
    }));
    // One lane writing a waveform, on a tenth of the rows.
    let vcd_all = rounds.add(vcd(net, &every_signal, &vcd_bytes, small_cycles, &traced));
    let vcd_registers = rounds.add(vcd(
        net,
        &registers_only,
        &register_vcd_bytes,
        small_cycles,
        &traced,
    ));
    let fst = rounds.add(timed(small_cycles, || {
        let mut sink = SeekCounter::default();
        let mut trace = FstTrace::new(&mut sink, net, "bench").expect("header");
        traced(&mut trace);
        drop(trace);
        fst_bytes.set(sink.len);
    }));
    // The same two waveforms written to a file in the system's temporary folder as `glint sim`
    // writes them (through a temporary file beside the target, synced and renamed; removed
    // after): the writing is part of a waveform's cost, and the VCD has six times the bytes.
    let to_file = |format: WaveFormat| {
        let files = &files;
        timed_or_error(small_cycles, move || files.write(format, &traced))
    };
    let vcd_file = rounds.add(to_file(WaveFormat::Vcd));
    let fst_file = rounds.add(to_file(WaveFormat::Fst));
    let functional_at = functional_rows
        .as_ref()
        .map(|f| on_chunks(&mut rounds, &one, &stream.codes, width, chunk, f));
    let plain_at = plain_rows
        .as_ref()
        .map(|f| on_chunks(&mut rounds, &one, &stream.codes, width, chunk, f));
    // Verilator's two models on the same rows.
    let verilator_at = verilator.zip(checked).map(|(v, checked)| {
        (
            rounds.add(v.timed(false, &checked)),
            rounds.add(v.timed(true, &checked)),
        )
    });

    let rates = rounds.run(plan.reps)?;
    let rate = |i: usize| rates[i].clone();
    let pair = |at: Option<(usize, usize)>| at.map(|(one, all)| (rate(one), rate(all)));
    let (functional_one, functional_all) = pair(functional_at).unzip();
    let (plain_one, plain_all) = pair(plain_at).unzip();
    let verilator = verilator
        .zip(checked)
        .zip(verilator_at)
        .map(|((v, checked), (plain, traced))| v.figures(checked, rate(plain), rate(traced)));
    let mut baselines = vec![Baseline {
        name: "reference simulator".into(),
        cycles_per_s: rate(reference),
    }];
    if let Some(v) = &verilator {
        baselines.push(Baseline {
            name: format!("{}, no trace", v.version),
            cycles_per_s: v.cycles_per_s.clone(),
        });
    }
    Ok(Report {
        pipeline: net.name.clone(),
        rows: plan.rows,
        reps: plan.reps,
        threads,
        lanes: crate::kernel::LANES,
        backend,
        jit_compile_ms,
        cycles_per_s: rate(single_lane),
        end_to_end_rows_per_s: rate(end_to_end_plain),
        end_to_end_csv_rows_per_s: rate(end_to_end_csv),
        batch_results_per_s_one_thread: rate(batch_one),
        batch_results_per_s: rate(batch_all),
        lane_results_per_s_one_thread: rate(lanes_one),
        lane_results_per_s: rate(lanes_all),
        vcd_cycles_per_s: rate(vcd_all),
        vcd_bytes_per_cycle: vcd_bytes.get() as f64 / small_cycles,
        vcd_registers_cycles_per_s: rate(vcd_registers),
        vcd_registers_bytes_per_cycle: register_vcd_bytes.get() as f64 / small_cycles,
        fst_cycles_per_s: rate(fst),
        fst_bytes_per_cycle: fst_bytes.get() as f64 / small_cycles,
        vcd_file_cycles_per_s: rate(vcd_file),
        fst_file_cycles_per_s: rate(fst_file),
        functional_results_per_s_one_thread: functional_one,
        functional_results_per_s: functional_all,
        plain_results_per_s_one_thread: plain_one,
        plain_results_per_s: plain_all,
        baselines,
        verilator,
    })
}

/// A VCD of `options`' signals written by `traced` (a run of `cycles` cycles), its bytes
/// counted into `bytes`.
fn vcd<'a>(
    net: &'a Netlist,
    options: &'a WaveOptions,
    bytes: &'a Cell<u64>,
    cycles: f64,
    traced: &'a impl Fn(&mut (dyn Trace + Send)),
) -> Measure<'a> {
    timed(cycles, move || {
        let mut sink = Counter::default();
        let mut trace = VcdTrace::with_options(&mut sink, net, "bench", options).expect("header");
        traced(&mut trace);
        drop(trace);
        bytes.set(sink.0);
    })
}

/// Where the bench writes waveform files: `glint-bench-<process>.vcd` (or `.fst`) in the
/// system's temporary folder, each written as `glint sim` writes one (to a temporary file
/// beside it, synced and renamed), then removed.
struct WaveFiles<'a> {
    net: &'a Netlist,
    stem: std::path::PathBuf,
}

impl<'a> WaveFiles<'a> {
    /// Fails, before any measurement, where the temporary folder takes no file.
    fn new(net: &'a Netlist) -> Result<WaveFiles<'a>> {
        let stem = std::env::temp_dir().join(format!("glint-bench-{}", std::process::id()));
        drop(AtomicFile::create(&stem.with_extension("vcd"))?);
        Ok(WaveFiles { net, stem })
    }

    /// Writes the waveform of every signal in `format`, by `traced`.
    fn write(&self, format: WaveFormat, traced: &impl Fn(&mut (dyn Trace + Send))) -> Result<()> {
        let path = self.stem.with_extension(format.extension());
        let mut file = AtomicFile::create(&path)?;
        let name = path.display().to_string();
        {
            let mut trace = format.trace(&mut file, self.net, &name, &WaveOptions::default())?;
            traced(&mut *trace);
        }
        // Synced and renamed into place as `glint sim` leaves it (so that no write-back is
        // left over for the measurements after), then removed.
        file.commit()?;
        std::fs::remove_file(&path).map_err(|e| crate::Error::io(&path, "remove", e))
    }
}

/// Adds `f` on chunks of `chunk` rows of `codes` to the rounds, on the pool `one` (one thread)
/// and on every thread (results per second); returns the two measurements' indices.
fn on_chunks<'a>(
    rounds: &mut Rounds<'a>,
    one: &'a rayon::ThreadPool,
    codes: &'a [u64],
    width: usize,
    chunk: usize,
    f: &'a (dyn Fn(&[u64]) + Sync),
) -> (usize, usize) {
    let results = (codes.len() / width.max(1)) as f64;
    (
        rounds.add(timed(results, move || {
            one.install(|| par_rows(codes, width, chunk, f))
        })),
        rounds.add(timed(results, move || par_rows(codes, width, chunk, f))),
    )
}

/// The `--vcd-signals` pattern of the ports, the valid bits and every register's output.
pub fn registers_pattern(net: &Netlist) -> String {
    let mut names = vec!["in_valid".to_string(), "out_valid".to_string()];
    names.extend(
        net.inputs
            .iter()
            .chain(&net.outputs)
            .map(|p| p.name.clone()),
    );
    names.push("*.q".into());
    names.join(",")
}

/// Runs `f` on chunks of `chunk` rows over rayon's pool.
fn par_rows(codes: &[u64], width: usize, chunk: usize, f: &(dyn Fn(&[u64]) + Sync)) {
    use rayon::prelude::*;
    codes.par_chunks(chunk * width.max(1)).for_each(f);
}
