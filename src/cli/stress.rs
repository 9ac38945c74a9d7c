//! `glint stress`: a pipeline over its whole input code space (or edges and a seeded sample),
//! checked for range, fixed points, monotonicity, internal overflow and its declared accuracy,
//! with the smallest widths that still meet it. Exits non-zero when a check fails.

use super::{print_json, table};
use crate::accuracy::SimBackend;
use crate::builtin;
use crate::error::{Error, Result};
use crate::stress::{self, widths, Point, Report};
use clap::Args;
use serde_json::json;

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
}

/// Runs `glint stress`.
pub fn run(args: StressArgs) -> Result<()> {
    let net = crate::netlist::load_swapped(&args.pipeline, &args.instance)?;
    let options = stress::Options {
        outer: args.n.clone(),
        limit: args.limit.max(1),
        seed: args.seed,
        widths: !args.no_widths,
        widths_outer: args.widths_n.clone(),
        swaps: args.instance.clone(),
    };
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
    let knobs = if options.widths {
        widths::count(&args.pipeline, &args.instance, &net)?
    } else {
        0
    };
    let search_bar = (knobs > 0)
        .then(|| bar_of(knobs, "width search", "formats {msg}"))
        .flatten();
    let report = stress::stress(
        &args.pipeline,
        &SimBackend,
        &options,
        bar.as_ref(),
        search_bar.as_ref(),
    )?;
    for b in [bar, search_bar].into_iter().flatten() {
        b.finish_and_clear();
    }
    if args.json {
        print_json(&report_json(&report));
    } else {
        print!("{}", report_text(&report));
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

fn inputs_map(names: &[String], values: &[f64]) -> serde_json::Value {
    names
        .iter()
        .zip(values)
        .map(|(n, v)| (n.clone(), json!(v)))
        .collect::<serde_json::Map<_, _>>()
        .into()
}

fn point_json(names: &[String], p: &Point) -> serde_json::Value {
    json!({
        "inputs": inputs_map(names, &p.inputs),
        "in_cycle": p.in_cycle,
        "out_cycle": p.out_cycle,
    })
}

fn report_json(r: &Report) -> serde_json::Value {
    let names = &r.input_names;
    json!({
        "pipeline": r.pipeline,
        "file": r.file,
        "plan": r.plan,
        "exhaustive": r.exhaustive,
        "inputs_checked": r.inputs_checked,
        "latency": r.latency,
        "passed": r.passed(),
        "range_violations": r.range_violations,
        "fixed_point_violations": r.fixed_point_violations,
        "monotonic_violations": r.monotonic_violations,
        "overflow_events": r.overflow_events,
        "saturations": r.saturations,
        "fixed_points": r.fixed_points.iter().map(|(rule, rows)| json!({"rule": rule, "rows": rows})).collect::<Vec<_>>(),
        "range_listed": r.range_listed.iter().map(|v| json!({
            "port": v.port, "at": point_json(names, &v.at), "value": v.value,
        })).collect::<Vec<_>>(),
        "fixed_point_listed": r.fixed_point_listed.iter().map(|v| json!({
            "rule": v.rule, "at": point_json(names, &v.at), "exact": v.exact, "value": v.value,
        })).collect::<Vec<_>>(),
        "monotonic_listed": r.monotonic_listed.iter().map(|v| json!({
            "along": v.along,
            "from": point_json(names, &v.from),
            "to": point_json(names, &v.to),
            "from_output": v.from_output,
            "to_output": v.to_output,
        })).collect::<Vec<_>>(),
        "signals": r.signals.iter().map(|s| json!({
            "name": s.name,
            "kind": s.kind,
            "format": s.format,
            "min": s.min,
            "max": s.max,
            "format_min": s.format_min,
            "format_max": s.format_max,
            "headroom_bits": s.headroom_bits,
            "saturated": s.saturated,
            "wrapped": s.wrapped,
            "unmapped": s.unmapped,
            "first_event": s.first_event.as_ref().map(|(p, how)| json!({"how": how, "at": point_json(names, p)})),
        })).collect::<Vec<_>>(),
        "accuracy": r.accuracy.iter().map(|a| json!({
            "figure": a.figure,
            "target": a.target,
            "measured": a.measured,
            "at": inputs_map(names, &a.inputs),
            "holds": a.holds,
        })).collect::<Vec<_>>(),
        "widths": r.widths,
        "widths_skipped": r.widths_skipped,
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
