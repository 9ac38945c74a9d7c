//! Shared by the kernel's tests: a trace that records every signal of every cycle, random
//! stimuli with bubbles, and random synthetic netlists covering every component kind, every
//! rounding and every overflow mode, the fast and the wide arithmetic paths, register loops.
#![allow(dead_code)]

use glint::format::Format;
use glint::netlist::Netlist;
use glint::sim::Trace;
use glint::stimulus::SplitMix64;

/// Records every signal's code at every cycle.
#[derive(Default)]
pub struct Recorder {
    /// (cycle, values) per traced cycle.
    pub cycles: Vec<(u64, Vec<u64>)>,
    /// The cycle count `finish` was given.
    pub finished: Option<u64>,
}

impl Trace for Recorder {
    fn cycle(&mut self, cycle: u64, values: &[u64]) -> glint::Result<()> {
        self.cycles.push((cycle, values.to_vec()));
        Ok(())
    }
    fn finish(&mut self, cycles: u64) -> glint::Result<()> {
        self.finished = Some(cycles);
        Ok(())
    }
}

/// A random synthetic netlist's RON text.
pub fn synthetic(seed: u64) -> String {
    let mut g = Gen {
        rng: SplitMix64::new(seed ^ 0x5EED),
        comps: Vec::new(),
        pool: vec![("in_valid".into(), Format::BIT)],
        next: 0,
    };
    let mut inputs = Vec::new();
    for i in 0..(1 + g.below(3)) {
        let f = g.format();
        inputs.push(format!("(name: \"i{i}\", format: \"{f}\")"));
        g.pool.push((format!("i{i}"), f));
    }
    for _ in 0..(14 + g.below(14)) {
        g.component();
    }
    g.loops();
    g.comps.push("Reg(name: \"v1\", d: \"in_valid\")".into());
    g.comps.push("Reg(name: \"v2\", d: \"v1\")".into());
    let mut outputs = Vec::new();
    for o in 0..2 {
        let (name, f) = g.pick(|_| true);
        outputs.push(format!(
            "(name: \"o{o}\", format: \"{f}\", from: \"{name}\")"
        ));
    }
    format!(
        "Pipeline(name: \"synth{seed}\", inputs: [{}], outputs: [{}], out_valid: \"v2\", components: [\n{}\n])\n",
        inputs.join(", "),
        outputs.join(", "),
        g.comps.join(",\n")
    )
}

struct Gen {
    rng: SplitMix64,
    comps: Vec<String>,
    pool: Vec<(String, Format)>,
    next: usize,
}

const WIDTHS: &[u32] = &[
    1, 2, 3, 4, 5, 8, 12, 16, 20, 24, 31, 32, 33, 40, 47, 52, 53, 62, 63, 64,
];

impl Gen {
    fn below(&mut self, n: u64) -> u64 {
        self.rng.next_u64() % n
    }

    fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }

    fn format(&mut self) -> Format {
        let width = WIDTHS[self.below(WIDTHS.len() as u64) as usize];
        let frac = self.below(49) as i32 - 8;
        Format::new(self.chance(50), width, frac).unwrap()
    }

    fn format_of_width(&mut self, width: u32) -> Format {
        let frac = self.below(49) as i32 - 8;
        Format::new(self.chance(50), width, frac).unwrap()
    }

    fn name(&mut self) -> String {
        self.next += 1;
        format!("c{}", self.next)
    }

    fn pick(&mut self, ok: impl Fn(Format) -> bool) -> (String, Format) {
        let candidates: Vec<(String, Format)> =
            self.pool.iter().filter(|(_, f)| ok(*f)).cloned().collect();
        let i = self.below(candidates.len() as u64) as usize;
        candidates[i].clone()
    }

    fn round(&mut self) -> &'static str {
        if self.chance(50) {
            "Truncate"
        } else {
            "HalfUp"
        }
    }

    fn overflow(&mut self) -> &'static str {
        if self.chance(50) {
            "Wrap"
        } else {
            "Saturate"
        }
    }

    /// A real number that is exactly the code `code` of `f` (f64-exact: width ≤ 52).
    fn real(f: Format, code: u64) -> String {
        format!("{:?}", f.real_of(code))
    }

    fn random_code(&mut self, f: Format) -> u64 {
        self.rng.next_u64() & f.mask()
    }

    fn add(&mut self, text: String, name: String, f: Format) {
        self.comps.push(text);
        self.pool.push((name, f));
    }

    /// An unsigned integer of 1..=max_bits bits, sliced from some signal.
    fn small_uint(&mut self, max_bits: u32) -> (String, u32) {
        let (a, fa) = self.pick(|_| true);
        let bits = 1 + self.below(max_bits.min(fa.width) as u64) as u32;
        let lo = self.below((fa.width - bits + 1) as u64) as u32;
        let name = self.name();
        self.add(
            format!(
                "Slice(name: \"{name}\", a: \"{a}\", hi: {}, lo: {lo})",
                lo + bits - 1
            ),
            name.clone(),
            Format::uint(bits),
        );
        (name, bits)
    }

    fn flag(&mut self) -> String {
        self.pick(|f| f == Format::BIT).0
    }

    fn component(&mut self) {
        let name = self.name();
        match self.below(13) {
            0 => {
                let w = 1 + self.below(52) as u32;
                let f = self.format_of_width(w);
                let code = self.random_code(f);
                let v = Self::real(f, code);
                self.add(
                    format!("Const(name: \"{name}\", format: \"{f}\", value: {v})"),
                    name,
                    f,
                );
            }
            1 => {
                let (a, fa) = self.pick(|_| true);
                let lo = self.below(fa.width as u64) as u32;
                let hi = lo + self.below((fa.width - lo) as u64) as u32;
                let w = hi - lo + 1;
                if self.chance(50) {
                    let f = self.format_of_width(w);
                    self.add(
                        format!("Slice(name: \"{name}\", a: \"{a}\", hi: {hi}, lo: {lo}, format: \"{f}\")"),
                        name,
                        f,
                    );
                } else {
                    self.add(
                        format!("Slice(name: \"{name}\", a: \"{a}\", hi: {hi}, lo: {lo})"),
                        name,
                        Format::uint(w),
                    );
                }
            }
            2 => {
                let mut parts = Vec::new();
                let mut total = 0;
                for _ in 0..(1 + self.below(4)) {
                    let (p, fp) = self.pick(|f| f.width <= 40);
                    if total + fp.width > 64 {
                        break;
                    }
                    total += fp.width;
                    parts.push(format!("\"{p}\""));
                }
                if parts.is_empty() {
                    return;
                }
                let f = if self.chance(50) {
                    self.format_of_width(total)
                } else {
                    Format::uint(total)
                };
                self.add(
                    format!(
                        "Concat(name: \"{name}\", parts: [{}], format: \"{f}\")",
                        parts.join(", ")
                    ),
                    name,
                    f,
                );
            }
            3 => {
                let (a, _) = self.pick(|_| true);
                let (b, _) = self.pick(|_| true);
                let op = ["Lt", "Le", "Gt", "Ge", "Eq", "Ne"][self.below(6) as usize];
                self.add(
                    format!("Cmp(name: \"{name}\", op: {op}, a: \"{a}\", b: \"{b}\")"),
                    name,
                    Format::BIT,
                );
            }
            4 => {
                let (a, _) = self.pick(|_| true);
                let (b, _) = self.pick(|_| true);
                let f = self.format();
                let op = if self.chance(50) { "Add" } else { "Sub" };
                let (r, o) = (self.round(), self.overflow());
                self.add(
                    format!("Add(name: \"{name}\", op: {op}, a: \"{a}\", b: \"{b}\", format: \"{f}\", round: {r}, overflow: {o})"),
                    name,
                    f,
                );
            }
            5 => {
                let (a, fa) = self.pick(|_| true);
                let (b, fb) = self.pick(|f| f.width + fa.width <= 100);
                let f = self.format();
                if fa.width as i64 + fb.width as i64 + (f.frac - fa.frac - fb.frac).max(0) as i64
                    > 126
                {
                    return;
                }
                let (r, o) = (self.round(), self.overflow());
                self.add(
                    format!("Mul(name: \"{name}\", a: \"{a}\", b: \"{b}\", format: \"{f}\", round: {r}, overflow: {o})"),
                    name,
                    f,
                );
            }
            6 => {
                let (a, _) = self.pick(|_| true);
                let w = 1 + self.below(52) as u32;
                let f = self.format_of_width(w);
                let r = self.round();
                let mut bounds = String::new();
                if self.chance(60) {
                    let (x, y) = (self.random_code(f), self.random_code(f));
                    let (lo, hi) = if f.int_of(x) <= f.int_of(y) {
                        (x, y)
                    } else {
                        (y, x)
                    };
                    if self.chance(70) {
                        bounds.push_str(&format!(", min: {}", Self::real(f, lo)));
                    }
                    if self.chance(70) {
                        bounds.push_str(&format!(", max: {}", Self::real(f, hi)));
                    }
                }
                self.add(
                    format!(
                        "Sat(name: \"{name}\", a: \"{a}\", format: \"{f}\", round: {r}{bounds})"
                    ),
                    name,
                    f,
                );
            }
            7 => {
                let (a, fa) = self.pick(|f| f.width <= 48);
                let f = if self.chance(30) { fa } else { self.format() };
                let left = self.chance(50);
                let dir = if left { "Left" } else { "Right" };
                let (r, o) = (self.round(), self.overflow());
                let amount = if self.chance(50) {
                    let by = self.below(24);
                    if left && fa.width as i64 + by as i64 + (f.frac - fa.frac).max(0) as i64 > 126
                    {
                        return;
                    }
                    format!("by: {by}")
                } else {
                    let (k, bits) = self.small_uint(4);
                    let max = (1i64 << bits) - 1;
                    if left && fa.width as i64 + max + (f.frac - fa.frac).max(0) as i64 > 126 {
                        return;
                    }
                    format!("amount: \"{k}\"")
                };
                self.add(
                    format!("Shift(name: \"{name}\", a: \"{a}\", dir: {dir}, {amount}, format: \"{f}\", round: {r}, overflow: {o})"),
                    name,
                    f,
                );
            }
            8 => {
                let (addr, bits) = self.small_uint(6);
                let w = 1 + self.below(40) as u32;
                let f = self.format_of_width(w);
                let full = 1u64 << bits;
                let count = if self.chance(50) {
                    full
                } else {
                    1 + self.below(full)
                };
                let words: Vec<String> = (0..count)
                    .map(|_| {
                        let c = self.random_code(f);
                        Self::real(f, c)
                    })
                    .collect();
                self.add(
                    format!("Rom(name: \"{name}\", addr: \"{addr}\", format: \"{f}\", contents: Values([{}]))", words.join(", ")),
                    name,
                    f,
                );
            }
            9 => {
                let (sel, bits) = self.small_uint(3);
                let (first, f) = self.pick(|_| true);
                let count = 2 + self.below((1u64 << bits) - 1);
                let mut inputs = vec![format!("\"{first}\"")];
                while (inputs.len() as u64) < count {
                    let (other, _) = self.pick(|g| g == f);
                    inputs.push(format!("\"{other}\""));
                }
                self.add(
                    format!(
                        "Mux(name: \"{name}\", sel: \"{sel}\", inputs: [{}])",
                        inputs.join(", ")
                    ),
                    name,
                    f,
                );
            }
            10 => {
                let count = 1 + self.below(6) as usize;
                let inputs: Vec<String> =
                    (0..count).map(|_| format!("\"{}\"", self.flag())).collect();
                let bits = usize::BITS - count.leading_zeros();
                self.add(
                    format!(
                        "Priority(name: \"{name}\", inputs: [{}])",
                        inputs.join(", ")
                    ),
                    name,
                    Format::uint(bits),
                );
            }
            _ => {
                let (d, f) = self.pick(|_| true);
                let en = if self.chance(60) {
                    format!(", en: \"{}\"", self.flag())
                } else {
                    String::new()
                };
                let reset = if f.width <= 52 {
                    let c = self.random_code(f);
                    Self::real(f, c)
                } else {
                    "0.0".into()
                };
                self.add(
                    format!("Reg(name: \"{name}\", d: \"{d}\"{en}, reset: {reset})"),
                    name,
                    f,
                );
            }
        }
    }

    /// An accumulator (a register fed back through an adder) and a pair of registers that
    /// swap values each enabled clock (a loop of registers reading registers).
    fn loops(&mut self) {
        let f = self.format();
        let (x, _) = self.pick(|_| true);
        let (acc, sum) = (self.name(), self.name());
        let (r, o) = (self.round(), self.overflow());
        self.comps.push(format!(
            "Reg(name: \"{acc}\", d: \"{sum}\", format: \"{f}\")"
        ));
        self.comps.push(format!(
            "Add(name: \"{sum}\", a: \"{acc}\", b: \"{x}\", format: \"{f}\", round: {r}, overflow: {o})"
        ));
        self.pool.push((acc, f));
        self.pool.push((sum, f));
        if self.chance(50) {
            let g = Format::new(false, 8, 0).unwrap();
            let (a, b) = (self.name(), self.name());
            let en = self.flag();
            self.comps.push(format!(
                "Reg(name: \"{a}\", d: \"{b}\", format: \"{g}\", reset: 3.0)"
            ));
            self.comps.push(format!(
                "Reg(name: \"{b}\", d: \"{a}\", en: \"{en}\", format: \"{g}\", reset: 200.0)"
            ));
            self.pool.push((a, g));
            self.pool.push((b, g));
        }
    }
}

/// Elaborates a synthetic netlist from memory.
pub fn load_synthetic(seed: u64) -> Netlist {
    let text = synthetic(seed);
    let source = glint::netlist::PipelineSource::Text(format!("synth{seed}.ron"));
    glint::netlist::load_source(&text, &source)
        .unwrap_or_else(|e| panic!("synthetic netlist {seed} does not elaborate: {e}\n{text}"))
}
