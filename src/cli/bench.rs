//! `glint bench`: the kernel's speeds on one pipeline, against the reference simulator and the
//! bare arithmetic, measured in the same run.

use super::{print_json, print_text, table};
use crate::bench::{self, verilator, Baseline, Plan, Rate, Report};
use crate::builtin;
use crate::error::{Error, Result};
use crate::export::verilog::RomStyle;
use crate::kernel::Backend;
use crate::netlist;
use clap::Args;
use serde::Serialize;

/// Arguments of `glint bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Pipeline file, or the name of a built-in pipeline (default: fig2_cosn; with --scene,
    /// shade_blinn).
    pub pipeline: Option<String>,
    /// Measure a render of this scene (a file or a built-in scene) instead: the simulation
    /// with every skip against `--no-skip` (and each cache of identical rows), `--reps` times
    /// each, alternately.
    #[arg(long, value_name = "SCENE", conflicts_with_all = ["rows", "verilator", "backend"])]
    pub scene: Option<String>,
    /// Swap an instance's pipeline, e.g. `--instance cosn=fig2_onepct` (repeatable; nested
    /// instances by dotted name, `cosn.exp2=exp2_cubic`).
    #[arg(long = "instance", value_name = "NAME=PIPELINE")]
    pub instance: Vec<crate::netlist::InstanceSwap>,
    /// Random rows per measurement (the reference simulator and the VCD run use a tenth).
    #[arg(long, value_name = "N", default_value_t = 2_000_000)]
    pub rows: usize,
    /// Timed rounds of every measurement in turn; medians are reported.
    #[arg(long, value_name = "R", default_value_t = 5)]
    pub reps: usize,
    /// Seed of the random stimulus.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also verilate glint's exported Verilog of the pipeline (without and with `--trace`),
    /// check its results equal the kernel's and time it on the same stimulus (needs
    /// `verilator` on PATH; the two builds take about a minute).
    #[arg(long)]
    pub verilator: bool,
    /// How the Verilog given to Verilator writes ROMs: `array` (an initialised memory array,
    /// read as a table) or `case` (`glint export verilog`'s default, a case statement).
    #[arg(long, value_enum, default_value_t = Roms::Array, requires = "verilator")]
    pub verilator_roms: Roms,
    /// What runs the one-lane measurements: `native` (code compiled by Cranelift; the lane
    /// engine where the host has no Cranelift backend) or `lanes` (the lane engine on one lane).
    #[arg(long, value_enum, default_value_t = SingleBackend::Native)]
    pub backend: SingleBackend,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// What runs a single stream in `glint bench`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SingleBackend {
    /// Native code compiled by Cranelift.
    Native,
    /// The lane engine on one lane.
    Lanes,
}

impl SingleBackend {
    fn kernel(self) -> Backend {
        match self {
            SingleBackend::Native => Backend::Native,
            SingleBackend::Lanes => Backend::Lanes,
        }
    }
}

/// ROM style of the Verilog Verilator is given.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Roms {
    /// Initialised memory arrays read by index.
    Array,
    /// Functions with case statements.
    Case,
}

impl Roms {
    fn style(self) -> RomStyle {
        match self {
            Roms::Array => RomStyle::Array,
            Roms::Case => RomStyle::Case,
        }
    }
}

/// Runs `glint bench`.
pub fn run(args: BenchArgs) -> Result<()> {
    if args.rows < 10 || args.reps == 0 {
        return Err(Error::new(
            "--rows must be at least 10 and --reps at least 1",
        ));
    }
    if let Some(scene) = &args.scene {
        return run_scene(&args, scene);
    }
    crate::stimulus::check_random_rows("--rows", args.rows)?;
    let pipeline = args.pipeline.as_deref().unwrap_or(builtin::DEFAULT);
    let net = netlist::load_swapped(pipeline, &args.instance)?;
    let plan = Plan {
        rows: args.rows,
        reps: args.reps,
        seed: args.seed,
        backend: args.backend.kernel(),
    };
    // Built before anything is timed, so that the builds do not share the cores with it.
    let models = if args.verilator {
        let path = verilator::find().ok_or_else(|| {
            Error::new("--verilator: `verilator` is not on PATH (Verilator 5 builds the model)")
        })?;
        let spinner = indicatif::ProgressBar::new_spinner()
            .with_message(format!("verilating {} (two builds)", net.name));
        spinner.enable_steady_tick(std::time::Duration::from_millis(200));
        let models = verilator::Bench::build(&path, &net, args.verilator_roms.style());
        spinner.finish_and_clear();
        Some(models?)
    } else {
        None
    };
    let report = bench::run(&net, plan, models.as_ref())?;
    let output = BenchOutput::of(&report);
    if args.json {
        print_json(&output)?;
    } else {
        print_text(&text(&output))?;
    }
    Ok(())
}

/// `glint bench --scene`.
fn run_scene(args: &BenchArgs, scene: &str) -> Result<()> {
    let pipeline = args
        .pipeline
        .as_deref()
        .unwrap_or(super::render::DEFAULT_PIPELINE);
    let net = netlist::load_swapped(pipeline, &args.instance)?;
    let scene = crate::scene::load(scene)?;
    let report = bench::scene::run(&net, &scene, args.reps)?;
    if args.json {
        print_json(&serde_json::to_value(&report).expect("a report serialises"))?;
        return Ok(());
    }
    let rows: Vec<Vec<String>> = report
        .ways
        .iter()
        .map(|w| {
            vec![
                w.name.to_string(),
                format!("{:.4} s", w.simulate_seconds.median),
                format!(
                    "{:.2}×",
                    report.no_skip_simulate_seconds / w.simulate_seconds.median.max(1e-12)
                ),
                w.cycles.to_string(),
                w.ops_evaluated.to_string(),
                w.pixels_reused.to_string(),
            ]
        })
        .collect();
    print_text(&format!(
        "glint bench --scene {}: {} ({} × {}, {} covered, {} background), median of {} runs, \
         front end {:.4} s{}\n\n{}",
        report.scene,
        report.pipeline,
        report.width,
        report.height,
        report.covered_pixels,
        report.pixels_background,
        report.reps,
        report.front_end_seconds.median,
        report
            .reuse_refused
            .as_ref()
            .map(|why| format!("; no reuse: {why}"))
            .unwrap_or_default(),
        table(
            &[
                "way",
                "simulation",
                "vs no_skip",
                "cycles",
                "ops evaluated",
                "reused"
            ],
            &rows
        )
    ))
}

/// The fastest way to the same bits without simulating: the hand-written function where the
/// pipeline has one, else the functional evaluator; its rates on every thread and on one.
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

/// What `glint bench` prints: this struct is the JSON object, and the text renders it.
/// Rates are medians per second; [`Measurements`] holds every repetition.
#[derive(Debug, Serialize)]
struct BenchOutput<'a> {
    pipeline: &'a str,
    rows: usize,
    reps: usize,
    threads: usize,
    lanes: usize,
    backend: Backend,
    jit_compile_ms: Option<f64>,
    cycles_per_s: f64,
    end_to_end_rows_per_s: f64,
    end_to_end_csv_rows_per_s: f64,
    batch_results_per_s: f64,
    batch_results_per_s_one_thread: f64,
    lane_results_per_s: f64,
    lane_results_per_s_one_thread: f64,
    vcd_cycles_per_s: f64,
    vcd_bytes_per_cycle: f64,
    vcd_registers_cycles_per_s: f64,
    vcd_registers_bytes_per_cycle: f64,
    fst_cycles_per_s: f64,
    fst_bytes_per_cycle: f64,
    vcd_file_cycles_per_s: f64,
    fst_file_cycles_per_s: f64,
    functional_results_per_s: Option<f64>,
    functional_results_per_s_one_thread: Option<f64>,
    plain_results_per_s: Option<f64>,
    plain_results_per_s_one_thread: Option<f64>,
    reference_cycles_per_s: f64,
    verilator_cycles_per_s: Option<f64>,
    verilator_vcd_cycles_per_s: Option<f64>,
    verilator_vcd_bytes_per_cycle: Option<f64>,
    verilator: Option<VerilatorOutput<'a>>,
    baselines: &'a [Baseline],
    ratios: Ratios,
    measurements: Measurements<'a>,
}

/// Verilator's figures in [`BenchOutput`].
#[derive(Debug, Serialize)]
struct VerilatorOutput<'a> {
    version: &'a str,
    flags: &'a str,
    roms: &'static str,
    results_compared: usize,
    cycles_per_s: &'a Rate,
    vcd_cycles_per_s: &'a Rate,
    vcd_bytes_per_cycle: f64,
}

/// Speeds and sizes against one another (`None` where the other side was not measured): a
/// speed's ratio is the median of its rounds' ratios ([`Rate::paired`]).
#[derive(Debug, Serialize)]
struct Ratios {
    single_lane_vs_reference: f64,
    end_to_end_vs_single_lane: f64,
    lanes_vs_single_lane: f64,
    vcd_vs_no_vcd: f64,
    fst_vs_vcd: f64,
    fst_bytes_vs_vcd: f64,
    /// Written to files.
    fst_file_vs_vcd_file: f64,
    lanes_vs_ceiling: Option<f64>,
    lanes_vs_ceiling_one_thread: Option<f64>,
    /// Many streams each in native code, every thread, against the plain function's.
    batch_vs_ceiling: Option<f64>,
    /// The same on one thread.
    batch_vs_ceiling_one_thread: Option<f64>,
    /// Which ceiling: the hand-written function or the functional evaluator.
    ceiling: Option<&'static str>,
    single_lane_vs_verilator: Option<f64>,
    lanes_vs_verilator: Option<f64>,
    lanes_one_thread_vs_verilator: Option<f64>,
    vcd_vs_verilator_vcd: Option<f64>,
    vcd_bytes_vs_verilator: Option<f64>,
    vcd_registers_vs_verilator_vcd: Option<f64>,
    vcd_registers_bytes_vs_verilator: Option<f64>,
}

/// Every rate of [`BenchOutput`] with its repetitions.
#[derive(Debug, Serialize)]
struct Measurements<'a> {
    cycles_per_s: &'a Rate,
    end_to_end_rows_per_s: &'a Rate,
    end_to_end_csv_rows_per_s: &'a Rate,
    batch_results_per_s: &'a Rate,
    batch_results_per_s_one_thread: &'a Rate,
    lane_results_per_s: &'a Rate,
    lane_results_per_s_one_thread: &'a Rate,
    vcd_cycles_per_s: &'a Rate,
    vcd_registers_cycles_per_s: &'a Rate,
    fst_cycles_per_s: &'a Rate,
    vcd_file_cycles_per_s: &'a Rate,
    fst_file_cycles_per_s: &'a Rate,
    functional_results_per_s: Option<&'a Rate>,
    plain_results_per_s: Option<&'a Rate>,
}

impl<'a> BenchOutput<'a> {
    fn of(r: &'a Report) -> BenchOutput<'a> {
        let opt = |r: &Option<Rate>| r.as_ref().map(|r| r.median);
        let v = r.verilator.as_ref();
        let ceiling = ceiling(r);
        let reference = &r.baselines[0].cycles_per_s;
        let ratios = Ratios {
            single_lane_vs_reference: r.cycles_per_s.paired(reference),
            end_to_end_vs_single_lane: r.end_to_end_rows_per_s.paired(&r.cycles_per_s),
            lanes_vs_single_lane: r.lane_results_per_s.paired(&r.cycles_per_s),
            vcd_vs_no_vcd: r.vcd_cycles_per_s.paired(&r.cycles_per_s),
            fst_vs_vcd: r.fst_cycles_per_s.paired(&r.vcd_cycles_per_s),
            fst_bytes_vs_vcd: r.fst_bytes_per_cycle / r.vcd_bytes_per_cycle,
            fst_file_vs_vcd_file: r.fst_file_cycles_per_s.paired(&r.vcd_file_cycles_per_s),
            lanes_vs_ceiling: ceiling.map(|c| r.lane_results_per_s.paired(c.1)),
            lanes_vs_ceiling_one_thread: ceiling
                .map(|c| r.lane_results_per_s_one_thread.paired(c.2)),
            batch_vs_ceiling: ceiling.map(|c| r.batch_results_per_s.paired(c.1)),
            batch_vs_ceiling_one_thread: ceiling
                .map(|c| r.batch_results_per_s_one_thread.paired(c.2)),
            ceiling: ceiling.map(|c| c.0),
            single_lane_vs_verilator: v.map(|v| r.cycles_per_s.paired(&v.cycles_per_s)),
            lanes_vs_verilator: v.map(|v| r.lane_results_per_s.paired(&v.cycles_per_s)),
            lanes_one_thread_vs_verilator: v
                .map(|v| r.lane_results_per_s_one_thread.paired(&v.cycles_per_s)),
            vcd_vs_verilator_vcd: v.map(|v| r.vcd_cycles_per_s.paired(&v.vcd_cycles_per_s)),
            vcd_bytes_vs_verilator: v.map(|v| r.vcd_bytes_per_cycle / v.vcd_bytes_per_cycle),
            vcd_registers_vs_verilator_vcd: v
                .map(|v| r.vcd_registers_cycles_per_s.paired(&v.vcd_cycles_per_s)),
            vcd_registers_bytes_vs_verilator: v
                .map(|v| r.vcd_registers_bytes_per_cycle / v.vcd_bytes_per_cycle),
        };
        BenchOutput {
            pipeline: &r.pipeline,
            rows: r.rows,
            reps: r.reps,
            threads: r.threads,
            lanes: r.lanes,
            backend: r.backend,
            jit_compile_ms: r.jit_compile_ms,
            cycles_per_s: r.cycles_per_s.median,
            end_to_end_rows_per_s: r.end_to_end_rows_per_s.median,
            end_to_end_csv_rows_per_s: r.end_to_end_csv_rows_per_s.median,
            batch_results_per_s: r.batch_results_per_s.median,
            batch_results_per_s_one_thread: r.batch_results_per_s_one_thread.median,
            lane_results_per_s: r.lane_results_per_s.median,
            lane_results_per_s_one_thread: r.lane_results_per_s_one_thread.median,
            vcd_cycles_per_s: r.vcd_cycles_per_s.median,
            vcd_bytes_per_cycle: r.vcd_bytes_per_cycle,
            vcd_registers_cycles_per_s: r.vcd_registers_cycles_per_s.median,
            vcd_registers_bytes_per_cycle: r.vcd_registers_bytes_per_cycle,
            fst_cycles_per_s: r.fst_cycles_per_s.median,
            fst_bytes_per_cycle: r.fst_bytes_per_cycle,
            vcd_file_cycles_per_s: r.vcd_file_cycles_per_s.median,
            fst_file_cycles_per_s: r.fst_file_cycles_per_s.median,
            functional_results_per_s: opt(&r.functional_results_per_s),
            functional_results_per_s_one_thread: opt(&r.functional_results_per_s_one_thread),
            plain_results_per_s: opt(&r.plain_results_per_s),
            plain_results_per_s_one_thread: opt(&r.plain_results_per_s_one_thread),
            reference_cycles_per_s: reference.median,
            verilator_cycles_per_s: v.map(|v| v.cycles_per_s.median),
            verilator_vcd_cycles_per_s: v.map(|v| v.vcd_cycles_per_s.median),
            verilator_vcd_bytes_per_cycle: v.map(|v| v.vcd_bytes_per_cycle),
            verilator: v.map(|v| VerilatorOutput {
                version: &v.version,
                flags: &v.flags,
                roms: rom_style_name(v.roms),
                results_compared: v.results_compared,
                cycles_per_s: &v.cycles_per_s,
                vcd_cycles_per_s: &v.vcd_cycles_per_s,
                vcd_bytes_per_cycle: v.vcd_bytes_per_cycle,
            }),
            baselines: &r.baselines,
            ratios,
            measurements: Measurements {
                cycles_per_s: &r.cycles_per_s,
                end_to_end_rows_per_s: &r.end_to_end_rows_per_s,
                end_to_end_csv_rows_per_s: &r.end_to_end_csv_rows_per_s,
                batch_results_per_s: &r.batch_results_per_s,
                batch_results_per_s_one_thread: &r.batch_results_per_s_one_thread,
                lane_results_per_s: &r.lane_results_per_s,
                lane_results_per_s_one_thread: &r.lane_results_per_s_one_thread,
                vcd_cycles_per_s: &r.vcd_cycles_per_s,
                vcd_registers_cycles_per_s: &r.vcd_registers_cycles_per_s,
                fst_cycles_per_s: &r.fst_cycles_per_s,
                vcd_file_cycles_per_s: &r.vcd_file_cycles_per_s,
                fst_file_cycles_per_s: &r.fst_file_cycles_per_s,
                functional_results_per_s: r.functional_results_per_s.as_ref(),
                plain_results_per_s: r.plain_results_per_s.as_ref(),
            },
        }
    }
}

fn backend_name(b: Backend) -> &'static str {
    match b {
        Backend::Native => "native code",
        Backend::Lanes => "lane engine",
    }
}

fn rom_style_name(style: RomStyle) -> &'static str {
    match style {
        RomStyle::Array => "arrays",
        RomStyle::Case => "case statements",
    }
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

fn text(r: &BenchOutput) -> String {
    let reference = r.reference_cycles_per_s;
    let ratios = &r.ratios;
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut row = |what: String, rate: String, note: String| rows.push(vec![what, rate, note]);
    row(
        "reference simulator, one thread".into(),
        format!("{}cycles/s", si(reference)),
        String::new(),
    );
    row(
        format!("kernel, one lane ({})", backend_name(r.backend)),
        format!("{}cycles/s", si(r.cycles_per_s)),
        format!(
            "{:.1}× the reference{}",
            ratios.single_lane_vs_reference,
            r.jit_compile_ms
                .map(|ms| format!(", compiled in {ms:.1} ms"))
                .unwrap_or_default()
        ),
    );
    row(
        "glint sim --random N --no-vcd, end to end".into(),
        format!("{}rows/s", si(r.end_to_end_rows_per_s)),
        format!(
            "{:.2} of the kernel on one lane",
            ratios.end_to_end_vs_single_lane
        ),
    );
    row(
        "the same with --out (results CSV)".into(),
        format!("{}rows/s", si(r.end_to_end_csv_rows_per_s)),
        String::new(),
    );
    let vs_ceiling = |ratio: f64| format!("{ratio:.2} of the ceiling");
    if r.backend == Backend::Native {
        row(
            "kernel, native code per stream, one thread".into(),
            format!("{}results/s", si(r.batch_results_per_s_one_thread)),
            ratios
                .batch_vs_ceiling_one_thread
                .map(vs_ceiling)
                .unwrap_or_default(),
        );
        row(
            format!("kernel, native code per stream, {} threads", r.threads),
            format!("{}results/s", si(r.batch_results_per_s)),
            ratios.batch_vs_ceiling.map(vs_ceiling).unwrap_or_default(),
        );
    }
    row(
        format!("kernel, {} lanes, one thread", r.lanes),
        format!("{}results/s", si(r.lane_results_per_s_one_thread)),
        ratios
            .lanes_vs_ceiling_one_thread
            .map(vs_ceiling)
            .unwrap_or_default(),
    );
    row(
        format!("kernel, {} lanes, {} threads", r.lanes, r.threads),
        format!("{}results/s", si(r.lane_results_per_s)),
        format!(
            "{:.1}× one lane{}",
            ratios.lanes_vs_single_lane,
            ratios
                .lanes_vs_ceiling
                .map(|c| format!(", {}", vs_ceiling(c)))
                .unwrap_or_default()
        ),
    );
    row(
        "kernel, one lane, VCD of every signal".into(),
        format!("{}cycles/s", si(r.vcd_cycles_per_s)),
        format!(
            "{:.0} bytes/cycle, {:.2} of VCD off",
            r.vcd_bytes_per_cycle, ratios.vcd_vs_no_vcd
        ),
    );
    row(
        "kernel, one lane, VCD of ports and registers".into(),
        format!("{}cycles/s", si(r.vcd_registers_cycles_per_s)),
        format!(
            "{:.0} bytes/cycle, {:.2} of VCD off",
            r.vcd_registers_bytes_per_cycle,
            r.vcd_registers_cycles_per_s / r.cycles_per_s
        ),
    );
    row(
        "kernel, one lane, FST of every signal".into(),
        format!("{}cycles/s", si(r.fst_cycles_per_s)),
        format!(
            "{:.1} bytes/cycle ({:.3} of the VCD's), {:.2}× the VCD's speed",
            r.fst_bytes_per_cycle, ratios.fst_bytes_vs_vcd, ratios.fst_vs_vcd
        ),
    );
    row(
        "kernel, one lane, VCD of every signal to a file".into(),
        format!("{}cycles/s", si(r.vcd_file_cycles_per_s)),
        String::new(),
    );
    row(
        "kernel, one lane, FST of every signal to a file".into(),
        format!("{}cycles/s", si(r.fst_file_cycles_per_s)),
        format!("{:.2}× the VCD's speed", ratios.fst_file_vs_vcd_file),
    );
    if let Some(v) = &r.verilator {
        row(
            "Verilator, exported Verilog, no trace".into(),
            format!("{}cycles/s", si(v.cycles_per_s.median)),
            format!(
                "kernel: one lane {:.2}×; per stream {:.2}× one thread, {:.2}× {} threads",
                r.cycles_per_s / v.cycles_per_s.median,
                r.batch_results_per_s_one_thread / v.cycles_per_s.median,
                r.batch_results_per_s / v.cycles_per_s.median,
                r.threads
            ),
        );
        row(
            "Verilator --trace, VCD of every signal".into(),
            format!("{}cycles/s", si(v.vcd_cycles_per_s.median)),
            format!(
                "{:.0} bytes/cycle; kernel VCD of every signal {:.2}× the speed, {:.2}× the bytes",
                v.vcd_bytes_per_cycle,
                r.vcd_cycles_per_s / v.vcd_cycles_per_s.median,
                r.vcd_bytes_per_cycle / v.vcd_bytes_per_cycle
            ),
        );
    }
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
        if let (Some(one), Some(all)) = (*one, *all) {
            row(
                format!("{what}, one thread"),
                format!("{}results/s", si(one)),
                String::new(),
            );
            row(
                format!("{what}, {} threads", r.threads),
                format!("{}results/s", si(all)),
                String::new(),
            );
        }
    }
    let mut out = format!(
        "glint bench: {}, {} random rows, median of {} runs{}\n\n",
        r.pipeline,
        r.rows,
        r.reps,
        ratios
            .ceiling
            .map(|c| format!("; the ceiling is the {c}"))
            .unwrap_or_default()
    );
    out.push_str(&table(&["what", "speed", ""], &rows));
    if let Some(v) = &r.verilator {
        out.push_str(&format!(
            "\n{}: {} results identical to the kernel's (codes and cycles); ROMs as {}; built with {}\n",
            v.version,
            v.results_compared, v.roms, v.flags
        ));
    }
    out
}
