//! Shared by the tests that run external HDL tools on glint's Verilog: finding the tools,
//! a generated testbench, and the comparison with glint's simulator.
#![allow(dead_code)] // each test file uses its own part

use glint::export::verilog;
use glint::netlist::Netlist;
use glint::sim::{self, NoTrace, Simulator};
use glint::stimulus::Stimulus;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Every shipped pipeline: the built-ins, and the files under `pipelines/` (which may include
/// ones that are not built in).
pub fn shipped() -> Vec<Netlist> {
    let mut nets: Vec<Netlist> = glint::builtin::BUILTINS
        .iter()
        .map(|b| glint::netlist::load(b.name).unwrap())
        .collect();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("pipelines");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    for file in files {
        let net = glint::netlist::load(file.to_str().unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        if !nets.iter().any(|n| n.name == net.name) {
            nets.push(net);
        }
    }
    nets
}

/// Elaborates pipeline text written to `dir/<name>.ron`.
pub fn load_text(dir: &Path, name: &str, text: &str) -> Netlist {
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(&path, text).unwrap();
    glint::netlist::load(path.to_str().unwrap()).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// A pipeline whose names are Verilog keywords or clash once the hierarchy is flattened
/// (`exp2.mul` and a top-level `exp2__mul`), written to `dir`.
pub fn awkward_names(dir: &Path) -> Netlist {
    std::fs::write(
        dir.join("inner.ron"),
        r#"Pipeline(name: "inner", inputs: [(name: "x", format: "s4.4")],
            outputs: [(name: "y", format: "s4.4", from: "mul")], out_valid: "reg",
            components: [
                Const(name: "k", format: "s4.4", value: -1.5),
                Mul(name: "mul", a: "x", b: "k", format: "s4.4", round: HalfUp, overflow: Saturate),
                Reg(name: "reg", d: "in_valid"),
            ])"#,
    )
    .unwrap();
    load_text(
        dir,
        "module",
        r#"Pipeline(name: "module",
            inputs: [(name: "input", format: "s4.4"), (name: "wire", format: "u1.0")],
            outputs: [
                (name: "output", format: "s4.4", from: "exp2__mul"),
                (name: "begin", format: "s4.4", from: "exp2.y"),
                (name: "logic", format: "s4.4", from: "case"),
            ],
            out_valid: "exp2.out_valid",
            components: [
                Instance(name: "exp2", pipeline: "inner.ron", inputs: {"in_valid": "in_valid", "x": "input"}),
                Add(name: "exp2__mul", a: "input", b: "exp2.y", format: "s4.4", round: Truncate, overflow: Wrap),
                Reg(name: "always", d: "exp2__mul", en: "wire"),
                Mux(name: "case", sel: "wire", inputs: ["always", "exp2__mul"]),
                Const(name: "unused", format: "u2.0", value: 1.0),
            ])"#,
    )
}

#[allow(unused_imports)] // each test file uses its own part
pub use super::{temp_dir as scratch, tool};

/// Runs a command, panicking with its output unless it succeeds; returns stdout and stderr.
pub fn run(cmd: &mut Command) -> (String, String) {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{stdout}\n{stderr}",
        out.status
    );
    (stdout, stderr)
}

/// Hexadecimal of a row of fields (code, width), most significant first.
fn pack_hex(fields: &[(u64, u32)]) -> String {
    let mut bits: Vec<bool> = Vec::new();
    for &(code, width) in fields {
        bits.extend((0..width).rev().map(|i| (code >> i) & 1 == 1));
    }
    let pad = (4 - bits.len() % 4) % 4;
    let mut padded = vec![false; pad];
    padded.extend(bits);
    padded
        .chunks(4)
        .map(|c| {
            let nibble = c.iter().fold(0u32, |acc, &b| acc << 1 | b as u32);
            char::from_digit(nibble, 16).unwrap()
        })
        .collect()
}

/// What the testbench prints.
#[derive(Clone, Copy, PartialEq)]
pub enum Observe {
    /// A line per result (when `out_valid` is 1): the cycle and every output.
    Results,
    /// A line per cycle: the cycle, `out_valid` and every output.
    EveryCycle,
}

/// A testbench that applies `stimulus` one row per clock (`in_valid` from the row), keeps the
/// last row's inputs with `in_valid` low for `drain` more cycles, and writes what `observe`
/// says to `out.txt`. Inputs change and outputs are sampled between clock edges, as in glint.
pub fn testbench(net: &Netlist, stimulus: &Stimulus, drain: usize, observe: Observe) -> String {
    let ports = verilog::ports(net);
    let module = verilog::module_name(net);
    let rows = stimulus.rows.len();
    let row_width: u32 = 1 + net.inputs.iter().map(|p| p.format.width).sum::<u32>();
    let range = |w: u32| {
        if w == 1 {
            String::new()
        } else {
            format!("[{}:0] ", w - 1)
        }
    };
    let mut tb = String::from("`default_nettype none\nmodule glint_tb;\n");
    tb.push_str("    reg clk;\n    reg in_valid;\n");
    for (p, id) in net.inputs.iter().zip(&ports.inputs) {
        let _ = writeln!(tb, "    reg {}{id};", range(p.format.width));
    }
    tb.push_str("    wire out_valid;\n");
    for (p, id) in net.outputs.iter().zip(&ports.outputs) {
        let _ = writeln!(tb, "    wire {}{id};", range(p.format.width));
    }
    let _ = writeln!(
        tb,
        "    reg [{}:0] glint_tb_stim [0:{}];\n    integer glint_tb_cycle;\n    integer glint_tb_fd;",
        row_width - 1,
        rows.max(1) - 1
    );
    let mut conns = vec![".clk(clk)".to_string(), ".in_valid(in_valid)".to_string()];
    conns.extend(ports.inputs.iter().map(|id| format!(".{id}({id})")));
    conns.push(".out_valid(out_valid)".into());
    conns.extend(ports.outputs.iter().map(|id| format!(".{id}({id})")));
    let _ = writeln!(tb, "    {module} dut ({});", conns.join(", "));
    let fields: Vec<String> = std::iter::once("in_valid".to_string())
        .chain(ports.inputs.iter().cloned())
        .collect();
    let (format, values) = match observe {
        Observe::Results => (
            format!("%0d{}", " %h".repeat(ports.outputs.len())),
            ports.outputs.join(", "),
        ),
        Observe::EveryCycle => (
            format!("%0d %h{}", " %h".repeat(ports.outputs.len())),
            std::iter::once("out_valid".to_string())
                .chain(ports.outputs.iter().cloned())
                .collect::<Vec<_>>()
                .join(", "),
        ),
    };
    let print = format!(
        "$fwrite(glint_tb_fd, \"{format}\\n\", glint_tb_cycle{}{values});",
        if values.is_empty() { "" } else { ", " }
    );
    let print = match observe {
        Observe::Results => format!("if (out_valid) {print}"),
        Observe::EveryCycle => print,
    };
    let _ = write!(
        tb,
        "    initial begin\n        $readmemh(\"stim.hex\", glint_tb_stim);\n        glint_tb_fd = $fopen(\"out.txt\", \"w\");\n        clk = 1'b0;\n        in_valid = 1'b0;\n        for (glint_tb_cycle = 0; glint_tb_cycle < {}; glint_tb_cycle = glint_tb_cycle + 1) begin\n            if (glint_tb_cycle < {rows}) {{{}}} = glint_tb_stim[glint_tb_cycle];\n            else in_valid = 1'b0;\n            #1;\n            {print}\n            #1 clk = 1'b1;\n            #1 clk = 1'b0;\n        end\n        $fclose(glint_tb_fd);\n        $finish;\n    end\nendmodule\n",
        rows + drain,
        fields.join(", ")
    );
    tb
}

/// The stimulus file the testbench reads.
pub fn stimulus_hex(net: &Netlist, stimulus: &Stimulus) -> String {
    let mut text = String::new();
    for row in &stimulus.rows {
        let mut fields = vec![(row.valid as u64, 1)];
        fields.extend(
            row.codes
                .iter()
                .zip(&net.inputs)
                .map(|(&c, p)| (c, p.format.width)),
        );
        text.push_str(&pack_hex(&fields));
        text.push('\n');
    }
    text
}

/// Compiles `verilog_files` with the testbench in `dir` and runs it with Icarus Verilog;
/// returns the lines of `out.txt`, each split into hexadecimal fields after the cycle.
pub fn icarus(
    dir: &Path,
    iverilog: &Path,
    verilog_files: &[PathBuf],
    tb: &str,
    stim: &str,
) -> Vec<(u64, Vec<String>)> {
    std::fs::write(dir.join("glint_tb.v"), tb).unwrap();
    std::fs::write(dir.join("stim.hex"), stim).unwrap();
    let vvp = iverilog.with_file_name("vvp");
    let (_, warnings) = run(Command::new(iverilog)
        .current_dir(dir)
        .args(["-g2005", "-Wall", "-o", "sim.vvp", "glint_tb.v"])
        .args(verilog_files));
    assert!(
        warnings.trim().is_empty(),
        "iverilog -Wall warned:\n{warnings}"
    );
    run(Command::new(vvp).current_dir(dir).args(["-n", "sim.vvp"]));
    let out = std::fs::read_to_string(dir.join("out.txt")).unwrap();
    out.lines()
        .map(|line| {
            let mut fields = line.split_whitespace();
            let cycle = fields.next().unwrap().parse().unwrap();
            (cycle, fields.map(str::to_string).collect())
        })
        .collect()
}

/// A field printed by the testbench as a code (`None` when it holds x or z).
pub fn code(field: &str) -> Option<u64> {
    u64::from_str_radix(field, 16).ok()
}

/// Writes the exported Verilog of `net` to `dir/<module>.v`.
pub fn export(net: &Netlist, dir: &Path, options: &verilog::Options) -> PathBuf {
    let path = dir.join(format!("{}.v", verilog::module_name(net)));
    std::fs::write(&path, verilog::verilog(net, options)).unwrap();
    path
}

/// The inputs of stimulus row `row`, for messages.
pub fn describe_row(net: &Netlist, stimulus: &Stimulus, row: usize) -> String {
    net.inputs
        .iter()
        .zip(&stimulus.rows[row].codes)
        .map(|(p, &c)| format!("{}={:#x} ({})", p.name, c, p.format.decimal_of(c)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Runs `net` on `stimulus` in glint and in Icarus Verilog (from `verilog_files`) and checks
/// that every result comes out on the same cycle with the same codes. Returns the latency.
pub fn check_results(
    net: &Netlist,
    stimulus: &Stimulus,
    dir: &Path,
    iverilog: &Path,
    verilog_files: &[PathBuf],
) -> u64 {
    let outcome = sim::run(net, stimulus, &mut NoTrace, None).unwrap();
    let drain = net.registers.len() + 2;
    let tb = testbench(net, stimulus, drain, Observe::Results);
    let lines = icarus(
        dir,
        iverilog,
        verilog_files,
        &tb,
        &stimulus_hex(net, stimulus),
    );
    for (i, result) in outcome.results.iter().enumerate() {
        let row = result.row;
        let Some((cycle, fields)) = lines.get(i) else {
            panic!(
                "{}: Icarus gave {} results, glint {}; the first missing is row {row} ({})",
                net.name,
                lines.len(),
                outcome.results.len(),
                describe_row(net, stimulus, row)
            );
        };
        let got: Vec<Option<u64>> = fields.iter().map(|f| code(f)).collect();
        let want: Vec<Option<u64>> = result.outputs.iter().map(|&c| Some(c)).collect();
        assert!(
            *cycle == result.out_cycle && got == want,
            "{}: first differing row {row} ({}): glint gives {:?} at cycle {} (latency {}), Icarus {:?} at cycle {cycle}",
            net.name,
            describe_row(net, stimulus, row),
            result.outputs.iter().map(|c| format!("{c:#x}")).collect::<Vec<_>>(),
            result.out_cycle,
            result.out_cycle - result.in_cycle,
            fields
        );
    }
    assert_eq!(
        lines.len(),
        outcome.results.len(),
        "{}: Icarus gave more results than glint",
        net.name
    );
    let (lo, hi) = outcome.latency().expect("results");
    assert_eq!(lo, hi, "{}: latency varies", net.name);
    hi
}

/// Runs `net` clock by clock in glint and in Icarus Verilog and checks `out_valid` and every
/// output on every cycle, registers and combinational paths alike.
pub fn check_every_cycle(
    net: &Netlist,
    stimulus: &Stimulus,
    dir: &Path,
    iverilog: &Path,
    verilog_files: &[PathBuf],
    context: &str,
) {
    let drain = 4;
    let tb = testbench(net, stimulus, drain, Observe::EveryCycle);
    let lines = icarus(
        dir,
        iverilog,
        verilog_files,
        &tb,
        &stimulus_hex(net, stimulus),
    );
    let mut sim = Simulator::new(net);
    let cycles = stimulus.rows.len() + drain;
    assert_eq!(
        lines.len(),
        cycles,
        "{context}: Icarus printed {} cycles",
        lines.len()
    );
    for (cycle, (printed, fields)) in lines.iter().enumerate() {
        assert_eq!(*printed, cycle as u64);
        match stimulus.rows.get(cycle) {
            Some(row) => {
                for (p, &c) in row.codes.iter().enumerate() {
                    sim.set_input(p, c);
                }
                sim.set_valid(row.valid);
            }
            None => sim.set_valid(false),
        }
        sim.settle();
        let mut want = vec![("out_valid".to_string(), sim.value(net.out_valid))];
        want.extend(
            net.outputs
                .iter()
                .map(|p| (p.name.clone(), sim.value(p.signal))),
        );
        for ((name, value), field) in want.iter().zip(fields) {
            if code(field) != Some(*value) {
                let row = cycle.min(stimulus.rows.len() - 1);
                panic!(
                    "{context}: cycle {cycle} (row {row}: {}): `{name}` is {value:#x} in glint, {field} in Icarus",
                    describe_row(net, stimulus, row)
                );
            }
        }
        sim.clock();
    }
}
