//! The `glint` command line: argument parsing and one module per subcommand. Tables go to
//! stdout, `--json` prints one JSON object on stdout and nothing else, errors and progress go to
//! stderr.

mod accuracy;
mod bench;
mod check;
mod export;
mod merge;
mod render;
mod report;
mod sim;
mod specialize;
mod stress;
mod sweep;

use crate::error::Result;
use clap::{Parser, Subcommand};

/// glint: a cycle-level register-transfer simulator of the cos^n shading datapath.
#[derive(Debug, Parser)]
#[command(name = "glint", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate a pipeline clock by clock; write results (CSV) and a waveform (VCD).
    Sim(sim::SimArgs),
    /// Validate a pipeline and list its elaborated components.
    Check(check::CheckArgs),
    /// List the built-in pipelines.
    List(check::ListArgs),
    /// Measure a pipeline's error over every input code; the paper's claims; plots.
    Accuracy(accuracy::AccuracyArgs),
    /// Write a pipeline for other tools: `glint export verilog`.
    Export(export::ExportArgs),
    /// Area, latency and timing by glint's cost model (and Yosys's, when installed).
    Report(report::ReportArgs),
    /// Check range, fixed points, monotonicity, overflow and accuracy over every input; the
    /// smallest widths that still meet the accuracy target.
    Stress(stress::StressArgs),
    /// Measure the kernel's speed on a pipeline against the reference and the bare arithmetic.
    Bench(bench::BenchArgs),
    /// Error against gates and run time over a design space and the reference methods.
    Sweep(sweep::SweepArgs),
    /// Render a scene through a shading pipeline to PNG, beside the exact image.
    Render(render::RenderArgs),
    /// Write the pipeline that constant inputs and narrower input ranges need: folded, pruned,
    /// checked against the general one.
    Specialize(specialize::SpecializeArgs),
    /// Combine the part files of a sharded run (`--shard K/N`) into the unsharded output.
    Merge(merge::MergeArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Sim(args) => sim::run(args),
        Command::Check(args) => check::run(args),
        Command::List(args) => check::list(args),
        Command::Accuracy(args) => accuracy::run(args),
        Command::Export(args) => export::run(args),
        Command::Report(args) => report::run(args),
        Command::Stress(args) => stress::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Render(args) => render::run(args),
        Command::Specialize(args) => specialize::run(args),
        Command::Merge(args) => merge::run(args),
    }
}

/// Prints a report as the single JSON object on stdout. It goes through a `serde_json::Value`,
/// whose objects keep their keys sorted, so the bytes do not depend on field order.
fn print_json(report: &impl serde::Serialize) -> Result<()> {
    let value = serde_json::to_value(report).expect("reports serialise");
    let mut text = serde_json::to_string_pretty(&value).expect("JSON values serialise");
    text.push('\n');
    print_text(&text)
}

/// Writes `text` on stdout. A reader that has closed the pipe (`glint … | head`) wants no more,
/// which ends the output quietly, as with other command-line tools; any other failure is an
/// error.
fn print_text(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(crate::error::Error::new(format!("writing the output: {e}")).in_file("stdout"))
        }
        _ => Ok(()),
    }
}

/// Formats rows as a left-aligned text table with a header row.
fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut widths: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for row in rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: Vec<&str>| {
        let mut s = String::new();
        for (i, (cell, w)) in cells.iter().zip(&widths).enumerate() {
            if i + 1 == cells.len() {
                s.push_str(cell);
            } else {
                s.push_str(&format!("{cell:<w$}  "));
            }
        }
        s.trim_end().to_string() + "\n"
    };
    let mut out = line(header.to_vec());
    out.push_str(&line(
        widths
            .iter()
            .map(|&w| "-".repeat(w))
            .collect::<Vec<_>>()
            .iter()
            .map(String::as_str)
            .collect(),
    ));
    for row in rows {
        out.push_str(&line(row.iter().map(String::as_str).collect()));
    }
    out
}
