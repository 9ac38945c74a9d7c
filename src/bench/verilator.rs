//! Verilator on glint's own exported Verilog, as a baseline for the kernel: the pipelines are
//! exported ([`crate::export::verilog`]), wrapped in one top module, verilated with a generated
//! C++ testbench and built (`verilator --cc --exe --build -O3`, C++ at `-O3 -march=native`) in a
//! temporary folder that is removed afterwards. The testbench reads each pipeline's stimulus
//! from a file, steps the model one row per clock exactly as glint does, records every result
//! (its cycle and output codes) and times the cycle loop alone, repeatedly; the build, the
//! model's construction and the file input and output are outside the timed part.
//! [`compare`] then holds the results to glint's, naming the first that differs.
//!
//! The clock, per cycle `c`: the row's inputs and `in_valid` are applied with `clk` low and the
//! model evaluated (cycle `c` settles); `out_valid` and the outputs are sampled; `clk` rises
//! and the model is evaluated again (the edge that ends cycle `c`). With tracing, the VCD is
//! dumped after each of the two evaluations, as a conventional Verilator testbench does.

use super::Rate;
use crate::error::{Error, Result};
use crate::export::verilog::{self, RomStyle};
use crate::kernel::{Options, Program, Run, Stream};
use crate::netlist::Netlist;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicU64, Ordering};

/// Name of the generated top module, the testbench and the binary.
const TOP: &str = "glint_bench";

/// The `verilator` executable on PATH, if there is one.
pub fn find() -> Option<PathBuf> {
    let paths = std::env::var_os("PATH")?;
    std::env::split_paths(&paths)
        .map(|dir| dir.join("verilator"))
        .find(|p| p.is_file())
}

/// The first line of `verilator --version`, e.g. `Verilator 5.006 2023-01-22 rev (Debian 5.006-3)`.
pub fn version(verilator: &Path) -> Result<String> {
    let out = Command::new(verilator)
        .arg("--version")
        .output()
        .map_err(|e| Error::new(format!("cannot run {}: {e}", verilator.display())))?;
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .next()
        .unwrap_or("Verilator")
        .trim()
        .to_string())
}

/// The options `build` gives Verilator (before the file names), for reports.
pub fn flags(trace: bool) -> Vec<String> {
    let mut flags: Vec<String> = [
        "--cc",
        "--exe",
        "--build",
        "-O3",
        "--x-assign",
        "fast",
        "--x-initial",
        "fast",
        "--noassert",
        "-MAKEFLAGS",
        "OPT_FAST=-O3",
        "-MAKEFLAGS",
        "OPT_GLOBAL=-O3",
        "-CFLAGS",
        "-march=native",
    ]
    .map(String::from)
    .to_vec();
    if trace {
        flags.extend(["--trace", "-CFLAGS", "-DGLINT_TRACE=1"].map(String::from));
    }
    flags
}

/// A folder under the system's temporary folder, removed (with everything in it) on drop.
#[derive(Debug)]
struct Scratch(PathBuf);

impl Scratch {
    fn new(what: &str) -> Result<Scratch> {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let dir = std::env::temp_dir().join(format!(
            "glint-{what}-{}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, "create the folder", e))?;
        Ok(Scratch(dir))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The shape of one pipeline inside the model.
#[derive(Clone, Debug)]
struct Shape {
    name: String,
    inputs: usize,
    outputs: usize,
    /// Mask of each input port's code.
    masks: Vec<u64>,
}

/// A built Verilator model of one or more pipelines, each with its own ports, clocked together.
#[derive(Debug)]
pub struct Model {
    scratch: Scratch,
    binary: PathBuf,
    trace: bool,
    shapes: Vec<Shape>,
}

/// What one pipeline of a model gave: every result, in the order `out_valid` presented them.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Results {
    /// Cycle of each result.
    pub out_cycles: Vec<u64>,
    /// Output codes, `results × outputs`, row-major.
    pub outputs: Vec<u64>,
}

/// A run of a model: each pipeline's results and the timed repetitions.
#[derive(Clone, Debug)]
pub struct ModelRun {
    /// Results of each pipeline, in the model's order (from the untimed warm-up run).
    pub results: Vec<Results>,
    /// Cycles each repetition stepped.
    pub cycles: u64,
    /// Seconds of each timed repetition's cycle loop.
    pub seconds: Vec<f64>,
    /// Bytes of the VCD the warm-up run wrote (traced models only).
    pub vcd_bytes: Option<u64>,
}

impl Model {
    /// Exports `nets` (ROMs written in `roms`), wraps and verilates them (with `--trace` if
    /// `trace`) and builds the model in a fresh temporary folder. The pipelines' module names
    /// must differ.
    pub fn build(
        verilator: &Path,
        nets: &[&Netlist],
        roms: RomStyle,
        trace: bool,
    ) -> Result<Model> {
        if nets.is_empty() {
            return Err(Error::new("no pipeline to verilate"));
        }
        let scratch = Scratch::new(if trace {
            "verilator-trace"
        } else {
            "verilator"
        })?;
        let dir = &scratch.0;
        let write = |name: &str, text: &str| {
            let path = dir.join(name);
            std::fs::write(&path, text).map_err(|e| Error::io(&path, "write", e))
        };
        let mut files = vec![format!("{TOP}.cpp"), format!("{TOP}.v")];
        let mut modules: Vec<String> = Vec::new();
        for net in nets {
            let module = verilog::module_name(net);
            if modules.contains(&module) {
                return Err(Error::new(format!(
                    "two pipelines export the same module `{module}`; a model holds each once"
                )));
            }
            write(
                &format!("{module}.v"),
                &verilog::verilog_with_roms(net, &verilog::Options::default(), roms),
            )?;
            files.push(format!("{module}.v"));
            modules.push(module);
        }
        write(&format!("{TOP}.v"), &wrapper(nets))?;
        write(&format!("{TOP}.cpp"), &testbench(nets))?;
        let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
        let out = Command::new(verilator)
            .current_dir(dir)
            .args(flags(trace))
            .args(["--top-module", TOP, "-Mdir", "obj", "-o", TOP])
            .args(["--build-jobs", &jobs.to_string()])
            .args(&files)
            .output()
            .map_err(|e| Error::new(format!("cannot run {}: {e}", verilator.display())))?;
        let binary = dir.join("obj").join(TOP);
        if !out.status.success() || !binary.is_file() {
            let log = String::from_utf8_lossy(&out.stderr).into_owned()
                + &String::from_utf8_lossy(&out.stdout);
            let tail: Vec<&str> = log.lines().rev().take(40).collect();
            return Err(Error::new(format!(
                "verilator failed to build the model of {} ({}):\n{}",
                modules.join(", "),
                out.status,
                tail.into_iter().rev().collect::<Vec<_>>().join("\n")
            )));
        }
        let shapes = nets
            .iter()
            .map(|net| Shape {
                name: net.name.clone(),
                inputs: net.inputs.len(),
                outputs: net.outputs.len(),
                masks: net.inputs.iter().map(|p| p.format.mask()).collect(),
            })
            .collect();
        Ok(Model {
            scratch,
            binary,
            trace,
            shapes,
        })
    }

    /// Whether the model writes a VCD.
    pub fn traced(&self) -> bool {
        self.trace
    }

    /// Runs the model for `cycles` cycles, pipeline `k` fed `streams[k]` (one row per clock;
    /// past its last row its inputs hold and `in_valid` is low): one untimed warm-up run whose
    /// results (and VCD) are kept, then `reps` timed ones (a traced model's timed runs write
    /// their VCD to `/dev/null`).
    pub fn run(&self, streams: &[&Stream], cycles: u64, reps: usize) -> Result<ModelRun> {
        if streams.len() != self.shapes.len() {
            return Err(Error::new(format!(
                "the model holds {} pipelines, {} streams given",
                self.shapes.len(),
                streams.len()
            )));
        }
        let dir = &self.scratch.0;
        for (k, (shape, stream)) in self.shapes.iter().zip(streams).enumerate() {
            let mut bytes = Vec::with_capacity(stream.rows() * (1 + shape.inputs) * 8);
            for row in 0..stream.rows() {
                bytes.extend_from_slice(&(stream.valid[row] as u64).to_le_bytes());
                for (p, &mask) in shape.masks.iter().enumerate() {
                    let code = stream.codes[row * shape.inputs + p] & mask;
                    bytes.extend_from_slice(&code.to_le_bytes());
                }
            }
            let path = dir.join(format!("stim{k}.bin"));
            std::fs::write(&path, bytes).map_err(|e| Error::io(&path, "write", e))?;
        }
        let seconds = self.time(cycles, reps, true)?;
        let vcd = dir.join("trace.vcd");
        let mut results = Vec::new();
        for (k, shape) in self.shapes.iter().enumerate() {
            let path = dir.join(format!("out{k}.bin"));
            let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, "read", e))?;
            let words: Vec<u64> = bytes
                .chunks_exact(8)
                .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
                .collect();
            let mut r = Results::default();
            for record in words.chunks_exact(1 + shape.outputs) {
                r.out_cycles.push(record[0]);
                r.outputs.extend_from_slice(&record[1..]);
            }
            results.push(r);
        }
        let vcd_bytes = if self.trace {
            let bytes = std::fs::metadata(&vcd)
                .map_err(|e| Error::io(&vcd, "read", e))?
                .len();
            let _ = std::fs::remove_file(&vcd);
            Some(bytes)
        } else {
            None
        };
        Ok(ModelRun {
            results,
            cycles,
            seconds,
            vcd_bytes,
        })
    }

    /// Runs the model again on the stimulus the last [`Model::run`] wrote: a warm-up run (its
    /// VCD kept for `run` with `vcd`, else written to `/dev/null`), then `reps` timed ones;
    /// their seconds.
    pub fn time(&self, cycles: u64, reps: usize, vcd: bool) -> Result<Vec<f64>> {
        let dir = &self.scratch.0;
        let mut cmd = Command::new(&self.binary);
        cmd.arg(dir).arg(cycles.to_string()).arg(reps.to_string());
        if self.trace && vcd {
            cmd.arg(dir.join("trace.vcd"));
        }
        let out = cmd
            .output()
            .map_err(|e| Error::new(format!("cannot run {}: {e}", self.binary.display())))?;
        if !out.status.success() {
            return Err(Error::new(format!(
                "the Verilator model failed ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        let stdout = String::from_utf8_lossy(&out.stdout);
        let seconds: Vec<f64> = stdout
            .lines()
            .filter_map(|l| l.strip_prefix("seconds "))
            .map(|s| s.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| Error::new(format!("the Verilator model printed a bad time: {e}")))?;
        if seconds.len() != reps {
            return Err(Error::new(format!(
                "the Verilator model printed {} times for {reps} repetitions",
                seconds.len()
            )));
        }
        Ok(seconds)
    }

    /// The names of the pipelines the model holds, in order.
    pub fn pipelines(&self) -> Vec<&str> {
        self.shapes.iter().map(|s| s.name.as_str()).collect()
    }
}

/// Verilator's figures beside the kernel's in `glint bench --verilator`.
#[derive(Clone, Debug)]
pub struct Figures {
    /// `verilator --version`.
    pub version: String,
    /// The options the models were built with.
    pub flags: String,
    /// How the exported Verilog wrote the ROMs.
    pub roms: RomStyle,
    /// No trace: cycles per second.
    pub cycles_per_s: Rate,
    /// `--trace`, a VCD of every signal: cycles per second.
    pub vcd_cycles_per_s: Rate,
    /// Bytes of that VCD per cycle.
    pub vcd_bytes_per_cycle: f64,
    /// Results compared with glint's, code for code and cycle for cycle (both runs).
    pub results_compared: usize,
}

/// The two models `glint bench --verilator` measures, without and with `--trace`.
#[derive(Debug)]
pub struct Bench {
    version: String,
    roms: RomStyle,
    plain: Model,
    traced: Model,
}

impl Bench {
    /// Builds both models of `net` side by side (half a minute or so on two cores), its ROMs
    /// written in `roms`.
    pub fn build(verilator: &Path, net: &Netlist, roms: RomStyle) -> Result<Bench> {
        let version = version(verilator)?;
        let (plain, traced) = std::thread::scope(|s| {
            let traced = s.spawn(|| Model::build(verilator, &[net], roms, true));
            let plain = Model::build(verilator, &[net], roms, false);
            (plain, traced.join().expect("the build thread"))
        });
        Ok(Bench {
            version,
            roms,
            plain: plain?,
            traced: traced?,
        })
    }

    /// Runs both models once, the plain one on `stream` and the traced one on `small` (as the
    /// kernel's waveform runs), and checks every result against the kernel's.
    pub fn check(
        &self,
        net: &Netlist,
        program: &Program,
        stream: &Stream,
        small: &Stream,
    ) -> Result<Checked> {
        let mut checked = Checked::default();
        for (model, stream, cycles) in [
            (&self.plain, stream, &mut checked.cycles),
            (&self.traced, small, &mut checked.traced_cycles),
        ] {
            crate::interrupt::check()?;
            let glint = program.run_stream(stream, Options::default())?;
            let run = model.run(&[stream], glint.cycles, 1)?;
            compare(net, stream, &glint, &run.results[0])?;
            *cycles = glint.cycles;
            checked.results_compared += glint.out_cycles.len();
            if let Some(bytes) = run.vcd_bytes {
                checked.vcd_bytes_per_cycle = bytes as f64 / run.cycles as f64;
            }
        }
        Ok(checked)
    }

    /// One timed run of the plain or the traced model on the stream [`Bench::check`] ran it
    /// on (and wrote for it), as a measurement of `glint bench`'s rounds: cycles per second,
    /// timed inside the model.
    pub(super) fn timed(&self, traced: bool, checked: &Checked) -> super::Measure<'_> {
        let (model, cycles) = if traced {
            (&self.traced, checked.traced_cycles)
        } else {
            (&self.plain, checked.cycles)
        };
        Box::new(move || Ok(cycles as f64 / model.time(cycles, 1, false)?[0]))
    }

    /// The figures of a run: the check's and the two models' rates.
    pub(super) fn figures(&self, checked: Checked, plain: Rate, traced: Rate) -> Figures {
        Figures {
            version: self.version.clone(),
            flags: flags(false).join(" "),
            roms: self.roms,
            cycles_per_s: plain,
            vcd_cycles_per_s: traced,
            vcd_bytes_per_cycle: checked.vcd_bytes_per_cycle,
            results_compared: checked.results_compared,
        }
    }
}

/// What [`Bench::check`] found: the results compared, the cycles each model runs and the
/// traced model's VCD bytes.
#[derive(Clone, Copy, Debug, Default)]
pub struct Checked {
    results_compared: usize,
    cycles: u64,
    traced_cycles: u64,
    vcd_bytes_per_cycle: f64,
}

/// Checks Verilator's results against glint's run of the same stream: the same number of
/// results, each out on the same cycle with the same codes. An error names the first that
/// differs: its row, inputs, cycles and outputs on both sides.
pub fn compare(net: &Netlist, stream: &Stream, glint: &Run, verilator: &Results) -> Result<()> {
    let outputs = net.outputs.len();
    let inputs = net.inputs.len();
    let rows: Vec<usize> = (0..stream.rows()).filter(|&r| stream.valid[r]).collect();
    let describe_row = |k: usize| match rows.get(k) {
        Some(&row) => {
            let codes = &stream.codes[row * inputs..(row + 1) * inputs];
            let values: Vec<String> = net
                .inputs
                .iter()
                .zip(codes)
                .map(|(p, &c)| format!("{}={} ({c:#x})", p.name, p.format.decimal_of(c)))
                .collect();
            format!("result {k} (row {row}: {})", values.join(" "))
        }
        None => format!("result {k} (no valid row left for it)"),
    };
    let codes = |o: &[u64], k: usize| {
        net.outputs
            .iter()
            .zip(&o[k * outputs..(k + 1) * outputs])
            .map(|(p, &c)| format!("{}={c:#x}", p.name))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let err = |m: String| Err(Error::new(m).in_file(net.file.clone()));
    let common = glint.out_cycles.len().min(verilator.out_cycles.len());
    for k in 0..common {
        let same_codes = glint.outputs[k * outputs..(k + 1) * outputs]
            == verilator.outputs[k * outputs..(k + 1) * outputs];
        if glint.out_cycles[k] != verilator.out_cycles[k] || !same_codes {
            return err(format!(
                "Verilator differs from glint at {}: glint gives {} at cycle {}, Verilator {} at cycle {}",
                describe_row(k),
                codes(&glint.outputs, k),
                glint.out_cycles[k],
                codes(&verilator.outputs, k),
                verilator.out_cycles[k]
            ));
        }
    }
    if glint.out_cycles.len() != verilator.out_cycles.len() {
        let k = common;
        return err(format!(
            "Verilator gave {} results, glint {}; the first unmatched is {}",
            verilator.out_cycles.len(),
            glint.out_cycles.len(),
            describe_row(k)
        ));
    }
    Ok(())
}

/// Port names of pipeline `k` in the wrapper (and the C++ model).
fn in_port(k: usize, p: usize) -> String {
    format!("p{k}_i{p}")
}

fn out_port(k: usize, p: usize) -> String {
    format!("p{k}_o{p}")
}

/// The top module: every pipeline instantiated with ports of plain, safe names.
fn wrapper(nets: &[&Netlist]) -> String {
    let range = |w: u32| {
        if w == 1 {
            String::new()
        } else {
            format!("[{}:0] ", w - 1)
        }
    };
    let mut ports = vec!["    input  wire clk".to_string()];
    let mut body = String::new();
    for (k, net) in nets.iter().enumerate() {
        ports.push(format!("    input  wire p{k}_in_valid"));
        for (p, port) in net.inputs.iter().enumerate() {
            ports.push(format!(
                "    input  wire {}{}",
                range(port.format.width),
                in_port(k, p)
            ));
        }
        ports.push(format!("    output wire p{k}_out_valid"));
        for (p, port) in net.outputs.iter().enumerate() {
            ports.push(format!(
                "    output wire {}{}",
                range(port.format.width),
                out_port(k, p)
            ));
        }
        let ids = verilog::ports(net);
        let mut conns = vec![".clk(clk)".to_string(), format!(".in_valid(p{k}_in_valid)")];
        conns.extend(
            ids.inputs
                .iter()
                .enumerate()
                .map(|(p, id)| format!(".{id}({})", in_port(k, p))),
        );
        conns.push(format!(".out_valid(p{k}_out_valid)"));
        conns.extend(
            ids.outputs
                .iter()
                .enumerate()
                .map(|(p, id)| format!(".{id}({})", out_port(k, p))),
        );
        let _ = writeln!(
            body,
            "    {} p{k} ({});",
            verilog::module_name(net),
            conns.join(", ")
        );
    }
    format!(
        "// Generated by glint (glint bench --verilator): the pipelines side by side on one clock.\n`default_nettype none\nmodule {TOP} (\n{}\n);\n{body}endmodule\n",
        ports.join(",\n")
    )
}

/// The C++ testbench: reads `stim<k>.bin` (per row: `in_valid`, then each input code, as
/// little-endian 64-bit words), runs `cycles` cycles once untimed (writing `out<k>.bin`: per
/// result its cycle and output codes, and the VCD when traced) and `reps` times timed, printing
/// `seconds S` for each.
fn testbench(nets: &[&Netlist]) -> String {
    let mut load = String::new();
    let mut reset = String::new();
    let mut apply = String::new();
    let mut sample = String::new();
    let mut save = String::new();
    for (k, net) in nets.iter().enumerate() {
        let (ni, no) = (net.inputs.len(), net.outputs.len());
        let _ = writeln!(
            load,
            "    const std::vector<uint64_t> stim{k} = read_words(dir + \"/stim{k}.bin\");\n    const uint64_t rows{k} = stim{k}.size() / {};\n    std::vector<uint64_t> out{k}(cycles * {} + 1);\n    size_t n{k} = 0;",
            1 + ni,
            1 + no
        );
        let _ = writeln!(reset, "        n{k} = 0;");
        let mut set = format!("top->p{k}_in_valid = r[0];");
        for p in 0..ni {
            let _ = write!(set, " top->{} = r[{}];", in_port(k, p), p + 1);
        }
        let _ = writeln!(
            apply,
            "            if (c < rows{k}) {{ const uint64_t* r = &stim{k}[c * {}]; {set} }} else {{ top->p{k}_in_valid = 0; }}",
            1 + ni
        );
        let mut record = format!("out{k}[n{k}++] = c;");
        for p in 0..no {
            let _ = write!(record, " out{k}[n{k}++] = top->{};", out_port(k, p));
        }
        let _ = writeln!(
            sample,
            "            if (top->p{k}_out_valid) {{ {record} }}"
        );
        let _ = writeln!(
            save,
            "            write_words(dir + \"/out{k}.bin\", out{k}.data(), n{k});"
        );
    }
    format!(
        r#"// Generated by glint (glint bench --verilator). Usage: {TOP} DIR CYCLES REPS [VCD]
#include "V{TOP}.h"
#include "verilated.h"
#ifdef GLINT_TRACE
#include "verilated_vcd_c.h"
#endif
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

static std::vector<uint64_t> read_words(const std::string& path) {{
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) {{ std::fprintf(stderr, "cannot open %s\n", path.c_str()); std::exit(2); }}
    std::fseek(f, 0, SEEK_END);
    const long bytes = std::ftell(f);
    std::fseek(f, 0, SEEK_SET);
    std::vector<uint64_t> words(bytes / 8);
    if (std::fread(words.data(), 8, words.size(), f) != words.size()) {{
        std::fprintf(stderr, "cannot read %s\n", path.c_str()); std::exit(2);
    }}
    std::fclose(f);
    return words;
}}

static void write_words(const std::string& path, const uint64_t* words, size_t n) {{
    FILE* f = std::fopen(path.c_str(), "wb");
    if (!f || std::fwrite(words, 8, n, f) != n || std::fclose(f) != 0) {{
        std::fprintf(stderr, "cannot write %s\n", path.c_str()); std::exit(2);
    }}
}}

int main(int argc, char** argv) {{
    if (argc < 4) {{ std::fprintf(stderr, "usage: %s DIR CYCLES REPS [VCD]\n", argv[0]); return 2; }}
    const std::string dir = argv[1];
    const uint64_t cycles = std::strtoull(argv[2], nullptr, 10);
    const int reps = std::atoi(argv[3]);
    const char* vcd = argc > 4 ? argv[4] : nullptr;
{load}
    for (int rep = 0; rep <= reps; ++rep) {{
{reset}        auto context = std::make_unique<VerilatedContext>();
#ifdef GLINT_TRACE
        context->traceEverOn(true);
#endif
        auto top = std::make_unique<V{TOP}>(context.get());
#ifdef GLINT_TRACE
        auto tfp = std::make_unique<VerilatedVcdC>();
        top->trace(tfp.get(), 99);
        tfp->open(rep == 0 && vcd ? vcd : "/dev/null");
#endif
        top->clk = 0;
        const auto start = std::chrono::steady_clock::now();
        for (uint64_t c = 0; c < cycles; ++c) {{
{apply}            top->clk = 0;
            top->eval();
#ifdef GLINT_TRACE
            tfp->dump(10 * c + 5);
#endif
{sample}            top->clk = 1;
            top->eval();
#ifdef GLINT_TRACE
            tfp->dump(10 * c + 10);
#endif
        }}
#ifdef GLINT_TRACE
        tfp->close();
#endif
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        top->final();
        if (rep == 0) {{
{save}        }} else {{
            std::printf("seconds %.9f\n", seconds);
        }}
    }}
    return 0;
}}
"#
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_of(out_cycles: Vec<u64>, outputs: Vec<u64>) -> Run {
        Run {
            cycles: 0,
            stepped: 0,
            ops_evaluated: 0,
            counts: Vec::new(),
            out_cycles,
            outputs,
            misfits: Vec::new(),
        }
    }

    #[test]
    fn compare_names_the_first_difference() {
        let net = crate::netlist::load("fig5_exp2").unwrap();
        let stream = Stream {
            codes: vec![0, 0xf000, 0xe000],
            valid: vec![true, false, true],
        };
        let glint = run_of(vec![3, 5], vec![0x8000, 0x2000]);
        let same = Results {
            out_cycles: vec![3, 5],
            outputs: vec![0x8000, 0x2000],
        };
        compare(&net, &stream, &glint, &same).unwrap();
        let code = Results {
            out_cycles: vec![3, 5],
            outputs: vec![0x8000, 0x2001],
        };
        let e = compare(&net, &stream, &glint, &code)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("result 1 (row 2: x=-2 (0xe000))")
                && e.contains("glint gives y=0x2000 at cycle 5, Verilator y=0x2001 at cycle 5"),
            "{e}"
        );
        let late = Results {
            out_cycles: vec![4, 5],
            outputs: vec![0x8000, 0x2000],
        };
        let e = compare(&net, &stream, &glint, &late)
            .unwrap_err()
            .to_string();
        assert!(e.contains("result 0 (row 0: x=0 (0x0))"), "{e}");
        let short = Results {
            out_cycles: vec![3],
            outputs: vec![0x8000],
        };
        let e = compare(&net, &stream, &glint, &short)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("Verilator gave 1 results, glint 2; the first unmatched is result 1 (row 2"),
            "{e}"
        );
    }

    #[test]
    fn wrapper_and_testbench_name_every_port() {
        let a = crate::netlist::load("fig2_cosn").unwrap();
        let b = crate::netlist::load("fig5_exp2").unwrap();
        let v = wrapper(&[&a, &b]);
        assert!(v.contains("input  wire [15:0] p0_i0"), "{v}");
        assert!(v.contains("input  wire [9:0] p0_i1"), "{v}");
        assert!(v.contains("output wire [15:0] p1_o0"), "{v}");
        assert!(v.contains("fig2_cosn p0 (.clk(clk), .in_valid(p0_in_valid), .cos(p0_i0), .n(p0_i1), .out_valid(p0_out_valid), .spec(p0_o0));"), "{v}");
        let tb = testbench(&[&a, &b]);
        assert!(tb.contains("top->p0_i1 = r[2];") && tb.contains("top->p1_i0 = r[1];"));
        assert!(tb.contains("out1[n1++] = top->p1_o0;"));
    }
}
