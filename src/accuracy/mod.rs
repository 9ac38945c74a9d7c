//! Accuracy of a pipeline against its exact function: every input code (or a dense grid where
//! the code space is too large) is run bit-exactly through a [`Backend`], and the output is
//! compared with the exact function of the real input, both at the code itself and at the edges
//! of the interval of reals that round to it (code ± ½ LSB), so the input's own quantisation
//! counts. Monotonicity is checked along both axes.
//!
//! A sweep has an inner axis (the cosine of `CosPow`, or x of `Exp2`) and, for `CosPow`, an outer
//! axis (n). Each outer value is one slice of every inner code; slices are measured in parallel
//! in fixed chunks and merged in order, so the report is the same whatever the thread count.

pub mod backend;
pub mod claims;
pub mod plot;
pub mod shade;

pub use backend::{Backend, KernelBackend, LanesBackend, SimBackend};

use crate::error::{Error, Result};
use crate::metrics::{HIGHLIGHT, VISIBLE};
use crate::netlist::Netlist;
use crate::reference::Function;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Most pipeline evaluations an exhaustive sweep may take; above it, a strided grid.
pub const EXHAUSTIVE_LIMIT: u64 = 1 << 27;
/// Outer values per parallel chunk.
const CHUNK: usize = 16;
/// Monotonicity violations kept for listing (all are counted).
pub const VIOLATIONS_KEPT: usize = 10_000;
/// Columns of the error heat map: log2(1 − cos) from −17 to 0, 8 per octave.
pub const HEAT_BINS: usize = 136;
/// Octaves of 1 − cos the heat map spans.
pub const HEAT_OCTAVES: f64 = 17.0;
/// One row of the error heat map: per bin of log2(1 − cos), the largest relative error where
/// cos^n ≥ 1/16; −1 where the bin's codes are all darker; `None` where no code falls in it.
pub type HeatRow = Vec<Option<f32>>;

/// Worst inputs listed.
const WORST_LISTED: usize = 10;

/// What to sweep.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Measure only these outer values (n), instead of every code in the port's range.
    pub outer: Option<Vec<f64>>,
    /// Outer values whose whole slice is kept in the report (for plots).
    pub keep: Vec<f64>,
    /// Most evaluations an exhaustive sweep may take (default [`EXHAUSTIVE_LIMIT`]); above it,
    /// a strided grid of about that many.
    pub limit: Option<u64>,
    /// Above the limit, instead of a strided grid: each axis's edges (its first and last two
    /// codes, and 0 and 1 where in range) and seeded random codes, about `limit` evaluations.
    pub sample_seed: Option<u64>,
}

/// The worst case of one error measure.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Worst {
    /// The error.
    pub error: f64,
    /// The real inputs, in the pipeline's input order.
    pub inputs: Vec<f64>,
    /// Exact value there.
    pub exact: f64,
    /// The pipeline's output there.
    pub approx: f64,
}

impl Worst {
    fn offer(&mut self, error: f64, inputs: &[f64], exact: f64, approx: f64) {
        if error > self.error {
            *self = Worst {
                error,
                inputs: inputs.to_vec(),
                exact,
                approx,
            };
        }
    }

    fn merge(&mut self, other: &Worst) {
        if other.error > self.error {
            *self = other.clone();
        }
    }
}

/// Error statistics over a set of points.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Points measured.
    pub count: u64,
    /// Points whose exact value is ≥ 0.75.
    pub highlight_count: u64,
    /// Largest relative error where the exact value is ≥ 0.75.
    pub max_rel_highlight: Worst,
    /// Largest relative error where the exact value is ≥ 1/16.
    pub max_rel_visible: Worst,
    /// Largest absolute error.
    pub max_abs: Worst,
    /// Sum of absolute errors (mean = sum / count).
    sum_abs: f64,
    /// Sum of relative errors in the highlight.
    sum_rel_highlight: f64,
}

impl Stats {
    fn add(&mut self, inputs: &[f64], exact: f64, approx: f64) {
        let abs = (approx - exact).abs();
        self.count += 1;
        self.sum_abs += abs;
        self.max_abs.offer(abs, inputs, exact, approx);
        if exact >= VISIBLE {
            self.max_rel_visible
                .offer(abs / exact, inputs, exact, approx);
        }
        if exact >= HIGHLIGHT {
            self.highlight_count += 1;
            self.sum_rel_highlight += abs / exact;
            self.max_rel_highlight
                .offer(abs / exact, inputs, exact, approx);
        }
    }

    fn merge(&mut self, other: &Stats) {
        self.count += other.count;
        self.highlight_count += other.highlight_count;
        self.sum_abs += other.sum_abs;
        self.sum_rel_highlight += other.sum_rel_highlight;
        self.max_rel_highlight.merge(&other.max_rel_highlight);
        self.max_rel_visible.merge(&other.max_rel_visible);
        self.max_abs.merge(&other.max_abs);
    }

    /// Mean absolute error.
    pub fn mean_abs(&self) -> f64 {
        self.sum_abs / self.count.max(1) as f64
    }

    /// Mean relative error where the exact value is ≥ 0.75.
    pub fn mean_rel_highlight(&self) -> f64 {
        self.sum_rel_highlight / self.highlight_count.max(1) as f64
    }
}

/// The real inputs of one point, in the pipeline's input order (an exact function has one or
/// two arguments), held without allocating.
#[derive(Clone, Copy, Debug)]
struct Inputs {
    values: [f64; 2],
    len: usize,
}

impl std::ops::Deref for Inputs {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

/// Two neighbouring inputs whose outputs move against the exact function.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Violation {
    /// The input port along which the output should not have moved this way.
    pub along: String,
    /// The first input (real values at the codes, pipeline input order) and its output.
    pub from: Vec<f64>,
    /// The neighbouring input, one step up the axis.
    pub to: Vec<f64>,
    /// Output at `from`.
    pub from_output: f64,
    /// Output at `to`.
    pub to_output: f64,
}

/// The worst highlight error of one slice (one n).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SliceWorst {
    /// The outer value (n), or 0 for a sweep with one slice.
    pub outer: f64,
    /// Largest relative error there where the exact value is ≥ 0.75 (over reals).
    pub max_rel_highlight: f64,
    /// Largest relative error there where the exact value is ≥ 1/16 (over reals).
    pub max_rel_visible: f64,
    /// Where the highlight maximum is.
    pub at: Vec<f64>,
}

/// One kept slice: the inner reals at each code and the pipeline's output there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeptSlice {
    /// The outer value (n), or 0 for a sweep with one slice.
    pub outer: f64,
    /// Inner real at each code, increasing.
    pub inner: Vec<f64>,
    /// Output real at each code.
    pub output: Vec<f64>,
}

/// Everything a sweep measured.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Pipeline name.
    pub pipeline: String,
    /// Where it came from.
    pub file: String,
    /// The exact function.
    pub function: String,
    /// Input port names, in the order `inputs` of every point are given.
    pub input_names: Vec<String>,
    /// How the input space was covered.
    pub plan: String,
    /// True when every code in range was measured.
    pub exhaustive: bool,
    /// Pipeline evaluations.
    pub evaluations: u64,
    /// Errors at the input codes' own values.
    pub at_codes: Stats,
    /// Errors over the reals: at each code and at code ± ½ LSB (what a real input sees).
    pub over_reals: Stats,
    /// Monotonicity violations found, all counted.
    pub monotonic_violations: u64,
    /// The first [`VIOLATIONS_KEPT`] violations.
    pub violations: Vec<Violation>,
    /// Each slice's worst (one per n), in outer order.
    pub slices: Vec<SliceWorst>,
    /// Heat map rows, one per slice, over reals (cos = 1 left out; CosPow only).
    #[serde(skip)]
    pub heat: Vec<HeatRow>,
    /// Slices kept for plots.
    #[serde(skip)]
    pub kept: Vec<KeptSlice>,
    /// The inner input's integer codes visited, in sweep order (increasing).
    #[serde(skip)]
    pub inner_ints: Vec<i128>,
    /// The outer input's integer codes visited, in sweep order (increasing), if there is one.
    #[serde(skip)]
    pub outer_ints: Option<Vec<i128>>,
}

impl Report {
    /// Position in the sweep (rows numbered slice by slice, inner codes in order) of the row at
    /// these integer codes (inner, outer), if the sweep visited it.
    pub fn row_of(&self, inner: i128, outer: Option<i128>) -> Option<u64> {
        let i = self.inner_ints.binary_search(&inner).ok()? as u64;
        let s = match (&self.outer_ints, outer) {
            (Some(ints), Some(o)) => ints.binary_search(&o).ok()? as u64,
            (None, None) => 0,
            _ => return None,
        };
        Some(s * self.inner_ints.len() as u64 + i)
    }

    /// The slices with the largest highlight errors, largest first (ties in outer order).
    pub fn worst_slices(&self) -> Vec<&SliceWorst> {
        let mut order: Vec<&SliceWorst> = self
            .slices
            .iter()
            .filter(|s| s.max_rel_highlight > 0.0)
            .collect();
        order.sort_by(|a, b| b.max_rel_highlight.total_cmp(&a.max_rel_highlight));
        order.truncate(WORST_LISTED);
        order
    }
}

/// One axis of the sweep: an input port and the integer codes (in its scale) visited.
#[derive(Clone, Debug)]
struct Axis {
    port: usize,
    ints: Vec<i128>,
    lsb: f64,
    min: f64,
    max: f64,
    /// Whether a real input between codes exists (the port has fraction bits).
    continuous: bool,
}

impl Axis {
    fn of(net: &Netlist, port: usize) -> Axis {
        let p = &net.inputs[port];
        let scale = crate::format::pow2(p.format.frac);
        let lo = ((p.min * scale).ceil() as i128).max(p.format.min_int());
        let hi = ((p.max * scale).floor() as i128).min(p.format.max_int());
        Axis {
            port,
            ints: (lo..=hi).collect(),
            lsb: p.format.lsb(),
            min: p.min,
            max: p.max,
            continuous: p.format.frac > 0,
        }
    }

    fn real(&self, int: i128) -> f64 {
        int as f64 * self.lsb
    }

    /// The edges (first and last two codes, and 0 and 1 where in range) and random codes, about
    /// `count` in all, increasing.
    fn sampled(mut self, count: usize, rng: &mut crate::stimulus::SplitMix64) -> Axis {
        let n = self.ints.len();
        if count >= n {
            return self;
        }
        let mut keep: Vec<i128> = vec![self.ints[0], self.ints[1.min(n - 1)]];
        keep.extend([self.ints[n - 2.min(n)], self.ints[n - 1]]);
        let scale = crate::format::pow2(-self.lsb.log2() as i32);
        for v in [0.0, 1.0] {
            let int = (v * scale) as i128;
            if self.ints[0] <= int && int <= self.ints[n - 1] {
                keep.push(int);
            }
        }
        while keep.len() < count {
            keep.push(self.ints[(rng.next_u64() % n as u64) as usize]);
        }
        keep.sort_unstable();
        keep.dedup();
        self.ints = keep;
        self
    }

    fn strided(mut self, stride: usize) -> Axis {
        if stride > 1 {
            let last = *self.ints.last().expect("non-empty axis");
            self.ints = self.ints.iter().copied().step_by(stride).collect();
            if *self.ints.last().unwrap() != last {
                self.ints.push(last);
            }
        }
        self
    }
}

/// What one chunk of slices found.
#[derive(Debug, Default, Serialize, Deserialize)]
struct ChunkResult {
    /// The chunk's first slice.
    start: usize,
    /// Whether the check along the outer axis against the slice before the chunk is done.
    linked: bool,
    at_codes: Stats,
    over_reals: Stats,
    violations: u64,
    kept_violations: Vec<Violation>,
    /// Where in `kept_violations` those against the slice before the chunk belong (after the
    /// first slice's own).
    boundary_at: usize,
    /// Output reals of the chunk's first and last slices, for the check across chunks.
    first_outputs: Vec<f64>,
    last_outputs: Vec<f64>,
    slices: Vec<SliceWorst>,
    /// Heat map rows and kept slices are for plots, which a sharded run does not draw.
    #[serde(skip)]
    heat: Vec<HeatRow>,
    #[serde(skip)]
    kept: Vec<KeptSlice>,
}

/// One swept slice (every inner code at one outer value), as a [`SliceVisitor`] sees it.
pub struct SliceView<'a> {
    /// Position in the sweep of the slice's first row (rows numbered slice by slice).
    pub first_row: u64,
    /// Input codes, row after row (`netlist.inputs.len()` a row).
    pub codes: &'a [u64],
    /// Output codes, row after row (`netlist.outputs.len()` a row).
    pub outputs: &'a [u64],
}

/// Looks at every swept slice beside the accuracy measurement (e.g. `glint stress`'s checks).
pub trait SliceVisitor: Sync {
    /// What it finds in one chunk of slices; chunks come back in sweep order.
    type Found: Send;
    /// Nothing found yet.
    fn start(&self) -> Self::Found;
    /// Looks at one slice.
    fn visit(&self, slice: &SliceView, found: &mut Self::Found);
}

/// A visitor that looks at nothing.
struct NoVisitor;

impl SliceVisitor for NoVisitor {
    type Found = ();
    fn start(&self) {}
    fn visit(&self, _: &SliceView, _: &mut ()) {}
}

/// Sweeps `net` through `backend` and measures it against its reference.
pub fn measure(
    net: &Netlist,
    backend: &dyn Backend,
    options: &Options,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Report> {
    let planned = plan(net, options)?;
    let partial = planned.measure(backend, 0..planned.units(), progress)?;
    Ok(planned.report(vec![partial]))
}

/// A sweep laid out (axes, plan, chunks of slices) but not yet run: [`Planned::run`] measures
/// any range of its chunks, [`Planned::report`] folds the partial results of consecutive ranges
/// into the report of the whole sweep, the same as one run over every chunk.
pub struct Planned<'a> {
    net: &'a Netlist,
    function: Function,
    out_port: usize,
    inner: Axis,
    outer: Option<Axis>,
    outer_ints: Vec<Option<i128>>,
    chunks: Vec<(usize, usize)>,
    keep: Vec<f64>,
    plan: String,
    exhaustive: bool,
}

/// What a run of consecutive chunks found, chunk by chunk (floating-point sums are folded in
/// the sweep's order only when the whole sweep's report is made).
#[derive(Debug, Default, Serialize, Deserialize)]
pub struct Partial {
    chunks: Vec<ChunkResult>,
}

/// Lays out the sweep of `net` that `options` ask for.
pub fn plan<'a>(net: &'a Netlist, options: &Options) -> Result<Planned<'a>> {
    let err = |m: String| Error::new(m).in_file(net.file.clone());
    let reference = net.reference.as_ref().ok_or_else(|| {
        err("the pipeline names no exact function (`reference`) to measure against".into())
    })?;
    if reference.args.len() != net.inputs.len() {
        return Err(err(format!(
            "accuracy sweeps need every input to be an argument of the exact function; the pipeline has {} inputs and {} arguments",
            net.inputs.len(),
            reference.args.len()
        )));
    }
    let mut inner = Axis::of(net, reference.args[0]);
    let mut outer = reference.args.get(1).map(|&p| Axis::of(net, p));
    if let (Some(axis), Some(values)) = (outer.as_mut(), &options.outer) {
        let mut ints = Vec::new();
        for &v in values {
            let int = (v / axis.lsb).round() as i128;
            if axis.real(int) != v || !axis.ints.contains(&int) {
                return Err(err(format!(
                    "{v} is not a code of input `{}` in its range",
                    net.inputs[axis.port].name
                )));
            }
            ints.push(int);
        }
        ints.sort_unstable();
        ints.dedup();
        axis.ints = ints;
    }
    if inner.ints.is_empty() || outer.as_ref().is_some_and(|o| o.ints.is_empty()) {
        return Err(err("an input's range holds no code".into()));
    }
    let outer_count = outer.as_ref().map_or(1, |o| o.ints.len()) as u64;
    let total = inner.ints.len() as u64 * outer_count;
    let limit = options.limit.unwrap_or(EXHAUSTIVE_LIMIT).max(1);
    let exhaustive = total <= limit;
    let name = |a: &Axis| net.inputs[a.port].name.clone();
    let plan = if exhaustive {
        match &outer {
            Some(o) => format!(
                "every code: {} {} × {} {}",
                inner.ints.len(),
                name(&inner),
                o.ints.len(),
                name(o)
            ),
            None => format!("every code: {} {}", inner.ints.len(), name(&inner)),
        }
    } else if let Some(seed) = options.sample_seed {
        let mut rng = crate::stimulus::SplitMix64::new(seed);
        outer = outer.map(|o| o.sampled(1024, &mut rng));
        let kept_outer = outer.as_ref().map_or(1, |o| o.ints.len()) as u64;
        inner = inner.sampled((limit / kept_outer).max(8) as usize, &mut rng);
        format!(
            "sample (seed {seed}): {} {} codes{}",
            inner.ints.len(),
            name(&inner),
            outer
                .as_ref()
                .map(|o| format!(" × {} {} codes", o.ints.len(), name(o)))
                .unwrap_or_default()
        )
    } else {
        let outer_stride = outer_count.div_ceil(1024) as usize;
        outer = outer.map(|o| o.strided(outer_stride));
        let kept_outer = outer.as_ref().map_or(1, |o| o.ints.len()) as u64;
        let inner_stride = (inner.ints.len() as u64 * kept_outer).div_ceil(limit) as usize;
        inner = inner.strided(inner_stride);
        format!(
            "grid: 1 in {inner_stride} {} codes ({}){}",
            name(&inner),
            inner.ints.len(),
            outer
                .as_ref()
                .map(|o| format!(
                    " × 1 in {outer_stride} {} codes ({})",
                    name(o),
                    o.ints.len()
                ))
                .unwrap_or_default()
        )
    };
    let outer_ints: Vec<Option<i128>> = match &outer {
        Some(o) => o.ints.iter().map(|&i| Some(i)).collect(),
        None => vec![None],
    };
    let chunks: Vec<(usize, usize)> = (0..outer_ints.len())
        .step_by(CHUNK)
        .map(|a| (a, (a + CHUNK).min(outer_ints.len())))
        .collect();
    Ok(Planned {
        net,
        function: reference.function,
        out_port: reference.out,
        inner,
        outer,
        outer_ints,
        chunks,
        keep: options.keep.clone(),
        plan,
        exhaustive,
    })
}

impl Planned<'_> {
    /// The number of chunks of slices, the units a shard takes a range of.
    pub fn units(&self) -> usize {
        self.chunks.len()
    }

    /// Pipeline evaluations in chunks `units`.
    pub fn evaluations(&self, units: Range<usize>) -> u64 {
        self.chunks[units]
            .iter()
            .map(|&(a, b)| ((b - a) * self.inner.ints.len()) as u64)
            .sum()
    }

    fn sweep<'b>(&'b self, backend: &'b dyn Backend) -> Sweep<'b> {
        Sweep {
            net: self.net,
            backend,
            function: self.function,
            inner: &self.inner,
            outer: self.outer.as_ref(),
            out_port: self.out_port,
            out_format: self.net.outputs[self.out_port].format,
        }
    }

    /// Measures chunks `units` through `backend` in parallel.
    pub fn measure(
        &self,
        backend: &dyn Backend,
        units: Range<usize>,
        progress: Option<&indicatif::ProgressBar>,
    ) -> Result<Partial> {
        Ok(self.run(backend, units, progress, &NoVisitor)?.0)
    }

    /// Measures chunks `units` through `backend` in parallel, showing every slice to `visitor`;
    /// its findings come back one per chunk, in sweep order.
    pub fn run<V: SliceVisitor>(
        &self,
        backend: &dyn Backend,
        units: Range<usize>,
        progress: Option<&indicatif::ProgressBar>,
        visitor: &V,
    ) -> Result<(Partial, Vec<V::Found>)> {
        let sweep = self.sweep(backend);
        let results: Vec<Result<(ChunkResult, V::Found)>> = self.chunks[units]
            .par_iter()
            .map(|&(a, b)| {
                let r = sweep.chunk(&self.outer_ints, a, b, &self.keep, visitor);
                if let Some(bar) = progress {
                    bar.inc(((b - a) * self.inner.ints.len()) as u64);
                }
                r
            })
            .collect();
        let mut partial = Partial::default();
        let mut found = Vec::with_capacity(results.len());
        for result in results {
            let (mut r, f) = result?;
            found.push(f);
            if let Some(prev) = partial.chunks.last_mut() {
                let last = std::mem::take(&mut prev.last_outputs);
                sweep.link(&self.outer_ints, &last, &mut r);
            }
            partial.chunks.push(r);
        }
        Ok((partial, found))
    }

    /// The report of the whole sweep from the partial results of consecutive ranges of chunks
    /// that cover it, first range first.
    pub fn report(&self, partials: Vec<Partial>) -> Report {
        let sweep = self.sweep(&SimBackend);
        let net = self.net;
        let mut report = Report {
            pipeline: net.name.clone(),
            file: net.file.clone(),
            function: self.function.label().to_string(),
            input_names: net.inputs.iter().map(|p| p.name.clone()).collect(),
            plan: self.plan.clone(),
            exhaustive: self.exhaustive,
            evaluations: 0,
            at_codes: Stats::default(),
            over_reals: Stats::default(),
            monotonic_violations: 0,
            violations: Vec::new(),
            slices: Vec::new(),
            heat: Vec::new(),
            kept: Vec::new(),
            inner_ints: self.inner.ints.clone(),
            outer_ints: self.outer.as_ref().map(|o| o.ints.clone()),
        };
        let mut previous: Option<Vec<f64>> = None;
        for mut r in partials.into_iter().flat_map(|p| p.chunks) {
            if !r.linked {
                if let Some(prev) = previous.take() {
                    sweep.link(&self.outer_ints, &prev, &mut r);
                }
            }
            report.at_codes.merge(&r.at_codes);
            report.over_reals.merge(&r.over_reals);
            report.monotonic_violations += r.violations;
            let room = VIOLATIONS_KEPT - report.violations.len();
            report
                .violations
                .extend(r.kept_violations.into_iter().take(room));
            report.slices.extend(r.slices);
            report.heat.extend(r.heat);
            report.kept.extend(r.kept);
            previous = Some(r.last_outputs);
        }
        report.evaluations = report.at_codes.count;
        report
    }
}

/// The fixed parts of one sweep, shared by every chunk.
struct Sweep<'a> {
    net: &'a Netlist,
    backend: &'a dyn Backend,
    function: Function,
    inner: &'a Axis,
    outer: Option<&'a Axis>,
    out_port: usize,
    out_format: crate::format::Format,
}

impl Sweep<'_> {
    /// Input codes and output codes of one slice (every inner code at one outer value).
    fn slice_codes(&self, outer: Option<i128>) -> Result<(Vec<u64>, Vec<u64>)> {
        let inputs = self.net.inputs.len();
        let mut codes = vec![0u64; self.inner.ints.len() * inputs];
        let inner_format = self.net.inputs[self.inner.port].format;
        let outer_code = self
            .outer
            .zip(outer)
            .map(|(axis, int)| (axis.port, self.net.inputs[axis.port].format.code_of(int)));
        for (row, &int) in codes.chunks_mut(inputs).zip(&self.inner.ints) {
            row[self.inner.port] = inner_format.code_of(int);
            if let Some((port, code)) = outer_code {
                row[port] = code;
            }
        }
        let outputs = self.backend.eval(self.net, &codes)?;
        Ok((codes, outputs))
    }

    /// The reference output's reals in rows of output codes.
    fn output_reals(&self, outputs: &[u64]) -> Vec<f64> {
        outputs
            .chunks(self.net.outputs.len())
            .map(|o| self.out_format.real_of(o[self.out_port]))
            .collect()
    }

    /// The check along the outer axis between chunk `r`'s first slice and the slice before it
    /// (outputs `prev`), the found violations put after those of `r`'s first slice.
    fn link(&self, outer_ints: &[Option<i128>], prev: &[f64], r: &mut ChunkResult) {
        let boundary = self.outer_violations(outer_ints, r.start, prev, &r.first_outputs);
        r.violations += r
            .first_outputs
            .iter()
            .zip(prev)
            .filter(|(y, p)| y > p)
            .count() as u64;
        let tail = r
            .kept_violations
            .split_off(r.boundary_at.min(r.kept_violations.len()));
        r.kept_violations.extend(boundary);
        r.kept_violations.extend(tail);
        r.linked = true;
        r.first_outputs = Vec::new();
    }

    /// Violations along the outer axis between slice `s − 1` (outputs `prev`) and slice `s`.
    fn outer_violations(
        &self,
        outer_ints: &[Option<i128>],
        s: usize,
        prev: &[f64],
        outputs: &[f64],
    ) -> Vec<Violation> {
        let mut found = Vec::new();
        let Some(axis) = self.outer else {
            return found;
        };
        let outer_real = |i: Option<i128>| i.map(|int| axis.real(int));
        let (prev_o, o) = (outer_real(outer_ints[s - 1]), outer_real(outer_ints[s]));
        // Along the outer axis: cos^n never increases with n.
        for (i, (&y, &y_prev)) in outputs.iter().zip(prev).enumerate() {
            if y > y_prev && found.len() < VIOLATIONS_KEPT {
                let v = self.inner.real(self.inner.ints[i]);
                found.push(Violation {
                    along: self.net.inputs[axis.port].name.clone(),
                    from: self.inputs(v, prev_o).to_vec(),
                    to: self.inputs(v, o).to_vec(),
                    from_output: y_prev,
                    to_output: y,
                });
            }
        }
        found
    }

    fn inputs(&self, inner: f64, outer: Option<f64>) -> Inputs {
        let mut v = Inputs {
            values: [0.0; 2],
            len: self.net.inputs.len(),
        };
        v.values[self.inner.port] = inner;
        if let (Some(axis), Some(o)) = (self.outer, outer) {
            v.values[axis.port] = o;
        }
        v
    }

    fn exact(&self, inner: f64, outer: Option<f64>) -> f64 {
        match outer {
            Some(o) => self.function.eval(&[inner, o]),
            None => self.function.eval(&[inner]),
        }
    }

    /// Measures slices `a..b`; the check along the outer axis against slice `a − 1` is left
    /// to the merge, so that every slice is simulated once.
    fn chunk<V: SliceVisitor>(
        &self,
        outer_ints: &[Option<i128>],
        a: usize,
        b: usize,
        keep: &[f64],
        visitor: &V,
    ) -> Result<(ChunkResult, V::Found)> {
        crate::interrupt::check()?;
        let mut r = ChunkResult {
            start: a,
            ..ChunkResult::default()
        };
        let mut found = visitor.start();
        let outer_real = |i: Option<i128>| self.outer.zip(i).map(|(axis, int)| axis.real(int));
        let mut previous: Option<Vec<f64>> = None;
        let inner_name = self.net.inputs[self.inner.port].name.clone();
        for (s, &outer_int) in outer_ints.iter().enumerate().take(b).skip(a) {
            let (codes, output_codes) = self.slice_codes(outer_int)?;
            visitor.visit(
                &SliceView {
                    first_row: (s * self.inner.ints.len()) as u64,
                    codes: &codes,
                    outputs: &output_codes,
                },
                &mut found,
            );
            let outputs = self.output_reals(&output_codes);
            let o = outer_real(outer_int);
            let mut slice_stats = Stats::default();
            let mut heat = vec![None; HEAT_BINS];
            for (i, (&int, &y)) in self.inner.ints.iter().zip(&outputs).enumerate() {
                let v = self.inner.real(int);
                let exact = self.exact(v, o);
                r.at_codes.add(&self.inputs(v, o), exact, y);
                // The code, and the ends of the interval of reals that round to it.
                let mut reals = [v; 3];
                let mut count = 1;
                if self.inner.continuous {
                    let half = 0.5 * self.inner.lsb;
                    for end in [v - half, v + half] {
                        if (self.inner.min..=self.inner.max).contains(&end) {
                            reals[count] = end;
                            count += 1;
                        }
                    }
                }
                let bin = (self.function == Function::CosPow && v < 1.0).then(|| heat_bin(v));
                if let Some(bin) = bin {
                    heat[bin] = heat[bin].or(Some(-1.0));
                }
                for (k, &real) in reals[..count].iter().enumerate() {
                    let exact = if k == 0 { exact } else { self.exact(real, o) };
                    let inputs = self.inputs(real, o);
                    slice_stats.add(&inputs, exact, y);
                    if let (Some(bin), true) = (bin, exact >= VISIBLE) {
                        let e = ((y - exact).abs() / exact) as f32;
                        heat[bin] = Some(heat[bin].map_or(e, |h: f32| h.max(e)));
                    }
                }
                // Along the inner axis: cos^n and 2^x never decrease.
                if i > 0 && y < outputs[i - 1] {
                    r.violations += 1;
                    if r.kept_violations.len() < VIOLATIONS_KEPT {
                        r.kept_violations.push(Violation {
                            along: inner_name.clone(),
                            from: self
                                .inputs(self.inner.real(self.inner.ints[i - 1]), o)
                                .to_vec(),
                            to: self.inputs(v, o).to_vec(),
                            from_output: outputs[i - 1],
                            to_output: y,
                        });
                    }
                }
            }
            if let Some(prev) = &previous {
                let count = outputs.iter().zip(prev).filter(|(y, p)| y > p).count();
                r.violations += count as u64;
                let room = VIOLATIONS_KEPT - r.kept_violations.len();
                r.kept_violations.extend(
                    self.outer_violations(outer_ints, s, prev, &outputs)
                        .into_iter()
                        .take(room),
                );
            } else {
                r.boundary_at = r.kept_violations.len();
                r.first_outputs = outputs.clone();
            }
            r.slices.push(SliceWorst {
                outer: o.unwrap_or(0.0),
                max_rel_highlight: slice_stats.max_rel_highlight.error,
                max_rel_visible: slice_stats.max_rel_visible.error,
                at: slice_stats.max_rel_highlight.inputs.clone(),
            });
            r.over_reals.merge(&slice_stats);
            if self.function == Function::CosPow {
                r.heat.push(heat);
            }
            if o.is_none_or(|o| keep.contains(&o)) {
                r.kept.push(KeptSlice {
                    outer: o.unwrap_or(0.0),
                    inner: self
                        .inner
                        .ints
                        .iter()
                        .map(|&i| self.inner.real(i))
                        .collect(),
                    output: outputs.clone(),
                });
            }
            previous = Some(outputs);
        }
        r.last_outputs = previous.unwrap_or_default();
        Ok((r, found))
    }
}

/// The heat map column of a cosine: its log2(1 − cos), 8 bins per octave from −17.
pub fn heat_bin(cos: f64) -> usize {
    let d = 1.0 - cos;
    if d <= 0.0 {
        return 0;
    }
    let position = (d.log2() + HEAT_OCTAVES) / HEAT_OCTAVES * HEAT_BINS as f64;
    (position.floor().max(0.0) as usize).min(HEAT_BINS - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fig5_over_every_code() {
        let net = crate::netlist::load("fig5_exp2").unwrap();
        let report = measure(&net, &SimBackend, &Options::default(), None).unwrap();
        // s4.12 over [−8, 0]: 32768 + 1 codes.
        assert_eq!(report.evaluations, 32769);
        assert!(report.exhaustive);
        // In the highlight (x >= log2 0.75) the first piece, 0.585x + 0.993, is at most 0.71 %
        // off; 4.7 % is reached in the visible zone, where the third line (raised so that the
        // lines meet) lies above 2^x.
        let h = &report.over_reals.max_rel_highlight;
        assert!((h.error - 0.007_062_5).abs() < 1e-6, "{h:?}");
        let v = &report.over_reals.max_rel_visible;
        assert!((v.error - 0.047_25).abs() < 1e-4, "{v:?}");
        assert!(v.inputs[0] > -2.0 && v.inputs[0] < -1.0, "{v:?}");
        // The lines meet, so the output never steps up as x decreases.
        assert_eq!(report.monotonic_violations, 0);
        assert_eq!(report.kept.len(), 1);
    }

    #[test]
    fn restricted_outer_values_and_their_errors() {
        let net = crate::netlist::load("fig2_cosn").unwrap();
        let options = Options {
            outer: Some(vec![36.0, 1.0]),
            keep: vec![36.0],
            limit: None,
            sample_seed: None,
        };
        let report = measure(&net, &SimBackend, &options, None).unwrap();
        assert_eq!(report.evaluations, 2 * 32769);
        assert_eq!(report.slices.len(), 2);
        assert_eq!(report.slices[0].outer, 1.0);
        assert_eq!(report.kept.len(), 1);
        assert_eq!(report.heat.len(), 2);
        // The lead's figure: 3.818 % at n = 36, at the cosine code 1 − 2^−7 (the first coarse
        // entry), half an LSB above it.
        let w = &report.over_reals.max_rel_highlight;
        assert!((w.error - 0.03818).abs() < 0.00005, "{w:?}");
        assert_eq!(w.inputs[1], 36.0);
        assert_eq!(w.inputs[0], 1.0 - 1.0 / 128.0 + 0.5f64.powi(16));
        assert!(
            report.over_reals.max_rel_highlight.error >= report.at_codes.max_rel_highlight.error
        );
        let bad = Options {
            outer: Some(vec![2.5]),
            ..Options::default()
        };
        assert!(measure(&net, &SimBackend, &bad, None)
            .unwrap_err()
            .to_string()
            .contains("not a code"));
    }

    #[test]
    fn a_grid_past_the_limit() {
        let net = crate::netlist::load("fig2_cosn").unwrap();
        let options = Options {
            outer: Some(vec![0.0, 36.0, 1000.0]),
            limit: Some(3 * 1024),
            ..Options::default()
        };
        let report = measure(&net, &SimBackend, &options, None).unwrap();
        assert!(!report.exhaustive);
        // 1 in 33 cosine codes (32769·3/3072 rounded up), and the last (cos = 1) too.
        assert_eq!(report.evaluations, 3 * (32768 / 33 + 2));
        assert!(
            report.plan.contains("1 in 33 cos codes (994)"),
            "{}",
            report.plan
        );
        assert_eq!(report.kept.len(), 0);
        assert!(report.over_reals.max_rel_highlight.error > 0.0);
    }

    #[test]
    fn heat_bins() {
        assert_eq!(heat_bin(1.0), 0);
        assert_eq!(heat_bin(0.0), HEAT_BINS - 1);
        assert_eq!(heat_bin(1.0 - 0.5f64.powi(9)), 64);
    }
}
