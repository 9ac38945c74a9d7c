//! The cost model: the area of each component kind in NAND2 equivalents and its combinational
//! depth in gate delays, as functions of its widths. The table below states it; each kind's
//! `Component::cost` (in its file under `src/component/`) computes it from the helpers here.
//!
//! Area is counted in the cells Yosys maps to (`abc -g AND,NAND,OR,NOR,XOR,XNOR,MUX`), each
//! weighed by its CMOS transistor count over 4, the transistors of a NAND2 — the conversion
//! [`crate::report::yosys`] applies to Yosys's own `stat -tech cmos` count, so that both sides are in
//! the same unit. A gate delay is one level of those cells (what Yosys's `ltp` counts).
//!
//! | kind | gates (NAND2 eq) | delay (gate levels) |
//! |---|---|---|
//! | `Const`, `Slice`, `Concat` | 0 (wiring) | 0 |
//! | `Add` (a ± b) | ripple carry over the b bits that carry (from the coarser operand's LSB up to the highest bit the output needs): 9 per full adder × (b − 1) + 4.5 for the LSB's half adder; against a constant 4.5 × (b − 1) | 2·b; against a constant b |
//! | `Mul` (wa × wb) | array over the live product columns (up to the highest bit the output needs): 1.5 per partial product (AND2) + 9 per adder cell (partial products − columns / 2); each signed factor adds a correction subtraction, 10.5 per bit of the other factor; by a constant, 9 × (ones − 1) × (w + 1) | 2·min(live columns, wa + wb) − 4 |
//! | `Cmp` | 6.5 per bit of the aligned width where both operands have bits (4.5 for `Eq`, `Ne`), 1.25 per bit where one is zero padding; against a constant, 1.25 per bit from the constant's lowest one bit up | 2·⌈log2 w⌉ + 3; against a constant ⌈log2 w⌉ + 1 |
//! | `Mux` (N inputs) | a MUX2 tree, 3 per bit per input beyond the first; constant inputs fold (a MUX2 of two constants is a wire or an inverter, of a constant and a signal an AND2/OR2, 1.5) and equal subtrees are shared; the leaves past the last input are 0 | 1 for N = 2, else 2·⌈log2 N⌉ |
//! | `Rom` (E words, a address bits) | address decoding: 1.5 × (E word lines + 2^⌈a/2⌉ + 2^⌊a/2⌋ predecoded lines + address bits above those E needs) + 0.5·a inverters; the storage, E × w bits, is reported apart | 2 + ⌈log2 a⌉ + ⌈log2 E⌉ |
//! | `Priority` (N requests) | 3·(N − 1) (a chain of N stages); 0.5 for N = 1 | N |
//! | `Shift` | by a constant: wiring; by a k-bit signal: a barrel shifter, 2.9 × w × k | k + 1 |
//! | `Sat` | the conversion's rounding and clamping below | as below |
//! | `Reg` | 4 per bit (D flip-flop), 7 with an enable (DFF + MUX2) | 0; an enable adds 1 before D |
//!
//! Rounding and clamping (shared by `Add`, `Mul`, `Shift` and `Sat`): `HalfUp` adds an
//! incrementer, 4.5 per kept bit (2 levels after an adder or a multiplier, whose carry chain it
//! joins; on its own an AND chain synthesis balances, ⌈log2 kept⌉ + 2). Saturation costs only where the exact result
//! can leave the output's range (from the operands' formats and constants): 3 per dropped high
//! bit (+1) compared, 1.25 per bit per bound for a `Sat` range, and 1.5 per output bit clamped,
//! ⌈log2 d⌉ + 2 levels. `Truncate` and `Wrap` cost nothing.
//!
//! Measured against Yosys at 16 bits (tests/yosys.rs) the model is within ±17 % for every kind;
//! it overestimates multiplexers of constants (up to 1.7×, where logic synthesis finds smaller
//! two-level forms) and the smallest (4-bit) components.

use crate::format::{Format, Overflow, Round};
use std::collections::HashMap;

/// NAND2-equivalent area of the cells the model is built from: CMOS transistors / 4, as
/// Yosys's `stat -tech cmos` counts them.
pub mod gate {
    /// Inverter (2 transistors).
    pub const INV: f64 = 0.5;
    /// AND2 or OR2 (6 transistors).
    pub const AND2: f64 = 1.5;
    /// XOR2 or XNOR2 (12 transistors).
    pub const XOR2: f64 = 3.0;
    /// MUX2 (12 transistors).
    pub const MUX2: f64 = 3.0;
    /// Full adder: two XOR2 and a MUX2 for the carry.
    pub const FULL_ADDER: f64 = 2.0 * XOR2 + MUX2;
    /// Half adder: XOR2 and AND2.
    pub const HALF_ADDER: f64 = XOR2 + AND2;
    /// D flip-flop (16 transistors).
    pub const DFF: f64 = 4.0;
    /// Comparator bit against a variable: a carry-chain cell (XNOR2, AND2, and an OR2 shared
    /// about half the time), fitted to Yosys.
    pub const COMPARE_BIT: f64 = 6.5;
    /// Equality bit against a variable: XNOR2 and its share of the AND tree.
    pub const EQUAL_BIT: f64 = XOR2 + AND2;
    /// Comparator bit against a constant: one AND2 or OR2 of the chain, often merged.
    pub const CONST_COMPARE_BIT: f64 = 1.25;
    /// Barrel-shifter cell: a MUX2, less the edge cells that shift in constants.
    pub const SHIFT_CELL: f64 = 2.9;
}

/// Delay added before a register's D input by its enable (a MUX2).
pub const ENABLE_DELAY: u32 = 1;
/// Delay of a register itself, clock to Q plus setup, in gate delays, for the clock period.
pub const REGISTER_OVERHEAD: u32 = 3;

/// What one component costs.
#[derive(Clone, Debug, PartialEq)]
pub struct Cost {
    /// Area in NAND2 equivalents (ROM storage excluded).
    pub gates: f64,
    /// ROM storage in bits.
    pub rom_bits: u64,
    /// Combinational depth from its inputs to its output, in gate delays.
    pub delay: u32,
    /// The formula applied, with its numbers.
    pub formula: String,
}

impl Cost {
    pub(crate) fn new(gates: f64, delay: u32, formula: impl Into<String>) -> Cost {
        Cost {
            gates,
            rom_bits: 0,
            delay,
            formula: formula.into(),
        }
    }

    pub(crate) fn wiring(what: &str) -> Cost {
        Cost::new(0.0, 0, what)
    }

    /// This cost followed by `then` (areas add, delays add).
    pub(crate) fn then(mut self, then: Cost) -> Cost {
        self.gates += then.gates;
        self.delay += then.delay;
        if !then.formula.is_empty() {
            self.formula = format!("{}; {}", self.formula, then.formula);
        }
        self
    }
}

pub(crate) fn clog2(n: u64) -> u32 {
    if n <= 1 {
        0
    } else {
        64 - (n - 1).leading_zeros()
    }
}

/// Bits of the narrowest two's complement vector holding every integer of `f`.
pub(crate) fn signed_width(f: Format) -> u32 {
    f.width + u32::from(!f.signed)
}

/// What the cost model knows of one input of a component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Operand {
    /// The signal it reads (equal signals share logic in a multiplexer tree).
    pub signal: u32,
    /// The signal's format.
    pub format: Format,
    /// The code of the constant that drives it, if one does.
    pub constant: Option<u64>,
}

impl Operand {
    /// The integers it can hold: its constant's, or its format's range.
    pub(crate) fn int_range(&self) -> (i128, i128) {
        let f = self.format;
        match self.constant {
            Some(code) => (f.int_of(code), f.int_of(code)),
            None => (f.min_int(), f.max_int()),
        }
    }
}

/// An unsigned array multiplier over the product columns up to `top` (the columns above it
/// feed nothing), with a correction subtraction for each signed factor.
pub(crate) fn array_multiplier(a: Format, b: Format, top: u32) -> Cost {
    let (wa, wb) = (a.width as i64, b.width as i64);
    let top = top as i64;
    let mut products = 0i64;
    let mut columns = 0i64;
    for k in 0..=top.min(wa + wb - 2) {
        let count = (k + 1).min(wa).min(wb).min(wa + wb - 1 - k);
        if count > 0 {
            products += count;
            columns += 1;
        }
    }
    let adders = (products as f64 - columns as f64 / 2.0).max(0.0);
    let mut gates = gate::AND2 * products as f64 + gate::FULL_ADDER * adders;
    let mut formula = format!(
        "array multiplier {wa}×{wb}: {products} partial products × 1.5 + {adders} adder cells × 9"
    );
    for (signed, other, shift) in [(a.signed, wb, wa), (b.signed, wa, wb)] {
        let live = (top + 1 - shift).clamp(0, other);
        if signed && live > 0 {
            gates += (gate::FULL_ADDER + gate::AND2) * live as f64;
            formula.push_str(&format!(" + signed correction {live} bits × 10.5"));
        }
    }
    let delay = (2 * (top + 1).min(wa + wb) - 4).max(1) as u32;
    Cost::new(gates, delay, formula)
}

/// A multiplier by a constant: the partial products of the constant's zero bits vanish, so it
/// is one adder per one bit beyond the first, each as wide as the other factor (and the
/// correction of a signed other factor).
pub(crate) fn constant_multiplier(code: u64, f: Format, other: Format, top: u32) -> Cost {
    let value = f.int_of(code);
    let ones = value.unsigned_abs().count_ones();
    let adders = ones.saturating_sub(1);
    let width = (other.width + 1).min(top + 1);
    let mut gates = gate::FULL_ADDER * (adders * width) as f64;
    if other.signed || value < 0 {
        gates += (gate::FULL_ADDER + gate::AND2) * width as f64;
    }
    let delay = (2 * (top + 1).min(f.width + other.width))
        .saturating_sub(4)
        .max(1);
    Cost::new(
        gates,
        delay,
        format!(
            "multiplier by a constant with {ones} one bits: {adders} adders × {width} bits × 9"
        ),
    )
}

/// A node of a multiplexer tree after constant folding.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Leaf {
    Zero,
    One,
    /// Bit `bit` of data input `signal`, or a folded subtree (`signal` = u32::MAX, `bit` its
    /// number).
    Var {
        signal: u32,
        bit: u32,
    },
    /// Select bit `level`, true or inverted.
    Select {
        level: u32,
        inverted: bool,
    },
}

/// Area of a MUX2 tree over `data` (constant codes where known), with constants folded and
/// equal subtrees shared, as synthesis does.
pub(crate) fn mux_tree(data: &[Option<u64>], signals: Vec<u32>, sel_bits: u32, width: u32) -> f64 {
    let leaves_per_bit = 1usize << sel_bits.min(16);
    let mut shared: HashMap<(u32, Leaf, Leaf), Leaf> = HashMap::new();
    let mut inverted = std::collections::HashSet::new();
    let mut next = 0u32;
    let mut gates = 0.0;
    for bit in 0..width {
        let mut level: Vec<Leaf> = (0..leaves_per_bit)
            .map(|i| match data.get(i) {
                None => Leaf::Zero,
                Some(Some(code)) if (code >> bit) & 1 == 1 => Leaf::One,
                Some(Some(_)) => Leaf::Zero,
                Some(None) => Leaf::Var {
                    signal: signals[i],
                    bit,
                },
            })
            .collect();
        let mut sel = 0u32;
        while level.len() > 1 {
            level = level
                .chunks(2)
                .map(|pair| {
                    let (lo, hi) = (pair[0], pair[1]);
                    let (leaf, cost) = match (lo, hi) {
                        _ if lo == hi => (lo, 0.0),
                        (Leaf::Zero, Leaf::One) => (
                            Leaf::Select {
                                level: sel,
                                inverted: false,
                            },
                            0.0,
                        ),
                        (Leaf::One, Leaf::Zero) => {
                            // One inverter per select bit serves every column.
                            let first = inverted.insert(sel);
                            (
                                Leaf::Select {
                                    level: sel,
                                    inverted: true,
                                },
                                if first { gate::INV } else { 0.0 },
                            )
                        }
                        _ => {
                            let constant_side =
                                [lo, hi].iter().any(|l| matches!(l, Leaf::Zero | Leaf::One));
                            let cost = if constant_side {
                                gate::AND2
                            } else {
                                gate::MUX2
                            };
                            match shared.get(&(sel, lo, hi)) {
                                Some(&l) => (l, 0.0),
                                None => {
                                    next += 1;
                                    let l = Leaf::Var {
                                        signal: u32::MAX,
                                        bit: next,
                                    };
                                    shared.insert((sel, lo, hi), l);
                                    (l, cost)
                                }
                            }
                        }
                    };
                    gates += cost;
                    leaf
                })
                .collect();
            sel += 1;
        }
    }
    gates
}

/// The rounding and overflow stage that fits an exact result into its output format.
pub(crate) struct Requantize {
    /// Highest bit of the exact result the output depends on.
    pub(crate) top: u32,
    /// Bits dropped below the output's LSB.
    shift: i32,
    /// Bits kept (the rounding incrementer's width).
    kept: u32,
    round: Round,
    /// Output bits and dropped high bits the saturation logic compares, if it is needed.
    saturate: Option<(u32, u32)>,
    /// Clamp bounds compared against constants (Sat with a range).
    bounds: u32,
    out_width: u32,
}

impl Requantize {
    pub(crate) fn new(
        width: u32,
        from_frac: i32,
        range: (i128, i128),
        out: Format,
        round: Round,
        overflow: Overflow,
    ) -> Requantize {
        let limit = (overflow == Overflow::Saturate).then(|| (out.min_int(), out.max_int()));
        Requantize::with_limit(width, from_frac, range, out, round, limit)
    }

    /// `width` bits of exact result with `from_frac` fraction bits, whose integers lie in
    /// `range`, into `out`; `limit` is the clamp range (None wraps).
    pub(crate) fn with_limit(
        width: u32,
        from_frac: i32,
        range: (i128, i128),
        out: Format,
        round: Round,
        limit: Option<(i128, i128)>,
    ) -> Requantize {
        let shift = from_frac - out.frac;
        let rescale = |x: i128| crate::format::rescale(x, from_frac, out.frac, round);
        let (lo, hi) = (rescale(range.0), rescale(range.1));
        let needs_clamp = limit.map(|(min, max)| (lo < min, hi > max));
        let custom = limit.is_some_and(|(min, max)| min != out.min_int() || max != out.max_int());
        let dropped_high = (width as i32 - shift - out.width as i32).max(0) as u32;
        let saturate = match needs_clamp {
            Some((below, above)) if below || above => Some((out.width, dropped_high)),
            _ => None,
        };
        let top = match saturate {
            Some(_) => width - 1,
            None => ((out.width as i32 - 1 + shift).max(0) as u32).min(width - 1),
        };
        let kept = (top as i32 + 1 - shift.max(0)).max(0) as u32;
        let bounds = match needs_clamp {
            Some((below, above)) if custom => below as u32 + above as u32,
            _ => 0,
        };
        Requantize {
            top,
            shift,
            kept,
            round,
            saturate,
            bounds,
            out_width: out.width,
        }
    }

    /// The stage's cost; `after_adder` when it follows a carry chain, which the rounding
    /// increment joins (otherwise it is an incrementer of its own, whose carries are an AND
    /// chain that synthesis balances into a tree: ⌈log2 kept⌉ + 1 levels and the final XOR).
    pub(crate) fn cost(&self, after_adder: bool) -> Cost {
        let mut cost = Cost::wiring("");
        if self.round == Round::HalfUp && self.shift > 0 {
            cost = cost.then(Cost::new(
                gate::HALF_ADDER * self.kept as f64,
                if after_adder {
                    2
                } else {
                    clog2(self.kept.max(1) as u64) + 2
                },
                format!("HalfUp rounding, {} bits × half adder 4.5", self.kept),
            ));
        }
        if let Some((w, dropped)) = self.saturate {
            let (compared, depth) = if self.bounds > 0 {
                (
                    gate::CONST_COMPARE_BIT * (self.bounds * (w + dropped)) as f64,
                    clog2((w + dropped) as u64) + 2,
                )
            } else {
                (
                    2.0 * gate::AND2 * (dropped + 1) as f64,
                    clog2(dropped as u64 + 1) + 2,
                )
            };
            cost = cost.then(Cost::new(
                compared + gate::AND2 * self.out_width as f64,
                depth,
                format!(
                    "saturation: {} high bits compared, {} output bits clamped",
                    dropped + 1,
                    self.out_width
                ),
            ));
        }
        cost.formula = cost.formula.trim_start_matches("; ").to_string();
        cost
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mux_of_constants_folds() {
        // Two constant inputs that differ in one bit: that bit is the select itself, the
        // others are constants: no gates at all.
        let gates = mux_tree(&[Some(0b10), Some(0b11)], vec![7, 8], 1, 2);
        assert_eq!(gates, 0.0);
        // Two variable inputs: one MUX2 per bit.
        assert_eq!(mux_tree(&[None, None], vec![7, 8], 1, 4), 4.0 * gate::MUX2);
        // A 3-input mux on a 2-bit select: the 4th leaf is 0, so the upper MUX2 becomes an AND2.
        let gates = mux_tree(&[None, None, None], vec![7, 8, 9], 2, 1);
        assert_eq!(gates, gate::MUX2 + gate::AND2 + gate::MUX2);
    }
}
