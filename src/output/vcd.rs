//! VCD waveforms for GTKWave, written through the `vcd` crate.
//!
//! Layout: a top scope named after the pipeline with `clk`, `in_valid`, the ports and
//! `out_valid`; inside it one scope per component (nested by instance) holding its input ports
//! and its output port, each a vector of its real width. A port that is another component's
//! output shares that signal's identifier, so every value is written once. Values are written
//! only when they change; identifiers follow signal order and there is no date, so the same run
//! gives the same bytes. One clock period is 10 ns: the rising edge at 10·c starts cycle c.

use crate::error::{Error, Result};
use crate::netlist::{Netlist, SignalId};
use crate::sim::Trace;
use bitvec::prelude::*;
use std::io::Write;
use vcd::{IdCode, TimescaleUnit, Value, VarType};

/// Nanoseconds per clock cycle in the waveform.
pub const PERIOD_NS: u64 = 10;

/// A scope of the waveform: its variables (name, signal) and sub-scopes, in insertion order.
#[derive(Default)]
struct Scope {
    vars: Vec<(String, SignalId)>,
    children: Vec<(String, Scope)>,
}

impl Scope {
    fn child(&mut self, path: &[&str]) -> &mut Scope {
        let Some((first, rest)) = path.split_first() else {
            return self;
        };
        let index = match self.children.iter().position(|(n, _)| n == first) {
            Some(i) => i,
            None => {
                self.children.push((first.to_string(), Scope::default()));
                self.children.len() - 1
            }
        };
        self.children[index].1.child(rest)
    }
}

/// Writes a netlist's waveform as it is simulated.
pub struct VcdTrace<W: Write> {
    writer: vcd::Writer<W>,
    widths: Vec<u32>,
    previous: Vec<u64>,
    clk: IdCode,
    error_name: String,
}

fn id_of(signal: SignalId) -> IdCode {
    IdCode::from(signal as u64 + 1)
}

impl<W: Write> VcdTrace<W> {
    /// Writes the header for `netlist` to `out`; `name` labels write errors.
    pub fn new(out: W, netlist: &Netlist, name: &str) -> Result<VcdTrace<W>> {
        let io = |e: std::io::Error| {
            Error::new(format!("cannot write the waveform: {e}")).in_file(name.to_string())
        };
        let mut root = Scope::default();
        root.vars.push(("in_valid".into(), netlist.in_valid));
        root.vars
            .extend(netlist.inputs.iter().map(|p| (p.name.clone(), p.signal)));
        root.vars
            .extend(netlist.outputs.iter().map(|p| (p.name.clone(), p.signal)));
        root.vars.push(("out_valid".into(), netlist.out_valid));
        for alias in &netlist.aliases {
            let path: Vec<&str> = alias.name.split('.').collect();
            let (var, scope) = path.split_last().expect("non-empty name");
            root.child(scope).vars.push((var.to_string(), alias.signal));
        }
        for node in &netlist.nodes {
            let path: Vec<&str> = node.name.split('.').collect();
            let scope = root.child(&path);
            for (port, &signal) in node.input_ports.iter().zip(&node.inputs) {
                scope.vars.push((port.clone(), signal));
            }
            scope
                .vars
                .push((node.kind.output_port().to_string(), node.output));
        }
        let mut writer = vcd::Writer::new(out);
        let header = |w: &mut vcd::Writer<W>| -> std::io::Result<IdCode> {
            w.comment(&format!(
                "glint {}: pipeline {} ({})",
                env!("CARGO_PKG_VERSION"),
                netlist.name,
                netlist.file
            ))?;
            w.timescale(1, TimescaleUnit::NS)?;
            w.add_module(&netlist.name)?;
            let clk = IdCode::FIRST;
            w.var_def(VarType::Wire, 1, clk, "clk", None)?;
            write_scope(w, &root, netlist)?;
            w.upscope()?;
            w.enddefinitions()?;
            Ok(clk)
        };
        let clk = header(&mut writer).map_err(io)?;
        Ok(VcdTrace {
            writer,
            widths: netlist.signals.iter().map(|s| s.format.width).collect(),
            previous: Vec::new(),
            clk,
            error_name: name.to_string(),
        })
    }

    fn change(&mut self, signal: usize, code: u64) -> std::io::Result<()> {
        let width = self.widths[signal] as usize;
        let id = id_of(signal as SignalId);
        if width == 1 {
            self.writer.change_scalar(id, code & 1 == 1)
        } else {
            let bits = code.view_bits::<Lsb0>();
            self.writer
                .change_vector(id, bits[..width].iter().rev().map(|b| Value::from(*b)))
        }
    }

    fn write_cycle(&mut self, cycle: u64, values: &[u64]) -> std::io::Result<()> {
        self.writer.timestamp(cycle * PERIOD_NS)?;
        if self.previous.is_empty() {
            self.writer.begin(vcd::SimulationCommand::Dumpvars)?;
            self.writer.change_scalar(self.clk, Value::V1)?;
            for (s, &v) in values.iter().enumerate() {
                self.change(s, v)?;
            }
            self.writer.end()?;
            self.previous = values.to_vec();
        } else {
            self.writer.change_scalar(self.clk, Value::V1)?;
            for (s, &v) in values.iter().enumerate() {
                if v != self.previous[s] {
                    self.change(s, v)?;
                    self.previous[s] = v;
                }
            }
        }
        self.writer.timestamp(cycle * PERIOD_NS + PERIOD_NS / 2)?;
        self.writer.change_scalar(self.clk, Value::V0)
    }
}

fn write_scope<W: Write>(
    w: &mut vcd::Writer<W>,
    scope: &Scope,
    netlist: &Netlist,
) -> std::io::Result<()> {
    for (name, signal) in &scope.vars {
        let width = netlist.signals[*signal as usize].format.width;
        w.var_def(VarType::Wire, width, id_of(*signal), name, None)?;
    }
    for (name, child) in &scope.children {
        w.add_module(name)?;
        write_scope(w, child, netlist)?;
        w.upscope()?;
    }
    Ok(())
}

impl<W: Write> Trace for VcdTrace<W> {
    fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()> {
        self.write_cycle(cycle, values).map_err(|e| {
            Error::new(format!("cannot write the waveform: {e}")).in_file(self.error_name.clone())
        })
    }

    fn finish(&mut self, cycles: u64) -> Result<()> {
        let end = |w: &mut vcd::Writer<W>| -> std::io::Result<()> {
            w.timestamp(cycles * PERIOD_NS)?;
            w.flush()
        };
        end(&mut self.writer).map_err(|e| {
            Error::new(format!("cannot write the waveform: {e}")).in_file(self.error_name.clone())
        })
    }
}
