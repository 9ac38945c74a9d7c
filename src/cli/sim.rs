//! `glint sim`: simulate a pipeline on a stimulus, write results and a waveform, summarise.

use super::{print_json, table};
use crate::builtin;
use crate::error::{Error, Result};
use crate::kernel::{Options, Program};
use crate::metrics::{ErrorStats, Worst};
use crate::netlist::{self, Netlist};
use crate::output::atomic::{self, AtomicFile};
use crate::output::{
    csv, gtkw,
    vcd::{VcdOptions, VcdTrace},
};
use crate::sim::{self, NoTrace, Outcome, Trace};
use crate::stimulus::{self, Stimulus};
use clap::Args;
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Rows simulated when no stimulus is given.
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
    /// Drive N random rows, each input uniform over its range (the default, with N = 1000).
    #[arg(long, value_name = "N")]
    pub random: Option<usize>,
    /// Seed of the random stimulus.
    #[arg(long, default_value_t = 1, requires = "random")]
    pub seed: u64,
    /// Clamp stimulus values outside a port's range (and count them) instead of failing.
    #[arg(long)]
    pub clamp: bool,
    /// Write the results table here (CSV).
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Write the waveform here (default: vcd_out/<pipeline>.vcd).
    #[arg(long, value_name = "FILE.vcd", conflicts_with = "no_vcd")]
    pub vcd: Option<PathBuf>,
    /// Write no waveform.
    #[arg(long)]
    pub no_vcd: bool,
    /// Keep only these variables in the waveform: comma-separated globs over dotted names below
    /// the top scope (`exp2.*`, `cos,n,spec`, `*.y`); a glob naming a component or instance keeps
    /// all its ports. No GTKWave save file is written for a filtered waveform.
    #[arg(long, value_name = "PATTERN", conflicts_with = "no_vcd")]
    pub vcd_signals: Option<String>,
    /// Simulator: the compiled kernel, or the reference simulator it is tested against.
    #[arg(long, value_enum, default_value_t = Backend::Kernel)]
    pub backend: Backend,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Which simulator `glint sim` uses; both give the same results, cycles and waveforms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The compiled kernel (`glint::kernel`).
    Kernel,
    /// The reference simulator (`glint::sim`).
    Reference,
}

impl Backend {
    fn name(self) -> &'static str {
        match self {
            Backend::Kernel => "kernel",
            Backend::Reference => "reference",
        }
    }

    fn run(
        self,
        net: &Netlist,
        stimulus: &Stimulus,
        trace: Option<&mut dyn Trace>,
        bar: Option<&indicatif::ProgressBar>,
    ) -> Result<Outcome> {
        match (self, trace) {
            (Backend::Kernel, trace) => {
                Program::new(net).run(stimulus, trace, bar, Options::default())
            }
            (Backend::Reference, Some(trace)) => sim::run(net, stimulus, trace, bar),
            (Backend::Reference, None) => sim::run(net, stimulus, &mut NoTrace, bar),
        }
    }
}

/// Runs `glint sim`.
pub fn run(args: SimArgs) -> Result<()> {
    let net = netlist::load_swapped(&args.pipeline, &args.instance)?;
    let (stimulus, stimulus_label) = match &args.stimulus {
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
            let s = stimulus::parse_csv(&text, &path.display().to_string(), &net, args.clamp)?;
            (s, path.display().to_string())
        }
        None => {
            let rows = args.random.unwrap_or(DEFAULT_RANDOM_ROWS);
            stimulus::check_random_rows("--random", rows)?;
            (
                stimulus::random(&net, rows, args.seed),
                format!("random, seed {}", args.seed),
            )
        }
    };
    // Open every output before simulating, so a bad path fails fast and nothing is half-written.
    let vcd_path = vcd_path(&args, &net)?;
    let mut vcd_file = vcd_path.as_deref().map(AtomicFile::create).transpose()?;
    let mut csv_file = args.out.as_deref().map(AtomicFile::create).transpose()?;

    let bar = progress_bar(stimulus.rows.len() as u64);
    let outcome = match vcd_file.as_mut() {
        Some(file) => {
            let name = file.path().display().to_string();
            let options = VcdOptions {
                signals: args.vcd_signals.clone(),
            };
            let mut trace = VcdTrace::with_options(&mut *file, &net, &name, &options)?;
            args.backend
                .run(&net, &stimulus, Some(&mut trace), bar.as_ref())?
        }
        None => args.backend.run(&net, &stimulus, None, bar.as_ref())?,
    };
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    if let Some(mut file) = csv_file.take() {
        let path = file.path().to_path_buf();
        csv::write_results(&mut file, &net, &stimulus, &outcome.results)
            .map_err(|e| Error::io(&path, "write", e))?;
        file.flush().map_err(|e| Error::io(&path, "write", e))?;
        file.commit()?;
    }
    if let Some(file) = vcd_file.take() {
        file.commit()?;
        if args.vcd_signals.is_none() {
            let vcd = vcd_path.as_deref().expect("a waveform path");
            let mut view = Vec::new();
            gtkw::write_view(&mut view, &net, &vcd.display().to_string())
                .expect("writing to memory");
            atomic::write(&view_path(vcd), &view)?;
        }
    }
    let errors = measure(&net, &stimulus, &outcome);
    let summary = Summary {
        net: &net,
        stimulus: &stimulus,
        stimulus_label,
        outcome: &outcome,
        errors,
        vcd: vcd_path.as_deref(),
        csv: args.out.as_deref(),
        backend: args.backend,
    };
    if args.json {
        print_json(&summary.json());
    } else {
        print!("{}", summary.text());
    }
    Ok(())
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

/// The GTKWave save file written beside a waveform.
fn view_path(vcd: &Path) -> PathBuf {
    vcd.with_extension("gtkw")
}

fn progress_bar(rows: u64) -> Option<indicatif::ProgressBar> {
    (rows >= 1 << 20).then(|| {
        let bar = indicatif::ProgressBar::new(rows);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} simulating {bar:40} {pos}/{len} cycles {eta}",
            )
            .expect("valid template"),
        );
        bar
    })
}

/// Errors of every result against the pipeline's exact function.
pub fn measure(net: &Netlist, stimulus: &Stimulus, outcome: &Outcome) -> Option<ErrorStats> {
    let reference = net.reference.as_ref()?;
    let mut stats = ErrorStats::default();
    for result in &outcome.results {
        let row = &stimulus.rows[result.row];
        let args: Vec<f64> = reference.args.iter().map(|&a| row.reals[a]).collect();
        // Every output the reference covers (a shading pipeline's r, g, b) is one measurement.
        for (k, &o) in reference.outs.iter().enumerate() {
            let exact = reference.function.eval_output(&args, k);
            stats.add(
                result.row,
                exact,
                net.outputs[o].format.real_of(result.outputs[o]),
            );
        }
    }
    Some(stats)
}

struct Summary<'a> {
    net: &'a Netlist,
    stimulus: &'a Stimulus,
    stimulus_label: String,
    outcome: &'a Outcome,
    errors: Option<ErrorStats>,
    vcd: Option<&'a Path>,
    csv: Option<&'a Path>,
    backend: Backend,
}

impl Summary<'_> {
    fn inputs_of(&self, row: usize) -> String {
        let r = &self.stimulus.rows[row];
        self.net
            .inputs
            .iter()
            .zip(&r.reals)
            .map(|(p, v)| format!("{}={v}", p.name))
            .collect::<Vec<_>>()
            .join(" ")
    }

    fn worst_json(&self, w: &Worst) -> serde_json::Value {
        json!({
            "error": w.error,
            "exact": w.exact,
            "approx": w.approx,
            "inputs": self.net.inputs.iter().zip(&self.stimulus.rows[w.row].reals).map(|(p, v)| (p.name.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        })
    }

    fn fits(&self) -> Vec<(String, crate::sim::FitCounts)> {
        self.net
            .nodes
            .iter()
            .zip(&self.outcome.fits)
            .filter(|(_, f)| **f != Default::default())
            .map(|(n, f)| (n.name.clone(), *f))
            .collect()
    }

    fn json(&self) -> serde_json::Value {
        let (lat_min, lat_max) = self.outcome.latency().unzip();
        let errors = self.errors.as_ref().zip(self.net.reference.as_ref()).map(|(e, r)| {
            json!({
                "function": r.function.label(),
                "results": e.count,
                "highlight_results": e.highlight_count,
                "max_rel_err_highlight": e.max_rel_highlight.error,
                "max_rel_err_visible": e.max_rel_visible.error,
                "max_abs_err": e.max_abs.error,
                "mean_abs_err": e.mean_abs,
                "worst_highlight": (e.highlight_count > 0).then(|| self.worst_json(&e.max_rel_highlight)),
                "worst_abs": (e.count > 0).then(|| self.worst_json(&e.max_abs)),
            })
        });
        json!({
            "pipeline": self.net.name,
            "file": self.net.file,
            "backend": self.backend.name(),
            "stimulus": self.stimulus_label,
            "rows": self.stimulus.rows.len(),
            "valid_rows": self.stimulus.valid_rows(),
            "clamped_rows": self.stimulus.clamped,
            "cycles": self.outcome.cycles,
            "results": self.outcome.results.len(),
            "latency_cycles": lat_max,
            "latency_min_cycles": lat_min,
            "error": errors,
            "fits": self.fits().iter().map(|(n, f)| json!({"component": n, "saturated": f.saturated, "wrapped": f.wrapped, "unmapped": f.unmapped})).collect::<Vec<_>>(),
            "vcd": self.vcd.map(|p| p.display().to_string()),
            "csv": self.csv.map(|p| p.display().to_string()),
        })
    }

    fn text(&self) -> String {
        let mut rows: Vec<Vec<String>> = Vec::new();
        let mut row = |k: &str, v: String| rows.push(vec![k.to_string(), v]);
        row("pipeline", format!("{} ({})", self.net.name, self.net.file));
        let clamped = if self.stimulus.clamped > 0 {
            format!(", {} clamped", self.stimulus.clamped)
        } else {
            String::new()
        };
        row(
            "stimulus",
            format!(
                "{} rows, {} valid ({}){clamped}",
                self.stimulus.rows.len(),
                self.stimulus.valid_rows(),
                self.stimulus_label
            ),
        );
        row("cycles", self.outcome.cycles.to_string());
        row("results", self.outcome.results.len().to_string());
        row(
            "latency",
            match self.outcome.latency() {
                Some((a, b)) if a == b => format!("{a} cycles (measured on every result)"),
                Some((a, b)) => format!("{a}..{b} cycles"),
                None => "no results".into(),
            },
        );
        if let (Some(e), Some(r)) = (&self.errors, &self.net.reference) {
            let label = r.function.label();
            // A shading pipeline's outputs are 8-bit codes: its errors are in levels, and a
            // relative error of a code says nothing.
            let shading = matches!(r.function, crate::reference::Function::Shade(_));
            if e.highlight_count > 0 && !shading {
                let w = &e.max_rel_highlight;
                row(
                    &format!("max rel err, {label} >= 0.75"),
                    format!(
                        "{:.3} % at {} ({} rows)",
                        100.0 * w.error,
                        self.inputs_of(w.row),
                        e.highlight_count
                    ),
                );
            }
            if e.count > 0 {
                let w = &e.max_abs;
                let unit = if shading { " (8-bit levels)" } else { "" };
                row(
                    &format!("max abs err vs {label}{unit}"),
                    format!(
                        "{:.5} at {} (exact {:.5}, got {:.5})",
                        w.error,
                        self.inputs_of(w.row),
                        w.exact,
                        w.approx
                    ),
                );
                row(
                    &format!("mean abs err vs {label}"),
                    format!("{:.6}", e.mean_abs),
                );
            }
        }
        for (name, f) in self.fits() {
            row(
                &name,
                format!(
                    "{} saturated, {} wrapped, {} unmapped",
                    f.saturated, f.wrapped, f.unmapped
                ),
            );
        }
        if let Some(p) = self.vcd {
            row("waveform", p.display().to_string());
        }
        if let Some(p) = self.csv {
            row("results table", p.display().to_string());
        }
        table(&["glint sim", ""], &rows)
    }
}
