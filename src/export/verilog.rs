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

use super::names::Names;
use crate::component::add::AddOp;
use crate::component::shift::Dir;
use crate::component::Primitive;
use crate::format::{Format, Overflow, Round};
use crate::netlist::{Netlist, Node, NodeId};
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
    super::names::legal(&net.name)
}

/// The name `verilog` gives the module of ROM `node` when [`Options::rom_modules`] is set.
pub fn rom_module_name(net: &Netlist, node: &Node) -> String {
    format!(
        "{}__rom__{}",
        module_name(net),
        super::names::legal(&node.name)
    )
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
enum Limit {
    /// Keep the low bits.
    Wrap,
    /// Clamp to [min, max], integers of the output format.
    Clamp { min: i128, max: i128 },
}

impl Limit {
    fn of(overflow: Overflow, out: Format) -> Limit {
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

struct Writer<'n> {
    net: &'n Netlist,
    options: &'n Options,
    rom_style: RomStyle,
    names: Names,
    module: String,
    /// Identifier of each signal.
    signal: Vec<String>,
    /// Identifier of each output port.
    outputs: Vec<String>,
    tracked: HashMap<String, Tracked>,
    /// Declaration order of tracked identifiers, for a deterministic `unused` list.
    order: Vec<String>,
    body: String,
    submodules: String,
}

/// Bits of the narrowest two's complement vector holding every integer of `f`.
fn signed_width(f: Format) -> u32 {
    f.width + u32::from(!f.signed)
}

/// `[w-1:0] ` for vectors, nothing for scalars.
fn range(width: u32) -> String {
    if width == 1 {
        String::new()
    } else {
        format!("[{}:0] ", width - 1)
    }
}

/// Hexadecimal digits of the two's complement of `value` in `width` bits.
fn hex_digits(width: u32, value: i128) -> String {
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
fn lit(width: u32, value: i128) -> String {
    format!("{width}'h{}", hex_digits(width, value))
}

/// A signed literal, for comparisons with `$signed` operands.
fn slit(width: u32, value: i128) -> String {
    format!("{width}'sh{}", hex_digits(width, value))
}

/// The literal 2^k in `width` bits (k may exceed 127).
fn pow2_lit(width: u32, k: u32) -> String {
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
fn zeros(n: u32) -> Option<String> {
    (n > 0).then(|| format!("{n}'h0"))
}

/// A concatenation of the parts given; a single part stands alone.
fn concat(parts: impl IntoIterator<Item = Option<String>>) -> String {
    let parts: Vec<String> = parts.into_iter().flatten().collect();
    if parts.len() == 1 {
        parts.into_iter().next().expect("one part")
    } else {
        format!("{{{}}}", parts.join(", "))
    }
}

/// Integer range of a `width`-bit two's complement vector, clamped to what i128 holds.
fn int_range(width: u32) -> (i128, i128) {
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

    fn track(&mut self, id: &str, width: u32) {
        self.tracked.insert(
            id.to_string(),
            Tracked {
                width,
                read: vec![false; width as usize],
            },
        );
        self.order.push(id.to_string());
    }

    fn width(&self, id: &str) -> u32 {
        self.tracked[id].width
    }

    /// Reads every bit of `id`.
    fn all(&mut self, id: &str) -> String {
        let t = self.tracked.get_mut(id).expect("declared");
        t.read.iter_mut().for_each(|b| *b = true);
        id.to_string()
    }

    /// Reads bits `hi..=lo` of `id`.
    fn bits(&mut self, id: &str, hi: u32, lo: u32) -> String {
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
    fn msb(&mut self, id: &str) -> String {
        let w = self.width(id);
        self.bits(id, w - 1, w - 1)
    }

    /// `n` copies of the top bit of `id`, or nothing.
    fn sign_copies(&mut self, id: &str, n: u32) -> Option<String> {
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
    fn sign_extend(&mut self, id: &str, to: u32) -> String {
        let w = self.width(id);
        assert!(to >= w);
        let copies = self.sign_copies(id, to - w);
        let whole = self.all(id);
        concat([copies, Some(whole)])
    }

    /// The integer the code on `id` stands for in format `f`, in `to` bits.
    fn int_of(&mut self, id: &str, f: Format, to: u32) -> String {
        if f.signed {
            self.sign_extend(id, to)
        } else {
            assert!(to >= f.width);
            let whole = self.all(id);
            concat([zeros(to - f.width), Some(whole)])
        }
    }

    /// The integer of `id` in format `f`, times 2^shift, in `to` bits.
    fn aligned(&mut self, id: &str, f: Format, shift: u32, to: u32) -> String {
        let int = self.int_of(id, f, to - shift);
        concat([Some(int), zeros(shift)])
    }

    /// Declares a helper vector for the component whose output is `owner`.
    fn helper(&mut self, owner: &str, what: &str, width: u32, signed: bool) -> String {
        let id = self.names.claim(&format!("{owner}__{what}"));
        let sign = if signed { "signed " } else { "" };
        let _ = writeln!(self.body, "    wire {sign}{}{id};", range(width));
        self.track(&id, width);
        id
    }

    fn assign(&mut self, lhs: &str, rhs: &str) {
        let _ = writeln!(self.body, "    assign {lhs} = {rhs};");
    }

    /// Emits `dest = fit(rescale(src))`: `src` holds a `width`-bit two's complement integer with
    /// `from_frac` fraction bits; the result is `out`'s code, rounded and limited as asked.
    /// This is `Format::requantize` (or `Sat::eval` with a clamp range) in gates.
    fn requantize(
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
    fn fit(&mut self, dest: &str, q: &str, out: Format, limit: Limit) {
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
    fn int_vector(&mut self, owner: &str, id: &str, f: Format) -> String {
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
            describe(&node.kind, &ins),
            ascii(&at)
        );
        match &node.kind {
            Primitive::Const(c) => self.assign(&y, &lit(c.format.width, c.code as i128)),
            Primitive::Slice(s) => {
                let bits = self.bits(&ins[0].0, s.lo + s.format.width - 1, s.lo);
                self.assign(&y, &bits);
            }
            Primitive::Concat(_) => {
                let parts: Vec<Option<String>> =
                    ins.iter().map(|(id, _)| Some(self.all(id))).collect();
                self.assign(&y, &concat(parts));
            }
            Primitive::Cmp(c) => self.compare(&y, c, &ins),
            Primitive::Add(c) => self.add(&y, c, &ins),
            Primitive::Mul(c) => self.mul(&y, c, &ins),
            Primitive::Sat(c) => self.saturate(&y, c, &ins),
            Primitive::Shift(c) => self.shift(&y, c, &ins),
            Primitive::Mux(c) => self.mux(&y, c, &ins),
            Primitive::Rom(r) => self.rom(&y, r, node, &ins),
            Primitive::Priority(p) => self.priority(&y, p, &ins),
            Primitive::Reg(r) => self.register(&y, r, &ins),
        }
    }

    /// A comparator: both operands aligned to the finer LSB, compared as signed vectors.
    fn compare(&mut self, y: &str, c: &crate::component::Cmp, ins: &[(String, Format)]) {
        let frac = c.a.frac.max(c.b.frac);
        let (sa, sb) = ((frac - c.a.frac) as u32, (frac - c.b.frac) as u32);
        let w = (signed_width(c.a) + sa).max(signed_width(c.b) + sb);
        let a = self.aligned(&ins[0].0, c.a, sa, w);
        let b = self.aligned(&ins[1].0, c.b, sb, w);
        self.assign(y, &format!("$signed({a}) {} $signed({b})", c.op.symbol()));
    }

    /// An adder: both operands aligned, summed exactly, then rounded and fitted.
    fn add(&mut self, y: &str, c: &crate::component::Add, ins: &[(String, Format)]) {
        let frac = c.exact_frac();
        let (sa, sb) = ((frac - c.a.frac) as u32, (frac - c.b.frac) as u32);
        let w = (signed_width(c.a) + sa).max(signed_width(c.b) + sb) + 1;
        let sum = self.helper(y, "exact", w, false);
        let a = self.aligned(&ins[0].0, c.a, sa, w);
        let b = self.aligned(&ins[1].0, c.b, sb, w);
        let op = match c.op {
            AddOp::Add => "+",
            AddOp::Sub => "-",
        };
        self.assign(&sum, &format!("{a} {op} {b}"));
        self.requantize(y, &sum, frac, c.out, c.round, Limit::of(c.overflow, c.out));
    }

    /// A multiplier: the exact product, then rounded and fitted.
    fn mul(&mut self, y: &str, c: &crate::component::Mul, ins: &[(String, Format)]) {
        // The product of the raw codes, corrected for each signed factor: a signed code
        // a stands for a − 2^wa·a[msb], so a·b loses b·2^wa when a is negative (and
        // likewise for b); the 2^(wa+wb) term vanishes modulo 2^w.
        let (wa, wb) = (c.a.width, c.b.width);
        let w = signed_width(c.a) + signed_width(c.b);
        let product = self.helper(y, "exact", w, false);
        let (a, b) = (&ins[0].0, &ins[1].0);
        let a_zext = self.int_of(a, Format::uint(wa), w);
        let b_zext = self.int_of(b, Format::uint(wb), w);
        let mut expr = format!("{a_zext} * {b_zext}");
        for (signed, sign_of, other, shift) in [(c.a.signed, a, b, wa), (c.b.signed, b, a, wb)] {
            if signed {
                let mask = self.sign_copies(sign_of, w).expect("w > 0");
                let other_w = self.width(other);
                let whole = self.all(other);
                let shifted = concat([zeros(w - other_w - shift), Some(whole), zeros(shift)]);
                let _ = write!(expr, " - ({mask} & {shifted})");
            }
        }
        self.assign(&product, &expr);
        self.requantize(
            y,
            &product,
            c.a.frac + c.b.frac,
            c.out,
            c.round,
            Limit::of(c.overflow, c.out),
        );
    }

    /// A saturating conversion: rescaled, then clamped to its range.
    fn saturate(&mut self, y: &str, c: &crate::component::Sat, ins: &[(String, Format)]) {
        let src = self.int_vector(y, &ins[0].0, c.a);
        let limit = Limit::Clamp {
            min: c.min,
            max: c.max,
        };
        self.requantize(y, &src, c.a.frac, c.out, c.round, limit);
    }

    /// A multiplexer: a function with a case statement, 0 past the last input.
    fn mux(&mut self, y: &str, c: &crate::component::Mux, ins: &[(String, Format)]) {
        let w = c.format.width;
        let sel = self.all(&ins[0].0);
        let sw = ins[0].1.width;
        let f = self.names.claim(&format!("{y}__select"));
        let sel_arg = self.names.claim(&format!("{y}__sel"));
        let data_arg = self.names.claim(&format!("{y}__data"));
        let mut text = format!(
            "    function {}{f};\n        input {}{sel_arg};\n        input [{}:0] {data_arg};\n        begin\n            case ({sel_arg})\n",
            range(w),
            range(sw),
            c.count as u32 * w - 1
        );
        for i in 0..c.count as u32 {
            let part = if w == 1 {
                format!("{data_arg}[{i}]")
            } else {
                format!("{data_arg}[{}:{}]", i * w + w - 1, i * w)
            };
            let _ = writeln!(text, "                {sw}'d{i}: {f} = {part};");
        }
        let _ = writeln!(
            text,
            "                default: {f} = {};\n            endcase\n        end\n    endfunction",
            lit(w, 0)
        );
        self.body.push_str(&text);
        let data: Vec<Option<String>> = ins[1..]
            .iter()
            .rev()
            .map(|(id, _)| Some(self.all(id)))
            .collect();
        self.assign(y, &format!("{f}({sel}, {})", concat(data)));
    }

    /// A ROM: a function with a case statement or an initialised array (in the module or a
    /// module of its own), 0 past the last word.
    fn rom(&mut self, y: &str, r: &crate::component::Rom, node: &Node, ins: &[(String, Format)]) {
        let net = self.net;
        let addr = self.all(&ins[0].0);
        if self.options.rom_modules {
            let module = rom_module_name(net, node);
            let inst = self.names.claim(&format!("{y}__rom"));
            let _ = writeln!(
                self.body,
                "    {module} {inst} (.addr_in({addr}), .data_out({y}));"
            );
            let body = match self.rom_style {
                RomStyle::Case => format!(
                    "{}    assign data_out = lookup(addr_in);\n",
                    rom_function(r, "lookup", "addr")
                ),
                RomStyle::Array => rom_array(r, "words", "addr_in", "data_out"),
            };
            let _ = write!(
                self.submodules,
                "\n// ROM `{}` of {}: {} entries of {} ({} bits).\nmodule {module} (\n    input  wire {}addr_in,\n    output wire {}data_out\n);\n{body}endmodule\n",
                node.name,
                net.name,
                r.words.len(),
                r.format,
                r.bits(),
                range(r.addr_width),
                range(r.format.width),
            );
        } else if self.rom_style == RomStyle::Array {
            let table = self.names.claim(&format!("{y}__words"));
            let text = rom_array(r, &table, &addr, y);
            self.body.push_str(&text);
        } else {
            let f = self.names.claim(&format!("{y}__lookup"));
            let arg = self.names.claim(&format!("{y}__addr"));
            let text = rom_function(r, &f, &arg);
            self.body.push_str(&text);
            self.assign(y, &format!("{f}({addr})"));
        }
    }

    /// A priority encoder: a function in which the first request set wins.
    fn priority(&mut self, y: &str, p: &crate::component::Priority, ins: &[(String, Format)]) {
        let w = p.format.width;
        let f = self.names.claim(&format!("{y}__encode"));
        let arg = self.names.claim(&format!("{y}__requests"));
        let mut text = format!(
            "    function {}{f};\n        input {}{arg};\n        begin\n            {f} = {w}'d{};\n",
            range(w),
            range(p.count as u32),
            p.count
        );
        for i in (0..p.count).rev() {
            let bit = if p.count == 1 {
                arg.clone()
            } else {
                format!("{arg}[{i}]")
            };
            let _ = writeln!(text, "            if ({bit}) {f} = {w}'d{i};");
        }
        text.push_str("        end\n    endfunction\n");
        self.body.push_str(&text);
        let requests: Vec<Option<String>> =
            ins.iter().rev().map(|(id, _)| Some(self.all(id))).collect();
        self.assign(y, &format!("{f}({})", concat(requests)));
    }

    /// A register: its power-on value, then `d` on each rising edge (when enabled).
    fn register(&mut self, y: &str, r: &crate::component::Reg, ins: &[(String, Format)]) {
        let d = self.all(&ins[0].0);
        let clk = self.all("clk");
        let _ = writeln!(
            self.body,
            "    initial {y} = {};",
            lit(r.format.width, r.reset as i128)
        );
        if r.has_enable {
            let en = self.all(&ins[1].0);
            let _ = writeln!(
                self.body,
                "    always @(posedge {clk}) begin\n        if ({en}) {y} <= {d};\n    end"
            );
        } else {
            let _ = writeln!(self.body, "    always @(posedge {clk}) {y} <= {d};");
        }
    }

    /// A shifter: a constant shift moves the binary point (wiring, then the output's rounding
    /// and overflow); a variable one is a barrel shifter.
    fn shift(&mut self, y: &str, c: &crate::component::Shift, ins: &[(String, Format)]) {
        let a = &ins[0].0;
        let limit = Limit::of(c.overflow, c.out);
        match (c.by, c.dir) {
            (Some(by), dir) => {
                let src = self.int_vector(y, a, c.a);
                let frac = match dir {
                    Dir::Left => c.a.frac - by as i32,
                    Dir::Right => c.a.frac + by as i32,
                };
                self.requantize(y, &src, frac, c.out, c.round, limit);
            }
            (None, Dir::Left) => {
                let amount = ins[1].0.clone();
                let max_amount = (1u32 << ins[1].1.width) - 1;
                let w = signed_width(c.a) + max_amount;
                let t = self.helper(y, "shifted", w, false);
                let int = self.int_of(a, c.a, w);
                let amount = self.all(&amount);
                self.assign(&t, &format!("{int} << {amount}"));
                self.requantize(y, &t, c.a.frac, c.out, c.round, limit);
            }
            (None, Dir::Right) => {
                // Left-align so that no amount needs a left shift: x = a·2^l has at least the
                // output's fraction bits; then y = round(x / 2^(amount + k)), k ≥ 0.
                let amount = ins[1].0.clone();
                let l = (c.out.frac - c.a.frac).max(0) as u32;
                let k = (c.a.frac + l as i32 - c.out.frac) as u32;
                match c.round {
                    Round::Truncate => {
                        let w = signed_width(c.a) + l;
                        let x = self.helper(y, "aligned", w, true);
                        let aligned = self.aligned(a, c.a, l, w);
                        self.assign(&x, &aligned);
                        let t = self.helper(y, "shifted", w, false);
                        let amount = self.all(&amount);
                        let x = self.all(&x);
                        self.assign(&t, &format!("{x} >>> {amount}"));
                        self.requantize(y, &t, c.a.frac + l as i32, c.out, Round::Truncate, limit);
                    }
                    Round::HalfUp => {
                        // round(x / 2^s) = floor((floor(2x / 2^s) + 1) / 2), and the floor of
                        // 2x / 2^s can be taken in two steps: k bits, then `amount` bits.
                        let w2 = (signed_width(c.a) + l + 1).max(k + 2);
                        let x2 = self.helper(y, "aligned", w2, false);
                        let aligned = self.aligned(a, c.a, l + 1, w2);
                        self.assign(&x2, &aligned);
                        let ws = w2 - k;
                        let xs = self.helper(y, "floor", ws, true);
                        let kept = self.bits(&x2, w2 - 1, k);
                        self.assign(&xs, &kept);
                        let t = self.helper(y, "shifted", ws, false);
                        let amount = self.all(&amount);
                        let xs = self.all(&xs);
                        self.assign(&t, &format!("{xs} >>> {amount}"));
                        let u = self.helper(y, "round", ws + 1, false);
                        let ext = self.sign_extend(&t, ws + 1);
                        self.assign(&u, &format!("{ext} + {}", lit(ws + 1, 1)));
                        self.requantize(y, &u, c.out.frac + 1, c.out, Round::Truncate, limit);
                    }
                }
            }
        }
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
fn rom_function(r: &crate::component::Rom, name: &str, arg: &str) -> String {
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
fn rom_array(r: &crate::component::Rom, table: &str, addr: &str, out: &str) -> String {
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

/// One line saying what a component computes, for the comment above it.
fn describe(kind: &Primitive, ins: &[(String, Format)]) -> String {
    let f = |i: usize| ins[i].1.to_string();
    match kind {
        Primitive::Const(c) => format!("Const {} = {}", c.format, c.format.decimal_of(c.code)),
        Primitive::Rom(r) => format!(
            "Rom {} entries of {}, {}-bit address; 0 past the end",
            r.words.len(),
            r.format,
            r.addr_width
        ),
        Primitive::Cmp(c) => format!("Cmp {} {} {}", f(0), c.op.symbol(), f(1)),
        Primitive::Mux(m) => format!("Mux {} inputs of {}; 0 past the end", m.count, m.format),
        Primitive::Mul(m) => format!(
            "Mul {} * {} -> {}, {:?}, {:?}",
            f(0),
            f(1),
            m.out,
            m.round,
            m.overflow
        ),
        Primitive::Add(a) => format!(
            "Add {} {} {} -> {}, {:?}, {:?}",
            f(0),
            if a.op == AddOp::Add { "+" } else { "-" },
            f(1),
            a.out,
            a.round,
            a.overflow
        ),
        Primitive::Reg(r) => format!(
            "Reg {}{}, power-on {}",
            r.format,
            if r.has_enable { " with enable" } else { "" },
            r.format.decimal_of(r.reset)
        ),
        Primitive::Shift(s) => format!(
            "Shift {} {:?} by {} -> {}, {:?}, {:?}",
            s.a,
            s.dir,
            s.by.map_or_else(|| ins[1].0.clone(), |k| k.to_string()),
            s.out,
            s.round,
            s.overflow
        ),
        Primitive::Slice(s) => format!(
            "Slice bits {}..{} as {}",
            s.lo + s.format.width - 1,
            s.lo,
            s.format
        ),
        Primitive::Concat(c) => format!("Concat {} parts -> {}", c.widths.len(), c.format),
        Primitive::Sat(s) => format!(
            "Sat {} -> {}, {:?}, clamped to [{}, {}]",
            s.a,
            s.out,
            s.round,
            s.out.decimal_of(s.out.code_of(s.min)),
            s.out.decimal_of(s.out.code_of(s.max))
        ),
        Primitive::Priority(p) => format!("Priority {} requests -> {}", p.count, p.format),
    }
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
