//! `glint stress`: a pipeline over its whole input code space (or edges and a seeded sample),
//! checked for range, fixed points, monotonicity, internal overflow and its declared accuracy,
//! with the smallest widths that still meet it. Exits non-zero when a check fails.

use super::{print_json, print_text, table};
use crate::accuracy::SimBackend;
use crate::builtin;
use crate::error::{Error, Result};
use crate::metrics::NamedValues;
use crate::netlist::Netlist;
use crate::shard::{Parts, Shard};
use crate::stress::{self, widths, Point, Report};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// Violations of each kind listed in the text table (`--json` lists up to 1000).
const SHOWN: usize = 10;

/// Arguments of `glint stress`.
#[derive(Debug, Args)]
pub struct StressArgs {
    /// Pipeline file, or the name of a built-in pipeline.
    #[arg(default_value = builtin::DEFAULT)]
    pub pipeline: String,
    /// Swap an instance's pipeline, e.g. `--instance cosn=fig2_onepct` (repeatable; nested
    /// instances by dotted name, `cosn.exp2=exp2_cubic`).
    #[arg(long = "instance", value_name = "NAME=PIPELINE")]
    pub instance: Vec<crate::netlist::InstanceSwap>,
    /// Check only these values of the outer input (n), e.g. `--n 0,1,36,1000`.
    #[arg(long, value_name = "N,...", value_delimiter = ',')]
    pub n: Option<Vec<f64>>,
    /// Most rows of the main sweep; above it, each input's edges and a seeded random sample.
    #[arg(long, default_value_t = crate::accuracy::EXHAUSTIVE_LIMIT)]
    pub limit: u64,
    /// Seed of the random sample.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Skip the search for the smallest widths.
    #[arg(long)]
    pub no_widths: bool,
    /// Values of n the width search measures, instead of its own sample.
    #[arg(long, value_name = "N,...", value_delimiter = ',')]
    pub widths_n: Option<Vec<f64>>,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Check only the K-th of N parts of the main sweep and write its part file (one JSON
    /// object, on stdout or to --part) for `glint merge`, which runs the width search and
    /// prints the report (docs/sharding.md). Not for shading pipelines.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// With --shard: write the part file here instead of on stdout.
    #[arg(long, value_name = "FILE.json", requires = "shard")]
    pub part: Option<PathBuf>,
}

/// What `glint stress` checks.
fn options(args: &StressArgs) -> stress::Options {
    stress::Options {
        outer: args.n.clone(),
        limit: args.limit.max(1),
        seed: args.seed,
        widths: !args.no_widths,
        widths_outer: args.widths_n.clone(),
        swaps: args.instance.clone(),
    }
}

/// Runs `glint stress`.
pub fn run(args: StressArgs) -> Result<()> {
    let net = crate::netlist::load_swapped(&args.pipeline, &args.instance)?;
    let options = options(&args);
    if let Some(shard) = args.shard {
        let planned = stress::plan(&net, &options)?;
        let units = shard.range(planned.units());
        let bar = bar(
            planned.evaluations(units.clone()),
            &format!("stressing {}", net.name),
            "rows",
        );
        let part = planned.run(&SimBackend, units, bar.as_ref())?;
        if let Some(bar) = bar {
            bar.finish_and_clear();
        }
        return crate::shard::write_part(
            "stress",
            shard,
            planned.units(),
            part,
            args.part.as_deref(),
        );
    }
    let total: u64 = match &args.n {
        Some(n) => n.len() as u64 * codes(&net.inputs[0]),
        None => net
            .inputs
            .iter()
            .map(codes)
            .fold(1u64, |total, c| total.saturating_mul(c)),
    };
    let bar = bar(
        total.min(args.limit),
        &format!("stressing {}", net.name),
        "rows",
    );
    let report = stress::check(&net, &SimBackend, &options, bar.as_ref())?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    finish(&args, &net, report)
}

/// `glint merge` of `glint stress --shard` parts: the width search on the merged report, then
/// what the unsharded run prints, and its exit status.
pub fn merge(args: StressArgs, parts: &Parts) -> Result<()> {
    let net = crate::netlist::load_swapped(&args.pipeline, &args.instance)?;
    let planned = stress::plan(&net, &options(&args))?;
    let report = planned.report(parts.data(planned.units())?);
    finish(&args, &net, report)
}

/// The width search (when asked), then the report printed; an error when a check failed.
fn finish(args: &StressArgs, net: &Netlist, report: Report) -> Result<()> {
    let options = options(args);
    let knobs = if options.widths {
        widths::count(&args.pipeline, &args.instance, net)?
    } else {
        0
    };
    let search_bar = (knobs > 0)
        .then(|| bar_of(knobs, "width search", "formats {msg}"))
        .flatten();
    let report = stress::with_widths(
        &args.pipeline,
        net,
        &SimBackend,
        report,
        &options,
        search_bar.as_ref(),
    )?;
    if let Some(b) = search_bar {
        b.finish_and_clear();
    }
    if args.json {
        print_json(&report_json(&report))?;
    } else {
        print_text(&report_text(&report))?;
    }
    if report.passed() {
        Ok(())
    } else {
        Err(Error::new(format!("stress checks failed: {}", failures(&report))).in_file(report.file))
    }
}

/// Codes of an input in its range.
fn codes(p: &crate::netlist::Port) -> u64 {
    (((p.max - p.min) / p.format.lsb()).floor() as u64 + 1).max(1)
}

fn bar(len: u64, what: &str, unit: &str) -> Option<indicatif::ProgressBar> {
    (len >= 1 << 20).then(|| bar_of(len, what, unit)).flatten()
}

fn bar_of(len: u64, what: &str, unit: &str) -> Option<indicatif::ProgressBar> {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{spinner}} {what} {{bar:40}} {{pos}}/{{len}} {unit} {{eta}}"
        ))
        .expect("valid template"),
    );
    Some(bar)
}

/// What failed, in a line.
fn failures(r: &Report) -> String {
    let mut parts = Vec::new();
    for (n, what) in [
        (r.range_violations, "range violations"),
        (r.fixed_point_violations, "fixed-point violations"),
        (r.monotonic_violations, "monotonic violations"),
        (r.overflow_events, "overflow events"),
    ] {
        if n > 0 {
            parts.push(format!("{n} {what}"));
        }
    }
    for a in r.accuracy.iter().filter(|a| !a.holds) {
        parts.push(if a.figure == "max_levels" {
            format!("max_levels {} > {}", a.measured, a.target)
        } else {
            format!(
                "{} {:.4} % > {:.4} %",
                a.figure,
                100.0 * a.measured,
                100.0 * a.target
            )
        });
    }
    parts.join(", ")
}

/// `glint stress`'s JSON report, built from [`Report`] (which the text renders): inputs are
/// objects by port name.
#[derive(Debug, Serialize)]
struct StressJson<'a> {
    pipeline: &'a str,
    file: &'a str,
    plan: &'a str,
    exhaustive: bool,
    inputs_checked: u64,
    latency: u64,
    passed: bool,
    range_violations: u64,
    fixed_point_violations: u64,
    monotonic_violations: u64,
    overflow_events: u64,
    saturations: u64,
    fixed_points: Vec<FixedPointCount<'a>>,
    range_listed: Vec<RangeJson<'a>>,
    fixed_point_listed: Vec<FixedPointJson<'a>>,
    monotonic_listed: Vec<MonotonicJson<'a>>,
    signals: Vec<SignalJson<'a>>,
    accuracy: Vec<AccuracyJson<'a>>,
    widths: &'a Option<widths::Search>,
    widths_skipped: &'a Option<String>,
}

/// Rows on which a fixed-point rule was checked.
#[derive(Debug, Serialize)]
struct FixedPointCount<'a> {
    rule: &'a str,
    rows: u64,
}

/// A row: its inputs and the cycles it went in and came out.
#[derive(Debug, Serialize)]
struct PointJson {
    inputs: NamedValues,
    in_cycle: u64,
    out_cycle: u64,
}

#[derive(Debug, Serialize)]
struct RangeJson<'a> {
    port: &'a str,
    at: PointJson,
    value: f64,
}

#[derive(Debug, Serialize)]
struct FixedPointJson<'a> {
    rule: &'a str,
    at: PointJson,
    exact: f64,
    value: f64,
}

#[derive(Debug, Serialize)]
struct MonotonicJson<'a> {
    along: &'a str,
    from: PointJson,
    to: PointJson,
    from_output: f64,
    to_output: f64,
}

#[derive(Debug, Serialize)]
struct SignalJson<'a> {
    name: &'a str,
    kind: &'a str,
    format: &'a str,
    min: Option<f64>,
    max: Option<f64>,
    format_min: f64,
    format_max: f64,
    headroom_bits: Option<u32>,
    saturated: u64,
    wrapped: u64,
    unmapped: u64,
    first_event: Option<EventJson<'a>>,
}

/// The first overflow event of a signal: how, and on which row.
#[derive(Debug, Serialize)]
struct EventJson<'a> {
    how: &'a str,
    at: PointJson,
}

#[derive(Debug, Serialize)]
struct AccuracyJson<'a> {
    figure: &'a str,
    target: f64,
    measured: f64,
    at: NamedValues,
    holds: bool,
}

fn report_json(r: &Report) -> StressJson<'_> {
    let names = &r.input_names;
    let point = |p: &Point| PointJson {
        inputs: NamedValues::new(names, &p.inputs),
        in_cycle: p.in_cycle,
        out_cycle: p.out_cycle,
    };
    StressJson {
        pipeline: &r.pipeline,
        file: &r.file,
        plan: &r.plan,
        exhaustive: r.exhaustive,
        inputs_checked: r.inputs_checked,
        latency: r.latency,
        passed: r.passed(),
        range_violations: r.range_violations,
        fixed_point_violations: r.fixed_point_violations,
        monotonic_violations: r.monotonic_violations,
        overflow_events: r.overflow_events,
        saturations: r.saturations,
        fixed_points: r
            .fixed_points
            .iter()
            .map(|(rule, rows)| FixedPointCount { rule, rows: *rows })
            .collect(),
        range_listed: r
            .range_listed
            .iter()
            .map(|v| RangeJson {
                port: &v.port,
                at: point(&v.at),
                value: v.value,
            })
            .collect(),
        fixed_point_listed: r
            .fixed_point_listed
            .iter()
            .map(|v| FixedPointJson {
                rule: &v.rule,
                at: point(&v.at),
                exact: v.exact,
                value: v.value,
            })
            .collect(),
        monotonic_listed: r
            .monotonic_listed
            .iter()
            .map(|v| MonotonicJson {
                along: &v.along,
                from: point(&v.from),
                to: point(&v.to),
                from_output: v.from_output,
                to_output: v.to_output,
            })
            .collect(),
        signals: r
            .signals
            .iter()
            .map(|s| SignalJson {
                name: &s.name,
                kind: &s.kind,
                format: &s.format,
                min: s.min,
                max: s.max,
                format_min: s.format_min,
                format_max: s.format_max,
                headroom_bits: s.headroom_bits,
                saturated: s.saturated,
                wrapped: s.wrapped,
                unmapped: s.unmapped,
                first_event: s
                    .first_event
                    .as_ref()
                    .map(|(p, how)| EventJson { how, at: point(p) }),
            })
            .collect(),
        accuracy: r
            .accuracy
            .iter()
            .map(|a| AccuracyJson {
                figure: &a.figure,
                target: a.target,
                measured: a.measured,
                at: NamedValues::new(names, &a.inputs),
                holds: a.holds,
            })
            .collect(),
        widths: &r.widths,
        widths_skipped: &r.widths_skipped,
    }
}

fn inputs_text(names: &[String], values: &[f64]) -> String {
    names
        .iter()
        .zip(values)
        .map(|(n, v)| format!("{n}={v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn at_text(names: &[String], p: &Point) -> String {
    format!(
        "{} (cycles {}→{})",
        inputs_text(names, &p.inputs),
        p.in_cycle,
        p.out_cycle
    )
}

fn more(text: &mut String, count: u64) {
    if count as usize > SHOWN {
        text.push_str(&format!(
            "… {} more (--json lists up to {})\n",
            count as usize - SHOWN,
            stress::LISTED
        ));
    }
}

fn number(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v}"))
}

fn report_text(r: &Report) -> String {
    let names = &r.input_names;
    let count = |n: u64| {
        if n == 0 {
            "none".to_string()
        } else {
            n.to_string()
        }
    };
    let mut rows: Vec<Vec<String>> = vec![
        vec!["pipeline".into(), format!("{} ({})", r.pipeline, r.file)],
        vec!["inputs".into(), r.plan.clone()],
        vec!["rows checked".into(), r.inputs_checked.to_string()],
        vec!["latency".into(), format!("{} cycles", r.latency)],
        vec!["range violations".into(), count(r.range_violations)],
        vec![
            "fixed-point violations".into(),
            count(r.fixed_point_violations),
        ],
        vec!["monotonic violations".into(), count(r.monotonic_violations)],
        vec![
            "overflow events (wraps, reads past the end)".into(),
            count(r.overflow_events),
        ],
        vec![
            "saturations (clamps asked for)".into(),
            r.saturations.to_string(),
        ],
    ];
    for (rule, n) in &r.fixed_points {
        rows.push(vec![format!("fixed point: {rule}"), format!("{n} rows")]);
    }
    for a in &r.accuracy {
        let holds = if a.holds { "holds" } else { "DOES NOT HOLD" };
        let at = inputs_text(names, &a.inputs);
        rows.push(vec![
            a.figure.clone(),
            if a.figure == "max_levels" {
                format!(
                    "{} levels at {at} (target {} levels): {holds}",
                    a.measured, a.target
                )
            } else {
                format!(
                    "{:.4} % at {at} (target {:.4} %): {holds}",
                    100.0 * a.measured,
                    100.0 * a.target
                )
            },
        ]);
    }
    rows.push(vec![
        "verdict".into(),
        if r.passed() {
            "PASS".into()
        } else {
            format!("FAIL: {}", failures(r))
        },
    ]);
    let mut text = table(&["glint stress", ""], &rows);
    if r.range_violations > 0 {
        let rows: Vec<Vec<String>> = r
            .range_listed
            .iter()
            .take(SHOWN)
            .map(|v| {
                vec![
                    v.port.clone(),
                    at_text(names, &v.at),
                    format!("{}", v.value),
                ]
            })
            .collect();
        text.push('\n');
        text.push_str(&table(&["range: port", "at", "value"], &rows));
        more(&mut text, r.range_violations);
    }
    if r.fixed_point_violations > 0 {
        let rows: Vec<Vec<String>> = r
            .fixed_point_listed
            .iter()
            .take(SHOWN)
            .map(|v| {
                vec![
                    v.rule.clone(),
                    at_text(names, &v.at),
                    format!("{}", v.value),
                ]
            })
            .collect();
        text.push('\n');
        text.push_str(&table(&["fixed point", "at", "value"], &rows));
        more(&mut text, r.fixed_point_violations);
    }
    if r.monotonic_violations > 0 {
        let rows: Vec<Vec<String>> = r
            .monotonic_listed
            .iter()
            .take(SHOWN)
            .map(|v| {
                vec![
                    v.along.clone(),
                    at_text(names, &v.from),
                    format!("{:.6}", v.from_output),
                    at_text(names, &v.to),
                    format!("{:.6}", v.to_output),
                ]
            })
            .collect();
        text.push('\n');
        text.push_str(&table(
            &["monotonic: along", "from", "output", "to", "output"],
            &rows,
        ));
        more(&mut text, r.monotonic_violations);
    }
    let rows: Vec<Vec<String>> = r
        .signals
        .iter()
        .filter(|s| s.format != "u1.0")
        .map(|s| {
            vec![
                s.name.clone(),
                s.kind.clone(),
                s.format.clone(),
                number(s.min),
                number(s.max),
                s.headroom_bits.map_or("-".into(), |h| h.to_string()),
                s.saturated.to_string(),
                s.wrapped.to_string(),
                s.unmapped.to_string(),
                s.first_event
                    .as_ref()
                    .map(|(p, how)| format!("{how} at {}", at_text(names, p)))
                    .unwrap_or_default(),
            ]
        })
        .collect();
    text.push('\n');
    text.push_str(&table(
        &[
            "component",
            "kind",
            "format",
            "min",
            "max",
            "headroom",
            "sat",
            "wrap",
            "past end",
            "first",
        ],
        &rows,
    ));
    match (&r.widths, &r.widths_skipped) {
        (Some(w), _) => {
            text.push('\n');
            text.push_str(&format!(
                "width search on {}{} ({} designs; each format narrowed alone, the others as declared; {}):\n",
                w.sample,
                if w.outer.is_empty() {
                    String::new()
                } else {
                    format!(
                        ", n = {}",
                        w.outer
                            .iter()
                            .map(|v| v.to_string())
                            .collect::<Vec<_>>()
                            .join(",")
                    )
                },
                w.designs,
                if w.original_holds {
                    "the original meets its target there"
                } else {
                    "the original MISSES its target there: formats widened"
                }
            ));
            let rows: Vec<Vec<String>> = w
                .knobs
                .iter()
                .map(|k| {
                    vec![
                        k.members.join(", "),
                        k.format.clone(),
                        if w.original_holds {
                            format!("{} ({})", k.min_frac, k.narrowest_frac)
                        } else {
                            k.missing_frac
                                .map_or("-".into(), |m| format!("+{m} fraction bits meet it"))
                        },
                        if w.original_holds {
                            format!("{} ({})", k.min_int, k.narrowest_int)
                        } else {
                            k.missing_int
                                .map_or("-".into(), |m| format!("+{m} integer bits meet it"))
                        },
                        if w.original_holds {
                            k.wasted_bits.to_string()
                        } else {
                            "-".into()
                        },
                        k.note.clone().unwrap_or_default(),
                    ]
                })
                .collect();
            text.push_str(&table(
                &[
                    "format of",
                    "declared",
                    "fewest fraction bits",
                    "fewest integer bits",
                    "wasted bits",
                    "note",
                ],
                &rows,
            ));
            if let Some(t) = &w.together {
                let figures: Vec<String> = t
                    .accuracy
                    .iter()
                    .map(|(f, v)| {
                        if v.is_nan() {
                            f.clone()
                        } else {
                            format!("{f} {:.4} %", 100.0 * v)
                        }
                    })
                    .collect();
                text.push_str(&format!(
                    "every format at its narrowest at once: {} ({}; {} violations)\n",
                    if t.holds {
                        "still meets the target"
                    } else {
                        "MISSES the target: the savings do not add up"
                    },
                    figures.join(", "),
                    t.violations
                ));
            }
        }
        (None, Some(why)) => text.push_str(&format!("\nwidth search skipped: {why}\n")),
        (None, None) => {}
    }
    text
}
