//! Random pipelines for cross-checking the Verilog export: every component kind over random
//! mixed signed/unsigned formats (negative and large fraction counts included), every rounding
//! and overflow mode, constant and variable shifts, selects and addresses that reach past the
//! end, enables, power-on values and a feedback loop through a register. Every component's
//! output is an output port, so that nothing is checked only through what follows it.

use glint::format::Format;
use glint::netlist::Netlist;
use glint::stimulus::SplitMix64;
use std::fmt::Write as _;

/// How wide the random formats get.
#[derive(Clone, Copy, Debug)]
pub enum Profile {
    /// Widths up to 16 bits, fractions from −4 to 20: every kind.
    Narrow,
    /// Widths up to 64 bits: the kinds whose intermediates stay within glint's 126 bits.
    Wide,
}

struct Gen {
    rng: SplitMix64,
    profile: Profile,
    /// Signals available as operands: name and format.
    signals: Vec<(String, Format)>,
    components: Vec<String>,
    /// Components that are outputs (name, format).
    outputs: Vec<(String, Format)>,
    next: usize,
}

fn text(f: Format) -> String {
    f.to_string()
}

fn round(rng: &mut SplitMix64) -> &'static str {
    if rng.next_u64() & 1 == 0 {
        "Truncate"
    } else {
        "HalfUp"
    }
}

fn overflow(rng: &mut SplitMix64) -> &'static str {
    if rng.next_u64() & 1 == 0 {
        "Wrap"
    } else {
        "Saturate"
    }
}

impl Gen {
    fn below(&mut self, n: u64) -> u64 {
        self.rng.next_u64() % n
    }

    fn range(&mut self, lo: i64, hi: i64) -> i64 {
        lo + self.below((hi - lo + 1) as u64) as i64
    }

    fn max_width(&self) -> u32 {
        match self.profile {
            Profile::Narrow => 16,
            Profile::Wide => 64,
        }
    }

    fn format(&mut self, max_width: u32) -> Format {
        let signed = self.below(2) == 1;
        let width = self.range(1, max_width as i64) as u32;
        let frac = match self.profile {
            Profile::Narrow => self.range(-4, 20) as i32,
            Profile::Wide => self.range(-2, 10) as i32,
        };
        Format::new(signed, width, frac).unwrap()
    }

    /// A random code of `f` that an `f64` holds exactly (at most 52 significant bits).
    fn code(&mut self, f: Format) -> u64 {
        let code = self.rng.next_u64() & f.mask();
        if f.width > 52 {
            code & ((1 << 52) - 1)
        } else {
            code
        }
    }

    /// A random code of `f` as its exact decimal value.
    fn value(&mut self, f: Format) -> String {
        let code = self.code(f);
        f.decimal_of(code)
    }

    fn name(&mut self) -> String {
        self.next += 1;
        format!("c{}", self.next)
    }

    fn pick(&mut self) -> (String, Format) {
        let i = self.below(self.signals.len() as u64) as usize;
        self.signals[i].clone()
    }

    /// An arithmetic operand: a third of the time a signed one, since slices and comparisons
    /// make most signals unsigned.
    fn operand(&mut self) -> (String, Format) {
        if self.below(3) == 0 {
            if let Some(s) = self.pick_where(|f| f.signed) {
                return s;
            }
        }
        self.pick()
    }

    fn pick_where(&mut self, ok: impl Fn(Format) -> bool) -> Option<(String, Format)> {
        let candidates: Vec<_> = self.signals.iter().filter(|s| ok(s.1)).cloned().collect();
        (!candidates.is_empty()).then(|| {
            let i = self.below(candidates.len() as u64) as usize;
            candidates[i].clone()
        })
    }

    fn add(&mut self, name: &str, format: Format, component: String, output: bool) {
        self.components.push(component);
        self.signals.push((name.to_string(), format));
        if output {
            self.outputs.push((name.to_string(), format));
        }
    }

    /// A slice of `bits` bits of some signal at least that wide, as an unsigned integer.
    fn uint(&mut self, bits: u32) -> (String, Format) {
        let (a, fa) = self
            .pick_where(|f| f.width >= bits)
            .unwrap_or_else(|| ("in_valid".to_string(), Format::BIT));
        let bits = bits.min(fa.width);
        let lo = self.range(0, (fa.width - bits) as i64) as u32;
        let name = self.name();
        let f = Format::uint(bits);
        let c = format!(
            "Slice(name: \"{name}\", a: \"{a}\", hi: {}, lo: {lo})",
            lo + bits - 1
        );
        self.add(&name, f, c, true);
        (name, f)
    }

    fn bit(&mut self) -> String {
        match self.pick_where(|f| f == Format::BIT) {
            Some((n, _)) if self.below(3) != 0 => n,
            _ => self.uint(1).0,
        }
    }

    fn component(&mut self) {
        let name = self.name();
        let maxw = self.max_width();
        match self.below(12) {
            0 => {
                let f = self.format(maxw.min(48));
                let v = self.value(f);
                let c = format!(
                    "Const(name: \"{name}\", format: \"{}\", value: {v})",
                    text(f)
                );
                self.add(&name, f, c, true);
            }
            1 => {
                let (a, fa) = self.operand();
                let (b, fb) = self.operand();
                let out = self.format(maxw);
                let frac = fa.frac.max(fb.frac).max(out.frac);
                let aligned = |f: Format| f.width as i32 + frac - f.frac;
                if aligned(fa).max(aligned(fb)) + 1 > 126 {
                    return;
                }
                let op = if self.below(2) == 0 { "Add" } else { "Sub" };
                let c = format!(
                    "Add(name: \"{name}\", op: {op}, a: \"{a}\", b: \"{b}\", format: \"{}\", round: {}, overflow: {})",
                    text(out),
                    round(&mut self.rng),
                    overflow(&mut self.rng)
                );
                self.add(&name, out, c, true);
            }
            2 => {
                let (a, fa) = self.operand();
                let (b, fb) = self.operand();
                let out = self.format(maxw);
                let shift_up = (out.frac - fa.frac - fb.frac).max(0);
                if fa.width as i32 + fb.width as i32 + shift_up > 126 {
                    return;
                }
                let c = format!(
                    "Mul(name: \"{name}\", a: \"{a}\", b: \"{b}\", format: \"{}\", round: {}, overflow: {})",
                    text(out),
                    round(&mut self.rng),
                    overflow(&mut self.rng)
                );
                self.add(&name, out, c, true);
            }
            3 => {
                let (a, fa) = self.operand();
                let (b, fb) = self.operand();
                let frac = fa.frac.max(fb.frac);
                let bits = (fa.width as i32 + frac - fa.frac).max(fb.width as i32 + frac - fb.frac);
                if bits + 1 > 126 {
                    return;
                }
                let op = ["Lt", "Le", "Gt", "Ge", "Eq", "Ne"][self.below(6) as usize];
                let c = format!("Cmp(name: \"{name}\", op: {op}, a: \"{a}\", b: \"{b}\")");
                self.add(&name, Format::BIT, c, true);
            }
            4 => {
                let sel_bits = self.range(1, 3) as u32;
                let (sel, fsel) = self.uint(sel_bits);
                let reach = 1i64 << fsel.width;
                let count = self.range(2, reach.min(6)) as usize;
                let (d0, f) = self.pick();
                let mut data = vec![d0];
                for _ in 1..count {
                    match self.pick_where(|g| g == f) {
                        Some((d, _)) if self.below(2) == 0 => data.push(d),
                        _ => {
                            let k = self.name();
                            let v = self.value(f);
                            let c = format!(
                                "Const(name: \"{k}\", format: \"{}\", value: {v})",
                                text(f)
                            );
                            self.add(&k, f, c, false);
                            data.push(k);
                        }
                    }
                }
                let list: Vec<String> = data.iter().map(|d| format!("\"{d}\"")).collect();
                let c = format!(
                    "Mux(name: \"{name}\", sel: \"{sel}\", inputs: [{}])",
                    list.join(", ")
                );
                self.add(&name, f, c, true);
            }
            5 => {
                let addr_bits = self.range(1, 5) as u32;
                let (addr, fa) = self.uint(addr_bits);
                let entries = self.range(1, 1 << fa.width) as usize;
                let f = self.format(maxw.min(40));
                let values: Vec<String> = (0..entries).map(|_| self.value(f)).collect();
                let c = format!(
                    "Rom(name: \"{name}\", addr: \"{addr}\", format: \"{}\", contents: Values([{}]))",
                    text(f),
                    values.join(", ")
                );
                self.add(&name, f, c, true);
            }
            6 => {
                let (d, f) = self.pick();
                let reset = self.value(f);
                let en = if self.below(3) != 0 {
                    format!(", en: \"{}\"", self.bit())
                } else {
                    String::new()
                };
                let c = format!("Reg(name: \"{name}\", d: \"{d}\"{en}, reset: {reset})");
                self.add(&name, f, c, true);
            }
            7 => {
                let (a, fa) = self.pick();
                let dir = if self.below(2) == 0 { "Left" } else { "Right" };
                let out = if self.below(4) == 0 {
                    fa
                } else {
                    self.format(maxw)
                };
                let (by, max_amount) = if self.below(2) == 0 {
                    let k = self.range(0, 6);
                    (format!("by: {k}"), k)
                } else {
                    let bits = self.range(1, 3) as u32;
                    let (amount, f) = self.uint(bits);
                    (format!("amount: \"{amount}\""), (1i64 << f.width) - 1)
                };
                if dir == "Left"
                    && fa.width as i64 + max_amount + (out.frac - fa.frac).max(0) as i64 > 126
                {
                    return;
                }
                let format = if out == fa && self.below(2) == 0 {
                    String::new()
                } else {
                    format!(", format: \"{}\"", text(out))
                };
                let c = format!(
                    "Shift(name: \"{name}\", a: \"{a}\", dir: {dir}, {by}{format}, round: {}, overflow: {})",
                    round(&mut self.rng),
                    overflow(&mut self.rng)
                );
                self.add(&name, out, c, true);
            }
            8 => {
                let (a, fa) = self.pick();
                let lo = self.range(0, fa.width as i64 - 1) as u32;
                let hi = self.range(lo as i64, fa.width as i64 - 1) as u32;
                let width = hi - lo + 1;
                let (f, format) = if self.below(2) == 0 {
                    (Format::uint(width), String::new())
                } else {
                    let frac = self.range(-3, 12) as i32;
                    let f = Format::new(self.below(2) == 1, width, frac).unwrap();
                    (f, format!(", format: \"{}\"", text(f)))
                };
                let c = format!("Slice(name: \"{name}\", a: \"{a}\", hi: {hi}, lo: {lo}{format})");
                self.add(&name, f, c, true);
            }
            9 => {
                let parts = self.range(1, 3);
                let mut names = Vec::new();
                let mut total = 0;
                for _ in 0..parts {
                    let left = 64 - total;
                    if let Some((p, f)) = self.pick_where(|f| f.width <= left) {
                        total += f.width;
                        names.push(format!("\"{p}\""));
                    }
                }
                if names.is_empty() {
                    return;
                }
                let (f, format) = if self.below(2) == 0 {
                    (Format::uint(total), String::new())
                } else {
                    let frac = self.range(-2, 16) as i32;
                    let f = Format::new(self.below(2) == 1, total, frac).unwrap();
                    (f, format!(", format: \"{}\"", text(f)))
                };
                let c = format!(
                    "Concat(name: \"{name}\", parts: [{}]{format})",
                    names.join(", ")
                );
                self.add(&name, f, c, true);
            }
            10 => {
                let (a, fa) = self.pick();
                let out = self.format(maxw);
                if fa.width as i32 + (out.frac - fa.frac).max(0) > 126 {
                    return;
                }
                let mut bounds = String::new();
                if self.below(2) == 0 {
                    let mut x = self.code(out);
                    let mut y = self.code(out);
                    if out.int_of(x) > out.int_of(y) {
                        std::mem::swap(&mut x, &mut y);
                    }
                    if self.below(2) == 0 {
                        let _ = write!(bounds, ", min: {}", out.decimal_of(x));
                    }
                    if self.below(2) == 0 {
                        let _ = write!(bounds, ", max: {}", out.decimal_of(y));
                    }
                }
                let c = format!(
                    "Sat(name: \"{name}\", a: \"{a}\", format: \"{}\", round: {}{bounds})",
                    text(out),
                    round(&mut self.rng)
                );
                self.add(&name, out, c, true);
            }
            _ => {
                let count = self.range(1, 6);
                let inputs: Vec<String> =
                    (0..count).map(|_| format!("\"{}\"", self.bit())).collect();
                let f = Format::uint(64 - (count as u64).leading_zeros());
                let c = format!(
                    "Priority(name: \"{name}\", inputs: [{}])",
                    inputs.join(", ")
                );
                self.add(&name, f, c, true);
            }
        }
    }
}

/// The RON text of a random pipeline of about `components` components.
pub fn pipeline(seed: u64, components: usize, profile: Profile) -> String {
    let mut g = Gen {
        rng: SplitMix64::new(seed),
        profile,
        signals: vec![("in_valid".into(), Format::BIT)],
        components: Vec::new(),
        outputs: Vec::new(),
        next: 0,
    };
    let maxw = g.max_width();
    let mut inputs = Vec::new();
    for i in 0..3 {
        let f = g.format(maxw);
        inputs.push(format!("(name: \"x{i}\", format: \"{}\")", text(f)));
        g.signals.push((format!("x{i}"), f));
    }
    // A register in a loop: its next value is computed from the last components.
    let fb = g.format(maxw.min(24));
    let reset = g.value(fb);
    g.add(
        "fb",
        fb,
        format!(
            "Reg(name: \"fb\", d: \"fb_next\", format: \"{}\", reset: {reset})",
            text(fb)
        ),
        true,
    );
    g.components
        .push("Reg(name: \"v\", d: \"in_valid\")".to_string());
    while g.components.len() < components {
        g.component();
    }
    let (last, _) = g.signals.last().cloned().unwrap();
    let c = format!(
        "Sat(name: \"fb_next\", a: \"{last}\", format: \"{}\", round: {})",
        text(fb),
        round(&mut g.rng)
    );
    g.add("fb_next", fb, c, true);
    let outputs: Vec<String> = g
        .outputs
        .iter()
        .map(|(n, f)| format!("(name: \"o_{n}\", format: \"{}\", from: \"{n}\")", text(*f)))
        .collect();
    format!(
        "Pipeline(\n    name: \"random_{seed}\",\n    inputs: [{}],\n    outputs: [\n        {}\n    ],\n    out_valid: \"v\",\n    components: [\n        {}\n    ],\n)\n",
        inputs.join(", "),
        outputs.join(",\n        "),
        g.components.join(",\n        ")
    )
}

/// Elaborates random pipeline `seed`, its text written to `dir/random_<seed>.ron`.
pub fn load(dir: &std::path::Path, seed: u64, components: usize, profile: Profile) -> Netlist {
    let text = pipeline(seed, components, profile);
    let path = dir.join(format!("random_{seed}.ron"));
    std::fs::write(&path, &text).unwrap();
    glint::netlist::load(path.to_str().unwrap())
        .unwrap_or_else(|e| panic!("the generator wrote a bad pipeline: {e}\n{text}"))
}
