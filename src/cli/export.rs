//! `glint export verilog`: the netlist as synthesizable Verilog.

use crate::builtin;
use crate::component::Primitive;
use crate::error::{Error, Result};
use crate::export::rom;
use crate::export::verilog::{self, Options, RomStyle};
use crate::netlist;
use crate::output::atomic::{self, AtomicFile};
use clap::{Args, Subcommand};
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `glint export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The format to write.
    #[command(subcommand)]
    pub format: ExportFormat,
}

/// What `glint export` writes.
#[derive(Debug, Subcommand)]
pub enum ExportFormat {
    /// Synthesizable Verilog-2005: one flat module named after the pipeline.
    Verilog(VerilogArgs),
    /// Every ROM's contents: a `$readmemh` hex file and a packed binary image each.
    Rom(RomArgs),
}

/// Arguments of `glint export rom`.
#[derive(Debug, Args)]
pub struct RomArgs {
    /// Pipeline file, or the name of a built-in pipeline.
    #[arg(default_value = builtin::DEFAULT)]
    pub pipeline: String,
    /// Swap an instance's pipeline, e.g. `--instance cosn=fig2_onepct` (repeatable; nested
    /// instances by dotted name, `cosn.exp2=exp2_cubic`).
    #[arg(long = "instance", value_name = "NAME=PIPELINE")]
    pub instance: Vec<crate::netlist::InstanceSwap>,
    /// Folder to write `<rom>.hex` and `<rom>.bin` into (created if missing).
    #[arg(short, long, value_name = "DIR", default_value = ".")]
    pub output: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `glint export verilog`.
#[derive(Debug, Args)]
pub struct VerilogArgs {
    /// Pipeline file, or the name of a built-in pipeline.
    #[arg(default_value = builtin::DEFAULT)]
    pub pipeline: String,
    /// Swap an instance's pipeline, e.g. `--instance cosn=fig2_onepct` (repeatable; nested
    /// instances by dotted name, `cosn.exp2=exp2_cubic`).
    #[arg(long = "instance", value_name = "NAME=PIPELINE")]
    pub instance: Vec<crate::netlist::InstanceSwap>,
    /// Write the Verilog here (default: stdout). Verilator's lint wants the file named after
    /// the module, `<pipeline>.v`.
    #[arg(short, long, value_name = "FILE.v")]
    pub output: Option<PathBuf>,
    /// Write each ROM as a module of its own, instantiated in the top module (for flows that
    /// replace ROMs by memory macros).
    #[arg(long)]
    pub rom_modules: bool,
    /// Write each ROM as an initialised memory array read by index instead of a case
    /// statement (Verilator simulates it as a table lookup, about 20 times faster).
    #[arg(long)]
    pub rom_arrays: bool,
}

/// Runs `glint export`.
pub fn run(args: ExportArgs) -> Result<()> {
    match args.format {
        ExportFormat::Verilog(args) => export_verilog(args),
        ExportFormat::Rom(args) => export_roms(args),
    }
}

fn export_roms(args: RomArgs) -> Result<()> {
    let net = netlist::load_swapped(&args.pipeline, &args.instance)?;
    atomic::ensure_dir(&args.output)?;
    let mut roms = Vec::new();
    for node in &net.nodes {
        let Primitive::Rom(r) = &node.kind else {
            continue;
        };
        let stem = node.name.replace('.', "__");
        let (hex, bin) = (
            args.output.join(format!("{stem}.hex")),
            args.output.join(format!("{stem}.bin")),
        );
        atomic::write(
            &hex,
            rom::hex(r, &format!("ROM `{}` of {}", node.name, net.name)).as_bytes(),
        )?;
        atomic::write(&bin, rom::image(r).as_raw_slice())?;
        roms.push(RomFiles {
            name: node.name.clone(),
            entries: r.words.len(),
            format: r.format.to_string(),
            bits: r.bits(),
            hex: hex.display().to_string(),
            bin: bin.display().to_string(),
        });
    }
    let report = RomReport {
        pipeline: net.name.clone(),
        roms,
    };
    if args.json {
        super::print_json(&report)?;
    } else {
        super::print_text(&report.text())?;
    }
    Ok(())
}

/// `glint export rom`'s report: the files written for each ROM.
#[derive(Debug, Serialize)]
pub struct RomReport {
    /// The pipeline's name.
    pub pipeline: String,
    /// Each ROM, in netlist order.
    pub roms: Vec<RomFiles>,
}

/// One ROM of [`RomReport`] and its two files.
#[derive(Debug, Serialize)]
pub struct RomFiles {
    /// The ROM component's dotted name.
    pub name: String,
    /// Words stored.
    pub entries: usize,
    /// Format of a word.
    pub format: String,
    /// Bits stored.
    pub bits: u64,
    /// The `$readmemh` text file.
    pub hex: String,
    /// The packed binary image.
    pub bin: String,
}

impl RomReport {
    /// The report as text: a line per ROM.
    pub fn text(&self) -> String {
        if self.roms.is_empty() {
            return format!("{} has no ROM\n", self.pipeline);
        }
        self.roms
            .iter()
            .map(|r| {
                format!(
                    "{}: {} × {} = {} bits -> {}, {}\n",
                    r.name, r.entries, r.format, r.bits, r.hex, r.bin
                )
            })
            .collect()
    }
}

fn export_verilog(args: VerilogArgs) -> Result<()> {
    let net = netlist::load_swapped(&args.pipeline, &args.instance)?;
    let options = Options {
        rom_modules: args.rom_modules,
    };
    let roms = if args.rom_arrays {
        RomStyle::Array
    } else {
        RomStyle::Case
    };
    match &args.output {
        Some(path) => {
            let mut file = AtomicFile::create(path)?;
            let text = verilog::verilog_with_roms(&net, &options, roms);
            file.write_all(text.as_bytes())
                .map_err(|e| Error::io(path, "write", e))?;
            file.commit()
        }
        None => {
            let text = verilog::verilog_with_roms(&net, &options, roms);
            std::io::stdout()
                .write_all(text.as_bytes())
                .map_err(|e| Error::new(format!("cannot write to stdout: {e}")))
        }
    }
}
