//! `glint report`: area, latency and timing, like a synthesis report, with Yosys's figures
//! beside the model's when Yosys is installed.

use super::{print_json, print_text, table};
use crate::builtin;
use crate::error::{Error, Result};
use crate::netlist;
use crate::report::table2d::{self, DirectTable, TableSize};
use crate::report::yosys::{self, YosysFigures};
use crate::report::{self, Report, DEFAULT_GATE_DELAY_PS};
use clap::Args;
use serde::Serialize;
use std::collections::BTreeMap;

/// Arguments of `glint report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Pipeline file, or the name of a built-in pipeline (default: fig2_cosn).
    pub pipeline: Option<String>,
    /// Swap an instance's pipeline, e.g. `--instance cosn=fig2_onepct` (repeatable; nested
    /// instances by dotted name, `cosn.exp2=exp2_cubic`).
    #[arg(long = "instance", value_name = "NAME=PIPELINE")]
    pub instance: Vec<crate::netlist::InstanceSwap>,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Delay of one gate level in picoseconds, for the clock rate (the default is about one
    /// fan-out-of-4 gate delay in a 90–130 nm CMOS process).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_GATE_DELAY_PS)]
    pub gate_delay_ps: f64,
    /// Report these pipelines side by side (with PIPELINE first, if given).
    #[arg(long, value_name = "FILE.ron", num_args = 1..)]
    pub compare: Vec<String>,
    /// Do not run Yosys even when it is on PATH.
    #[arg(long)]
    pub no_yosys: bool,
}

/// One pipeline's report with what Yosys and the 2-D table add.
struct Variant {
    report: Report,
    yosys: Option<YosysFigures>,
    table: Option<DirectTable>,
}

/// Runs `glint report`.
pub fn run(args: ReportArgs) -> Result<()> {
    if !(args.gate_delay_ps.is_finite() && args.gate_delay_ps > 0.0) {
        return Err(Error::new(format!(
            "--gate-delay-ps {} must be a positive number of picoseconds",
            args.gate_delay_ps
        )));
    }
    let mut specs: Vec<String> = args.pipeline.iter().cloned().collect();
    specs.extend(args.compare.iter().cloned());
    if specs.is_empty() {
        specs.push(builtin::DEFAULT.to_string());
    }
    let yosys = if args.no_yosys { None } else { yosys::find() };
    let mut variants = Vec::new();
    for spec in &specs {
        let net = netlist::load_swapped(spec, &args.instance)?;
        let report = report::report(&net, args.gate_delay_ps);
        let figures = match &yosys {
            Some(path) => {
                let spinner = spinner(&net.name);
                let figures = yosys::synthesize(&net, path, &std::env::temp_dir())?;
                spinner.finish_and_clear();
                Some(figures)
            }
            None => None,
        };
        let table = table2d::direct_table(&net);
        variants.push(Variant {
            report,
            yosys: figures,
            table,
        });
    }
    let compare = !args.compare.is_empty();
    if args.json {
        if compare {
            print_json(&CompareJson {
                variants: variants.iter().map(variant_json).collect(),
            })?;
        } else {
            print_json(&variant_json(&variants[0]))?;
        }
    } else if compare {
        print_text(&compare_text(&variants))?;
    } else {
        print_text(&variant_text(&variants[0]))?;
    }
    Ok(())
}

fn spinner(name: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_message(format!("synthesizing {name} with Yosys"));
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    bar
}

fn round1(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}

/// `glint report`'s JSON report of one pipeline, built from [`Report`] and what Yosys and the
/// 2-D table add (the text renders the same [`Variant`]).
#[derive(Debug, Serialize)]
struct ReportJson<'a> {
    pipeline: &'a str,
    file: &'a str,
    gate_delay_ps: f64,
    gates_nand2: f64,
    logic_gates_nand2: f64,
    rom_decode_gates_nand2: f64,
    register_gates_nand2: f64,
    flip_flops: u64,
    registers: usize,
    rom_bits: u64,
    latency_cycles: Option<u32>,
    data_latency_cycles: BTreeMap<&'a str, Option<u32>>,
    critical_path_gates: u32,
    critical_stage: Option<&'a str>,
    clock_period_ps: f64,
    clock_mhz: f64,
    stages: Vec<StageJson<'a>>,
    components: Vec<ComponentJson<'a>>,
    yosys: Option<YosysJson<'a>>,
    direct_table: Option<DirectTableJson<'a>>,
}

/// `glint report --compare`'s JSON report.
#[derive(Debug, Serialize)]
struct CompareJson<'a> {
    variants: Vec<ReportJson<'a>>,
}

#[derive(Debug, Serialize)]
struct StageJson<'a> {
    stage: &'a str,
    depth_gates: u32,
    registers: &'a [String],
    path: &'a [String],
}

#[derive(Debug, Serialize)]
struct ComponentJson<'a> {
    name: &'a str,
    kind: &'a str,
    formats: &'a str,
    gates_nand2: f64,
    rom_bits: u64,
    delay_gates: u32,
    arrival_gates: u32,
    formula: &'a str,
}

#[derive(Debug, Serialize)]
struct YosysJson<'a> {
    version: &'a str,
    gates_nand2: f64,
    transistors: u64,
    flip_flops: u64,
    cells: &'a BTreeMap<String, u64>,
    rom_gates_nand2: BTreeMap<&'a str, f64>,
    longest_path_cells: Option<u32>,
    model_over_yosys: f64,
}

#[derive(Debug, Serialize)]
struct DirectTableJson<'a> {
    cosine: &'a str,
    exponent: &'a str,
    same_formats: TableSizeJson,
    same_accuracy: TableSizeJson,
    target_relative_error: f64,
    cos_min: f64,
    cos_step: f64,
}

/// Sizes as numbers (entries and bits may pass 2^64).
#[derive(Debug, Serialize)]
struct TableSizeJson {
    cosines: u64,
    exponents: u64,
    entries: f64,
    entry_bits: u32,
    bits: f64,
    bytes: f64,
    decode_gates_nand2: f64,
}

fn table_json(t: &TableSize) -> TableSizeJson {
    TableSizeJson {
        cosines: t.cosines,
        exponents: t.exponents,
        entries: t.entries() as f64,
        entry_bits: t.entry_bits,
        bits: t.bits as f64,
        bytes: (t.bits / 8) as f64,
        decode_gates_nand2: round1(t.decode_gates),
    }
}

fn variant_json(v: &Variant) -> ReportJson<'_> {
    let r = &v.report;
    ReportJson {
        pipeline: &r.pipeline,
        file: &r.file,
        gate_delay_ps: r.gate_delay_ps,
        gates_nand2: r.gates,
        logic_gates_nand2: r.logic_gates(),
        rom_decode_gates_nand2: r.rom_decode_gates,
        register_gates_nand2: r.register_gates,
        flip_flops: r.flip_flops,
        registers: r.registers,
        rom_bits: r.rom_bits,
        latency_cycles: r.latency,
        data_latency_cycles: r
            .data_latency
            .iter()
            .map(|(n, l)| (n.as_str(), *l))
            .collect(),
        critical_path_gates: r.critical_path_gates(),
        critical_stage: r.critical.map(|i| r.stages[i].label.as_str()),
        clock_period_ps: r.clock_period_ps(),
        clock_mhz: round1(r.clock_mhz()),
        stages: r
            .stages
            .iter()
            .map(|s| StageJson {
                stage: &s.label,
                depth_gates: s.depth,
                registers: &s.registers,
                path: &s.path,
            })
            .collect(),
        components: r
            .components
            .iter()
            .map(|c| ComponentJson {
                name: &c.name,
                kind: c.kind,
                formats: &c.formats,
                gates_nand2: c.cost.gates,
                rom_bits: c.cost.rom_bits,
                delay_gates: c.cost.delay,
                arrival_gates: c.arrival,
                formula: &c.cost.formula,
            })
            .collect(),
        yosys: v.yosys.as_ref().map(|y| YosysJson {
            version: &y.version,
            gates_nand2: y.gates_nand2(),
            transistors: y.transistors,
            flip_flops: y.flip_flops,
            cells: &y.cells,
            rom_gates_nand2: y.roms.iter().map(|(n, g)| (n.as_str(), *g)).collect(),
            longest_path_cells: y.longest_path,
            model_over_yosys: r.logic_gates() / y.gates_nand2(),
        }),
        direct_table: v.table.as_ref().map(|t| DirectTableJson {
            cosine: &t.cosine,
            exponent: &t.exponent,
            same_formats: table_json(&t.same_formats),
            same_accuracy: table_json(&t.same_accuracy),
            target_relative_error: table2d::TARGET_RELATIVE_ERROR,
            cos_min: t.cos_min,
            cos_step: t.cos_step,
        }),
    }
}

fn gates(x: f64) -> String {
    format!("{x:.1}")
}

/// Thousands separators, for big numbers.
fn big(x: u128) -> String {
    let digits = x.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Bits in bytes, KiB or MiB, whichever reads best.
fn bytes(bits: u128) -> String {
    let b = bits as f64 / 8.0;
    if b < 1024.0 {
        format!("{b:.0} bytes")
    } else if b < 1024.0 * 1024.0 {
        format!("{:.1} KiB", b / 1024.0)
    } else {
        format!("{:.1} MiB", b / 1024.0 / 1024.0)
    }
}

fn variant_text(v: &Variant) -> String {
    let r = &v.report;
    let mut out = format!(
        "glint report: {} ({})\ncost model: NAND2 equivalents (CMOS transistors / 4), src/cost.rs; gate delay {} ps\n\n",
        r.pipeline, r.file, r.gate_delay_ps
    );
    let mut rows: Vec<Vec<String>> = r
        .components
        .iter()
        .map(|c| {
            vec![
                c.name.clone(),
                c.kind.to_string(),
                c.formats.clone(),
                gates(c.cost.gates),
                if c.cost.rom_bits > 0 {
                    c.cost.rom_bits.to_string()
                } else {
                    String::new()
                },
                c.cost.delay.to_string(),
                c.arrival.to_string(),
            ]
        })
        .collect();
    rows.push(vec![String::new(); 7]);
    rows.push(vec![
        "total".into(),
        String::new(),
        format!(
            "{} components, {} registers, {} flip-flops",
            r.components.len(),
            r.registers,
            r.flip_flops
        ),
        gates(r.gates),
        r.rom_bits.to_string(),
        String::new(),
        String::new(),
    ]);
    rows.push(vec![
        "  of which registers".into(),
        String::new(),
        String::new(),
        gates(r.register_gates),
        String::new(),
        String::new(),
        String::new(),
    ]);
    rows.push(vec![
        "  of which ROM decoding".into(),
        String::new(),
        String::new(),
        gates(r.rom_decode_gates),
        String::new(),
        String::new(),
        String::new(),
    ]);
    out.push_str(&table(
        &[
            "component",
            "kind",
            "formats",
            "gates",
            "ROM bits",
            "delay",
            "arrival",
        ],
        &rows,
    ));
    out.push('\n');
    let stage_rows: Vec<Vec<String>> = r
        .stages
        .iter()
        .enumerate()
        .map(|(i, s)| {
            vec![
                format!(
                    "{}{}",
                    s.label,
                    if Some(i) == r.critical { " *" } else { "" }
                ),
                s.depth.to_string(),
                s.path.join(" -> "),
            ]
        })
        .collect();
    out.push_str(&table(&["stage", "depth", "longest path"], &stage_rows));
    out.push('\n');
    let mut summary: Vec<Vec<String>> = Vec::new();
    let mut line = |k: &str, v: String| summary.push(vec![k.to_string(), v]);
    line(
        "latency",
        match r.latency {
            Some(l) => format!("{l} cycles (registers from in_valid to out_valid)"),
            None => "none: out_valid does not follow in_valid".into(),
        },
    );
    for (name, l) in &r.data_latency {
        if *l != r.latency {
            line(
                &format!("  data path to {name}"),
                match l {
                    Some(l) => format!("{l} cycles: not aligned with out_valid"),
                    None => "not fed from the inputs".into(),
                },
            );
        }
    }
    line(
        "critical path",
        match r.critical {
            Some(i) => format!("{} gate delays ({})", r.stages[i].depth, r.stages[i].label),
            None => "no logic".into(),
        },
    );
    line(
        "clock",
        format!(
            "({} + {} register overhead) × {} ps = {:.0} ps: {:.0} MHz",
            r.critical_path_gates(),
            crate::cost::REGISTER_OVERHEAD,
            r.gate_delay_ps,
            r.clock_period_ps(),
            r.clock_mhz()
        ),
    );
    out.push_str(&table(&["summary", ""], &summary));
    if let Some(y) = &v.yosys {
        out.push_str(&format!(
            "\n{}: synth; abc -g AND,NAND,OR,NOR,XOR,XNOR,MUX; stat -tech cmos (NAND2 eq = transistors / 4)\n",
            y.version
        ));
        let mut rows = vec![
            vec![
                "logic outside ROMs (NAND2)".into(),
                gates(r.logic_gates()),
                gates(y.gates_nand2()),
                format!(
                    "{:+.1} %",
                    100.0 * (r.logic_gates() / y.gates_nand2() - 1.0)
                ),
            ],
            vec![
                "flip-flops".into(),
                r.flip_flops.to_string(),
                y.flip_flops.to_string(),
                String::new(),
            ],
        ];
        for (name, g) in &y.roms {
            let model = r
                .components
                .iter()
                .find(|c| &c.name == name)
                .map_or(0.0, |c| c.cost.gates);
            let bits = r
                .components
                .iter()
                .find(|c| &c.name == name)
                .map_or(0, |c| c.cost.rom_bits);
            rows.push(vec![
                format!("ROM {name}"),
                format!("{} decoding + {bits} bits", gates(model)),
                format!("{} as logic", gates(*g)),
                String::new(),
            ]);
        }
        rows.push(vec![
            "longest path (gate levels)".into(),
            r.critical_path_gates().to_string(),
            y.longest_path
                .map_or("-".into(), |l| format!("{l} (ROMs as logic)")),
            String::new(),
        ]);
        out.push_str(&table(
            &["", "glint model", "Yosys", "model vs Yosys"],
            &rows,
        ));
    }
    if let Some(t) = &v.table {
        out.push_str(&format!(
            "\nA direct 2-D table of cos^n over ({}, {}) instead (computed, src/report/table2d.rs):\n",
            t.cosine, t.exponent
        ));
        let a = &t.same_accuracy;
        let f = &t.same_formats;
        let rows = vec![
            vec![
                "this pipeline".into(),
                String::new(),
                format!(
                    "{} bits ({})",
                    big(r.rom_bits as u128),
                    bytes(r.rom_bits as u128)
                ),
                gates(r.gates),
            ],
            vec![
                "table, same formats".into(),
                format!(
                    "{} cosine codes × {} exponents × {} bits",
                    big(f.cosines as u128),
                    f.exponents,
                    f.entry_bits
                ),
                format!("{} bits ({})", big(f.bits), bytes(f.bits)),
                format!("{} (decoding)", big(f.decode_gates.round() as u128)),
            ],
            vec![
                "table, same accuracy".into(),
                format!(
                    "{} cosines × {} exponents × {} bits",
                    big(a.cosines as u128),
                    a.exponents,
                    a.entry_bits
                ),
                format!("{} bits ({})", big(a.bits), bytes(a.bits)),
                format!("{} (decoding)", big(a.decode_gates.round() as u128)),
            ],
        ];
        out.push_str(&table(&["", "size", "storage", "gates (NAND2)"], &rows));
        out.push_str(&format!(
            "same accuracy: relative error <= {} % where cos^n >= {}, for every {}: entries of {} fraction bits\n\
             (rounding <= 2^-{}, half the budget at 0.75) and one integer bit; cosine step {:.3e}, the largest\n\
             with (c / (c - step/2))^n <= {} at c = 0.75^(1/n) = {:.6} (the other half).\n",
            100.0 * table2d::TARGET_RELATIVE_ERROR,
            table2d::HIGHLIGHT,
            t.exponent,
            t.entry_frac,
            t.entry_frac + 1,
            t.cos_step,
            1.0 + table2d::TARGET_RELATIVE_ERROR / 2.0,
            t.cos_min
        ));
    }
    out
}

fn compare_text(variants: &[Variant]) -> String {
    let mut header = vec!["".to_string()];
    header.extend(variants.iter().map(|v| v.report.pipeline.clone()));
    let col = |f: &dyn Fn(&Variant) -> String| -> Vec<String> { variants.iter().map(f).collect() };
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut row = |label: &str, cells: Vec<String>| {
        let mut r = vec![label.to_string()];
        r.extend(cells);
        rows.push(r);
    };
    row("file", col(&|v| v.report.file.clone()));
    row("gates (NAND2)", col(&|v| gates(v.report.gates)));
    row(
        "  of which registers",
        col(&|v| gates(v.report.register_gates)),
    );
    row(
        "  of which ROM decoding",
        col(&|v| gates(v.report.rom_decode_gates)),
    );
    row("ROM bits", col(&|v| v.report.rom_bits.to_string()));
    row("flip-flops", col(&|v| v.report.flip_flops.to_string()));
    row(
        "latency (cycles)",
        col(&|v| v.report.latency.map_or("-".into(), |l| l.to_string())),
    );
    row(
        "critical path (gate delays)",
        col(&|v| v.report.critical_path_gates().to_string()),
    );
    row(
        &format!("clock (MHz at {} ps)", variants[0].report.gate_delay_ps),
        col(&|v| format!("{:.0}", v.report.clock_mhz())),
    );
    if variants.iter().any(|v| v.yosys.is_some()) {
        row(
            "Yosys: logic outside ROMs (NAND2)",
            col(&|v| {
                v.yosys
                    .as_ref()
                    .map_or("-".into(), |y| gates(y.gates_nand2()))
            }),
        );
        row(
            "glint model: logic outside ROMs",
            col(&|v| gates(v.report.logic_gates())),
        );
        row(
            "Yosys: ROMs as logic (NAND2)",
            col(&|v| {
                v.yosys
                    .as_ref()
                    .map_or("-".into(), |y| gates(y.rom_gates()))
            }),
        );
    }
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    format!("glint report --compare\n\n{}", table(&header, &rows))
}
