//! Run time against error over a design space: every hardware point is a pipeline generated
//! from its parameters ([`design`]), elaborated, measured bit-exactly against cos^n through an
//! accuracy [`Backend`], costed by glint's model ([`crate::report`]) and timed on the kernel;
//! every reference method ([`Method`]: `powf`, Schlick, Lyon, Romanyuk–Chornyi, the paper's
//! table) is measured on the same grid and timed as a plain function. The Pareto fronts of error
//! against gates and against run time follow ([`pareto`]).
//!
//! The grid: every cosine code (hardware: at each code and half an LSB either side, as
//! `glint accuracy` measures; methods: every u1.16 code) × a set of n. By default the n are
//! reduced ([`Grid::Reduced`]): every n up to 32, then a stride doubling each octave (113 of the
//! 1001 values), and then, for each point, every n within a stride of its worst slices (the
//! [`REFINED_HIGHLIGHT`] worst where cos^n ≥ 0.75 and the [`REFINED_VISIBLE`] worst where
//! cos^n ≥ 1/16), so that a point's worst case is found where its error peaks between grid
//! values. [`Grid::Exhaustive`] measures every n.
//!
//! Points are measured in parallel (rayon) and reported in the space's order; timings are taken
//! afterwards one point at a time on one thread, so that they do not share a core.

pub mod design;
pub mod plot;

pub use design::{Design, Exp2Block, LogTable};

use crate::accuracy::{self, Backend, Worst};
use crate::error::{Error, Result};
use crate::format::Round;
use crate::kernel::functional::Functional;
use crate::kernel::{Options as KernelOptions, Program, Stream};
use crate::metrics::{HIGHLIGHT, VISIBLE};
use crate::netlist::Netlist;
use crate::reference::{cos_pow, models};
use crate::stimulus::{self, SplitMix64};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::time::Instant;

/// Worst slices (by the error where cos^n ≥ 0.75) whose neighbourhood the reduced grid refines.
pub const REFINED_HIGHLIGHT: usize = 4;
/// Worst slices by the error where cos^n ≥ 1/16, refined as well.
pub const REFINED_VISIBLE: usize = 2;
/// Largest n of a cos^n block.
const N_MAX: u32 = 1000;
/// Fraction bits of the cosine grid the methods are measured on.
const METHOD_COS_FRAC: i32 = 16;

/// Which n each point is measured at.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Grid {
    /// The first pass's n ([`coarse_n`]) and every n around each point's worst slices.
    Reduced,
    /// Every n from 0 to 1000.
    Exhaustive,
    /// These n only (as `glint accuracy --n`).
    Given(Vec<u32>),
}

/// How a sweep measures.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The n grid.
    pub grid: Grid,
    /// Rows per timing repetition.
    pub timing_rows: usize,
    /// Timing repetitions; the median is reported. With 0 nothing is timed, and the output
    /// holds no measurement that varies from run to run.
    pub timing_reps: usize,
    /// Seed of the timing rows.
    pub seed: u64,
    /// Measure the reference methods too.
    pub methods: bool,
}

impl Default for Plan {
    fn default() -> Plan {
        Plan {
            grid: Grid::Reduced,
            timing_rows: 1 << 16,
            timing_reps: 5,
            seed: 1,
            methods: true,
        }
    }
}

/// The first pass's n: every n to 32, then 2 apart to 64, 4 apart to 128, … 32 apart to 992,
/// and 1000.
pub fn coarse_n() -> Vec<u32> {
    let mut n: Vec<u32> = (0..=32).collect();
    let (mut start, mut stride) = (32, 2);
    while start < N_MAX {
        let end = (start * 2).min(N_MAX);
        n.extend((start + stride..=end).step_by(stride as usize));
        start = end;
        stride *= 2;
    }
    if n.last() != Some(&N_MAX) {
        n.push(N_MAX);
    }
    n
}

/// The n the second pass adds: every n strictly between the neighbours (in `coarse`) of each
/// chosen slice, not already in `coarse`. `slices` holds (n, error where cos^n ≥ 0.75, error
/// where cos^n ≥ 1/16) for each coarse n, in order.
pub fn refine_n(coarse: &[u32], slices: &[(u32, f64, f64)]) -> Vec<u32> {
    let mut chosen: Vec<usize> = Vec::new();
    for (count, key) in [
        (REFINED_HIGHLIGHT, 1usize), // by the highlight error
        (REFINED_VISIBLE, 2),        // by the visible error
    ] {
        let mut order: Vec<usize> = (0..slices.len())
            .filter(|&i| {
                let e = if key == 1 { slices[i].1 } else { slices[i].2 };
                e > 0.0
            })
            .collect();
        order.sort_by(|&a, &b| {
            let (ea, eb) = if key == 1 {
                (slices[a].1, slices[b].1)
            } else {
                (slices[a].2, slices[b].2)
            };
            eb.total_cmp(&ea).then(a.cmp(&b))
        });
        chosen.extend(order.into_iter().take(count));
    }
    let mut extra = Vec::new();
    for i in chosen {
        let n = slices[i].0;
        let at = coarse.binary_search(&n).unwrap_or_else(|p| p);
        let lo = if at == 0 { n } else { coarse[at - 1] };
        let hi = coarse.get(at + 1).copied().unwrap_or(n);
        extra.extend((lo + 1..hi).filter(|m| coarse.binary_search(m).is_err()));
    }
    extra.sort_unstable();
    extra.dedup();
    extra
}

/// A reference method: a plain `f64` function of (cos, n).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Method {
    /// `powf` in `f32` (C's `powf`): the exact function in single precision.
    Powf,
    /// Schlick's rational approximation.
    Schlick,
    /// Lyon's, with k squarings.
    Lyon(u32),
    /// Romanyuk and Chornyi's cos^k of a scaled angle.
    RomanyukChornyi(u32),
    /// 2^(n·log2 t) with the paper's eq. (2) as printed (and glint's continuation below −4).
    PaperPrinted,
    /// 2^(n·log2 t) with the paper's five lines refitted by glint's minimax fitter.
    PaperRefitted,
    /// 2^(n·log2 t) by range reduction and one quadratic.
    RangeReduced,
}

/// The methods a sweep measures.
pub const METHODS: [Method; 10] = [
    Method::Powf,
    Method::Schlick,
    Method::Lyon(3),
    Method::Lyon(4),
    Method::RomanyukChornyi(2),
    Method::RomanyukChornyi(4),
    Method::RomanyukChornyi(8),
    Method::PaperPrinted,
    Method::PaperRefitted,
    Method::RangeReduced,
];

/// The fitted models the methods evaluate, built once.
pub struct Models {
    printed: models::PiecewiseExp2,
    refitted: models::PiecewiseExp2,
    reduced: models::RangeReduced,
}

impl Models {
    /// Fits the models.
    pub fn new() -> Result<Models> {
        Ok(Models {
            printed: models::paper_table(),
            refitted: models::paper_refitted(),
            reduced: models::range_reduced(2, crate::reference::minimax::ErrorKind::Relative, true)
                .map_err(Error::new)?,
        })
    }
}

/// One timed loop of `f` over `inputs`, in ns per result.
fn time_once(f: impl Fn(f64, f64) -> f64, inputs: &[(f64, f64)]) -> f64 {
    let start = Instant::now();
    let mut sum = 0.0;
    for &(t, n) in inputs {
        sum += f(std::hint::black_box(t), std::hint::black_box(n));
    }
    std::hint::black_box(sum);
    start.elapsed().as_secs_f64() * 1e9 / inputs.len().max(1) as f64
}

impl Method {
    /// The method's name.
    pub fn label(self) -> String {
        match self {
            Method::Powf => "powf (f32)".into(),
            Method::Schlick => "Schlick".into(),
            Method::Lyon(k) => format!("Lyon, k = {k}"),
            Method::RomanyukChornyi(k) => format!("Romanyuk–Chornyi, k = {k}"),
            Method::PaperPrinted => "paper: 2^(n·log2 t), eq. (2) as printed".into(),
            Method::PaperRefitted => "paper: 2^(n·log2 t), eq. (2) refitted".into(),
            Method::RangeReduced => "2^(n·log2 t), range reduction, quadratic".into(),
        }
    }

    /// The method at (t, n).
    pub fn eval(self, m: &Models, t: f64, n: f64) -> f64 {
        match self {
            Method::Powf => (t as f32).powf(n as f32) as f64,
            Method::Schlick => models::schlick(t, n),
            Method::Lyon(k) => models::lyon(t, n, k),
            Method::RomanyukChornyi(k) => models::romanyuk_chornyi(t, n, k),
            Method::PaperPrinted => m.printed.cos_pow(t, n),
            Method::PaperRefitted => m.refitted.cos_pow(t, n),
            Method::RangeReduced => m.reduced.cos_pow(t, n),
        }
    }

    /// Nanoseconds per result of one timed loop, the method compiled on its own (no
    /// dispatch inside the loop).
    fn time_once(self, m: &Models, inputs: &[(f64, f64)]) -> f64 {
        match self {
            Method::Powf => time_once(|t, n| (t as f32).powf(n as f32) as f64, inputs),
            Method::Schlick => time_once(models::schlick, inputs),
            Method::Lyon(k) => time_once(|t, n| models::lyon(t, n, k), inputs),
            Method::RomanyukChornyi(k) => {
                time_once(|t, n| models::romanyuk_chornyi(t, n, k), inputs)
            }
            Method::PaperPrinted => time_once(|t, n| m.printed.cos_pow(t, n), inputs),
            Method::PaperRefitted => time_once(|t, n| m.refitted.cos_pow(t, n), inputs),
            Method::RangeReduced => time_once(|t, n| m.reduced.cos_pow(t, n), inputs),
        }
    }
}

/// Error figures of one point over its grid.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Errors {
    /// Largest relative error where cos^n ≥ 0.75.
    pub max_rel_highlight: Worst,
    /// Largest relative error where cos^n ≥ 1/16.
    pub max_rel_visible: Worst,
    /// Largest absolute error.
    pub max_abs: Worst,
    /// Mean absolute error over the grid.
    pub mean_abs: f64,
    /// Points measured.
    pub evaluations: u64,
    /// Values of n measured.
    pub n_measured: usize,
    /// Where the output moves against cos^n along cos (every code) or n (between the n
    /// measured); hardware only.
    pub monotonic_violations: Option<u64>,
}

impl Errors {
    fn merge(&mut self, other: Errors) {
        let better = |a: &mut Worst, b: Worst| {
            if b.error > a.error {
                *a = b;
            }
        };
        better(&mut self.max_rel_highlight, other.max_rel_highlight);
        better(&mut self.max_rel_visible, other.max_rel_visible);
        better(&mut self.max_abs, other.max_abs);
        let total = self.evaluations + other.evaluations;
        if total > 0 {
            self.mean_abs = (self.mean_abs * self.evaluations as f64
                + other.mean_abs * other.evaluations as f64)
                / total as f64;
        }
        self.evaluations = total;
        self.n_measured += other.n_measured;
        self.monotonic_violations = match (self.monotonic_violations, other.monotonic_violations) {
            (Some(a), Some(b)) => Some(a + b),
            (a, b) => a.or(b),
        };
    }

    fn of_report(r: &accuracy::Report) -> Errors {
        Errors {
            max_rel_highlight: r.over_reals.max_rel_highlight.clone(),
            max_rel_visible: r.over_reals.max_rel_visible.clone(),
            max_abs: r.over_reals.max_abs.clone(),
            mean_abs: r.over_reals.mean_abs(),
            evaluations: r.over_reals.count,
            n_measured: r.slices.len(),
            monotonic_violations: Some(r.monotonic_violations),
        }
    }
}

/// Cost of a hardware point by glint's model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cost {
    /// NAND2 equivalents, ROM storage excluded.
    pub gates: f64,
    /// ROM storage in bits.
    pub rom_bits: u64,
    /// Register bits.
    pub flip_flops: u64,
    /// Latency in cycles.
    pub latency: Option<u32>,
    /// Clock rate at 50 ps per gate.
    pub clock_mhz: f64,
}

/// A measured run time: the median and every repetition, in ns per result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Timing {
    /// Median.
    pub median: f64,
    /// Each repetition.
    pub reps: Vec<f64>,
}

impl Timing {
    fn of(mut reps: Vec<f64>) -> Timing {
        reps.sort_by(f64::total_cmp);
        let n = reps.len();
        let median = if n == 0 {
            f64::NAN
        } else if n % 2 == 1 {
            reps[n / 2]
        } else {
            (reps[n / 2 - 1] + reps[n / 2]) / 2.0
        };
        Timing { median, reps }
    }
}

/// What a point is.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Subject {
    /// A generated pipeline.
    Hardware(Design),
    /// A reference method.
    Method(Method),
}

/// One measured point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Point {
    /// Number in the table, from 1.
    pub index: usize,
    /// Name: the pipeline's (`sweep_NN`) or the method's.
    pub name: String,
    /// Description.
    pub label: String,
    /// What was measured.
    pub subject: Subject,
    /// Errors over the grid.
    pub errors: Errors,
    /// Cost (hardware only).
    pub cost: Option<Cost>,
    /// Run time per result: the kernel as batches run it, on one thread (hardware), the
    /// function (methods).
    pub time: Option<Timing>,
    /// The hardware's arithmetic as a function: glint's functional evaluator (registers as
    /// wires), one thread.
    pub functional_time: Option<Timing>,
    /// On the front of error against gates.
    pub front_gates: bool,
    /// On the front of error against run time.
    pub front_time: bool,
}

impl Point {
    /// The error the fronts minimise: the largest relative error where cos^n ≥ 0.75.
    pub fn error(&self) -> f64 {
        self.errors.max_rel_highlight.error
    }
}

/// A finished sweep.
#[derive(Clone, Debug, Serialize)]
pub struct Sweep {
    /// Every point: the designs in the space's order, then the methods.
    pub points: Vec<Point>,
    /// How the grid was chosen.
    pub grid: String,
    /// How run time was measured.
    pub timing: String,
}

/// `front[i]`: no other point is at least as good in both measures and better in one (smaller
/// is better). Points with a NaN measure are never on the front and dominate nothing.
pub fn pareto(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&(a, b)| {
            !a.is_nan()
                && !b.is_nan()
                && !points
                    .iter()
                    .any(|&(c, d)| c <= a && d <= b && (c < a || d < b))
        })
        .collect()
}

/// The name of design `i` (from 0) in a sweep.
pub fn design_name(i: usize) -> String {
    format!("sweep_{:02}", i + 1)
}

fn progress_inc(progress: Option<&indicatif::ProgressBar>, by: u64) {
    if let Some(bar) = progress {
        bar.inc(by);
    }
}

/// Measures one design's errors and cost.
fn measure_design(net: &Netlist, backend: &dyn Backend, grid: &Grid) -> Result<(Errors, Cost)> {
    let measure = |outer: Option<Vec<f64>>| {
        let options = accuracy::Options {
            outer,
            ..accuracy::Options::default()
        };
        accuracy::measure(net, backend, &options, None)
    };
    let errors = match grid {
        Grid::Exhaustive => Errors::of_report(&measure(None)?),
        Grid::Given(n) => Errors::of_report(&measure(Some(n.iter().map(|&n| n as f64).collect()))?),
        Grid::Reduced => {
            let coarse = coarse_n();
            let first = measure(Some(coarse.iter().map(|&n| n as f64).collect()))?;
            let slices: Vec<(u32, f64, f64)> = first
                .slices
                .iter()
                .map(|s| (s.outer as u32, s.max_rel_highlight, s.max_rel_visible))
                .collect();
            let mut errors = Errors::of_report(&first);
            let extra = refine_n(&coarse, &slices);
            if !extra.is_empty() {
                crate::interrupt::check()?;
                let second = measure(Some(extra.iter().map(|&n| n as f64).collect()))?;
                errors.merge(Errors::of_report(&second));
            }
            errors
        }
    };
    let report = crate::report::report(net, 50.0);
    Ok((
        errors,
        Cost {
            gates: report.gates,
            rom_bits: report.rom_bits,
            flip_flops: report.flip_flops,
            latency: report.latency,
            clock_mhz: report.clock_mhz(),
        },
    ))
}

/// One n's worst errors: (n, where cos^n ≥ 0.75, where cos^n ≥ 1/16).
type Slice = (u32, f64, f64);

/// Each method's errors over the n given, every u1.16 cosine code each, and each n's worst
/// (n, highlight, visible). The exact value of each point is computed once for all methods.
fn method_errors(methods: &[Method], m: &Models, n: &[u32]) -> Vec<(Errors, Vec<Slice>)> {
    let codes = 1u64 << METHOD_COS_FRAC;
    let per_n: Vec<Vec<Errors>> = n
        .par_iter()
        .map(|&n| {
            let nf = n as f64;
            let mut errors = vec![
                Errors {
                    n_measured: 1,
                    evaluations: codes + 1,
                    ..Errors::default()
                };
                methods.len()
            ];
            let mut sums = vec![0.0; methods.len()];
            let offer = |w: &mut Worst, error: f64, t: f64, exact: f64, approx: f64| {
                if error > w.error {
                    *w = Worst {
                        error,
                        inputs: vec![t, nf],
                        exact,
                        approx,
                    };
                }
            };
            for i in 0..=codes {
                let t = i as f64 / codes as f64;
                let exact = cos_pow(t, nf);
                for ((&method, e), sum) in methods.iter().zip(&mut errors).zip(&mut sums) {
                    let approx = method.eval(m, t, nf);
                    let abs = (approx - exact).abs();
                    *sum += abs;
                    offer(&mut e.max_abs, abs, t, exact, approx);
                    if exact >= VISIBLE {
                        offer(&mut e.max_rel_visible, abs / exact, t, exact, approx);
                    }
                    if exact >= HIGHLIGHT {
                        offer(&mut e.max_rel_highlight, abs / exact, t, exact, approx);
                    }
                }
            }
            for (e, sum) in errors.iter_mut().zip(sums) {
                e.mean_abs = sum / e.evaluations as f64;
            }
            errors
        })
        .collect();
    let mut totals = vec![(Errors::default(), Vec::new()); methods.len()];
    for (&n, errors) in n.iter().zip(per_n) {
        for ((total, slices), e) in totals.iter_mut().zip(errors) {
            slices.push((n, e.max_rel_highlight.error, e.max_rel_visible.error));
            total.merge(e);
        }
    }
    totals
}

/// Measures the methods over the grid.
fn measure_methods(methods: &[Method], m: &Models, grid: &Grid) -> Vec<Errors> {
    let once = |n: &[u32]| {
        method_errors(methods, m, n)
            .into_iter()
            .map(|(e, _)| e)
            .collect()
    };
    match grid {
        Grid::Exhaustive => once(&(0..=N_MAX).collect::<Vec<_>>()),
        Grid::Given(n) => once(n),
        Grid::Reduced => {
            let coarse = coarse_n();
            method_errors(methods, m, &coarse)
                .into_iter()
                .zip(methods)
                .map(|((mut errors, slices), &method)| {
                    let extra = refine_n(&coarse, &slices);
                    if !extra.is_empty() {
                        let (more, _) = method_errors(&[method], m, &extra).remove(0);
                        errors.merge(more);
                    }
                    errors
                })
                .collect()
        }
    }
}

/// Random (cos, n) pairs for timing the methods: cos uniform on [0, 1], n uniform on 0..=1000.
fn timing_inputs(rows: usize, seed: u64) -> Vec<(f64, f64)> {
    let mut rng = SplitMix64::new(seed);
    (0..rows)
        .map(|_| {
            let t = rng.next_f64();
            let n = (rng.next_u64() % (N_MAX as u64 + 1)) as f64;
            (t, n)
        })
        .collect()
}

/// Random rows for timing, split into [`crate::kernel::LANES`] streams of equal length; shared
/// by the designs with the same inputs.
struct TimingRows {
    inputs: Vec<(crate::format::Format, f64, f64)>,
    streams: Vec<Stream>,
    rows: usize,
}

impl TimingRows {
    fn new(net: &Netlist, plan: &Plan) -> TimingRows {
        let rows = plan.timing_rows.max(crate::kernel::LANES);
        let stream = Stream::from_stimulus(&stimulus::random(net, rows, plan.seed));
        let width = net.inputs.len();
        let per = rows.div_ceil(crate::kernel::LANES);
        let streams = (0..rows)
            .step_by(per)
            .map(|start| {
                let end = (start + per).min(rows);
                Stream {
                    codes: stream.codes[start * width..end * width].to_vec(),
                    valid: vec![true; end - start],
                }
            })
            .collect();
        TimingRows {
            inputs: TimingRows::key(net),
            streams,
            rows,
        }
    }

    fn key(net: &Netlist) -> Vec<(crate::format::Format, f64, f64)> {
        net.inputs
            .iter()
            .map(|p| (p.format, p.min, p.max))
            .collect()
    }
}

/// A design ready to be timed: its kernel program and functional evaluator.
struct Timed {
    program: Program,
    functional: Option<Functional>,
    outputs: usize,
    /// Index of its rows in the shared list.
    rows: usize,
}

impl Timed {
    /// ns per result of one run of the kernel as batches run it, on one thread.
    fn kernel_once(&self, rows: &TimingRows, one: &rayon::ThreadPool) -> Result<f64> {
        let start = Instant::now();
        for r in one.install(|| {
            self.program
                .run_batch(&rows.streams, KernelOptions::default())
        }) {
            r?;
        }
        Ok(start.elapsed().as_secs_f64() * 1e9 / rows.rows as f64)
    }

    /// ns per result of one run of the functional evaluator over the same rows.
    fn functional_once(&self, rows: &TimingRows) -> Option<f64> {
        let f = self.functional.as_ref()?;
        let mut out = Vec::with_capacity(rows.streams[0].rows() * self.outputs);
        let start = Instant::now();
        for s in &rows.streams {
            out.clear();
            f.eval_rows(&s.codes, &mut out);
            std::hint::black_box(&out);
        }
        Some(start.elapsed().as_secs_f64() * 1e9 / rows.rows as f64)
    }
}

/// Run times of every point, `None` where not measured.
#[derive(Default)]
struct Times {
    kernel: Vec<Option<Timing>>,
    functional: Vec<Option<Timing>>,
    method: Vec<Option<Timing>>,
}

/// Times the designs (the kernel and the functional evaluator) and the methods.
fn time_points(
    nets: &[Netlist],
    methods: &[Method],
    models: &Models,
    plan: &Plan,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Times> {
    // Run times on one thread, nothing else running: a warm-up, then `timing_reps` rounds
    // over every point in turn, so that the machine's load drifts over all points alike.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| Error::new(format!("cannot start a thread pool: {e}")))?;
    let mut shared: Vec<TimingRows> = Vec::new();
    let mut timed = Vec::new();
    for net in nets {
        let key = TimingRows::key(net);
        let rows = match shared.iter().position(|r| r.inputs == key) {
            Some(at) => at,
            None => {
                shared.push(TimingRows::new(net, plan));
                shared.len() - 1
            }
        };
        timed.push(Timed {
            program: Program::new(net),
            functional: Functional::new(net),
            outputs: net.outputs.len(),
            rows,
        });
    }
    let inputs = timing_inputs(plan.timing_rows, plan.seed);
    let mut kernel_reps = vec![Vec::new(); nets.len()];
    let mut functional_reps = vec![Vec::new(); nets.len()];
    let mut method_reps = vec![Vec::new(); methods.len()];
    for round in 0..=plan.timing_reps {
        crate::interrupt::check()?;
        for (i, t) in timed.iter().enumerate() {
            let rows = &shared[t.rows];
            let k = t.kernel_once(rows, &one)?;
            let f = t.functional_once(rows);
            if round > 0 {
                kernel_reps[i].push(k);
                functional_reps[i].extend(f);
            }
        }
        for (i, m) in methods.iter().enumerate() {
            let ns = m.time_once(models, &inputs);
            if round > 0 {
                method_reps[i].push(ns);
            }
        }
        progress_inc(progress, 1);
    }
    let timing = |reps: Vec<f64>| (!reps.is_empty()).then(|| Timing::of(reps));
    Ok(Times {
        kernel: kernel_reps.into_iter().map(timing).collect(),
        functional: functional_reps.into_iter().map(timing).collect(),
        method: method_reps.into_iter().map(timing).collect(),
    })
}

/// A short description of the grid.
pub fn grid_text(grid: &Grid) -> String {
    match grid {
        Grid::Exhaustive => "every n from 0 to 1000".into(),
        Grid::Given(n) => format!(
            "n = {}",
            n.iter().map(u32::to_string).collect::<Vec<_>>().join(", ")
        ),
        Grid::Reduced => format!(
            "{} of the 1001 n (every n to 32, then a stride doubling each octave, and 1000), then every n within a stride of each point's {} worst slices where cos^n ≥ 0.75 and {} where cos^n ≥ 1/16",
            coarse_n().len(),
            REFINED_HIGHLIGHT,
            REFINED_VISIBLE
        ),
    }
}

/// What one unit of a sweep measured (a design or a method, the points a shard takes a range
/// of): its errors, and a design's cost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measured {
    /// Errors over the grid.
    pub errors: Errors,
    /// Cost (hardware only).
    pub cost: Option<Cost>,
}

/// The reference methods `plan` measures.
fn methods(plan: &Plan) -> Vec<Method> {
    if plan.methods {
        METHODS.to_vec()
    } else {
        Vec::new()
    }
}

/// The points of a sweep of `designs`: the designs, then the methods `plan` measures.
pub fn units(designs: &[Design], plan: &Plan) -> usize {
    designs.len() + methods(plan).len()
}

/// Timing rounds of `plan`: a warm-up and the repetitions, when timed.
fn rounds(plan: &Plan) -> usize {
    if plan.timing_reps > 0 {
        plan.timing_reps + 1
    } else {
        0
    }
}

/// Checks every design's parameters.
fn check_designs(designs: &[Design]) -> Result<()> {
    for (i, d) in designs.iter().enumerate() {
        d.check()
            .map_err(|e| Error::new(format!("design {} ({}): {}", i + 1, d.label(), e)))?;
    }
    Ok(())
}

/// An error of design `i`, labelled with it.
fn labelled(designs: &[Design], i: usize, e: Error) -> Error {
    Error::new(format!("design {} ({}): {e}", i + 1, designs[i].label()))
}

/// Generates and elaborates designs `range`, in parallel.
fn elaborate(designs: &[Design], range: Range<usize>) -> Result<Vec<Netlist>> {
    designs[range.clone()]
        .par_iter()
        .zip(range)
        .map(|(d, i)| {
            d.netlist(&design_name(i))
                .map_err(|e| labelled(designs, i, e))
        })
        .collect()
}

/// Measures points `units` (designs first, then methods); `nets` are the designs among them,
/// elaborated. `progress` counts points.
fn measure_elaborated(
    designs: &[Design],
    nets: &[Netlist],
    plan: &Plan,
    backend: &dyn Backend,
    units: Range<usize>,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Vec<Measured>> {
    let first = units.start.min(designs.len());
    let methods = methods(plan);
    let models = Models::new()?;
    // Errors and costs, in parallel.
    let mut measured: Vec<Measured> = nets
        .par_iter()
        .enumerate()
        .map(|(j, net)| {
            crate::interrupt::check()?;
            let r = measure_design(net, backend, &plan.grid)
                .map(|(errors, cost)| Measured {
                    errors,
                    cost: Some(cost),
                })
                .map_err(|e| labelled(designs, first + j, e));
            progress_inc(progress, 1);
            r
        })
        .collect::<Result<_>>()?;
    let (a, b) = (
        units.start.saturating_sub(designs.len()),
        units.end.saturating_sub(designs.len()),
    );
    let method_errors = measure_methods(&methods[a..b], &models, &plan.grid);
    progress_inc(progress, (b - a) as u64);
    measured.extend(
        method_errors
            .into_iter()
            .map(|errors| Measured { errors, cost: None }),
    );
    Ok(measured)
}

/// Runs a sweep of `designs` (and the methods, if `plan` says so), measuring the hardware
/// through `backend`. `progress` counts points.
pub fn run(
    designs: &[Design],
    plan: &Plan,
    backend: &dyn Backend,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Sweep> {
    check_designs(designs)?;
    let units = units(designs, plan);
    if let Some(bar) = progress {
        bar.set_length((units + rounds(plan)) as u64);
        bar.set_message("measuring errors");
    }
    // Every pipeline generated and elaborated first, so that a bad design fails at once.
    let nets = elaborate(designs, 0..designs.len())?;
    let measured = measure_elaborated(designs, &nets, plan, backend, 0..units, progress)?;
    assemble(designs, plan, &nets, measured, progress)
}

/// Measures points `units` of a sweep of `designs` (designs first, then methods), as
/// [`run`] does but without timing: the part of `glint sweep --shard`. `progress` counts
/// points.
pub fn run_units(
    designs: &[Design],
    plan: &Plan,
    backend: &dyn Backend,
    units: Range<usize>,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Vec<Measured>> {
    check_designs(designs)?;
    if let Some(bar) = progress {
        bar.set_length(units.len() as u64);
        bar.set_message("measuring errors");
    }
    let nets = elaborate(
        designs,
        units.start.min(designs.len())..units.end.min(designs.len()),
    )?;
    measure_elaborated(designs, &nets, plan, backend, units, progress)
}

/// The sweep from every point's measurement, in order ([`run_units`] over consecutive
/// ranges): the points timed, when `plan` says so, as [`run`] times them, and the fronts.
pub fn merged(
    designs: &[Design],
    plan: &Plan,
    measured: Vec<Measured>,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Sweep> {
    check_designs(designs)?;
    if let Some(bar) = progress {
        bar.set_length(rounds(plan) as u64);
    }
    let nets = if plan.timing_reps > 0 {
        elaborate(designs, 0..designs.len())?
    } else {
        Vec::new()
    };
    assemble(designs, plan, &nets, measured, progress)
}

/// The points of the sweep from each one's measurement (`nets`: every design elaborated, when
/// timed), timed when `plan` says so, and the fronts marked.
fn assemble(
    designs: &[Design],
    plan: &Plan,
    nets: &[Netlist],
    measured: Vec<Measured>,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Sweep> {
    let methods = methods(plan);
    let times = if plan.timing_reps > 0 {
        if let Some(bar) = progress {
            bar.set_message("timing");
        }
        time_points(nets, &methods, &Models::new()?, plan, progress)?
    } else {
        Times::default()
    };
    let Times {
        mut kernel,
        mut functional,
        method: method_times,
    } = times;
    let mut points = Vec::new();
    let mut measured = measured.into_iter();
    for (i, (d, m)) in designs.iter().zip(measured.by_ref()).enumerate() {
        points.push(Point {
            index: points.len() + 1,
            name: design_name(i),
            label: d.label(),
            subject: Subject::Hardware(d.clone()),
            errors: m.errors,
            cost: m.cost,
            time: kernel.get_mut(i).and_then(Option::take),
            functional_time: functional.get_mut(i).and_then(Option::take),
            front_gates: false,
            front_time: false,
        });
    }
    let mut method_times = method_times.into_iter();
    for (m, measured) in methods.iter().zip(measured) {
        points.push(Point {
            index: points.len() + 1,
            name: format!("{m:?}").to_lowercase(),
            label: m.label(),
            subject: Subject::Method(*m),
            errors: measured.errors,
            cost: None,
            time: method_times.next().flatten(),
            functional_time: None,
            front_gates: false,
            front_time: false,
        });
    }
    mark_fronts(&mut points);
    Ok(Sweep {
        points,
        grid: grid_text(&plan.grid),
        timing: if plan.timing_reps > 0 {
            format!(
                "hardware: the kernel on one thread (native code, or {} lanes where the host has no backend); methods: the function, one thread; {} random rows, median of {} runs taken in turn over every point",
                crate::kernel::LANES,
                plan.timing_rows,
                plan.timing_reps
            )
        } else {
            "not timed".into()
        },
    })
}

/// Marks the fronts: error against gates (hardware), error against run time (every point).
pub fn mark_fronts(points: &mut [Point]) {
    let gates: Vec<(f64, f64)> = points
        .iter()
        .map(|p| match &p.cost {
            Some(c) => (p.error(), c.gates),
            None => (f64::NAN, f64::NAN),
        })
        .collect();
    let time: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.error(), p.time.as_ref().map_or(f64::NAN, |t| t.median)))
        .collect();
    for ((p, g), t) in points.iter_mut().zip(pareto(&gates)).zip(pareto(&time)) {
        p.front_gates = g;
        p.front_time = t;
    }
}

fn reduced(segment_bits: u32, degree: u32) -> Exp2Block {
    Exp2Block::Reduced {
        segment_bits,
        degree,
        x_frac: 12,
        frac: 18,
    }
}

/// How many values of each parameter a space tries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Size {
    /// A few of each (about 30 designs).
    Default,
    /// More of each (about 55 designs).
    Full,
}

/// A space around fig2_cosn's parameters and around a `fig2_onepct`-like design (u1.16 cosine,
/// 257-entry G table, eight lines for 2^F): the 2^x blocks (shipped ones and generated pieces ×
/// degrees) on both, then the log2 tables' sizes and widths, the cosine's width, the rounding
/// and the 2^x block's widths, each varied on its own.
pub fn space(size: Size) -> Vec<Design> {
    let full = size == Size::Full;
    let pick = |all: Vec<(u32, u32)>, some: Vec<(u32, u32)>| if full { all } else { some };
    let paper = Design::fig2();
    let ratio = Design {
        cos_frac: 16,
        log: LogTable::Ratio {
            addr_bits: 8,
            width: 15,
        },
        exp2: reduced(3, 1),
        round: Round::HalfUp,
    };
    let shipped: &[&str] = if full {
        &[
            "fig5_exp2",
            "exp2_cheb2",
            "exp2_rangered",
            "exp2_cubic",
            "exp2_pwl8",
        ]
    } else {
        &["fig5_exp2", "exp2_rangered", "exp2_pwl8"]
    };
    let generated = pick(
        vec![
            (0, 1),
            (1, 1),
            (2, 1),
            (3, 1),
            (4, 1),
            (0, 2),
            (1, 2),
            (2, 2),
            (0, 3),
        ],
        vec![(0, 1), (2, 1), (3, 1), (0, 2)],
    );
    let blocks: Vec<Exp2Block> = shipped
        .iter()
        .map(|b| Exp2Block::Shipped(b.to_string()))
        .chain(generated.iter().map(|&(s, d)| reduced(s, d)))
        .collect();
    let mut space = Vec::new();
    for base in [&paper, &ratio] {
        for b in &blocks {
            space.push(Design {
                exp2: b.clone(),
                ..base.clone()
            });
        }
    }
    let split = |(k, c): (u32, u32), (wf, wc): (u32, u32)| Design {
        log: LogTable::Split {
            fine_octave: k,
            coarse_bits: c,
            fine_width: wf,
            coarse_width: wc,
        },
        exp2: reduced(3, 1),
        ..paper.clone()
    };
    let octaves = pick(
        vec![(6, 9), (6, 10), (7, 9), (7, 10), (8, 9), (8, 10)],
        vec![(6, 9), (7, 10), (8, 9)],
    );
    for kc in octaves {
        space.push(split(kc, (12, 16)));
    }
    let widths = pick(
        vec![(10, 16), (14, 16), (12, 13), (12, 14), (12, 18)],
        vec![(10, 16), (12, 14)],
    );
    for w in widths {
        space.push(split((7, 9), w));
    }
    let g = |(addr_bits, width): (u32, u32)| Design {
        log: LogTable::Ratio { addr_bits, width },
        ..ratio.clone()
    };
    let tables = pick(
        vec![
            (6, 15),
            (7, 15),
            (9, 15),
            (10, 15),
            (8, 12),
            (8, 13),
            (8, 14),
            (8, 16),
            (8, 18),
        ],
        vec![(6, 15), (7, 15), (9, 15), (8, 12), (8, 14)],
    );
    for t in tables {
        space.push(g(t));
    }
    for f in if full { vec![14, 15] } else { vec![15] } {
        space.push(Design {
            cos_frac: f,
            ..ratio.clone()
        });
    }
    space.push(Design {
        cos_frac: 16,
        ..paper.clone()
    });
    for base in [&paper, &ratio] {
        space.push(Design {
            round: Round::Truncate,
            ..base.clone()
        });
    }
    let exp2_widths = pick(
        vec![(10, 18), (14, 18), (12, 14), (12, 16), (12, 20)],
        vec![(10, 18), (12, 14)],
    );
    for (x_frac, frac) in exp2_widths {
        space.push(Design {
            exp2: Exp2Block::Reduced {
                segment_bits: 3,
                degree: 1,
                x_frac: x_frac as i32,
                frac: frac as i32,
            },
            ..ratio.clone()
        });
    }
    let mut unique: Vec<Design> = Vec::new();
    for d in space {
        if !unique.contains(&d) {
            unique.push(d);
        }
    }
    unique
}

/// A small space for a quick look (and the tests): fig2_cosn's parameters, two generated 2^x
/// blocks and a narrower G-table design.
pub fn quick_space() -> Vec<Design> {
    let paper = Design::fig2();
    vec![
        paper.clone(),
        Design {
            exp2: reduced(2, 1),
            ..paper.clone()
        },
        Design {
            cos_frac: 14,
            log: LogTable::Ratio {
                addr_bits: 7,
                width: 14,
            },
            exp2: reduced(0, 2),
            round: Round::Truncate,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_on_known_points() {
        // (error, cost): a dominates d (both worse), b and c trade off, e ties a exactly,
        // f is as cheap as b but worse, g has a NaN.
        let points = [
            (0.01, 100.0), // a
            (0.05, 10.0),  // b
            (0.02, 50.0),  // c
            (0.02, 200.0), // d: dominated by a and c
            (0.01, 100.0), // e: equal to a, so neither dominates
            (0.06, 10.0),  // f: dominated by b
            (f64::NAN, 1.0),
            (0.001, 1000.0), // h: best error
        ];
        assert_eq!(
            pareto(&points),
            vec![true, true, true, false, true, false, false, true]
        );
        assert!(pareto(&[]).is_empty());
        assert_eq!(pareto(&[(1.0, 1.0)]), vec![true]);
    }

    #[test]
    fn the_coarse_grid() {
        let n = coarse_n();
        assert_eq!(n.len(), 113);
        assert_eq!(&n[..3], &[0, 1, 2]);
        assert_eq!(n[32], 32);
        assert_eq!(n[33], 34);
        assert!(n.contains(&64) && n.contains(&68) && !n.contains(&66));
        assert_eq!(&n[n.len() - 3..], &[960, 992, 1000]);
        assert!(n.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn refinement_fills_around_the_worst() {
        let coarse = coarse_n();
        let mut slices: Vec<(u32, f64, f64)> = coarse.iter().map(|&n| (n, 0.001, 0.01)).collect();
        let at = |n: u32| coarse.iter().position(|&m| m == n).unwrap();
        slices[at(72)].1 = 0.04; // between 68 and 76: adds 69..=71 and 73..=75
        slices[at(1000)].1 = 0.03; // the last: adds 993..=999
        slices[at(10)].1 = 0.02; // dense already: adds nothing
        slices[at(20)].1 = 0.02;
        slices[at(544)].2 = 0.5; // visible: 513..=543 and 545..=575
        let extra = refine_n(&coarse, &slices);
        let mut want: Vec<u32> = (69..=71).chain(73..=75).collect();
        want.extend((513..=575).filter(|&n| n != 544));
        want.extend(993..=999);
        assert_eq!(extra, want);
    }

    #[test]
    fn spaces_are_valid_and_distinct() {
        for space in [space(Size::Default), space(Size::Full), quick_space()] {
            for (i, d) in space.iter().enumerate() {
                d.netlist(&design_name(i))
                    .unwrap_or_else(|e| panic!("{}: {e}", d.label()));
                assert!(!space[..i].contains(d), "{} twice", d.label());
            }
        }
        assert!(space(Size::Full).len() >= 50);
        let default = space(Size::Default);
        assert!((25..40).contains(&default.len()));
        assert!(default.iter().all(|d| space(Size::Full).contains(d)));
    }
}
