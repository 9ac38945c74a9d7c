//! Pipelines generated from design parameters: the hardware points of a sweep. A [`Design`] is
//! a cos^n block in the shape of the paper's Fig. 2 (log2 of the cosine, a multiplier by n, a
//! 2^x block) with its choices made explicit: the cosine's width, how log2 is tabulated (the
//! paper's two ROMs of log2, or `fig2_onepct`'s table of G(d) = −log2(1 − d)/d and a second
//! multiplier), the 2^x block (a shipped one, instantiated, or a range-reduction block
//! generated here: 2^F by piecewise minimax polynomials from glint's Remez fitter, and a
//! shifter) with its multiplier widths, and the rounding of the arithmetic. [`Design::ron`]
//! writes the pipeline's RON text, which elaborates like any file under `pipelines/`.

use crate::error::{Error, Result};
use crate::format::{Format, Round};
use crate::netlist::{self, Netlist, PipelineSource};
use crate::reference::minimax::{fit_exp2, ErrorKind, FitRequest};
use crate::reference::Function;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One hardware point of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Design {
    /// Fraction bits of the cosine input, `u1.F`.
    pub cos_frac: i32,
    /// How log2(cos) is computed.
    pub log: LogTable,
    /// The 2^x block.
    pub exp2: Exp2Block,
    /// Rounding wherever arithmetic drops bits: x = n·log2(cos), and a generated 2^x block's
    /// multipliers and output shifter (a shipped block keeps its own).
    pub round: Round,
}

/// How log2(cos) is computed from d = 1 − cos.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LogTable {
    /// The paper's: a fine ROM with one entry per cosine code where d < 2^−`fine_octave`
    /// (addressed by the low bits of d), a coarse ROM of 2^`coarse_bits` entries sampled
    /// uniformly at the middle of each step (addressed by the top bits of d), a comparator
    /// choosing between them. Fine entries are `fine_width` bits, coarse ones `coarse_width`.
    Split {
        /// The fine sub-interval is d < 2^−fine_octave.
        fine_octave: u32,
        /// The coarse ROM has 2^coarse_bits entries, a step of 2^−coarse_bits in d.
        coarse_bits: u32,
        /// Bits per fine entry.
        fine_width: u32,
        /// Bits per coarse entry.
        coarse_width: u32,
    },
    /// `fig2_onepct`'s: log2(1 − d) = −d·G(d), G tabulated at the middle of 2^`addr_bits`
    /// steps of d (and d = 1), `width` bits an entry; x = (n·d)·(−G) by two multipliers.
    Ratio {
        /// The table has 2^addr_bits + 1 entries, addressed by the top bits of d.
        addr_bits: u32,
        /// Bits per entry.
        width: u32,
    },
}

/// The 2^x block of a design.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Exp2Block {
    /// A shipped 2^x pipeline, instantiated by name; x takes its input format.
    Shipped(String),
    /// Range reduction generated here: x in `s5.x_frac` is I + F, 2^x = 2^F·2^I with a right
    /// shift by −I, and 2^F on [0, 1) by one of 2^`segment_bits` polynomials of `degree` (chosen
    /// by F's top bits, each glint's minimax fit in relative error on its piece), evaluated by
    /// Horner's rule in `frac` fraction bits, one multiply-add per register stage.
    Reduced {
        /// 2^segment_bits polynomial pieces.
        segment_bits: u32,
        /// Degree of each piece, 1 to 3.
        degree: u32,
        /// Fraction bits of x.
        x_frac: i32,
        /// Fraction bits of the coefficients and of Horner's products and sums.
        frac: i32,
    },
}

/// Components of a pipeline being written, one RON line each.
#[derive(Default)]
struct Lines(String);

impl Lines {
    fn push(&mut self, line: impl AsRef<str>) {
        let _ = writeln!(self.0, "        {},", line.as_ref());
    }
    fn comment(&mut self, text: impl AsRef<str>) {
        let _ = writeln!(self.0, "        // {}", text.as_ref());
    }
}

fn round_name(r: Round) -> &'static str {
    match r {
        Round::Truncate => "Truncate",
        Round::HalfUp => "HalfUp",
    }
}

/// A value as the exact decimal of its nearest code in `f`, clamped into `f`'s range: the text
/// loads back to exactly that code.
fn exact(f: Format, v: f64) -> String {
    let v = v.clamp(f.min_real(), f.max_real());
    f.decimal_of(f.code_of_real(v, true).expect("a clamped finite value"))
}

/// A real number as RON reads it: the shortest decimal that reads back to it, never an exponent.
fn real(v: f64) -> String {
    let text = v.to_string();
    if text.contains('.') || text.contains("inf") || text.contains("NaN") {
        text
    } else {
        text + ".0"
    }
}

fn fmt(signed: bool, int: i32, frac: i32) -> Format {
    let width = int + frac;
    Format::new(signed, width.max(1) as u32, frac).expect("the generator keeps widths in 1..=64")
}

fn bad(message: String) -> Error {
    Error::new(message).about("sweep design")
}

impl Design {
    /// fig2_cosn's parameters: a u1.15 cosine, the paper's two ROMs (fine below 1 − 2^−7,
    /// 256 × 12 bits, coarse 512 × 16), the Fig. 5 block, x rounded half up.
    pub fn fig2() -> Design {
        Design {
            cos_frac: 15,
            log: LogTable::Split {
                fine_octave: 7,
                coarse_bits: 9,
                fine_width: 12,
                coarse_width: 16,
            },
            exp2: Exp2Block::Shipped("fig5_exp2".into()),
            round: Round::HalfUp,
        }
    }

    /// A short description of every parameter, for tables.
    pub fn label(&self) -> String {
        format!(
            "u1.{} · {} · {} · {}",
            self.cos_frac,
            self.log.label(self.cos_frac),
            self.exp2.label(),
            round_name(self.round)
        )
    }

    /// The format of x = n·log2(cos): the shipped block's input, or `s5.x_frac`.
    pub fn x_format(&self) -> Result<Format> {
        self.exp2.input_format()
    }

    /// Checks the parameters are in the space the generator covers.
    pub fn check(&self) -> Result<()> {
        let f = self.cos_frac;
        if !(8..=20).contains(&f) {
            return Err(bad(format!(
                "the cosine's fraction bits must be 8 to 20, not {f}"
            )));
        }
        match self.log {
            LogTable::Split {
                fine_octave: k,
                coarse_bits: c,
                fine_width,
                coarse_width,
            } => {
                let (k, c) = (k as i32, c as i32);
                if !(3..f).contains(&k) || f - k > 20 {
                    return Err(bad(format!(
                        "fine_octave {k} must be 3 to {} and leave at most 2^20 fine entries",
                        f - 1
                    )));
                }
                if c < k || c > f || c > 20 {
                    return Err(bad(format!(
                        "coarse_bits {c} must be from fine_octave ({k}) to the cosine's fraction bits ({f}) and at most 20"
                    )));
                }
                if !(4..=32).contains(&fine_width) || !(6..=32).contains(&coarse_width) {
                    return Err(bad(format!("fine_width {fine_width} must be 4 to 32 and coarse_width {coarse_width} 6 to 32")));
                }
            }
            LogTable::Ratio { addr_bits, width } => {
                if !(2..=16).contains(&addr_bits) || addr_bits as i32 > f {
                    return Err(bad(format!(
                        "addr_bits {addr_bits} must be 2 to 16 and at most the cosine's fraction bits ({f})"
                    )));
                }
                if !(7..=32).contains(&width) {
                    return Err(bad(format!("width {width} must be 7 to 32")));
                }
            }
        }
        match &self.exp2 {
            Exp2Block::Shipped(_) => {
                self.exp2.input_format()?;
            }
            &Exp2Block::Reduced {
                segment_bits,
                degree,
                x_frac,
                frac,
            } => {
                if !(6..=20).contains(&x_frac) || segment_bits as i32 >= x_frac - 1 {
                    return Err(bad(format!(
                        "x_frac {x_frac} must be 6 to 20 and above segment_bits + 1 ({})",
                        segment_bits + 1
                    )));
                }
                if segment_bits > 6 || !(1..=3).contains(&degree) || !(8..=40).contains(&frac) {
                    return Err(bad(format!("segment_bits {segment_bits} must be at most 6, degree {degree} 1 to 3, frac {frac} 8 to 40")));
                }
            }
        }
        Ok(())
    }

    /// The pipeline's RON text, named `name`.
    pub fn ron(&self, name: &str) -> Result<String> {
        self.check()?;
        let x = self.x_format()?;
        let f = self.cos_frac;
        let cos = fmt(false, 1, f);
        let mut c = Lines::default();
        let (x_signal, x_valid) = self.log_stages(&mut c, cos, x)?;
        let (y, out_valid) = match &self.exp2 {
            Exp2Block::Shipped(block) => {
                c.comment(format!("2^x: the shipped {block}"));
                c.push(format!(
                    "Instance(name: \"exp2\", pipeline: \"{block}\", inputs: {{\"in_valid\": \"{x_valid}\", \"x\": \"{x_signal}\"}})"
                ));
                ("exp2.y".to_string(), "exp2.out_valid".to_string())
            }
            Exp2Block::Reduced { .. } => self
                .exp2
                .reduced_stages(&mut c, "e_", &x_signal, &x_valid, self.round)?,
        };
        Ok(format!(
            "// Generated by glint sweep: {label}\nPipeline(\n    name: \"{name}\",\n    doc: \"{label}\",\n    inputs: [\n        (name: \"cos\", format: \"{cos}\", min: 0.0, max: 1.0),\n        (name: \"n\", format: \"u10.0\", min: 0.0, max: 1000.0),\n    ],\n    outputs: [\n        (name: \"spec\", format: \"u1.15\", from: \"{y}\"),\n    ],\n    out_valid: \"{out_valid}\",\n    reference: CosPow(cos: \"cos\", n: \"n\", out: \"spec\"),\n    components: [\n{}    ],\n)\n",
            c.0,
            label = self.label()
        ))
    }

    /// Elaborates the pipeline, named `name`.
    pub fn netlist(&self, name: &str) -> Result<Netlist> {
        let text = self.ron(name)?;
        netlist::load_source(&text, &PipelineSource::Text(format!("<sweep>/{name}.ron")))
    }

    /// Stage 1 (and 2) computing x into a register; returns it and its valid bit.
    fn log_stages(&self, c: &mut Lines, cos: Format, x: Format) -> Result<(String, String)> {
        let f = self.cos_frac;
        let xi = x.int_bits();
        let round = round_name(self.round);
        c.comment("Stage 1: d = 1 − cos and the log2 table.");
        c.push(format!(
            "Const(name: \"one\", format: \"{cos}\", value: 1.0)"
        ));
        c.push(format!("Add(name: \"d\", op: Sub, a: \"one\", b: \"cos\", format: \"{cos}\", round: Truncate, overflow: Wrap)"));
        match self.log {
            LogTable::Split {
                fine_octave,
                coarse_bits,
                fine_width,
                coarse_width,
            } => {
                let (k, cb) = (fine_octave as i32, coarse_bits as i32);
                let fine = fmt(true, 2 - k, fine_width as i32 + k - 2);
                let coarse = fmt(true, xi, coarse_width as i32 - xi);
                let frac = fine.frac.max(coarse.frac);
                let joined = fmt(true, xi, frac);
                let lsb = crate::format::pow2(-f);
                let step = crate::format::pow2(-cb);
                c.push(format!(
                    "Const(name: \"k_fine\", format: \"{cos}\", value: {})",
                    real(crate::format::pow2(-k))
                ));
                c.push("Cmp(name: \"fine\", op: Lt, a: \"d\", b: \"k_fine\")");
                c.push(format!(
                    "Slice(name: \"addr_fine\", a: \"d\", hi: {}, lo: 0)",
                    f - k - 1
                ));
                c.push(format!(
                    "Slice(name: \"addr_coarse\", a: \"d\", hi: {}, lo: {})",
                    f - 1,
                    f - cb
                ));
                c.comment(format!(
                    "fine: entry i = log2(1 − i·2^−{f}), one per cosine code above 1 − 2^−{k}"
                ));
                c.push(format!(
                    "Rom(name: \"rom_fine\", addr: \"addr_fine\", format: \"{fine}\", contents: Table(function: Log2, segments: [(start: 1.0, step: -{}, count: {})]))",
                    real(lsb),
                    1u64 << (f - k)
                ));
                c.comment(format!(
                    "coarse: entry 0 is cos = 0 (d = 1 aliases to 0); entry j = log2(1 − (j + 1/2)·2^−{cb})"
                ));
                c.push(format!(
                    "Rom(name: \"rom_coarse\", addr: \"addr_coarse\", format: \"{coarse}\", contents: Table(function: Log2, segments: [(start: 0.0, step: 0.0, count: 1), (start: {}, step: -{}, count: {})]))",
                    real(1.0 - 1.5 * step),
                    real(step),
                    (1u64 << cb) - 1
                ));
                c.push(format!(
                    "Sat(name: \"log_fine\", a: \"rom_fine\", format: \"{joined}\")"
                ));
                c.push(format!(
                    "Sat(name: \"log_coarse\", a: \"rom_coarse\", format: \"{joined}\")"
                ));
                c.push(
                    "Mux(name: \"log2c\", sel: \"fine\", inputs: [\"log_coarse\", \"log_fine\"])",
                );
                c.push("Reg(name: \"v1\", d: \"in_valid\")");
                c.push("Reg(name: \"r1_log\", d: \"log2c\", en: \"in_valid\")");
                c.push("Reg(name: \"r1_n\", d: \"n\", en: \"in_valid\")");
                c.comment("Stage 2: x = n·log2(cos).");
                c.push(format!("Mul(name: \"x\", a: \"r1_n\", b: \"r1_log\", format: \"{x}\", round: {round}, overflow: Saturate)"));
                c.push("Reg(name: \"v2\", d: \"v1\")");
                c.push("Reg(name: \"r2_x\", d: \"x\", en: \"v1\")");
                Ok(("r2_x".into(), "v2".into()))
            }
            LogTable::Ratio { addr_bits, width } => {
                let a = addr_bits as i32;
                let g = fmt(true, xi, width as i32 - xi);
                let steps = 1u64 << a;
                let values: Vec<String> = (0..=steps)
                    .map(|j| {
                        if j == steps {
                            exact(g, g.min_real())
                        } else {
                            let d = (j as f64 + 0.5) / steps as f64;
                            exact(g, (1.0 - d).log2() / d)
                        }
                    })
                    .collect();
                c.push(format!(
                    "Slice(name: \"addr\", a: \"d\", hi: {f}, lo: {})",
                    f - a
                ));
                c.comment(format!(
                    "entry j = log2(1 − d_j)/d_j = −G(d_j), d_j = (j + 1/2)/{steps}; entry {steps}: d = 1, the format's bottom"
                ));
                c.push(format!(
                    "Rom(name: \"rom_g\", addr: \"addr\", format: \"{g}\", contents: Values([{}]))",
                    values.join(", ")
                ));
                c.push("Reg(name: \"v1\", d: \"in_valid\")");
                c.push("Reg(name: \"r1_g\", d: \"rom_g\", en: \"in_valid\")");
                c.push("Reg(name: \"r1_d\", d: \"d\", en: \"in_valid\")");
                c.push("Reg(name: \"r1_n\", d: \"n\", en: \"in_valid\")");
                c.comment("Stage 2: n·d, exact below 16.");
                c.push(format!("Mul(name: \"nd\", a: \"r1_n\", b: \"r1_d\", format: \"u4.{f}\", round: Truncate, overflow: Saturate)"));
                c.push("Reg(name: \"v2\", d: \"v1\")");
                c.push("Reg(name: \"r2_nd\", d: \"nd\", en: \"v1\")");
                c.push("Reg(name: \"r2_g\", d: \"r1_g\", en: \"v1\")");
                c.comment("Stage 3: x = (n·d)·(−G).");
                c.push(format!("Mul(name: \"x\", a: \"r2_nd\", b: \"r2_g\", format: \"{x}\", round: {round}, overflow: Saturate)"));
                c.push("Reg(name: \"v3\", d: \"v2\")");
                c.push("Reg(name: \"r3_x\", d: \"x\", en: \"v2\")");
                Ok(("r3_x".into(), "v3".into()))
            }
        }
    }
}

impl LogTable {
    /// A short description, e.g. `ROMs 256×12 + 512×16 (fine above 1 − 2^−7)`.
    pub fn label(&self, cos_frac: i32) -> String {
        match *self {
            LogTable::Split {
                fine_octave,
                coarse_bits,
                fine_width,
                coarse_width,
            } => format!(
                "log2 ROMs {}×{fine_width} + {}×{coarse_width} (fine above 1−2^−{fine_octave})",
                1u64 << (cos_frac - fine_octave as i32).max(0),
                1u64 << coarse_bits
            ),
            LogTable::Ratio { addr_bits, width } => {
                format!("G table {}×{width}", (1u64 << addr_bits) + 1)
            }
        }
    }

    /// Bits of ROM the table holds.
    pub fn rom_bits(&self, cos_frac: i32) -> u64 {
        match *self {
            LogTable::Split {
                fine_octave,
                coarse_bits,
                fine_width,
                coarse_width,
            } => {
                (1u64 << (cos_frac - fine_octave as i32).max(0)) * fine_width as u64
                    + (1u64 << coarse_bits) * coarse_width as u64
            }
            LogTable::Ratio { addr_bits, width } => ((1u64 << addr_bits) + 1) * width as u64,
        }
    }
}

impl Exp2Block {
    /// A short description, e.g. `fig5_exp2` or `8 lines, x s5.12, 18 bits`.
    pub fn label(&self) -> String {
        match self {
            Exp2Block::Shipped(name) => name.clone(),
            &Exp2Block::Reduced {
                segment_bits,
                degree,
                x_frac,
                frac,
            } => {
                let kind = match degree {
                    1 => "line",
                    2 => "quadratic",
                    _ => "cubic",
                };
                let pieces = 1u32 << segment_bits;
                format!(
                    "2^F by {pieces} {kind}{}, x s5.{x_frac}, {frac}-bit Horner",
                    if pieces > 1 { "s" } else { "" }
                )
            }
        }
    }

    /// The format x must have.
    pub fn input_format(&self) -> Result<Format> {
        match self {
            Exp2Block::Shipped(name) => {
                let builtin = crate::builtin::find(name)
                    .filter(|b| b.name == name.as_str())
                    .ok_or_else(|| {
                        bad(format!(
                            "no built-in 2^x block `{name}` (built-ins: {})",
                            crate::builtin::names()
                        ))
                    })?;
                let net = netlist::load(builtin.name)?;
                let is_exp2 = net
                    .reference
                    .as_ref()
                    .is_some_and(|r| r.function == Function::Exp2);
                if !is_exp2 || net.inputs.len() != 1 || net.outputs.len() != 1 {
                    return Err(bad(format!(
                        "`{name}` is not a 2^x block (one input x, one output y, reference Exp2)"
                    )));
                }
                Ok(net.inputs[0].format)
            }
            &Exp2Block::Reduced { x_frac, .. } => Ok(fmt(true, 5, x_frac)),
        }
    }

    /// The standalone pipeline of a generated block (input x, output y, reference Exp2).
    pub fn ron(&self, name: &str, round: Round) -> Result<String> {
        let x = self.input_format()?;
        let mut c = Lines::default();
        let (y, valid) = self.reduced_stages(&mut c, "", "x", "in_valid", round)?;
        Ok(format!(
            "// Generated by glint sweep: {label}\nPipeline(\n    name: \"{name}\",\n    doc: \"{label}\",\n    inputs: [(name: \"x\", format: \"{x}\", min: {}, max: 0.0)],\n    outputs: [(name: \"y\", format: \"u1.15\", from: \"{y}\")],\n    out_valid: \"{valid}\",\n    reference: Exp2(x: \"x\", out: \"y\"),\n    components: [\n{}    ],\n)\n",
            real(x.min_real()),
            c.0,
            label = self.label()
        ))
    }

    /// The coefficients of each piece, `[piece][k]` of `(F − piece start)^k`, and the largest
    /// relative error of the fits.
    pub fn fits(&self) -> Result<(Vec<Vec<f64>>, f64)> {
        let &Exp2Block::Reduced {
            segment_bits,
            degree,
            ..
        } = self
        else {
            return Err(bad("a shipped block has no generated fit".into()));
        };
        let pieces = 1u32 << segment_bits;
        let mut coefficients = Vec::new();
        let mut worst: f64 = 0.0;
        for j in 0..pieces {
            let lo = j as f64 / pieces as f64;
            let hi = (j + 1) as f64 / pieces as f64;
            let mut request = FitRequest::new(lo, hi, degree as usize, ErrorKind::Relative);
            request.origin = lo;
            // One piece over the whole octave: its ends must meet the next octave's without a
            // step (an odd degree's minimax fit does by itself).
            request.octave = pieces == 1 && degree % 2 == 0;
            let fit = fit_exp2(&request).map_err(|e| bad(format!("fitting 2^F: {e}")))?;
            worst = worst.max(fit.max_error);
            coefficients.push(fit.coefficients);
        }
        Ok((coefficients, worst))
    }

    /// The generated block's stages, from x in `x` (valid bit `valid`); names start with
    /// `prefix`. Returns the output register and the last valid bit.
    fn reduced_stages(
        &self,
        c: &mut Lines,
        prefix: &str,
        x: &str,
        valid: &str,
        round: Round,
    ) -> Result<(String, String)> {
        let &Exp2Block::Reduced {
            segment_bits: s,
            degree,
            x_frac: xf,
            frac,
        } = self
        else {
            return Err(bad("a shipped block is instantiated, not generated".into()));
        };
        let (fits, _) = self.fits()?;
        let s = s as i32;
        let d = degree as usize;
        let pieces = fits.len();
        let round = round_name(round);
        let p = |name: &str| format!("{prefix}{name}");
        // Coefficient formats: the fewest integer bits (at least 0) holding every piece's.
        let signed = fits.iter().flatten().any(|&v| v < 0.0);
        let coef_formats: Vec<Format> = (0..=d)
            .map(|k| {
                let largest = fits.iter().map(|f| f[k].abs()).fold(0.0, f64::max);
                let mut int = 0;
                while crate::format::pow2(int) <= largest * (1.0 + 1e-9) {
                    int += 1;
                }
                fmt(signed, int + i32::from(signed), frac)
            })
            .collect();
        let inter = fmt(signed, 1 + i32::from(signed), frac);
        c.comment(format!(
            "2^x: x = I + F, F = k/{pieces} + t; 2^F by piece k's minimax polynomial in t; 2^I by a shift."
        ));
        c.push(format!(
            "Slice(name: \"{}\", a: \"{x}\", hi: {}, lo: {xf}, format: \"s5.0\")",
            p("int_part"),
            xf + 4
        ));
        c.push(format!(
            "Const(name: \"{}\", format: \"s5.0\", value: 0.0)",
            p("zero")
        ));
        c.push(format!(
            "Add(name: \"{}\", op: Sub, a: \"{}\", b: \"{}\", format: \"u5.0\", round: Truncate, overflow: Wrap)",
            p("neg_int"),
            p("zero"),
            p("int_part")
        ));
        c.push(format!(
            "Slice(name: \"{}\", a: \"{x}\", hi: {}, lo: 0, format: \"u{}.{xf}\")",
            p("t"),
            xf - s - 1,
            -s
        ));
        if s > 0 {
            c.push(format!(
                "Slice(name: \"{}\", a: \"{x}\", hi: {}, lo: {})",
                p("seg"),
                xf - 1,
                xf - s
            ));
        }
        // Coefficient k: a constant, or a multiplexer of the pieces' constants.
        let mut coef: Vec<String> = Vec::new();
        for (k, cf) in coef_formats.iter().enumerate() {
            let names: Vec<String> = (0..pieces)
                .map(|j| {
                    let name = if pieces == 1 {
                        p(&format!("c{k}"))
                    } else {
                        p(&format!("c{k}_{j}"))
                    };
                    c.push(format!(
                        "Const(name: \"{name}\", format: \"{cf}\", value: {})",
                        exact(*cf, fits[j][k])
                    ));
                    name
                })
                .collect();
            if pieces == 1 {
                coef.push(names[0].clone());
            } else {
                let mux = p(&format!("mux_c{k}"));
                c.push(format!(
                    "Mux(name: \"{mux}\", sel: \"{}\", inputs: [{}])",
                    p("seg"),
                    names
                        .iter()
                        .map(|n| format!("\"{n}\""))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
                coef.push(mux);
            }
        }
        // Stage registers: each stage passes on t, the shift and the coefficients still needed.
        let mut v = valid.to_string();
        let mut stage = 1;
        let reg = |c: &mut Lines, name: String, d: &str, en: &str| {
            c.push(format!("Reg(name: \"{name}\", d: \"{d}\", en: \"{en}\")"));
            name
        };
        let next_valid = |c: &mut Lines, stage: i32, v: &str| {
            let name = p(&format!("v{stage}"));
            c.push(format!("Reg(name: \"{name}\", d: \"{v}\")"));
            name
        };
        let mut t = reg(c, p("r1_t"), &p("t"), &v);
        let mut sh = reg(c, p("r1_sh"), &p("neg_int"), &v);
        if pieces > 1 {
            for (k, name) in coef.iter_mut().enumerate() {
                *name = reg(c, p(&format!("r1_c{k}")), name, &v);
            }
        }
        let mut acc = coef[d].clone();
        v = next_valid(c, stage, &v);
        for k in (0..d).rev() {
            stage += 1;
            c.comment(format!("Stage: Horner step, ·t + c{k}."));
            let m = p(&format!("m{k}"));
            let sum = p(&format!("s{k}"));
            c.push(format!(
                "Mul(name: \"{m}\", a: \"{acc}\", b: \"{t}\", format: \"{inter}\", round: {round}, overflow: Saturate)"
            ));
            c.push(format!(
                "Add(name: \"{sum}\", a: \"{m}\", b: \"{}\", format: \"{inter}\", round: {round}, overflow: Saturate)",
                coef[k]
            ));
            acc = reg(c, p(&format!("r{stage}_s{k}")), &sum, &v);
            if k > 0 {
                t = reg(c, p(&format!("r{stage}_t")), &t, &v);
                if pieces > 1 {
                    for (j, name) in coef.iter_mut().enumerate().take(k) {
                        *name = reg(c, p(&format!("r{stage}_c{j}")), name, &v);
                    }
                }
            }
            sh = reg(c, p(&format!("r{stage}_sh")), &sh, &v);
            v = next_valid(c, stage, &v);
        }
        stage += 1;
        c.comment("Stage: y = 2^F · 2^I.");
        c.push(format!(
            "Shift(name: \"{}\", a: \"{acc}\", dir: Right, amount: \"{sh}\", format: \"u1.15\", round: {round}, overflow: Saturate)",
            p("scaled")
        ));
        let y = reg(c, p(&format!("r{stage}_y")), &p("scaled"), &v);
        v = next_valid(c, stage, &v);
        Ok((y, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{Options, Program, Stream};

    /// Every output code of two pipelines with the same ports on the same rows.
    fn same_outputs(a: &Netlist, b: &Netlist, rows: usize, seed: u64) {
        let stim = crate::stimulus::random(a, rows, seed);
        let stream = Stream::from_stimulus(&stim);
        let ra = Program::new(a)
            .run_stream(&stream, Options::default())
            .unwrap();
        let rb = Program::new(b)
            .run_stream(&stream, Options::default())
            .unwrap();
        assert_eq!(ra.outputs.len(), rows * a.outputs.len());
        assert_eq!(ra.outputs, rb.outputs);
        assert_eq!(ra.out_cycles, rb.out_cycles);
    }

    #[test]
    fn fig2_parameters_give_fig2_cosn() {
        let generated = Design::fig2().netlist("sweep_fig2").unwrap();
        let shipped = crate::netlist::load("fig2_cosn").unwrap();
        assert_eq!(generated.rom_bits(), shipped.rom_bits());
        assert_eq!(generated.flip_flops(), shipped.flip_flops());
        same_outputs(&generated, &shipped, 20_000, 3);
        // Every cosine code at the n where its worst error is.
        let codes: Vec<Vec<u64>> = (0..=32768u64).map(|c| vec![c, 36]).collect();
        let stim = crate::stimulus::from_codes(&shipped, codes);
        let stream = Stream::from_stimulus(&stim);
        let a = Program::new(&generated)
            .run_stream(&stream, Options::default())
            .unwrap();
        let b = Program::new(&shipped)
            .run_stream(&stream, Options::default())
            .unwrap();
        assert_eq!(a.outputs, b.outputs);
    }
}
