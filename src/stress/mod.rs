//! `glint stress`: a pipeline driven over its whole input code space (or, where that is too
//! large, each input's edges and a seeded random sample), checked for what breaks fixed-point
//! datapaths at their edges:
//! - every output inside its declared range (`min`/`max` on the output port);
//! - the exact function's fixed points, derived from the pipeline's `reference`: for cos^n,
//!   cos = 1 gives 1, n = 0 gives 1, cos = 0 with n ≥ 1 gives 0; for 2^x, x = 0 gives 1; each
//!   within one output code;
//! - monotonicity (cos^n non-decreasing in cos and non-increasing in n; 2^x non-decreasing);
//! - internal overflow: each component's observed range of codes against its format, its
//!   headroom in bits, and its saturations, wraps and reads past the end of a table (a wrap or
//!   such a read is an overflow event; a saturation is the clamp the component was asked for);
//! - the accuracy the reference declares (`max_rel_highlight`, `max_rel_visible`), and the
//!   smallest widths that still meet it ([`widths`]).
//!
//! The sweep is the accuracy module's ([`crate::accuracy::Planned::run`]) through a
//! [`Backend`]: the checks here look at each slice it simulates, and the backend's
//! [`Backend::eval_observed`] sees inside the pipeline. Slices are merged in sweep order, so the
//! report is the same whatever the number of threads, and a range of the sweep's chunks of
//! slices ([`Planned::run`], `glint stress --shard`) gives a [`Part`] that folds with the others
//! into exactly that report ([`Planned::report`]). Row `r` of the sweep enters at cycle `r`
//! of one continuous stream and leaves at cycle `r + latency`.

pub mod widths;

use crate::accuracy::{self, Backend, SliceView, SliceVisitor};
use crate::error::{Error, Result};
use crate::format::{Format, Limited};
use crate::netlist::Netlist;
use crate::reference::{Function, Targets};
use crate::sim::observe::{observed_nodes, Observed};
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::sync::Mutex;

/// Violations of each kind listed (all are counted).
pub const LISTED: usize = 1000;

/// What to stress and how.
#[derive(Clone, Debug)]
pub struct Options {
    /// Check only these values of the outer input (n).
    pub outer: Option<Vec<f64>>,
    /// Most evaluations of the main sweep; above it, edges and a seeded random sample.
    pub limit: u64,
    /// Seed of the random sample.
    pub seed: u64,
    /// Search the smallest widths (needs an accuracy target on the reference).
    pub widths: bool,
    /// Outer values (n) the width search measures, instead of its own choice.
    pub widths_outer: Option<Vec<f64>>,
    /// `--instance` swaps applied whenever the pipeline is elaborated.
    pub swaps: Vec<crate::netlist::InstanceSwap>,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            outer: None,
            limit: accuracy::EXHAUSTIVE_LIMIT,
            seed: 1,
            widths: true,
            widths_outer: None,
            swaps: Vec::new(),
        }
    }
}

/// Where a row of the sweep is: its real inputs and the cycles it enters and leaves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Real value of each input, in the pipeline's input order.
    pub inputs: Vec<f64>,
    /// Cycle the row enters (its position in the sweep).
    pub in_cycle: u64,
    /// Cycle its result leaves.
    pub out_cycle: u64,
}

/// An output outside its declared range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RangeViolation {
    /// The output port.
    pub port: String,
    /// Where.
    pub at: Point,
    /// The output there.
    pub value: f64,
}

/// An output off the exact function at one of its fixed points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FixedPointViolation {
    /// Which fixed point, e.g. `cos = 1 gives 1`.
    pub rule: String,
    /// Where.
    pub at: Point,
    /// The exact value.
    pub exact: f64,
    /// The output there.
    pub value: f64,
}

/// Two neighbouring rows whose outputs move against the exact function.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MonotonicViolation {
    /// The input along which the output moved the wrong way.
    pub along: String,
    /// The first row.
    pub from: Point,
    /// The next row along that input.
    pub to: Point,
    /// Output at `from`.
    pub from_output: f64,
    /// Output at `to`.
    pub to_output: f64,
}

/// What one component computed over the sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SignalReport {
    /// Hierarchical component name.
    pub name: String,
    /// Component kind.
    pub kind: String,
    /// Its output format.
    pub format: String,
    /// Smallest and largest output seen (reals), if it computed at all.
    pub min: Option<f64>,
    /// Largest output seen.
    pub max: Option<f64>,
    /// The format's range.
    pub format_min: f64,
    /// The format's largest value.
    pub format_max: f64,
    /// Top bits of the format the observed range never needed (0: every bit used).
    pub headroom_bits: Option<u32>,
    /// Results clamped to the format.
    pub saturated: u64,
    /// Results whose high bits were lost (overflow events).
    pub wrapped: u64,
    /// Table or multiplexer reads past the last entry, which give 0 (overflow events).
    pub unmapped: u64,
    /// The first row that wrapped, read past the end or saturated, and how.
    pub first_event: Option<(Point, String)>,
}

/// The declared accuracy and what the sweep measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AccuracyCheck {
    /// Which figure (`max_rel_highlight` or `max_rel_visible`).
    pub figure: String,
    /// The declared bound.
    pub target: f64,
    /// The measured figure (over reals).
    pub measured: f64,
    /// Where it is reached.
    pub inputs: Vec<f64>,
    /// Whether the bound holds.
    pub holds: bool,
}

/// Everything `glint stress` found.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Pipeline name.
    pub pipeline: String,
    /// Where it came from.
    pub file: String,
    /// Input names, in the order every point's inputs are given.
    pub input_names: Vec<String>,
    /// How the input space was covered.
    pub plan: String,
    /// Whether every input code in range was checked.
    pub exhaustive: bool,
    /// Rows driven through the pipeline.
    pub inputs_checked: u64,
    /// Cycles from a row's entry to its result.
    pub latency: u64,
    /// Rows with an output outside its declared range.
    pub range_violations: u64,
    /// The first [`LISTED`].
    pub range_listed: Vec<RangeViolation>,
    /// Fixed points the output misses by more than one code.
    pub fixed_point_violations: u64,
    /// The first [`LISTED`].
    pub fixed_point_listed: Vec<FixedPointViolation>,
    /// The fixed points checked, e.g. `cos = 1 gives 1`, and how many rows each covered.
    pub fixed_points: Vec<(String, u64)>,
    /// Neighbouring rows whose outputs move against the exact function.
    pub monotonic_violations: u64,
    /// The first [`LISTED`].
    pub monotonic_listed: Vec<MonotonicViolation>,
    /// Wraps and reads past the end of a table, over every component.
    pub overflow_events: u64,
    /// Saturations over every component (clamps the components were asked for).
    pub saturations: u64,
    /// Every component but constants, in evaluation order.
    pub signals: Vec<SignalReport>,
    /// The declared accuracy figures and whether they hold.
    pub accuracy: Vec<AccuracyCheck>,
    /// The width search, when it ran.
    pub widths: Option<widths::Search>,
    /// Why the width search did not run, when it did not.
    pub widths_skipped: Option<String>,
    /// Outer values (n) of the slices with the largest highlight errors, largest first.
    #[serde(skip)]
    pub worst_outer: Vec<f64>,
}

impl Report {
    /// True when every check passed.
    pub fn passed(&self) -> bool {
        self.range_violations == 0
            && self.fixed_point_violations == 0
            && self.monotonic_violations == 0
            && self.overflow_events == 0
            && self.accuracy.iter().all(|a| a.holds)
    }

    /// Violation counts of one sweep, for comparing a narrowed design with its original.
    fn counts(&self) -> [u64; 4] {
        [
            self.range_violations,
            self.fixed_point_violations,
            self.monotonic_violations,
            self.overflow_events,
        ]
    }
}

/// A fixed point of an exact function: where the inputs satisfy `applies`, the output must be
/// `exact` within one code.
struct FixedPoint {
    rule: &'static str,
    applies: fn(&[f64]) -> bool,
    exact: f64,
}

/// The fixed points of a function, in its arguments' order.
fn fixed_points(function: Function) -> Vec<FixedPoint> {
    match function {
        Function::CosPow => vec![
            FixedPoint {
                rule: "n = 0 gives 1",
                applies: |a| a[1] == 0.0,
                exact: 1.0,
            },
            FixedPoint {
                rule: "cos = 1 gives 1",
                applies: |a| a[0] == 1.0,
                exact: 1.0,
            },
            FixedPoint {
                rule: "cos = 0 with n ≥ 1 gives 0",
                applies: |a| a[0] == 0.0 && a[1] >= 1.0,
                exact: 0.0,
            },
        ],
        Function::Exp2 => vec![FixedPoint {
            rule: "x = 0 gives 1",
            applies: |a| a[0] == 0.0,
            exact: 1.0,
        }],
        // Checked on the first output, r: arguments 9, 12, 15 are ka_r, kd_r, ks_r
        // (shade::INPUTS).
        Function::Shade(_) => vec![FixedPoint {
            rule: "ka_r = kd_r = ks_r = 0 gives r = 0",
            applies: |a| a[9] == 0.0 && a[12] == 0.0 && a[15] == 0.0,
            exact: 0.0,
        }],
    }
}

/// What the checks found in one chunk of slices.
#[derive(Debug, Default, Serialize, Deserialize)]
struct Found {
    range: u64,
    range_listed: Vec<RangeViolation>,
    fixed: u64,
    fixed_listed: Vec<FixedPointViolation>,
    fixed_covered: Vec<u64>,
}

impl Report {
    /// Adds one slice's range and fixed-point findings, listing at most [`LISTED`] of each.
    fn absorb(&mut self, f: Found) {
        self.range_violations += f.range;
        let room = LISTED - self.range_listed.len();
        self.range_listed
            .extend(f.range_listed.into_iter().take(room));
        self.fixed_point_violations += f.fixed;
        let room = LISTED - self.fixed_point_listed.len();
        self.fixed_point_listed
            .extend(f.fixed_listed.into_iter().take(room));
        for (total, n) in self.fixed_points.iter_mut().zip(f.fixed_covered) {
            total.1 += n;
        }
    }
}

/// The per-slice checks: output ranges and fixed points.
struct Checks<'a> {
    net: &'a Netlist,
    rules: Vec<FixedPoint>,
    latency: u64,
}

impl Checks<'_> {
    fn point(&self, codes: &[u64], row: u64) -> Point {
        Point {
            inputs: self
                .net
                .inputs
                .iter()
                .zip(codes)
                .map(|(p, &c)| p.format.real_of(c))
                .collect(),
            in_cycle: row,
            out_cycle: row + self.latency,
        }
    }
}

impl SliceVisitor for Checks<'_> {
    type Found = Found;

    fn start(&self) -> Found {
        Found {
            fixed_covered: vec![0; self.rules.len()],
            ..Found::default()
        }
    }

    fn visit(&self, slice: &SliceView, found: &mut Found) {
        let net = self.net;
        let reference = net.reference.as_ref().expect("checked before the sweep");
        let (ins, outs) = (net.inputs.len(), net.outputs.len());
        let out_format = net.outputs[reference.out].format;
        let tolerance = out_format.lsb();
        let mut args = vec![0.0; reference.args.len()];
        for (i, (codes, outputs)) in slice
            .codes
            .chunks(ins.max(1))
            .zip(slice.outputs.chunks(outs))
            .enumerate()
        {
            let row = slice.first_row + i as u64;
            for (port, &code) in net.outputs.iter().zip(outputs) {
                let value = port.format.real_of(code);
                if value < port.min || value > port.max {
                    found.range += 1;
                    if found.range_listed.len() < LISTED {
                        found.range_listed.push(RangeViolation {
                            port: port.name.clone(),
                            at: self.point(codes, row),
                            value,
                        });
                    }
                }
            }
            for (a, &p) in args.iter_mut().zip(&reference.args) {
                *a = net.inputs[p].format.real_of(codes[p]);
            }
            let value = out_format.real_of(outputs[reference.out]);
            if let Some((r, rule)) = self
                .rules
                .iter()
                .enumerate()
                .find(|(_, rule)| (rule.applies)(&args))
            {
                found.fixed_covered[r] += 1;
                if (value - rule.exact).abs() > tolerance {
                    found.fixed += 1;
                    if found.fixed_listed.len() < LISTED {
                        found.fixed_listed.push(FixedPointViolation {
                            rule: rule.rule.to_string(),
                            at: self.point(codes, row),
                            exact: rule.exact,
                            value,
                        });
                    }
                }
            }
        }
    }
}

/// A backend that observes every evaluation through `inner` and gathers what it saw.
struct Observing<'a> {
    inner: &'a dyn Backend,
    seen: Mutex<Observed>,
    /// Input ports of the sweep's axes (inner, outer), for ordering misfits by sweep position.
    axes: (usize, Option<usize>),
}

impl Observing<'_> {
    fn key(&self, net: &Netlist, codes: &[u64]) -> (i128, i128) {
        sweep_key(net, self.axes, codes)
    }
}

/// The position in the sweep of the row at `codes` (outer code, then inner), by which misfits
/// seen in different evaluations are ordered.
fn sweep_key(net: &Netlist, axes: (usize, Option<usize>), codes: &[u64]) -> (i128, i128) {
    let int = |p: usize| net.inputs[p].format.int_of(codes[p]);
    (axes.1.map_or(0, int), int(axes.0))
}

impl Backend for Observing<'_> {
    fn eval(&self, netlist: &Netlist, codes: &[u64]) -> Result<Vec<u64>> {
        let mut local = Observed::new(netlist);
        let out = self.inner.eval_observed(netlist, codes, &mut local)?;
        self.seen
            .lock()
            .expect("no thread panicked holding it")
            .merge(local, |c| self.key(netlist, c));
        Ok(out)
    }
}

/// Cycles from a row's entry to its result, measured on one row.
pub fn latency(net: &Netlist) -> Result<u64> {
    let stimulus = crate::stimulus::from_codes(net, [net.inputs.iter().map(|_| 0).collect()]);
    let outcome = crate::sim::run(net, &stimulus, &mut crate::sim::NoTrace, None)?;
    Ok(outcome.latency().map_or(0, |(lo, _)| lo))
}

/// Top bits of `format` that the observed integer range `lo..=hi` never needs.
pub fn headroom(format: Format, lo: i128, hi: i128) -> u32 {
    let bits = |v: i128| 128 - v.leading_zeros();
    let needed = if format.signed {
        let pos = bits(hi.max(0));
        let neg = if lo < 0 { bits(-(lo + 1)) } else { 0 };
        1 + pos.max(neg)
    } else {
        bits(hi.max(0))
    };
    format.width.saturating_sub(needed)
}

/// Stresses `net` through `backend`. `progress` counts rows.
pub fn check(
    net: &Netlist,
    backend: &dyn Backend,
    options: &Options,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Report> {
    let reference = net.reference.as_ref().ok_or_else(|| {
        Error::new("the pipeline names no exact function (`reference`): stress derives its fixed points and monotonicity from it")
            .in_file(net.file.clone())
    })?;
    if let Function::Shade(_) = reference.function {
        let checks = Checks {
            net,
            rules: fixed_points(reference.function),
            latency: latency(net)?,
        };
        let observing = Observing {
            inner: backend,
            seen: Mutex::new(Observed::new(net)),
            axes: (reference.args[0], reference.args.get(1).copied()),
        };
        return check_shade(net, backend, options, progress, &checks, observing);
    }
    plan(net, options)?.check(backend, progress)
}

/// The main sweep of a cos^n or 2^x pipeline laid out but not yet run: [`Planned::run`] checks
/// any range of its chunks of slices (the units of `glint stress --shard`), [`Planned::report`]
/// folds the parts of consecutive ranges into the report of the whole sweep, the same as one
/// run over every chunk.
pub struct Planned<'a> {
    net: &'a Netlist,
    sweep: accuracy::Planned<'a>,
    checks: Checks<'a>,
    axes: (usize, Option<usize>),
}

/// What a range of chunks of the main sweep found: the accuracy module's partial results, the
/// range and fixed-point findings chunk by chunk, and what the components computed.
#[derive(Debug, Serialize, Deserialize)]
pub struct Part {
    sweep: accuracy::Partial,
    found: Vec<Found>,
    seen: Observed,
}

/// Lays out the main sweep of `net` (not a shading pipeline, whose grid [`check`] runs whole).
pub fn plan<'a>(net: &'a Netlist, options: &Options) -> Result<Planned<'a>> {
    let reference = net.reference.as_ref().ok_or_else(|| {
        Error::new("the pipeline names no exact function (`reference`): stress derives its fixed points and monotonicity from it")
            .in_file(net.file.clone())
    })?;
    if let Function::Shade(_) = reference.function {
        return Err(Error::new(
            "a shading pipeline's grid is checked in one run (--shard applies to cos^n and 2^x pipelines)",
        )
        .in_file(net.file.clone()));
    }
    let sweep_options = accuracy::Options {
        outer: options.outer.clone(),
        keep: Vec::new(),
        limit: Some(options.limit),
        sample_seed: Some(options.seed),
    };
    Ok(Planned {
        net,
        sweep: accuracy::plan(net, &sweep_options)?,
        checks: Checks {
            net,
            rules: fixed_points(reference.function),
            latency: latency(net)?,
        },
        axes: (reference.args[0], reference.args.get(1).copied()),
    })
}

impl Planned<'_> {
    /// The number of chunks of slices, the units a shard takes a range of.
    pub fn units(&self) -> usize {
        self.sweep.units()
    }

    /// Rows driven through the pipeline in chunks `units`.
    pub fn evaluations(&self, units: Range<usize>) -> u64 {
        self.sweep.evaluations(units)
    }

    /// Checks chunks `units` through `backend`. `progress` counts rows.
    pub fn run(
        &self,
        backend: &dyn Backend,
        units: Range<usize>,
        progress: Option<&indicatif::ProgressBar>,
    ) -> Result<Part> {
        let observing = Observing {
            inner: backend,
            seen: Mutex::new(Observed::new(self.net)),
            axes: self.axes,
        };
        let (sweep, found) = self.sweep.run(&observing, units, progress, &self.checks)?;
        Ok(Part {
            sweep,
            found,
            seen: observing.seen.into_inner().expect("no thread panicked"),
        })
    }

    /// Checks every chunk through `backend`.
    fn check(
        &self,
        backend: &dyn Backend,
        progress: Option<&indicatif::ProgressBar>,
    ) -> Result<Report> {
        Ok(self.report(vec![self.run(backend, 0..self.units(), progress)?]))
    }

    /// The report of the whole sweep from the parts of consecutive ranges of chunks that cover
    /// it, first range first.
    pub fn report(&self, parts: Vec<Part>) -> Report {
        let net = self.net;
        let reference = net.reference.as_ref().expect("checked by plan");
        let latency = self.checks.latency;
        let mut seen = Observed::new(net);
        let mut partials = Vec::with_capacity(parts.len());
        let mut found = Vec::new();
        for part in parts {
            seen.merge(part.seen, |c| sweep_key(net, self.axes, c));
            partials.push(part.sweep);
            found.extend(part.found);
        }
        let acc = self.sweep.report(partials);
        let mut report = Report {
            pipeline: net.name.clone(),
            file: net.file.clone(),
            input_names: net.inputs.iter().map(|p| p.name.clone()).collect(),
            plan: acc.plan.clone(),
            exhaustive: acc.exhaustive,
            inputs_checked: acc.evaluations,
            latency,
            range_violations: 0,
            range_listed: Vec::new(),
            fixed_point_violations: 0,
            fixed_point_listed: Vec::new(),
            fixed_points: self
                .checks
                .rules
                .iter()
                .map(|r| (r.rule.to_string(), 0))
                .collect(),
            monotonic_violations: acc.monotonic_violations,
            monotonic_listed: Vec::new(),
            overflow_events: 0,
            saturations: 0,
            signals: Vec::new(),
            accuracy: accuracy_checks(reference.targets, &acc),
            widths: None,
            widths_skipped: None,
            worst_outer: acc.worst_slices().iter().map(|s| s.outer).collect(),
        };
        for f in found {
            report.absorb(f);
        }
        let point_of = |inputs: &[f64]| -> Point {
            let int = |p: usize| (inputs[p] / net.inputs[p].format.lsb()).round() as i128;
            let row = acc
                .row_of(
                    int(reference.args[0]),
                    reference.args.get(1).map(|&p| int(p)),
                )
                .unwrap_or(0);
            Point {
                inputs: inputs.to_vec(),
                in_cycle: row,
                out_cycle: row + latency,
            }
        };
        report.monotonic_listed = acc
            .violations
            .iter()
            .take(LISTED)
            .map(|v| MonotonicViolation {
                along: v.along.clone(),
                from: point_of(&v.from),
                to: point_of(&v.to),
                from_output: v.from_output,
                to_output: v.to_output,
            })
            .collect();
        fill_signals(&mut report, net, &seen, &point_of);
        report
    }
}

/// Each component's observed range, headroom and misfits, into `report`.
fn fill_signals(
    report: &mut Report,
    net: &Netlist,
    seen: &Observed,
    point_of: &dyn Fn(&[f64]) -> Point,
) {
    for n in observed_nodes(net) {
        let node = &net.nodes[n];
        let format = node.kind.format();
        let misfits = seen.misfits[n];
        report.overflow_events += misfits.wrapped + misfits.unmapped;
        report.saturations += misfits.saturated;
        let range = seen.range[n];
        report.signals.push(SignalReport {
            name: node.name.clone(),
            kind: node.kind.name().to_string(),
            format: format.to_string(),
            min: range.map(|(lo, _)| lo as f64 * format.lsb()),
            max: range.map(|(_, hi)| hi as f64 * format.lsb()),
            format_min: format.min_real(),
            format_max: format.max_real(),
            headroom_bits: range.map(|(lo, hi)| headroom(format, lo, hi)),
            saturated: misfits.saturated,
            wrapped: misfits.wrapped,
            unmapped: misfits.unmapped,
            first_event: seen.first_misfit[n].as_ref().map(|m| {
                let reals: Vec<f64> = net
                    .inputs
                    .iter()
                    .zip(&m.inputs)
                    .map(|(p, &c)| p.format.real_of(c))
                    .collect();
                let how = match m.how {
                    Limited::Wrapped => "wrapped",
                    Limited::Unmapped => "read past the end",
                    _ => "saturated",
                };
                (point_of(&reals), how.to_string())
            }),
        });
    }
}

/// [`check`] for a shading pipeline: the accuracy module's shading grid (at most
/// `options.limit` rows, evenly strided) instead of a sweep over every code, which 25 inputs
/// make impossible; output ranges, fixed points, internal overflow, and the declared bound in
/// 8-bit levels. Shading has no monotonic axis to check.
fn check_shade(
    net: &Netlist,
    backend: &dyn Backend,
    options: &Options,
    progress: Option<&indicatif::ProgressBar>,
    checks: &Checks,
    observing: Observing,
) -> Result<Report> {
    use rayon::prelude::*;
    let reference = net.reference.as_ref().expect("checked by the caller");
    let ns = options.outer.as_deref();
    let codes = accuracy::shade::grid_codes(net, &reference.args, Some(options.limit), ns)?;
    let width = net.inputs.len().max(1);
    let rows = codes.len() / width;
    let batch = 4096 * width;
    let found: Vec<Result<Found>> = codes
        .par_chunks(batch)
        .enumerate()
        .map(|(i, chunk)| {
            let outputs = observing.eval(net, chunk)?;
            let mut found = checks.start();
            checks.visit(
                &SliceView {
                    first_row: (i * 4096) as u64,
                    codes: chunk,
                    outputs: &outputs,
                },
                &mut found,
            );
            if let Some(bar) = progress {
                bar.inc((chunk.len() / width) as u64);
            }
            Ok(found)
        })
        .collect();
    let acc = accuracy::shade::measure(net, backend, Some(options.limit), ns, None)?;
    let seen = observing.seen.into_inner().expect("no thread panicked");
    let mut report = Report {
        pipeline: net.name.clone(),
        file: net.file.clone(),
        input_names: net.inputs.iter().map(|p| p.name.clone()).collect(),
        plan: acc.plan.clone(),
        exhaustive: false,
        inputs_checked: rows as u64,
        latency: checks.latency,
        range_violations: 0,
        range_listed: Vec::new(),
        fixed_point_violations: 0,
        fixed_point_listed: Vec::new(),
        fixed_points: checks
            .rules
            .iter()
            .map(|r| (r.rule.to_string(), 0))
            .collect(),
        monotonic_violations: 0,
        monotonic_listed: Vec::new(),
        overflow_events: 0,
        saturations: 0,
        signals: Vec::new(),
        accuracy: reference
            .max_levels
            .map(|target| AccuracyCheck {
                figure: "max_levels".into(),
                target,
                measured: acc.max_levels,
                inputs: acc.worst.inputs.clone(),
                holds: acc.max_levels <= target,
            })
            .into_iter()
            .collect(),
        widths: None,
        widths_skipped: None,
        worst_outer: Vec::new(),
    };
    for f in found {
        report.absorb(f?);
    }
    let latency = checks.latency;
    let point_of = |inputs: &[f64]| -> Point {
        let row = codes
            .chunks(width)
            .position(|line| {
                net.inputs
                    .iter()
                    .zip(line)
                    .zip(inputs)
                    .all(|((p, &c), &v)| p.format.real_of(c) == v)
            })
            .unwrap_or(0) as u64;
        Point {
            inputs: inputs.to_vec(),
            in_cycle: row,
            out_cycle: row + latency,
        }
    };
    fill_signals(&mut report, net, &seen, &point_of);
    Ok(report)
}

/// The declared figures against the measured ones.
fn accuracy_checks(targets: Targets, acc: &accuracy::Report) -> Vec<AccuracyCheck> {
    let mut checks = Vec::new();
    let reals = &acc.over_reals;
    for (figure, target, worst) in [
        (
            "max_rel_highlight",
            targets.max_rel_highlight,
            &reals.max_rel_highlight,
        ),
        (
            "max_rel_visible",
            targets.max_rel_visible,
            &reals.max_rel_visible,
        ),
    ] {
        if let Some(target) = target {
            checks.push(AccuracyCheck {
                figure: figure.to_string(),
                target,
                measured: worst.error,
                inputs: worst.inputs.clone(),
                holds: worst.error <= target,
            });
        }
    }
    checks
}

/// Stresses the pipeline `spec` (a file or a built-in name): the checks of [`check`], then,
/// when asked and the reference declares an accuracy target, the width search.
pub fn stress(
    spec: &str,
    backend: &dyn Backend,
    options: &Options,
    progress: Option<&indicatif::ProgressBar>,
    search_progress: Option<&indicatif::ProgressBar>,
) -> Result<Report> {
    let net = crate::netlist::load_swapped(spec, &options.swaps)?;
    let report = check(&net, backend, options, progress)?;
    with_widths(spec, &net, backend, report, options, search_progress)
}

/// `report` (of `spec`, elaborated as `net`) with the width search when asked and the
/// reference declares an accuracy target, or with why it did not run.
pub fn with_widths(
    spec: &str,
    net: &Netlist,
    backend: &dyn Backend,
    mut report: Report,
    options: &Options,
    search_progress: Option<&indicatif::ProgressBar>,
) -> Result<Report> {
    let targets = net
        .reference
        .as_ref()
        .map(|r| r.targets)
        .unwrap_or_default();
    if !options.widths {
        report.widths_skipped = Some("not asked for (--no-widths)".into());
    } else if targets.is_empty() {
        report.widths_skipped = Some(
            "the reference declares no accuracy target (max_rel_highlight, max_rel_visible)".into(),
        );
    } else {
        report.widths = Some(widths::search(
            spec,
            net,
            backend,
            &report,
            options,
            search_progress,
        )?);
    }
    Ok(report)
}
