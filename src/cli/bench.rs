//! `glint bench`: the kernel's speeds on one pipeline, against the reference simulator and the
//! bare arithmetic, measured in the same run.

use super::{print_json, table};
use crate::bench::{self, Plan, Rate, Report};
use crate::builtin;
use crate::error::{Error, Result};
use crate::netlist;
use clap::Args;
use serde_json::json;

/// Arguments of `glint bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Pipeline file, or the name of a built-in pipeline.
    #[arg(default_value = builtin::DEFAULT)]
    pub pipeline: String,
    /// Random rows per measurement (the reference simulator and the VCD run use a tenth).
    #[arg(long, value_name = "N", default_value_t = 2_000_000)]
    pub rows: usize,
    /// Timed repetitions of each measurement; medians are reported.
    #[arg(long, value_name = "R", default_value_t = 5)]
    pub reps: usize,
    /// Seed of the random stimulus.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `glint bench`.
pub fn run(args: BenchArgs) -> Result<()> {
    if args.rows < 10 || args.reps == 0 {
        return Err(Error::new(
            "--rows must be at least 10 and --reps at least 1",
        ));
    }
    crate::stimulus::check_random_rows("--rows", args.rows)?;
    let net = netlist::load(&args.pipeline)?;
    let report = bench::run(
        &net,
        Plan {
            rows: args.rows,
            reps: args.reps,
            seed: args.seed,
        },
    )?;
    if args.json {
        print_json(&to_json(&report));
    } else {
        print!("{}", text(&report));
    }
    Ok(())
}

/// The fastest way to the same bits without simulating: the hand-written function where the
/// pipeline has one, else the functional evaluator.
fn ceiling(r: &Report) -> Option<(&'static str, &Rate, &Rate)> {
    match (
        &r.plain_results_per_s,
        &r.plain_results_per_s_one_thread,
        &r.functional_results_per_s,
        &r.functional_results_per_s_one_thread,
    ) {
        (Some(all), Some(one), _, _) => Some(("plain Rust function", all, one)),
        (_, _, Some(all), Some(one)) => Some(("functional evaluator", all, one)),
        _ => None,
    }
}

fn reference(r: &Report) -> &Rate {
    &r.baselines[0].cycles_per_s
}

fn rate_json(r: &Rate) -> serde_json::Value {
    json!({"median": r.median, "reps": r.reps})
}

fn to_json(r: &Report) -> serde_json::Value {
    let opt = |r: &Option<Rate>| r.as_ref().map(|r| r.median);
    let ceiling = ceiling(r);
    json!({
        "pipeline": r.pipeline,
        "rows": r.rows,
        "reps": r.reps,
        "threads": r.threads,
        "lanes": r.lanes,
        "cycles_per_s": r.cycles_per_s.median,
        "lane_results_per_s": r.lane_results_per_s.median,
        "lane_results_per_s_one_thread": r.lane_results_per_s_one_thread.median,
        "vcd_cycles_per_s": r.vcd_cycles_per_s.median,
        "vcd_bytes_per_cycle": r.vcd_bytes_per_cycle,
        "vcd_registers_cycles_per_s": r.vcd_registers_cycles_per_s.median,
        "vcd_registers_bytes_per_cycle": r.vcd_registers_bytes_per_cycle,
        "functional_results_per_s": opt(&r.functional_results_per_s),
        "functional_results_per_s_one_thread": opt(&r.functional_results_per_s_one_thread),
        "plain_results_per_s": opt(&r.plain_results_per_s),
        "plain_results_per_s_one_thread": opt(&r.plain_results_per_s_one_thread),
        "reference_cycles_per_s": reference(r).median,
        "verilator_cycles_per_s": null,
        "baselines": r.baselines.iter().map(|b| json!({"name": b.name, "cycles_per_s": rate_json(&b.cycles_per_s)})).collect::<Vec<_>>(),
        "ratios": {
            "single_lane_vs_reference": r.cycles_per_s.median / reference(r).median,
            "lanes_vs_single_lane": r.lane_results_per_s.median / r.cycles_per_s.median,
            "vcd_vs_no_vcd": r.vcd_cycles_per_s.median / r.cycles_per_s.median,
            "lanes_vs_ceiling": ceiling.map(|c| r.lane_results_per_s.median / c.1.median),
            "lanes_vs_ceiling_one_thread": ceiling.map(|c| r.lane_results_per_s_one_thread.median / c.2.median),
            "ceiling": ceiling.map(|c| c.0),
        },
        "measurements": {
            "cycles_per_s": rate_json(&r.cycles_per_s),
            "lane_results_per_s": rate_json(&r.lane_results_per_s),
            "lane_results_per_s_one_thread": rate_json(&r.lane_results_per_s_one_thread),
            "vcd_cycles_per_s": rate_json(&r.vcd_cycles_per_s),
            "vcd_registers_cycles_per_s": rate_json(&r.vcd_registers_cycles_per_s),
            "functional_results_per_s": r.functional_results_per_s.as_ref().map(rate_json),
            "plain_results_per_s": r.plain_results_per_s.as_ref().map(rate_json),
        },
    })
}

fn si(v: f64) -> String {
    if v >= 1e9 {
        format!("{:.2} G", v / 1e9)
    } else if v >= 1e6 {
        format!("{:.2} M", v / 1e6)
    } else if v >= 1e3 {
        format!("{:.1} k", v / 1e3)
    } else {
        format!("{v:.0} ")
    }
}

fn text(r: &Report) -> String {
    let reference = reference(r).median;
    let ceiling = ceiling(r);
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut row = |what: String, rate: String, note: String| rows.push(vec![what, rate, note]);
    row(
        "reference simulator, one thread".into(),
        format!("{}cycles/s", si(reference)),
        String::new(),
    );
    row(
        "kernel, one lane".into(),
        format!("{}cycles/s", si(r.cycles_per_s.median)),
        format!("{:.1}× the reference", r.cycles_per_s.median / reference),
    );
    let vs_ceiling = |lanes: f64, c: f64| format!("{:.2} of the ceiling", lanes / c);
    row(
        format!("kernel, {} lanes, one thread", r.lanes),
        format!("{}results/s", si(r.lane_results_per_s_one_thread.median)),
        ceiling
            .map(|c| vs_ceiling(r.lane_results_per_s_one_thread.median, c.2.median))
            .unwrap_or_default(),
    );
    row(
        format!("kernel, {} lanes, {} threads", r.lanes, r.threads),
        format!("{}results/s", si(r.lane_results_per_s.median)),
        format!(
            "{:.1}× one lane{}",
            r.lane_results_per_s.median / r.cycles_per_s.median,
            ceiling
                .map(|c| format!(", {}", vs_ceiling(r.lane_results_per_s.median, c.1.median)))
                .unwrap_or_default()
        ),
    );
    row(
        "kernel, one lane, VCD of every signal".into(),
        format!("{}cycles/s", si(r.vcd_cycles_per_s.median)),
        format!(
            "{:.0} bytes/cycle, {:.2} of VCD off",
            r.vcd_bytes_per_cycle,
            r.vcd_cycles_per_s.median / r.cycles_per_s.median
        ),
    );
    row(
        "kernel, one lane, VCD of ports and registers".into(),
        format!("{}cycles/s", si(r.vcd_registers_cycles_per_s.median)),
        format!(
            "{:.0} bytes/cycle, {:.2} of VCD off",
            r.vcd_registers_bytes_per_cycle,
            r.vcd_registers_cycles_per_s.median / r.cycles_per_s.median
        ),
    );
    for (what, one, all) in [
        (
            "functional evaluator",
            &r.functional_results_per_s_one_thread,
            &r.functional_results_per_s,
        ),
        (
            "plain Rust function",
            &r.plain_results_per_s_one_thread,
            &r.plain_results_per_s,
        ),
    ] {
        if let (Some(one), Some(all)) = (one, all) {
            row(
                format!("{what}, one thread"),
                format!("{}results/s", si(one.median)),
                String::new(),
            );
            row(
                format!("{what}, {} threads", r.threads),
                format!("{}results/s", si(all.median)),
                String::new(),
            );
        }
    }
    let mut out = format!(
        "glint bench: {}, {} random rows, median of {} runs{}\n\n",
        r.pipeline,
        r.rows,
        r.reps,
        ceiling
            .map(|c| format!("; the ceiling is the {}", c.0))
            .unwrap_or_default()
    );
    out.push_str(&table(&["what", "speed", ""], &rows));
    out
}
