//! ROM: a table of codes read combinationally at an unsigned address. Its contents come from a
//! named function sampled at points laid out in segments (as the paper samples log2 of the
//! cosine), from a list of real values, or from a hex file of raw codes.

use super::{expect_uint, Component, Describe, Env, Fault, Ins, Misfit, Primitive, Source};
use crate::cost;
use crate::format::{FitOutcome, Format};
use crate::hdl::{self, RomStyle, Writer};
use crate::range::Interval;
use serde::Deserialize;
use std::fmt::Write;
use std::io::BufRead;

/// Largest ROM glint builds, in entries.
pub const MAX_ROM_ENTRIES: usize = 1 << 20;

/// A function a ROM can tabulate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
pub enum Function {
    /// log2(x); log2(0) = −∞ saturates to the format's minimum.
    Log2,
    /// 2^x.
    Exp2,
    /// x itself.
    Identity,
    /// 1/√x, the seed of a reciprocal square root; 1/√0 = +∞ saturates to the format's maximum.
    InvSqrt,
}

impl Function {
    /// The function's value at `x`.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Function::Log2 => x.log2(),
            Function::Exp2 => x.exp2(),
            Function::Identity => x,
            Function::InvSqrt => 1.0 / x.sqrt(),
        }
    }
}

/// `count` sample points `start + i·step`, i = 0..count, at consecutive addresses.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// The first sample point.
    pub start: f64,
    /// Distance between sample points (may be negative or zero).
    pub step: f64,
    /// Number of entries.
    pub count: usize,
}

/// Where a ROM's entries come from.
#[derive(Clone, Debug, Deserialize)]
pub enum Contents {
    /// `Table(function: Log2, segments: [(start, step, count), …])`: the function at each
    /// sample point, rounded to nearest and saturated to the ROM's format. Segments follow one
    /// another in address order.
    Table {
        /// The tabulated function.
        function: Function,
        /// The sample points, in address order.
        segments: Vec<Segment>,
    },
    /// `Values([…])`: real values, one per entry, each rounded to nearest; out of range is an error.
    Values(Vec<f64>),
    /// `Hex("file.hex")`: raw codes, one hexadecimal number per line (`$readmemh` style), the
    /// path relative to the pipeline file.
    Hex(String),
}

/// `Rom(name, addr, format, contents)`: output `y = contents[addr]`; an address past the last
/// entry reads 0.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RomDesc {
    /// Component name.
    pub name: String,
    /// Address (an unsigned integer signal).
    pub addr: String,
    /// Format of every entry.
    pub format: Format,
    /// The entries.
    pub contents: Contents,
}

/// An elaborated ROM.
#[derive(Clone, Debug, PartialEq)]
pub struct Rom {
    /// Format of the entries and the output.
    pub format: Format,
    /// Width of the address.
    pub addr_width: u32,
    /// The entries' codes.
    pub words: Vec<u64>,
}

impl Rom {
    /// Storage in bits: entries × width.
    pub fn bits(&self) -> u64 {
        self.words.len() as u64 * self.format.width as u64
    }

    /// The entry at `addr`; 0, reported as unmapped, past the last entry.
    #[inline]
    pub fn eval(&self, addr: u64) -> (u64, FitOutcome) {
        match self.words.get(addr as usize) {
            Some(&w) => (w, FitOutcome::Exact),
            None => (0, FitOutcome::Unmapped),
        }
    }
}

fn too_many(entries: u128) -> Fault {
    Fault::field(
        "contents",
        format!("the ROM would have {entries} entries; the limit is {MAX_ROM_ENTRIES}"),
    )
}

fn table(function: Function, segments: &[Segment], format: Format) -> Result<Vec<u64>, Fault> {
    let entries: u128 = segments.iter().map(|s| s.count as u128).sum();
    if entries > MAX_ROM_ENTRIES as u128 {
        return Err(too_many(entries));
    }
    let mut words = Vec::with_capacity(entries as usize);
    for (n, seg) in segments.iter().enumerate() {
        if !seg.start.is_finite() || !seg.step.is_finite() {
            return Err(Fault::field(
                "contents",
                format!("segment {n}: start and step must be finite numbers"),
            ));
        }
        for i in 0..seg.count {
            let x = seg.start + i as f64 * seg.step;
            let y = function.apply(x);
            let code = format.code_of_real(y, true).map_err(|e| {
                Fault::field(
                    "contents",
                    format!("segment {n}, entry {i}: {function:?}({x}) = {y} {e}"),
                )
            })?;
            words.push(code);
        }
    }
    Ok(words)
}

fn values(values: &[f64], format: Format) -> Result<Vec<u64>, Fault> {
    if values.len() > MAX_ROM_ENTRIES {
        return Err(too_many(values.len() as u128));
    }
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            format.code_of_real(v, false).map_err(|e| {
                Fault::field("contents", format!("entry {i}: value {v} {e} ({format})"))
            })
        })
        .collect()
}

fn hex(path: &str, format: Format, env: &Env) -> Result<Vec<u64>, Fault> {
    let dir = env.dir.ok_or_else(|| {
        Fault::field(
            "contents",
            "a hex file needs a pipeline read from disk to be relative to",
        )
    })?;
    let full = dir.join(path);
    let file = std::fs::File::open(&full)
        .map_err(|e| Fault::field("contents", format!("cannot read {}: {e}", full.display())))?;
    let mut words = Vec::new();
    for (n, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line
            .map_err(|e| Fault::field("contents", format!("{}:{}: {e}", full.display(), n + 1)))?;
        let text = line.split("//").next().unwrap_or("").trim();
        if text.is_empty() {
            continue;
        }
        if words.len() == MAX_ROM_ENTRIES {
            return Err(too_many(MAX_ROM_ENTRIES as u128 + 1));
        }
        let code = u64::from_str_radix(text, 16)
            .ok()
            .filter(|&c| c <= format.mask())
            .ok_or_else(|| {
                Fault::field(
                    "contents",
                    format!(
                        "{}:{}: `{text}` is not a {}-bit hexadecimal code",
                        full.display(),
                        n + 1,
                        format.width
                    ),
                )
            })?;
        words.push(code);
    }
    Ok(words)
}

impl Describe for RomDesc {
    fn adjustable_format(&mut self) -> Option<&mut Format> {
        Some(&mut self.format)
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn sources(&self) -> Vec<Source<'_>> {
        vec![Source::field("addr", &self.addr)]
    }

    fn declared_format(&self) -> Option<Format> {
        Some(self.format)
    }

    fn elaborate(&self, inputs: &[Format], env: &Env) -> Result<Primitive, Fault> {
        let addr = inputs[0];
        expect_uint(&self.sources()[0], addr)?;
        let words = match &self.contents {
            Contents::Table { function, segments } => table(*function, segments, self.format)?,
            Contents::Values(v) => values(v, self.format)?,
            Contents::Hex(path) => hex(path, self.format, env)?,
        };
        if words.is_empty() {
            return Err(Fault::field("contents", "the ROM is empty"));
        }
        if addr.width < 64 && words.len() as u64 > 1u64 << addr.width {
            return Err(Fault::port(
                &self.sources()[0],
                format!(
                    "width mismatch: a {}-bit address reaches {} entries, the ROM has {}",
                    addr.width,
                    1u64 << addr.width,
                    words.len()
                ),
            ));
        }
        Ok(Primitive::Rom(Rom {
            format: self.format,
            addr_width: addr.width,
            words,
        }))
    }
}

impl Component for Rom {
    fn format(&self) -> Format {
        self.format
    }

    fn output_port(&self) -> &'static str {
        "y"
    }

    fn eval(&self, ins: Ins) -> (u64, FitOutcome) {
        self.eval(ins.get(0))
    }

    fn misfit(&self) -> Option<Misfit> {
        Some(Misfit::Unmapped)
    }

    fn range(&self, inputs: &[Interval]) -> (bool, Interval) {
        let addr = inputs[0];
        let mut words = self.words.iter().map(|&w| self.format.int_of(w));
        let first = Interval::point(words.next().expect("ROMs are not empty"));
        let mut out = words.fold(first, |acc, w| acc.union(Interval::point(w)));
        let can = addr.hi >= self.words.len() as i128;
        if can {
            out = out.union(Interval::point(0));
        }
        (can, out)
    }

    fn cost(&self, _ins: &[cost::Operand]) -> cost::Cost {
        let e = self.words.len() as u64;
        // The address bits that select a word; any above them only gate every word line.
        let a = self.addr_width.min(cost::clog2(e).max(1));
        let above = self.addr_width - a;
        let predecode = (1u64 << a.div_ceil(2)) + (1u64 << (a / 2));
        let gates =
            cost::gate::AND2 * (e + predecode + above as u64) as f64 + cost::gate::INV * a as f64;
        cost::Cost {
                gates,
                rom_bits: self.bits(),
                delay: 2 + cost::clog2(self.addr_width as u64) + cost::clog2(e),
                formula: format!(
                    "address decoding of {e} words from {a} bits: 1.5 × ({e} word lines + {predecode} predecoded{}) + 0.5 × {a}; storage {e} × {} bits",
                    if above > 0 { format!(" + {above} high address bits") } else { String::new() },
                    self.format.width
                ),
            }
    }

    fn summary(&self, inputs: &[Format]) -> String {
        let f = |i: usize| inputs[i].to_string();
        format!("{} × {}, addr {}", self.words.len(), self.format, f(0))
    }

    fn verilog_comment(&self, _ins: &[(String, Format)]) -> String {
        format!(
            "Rom {} entries of {}, {}-bit address; 0 past the end",
            self.words.len(),
            self.format,
            self.addr_width
        )
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], name: &str) {
        let addr = hdl.all(&ins[0].0);
        if hdl.rom_modules {
            let module = hdl.rom_module(name);
            let inst = hdl.names.claim(&format!("{y}__rom"));
            let _ = writeln!(
                hdl.body,
                "    {module} {inst} (.addr_in({addr}), .data_out({y}));"
            );
            let body = match hdl.rom_style {
                RomStyle::Case => format!(
                    "{}    assign data_out = lookup(addr_in);\n",
                    self.verilog_function("lookup", "addr")
                ),
                RomStyle::Array => self.verilog_array("words", "addr_in", "data_out"),
            };
            let design = hdl.design().to_string();
            let _ = write!(
                hdl.submodules,
                "\n// ROM `{}` of {}: {} entries of {} ({} bits).\nmodule {module} (\n    input  wire {}addr_in,\n    output wire {}data_out\n);\n{body}endmodule\n",
                name,
                design,
                self.words.len(),
                self.format,
                self.bits(),
                hdl::range(self.addr_width),
                hdl::range(self.format.width),
            );
        } else if hdl.rom_style == RomStyle::Array {
            let table = hdl.names.claim(&format!("{y}__words"));
            let text = self.verilog_array(&table, &addr, y);
            hdl.body.push_str(&text);
        } else {
            let f = hdl.names.claim(&format!("{y}__lookup"));
            let arg = hdl.names.claim(&format!("{y}__addr"));
            let text = self.verilog_function(&f, &arg);
            hdl.body.push_str(&text);
            hdl.assign(y, &format!("{f}({addr})"));
        }
    }
}

impl Rom {
    /// A function `name(arg)` returning the ROM entry at address `arg`, 0 past the end.
    fn verilog_function(&self, name: &str, arg: &str) -> String {
        let w = self.format.width;
        let aw = self.addr_width;
        let mut text = format!(
            "    function {}{name};\n        input {}{arg};\n        begin\n            case ({arg})\n",
            hdl::range(w),
            hdl::range(aw)
        );
        for (i, &word) in self.words.iter().enumerate() {
            let _ = writeln!(
                text,
                "                {aw}'d{i}: {name} = {};",
                hdl::lit(w, word as i128)
            );
        }
        let _ = writeln!(
            text,
            "                default: {name} = {};\n            endcase\n        end\n    endfunction",
            hdl::lit(w, 0)
        );
        text
    }

    /// An array `table` holding the ROM's words from an `initial` block, and `out` assigned the
    /// word at `addr` (0 past the last word, when the address reaches past it).
    fn verilog_array(&self, table: &str, addr: &str, out: &str) -> String {
        let w = self.format.width;
        let words = self.words.len();
        let mut text = format!(
            "    reg {}{table} [0:{}];\n    initial begin\n",
            hdl::range(w),
            words - 1
        );
        for (i, &word) in self.words.iter().enumerate() {
            let _ = writeln!(
                text,
                "        {table}[{i}] = {};",
                hdl::lit(w, word as i128)
            );
        }
        text.push_str("    end\n");
        // The index has exactly the bits the array needs (as Verilator's lint wants), the guard
        // reads the whole address.
        let index_bits = usize::BITS - (words - 1).leading_zeros();
        let index = match index_bits {
            0 => "0".to_string(),
            k if k == self.addr_width => addr.to_string(),
            1 => format!("{addr}[0]"),
            k => format!("{addr}[{}:0]", k - 1),
        };
        if (words as u128) < 1u128 << self.addr_width {
            let _ = writeln!(
                text,
                "    assign {out} = {addr} < {}'d{words} ? {table}[{index}] : {};",
                self.addr_width,
                hdl::lit(w, 0)
            );
        } else {
            let _ = writeln!(text, "    assign {out} = {table}[{index}];");
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    fn rom(contents: Contents, format: &str, addr: &str) -> Result<Primitive, Fault> {
        let desc = RomDesc {
            name: "rom".into(),
            addr: "a".into(),
            format: fmt(format),
            contents,
        };
        try_build(&desc, &[addr])
    }

    #[test]
    fn log2_table_in_segments() {
        let contents = Contents::Table {
            function: Function::Log2,
            segments: vec![
                Segment {
                    start: 0.0,
                    step: 0.0,
                    count: 1,
                },
                Segment {
                    start: 0.5,
                    step: 0.25,
                    count: 3,
                },
            ],
        };
        let kind = rom(contents, "s4.12", "u2.0").unwrap();
        let Primitive::Rom(r) = &kind else { panic!() };
        // log2(0) saturates to −8; log2(0.5) = −1; log2(0.75) = −0.415 → −1700.4 → −1700; log2(1) = 0
        let f = fmt("s4.12");
        assert_eq!(r.words, vec![0x8000, f.code_of(-4096), f.code_of(-1700), 0]);
        assert_eq!(r.bits(), 64);
        assert_eq!(eval(&kind, &[2]), (f.code_of(-1700), FitOutcome::Exact));
    }

    #[test]
    fn reads_past_the_end_give_zero() {
        let kind = rom(Contents::Values(vec![0.25, 0.5, 0.75]), "u0.8", "u2.0").unwrap();
        assert_eq!(eval(&kind, &[2]), (192, FitOutcome::Exact));
        assert_eq!(eval(&kind, &[3]), (0, FitOutcome::Unmapped));
    }

    #[test]
    fn refuses_empty_huge_and_unreachable_roms() {
        let empty = rom(Contents::Values(vec![]), "u0.8", "u2.0").unwrap_err();
        assert!(empty.message.contains("empty"));
        let huge = Contents::Table {
            function: Function::Identity,
            segments: vec![Segment {
                start: 0.0,
                step: 0.0,
                count: 1 << 40,
            }],
        };
        let huge = rom(huge, "u0.8", "u40.0").unwrap_err();
        assert!(
            huge.message
                .contains("1099511627776 entries; the limit is 1048576"),
            "{}",
            huge.message
        );
        let unreachable = rom(Contents::Values(vec![0.0; 5]), "u0.8", "u2.0").unwrap_err();
        assert!(unreachable
            .message
            .contains("reaches 4 entries, the ROM has 5"));
        let out_of_range = rom(Contents::Values(vec![1.5]), "u0.8", "u1.0").unwrap_err();
        assert!(out_of_range.message.contains("entry 0"));
        let signed_addr = rom(Contents::Values(vec![0.5]), "u0.8", "s2.0").unwrap_err();
        assert!(signed_addr.message.contains("unsigned integer"));
    }

    #[test]
    fn hex_files_relative_to_the_pipeline() {
        let dir = std::env::temp_dir().join(format!("glint-rom-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("t.hex"), "ff // top\n0a\n\n01\n").unwrap();
        std::fs::write(dir.join("bad.hex"), "ff\n1ff\n").unwrap();
        let env = Env { dir: Some(&dir) };
        let desc = |file: &str| RomDesc {
            name: "rom".into(),
            addr: "a".into(),
            format: fmt("u0.8"),
            contents: Contents::Hex(file.into()),
        };
        let Primitive::Rom(r) = desc("t.hex").elaborate(&[fmt("u2.0")], &env).unwrap() else {
            panic!()
        };
        assert_eq!(r.words, vec![0xff, 0x0a, 0x01]);
        let bad = desc("bad.hex").elaborate(&[fmt("u2.0")], &env).unwrap_err();
        assert!(
            bad.message
                .contains("bad.hex:2: `1ff` is not a 8-bit hexadecimal code"),
            "{}",
            bad.message
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
