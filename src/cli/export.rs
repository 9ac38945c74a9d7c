//! `glint export verilog`: the netlist as synthesizable Verilog.

use crate::builtin;
use crate::component::Kind;
use crate::error::{Error, Result};
use crate::export::rom;
use crate::export::verilog::{self, Options, RomStyle};
use crate::netlist;
use crate::output::atomic::{self, AtomicFile};
use clap::{Args, Subcommand};
use serde_json::json;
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
    /// Folder to write `<rom>.hex` and `<rom>.bin` into (it must exist).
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
    if !args.output.is_dir() {
        return Err(
            Error::new("the folder does not exist").in_file(args.output.display().to_string())
        );
    }
    let mut written = Vec::new();
    for node in &net.nodes {
        let Kind::Rom(r) = &node.kind else { continue };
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
        written.push((
            node.name.clone(),
            r.words.len(),
            r.format,
            r.bits(),
            hex,
            bin,
        ));
    }
    if args.json {
        let roms: Vec<_> = written
            .iter()
            .map(|(name, entries, format, bits, hex, bin)| {
                json!({"name": name, "entries": entries, "format": format.to_string(), "bits": bits,
                       "hex": hex.display().to_string(), "bin": bin.display().to_string()})
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({"pipeline": net.name, "roms": roms}))
                .expect("JSON")
        );
    } else if written.is_empty() {
        println!("{} has no ROM", net.name);
    } else {
        for (name, entries, format, bits, hex, bin) in &written {
            println!(
                "{name}: {entries} × {format} = {bits} bits -> {}, {}",
                hex.display(),
                bin.display()
            );
        }
    }
    Ok(())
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
