//! `glint sweep`: error against gates and against run time over a design space and the
//! reference methods, with the Pareto fronts.

use super::{print_json, print_text, table};
use crate::accuracy::{KernelBackend, Worst};
use crate::error::{Error, Pos, Result};
use crate::output::atomic;
use crate::shard::{Parts, Shard};
use crate::sweep::{self, plot, Design, Grid, Plan, Point, Subject, Sweep};
use clap::Args;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `glint sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The designs: `default` (31 around fig2_cosn and a fig2_onepct-like design), `full`
    /// (56, more values of each parameter), `quick` (3), or a RON file holding a list of designs, e.g. `[(cos_frac: 15, log:
    /// Split(fine_octave: 7, coarse_bits: 9, fine_width: 12, coarse_width: 16), exp2:
    /// Shipped("fig5_exp2"), round: HalfUp)]`.
    #[arg(
        long,
        default_value = "default",
        value_name = "default|full|quick|FILE.ron"
    )]
    pub space: String,
    /// Measure every n from 0 to 1000 (about seven times the work) instead of the reduced grid.
    #[arg(long, conflicts_with = "n")]
    pub exhaustive: bool,
    /// Measure only these n, e.g. `--n 1,36,1000` (as `glint accuracy --n`).
    #[arg(long, value_name = "N,...", value_delimiter = ',')]
    pub n: Option<Vec<u32>>,
    /// Leave out the reference methods.
    #[arg(long)]
    pub no_methods: bool,
    /// Random rows per timing repetition.
    #[arg(long, value_name = "N", default_value_t = 1 << 16)]
    pub rows: usize,
    /// Timing repetitions; medians are reported.
    #[arg(long, value_name = "R", default_value_t = 5)]
    pub reps: usize,
    /// Measure no run time: the output is then the same bytes on every run (run times are
    /// measurements and vary), and there is no front against run time.
    #[arg(long)]
    pub no_timing: bool,
    /// Write the plot of error against run time and against gates (PNG or SVG, by extension).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write each generated pipeline to DIR/sweep_NN.ron (for `glint report`, `glint accuracy`;
    /// DIR is created if missing).
    #[arg(long, value_name = "DIR")]
    pub write_pipelines: Option<PathBuf>,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Measure only the K-th of N parts of the points (designs, then methods) and write its
    /// part file (one JSON object, on stdout or to --part) for `glint merge`, which times the
    /// points and writes the plot and pipelines (docs/sharding.md).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// With --shard: write the part file here instead of on stdout.
    #[arg(long, value_name = "FILE.json", requires = "shard")]
    pub part: Option<PathBuf>,
}

/// The designs `--space` names.
fn space(spec: &str) -> Result<Vec<Design>> {
    match spec {
        "default" => Ok(sweep::space(sweep::Size::Default)),
        "full" => Ok(sweep::space(sweep::Size::Full)),
        "quick" => Ok(sweep::quick_space()),
        file => {
            let path = Path::new(file);
            let text = std::fs::read_to_string(path).map_err(|e| {
                Error::io(
                    path,
                    "read the space (`--space` is `default`, `full`, `quick` or a RON file)",
                    e,
                )
            })?;
            let designs: Vec<Design> = ron::from_str(&text).map_err(|e| {
                Error::new(format!("{} (expected a list of designs)", e.code))
                    .in_file(file)
                    .at(Some(Pos {
                        line: e.span.start.line,
                        column: e.span.start.col,
                    }))
            })?;
            if designs.is_empty() {
                return Err(Error::new("the space holds no design").in_file(file));
            }
            Ok(designs)
        }
    }
}

/// The designs and the plan of `glint sweep`, checked before anything is measured.
fn prepare(args: &SweepArgs) -> Result<(Vec<Design>, Plan)> {
    if args.rows < 16 || args.reps == 0 {
        return Err(Error::new(
            "--rows must be at least 16 and --reps at least 1",
        ));
    }
    crate::stimulus::check_random_rows("--rows", args.rows)?;
    let designs = space(&args.space)?;
    if let Some(path) = &args.plot {
        plot::check_path(path)?;
    }
    let grid = match (&args.n, args.exhaustive) {
        (Some(n), _) => {
            let mut n = n.clone();
            if let Some(bad) = n.iter().find(|&&n| n > 1000) {
                return Err(Error::new(format!("--n {bad}: n must be 0 to 1000")));
            }
            n.sort_unstable();
            n.dedup();
            Grid::Given(n)
        }
        (None, true) => Grid::Exhaustive,
        (None, false) => Grid::Reduced,
    };
    let plan = Plan {
        grid,
        timing_rows: args.rows,
        timing_reps: if args.no_timing { 0 } else { args.reps },
        seed: 1,
        methods: !args.no_methods,
    };
    Ok((designs, plan))
}

fn progress_bar() -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} glint sweep: {msg} {bar:40} {pos}/{len} steps {elapsed}",
        )
        .expect("valid template"),
    );
    bar
}

/// Runs `glint sweep`.
pub fn run(args: SweepArgs) -> Result<()> {
    let (designs, plan) = prepare(&args)?;
    let bar = progress_bar();
    if let Some(shard) = args.shard {
        let units = sweep::units(&designs, &plan);
        let result = sweep::run_units(
            &designs,
            &plan,
            &KernelBackend,
            shard.range(units),
            Some(&bar),
        );
        bar.finish_and_clear();
        return crate::shard::write_part("sweep", shard, units, result?, args.part.as_deref());
    }
    if let Some(dir) = &args.write_pipelines {
        atomic::ensure_dir(dir)?;
    }
    let result = sweep::run(&designs, &plan, &KernelBackend, Some(&bar));
    bar.finish_and_clear();
    write_outputs(&args, &designs, &result?)
}

/// `glint merge` of `glint sweep --shard` parts: the points timed (unless `--no-timing`) and
/// the files written and the report printed as the unsharded run does.
pub fn merge(args: SweepArgs, parts: &Parts) -> Result<()> {
    let (designs, plan) = prepare(&args)?;
    if let Some(dir) = &args.write_pipelines {
        atomic::ensure_dir(dir)?;
    }
    let units = sweep::units(&designs, &plan);
    let measured: Vec<sweep::Measured> = parts
        .data::<Vec<sweep::Measured>>(units)?
        .into_iter()
        .flatten()
        .collect();
    if measured.len() != units {
        return Err(Error::new(format!(
            "the parts hold {} measured points, the sweep has {units}",
            measured.len()
        ))
        .in_file(parts.parts[0].0.display().to_string()));
    }
    let bar = progress_bar();
    let result = sweep::merged(&designs, &plan, measured, Some(&bar));
    bar.finish_and_clear();
    write_outputs(&args, &designs, &result?)
}

/// Writes the pipelines and the plot asked for, and prints the report.
fn write_outputs(args: &SweepArgs, designs: &[Design], sweep: &Sweep) -> Result<()> {
    let mut written = Vec::new();
    if let Some(dir) = &args.write_pipelines {
        for (i, d) in designs.iter().enumerate() {
            let name = sweep::design_name(i);
            let path = dir.join(format!("{name}.ron"));
            atomic::write(&path, d.ron(&name)?.as_bytes())?;
            written.push(path);
        }
    }
    if let Some(path) = &args.plot {
        plot::write(path, sweep)?;
        written.push(path.clone());
    }
    if args.json {
        print_json(&to_json(&args.space, sweep, &written))?;
    } else {
        print_text(&text(&args.space, sweep, &written))?;
    }
    Ok(())
}

/// `glint sweep`'s JSON report, built from [`Sweep`] (which the text renders).
#[derive(Debug, Serialize)]
struct SweepJson<'a> {
    space: &'a str,
    designs: usize,
    methods: usize,
    grid: &'a str,
    timing: &'a str,
    points: Vec<PointJson<'a>>,
    fronts: FrontsJson,
    files: Vec<String>,
}

/// One design or reference method.
#[derive(Debug, Serialize)]
struct PointJson<'a> {
    index: usize,
    name: &'a str,
    kind: &'static str,
    label: &'a str,
    design: Option<&'a Design>,
    method: Option<String>,
    max_rel_err_highlight: f64,
    max_rel_err_visible: f64,
    max_abs_err: f64,
    mean_abs_err: f64,
    worst_highlight: WorstJson,
    worst_visible: WorstJson,
    worst_abs: WorstJson,
    evaluations: u64,
    n_measured: usize,
    monotonic_violations: Option<u64>,
    gates_nand2: Option<f64>,
    rom_bits: Option<u64>,
    flip_flops: Option<u64>,
    latency_cycles: Option<u32>,
    clock_mhz: Option<f64>,
    ns_per_result: Option<f64>,
    ns_per_result_reps: Option<&'a [f64]>,
    functional_ns_per_result: Option<f64>,
    front_error_vs_gates: bool,
    front_error_vs_time: bool,
}

/// A worst point: its error, exact and measured values, and (cos, n).
#[derive(Debug, Serialize)]
struct WorstJson {
    error: f64,
    exact: f64,
    approx: f64,
    inputs: CosN,
}

#[derive(Debug, Serialize)]
struct CosN {
    cos: Option<f64>,
    n: Option<f64>,
}

/// Indices of the points on each Pareto front, cheapest first.
#[derive(Debug, Serialize)]
struct FrontsJson {
    error_vs_gates: Vec<usize>,
    error_vs_time: Vec<usize>,
}

fn worst_json(w: &Worst) -> WorstJson {
    WorstJson {
        error: w.error,
        exact: w.exact,
        approx: w.approx,
        inputs: CosN {
            cos: w.inputs.first().copied(),
            n: w.inputs.get(1).copied(),
        },
    }
}

/// Points on a front, cheapest first.
fn front(sweep: &Sweep, on: impl Fn(&Point) -> bool, cost: impl Fn(&Point) -> f64) -> Vec<&Point> {
    let mut points: Vec<&Point> = sweep.points.iter().filter(|p| on(p)).collect();
    points.sort_by(|a, b| cost(a).total_cmp(&cost(b)).then(a.index.cmp(&b.index)));
    points
}

fn gates(p: &Point) -> f64 {
    p.cost.as_ref().map_or(f64::NAN, |c| c.gates)
}

fn time(p: &Point) -> f64 {
    p.time.as_ref().map_or(f64::NAN, |t| t.median)
}

fn to_json<'a>(space: &'a str, s: &'a Sweep, written: &[PathBuf]) -> SweepJson<'a> {
    let points = s
        .points
        .iter()
        .map(|p| {
            let (kind, design, method) = match &p.subject {
                Subject::Hardware(d) => ("hardware", Some(d), None),
                Subject::Method(m) => ("method", None, Some(format!("{m:?}"))),
            };
            let e = &p.errors;
            PointJson {
                index: p.index,
                name: &p.name,
                kind,
                label: &p.label,
                design,
                method,
                max_rel_err_highlight: e.max_rel_highlight.error,
                max_rel_err_visible: e.max_rel_visible.error,
                max_abs_err: e.max_abs.error,
                mean_abs_err: e.mean_abs,
                worst_highlight: worst_json(&e.max_rel_highlight),
                worst_visible: worst_json(&e.max_rel_visible),
                worst_abs: worst_json(&e.max_abs),
                evaluations: e.evaluations,
                n_measured: e.n_measured,
                monotonic_violations: e.monotonic_violations,
                gates_nand2: p.cost.as_ref().map(|c| c.gates),
                rom_bits: p.cost.as_ref().map(|c| c.rom_bits),
                flip_flops: p.cost.as_ref().map(|c| c.flip_flops),
                latency_cycles: p.cost.as_ref().and_then(|c| c.latency),
                clock_mhz: p.cost.as_ref().map(|c| c.clock_mhz),
                ns_per_result: p.time.as_ref().map(|t| t.median),
                ns_per_result_reps: p.time.as_ref().map(|t| t.reps.as_slice()),
                functional_ns_per_result: p.functional_time.as_ref().map(|t| t.median),
                front_error_vs_gates: p.front_gates,
                front_error_vs_time: p.front_time,
            }
        })
        .collect();
    let indices = |v: Vec<&Point>| v.iter().map(|p| p.index).collect::<Vec<_>>();
    SweepJson {
        space,
        designs: s.points.iter().filter(|p| p.cost.is_some()).count(),
        methods: s.points.iter().filter(|p| p.cost.is_none()).count(),
        grid: &s.grid,
        timing: &s.timing,
        points,
        fronts: FrontsJson {
            error_vs_gates: indices(front(s, |p| p.front_gates, gates)),
            error_vs_time: indices(front(s, |p| p.front_time, time)),
        },
        files: written.iter().map(|p| p.display().to_string()).collect(),
    }
}

/// An error as a percentage, in scientific notation when tiny.
fn pct(e: f64) -> String {
    if e >= 1e-5 {
        format!("{:.3} %", e * 100.0)
    } else {
        format!("{:.1e} %", e * 100.0)
    }
}

fn ns(t: Option<&sweep::Timing>) -> String {
    t.map_or(String::new(), |t| format!("{:.2}", t.median))
}

fn text(space: &str, s: &Sweep, written: &[PathBuf]) -> String {
    let designs = s.points.iter().filter(|p| p.cost.is_some()).count();
    let timed = s.points.iter().any(|p| p.time.is_some());
    let mut out = format!(
        "glint sweep: {designs} designs (space `{space}`) and {} reference methods\nerrors: every cosine code (hardware at each code and ± ½ LSB, methods at every u1.16 code) × {}\nrun time: {}\n\n",
        s.points.len() - designs,
        s.grid,
        s.timing
    );
    let rows: Vec<Vec<String>> = s
        .points
        .iter()
        .map(|p| {
            let c = p.cost.as_ref();
            let mark = format!(
                "{}{}",
                if p.front_gates { "G" } else { "" },
                if p.front_time { "T" } else { "" }
            );
            let mut row = vec![
                p.index.to_string(),
                p.label.clone(),
                pct(p.errors.max_rel_highlight.error),
                pct(p.errors.max_rel_visible.error),
                format!("{:.5}", p.errors.max_abs.error),
                p.errors
                    .monotonic_violations
                    .map_or(String::new(), |v| v.to_string()),
                c.map_or(String::new(), |c| format!("{:.0}", c.gates)),
                c.map_or(String::new(), |c| c.rom_bits.to_string()),
                c.map_or(String::new(), |c| format!("{:.0}", c.clock_mhz)),
            ];
            if timed {
                row.push(ns(p.time.as_ref()));
                row.push(ns(p.functional_time.as_ref()));
            }
            row.push(mark);
            row
        })
        .collect();
    let mut header = vec![
        "#",
        "design / method",
        "rel err ≥ 0.75",
        "rel err ≥ 1/16",
        "abs err",
        "non-monotonic",
        "gates",
        "ROM bits",
        "MHz",
    ];
    if timed {
        header.extend(["ns/result", "as function"]);
    }
    header.push("front");
    out.push_str(&table(&header, &rows));
    out.push_str(
        "\nnon-monotonic: outputs that fall as the cosine rises one code, or rise from one n measured to the next\nfront: G error against gates (hardware), T error against run time",
    );
    if timed {
        out.push_str(
            "; ns/result: the kernel (hardware) or the function (methods); as function: the design's arithmetic by glint's functional evaluator",
        );
    }
    out.push('\n');
    let mut fronts = vec![(
        "Pareto front, error against gates",
        front(s, |p| p.front_gates, gates),
        "gates",
    )];
    if timed {
        fronts.push((
            "Pareto front, error against run time",
            front(s, |p| p.front_time, time),
            "ns/result",
        ));
    }
    for (title, points, cost) in fronts {
        let rows: Vec<Vec<String>> = points
            .iter()
            .map(|p| {
                vec![
                    p.index.to_string(),
                    if cost == "gates" {
                        format!("{:.0}", gates(p))
                    } else {
                        format!("{:.2}", time(p))
                    },
                    pct(p.error()),
                    p.label.clone(),
                ]
            })
            .collect();
        out.push_str(&format!("\n{title}:\n"));
        out.push_str(&table(
            &["#", cost, "rel err ≥ 0.75", "design / method"],
            &rows,
        ));
    }
    if !written.is_empty() {
        out.push('\n');
        for path in written {
            out.push_str(&format!("wrote {}\n", path.display()));
        }
    }
    out
}
