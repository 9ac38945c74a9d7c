//! `glint accuracy`: a pipeline's error against its exact function over every input code, its
//! monotonicity, the paper's claims beside glint's measurements, and plots.

use super::sim::Backend;
use super::{print_json, print_text, table};
use crate::accuracy::claims::{claims, Claim};
use crate::accuracy::{
    self, plot, KernelBackend, LanesBackend, Options, Report, SimBackend, Worst,
};
use crate::builtin;
use crate::error::Result;
use crate::metrics::NamedValues;
use crate::netlist;
use crate::shard::{Parts, Shard};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// Violations listed in the text table (`--json` lists up to 10 000).
const VIOLATIONS_SHOWN: usize = 10;

/// Arguments of `glint accuracy`.
#[derive(Debug, Args)]
pub struct AccuracyArgs {
    /// Pipeline file, or the name of a built-in pipeline.
    #[arg(default_value = builtin::DEFAULT)]
    pub pipeline: String,
    /// Swap an instance's pipeline, e.g. `--instance cosn=fig2_onepct` (repeatable; nested
    /// instances by dotted name, `cosn.exp2=exp2_cubic`).
    #[arg(long = "instance", value_name = "NAME=PIPELINE")]
    pub instance: Vec<crate::netlist::InstanceSwap>,
    /// Measure only these values of the outer input (n), e.g. `--n 1,36,1000` (a shading
    /// pipeline: the shading grid with these n).
    #[arg(long, value_name = "N,...", value_delimiter = ',')]
    pub n: Option<Vec<f64>>,
    /// The paper's numerical claims beside glint's measurements, instead of one pipeline.
    #[arg(long, conflicts_with_all = ["n", "plot"])]
    pub claims: bool,
    /// Write plots (PNG and SVG) into this folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Simulator: the compiled kernel (native code), the kernel's lane engine on one lane, or
    /// the reference simulator both are tested against (the same codes, so the same report).
    #[arg(long, value_enum, default_value_t = Backend::Kernel)]
    pub backend: Backend,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Measure only the K-th of N parts of the sweep and write its part file (one JSON object,
    /// on stdout or to --part) for `glint merge` (docs/sharding.md).
    #[arg(long, value_name = "K/N", conflicts_with_all = ["claims", "plot"])]
    pub shard: Option<Shard>,
    /// With --shard: write the part file here instead of on stdout.
    #[arg(long, value_name = "FILE.json", requires = "shard")]
    pub part: Option<PathBuf>,
}

/// The rows-to-codes backend of a simulator.
fn rows_backend(backend: Backend) -> &'static dyn accuracy::Backend {
    match backend {
        Backend::Kernel => &KernelBackend,
        Backend::Lanes => &LanesBackend,
        Backend::Reference => &SimBackend,
    }
}

/// Runs `glint accuracy`.
pub fn run(args: AccuracyArgs) -> Result<()> {
    if args.claims {
        let bar = progress_bar(32769 * 1001, "claims: sweeping fig2_cosn");
        let rows = claims(rows_backend(args.backend), bar.as_ref())?;
        if let Some(bar) = bar {
            bar.finish_and_clear();
        }
        if args.json {
            print_json(&ClaimsJson { claims: &rows })?;
        } else {
            print_text(&claims_text(&rows))?;
        }
        return Ok(());
    }
    let net = netlist::load_swapped(&args.pipeline, &args.instance)?;
    if is_shading(&net) {
        if args.shard.is_some() {
            return Err(shading_unsharded(&net));
        }
        return run_shade(&net, &args);
    }
    if let Some(dir) = &args.plot {
        plot::prepare_dir(dir)?;
    }
    let options = sweep_options(&args);
    let planned = accuracy::plan(&net, &options)?;
    let units = match args.shard {
        Some(shard) => shard.range(planned.units()),
        None => 0..planned.units(),
    };
    let bar = progress_bar(
        planned.evaluations(units.clone()),
        &format!("measuring {}", net.name),
    );
    let partial = planned.measure(rows_backend(args.backend), units, bar.as_ref())?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    if let Some(shard) = args.shard {
        crate::shard::write_part(
            "accuracy",
            shard,
            planned.units(),
            partial,
            args.part.as_deref(),
        )?;
        return Ok(());
    }
    let report = planned.report(vec![partial]);
    let written = match &args.plot {
        Some(dir) => plot::write_all(dir, &net, &report)?,
        None => Vec::new(),
    };
    print_report(&net, &args, &report, &written)
}

/// What `glint accuracy` sweeps.
fn sweep_options(args: &AccuracyArgs) -> Options {
    Options {
        outer: args.n.clone(),
        keep: plot::PROFILE_N.to_vec(),
        limit: None,
        sample_seed: None,
    }
}

/// Prints the report as a table or as JSON.
fn print_report(
    net: &netlist::Netlist,
    args: &AccuracyArgs,
    report: &Report,
    written: &[PathBuf],
) -> Result<()> {
    if args.json {
        print_json(&report_json(net, report, written))
    } else {
        print_text(&report_text(net, report, written))
    }
}

/// `glint merge` of `glint accuracy --shard` parts: prints what the unsharded run prints.
pub fn merge(args: AccuracyArgs, parts: &Parts) -> Result<()> {
    let net = netlist::load_swapped(&args.pipeline, &args.instance)?;
    if is_shading(&net) {
        return Err(shading_unsharded(&net));
    }
    let planned = accuracy::plan(&net, &sweep_options(&args))?;
    let report = planned.report(parts.data(planned.units())?);
    print_report(&net, &args, &report, &[])?;
    Ok(())
}

fn is_shading(net: &netlist::Netlist) -> bool {
    matches!(
        net.reference.as_ref().map(|r| r.function),
        Some(crate::reference::Function::Shade(_))
    )
}

fn shading_unsharded(net: &netlist::Netlist) -> crate::error::Error {
    crate::error::Error::new(
        "--shard applies to cos^n and 2^x pipelines; a shading pipeline's grid is measured in one run",
    )
    .in_file(net.file.clone())
}

fn progress_bar(len: u64, what: &str) -> Option<indicatif::ProgressBar> {
    (len >= 1 << 20).then(|| {
        let bar = indicatif::ProgressBar::new(len);
        bar.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{{spinner}} {what} {{bar:40}} {{pos}}/{{len}} inputs {{eta}}"
            ))
            .expect("valid template"),
        );
        bar
    })
}

fn inputs_text(names: &[String], values: &[f64]) -> String {
    names
        .iter()
        .zip(values)
        .map(|(n, v)| format!("{n}={v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `glint accuracy`'s JSON report, built from [`Report`] (which the text renders).
#[derive(Debug, Serialize)]
struct AccuracyJson {
    pipeline: String,
    file: String,
    function: String,
    plan: String,
    exhaustive: bool,
    evaluations: u64,
    rom_bits: u64,
    max_rel_err_highlight: f64,
    max_rel_err_visible: f64,
    max_abs_err: f64,
    mean_abs_err: f64,
    monotonic_violations: u64,
    over_reals: StatsJson,
    at_codes: StatsJson,
    worst_slices: Vec<SliceJson>,
    violations: Vec<ViolationJson>,
    violations_listed: usize,
    plots: Vec<String>,
}

/// Errors over one set of points.
#[derive(Debug, Serialize)]
struct StatsJson {
    points: u64,
    highlight_points: u64,
    max_rel_err_highlight: f64,
    max_rel_err_visible: f64,
    max_abs_err: f64,
    mean_abs_err: f64,
    mean_rel_err_highlight: f64,
    worst_highlight: WorstJson,
    worst_visible: WorstJson,
    worst_abs: WorstJson,
}

/// One worst point: its error, exact and measured values, and inputs by name.
#[derive(Debug, Serialize)]
struct WorstJson {
    error: f64,
    exact: f64,
    approx: f64,
    inputs: NamedValues,
}

/// The worst relative error for one value of the outer input.
#[derive(Debug, Serialize)]
struct SliceJson {
    outer: f64,
    max_rel_err_highlight: f64,
    inputs: NamedValues,
}

/// One monotonicity violation: the output falls from `from` to `to` along an input.
#[derive(Debug, Serialize)]
struct ViolationJson {
    along: String,
    from: NamedValues,
    to: NamedValues,
    from_output: f64,
    to_output: f64,
}

fn worst_json(names: &[String], w: &Worst) -> WorstJson {
    WorstJson {
        error: w.error,
        exact: w.exact,
        approx: w.approx,
        inputs: NamedValues::new(names, &w.inputs),
    }
}

fn report_json(net: &netlist::Netlist, r: &Report, written: &[PathBuf]) -> AccuracyJson {
    let names = &r.input_names;
    let stats = |s: &accuracy::Stats| StatsJson {
        points: s.count,
        highlight_points: s.highlight_count,
        max_rel_err_highlight: s.max_rel_highlight.error,
        max_rel_err_visible: s.max_rel_visible.error,
        max_abs_err: s.max_abs.error,
        mean_abs_err: s.mean_abs(),
        mean_rel_err_highlight: s.mean_rel_highlight(),
        worst_highlight: worst_json(names, &s.max_rel_highlight),
        worst_visible: worst_json(names, &s.max_rel_visible),
        worst_abs: worst_json(names, &s.max_abs),
    };
    let reals = &r.over_reals;
    AccuracyJson {
        pipeline: r.pipeline.clone(),
        file: r.file.clone(),
        function: r.function.clone(),
        plan: r.plan.clone(),
        exhaustive: r.exhaustive,
        evaluations: r.evaluations,
        rom_bits: net.rom_bits(),
        max_rel_err_highlight: reals.max_rel_highlight.error,
        max_rel_err_visible: reals.max_rel_visible.error,
        max_abs_err: reals.max_abs.error,
        mean_abs_err: r.at_codes.mean_abs(),
        monotonic_violations: r.monotonic_violations,
        over_reals: stats(reals),
        at_codes: stats(&r.at_codes),
        worst_slices: r
            .worst_slices()
            .iter()
            .map(|s| SliceJson {
                outer: s.outer,
                max_rel_err_highlight: s.max_rel_highlight,
                inputs: NamedValues::new(names, &s.at),
            })
            .collect(),
        violations: r
            .violations
            .iter()
            .map(|v| ViolationJson {
                along: v.along.clone(),
                from: NamedValues::new(names, &v.from),
                to: NamedValues::new(names, &v.to),
                from_output: v.from_output,
                to_output: v.to_output,
            })
            .collect(),
        violations_listed: r.violations.len(),
        plots: written.iter().map(|p| p.display().to_string()).collect(),
    }
}

/// `glint accuracy --claims`'s JSON report.
#[derive(Debug, Serialize)]
struct ClaimsJson<'a> {
    claims: &'a [Claim],
}

fn report_text(net: &netlist::Netlist, r: &Report, written: &[PathBuf]) -> String {
    let names = &r.input_names;
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut row = |k: &str, v: String| rows.push(vec![k.to_string(), v]);
    row("pipeline", format!("{} ({})", r.pipeline, r.file));
    row("inputs", r.plan.clone());
    row("ROM bits", net.rom_bits().to_string());
    let label = &r.function;
    let describe = |w: &Worst| {
        format!(
            "{:.4} % at {} (exact {:.5}, got {:.5})",
            100.0 * w.error,
            inputs_text(names, &w.inputs),
            w.exact,
            w.approx
        )
    };
    let reals = &r.over_reals;
    row(
        &format!("max rel err, {label} >= 0.75"),
        describe(&reals.max_rel_highlight),
    );
    row(
        &format!("max rel err, {label} >= 1/16"),
        describe(&reals.max_rel_visible),
    );
    row(
        "max abs err",
        format!(
            "{:.5} at {} (exact {:.5}, got {:.5})",
            reals.max_abs.error,
            inputs_text(names, &reals.max_abs.inputs),
            reals.max_abs.exact,
            reals.max_abs.approx
        ),
    );
    row(
        "mean abs err (codes)",
        format!("{:.6}", r.at_codes.mean_abs()),
    );
    row(
        "mean rel err, >= 0.75 (codes)",
        format!("{:.4} %", 100.0 * r.at_codes.mean_rel_highlight()),
    );
    row(
        "at the codes only",
        format!(
            "{:.4} % (>= 0.75), {:.4} % (>= 1/16), abs {:.5}",
            100.0 * r.at_codes.max_rel_highlight.error,
            100.0 * r.at_codes.max_rel_visible.error,
            r.at_codes.max_abs.error
        ),
    );
    row(
        "monotonic violations",
        if r.monotonic_violations == 0 {
            "none".into()
        } else {
            format!("{}", r.monotonic_violations)
        },
    );
    let mut text = table(
        &["glint accuracy", "(over reals: each code and code ± ½ LSB)"],
        &rows,
    );
    let worst = r.worst_slices();
    if worst.len() > 1 {
        let rows: Vec<Vec<String>> = worst
            .iter()
            .map(|s| {
                vec![
                    format!("{}", s.outer),
                    format!("{:.4} %", 100.0 * s.max_rel_highlight),
                    inputs_text(names, &s.at),
                ]
            })
            .collect();
        text.push('\n');
        text.push_str(&table(&["n", "max rel err >= 0.75", "at"], &rows));
    }
    if !r.violations.is_empty() {
        let rows: Vec<Vec<String>> = r
            .violations
            .iter()
            .take(VIOLATIONS_SHOWN)
            .map(|v| {
                vec![
                    v.along.clone(),
                    inputs_text(names, &v.from),
                    format!("{:.6}", v.from_output),
                    inputs_text(names, &v.to),
                    format!("{:.6}", v.to_output),
                ]
            })
            .collect();
        text.push('\n');
        text.push_str(&table(&["along", "from", "output", "to", "output"], &rows));
        if r.monotonic_violations as usize > VIOLATIONS_SHOWN {
            text.push_str(&format!(
                "… {} more (--json lists up to {})\n",
                r.monotonic_violations as usize - VIOLATIONS_SHOWN,
                accuracy::VIOLATIONS_KEPT
            ));
        }
    }
    for p in written {
        text.push_str(&format!("wrote {}\n", p.display()));
    }
    text
}

fn claims_text(rows: &[Claim]) -> String {
    let mut out = String::new();
    for (i, c) in rows.iter().enumerate() {
        out.push_str(&format!(
            "{}. {}\n   glint reads: {}\n   measured: {}\n   {}\n\n",
            i + 1,
            c.paper,
            c.reading,
            c.detail,
            if c.holds { "HOLDS" } else { "DOES NOT HOLD" }
        ));
    }
    let summary: Vec<Vec<String>> = rows
        .iter()
        .enumerate()
        .map(|(i, c)| {
            vec![
                (i + 1).to_string(),
                short(&c.paper),
                number(c.claimed, c.unit),
                number(c.measured, c.unit),
                if c.holds { "holds" } else { "does not hold" }.to_string(),
            ]
        })
        .collect();
    out.push_str(&table(
        &["#", "claim", "paper", "glint", "verdict"],
        &summary,
    ));
    out
}

fn short(text: &str) -> String {
    let cut: String = text.chars().take(60).collect();
    if cut.len() < text.len() {
        format!("{cut}…")
    } else {
        cut
    }
}

fn number(v: f64, unit: &str) -> String {
    match unit {
        "relative" => format!("{:.3} %", 100.0 * v),
        "bits" => format!("{v} bits"),
        _ => format!("{v:.4}"),
    }
}

/// `glint accuracy --json` on a shading pipeline.
#[derive(Serialize)]
struct ShadeJson<'a> {
    /// The errors over the shading grid.
    shade: &'a accuracy::shade::ShadeReport,
    /// Whether they are within the pipeline's declared `max_levels`.
    holds: bool,
}

/// `glint accuracy` on a shading pipeline: the shading grid, errors in 8-bit levels.
fn run_shade(net: &crate::netlist::Netlist, args: &AccuracyArgs) -> Result<()> {
    if args.plot.is_some() {
        return Err(crate::error::Error::new(
            "--plot applies to cos^n and 2^x pipelines; a shading pipeline is measured over the shading grid (docs/shading.md)",
        )
        .in_file(net.file.clone()));
    }
    let ns = args.n.as_deref();
    let rows = accuracy::shade::grid_reals(ns).len() as u64;
    let bar = progress_bar(rows, &format!("measuring {}", net.name));
    let report = accuracy::shade::measure(net, rows_backend(args.backend), None, ns, bar.as_ref())?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    if args.json {
        print_json(&ShadeJson {
            holds: report.holds(),
            shade: &report,
        })?;
    } else {
        print_text(&shade_text(&report))?;
    }
    if report.holds() {
        Ok(())
    } else {
        Err(crate::error::Error::new(format!(
            "max error {} levels exceeds the declared max_levels {}",
            report.max_levels,
            report.target.unwrap_or_default()
        ))
        .in_file(net.file.clone()))
    }
}

fn shade_text(r: &accuracy::shade::ShadeReport) -> String {
    let mut out = format!(
        "glint accuracy: {} ({})\nexact function  {}\ninputs          {}\n\n",
        r.pipeline, r.file, r.function, r.plan
    );
    let h = &r.histogram;
    let rows = vec![
        vec!["channels compared".into(), r.channels.to_string()],
        vec![
            "max error".into(),
            format!(
                "{} levels ({} {} exact {}) at {}",
                r.max_levels,
                r.worst.channel,
                r.worst.approx,
                r.worst.exact,
                inputs_text(&r.input_names, &r.worst.inputs)
            ),
        ],
        vec!["mean error".into(), format!("{:.4} levels", r.mean_levels)],
        vec![
            "channels off by 0 / 1 / 2 / 3 / >=4".into(),
            format!("{} / {} / {} / {} / {}", h[0], h[1], h[2], h[3], h[4]),
        ],
        vec![
            "declared max_levels".into(),
            match r.target {
                Some(t) => format!(
                    "{t} ({})",
                    if r.max_levels <= t { "holds" } else { "FAILS" }
                ),
                None => "-".into(),
            },
        ],
    ];
    out.push_str(&table(&["figure", "value"], &rows));
    out.push('\n');
    let by_n: Vec<Vec<String>> = r
        .by_n
        .iter()
        .map(|b| {
            vec![
                b.n.to_string(),
                b.max_levels.to_string(),
                b.differing.to_string(),
            ]
        })
        .collect();
    out.push_str(&table(&["n", "max error (levels)", "channels off"], &by_n));
    out
}
