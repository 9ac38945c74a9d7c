//! The tests' one random netlist generator: every component kind over random mixed
//! signed/unsigned formats (negative and large fraction counts included), every rounding and
//! overflow mode, constant and variable shifts, selects and addresses that reach past the end,
//! enables, power-on values, and register loops (one through everything, an accumulator, and
//! a pair of registers that swap values). Every component's output is an output port, so that
//! nothing is checked only through what follows it. [`Coverage`] says what a corpus exercised.

use glint::component::Primitive;
use glint::format::Format;
use glint::netlist::{Netlist, PipelineSource};
use glint::stimulus::SplitMix64;
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// How wide the random formats get.
#[derive(Clone, Copy, Debug)]
pub enum Profile {
    /// Widths up to 16 bits, fractions from −4 to 20: every kind.
    Narrow,
    /// Widths up to 64 bits, fractions from −2 to 10: every kind, those whose intermediates
    /// would pass glint's 126 bits left out.
    Wide,
    /// Widths on and beside the kernel's word boundaries (1 to 64 bits: 31–33, 52–53, 62–64
    /// among them), fractions from −8 to 40: the kernel's fast and wide arithmetic paths.
    Boundaries,
}

/// The widths of [`Profile::Boundaries`].
const BOUNDARY_WIDTHS: &[u32] = &[
    1, 2, 3, 4, 5, 8, 12, 16, 20, 24, 31, 32, 33, 40, 47, 52, 53, 62, 63, 64,
];

/// The RON text of random pipeline `seed` of about `components` components (its name
/// `random_<seed>`).
pub fn text(seed: u64, components: usize, profile: Profile) -> String {
    let mut g = Gen {
        rng: SplitMix64::new(seed),
        profile,
        signals: vec![("in_valid".into(), Format::BIT)],
        components: Vec::new(),
        outputs: Vec::new(),
        next: 0,
        gated: false,
    };
    // A third of the pipelines hold data only in registers loaded with `in_valid`, so that
    // the kernel may count their bubble stretches without stepping them.
    g.gated = g.below(3) == 0;
    let maxw = g.max_width();
    let mut inputs = Vec::new();
    for i in 0..1 + g.below(3) {
        let f = g.format(maxw);
        inputs.push(format!("(name: \"x{i}\", format: \"{f}\")"));
        g.signals.push((format!("x{i}"), f));
    }
    // A register in a loop through everything: its next value is computed from the last
    // component.
    let fb = g.format(maxw.min(24));
    let reset = g.value(fb);
    let en = g.enable(true);
    g.add(
        "fb",
        fb,
        format!("Reg(name: \"fb\", d: \"fb_next\"{en}, format: \"{fb}\", reset: {reset})"),
        true,
    );
    g.components
        .push("Reg(name: \"v1\", d: \"in_valid\")".into());
    g.components.push("Reg(name: \"v2\", d: \"v1\")".into());
    g.loops();
    while g.components.len() < components {
        g.component();
    }
    let (last, _) = g.signals.last().cloned().unwrap();
    let round = g.round();
    g.add(
        "fb_next",
        fb,
        format!("Sat(name: \"fb_next\", a: \"{last}\", format: \"{fb}\", round: {round})"),
        true,
    );
    let outputs: Vec<String> = g
        .outputs
        .iter()
        .map(|(n, f)| format!("(name: \"o_{n}\", format: \"{f}\", from: \"{n}\")"))
        .collect();
    format!(
        "Pipeline(\n    name: \"random_{seed}\",\n    inputs: [{}],\n    outputs: [\n        {}\n    ],\n    out_valid: \"v2\",\n    components: [\n        {}\n    ],\n)\n",
        inputs.join(", "),
        outputs.join(",\n        "),
        g.components.join(",\n        ")
    )
}

/// Random pipeline `seed` elaborated from memory (as `random_<seed>.ron`).
pub fn netlist(seed: u64, components: usize, profile: Profile) -> Netlist {
    let text = text(seed, components, profile);
    let source = PipelineSource::Text(format!("random_{seed}.ron"));
    glint::netlist::load_source(&text, &source)
        .unwrap_or_else(|e| panic!("the generator wrote a bad pipeline: {e}\n{text}"))
}

/// Random pipeline `seed` written to `dir/random_<seed>.ron` and elaborated from there, so
/// that a failing test leaves the file to read.
pub fn load(dir: &std::path::Path, seed: u64, components: usize, profile: Profile) -> Netlist {
    let text = text(seed, components, profile);
    let path = dir.join(format!("random_{seed}.ron"));
    std::fs::write(&path, &text).unwrap();
    glint::netlist::load(path.to_str().unwrap())
        .unwrap_or_else(|e| panic!("the generator wrote a bad pipeline: {e}\n{text}"))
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
    /// Every register holding data is loaded with `in_valid` only.
    gated: bool,
}

impl Gen {
    fn below(&mut self, n: u64) -> u64 {
        self.rng.next_u64() % n
    }

    fn range(&mut self, lo: i64, hi: i64) -> i64 {
        lo + self.below((hi - lo + 1) as u64) as i64
    }

    fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }

    fn round(&mut self) -> &'static str {
        if self.below(2) == 0 {
            "Truncate"
        } else {
            "HalfUp"
        }
    }

    fn overflow(&mut self) -> &'static str {
        if self.below(2) == 0 {
            "Wrap"
        } else {
            "Saturate"
        }
    }

    fn max_width(&self) -> u32 {
        match self.profile {
            Profile::Narrow => 16,
            Profile::Wide | Profile::Boundaries => 64,
        }
    }

    fn frac(&mut self) -> i32 {
        match self.profile {
            Profile::Narrow => self.range(-4, 20) as i32,
            Profile::Wide => self.range(-2, 10) as i32,
            Profile::Boundaries => self.range(-8, 40) as i32,
        }
    }

    /// A random format at most `max_width` bits wide.
    fn format(&mut self, max_width: u32) -> Format {
        let width = match self.profile {
            Profile::Boundaries => {
                let fitting: Vec<u32> = BOUNDARY_WIDTHS
                    .iter()
                    .copied()
                    .filter(|&w| w <= max_width)
                    .collect();
                fitting[self.below(fitting.len() as u64) as usize]
            }
            _ => self.range(1, max_width as i64) as u32,
        };
        self.format_of_width(width)
    }

    fn format_of_width(&mut self, width: u32) -> Format {
        let signed = self.below(2) == 1;
        let frac = self.frac();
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

    /// The `en` parameter of a register: `in_valid` in a gated pipeline when the register
    /// holds data (`data`), else two times in three some random bit.
    fn enable(&mut self, data: bool) -> String {
        if self.gated && data {
            ", en: \"in_valid\"".into()
        } else if self.below(3) != 0 {
            format!(", en: \"{}\"", self.bit())
        } else {
            String::new()
        }
    }

    /// An accumulator (a register fed back through an adder or a subtractor) and, half the time, a pair of
    /// registers that swap values each enabled clock (a loop of registers reading registers).
    fn loops(&mut self) {
        let maxw = self.max_width();
        let f = self.format(maxw);
        let (x, _) = self.pick();
        let (acc, sum) = (self.name(), self.name());
        let (r, o) = (self.round(), self.overflow());
        let op = if self.below(2) == 0 { "Add" } else { "Sub" };
        let en = self.enable(true);
        self.add(
            &acc,
            f,
            format!("Reg(name: \"{acc}\", d: \"{sum}\"{en}, format: \"{f}\")"),
            true,
        );
        self.add(
            &sum,
            f,
            format!("Add(name: \"{sum}\", op: {op}, a: \"{acc}\", b: \"{x}\", format: \"{f}\", round: {r}, overflow: {o})"),
            true,
        );
        if self.below(2) == 0 {
            let g = Format::uint(8);
            let (a, b) = (self.name(), self.name());
            let en = self.bit();
            let en = if self.gated { "in_valid".into() } else { en };
            self.add(
                &a,
                g,
                format!("Reg(name: \"{a}\", d: \"{b}\", format: \"{g}\", reset: 3)"),
                true,
            );
            self.add(
                &b,
                g,
                format!(
                    "Reg(name: \"{b}\", d: \"{a}\", en: \"{en}\", format: \"{g}\", reset: 200)"
                ),
                true,
            );
        }
    }

    fn component(&mut self) {
        let name = self.name();
        let maxw = self.max_width();
        match self.below(12) {
            0 => {
                let f = self.format(maxw.min(52));
                let v = self.value(f);
                let c = format!("Const(name: \"{name}\", format: \"{f}\", value: {v})");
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
                let (r, o) = (self.round(), self.overflow());
                let c = format!(
                    "Add(name: \"{name}\", op: {op}, a: \"{a}\", b: \"{b}\", format: \"{out}\", round: {r}, overflow: {o})"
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
                let (r, o) = (self.round(), self.overflow());
                let c = format!(
                    "Mul(name: \"{name}\", a: \"{a}\", b: \"{b}\", format: \"{out}\", round: {r}, overflow: {o})"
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
                // A select of 1 to 3 bits over 2 to 2^bits inputs: fewer reach past the end.
                let sel_bits = self.range(1, 3) as u32;
                let (sel, fsel) = self.uint(sel_bits);
                let count = self.range(2, 1 << fsel.width.max(1)) as usize;
                let (d0, f) = self.pick();
                let mut data = vec![d0];
                for _ in 1..count {
                    match self.pick_where(|g| g == f) {
                        Some((d, _)) if self.below(2) == 0 => data.push(d),
                        _ => {
                            let k = self.name();
                            let v = self.value(f);
                            let c = format!("Const(name: \"{k}\", format: \"{f}\", value: {v})");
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
                // Half the ROMs fill their address space, the others end before it.
                let addr_bits = self.range(1, 6) as u32;
                let (addr, fa) = self.uint(addr_bits);
                let full = 1i64 << fa.width;
                let entries = if self.below(2) == 0 {
                    full
                } else {
                    self.range(1, full)
                };
                let f = self.format(maxw.min(40));
                let values: Vec<String> = (0..entries).map(|_| self.value(f)).collect();
                let c = format!(
                    "Rom(name: \"{name}\", addr: \"{addr}\", format: \"{f}\", contents: Values([{}]))",
                    values.join(", ")
                );
                self.add(&name, f, c, true);
            }
            6 => {
                let (d, f) = self.pick();
                let en = self.enable(true);
                let reset = if self.below(4) == 0 {
                    String::new()
                } else {
                    format!(", reset: {}", self.value(f))
                };
                let format = if self.below(4) == 0 {
                    format!(", format: \"{f}\"")
                } else {
                    String::new()
                };
                let c = format!("Reg(name: \"{name}\", d: \"{d}\"{en}{format}{reset})");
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
                    let k = if self.below(2) == 0 {
                        self.range(0, 6)
                    } else {
                        self.range(0, 23)
                    };
                    (format!("by: {k}"), k)
                } else {
                    let bits = self.range(1, 4) as u32;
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
                    format!(", format: \"{out}\"")
                };
                let (r, o) = (self.round(), self.overflow());
                let c = format!(
                    "Shift(name: \"{name}\", a: \"{a}\", dir: {dir}, {by}{format}, round: {r}, overflow: {o})"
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
                    let f = self.format_of_width(width);
                    (f, format!(", format: \"{f}\""))
                };
                let c = format!("Slice(name: \"{name}\", a: \"{a}\", hi: {hi}, lo: {lo}{format})");
                self.add(&name, f, c, true);
            }
            9 => {
                let parts = self.range(1, 4);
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
                    let f = self.format_of_width(total);
                    (f, format!(", format: \"{f}\""))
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
                if self.chance(60) {
                    let mut x = self.code(out);
                    let mut y = self.code(out);
                    if out.int_of(x) > out.int_of(y) {
                        std::mem::swap(&mut x, &mut y);
                    }
                    if self.chance(70) {
                        let _ = write!(bounds, ", min: {}", out.decimal_of(x));
                    }
                    if self.chance(70) {
                        let _ = write!(bounds, ", max: {}", out.decimal_of(y));
                    }
                }
                let r = self.round();
                let c = format!(
                    "Sat(name: \"{name}\", a: \"{a}\", format: \"{out}\", round: {r}{bounds})"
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

/// What a corpus of pipelines exercised, so that a generator change cannot quietly stop
/// testing a kind or a mode.
#[derive(Default)]
pub struct Coverage {
    seen: BTreeSet<String>,
}

impl Coverage {
    /// Notes the kinds and modes of `net`'s components.
    pub fn record(&mut self, net: &Netlist) {
        for node in &net.nodes {
            let sign = |f: Format| if f.signed { "s" } else { "u" };
            let mut tags = vec![node.kind.name().to_string()];
            match &node.kind {
                Primitive::Add(a) => tags.push(format!(
                    "Add {:?} {:?} {:?} {}{}",
                    a.op,
                    a.round,
                    a.overflow,
                    sign(a.a),
                    sign(a.b)
                )),
                Primitive::Mul(m) => tags.push(format!(
                    "Mul {:?} {:?} {}{}",
                    m.round,
                    m.overflow,
                    sign(m.a),
                    sign(m.b)
                )),
                Primitive::Shift(s) => tags.push(format!(
                    "Shift {:?} {} {:?} {:?}",
                    s.dir,
                    if s.by.is_some() { "const" } else { "var" },
                    s.round,
                    s.overflow
                )),
                Primitive::Sat(s) => tags.push(format!("Sat {:?}", s.round)),
                Primitive::Cmp(c) => {
                    tags.push(format!("Cmp {:?} {}{}", c.op, sign(c.a), sign(c.b)))
                }
                Primitive::Mux(m)
                    if (m.count as u64)
                        < 1 << net.signals[node.inputs[0] as usize].format.width =>
                {
                    tags.push("Mux past the end".into())
                }
                Primitive::Rom(r) if (r.words.len() as u64) < 1 << r.addr_width => {
                    tags.push("Rom past the end".into())
                }
                Primitive::Reg(r) if r.has_enable => tags.push("Reg enable".into()),
                _ => {}
            }
            self.seen.extend(tags);
        }
    }

    /// Panics naming what the pipelines recorded never had: every kind, every rounding and
    /// overflow mode of every arithmetic kind over every mix of signs, constant and variable
    /// shifts both ways, reads past the end of a select and of a ROM, and enables.
    pub fn assert_covers(&self) {
        let mut want: Vec<String> = [
            "Const",
            "Rom",
            "Cmp",
            "Mux",
            "Mul",
            "Add",
            "Reg",
            "Shift",
            "Slice",
            "Concat",
            "Sat",
            "Priority",
            "Mux past the end",
            "Rom past the end",
            "Reg enable",
            "Sat Truncate",
            "Sat HalfUp",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for round in ["Truncate", "HalfUp"] {
            for overflow in ["Wrap", "Saturate"] {
                for signs in ["uu", "us", "su", "ss"] {
                    want.push(format!("Mul {round} {overflow} {signs}"));
                    for op in ["Add", "Sub"] {
                        want.push(format!("Add {op} {round} {overflow} {signs}"));
                    }
                }
                for dir in ["Left", "Right"] {
                    for amount in ["const", "var"] {
                        want.push(format!("Shift {dir} {amount} {round} {overflow}"));
                    }
                }
            }
        }
        for op in ["Lt", "Le", "Gt", "Ge", "Eq", "Ne"] {
            for signs in ["uu", "us", "su", "ss"] {
                want.push(format!("Cmp {op} {signs}"));
            }
        }
        let missing: Vec<&String> = want.iter().filter(|w| !self.seen.contains(*w)).collect();
        assert!(
            missing.is_empty(),
            "the random pipelines never had: {missing:?}"
        );
    }
}
