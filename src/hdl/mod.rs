//! Synthesizable Verilog-2005 from an elaborated netlist: one flat module named after the
//! pipeline, with ports `clk`, `in_valid`, each input port (its raw code), `out_valid` and each
//! output port.
//!
//! Every signal is a plain unsigned vector holding its raw code. Arithmetic happens in explicitly
//! sized two's complement intermediates, wide enough to hold the exact result: operands are
//! sign- or zero-extended by concatenation (never by Verilog's context rules), and the only
//! signed operations are comparisons and `>>>` on values declared or cast `$signed` on both sides.
//! Rounding, overflow and the reads past the end of a table follow each component's `eval`:
//! `Truncate` drops bits (an arithmetic shift, floor), `HalfUp` adds half an LSB first,
//! `Saturate` clamps, `Wrap` keeps the low bits; multiplexers, ROMs and the priority encoder
//! give what the simulator gives for every select. Registers take their power-on value in an
//! `initial` statement (no reset input), which Icarus Verilog, Verilator and Yosys all honour.
//!
//! Bits that are computed but never read are gathered into one wire named `unused`, so that
//! `verilator --lint-only -Wall` passes without waivers.

pub mod names;

use crate::format::{Format, Overflow, Round};
use crate::netlist::{Netlist, Node, NodeId};
use names::Names;
use std::collections::HashMap;
use std::fmt::Write;

/// How to write the module.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Write each ROM as its own module, instantiated in the top one, as a flow that replaces
    /// ROMs by memory macros wants (and as glint's Yosys check uses to count ROMs apart).
    pub rom_modules: bool,
}

/// How ROMs are written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RomStyle {
    /// A function with a case statement: what synthesis tools read as a ROM.
    #[default]
    Case,
    /// A memory array given its words in an `initial` block, read by index (guarded, 0 past
    /// the last word): the form a simulator turns into a table lookup. Verilator 5 compiles a
    /// case statement into a tree of branches on the address bits instead, about 20 times
    /// slower on Fig. 2.
    Array,
}

/// The Verilog of a netlist.
pub fn verilog(net: &Netlist, options: &Options) -> String {
    verilog_with_roms(net, options, RomStyle::Case)
}

/// The Verilog of a netlist, its ROMs written in `style`.
pub fn verilog_with_roms(net: &Netlist, options: &Options, style: RomStyle) -> String {
    Writer::new(net, options, style).finish()
}

/// The module name `verilog` gives a netlist.
pub fn module_name(net: &Netlist) -> String {
    names::legal(&net.name)
}

/// The name `verilog` gives the module of ROM `node` when [`Options::rom_modules`] is set.
pub fn rom_module_name(net: &Netlist, node: &Node) -> String {
    format!("{}__rom__{}", module_name(net), names::legal(&node.name))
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

/// How a result that does not fit is limited.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Limit {
    /// Keep the low bits.
    Wrap,
    /// Clamp to [min, max], integers of the output format.
    Clamp { min: i128, max: i128 },
}

impl Limit {
    pub(crate) fn of(overflow: Overflow, out: Format) -> Limit {
        match overflow {
            Overflow::Wrap => Limit::Wrap,
            Overflow::Saturate => Limit::Clamp {
                min: out.min_int(),
                max: out.max_int(),
            },
        }
    }
}

/// A declared vector and which of its bits something reads.
struct Tracked {
    width: u32,
    read: Vec<bool>,
}

pub struct Writer<'n> {
    pub(crate) net: &'n Netlist,
    pub(crate) options: &'n Options,
    pub(crate) rom_style: RomStyle,
    pub(crate) names: Names,
    module: String,
    /// Identifier of each signal.
    signal: Vec<String>,
    /// Identifier of each output port.
    outputs: Vec<String>,
    tracked: HashMap<String, Tracked>,
    /// Declaration order of tracked identifiers, for a deterministic `unused` list.
    order: Vec<String>,
    pub(crate) body: String,
    pub(crate) submodules: String,
}

/// Bits of the narrowest two's complement vector holding every integer of `f`.
pub(crate) fn signed_width(f: Format) -> u32 {
    f.width + u32::from(!f.signed)
}

/// `[w-1:0] ` for vectors, nothing for scalars.
pub(crate) fn range(width: u32) -> String {
    if width == 1 {
        String::new()
    } else {
        format!("[{}:0] ", width - 1)
    }
}

/// Hexadecimal digits of the two's complement of `value` in `width` bits.
pub(crate) fn hex_digits(width: u32, value: i128) -> String {
    let bit = |i: u32| -> bool {
        if i < 127 {
            (value >> i) & 1 == 1
        } else {
            value < 0
        }
    };
    let digits = width.div_ceil(4);
    (0..digits)
        .rev()
        .map(|d| {
            let nibble = (0..4)
                .filter(|&k| 4 * d + k < width && bit(4 * d + k))
                .fold(0u32, |acc, k| acc | 1 << k);
            char::from_digit(nibble, 16).expect("a nibble")
        })
        .collect()
}

/// An unsigned literal: `value` (two's complement) in `width` bits.
pub(crate) fn lit(width: u32, value: i128) -> String {
    format!("{width}'h{}", hex_digits(width, value))
}

/// A signed literal, for comparisons with `$signed` operands.
pub(crate) fn slit(width: u32, value: i128) -> String {
    format!("{width}'sh{}", hex_digits(width, value))
}

/// The literal 2^k in `width` bits (k may exceed 127).
pub(crate) fn pow2_lit(width: u32, k: u32) -> String {
    let digits = width.div_ceil(4);
    let text: String = (0..digits)
        .rev()
        .map(|d| {
            if k / 4 == d {
                char::from_digit(1 << (k % 4), 16).expect("a nibble")
            } else {
                '0'
            }
        })
        .collect();
    format!("{width}'h{text}")
}

/// `n` zero bits, or nothing.
pub(crate) fn zeros(n: u32) -> Option<String> {
    (n > 0).then(|| format!("{n}'h0"))
}

/// A concatenation of the parts given; a single part stands alone.
pub(crate) fn concat(parts: impl IntoIterator<Item = Option<String>>) -> String {
    let parts: Vec<String> = parts.into_iter().flatten().collect();
    if parts.len() == 1 {
        parts.into_iter().next().expect("one part")
    } else {
        format!("{{{}}}", parts.join(", "))
    }
}

/// Integer range of a `width`-bit two's complement vector, clamped to what i128 holds.
pub(crate) fn int_range(width: u32) -> (i128, i128) {
    if width >= 127 {
        (i128::MIN, i128::MAX)
    } else {
        (-(1i128 << (width - 1)), (1i128 << (width - 1)) - 1)
    }
}

/// The text with every character outside printable ASCII replaced, for comments.
fn ascii(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            '·' | '×' => '*',
            '−' | '–' | '—' => '-',
            c if c.is_ascii_graphic() || c == ' ' => c,
            _ => '?',
        })
        .collect::<String>()
        .replace('→', "->")
}

impl<'n> Writer<'n> {
    fn new(net: &'n Netlist, options: &'n Options, rom_style: RomStyle) -> Writer<'n> {
        let module = module_name(net);
        // Ports keep their names (legal ones are unchanged), claimed before anything else.
        let (ports, mut names) = claim_ports(net);
        let mut signal = vec![String::new(); net.signals.len()];
        signal[net.in_valid as usize] = "in_valid".to_string();
        for (port, id) in net.inputs.iter().zip(&ports.inputs) {
            signal[port.signal as usize] = id.clone();
        }
        let outputs = ports.outputs;
        for node in &net.nodes {
            signal[node.output as usize] = names.claim(&node.name);
        }
        let mut writer = Writer {
            net,
            options,
            rom_style,
            names,
            module,
            signal,
            outputs,
            tracked: HashMap::new(),
            order: Vec::new(),
            body: String::new(),
            submodules: String::new(),
        };
        writer.track("clk", 1);
        writer.track(&writer.signal[net.in_valid as usize].clone(), 1);
        for port in &net.inputs {
            let id = writer.signal[port.signal as usize].clone();
            writer.track(&id, port.format.width);
        }
        writer
    }

    pub(crate) fn track(&mut self, id: &str, width: u32) {
        self.tracked.insert(
            id.to_string(),
            Tracked {
                width,
                read: vec![false; width as usize],
            },
        );
        self.order.push(id.to_string());
    }

    pub(crate) fn width(&self, id: &str) -> u32 {
        self.tracked[id].width
    }

    /// Reads every bit of `id`.
    pub(crate) fn all(&mut self, id: &str) -> String {
        let t = self.tracked.get_mut(id).expect("declared");
        t.read.iter_mut().for_each(|b| *b = true);
        id.to_string()
    }

    /// Reads bits `hi..=lo` of `id`.
    pub(crate) fn bits(&mut self, id: &str, hi: u32, lo: u32) -> String {
        let t = self.tracked.get_mut(id).expect("declared");
        let width = t.width;
        assert!(hi < width && lo <= hi, "bits {hi}:{lo} of {id}");
        t.read[lo as usize..=hi as usize]
            .iter_mut()
            .for_each(|b| *b = true);
        if lo == 0 && hi + 1 == width {
            id.to_string()
        } else if hi == lo {
            format!("{id}[{hi}]")
        } else {
            format!("{id}[{hi}:{lo}]")
        }
    }

    /// The top bit of `id`.
    pub(crate) fn msb(&mut self, id: &str) -> String {
        let w = self.width(id);
        self.bits(id, w - 1, w - 1)
    }

    /// `n` copies of the top bit of `id`, or nothing.
    pub(crate) fn sign_copies(&mut self, id: &str, n: u32) -> Option<String> {
        (n > 0).then(|| {
            let msb = self.msb(id);
            if n == 1 {
                msb
            } else {
                format!("{{{n}{{{msb}}}}}")
            }
        })
    }

    /// `id`, a `width`-bit two's complement vector, sign-extended to `to` bits.
    pub(crate) fn sign_extend(&mut self, id: &str, to: u32) -> String {
        let w = self.width(id);
        assert!(to >= w);
        let copies = self.sign_copies(id, to - w);
        let whole = self.all(id);
        concat([copies, Some(whole)])
    }

    /// The integer the code on `id` stands for in format `f`, in `to` bits.
    pub(crate) fn int_of(&mut self, id: &str, f: Format, to: u32) -> String {
        if f.signed {
            self.sign_extend(id, to)
        } else {
            assert!(to >= f.width);
            let whole = self.all(id);
            concat([zeros(to - f.width), Some(whole)])
        }
    }

    /// The integer of `id` in format `f`, times 2^shift, in `to` bits.
    pub(crate) fn aligned(&mut self, id: &str, f: Format, shift: u32, to: u32) -> String {
        let int = self.int_of(id, f, to - shift);
        concat([Some(int), zeros(shift)])
    }

    /// Declares a helper vector for the component whose output is `owner`.
    pub(crate) fn helper(&mut self, owner: &str, what: &str, width: u32, signed: bool) -> String {
        let id = self.names.claim(&format!("{owner}__{what}"));
        let sign = if signed { "signed " } else { "" };
        let _ = writeln!(self.body, "    wire {sign}{}{id};", range(width));
        self.track(&id, width);
        id
    }

    pub(crate) fn assign(&mut self, lhs: &str, rhs: &str) {
        let _ = writeln!(self.body, "    assign {lhs} = {rhs};");
    }

    /// Emits `dest = fit(rescale(src))`: `src` holds a `width`-bit two's complement integer with
    /// `from_frac` fraction bits; the result is `out`'s code, rounded and limited as asked.
    /// This is `Format::requantize` (or `Sat::eval` with a clamp range) in gates.
    pub(crate) fn requantize(
        &mut self,
        dest: &str,
        src: &str,
        from_frac: i32,
        out: Format,
        round: Round,
        limit: Limit,
    ) {
        let width = self.width(src);
        let shift = from_frac - out.frac;
        let q = if shift > 0 {
            let shift = shift as u32;
            let (t, w1) = match round {
                Round::Truncate => {
                    let w1 = width.max(shift + 1);
                    if w1 == width {
                        (src.to_string(), w1)
                    } else {
                        let t = self.helper(dest, "ext", w1, false);
                        let ext = self.sign_extend(src, w1);
                        self.assign(&t, &ext);
                        (t, w1)
                    }
                }
                Round::HalfUp => {
                    let w1 = width.max(shift + 1) + 1;
                    let t = self.helper(dest, "round", w1, false);
                    let ext = self.sign_extend(src, w1);
                    self.assign(&t, &format!("{ext} + {}", pow2_lit(w1, shift - 1)));
                    (t, w1)
                }
            };
            let q = self.helper(dest, "q", w1 - shift, false);
            let kept = self.bits(&t, w1 - 1, shift);
            self.assign(&q, &kept);
            q
        } else if shift < 0 {
            let k = (-shift) as u32;
            let q = self.helper(dest, "q", width + k, false);
            let whole = self.all(src);
            self.assign(&q, &concat([Some(whole), zeros(k)]));
            q
        } else {
            src.to_string()
        };
        self.fit(dest, &q, out, limit);
    }

    /// Emits `dest = out's code of the integer on q`, limited as asked.
    pub(crate) fn fit(&mut self, dest: &str, q: &str, out: Format, limit: Limit) {
        let wq = self.width(q);
        let w = out.width;
        let (qmin, qmax) = int_range(wq);
        let code = |int: i128| lit(w, out.code_of(int) as i128);
        match limit {
            // Every value is out of range on one side: the output is a constant (and q is
            // left to the `unused` sink).
            Limit::Clamp { min, .. } if min > qmax => self.assign(dest, &code(min)),
            Limit::Clamp { max, .. } if max < qmin => self.assign(dest, &code(max)),
            _ => {
                let mut expr = if wq >= w {
                    self.bits(q, w - 1, 0)
                } else {
                    self.sign_extend(q, w)
                };
                if let Limit::Clamp { min, max } = limit {
                    if min > qmin {
                        expr = format!(
                            "($signed({q}) < {}) ? {} : {expr}",
                            slit(wq, min),
                            code(min)
                        );
                    }
                    if max < qmax {
                        expr = format!(
                            "($signed({q}) > {}) ? {} : {expr}",
                            slit(wq, max),
                            code(max)
                        );
                    }
                    self.all(q);
                }
                self.assign(dest, &expr);
            }
        }
    }

    /// The integer of a signal as a vector of its own: the signal itself when signed, else the
    /// code with a 0 above it.
    pub(crate) fn int_vector(&mut self, owner: &str, id: &str, f: Format) -> String {
        if f.signed {
            id.to_string()
        } else {
            let v = self.helper(owner, "int", f.width + 1, false);
            let int = self.int_of(id, f, f.width + 1);
            self.assign(&v, &int);
            v
        }
    }

    fn finish(mut self) -> String {
        let net = self.net;
        let mut decls = String::new();
        for node in &net.nodes {
            let id = self.signal[node.output as usize].clone();
            let f = node.kind.format();
            let kind = if node.kind.is_register() {
                "reg "
            } else {
                "wire"
            };
            let _ = writeln!(decls, "    {kind} {}{id}; // {f}", range(f.width));
            self.track(&id, f.width);
        }
        for n in 0..net.nodes.len() {
            self.node(n);
        }
        self.body.push_str("\n    // Ports.\n");
        let out_valid = self.signal[net.out_valid as usize].clone();
        let rhs = self.all(&out_valid);
        self.assign("out_valid", &rhs);
        for (port, lhs) in net.outputs.iter().zip(self.outputs.clone()) {
            let rhs = self.all(&self.signal[port.signal as usize].clone());
            self.assign(&lhs, &rhs);
        }
        let unused: Vec<String> = self
            .order
            .clone()
            .iter()
            .flat_map(|id| unread_ranges(id, &self.tracked[id]))
            .collect();
        if !unused.is_empty() {
            let sink = self.names.claim("unused");
            let _ = writeln!(
                self.body,
                "\n    // Bits computed but not read (Verilator's lint ignores names matching *unused*).\n    wire {sink};\n    assign {sink} = &{{1'b0, {}}};",
                unused.join(", ")
            );
        }
        let mut text = String::new();
        let _ = writeln!(text, "// {}: {}", net.name, ascii(&net.doc));
        let _ = writeln!(
            text,
            "// Generated by glint {} (`glint export verilog`) from {}. Do not edit.",
            env!("CARGO_PKG_VERSION"),
            ascii(&net.file)
        );
        text.push_str(
            "//\n// Every signal holds the raw code of the fixed-point format written beside it\n\
             // (u<I>.<F> unsigned, s<I>.<F> two's complement, F fraction bits). One result enters\n\
             // per clock with in_valid; out_valid marks each result. Registers power on at their\n\
             // reset values (initial statements); there is no reset input.\n",
        );
        text.push_str("`default_nettype none\n\n");
        let _ = writeln!(text, "module {} (", self.module);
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
        text.push_str(&self.body);
        text.push_str("endmodule\n");
        if !self.submodules.is_empty() {
            // Verilator wants one module per file named after it; these belong with the top.
            text.push_str("\n/* verilator lint_off DECLFILENAME */");
            text.push_str(&self.submodules);
            text.push_str("/* verilator lint_on DECLFILENAME */\n");
        }
        text.push_str("\n`default_nettype wire\n");
        text
    }

    fn node(&mut self, n: NodeId) {
        let net = self.net;
        let node = &net.nodes[n];
        let y = self.signal[node.output as usize].clone();
        let ins: Vec<(String, Format)> = node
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
            self.body,
            "\n    // {}: {} ({})",
            node.name,
            node.kind.component().verilog_comment(&ins),
            ascii(&at)
        );
        node.kind.component().verilog(self, &y, &ins, node);
    }
}

/// The contiguous runs of unread bits of a vector, as part-selects.
fn unread_ranges(id: &str, t: &Tracked) -> Vec<String> {
    let mut out = Vec::new();
    let mut i = 0usize;
    while i < t.read.len() {
        if t.read[i] {
            i += 1;
            continue;
        }
        let lo = i;
        while i < t.read.len() && !t.read[i] {
            i += 1;
        }
        let hi = i - 1;
        out.push(if t.width == 1 {
            id.to_string()
        } else if lo == hi {
            format!("{id}[{lo}]")
        } else {
            format!("{id}[{hi}:{lo}]")
        });
    }
    // Highest bits first reads naturally.
    out.reverse();
    out
}

/// A function `name(arg)` returning the ROM entry at address `arg`, 0 past the end.
pub(crate) fn rom_function(r: &crate::component::Rom, name: &str, arg: &str) -> String {
    let w = r.format.width;
    let aw = r.addr_width;
    let mut text = format!(
        "    function {}{name};\n        input {}{arg};\n        begin\n            case ({arg})\n",
        range(w),
        range(aw)
    );
    for (i, &word) in r.words.iter().enumerate() {
        let _ = writeln!(
            text,
            "                {aw}'d{i}: {name} = {};",
            lit(w, word as i128)
        );
    }
    let _ = writeln!(
        text,
        "                default: {name} = {};\n            endcase\n        end\n    endfunction",
        lit(w, 0)
    );
    text
}

/// An array `table` holding the ROM's words from an `initial` block, and `out` assigned the
/// word at `addr` (0 past the last word, when the address reaches past it).
pub(crate) fn rom_array(r: &crate::component::Rom, table: &str, addr: &str, out: &str) -> String {
    let w = r.format.width;
    let words = r.words.len();
    let mut text = format!(
        "    reg {}{table} [0:{}];\n    initial begin\n",
        range(w),
        words - 1
    );
    for (i, &word) in r.words.iter().enumerate() {
        let _ = writeln!(text, "        {table}[{i}] = {};", lit(w, word as i128));
    }
    text.push_str("    end\n");
    // The index has exactly the bits the array needs (as Verilator's lint wants), the guard
    // reads the whole address.
    let index_bits = usize::BITS - (words - 1).leading_zeros();
    let index = match index_bits {
        0 => "0".to_string(),
        k if k == r.addr_width => addr.to_string(),
        1 => format!("{addr}[0]"),
        k => format!("{addr}[{}:0]", k - 1),
    };
    if (words as u128) < 1u128 << r.addr_width {
        let _ = writeln!(
            text,
            "    assign {out} = {addr} < {}'d{words} ? {table}[{index}] : {};",
            r.addr_width,
            lit(w, 0)
        );
    } else {
        let _ = writeln!(text, "    assign {out} = {table}[{index}];");
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_are_twos_complement_of_their_width() {
        assert_eq!(lit(16, 0x8000), "16'h8000");
        assert_eq!(lit(5, -1), "5'h1f");
        assert_eq!(lit(1, 1), "1'h1");
        assert_eq!(slit(12, -2048), "12'sh800");
        assert_eq!(lit(130, -1), format!("130'h3{}", "f".repeat(32)));
        assert_eq!(pow2_lit(10, 9), "10'h200");
        assert_eq!(pow2_lit(131, 129), format!("131'h2{}", "0".repeat(32)));
    }

    #[test]
    fn unread_bits_are_listed_as_ranges() {
        let t = Tracked {
            width: 8,
            read: vec![false, false, true, true, false, true, true, false],
        };
        assert_eq!(unread_ranges("x", &t), vec!["x[7]", "x[4]", "x[1:0]"]);
        let one = Tracked {
            width: 1,
            read: vec![false],
        };
        assert_eq!(unread_ranges("b", &one), vec!["b"]);
    }
}
