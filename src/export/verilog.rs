//! Synthesizable Verilog-2005 from an elaborated netlist: one flat module named after the
//! pipeline, with ports `clk`, `in_valid`, each input port (its raw code), `out_valid` and each
//! output port. Each component writes its own logic ([`crate::component::Component::verilog`])
//! through an [`hdl::Writer`]; this module names the signals, declares them and puts the module
//! together. The conventions of the text are [`crate::hdl`]'s.

use crate::hdl::names::{self, Names};
use crate::hdl::{self, range, Writer};
use crate::netlist::{Netlist, Node, NodeId};
use std::fmt::Write;

pub use crate::hdl::RomStyle;

/// How to write the module.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Write each ROM as its own module, instantiated in the top one, as a flow that replaces
    /// ROMs by memory macros wants (and as glint's Yosys check uses to count ROMs apart).
    pub rom_modules: bool,
}

/// The Verilog of a netlist.
pub fn verilog(net: &Netlist, options: &Options) -> String {
    verilog_with_roms(net, options, RomStyle::Case)
}

/// The Verilog of a netlist, its ROMs written in `style`.
pub fn verilog_with_roms(net: &Netlist, options: &Options, style: RomStyle) -> String {
    Module::new(net, options, style).finish()
}

/// The module name `verilog` gives a netlist.
pub fn module_name(net: &Netlist) -> String {
    names::legal(&net.name)
}

/// The name `verilog` gives the module of ROM `node` when [`Options::rom_modules`] is set.
pub fn rom_module_name(net: &Netlist, node: &Node) -> String {
    hdl::rom_module(&module_name(net), &node.name)
}

/// The identifiers of a module's data ports, in netlist order.
#[derive(Clone, Debug, PartialEq)]
pub struct Ports {
    /// One per input port.
    pub inputs: Vec<String>,
    /// One per output port.
    pub outputs: Vec<String>,
}

/// The names `verilog` gives the ports (each port's own name unless it is a keyword), and the
/// namespace with them, `clk`, `in_valid` and `out_valid` taken.
fn claim_ports(net: &Netlist) -> (Ports, Names) {
    let mut names = Names::new();
    names.claim("clk");
    names.claim("in_valid");
    names.claim("out_valid");
    let inputs = net.inputs.iter().map(|p| names.claim(&p.name)).collect();
    let outputs = net.outputs.iter().map(|p| names.claim(&p.name)).collect();
    (Ports { inputs, outputs }, names)
}

/// The port identifiers of the module `verilog` writes, for testbenches and wrappers.
pub fn ports(net: &Netlist) -> Ports {
    claim_ports(net).0
}

/// The module being written: the netlist, the identifier of each of its signals, the body.
struct Module<'n> {
    net: &'n Netlist,
    /// Identifier of each signal.
    signal: Vec<String>,
    /// Identifier of each output port.
    outputs: Vec<String>,
    hdl: Writer,
}

impl<'n> Module<'n> {
    fn new(net: &'n Netlist, options: &Options, rom_style: RomStyle) -> Module<'n> {
        let module = module_name(net);
        // Ports keep their names (legal ones are unchanged), claimed before anything else.
        let (ports, mut names) = claim_ports(net);
        let mut signal = vec![String::new(); net.signals.len()];
        signal[net.in_valid as usize] = "in_valid".to_string();
        for (port, id) in net.inputs.iter().zip(&ports.inputs) {
            signal[port.signal as usize] = id.clone();
        }
        for node in &net.nodes {
            signal[node.output as usize] = names.claim(&node.name);
        }
        let mut hdl = Writer::new(&net.name, &module, names, rom_style, options.rom_modules);
        hdl.track("clk", 1);
        hdl.track(&signal[net.in_valid as usize], 1);
        for port in &net.inputs {
            hdl.track(&signal[port.signal as usize], port.format.width);
        }
        Module {
            net,
            signal,
            outputs: ports.outputs,
            hdl,
        }
    }

    fn finish(mut self) -> String {
        let net = self.net;
        let mut decls = String::new();
        for node in &net.nodes {
            let id = &self.signal[node.output as usize];
            let f = node.kind.format();
            let kind = if node.kind.is_register() {
                "reg "
            } else {
                "wire"
            };
            let _ = writeln!(decls, "    {kind} {}{id}; // {f}", range(f.width));
            self.hdl.track(id, f.width);
        }
        for n in 0..net.nodes.len() {
            self.node(n);
        }
        let hdl = &mut self.hdl;
        hdl.body.push_str("\n    // Ports.\n");
        let rhs = hdl.all(&self.signal[net.out_valid as usize]);
        hdl.assign("out_valid", &rhs);
        for (port, lhs) in net.outputs.iter().zip(&self.outputs) {
            let rhs = hdl.all(&self.signal[port.signal as usize]);
            hdl.assign(lhs, &rhs);
        }
        let (body, submodules) = self.hdl.finish();
        let mut text = String::new();
        let _ = writeln!(text, "// {}: {}", net.name, hdl::ascii(&net.doc));
        let _ = writeln!(
            text,
            "// Generated by glint {} (`glint export verilog`) from {}. Do not edit.",
            env!("CARGO_PKG_VERSION"),
            hdl::ascii(&net.file)
        );
        text.push_str(
            "//\n// Every signal holds the raw code of the fixed-point format written beside it\n\
             // (u<I>.<F> unsigned, s<I>.<F> two's complement, F fraction bits). One result enters\n\
             // per clock with in_valid; out_valid marks each result. Registers power on at their\n\
             // reset values (initial statements); there is no reset input.\n",
        );
        text.push_str("`default_nettype none\n\n");
        let _ = writeln!(text, "module {} (", module_name(net));
        let mut ports = vec![
            "    input  wire clk".to_string(),
            "    input  wire in_valid".to_string(),
        ];
        for p in &net.inputs {
            ports.push(format!(
                "    input  wire {}{} /* {} */",
                range(p.format.width),
                self.signal[p.signal as usize],
                p.format
            ));
        }
        ports.push("    output wire out_valid".to_string());
        for (p, id) in net.outputs.iter().zip(&self.outputs) {
            ports.push(format!(
                "    output wire {}{id} /* {} */",
                range(p.format.width),
                p.format
            ));
        }
        text.push_str(&ports.join(",\n"));
        text.push_str("\n);\n");
        text.push_str(&decls);
        text.push_str(&body);
        text.push_str("endmodule\n");
        if !submodules.is_empty() {
            // Verilator wants one module per file named after it; these belong with the top.
            text.push_str("\n/* verilator lint_off DECLFILENAME */");
            text.push_str(&submodules);
            text.push_str("/* verilator lint_on DECLFILENAME */\n");
        }
        text.push_str("\n`default_nettype wire\n");
        text
    }

    fn node(&mut self, n: NodeId) {
        let net = self.net;
        let node = &net.nodes[n];
        let y = &self.signal[node.output as usize];
        let ins: Vec<(String, _)> = node
            .inputs
            .iter()
            .map(|&s| {
                (
                    self.signal[s as usize].clone(),
                    net.signals[s as usize].format,
                )
            })
            .collect();
        let at = match node.origin.pos {
            Some(p) => format!("{}:{}", node.origin.file, p.line),
            None => node.origin.file.clone(),
        };
        let _ = writeln!(
            self.hdl.body,
            "\n    // {}: {} ({})",
            node.name,
            node.kind.component().verilog_comment(&ins),
            hdl::ascii(&at)
        );
        node.kind
            .component()
            .verilog(&mut self.hdl, y, &ins, &node.name);
    }
}
