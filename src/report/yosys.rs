//! Yosys's figures for a pipeline, beside the cost model's: the exported Verilog (each ROM a
//! module of its own, so that ROMs are counted apart from the logic around them) is
//! synthesized with
//!
//! ```text
//! synth -top <module>; abc -g AND,NAND,OR,NOR,XOR,XNOR,MUX; opt_clean;
//! dffunmap; stat -json -tech cmos; flatten; hierarchy -top <module>; ltp -noff;
//! write_verilog -noattr synth.v
//! ```
//!
//! `dffunmap` turns flip-flops with enable into a plain flip-flop and a MUX2, as the cost model
//! counts them. Cells become NAND2 equivalents by their CMOS transistor count (Yosys's
//! `stat -tech cmos`) over 4, the transistors of a NAND2: NAND2/NOR2 1, AND2/OR2 1.5,
//! XOR2/XNOR2/MUX2 3, NOT 0.5, DFF 4. `ltp -noff` gives the longest path in cells between
//! flip-flops and ports.

use crate::error::{Error, Result};
use crate::export::verilog::{self, Options};
use crate::netlist::Netlist;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// What Yosys makes of a pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct YosysFigures {
    /// `yosys -V`.
    pub version: String,
    /// Cells of the logic outside ROMs, by type.
    pub cells: BTreeMap<String, u64>,
    /// Their transistors, by `stat -tech cmos`.
    pub transistors: u64,
    /// Flip-flops.
    pub flip_flops: u64,
    /// Each ROM synthesized as logic: its name and NAND2 equivalents.
    pub roms: Vec<(String, f64)>,
    /// The longest path between flip-flops and ports, in cells, ROMs included as logic.
    pub longest_path: Option<u32>,
}

impl YosysFigures {
    /// The logic outside ROMs in NAND2 equivalents: transistors / 4.
    pub fn gates_nand2(&self) -> f64 {
        self.transistors as f64 / 4.0
    }

    /// Every ROM as logic, in NAND2 equivalents.
    pub fn rom_gates(&self) -> f64 {
        self.roms.iter().fold(0.0, |total, (_, g)| total + g)
    }
}

/// Yosys on PATH, if it is there.
pub fn find() -> Option<PathBuf> {
    let paths = std::env::var_os("PATH")?;
    std::env::split_paths(&paths)
        .map(|dir| dir.join("yosys"))
        .find(|p| p.is_file())
}

fn transistors(module: &serde_json::Value) -> Option<u64> {
    module["estimated_num_transistors"]
        .as_str()?
        .trim_end_matches('+')
        .parse()
        .ok()
}

/// Synthesizes `net` with the Yosys at `yosys` in a scratch folder under `work`, removed after.
pub fn synthesize(net: &Netlist, yosys: &Path, work: &Path) -> Result<YosysFigures> {
    let dir = work.join(format!("glint-yosys-{}-{}", net.name, std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, "create the folder", e))?;
    let result = synthesize_in(net, yosys, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// Synthesizes `net` in the folder `dir`, leaving there the exported Verilog
/// (`<module>.v`), Yosys's statistics and the synthesized, flattened gate-level netlist
/// (`synth.v`, module `<module>`).
pub fn synthesize_in(net: &Netlist, yosys: &Path, dir: &Path) -> Result<YosysFigures> {
    let module = verilog::module_name(net);
    let source = dir.join(format!("{module}.v"));
    let text = verilog::verilog(net, &Options { rom_modules: true });
    std::fs::write(&source, text).map_err(|e| Error::io(&source, "write", e))?;
    let script = format!(
        "read_verilog {module}.v; synth -top {module}; abc -g AND,NAND,OR,NOR,XOR,XNOR,MUX; opt_clean; dffunmap; tee -q -o stat.json stat -json -tech cmos; flatten; hierarchy -top {module}; tee -q -o ltp.txt ltp -noff; write_verilog -noattr synth.v"
    );
    let yosys_error = |what: String| Error::new(what).in_file(yosys.display().to_string());
    let out = Command::new(yosys)
        .current_dir(dir)
        .args(["-q", "-p", &script])
        .output()
        .map_err(|e| yosys_error(format!("cannot run Yosys: {e}")))?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let stdout = String::from_utf8_lossy(&out.stdout);
        return Err(yosys_error(format!(
            "Yosys failed on the exported Verilog of `{}`: {}{}",
            net.name,
            stdout.trim(),
            stderr.trim()
        )));
    }
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path).map_err(|e| Error::io(&path, "read Yosys's output", e))
    };
    let stat: serde_json::Value = serde_json::from_str(&read("stat.json")?)
        .map_err(|e| yosys_error(format!("unreadable `stat -json`: {e}")))?;
    let modules = &stat["modules"];
    let top = &modules[format!("\\{module}")];
    let mut cells = BTreeMap::new();
    let mut flip_flops = 0;
    if let Some(by_type) = top["num_cells_by_type"].as_object() {
        for (cell, count) in by_type {
            let count = count.as_u64().unwrap_or(0);
            if !cell.starts_with('$') {
                continue; // a ROM module
            }
            if cell.starts_with("$_DFF") {
                flip_flops += count;
            }
            cells.insert(cell.clone(), count);
        }
    }
    let transistors_top = transistors(top)
        .ok_or_else(|| yosys_error(format!("no transistor count for `{module}`")))?;
    let mut roms = Vec::new();
    for node in &net.nodes {
        if matches!(node.kind, crate::component::Primitive::Rom(_)) {
            let name = verilog::rom_module_name(net, node);
            let t = transistors(&modules[format!("\\{name}")]).unwrap_or(0);
            roms.push((node.name.clone(), t as f64 / 4.0));
        }
    }
    let longest_path = read("ltp.txt")?
        .lines()
        .find_map(|l| l.split("(length=").nth(1))
        .and_then(|rest| rest.split(')').next())
        .and_then(|n| n.parse().ok());
    let version = Command::new(yosys)
        .arg("-V")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    Ok(YosysFigures {
        version,
        cells,
        transistors: transistors_top,
        flip_flops,
        roms,
        longest_path,
    })
}
