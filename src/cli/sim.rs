//! `glint sim`: simulate a pipeline on a stimulus, write results and a waveform, summarise.

use super::{print_json, print_text, table};
use crate::builtin;
use crate::error::{Error, Result};
use crate::kernel::{self, Options, Program};
use crate::metrics::{NamedValues, Worst};
use crate::netlist::{self, Netlist};
use crate::output::atomic::AtomicFile;
use crate::output::offload::Offload;
use crate::output::window::Window;
use crate::output::{csv, gtkw, scope::WaveOptions, wave::WaveFormat};
use crate::sim::{self, NoTrace, Trace};
use crate::stimulus::{self, Stimulus};
use crate::streaming::{self, CsvRows, RandomRows, RowSource, StimulusRows, Totals};
use clap::Args;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Random rows simulated when no stimulus is given and the pipeline has no built-in sweep.
const DEFAULT_RANDOM_ROWS: usize = 1000;
/// Folder for waveforms when `--vcd` does not name a file.
const VCD_DIR: &str = "vcd_out";

/// Arguments of `glint sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Pipeline file, or the name of a built-in pipeline.
    #[arg(default_value = builtin::DEFAULT)]
    pub pipeline: String,
    /// Swap an instance's pipeline, e.g. `--instance cosn=fig2_onepct` (repeatable; nested
    /// instances by dotted name, `cosn.exp2=exp2_cubic`).
    #[arg(long = "instance", value_name = "NAME=PIPELINE")]
    pub instance: Vec<crate::netlist::InstanceSwap>,
    /// Stimulus CSV: a header naming the input ports (and optionally `valid`), one row per clock.
    #[arg(long, value_name = "FILE.csv", conflicts_with = "random")]
    pub stimulus: Option<PathBuf>,
    /// Drive N random rows, each input uniform over its range. With neither this nor
    /// --stimulus, a built-in sweep (for cos^n: the cosine across the highlight and fall-off
    /// for n = 1, 10, 100, 1000, with bubbles).
    #[arg(long, value_name = "N")]
    pub random: Option<usize>,
    /// Seed of the random stimulus.
    #[arg(long, default_value_t = 1, requires = "random")]
    pub seed: u64,
    /// Clamp stimulus values outside a port's range (and count them) instead of failing.
    #[arg(long)]
    pub clamp: bool,
    /// Round a stimulus value of an integer port (a format without fraction bits, such as n's
    /// u10.0) to its nearest code instead of failing: `2.5` runs as 3, and errors are measured
    /// against 3.
    #[arg(long)]
    pub round_inputs: bool,
    /// Write the results table here (CSV).
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Write the waveform here (default: vcd_out/<pipeline>.vcd); the extension chooses the
    /// format: `.vcd` (text) or `.fst` (GTKWave's compressed format).
    #[arg(long, value_name = "FILE.vcd|FILE.fst", conflicts_with = "no_vcd")]
    pub vcd: Option<PathBuf>,
    /// Write no waveform.
    #[arg(long)]
    pub no_vcd: bool,
    /// Keep only these variables in the waveform: comma-separated globs over dotted names below
    /// the top scope (`exp2.*`, `cos,n,spec`, `*.y`); a glob naming a component or instance keeps
    /// all its ports. No GTKWave save file is written for a filtered waveform.
    #[arg(long, value_name = "PATTERN", conflicts_with = "no_vcd")]
    pub vcd_signals: Option<String>,
    /// Dump the waveform from this cycle on (every cycle is still simulated).
    #[arg(long, value_name = "A", conflicts_with = "no_vcd")]
    pub from_cycle: Option<u64>,
    /// Dump the waveform up to this cycle, inclusive.
    #[arg(long, value_name = "B", conflicts_with = "no_vcd")]
    pub to_cycle: Option<u64>,
    /// Simulator: the compiled kernel (native code), the kernel's lane engine on one lane, or
    /// the reference simulator both are tested against.
    #[arg(long, value_enum, default_value_t = Backend::Kernel)]
    pub backend: Backend,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Which simulator `glint sim` uses; both give the same results, cycles and waveforms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The compiled kernel (`glint::kernel`), as native code where Cranelift can compile for
    /// this host.
    Kernel,
    /// The kernel's lane engine on one lane.
    Lanes,
    /// The reference simulator (`glint::sim`).
    Reference,
}

impl Backend {
    fn name(self) -> &'static str {
        match self {
            Backend::Kernel => "kernel",
            Backend::Lanes => "lanes",
            Backend::Reference => "reference",
        }
    }

    /// The kernel's options for this backend (the reference simulator has none).
    fn kernel_options(self) -> Options {
        match self {
            Backend::Lanes => Options {
                backend: kernel::Backend::Lanes,
                ..Options::default()
            },
            Backend::Kernel | Backend::Reference => Options::default(),
        }
    }
}

/// Runs `glint sim`.
pub fn run(args: SimArgs) -> Result<()> {
    let net = netlist::load_swapped(&args.pipeline, &args.instance)?;
    if let (Some(a), Some(b)) = (args.from_cycle, args.to_cycle) {
        if a > b {
            return Err(Error::new(format!(
                "--from-cycle {a} is after --to-cycle {b}: the window would be empty"
            )));
        }
    }
    // With no stimulus flag, the pipeline's built-in sweep (random rows if it has none).
    let showcase = match (&args.stimulus, args.random) {
        (None, None) => stimulus::showcase::showcase(&net),
        _ => None,
    };
    let stimulus_label = match (&args.stimulus, &showcase) {
        (Some(path), _) => path.display().to_string(),
        (None, Some((_, label))) => label.clone(),
        (None, None) => format!("random, seed {}", args.seed),
    };
    let showcase = showcase.map(|(s, _)| s);
    let rows = args.random.unwrap_or(DEFAULT_RANDOM_ROWS);
    // The reference simulator needs the whole stimulus: read (and checked) before any output.
    let in_memory = match (args.backend, showcase) {
        (Backend::Reference, Some(s)) => Some(s),
        (Backend::Reference, None) => Some(load_stimulus(&args, &net, rows)?),
        (Backend::Kernel | Backend::Lanes, s) => s,
    };
    // Open every output before simulating, so a bad path fails fast and nothing is half-written.
    let vcd_path = vcd_path(&args, &net)?;
    let wave_format = vcd_path.as_deref().map(WaveFormat::of_path).transpose()?;
    let mut vcd_file = vcd_path.as_deref().map(AtomicFile::create).transpose()?;
    let mut csv_file = args.out.as_deref().map(AtomicFile::create).transpose()?;
    let mut wave = match vcd_file.as_mut().zip(wave_format) {
        Some((file, format)) => {
            let name = file.path().display().to_string();
            let options = WaveOptions {
                signals: args.vcd_signals.clone(),
            };
            Some(format.trace(&mut *file, &net, &name, &options)?)
        }
        None => None,
    };
    // The waveform is written on a thread of its own while this one simulates.
    let signals = net.signals.len();
    let (totals, span) = std::thread::scope(|scope| -> Result<_> {
        let mut offload = wave.as_deref_mut().map(|t| Offload::new(scope, t, signals));
        let mut window = offload
            .as_mut()
            .map(|t| Window::new(t, &net, args.from_cycle.unwrap_or(0), args.to_cycle));
        let trace = window.as_mut().map(|t| t as &mut dyn Trace);
        let totals = match args.backend {
            Backend::Kernel | Backend::Lanes => {
                // Streamed: rows in chunks, results written as they come out.
                let bar = progress_bar(match (&args.stimulus, &in_memory) {
                    (_, Some(s)) => Some(s.rows.len() as u64),
                    (Some(_), None) => None,
                    (None, None) => Some(rows as u64),
                });
                let program = Program::new(&net);
                let csv_path = csv_file.as_ref().map(|f| f.path().to_path_buf());
                let csv_arg = csv_file
                    .as_mut()
                    .zip(csv_path.as_deref())
                    .map(|(f, p)| (f as &mut (dyn Write + Send), p));
                let mut source: Box<dyn RowSource + '_> = match (&args.stimulus, &in_memory) {
                    (_, Some(stimulus)) => Box::new(StimulusRows::new(stimulus)),
                    (Some(path), None) => {
                        let file = std::fs::File::open(path)
                            .map_err(|e| Error::io(path, "read the stimulus", e))?;
                        let reader = std::io::BufReader::with_capacity(1 << 16, file);
                        Box::new(CsvRows::open(
                            reader,
                            &path.display().to_string(),
                            &net,
                            csv_options(&args),
                        )?)
                    }
                    (None, None) => Box::new(RandomRows::new(&net, rows, args.seed)),
                };
                let totals = streaming::run(
                    &program,
                    &net,
                    source.as_mut(),
                    csv_arg,
                    trace,
                    bar.as_ref(),
                    args.backend.kernel_options(),
                )?;
                if let Some(bar) = bar {
                    bar.finish_and_clear();
                }
                totals
            }
            Backend::Reference => {
                // In memory, as the reference simulator needs the whole stimulus.
                let stimulus = in_memory.expect("loaded above");
                let bar = progress_bar(Some(stimulus.rows.len() as u64));
                let outcome = match trace {
                    Some(trace) => sim::run(&net, &stimulus, trace, bar.as_ref())?,
                    None => sim::run(&net, &stimulus, &mut NoTrace, bar.as_ref())?,
                };
                if let Some(bar) = bar {
                    bar.finish_and_clear();
                }
                if let Some(file) = csv_file.as_mut() {
                    let path = file.path().to_path_buf();
                    csv::write_results(file, &net, &stimulus, &outcome.results)
                        .and_then(|()| file.flush())
                        .map_err(|e| Error::io(&path, "write", e))?;
                }
                Totals::of_outcome(&net, &stimulus, &outcome)
            }
        };
        Ok((totals, window.map(|w| w.span())))
    })?;
    if let Some(file) = csv_file.take() {
        file.commit()?;
    }
    drop(wave);
    if let Some(file) = vcd_file.take() {
        file.commit()?;
        if args.vcd_signals.is_none() {
            let vcd = vcd_path.as_deref().expect("a waveform path");
            gtkw::write_files(&net, vcd, &span.expect("a traced run"))?;
        }
    }
    let summary = Summary {
        net: &net,
        stimulus_label,
        totals: &totals,
        vcd: vcd_path.as_deref(),
        csv: args.out.as_deref(),
        backend: args.backend,
    };
    let report = summary.report();
    if args.json {
        print_json(&report)?;
    } else {
        print_text(&report.text())?;
    }
    Ok(())
}

/// How the stimulus CSV treats values that do not fit their port.
fn csv_options(args: &SimArgs) -> stimulus::CsvOptions {
    stimulus::CsvOptions {
        clamp: args.clamp,
        round_inputs: args.round_inputs,
    }
}

/// The whole stimulus in memory (for the reference simulator), with the caps on its size.
fn load_stimulus(args: &SimArgs, net: &Netlist, rows: usize) -> Result<Stimulus> {
    match &args.stimulus {
        Some(path) => {
            let size = std::fs::metadata(path)
                .map_err(|e| Error::io(path, "read the stimulus", e))?
                .len();
            if size > stimulus::MAX_FILE_BYTES {
                return Err(Error::new(format!(
                    "the stimulus is {size} bytes; at most {} (1 GiB) are read: split it into \
                     several files",
                    stimulus::MAX_FILE_BYTES
                ))
                .in_file(path.display().to_string()));
            }
            let text = std::fs::read_to_string(path)
                .map_err(|e| Error::io(path, "read the stimulus", e))?;
            stimulus::parse_csv_with(&text, &path.display().to_string(), net, csv_options(args))
        }
        None => {
            stimulus::check_random_rows("--random", rows)?;
            Ok(stimulus::random(net, rows, args.seed))
        }
    }
}

fn vcd_path(args: &SimArgs, net: &Netlist) -> Result<Option<PathBuf>> {
    if args.no_vcd {
        return Ok(None);
    }
    if let Some(p) = &args.vcd {
        return Ok(Some(p.clone()));
    }
    let dir = Path::new(VCD_DIR);
    if !dir.exists() {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create the folder", e))?;
    }
    Ok(Some(dir.join(format!("{}.vcd", net.name))))
}

/// A progress bar for long runs (of `rows` rows, or a spinner when the count is unknown).
fn progress_bar(rows: Option<u64>) -> Option<indicatif::ProgressBar> {
    match rows {
        Some(rows) if rows >= 1 << 20 => {
            let bar = indicatif::ProgressBar::new(rows);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} simulating {bar:40} {pos}/{len} cycles {eta}",
                )
                .expect("valid template"),
            );
            Some(bar)
        }
        Some(_) => None,
        None => {
            let bar = indicatif::ProgressBar::new_spinner();
            bar.set_style(
                indicatif::ProgressStyle::with_template("{spinner} simulating {pos} cycles")
                    .expect("valid template"),
            );
            Some(bar)
        }
    }
}

/// `glint sim`'s report: what ran, how long it took and how far the results are from the
/// pipeline's exact function.
#[derive(Debug, Serialize)]
pub struct SimReport {
    /// The pipeline's name.
    pub pipeline: String,
    /// Where it was read from.
    pub file: String,
    /// The simulator: `kernel` or `reference`.
    pub backend: &'static str,
    /// The stimulus: its file, or `random, seed S`.
    pub stimulus: String,
    /// Stimulus rows.
    pub rows: usize,
    /// Rows with `valid` high.
    pub valid_rows: usize,
    /// Rows clamped into their port's range (`--clamp`).
    pub clamped_rows: usize,
    /// Clock cycles simulated.
    pub cycles: u64,
    /// Results seen at the output (`out_valid` high).
    pub results: usize,
    /// Longest measured latency in cycles, if there was a result.
    pub latency_cycles: Option<u64>,
    /// Shortest measured latency in cycles.
    pub latency_min_cycles: Option<u64>,
    /// Errors against the exact function, if the pipeline names one.
    pub error: Option<SimErrors>,
    /// Components that saturated, wrapped or read past their end.
    pub fits: Vec<MisfitRow>,
    /// The waveform written, if any.
    pub vcd: Option<String>,
    /// The results table written, if any.
    pub csv: Option<String>,
}

/// The errors of [`SimReport`].
#[derive(Debug, Serialize)]
pub struct SimErrors {
    /// The exact function, e.g. `cos^n`.
    pub function: String,
    /// Results measured.
    pub results: usize,
    /// Results whose exact value is ≥ 0.75.
    pub highlight_results: usize,
    /// Largest relative error where the exact value is ≥ 0.75.
    pub max_rel_err_highlight: f64,
    /// Largest relative error where the exact value is ≥ 1/16.
    pub max_rel_err_visible: f64,
    /// Largest absolute error.
    pub max_abs_err: f64,
    /// Mean absolute error.
    pub mean_abs_err: f64,
    /// The outputs are a shading pipeline's 8-bit codes, the errors in levels (text only).
    #[serde(skip)]
    pub shading: bool,
    /// Where the largest relative error ≥ 0.75 is (if any result is there).
    pub worst_highlight: Option<WorstResult>,
    /// Where the largest absolute error is (if any result).
    pub worst_abs: Option<WorstResult>,
}

/// One result: its error, the exact and simulated values and the inputs given.
#[derive(Debug, Serialize)]
pub struct WorstResult {
    /// The error (relative or absolute, as the field holding it says).
    pub error: f64,
    /// The exact function's value.
    pub exact: f64,
    /// The simulated output.
    pub approx: f64,
    /// The stimulus values, by input port.
    pub inputs: NamedValues,
}

/// How often one component saturated, wrapped or read past its end.
#[derive(Debug, Serialize)]
pub struct MisfitRow {
    /// The component.
    pub component: String,
    /// Results clamped to the format's range.
    pub saturated: u64,
    /// Results whose high bits were dropped.
    pub wrapped: u64,
    /// Selects or addresses past the last entry.
    pub unmapped: u64,
}

struct Summary<'a> {
    net: &'a Netlist,
    stimulus_label: String,
    totals: &'a Totals,
    vcd: Option<&'a Path>,
    csv: Option<&'a Path>,
    backend: Backend,
}

impl Summary<'_> {
    fn worst(&self, w: &Worst, reals: &[f64]) -> WorstResult {
        let names: Vec<String> = self.net.inputs.iter().map(|p| p.name.clone()).collect();
        WorstResult {
            error: w.error,
            exact: w.exact,
            approx: w.approx,
            inputs: NamedValues::new(&names, reals),
        }
    }

    fn report(&self) -> SimReport {
        let t = self.totals;
        let (lat_min, lat_max) = t.latency.unzip();
        let error = t
            .errors
            .as_ref()
            .zip(self.net.reference.as_ref())
            .map(|(e, r)| SimErrors {
                function: r.function.label().to_string(),
                results: e.count,
                highlight_results: e.highlight_count,
                max_rel_err_highlight: e.max_rel_highlight.error,
                max_rel_err_visible: e.max_rel_visible.error,
                max_abs_err: e.max_abs.error,
                mean_abs_err: e.mean_abs,
                shading: matches!(r.function, crate::reference::Function::Shade(_)),
                worst_highlight: (e.highlight_count > 0)
                    .then(|| self.worst(&e.max_rel_highlight, &t.worst_highlight_inputs)),
                worst_abs: (e.count > 0).then(|| self.worst(&e.max_abs, &t.worst_abs_inputs)),
            });
        SimReport {
            pipeline: self.net.name.clone(),
            file: self.net.file.clone(),
            backend: self.backend.name(),
            stimulus: self.stimulus_label.clone(),
            rows: t.rows,
            valid_rows: t.valid_rows,
            clamped_rows: t.clamped,
            cycles: t.cycles,
            results: t.results,
            latency_cycles: lat_max,
            latency_min_cycles: lat_min,
            error,
            fits: self
                .net
                .nodes
                .iter()
                .zip(&t.misfits)
                .filter(|(_, f)| **f != Default::default())
                .map(|(n, f)| MisfitRow {
                    component: n.name.clone(),
                    saturated: f.saturated,
                    wrapped: f.wrapped,
                    unmapped: f.unmapped,
                })
                .collect(),
            vcd: self.vcd.map(|p| p.display().to_string()),
            csv: self.csv.map(|p| p.display().to_string()),
        }
    }
}

impl SimReport {
    /// The report as text: a two-column table.
    pub fn text(&self) -> String {
        let mut rows: Vec<Vec<String>> = Vec::new();
        let mut row = |k: &str, v: String| rows.push(vec![k.to_string(), v]);
        row("pipeline", format!("{} ({})", self.pipeline, self.file));
        let clamped = if self.clamped_rows > 0 {
            format!(", {} clamped", self.clamped_rows)
        } else {
            String::new()
        };
        row(
            "stimulus",
            format!(
                "{} rows, {} valid ({}){clamped}",
                self.rows, self.valid_rows, self.stimulus
            ),
        );
        row("cycles", self.cycles.to_string());
        row("results", self.results.to_string());
        row(
            "latency",
            match (self.latency_min_cycles, self.latency_cycles) {
                (Some(a), Some(b)) if a == b => format!("{a} cycles (measured on every result)"),
                (Some(a), Some(b)) => format!("{a}..{b} cycles"),
                _ => "no results".into(),
            },
        );
        if let Some(e) = &self.error {
            let label = &e.function;
            // A shading pipeline's outputs are 8-bit codes: its errors are in levels, and a
            // relative error of a code says nothing.
            if let Some(w) = e.worst_highlight.as_ref().filter(|_| !e.shading) {
                row(
                    &format!("max rel err, {label} >= 0.75"),
                    format!(
                        "{:.3} % at {} ({} rows)",
                        100.0 * w.error,
                        w.inputs,
                        e.highlight_results
                    ),
                );
            }
            if let Some(w) = &e.worst_abs {
                let unit = if e.shading { " (8-bit levels)" } else { "" };
                row(
                    &format!("max abs err vs {label}{unit}"),
                    format!(
                        "{:.5} at {} (exact {:.5}, got {:.5})",
                        w.error, w.inputs, w.exact, w.approx
                    ),
                );
                row(
                    &format!("mean abs err vs {label}"),
                    format!("{:.6}", e.mean_abs_err),
                );
            }
        }
        for f in &self.fits {
            row(
                &f.component,
                format!(
                    "{} saturated, {} wrapped, {} unmapped",
                    f.saturated, f.wrapped, f.unmapped
                ),
            );
        }
        if let Some(p) = &self.vcd {
            row("waveform", p.clone());
        }
        if let Some(p) = &self.csv {
            row("results table", p.clone());
        }
        table(&["glint sim", ""], &rows)
    }
}
