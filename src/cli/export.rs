//! `glint export verilog`: the netlist as synthesizable Verilog.

use crate::builtin;
use crate::error::{Error, Result};
use crate::export::verilog::{self, Options, RomStyle};
use crate::netlist;
use crate::output::atomic::AtomicFile;
use clap::{Args, Subcommand};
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
}

/// Arguments of `glint export verilog`.
#[derive(Debug, Args)]
pub struct VerilogArgs {
    /// Pipeline file, or the name of a built-in pipeline.
    #[arg(default_value = builtin::DEFAULT)]
    pub pipeline: String,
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
    }
}

fn export_verilog(args: VerilogArgs) -> Result<()> {
    let net = netlist::load(&args.pipeline)?;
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
