//! The kernel's instructions: each combinational component compiled once into a specialised
//! operation over signal indices, with its masks, shifts, alignments and rounding constants
//! precomputed, evaluated on `L` lanes at a time (`values[signal][lane]`) of a lane word `E`
//! (`u64`, or `u32` where the formats allow, see [`super::word`]).
//!
//! Arithmetic runs in the lane word's signed integer where the compiler proves, from the
//! formats, that every exact intermediate and every rounding bias fits it, with the rounding
//! folded into one shift-add-shift; anything wider calls the component's own `eval` (the
//! definition of its semantics) lane by lane, so that the fast paths never have to be trusted
//! beyond the formats they were chosen for. Where the interval analysis ([`super::range`])
//! proves a result always fits its format, the clamp is left out as well.

// Lane loops index every lane array at the same `l`: the form the vectoriser handles.
#![allow(clippy::needless_range_loop)]

use super::word::{Elem, Int};
use crate::component::{add::AddOp, shift::Dir, Add, Cmp, CmpOp, Ins, Mul, Primitive, Sat, Shift};
use crate::format::{Format, Limited, Overflow, Round};

/// `L` lanes of one signal.
pub type Word<E, const L: usize> = [E; L];

/// Tables of at most this many entries are read, on many lanes, by a chain of selects the
/// compiler vectorises instead of one scalar load per lane.
const SMALL_TABLE: usize = 8;

/// Whether every integer in `[lo, hi]` fits a signed integer of `bits` bits.
fn fits(lo: i128, hi: i128, bits: u32) -> bool {
    lo >= -(1i128 << (bits - 1)) && hi < (1i128 << (bits - 1))
}

/// Reads a code as its integer: a left shift then an arithmetic right shift by
/// `bits − width` sign-extends a signed code; unsigned codes use a shift of 0.
#[derive(Clone, Copy, Debug)]
pub struct IntOf {
    shift: u32,
    /// Whether the code is signed (a signed code as wide as the word has a shift of 0 too).
    signed: bool,
}

impl IntOf {
    fn new(format: Format, bits: u32) -> IntOf {
        IntOf {
            shift: if format.signed {
                bits - format.width
            } else {
                0
            },
            signed: format.signed,
        }
    }

    /// The sign-extending shift (0 for unsigned codes).
    pub fn shift(self) -> u32 {
        self.shift
    }

    /// Whether the code's integer is never negative.
    pub fn unsigned(self) -> bool {
        !self.signed
    }

    /// The integer of a code.
    #[inline(always)]
    pub fn get<E: Elem>(self, code: E) -> E::I {
        (code << self.shift).signed() >> self.shift
    }

    /// The same for a `u64` code (the single-lane engine's words).
    #[inline(always)]
    pub fn get64(self, code: u64) -> i64 {
        ((code << self.shift) as i64) >> self.shift
    }
}

/// Moves an integer between fraction-bit counts, rounding: `((x << left) + bias) >> right`.
#[derive(Clone, Copy, Debug)]
pub struct Rescale {
    /// Left shift (finer output).
    pub left: u32,
    /// Rounding bias added before the right shift.
    pub bias: i64,
    /// Right shift (coarser output), at most `bits − 1`.
    pub right: u32,
    /// The shift asked for is `bits − 1` or more: only the sign (truncation) or 0 (half-up)
    /// remain, which the clamped shift gives for |x| below `2^(bits−2)`.
    far: bool,
}

impl Rescale {
    /// The rescaling from `from` to `to` fraction bits on `bits`-bit integers.
    fn new(from: i32, to: i32, round: Round, bits: u32) -> Rescale {
        let shift = from - to;
        if shift <= 0 {
            return Rescale {
                left: (-shift) as u32,
                bias: 0,
                right: 0,
                far: false,
            };
        }
        let far = shift >= bits as i32 - 1;
        let right = if far { bits - 1 } else { shift as u32 };
        let bias = match round {
            Round::Truncate => 0,
            Round::HalfUp => 1i64 << (right - 1),
        };
        Rescale {
            left: 0,
            bias,
            right,
            far,
        }
    }

    /// Whether `apply` gives the exact rescaling of every integer in `[lo, hi]` without
    /// overflowing a `bits`-bit integer.
    fn exact_on(self, lo: i128, hi: i128, bits: u32) -> bool {
        if self.left >= bits {
            return lo == 0 && hi == 0;
        }
        let (lo, hi) = (lo << self.left, hi << self.left);
        let bias = self.bias as i128;
        let near = !self.far || fits(lo, hi, bits - 1);
        fits(lo, hi, bits) && fits(lo + bias, hi + bias, bits) && near
    }

    #[inline(always)]
    fn apply<I: Int>(self, x: I) -> I {
        ((x << self.left) + I::of(self.bias)) >> self.right
    }

    /// The same on `i64` (the single-lane engine's integers).
    #[inline(always)]
    pub fn apply64(self, x: i64) -> i64 {
        ((x << self.left) + self.bias) >> self.right
    }
}

/// How a rescaled integer goes into its output: clamped into `[min, max]` when it may lie
/// outside (`clamp`), masked to the output's width (which wraps what does not fit).
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Smallest integer that fits.
    pub min: i64,
    /// Largest integer that fits.
    pub max: i64,
    /// The output's mask.
    pub mask: u64,
    /// Clamp (the output saturates and the value may lie outside).
    pub clamp: bool,
}

impl Limits {
    fn new(
        format: Format,
        (min, max): (i128, i128),
        overflow: Overflow,
        may_misfit: bool,
        bits: u32,
    ) -> Limits {
        // Values reaching here fit `bits` bits, so clipping the bounds changes no comparison.
        let top = (1i128 << (bits - 1)) - 1;
        let clip = |v: i128| v.clamp(-top - 1, top) as i64;
        Limits {
            min: clip(min),
            max: clip(max),
            mask: format.mask(),
            clamp: overflow == Overflow::Saturate && may_misfit,
        }
    }

    /// The code of `t` and whether it misfits, on `i64`.
    #[inline(always)]
    pub fn code64(self, t: i64) -> (u64, bool) {
        let misfit = t < self.min || t > self.max;
        let t = if self.clamp {
            t.clamp(self.min, self.max)
        } else {
            t
        };
        (t as u64 & self.mask, misfit)
    }
}

/// A variable shift (a barrel shifter): the amount moves the binary point, so the rescaling
/// shift differs per lane; `s = base ± amount` is the right shift (negative: left).
#[derive(Clone, Copy, Debug)]
pub struct Barrel {
    /// Right shift at amount 0: input fraction bits minus the output's.
    pub base: i32,
    /// The amount shifts left (subtracts from `base`).
    pub left: bool,
    /// Round half up.
    pub half_up: bool,
    /// `bits − 1`.
    pub max_right: u32,
}

impl Barrel {
    /// The rescaled integer of `x` shifted by `amount` (already clamped to 192).
    #[inline(always)]
    pub fn apply64(self, x: i64, amount: u64) -> i64 {
        let k = amount as i32;
        let s = if self.left {
            self.base - k
        } else {
            self.base + k
        };
        let left = (-s).max(0) as u32;
        let right = (s.max(0) as u32).min(self.max_right);
        let bias = if self.half_up && right > 0 {
            1i64 << (right - 1)
        } else {
            0
        };
        ((x << left) + bias) >> right
    }
}

/// Largest shift amount the components take (past it, every bit of any format is gone).
const MAX_AMOUNT: u64 = 192;

/// A compiled combinational operation. Signal operands are indices into the value array;
/// `counter` is the index of the operation's misfit counter when it can saturate, wrap or read
/// past an end (see [`super::range`]), `None` when it provably never does.
#[derive(Clone, Debug)]
pub enum Op {
    /// `y = (a >> shift) & mask`.
    Slice {
        a: u32,
        y: u32,
        shift: u32,
        mask: u64,
    },
    /// `y = OR of part << offset` over `args[parts]` as (signal, offset) pairs.
    Concat { y: u32, parts: (u32, u32) },
    /// Exact comparison of two aligned integers.
    Cmp {
        a: u32,
        b: u32,
        y: u32,
        ia: IntOf,
        ib: IntOf,
        sa: u32,
        sb: u32,
        op: CmpOp,
    },
    /// Comparison of an aligned integer with a constant one.
    CmpConst {
        a: u32,
        k: i64,
        y: u32,
        ia: IntOf,
        sa: u32,
        op: CmpOp,
    },
    /// Aligned sum or difference, rescaled and limited.
    AddSub {
        a: u32,
        b: u32,
        y: u32,
        ia: IntOf,
        ib: IntOf,
        sa: u32,
        sb: u32,
        sub: bool,
        rescale: Rescale,
        limits: Limits,
        counter: Option<u32>,
    },
    /// Product, rescaled and limited.
    Mul {
        a: u32,
        b: u32,
        y: u32,
        ia: IntOf,
        ib: IntOf,
        rescale: Rescale,
        limits: Limits,
        counter: Option<u32>,
    },
    /// One input rescaled and limited: a saturating converter or a constant shift.
    Convert {
        a: u32,
        y: u32,
        ia: IntOf,
        rescale: Rescale,
        limits: Limits,
        counter: Option<u32>,
    },
    /// A shift by a variable amount (signal `k`), rescaled and limited.
    Shift {
        a: u32,
        k: u32,
        y: u32,
        ia: IntOf,
        barrel: Barrel,
        limits: Limits,
        counter: Option<u32>,
    },
    /// `y = table[a]`, 0 past the end.
    Table {
        a: u32,
        y: u32,
        words: Box<[u64]>,
        counter: Option<u32>,
    },
    /// `y = sel ? b : a` (a two-input multiplexer with a 1-bit select).
    Mux2 { sel: u32, a: u32, b: u32, y: u32 },
    /// `y = inputs[sel]` over `args[inputs]`, 0 past the end.
    MuxN {
        sel: u32,
        y: u32,
        inputs: (u32, u32),
        counter: Option<u32>,
    },
    /// Index of the first nonzero input of `args[inputs]`, else their number.
    Priority { y: u32, inputs: (u32, u32) },
    /// Anything wider than the fast paths: the component's own function, lane by lane.
    Wide {
        kind: Box<Wide>,
        inputs: (u32, u32),
        y: u32,
        counter: Option<u32>,
    },
}

/// A component evaluated by its own `eval` (intermediates wider than the lane word's).
#[derive(Clone, Debug)]
pub enum Wide {
    /// See [`Add`].
    Add(Add),
    /// See [`Mul`].
    Mul(Mul),
    /// See [`Cmp`].
    Cmp(Cmp),
    /// See [`Sat`].
    Sat(Sat),
    /// See [`Shift`].
    Shift(Shift),
}

impl Wide {
    /// The component's code and how it was limited, for input codes `ins`.
    #[inline]
    pub fn eval(&self, ins: &[u64]) -> (u64, Limited) {
        match self {
            Wide::Add(c) => c.eval(ins[0], ins[1]),
            Wide::Mul(c) => c.eval(ins[0], ins[1]),
            Wide::Cmp(c) => (c.eval(ins[0], ins[1]), Limited::Exact),
            Wide::Sat(c) => c.eval(ins[0]),
            Wide::Shift(c) => {
                let ids: [u32; 2] = [0, 1];
                c.eval(Ins::new(ins, &ids[..ins.len()]))
            }
        }
    }
}

/// Whether a code of this format reads as a `bits`-bit integer through [`IntOf`].
fn readable(f: Format, bits: u32) -> bool {
    f.width <= bits && (f.signed || f.width < bits)
}

/// The integers a format's codes stand for.
fn ints(f: Format) -> (i128, i128) {
    (f.min_int(), f.max_int())
}

/// `[lo, hi] << s`, or `None` when that leaves `bits` bits.
fn aligned((lo, hi): (i128, i128), s: u32, bits: u32) -> Option<(i128, i128)> {
    if s >= bits {
        return (lo == 0 && hi == 0).then_some((0, 0));
    }
    let (lo, hi) = (lo << s, hi << s);
    fits(lo, hi, bits).then_some((lo, hi))
}

/// Appends an operand list to `args`, returning its range.
fn push(args: &mut Vec<u32>, items: &[u32]) -> (u32, u32) {
    let start = args.len() as u32;
    args.extend_from_slice(items);
    (start, args.len() as u32)
}

fn wide(args: &mut Vec<u32>, inputs: &[u32], y: u32, counter: Option<u32>, kind: Wide) -> Op {
    Op::Wide {
        kind: Box::new(kind),
        inputs: push(args, inputs),
        y,
        counter,
    }
}

/// What [`compile`] needs to know about a node besides its kind and operands.
#[derive(Clone, Copy, Debug)]
pub struct Compile<'a> {
    /// Output signal.
    pub y: u32,
    /// The misfit counter to use, when the node can misfit and misfits are counted.
    pub counter: Option<u32>,
    /// Whether the node can misfit at all (the interval analysis's verdict).
    pub may_misfit: bool,
    /// The code of each signal driven by a constant (folded into the op).
    pub constants: &'a [Option<u64>],
    /// The format of every signal.
    pub formats: &'a [Format],
    /// Width of the lane word's integers the op is compiled for: 32 or 64.
    pub bits: u32,
}

/// Compiles a combinational node; `args` receives variable-length operand lists.
pub fn compile(kind: &Primitive, inputs: &[u32], c: Compile, args: &mut Vec<u32>) -> Op {
    let Compile {
        y,
        counter,
        may_misfit,
        constants,
        formats,
        bits,
    } = c;
    let constant = |s: u32| constants[s as usize];
    let limits = |out: Format, bounds: (i128, i128), overflow: Overflow| {
        Limits::new(out, bounds, overflow, may_misfit, bits)
    };
    match kind {
        Primitive::Const(_) | Primitive::Reg(_) => {
            unreachable!("constants and registers are not ops")
        }
        Primitive::Slice(c) => Op::Slice {
            a: inputs[0],
            y,
            shift: c.lo,
            mask: c.format.mask(),
        },
        Primitive::Concat(c) => {
            let mut pairs = Vec::new();
            let mut offset: u32 = c.widths.iter().sum();
            for (&signal, &w) in inputs.iter().zip(&c.widths) {
                offset -= w;
                pairs.extend([signal, offset]);
            }
            Op::Concat {
                y,
                parts: push(args, &pairs),
            }
        }
        Primitive::Cmp(c) => {
            let frac = c.a.frac.max(c.b.frac);
            let (sa, sb) = ((frac - c.a.frac) as u32, (frac - c.b.frac) as u32);
            let fast = readable(c.a, bits)
                && readable(c.b, bits)
                && aligned(ints(c.a), sa, bits).is_some()
                && aligned(ints(c.b), sb, bits).is_some();
            if !fast {
                return wide(args, inputs, y, counter, Wide::Cmp(c.clone()));
            }
            let aligned = |f: Format, code: u64, s: u32| (f.int_of(code) << s) as i64;
            let mirrored = match c.op {
                CmpOp::Lt => CmpOp::Gt,
                CmpOp::Le => CmpOp::Ge,
                CmpOp::Gt => CmpOp::Lt,
                CmpOp::Ge => CmpOp::Le,
                other => other,
            };
            match (constant(inputs[0]), constant(inputs[1])) {
                (_, Some(kb)) => Op::CmpConst {
                    a: inputs[0],
                    k: aligned(c.b, kb, sb),
                    y,
                    ia: IntOf::new(c.a, bits),
                    sa,
                    op: c.op,
                },
                (Some(ka), None) => Op::CmpConst {
                    a: inputs[1],
                    k: aligned(c.a, ka, sa),
                    y,
                    ia: IntOf::new(c.b, bits),
                    sa: sb,
                    op: mirrored,
                },
                (None, None) => Op::Cmp {
                    a: inputs[0],
                    b: inputs[1],
                    y,
                    ia: IntOf::new(c.a, bits),
                    ib: IntOf::new(c.b, bits),
                    sa,
                    sb,
                    op: c.op,
                },
            }
        }
        Primitive::Add(c) => {
            let frac = c.exact_frac();
            let (sa, sb) = ((frac - c.a.frac) as u32, (frac - c.b.frac) as u32);
            let rescale = Rescale::new(frac, c.out.frac, c.round, bits);
            let exact = match (aligned(ints(c.a), sa, bits), aligned(ints(c.b), sb, bits)) {
                (Some((alo, ahi)), Some((blo, bhi))) => Some(match c.op {
                    AddOp::Add => (alo + blo, ahi + bhi),
                    AddOp::Sub => (alo - bhi, ahi - blo),
                }),
                _ => None,
            };
            let fast = readable(c.a, bits)
                && readable(c.b, bits)
                && exact.is_some_and(|(lo, hi)| rescale.exact_on(lo, hi, bits));
            if !fast {
                return wide(args, inputs, y, counter, Wide::Add(c.clone()));
            }
            Op::AddSub {
                a: inputs[0],
                b: inputs[1],
                y,
                ia: IntOf::new(c.a, bits),
                ib: IntOf::new(c.b, bits),
                sa,
                sb,
                sub: c.op == AddOp::Sub,
                rescale,
                limits: limits(c.out, ints(c.out), c.overflow),
                counter,
            }
        }
        Primitive::Mul(c) => {
            let rescale = Rescale::new(c.a.frac + c.b.frac, c.out.frac, c.round, bits);
            let ((alo, ahi), (blo, bhi)) = (ints(c.a), ints(c.b));
            let corners = [alo * blo, alo * bhi, ahi * blo, ahi * bhi];
            let (lo, hi) = (
                *corners.iter().min().unwrap(),
                *corners.iter().max().unwrap(),
            );
            let fast = readable(c.a, bits)
                && readable(c.b, bits)
                && fits(lo, hi, bits)
                && rescale.exact_on(lo, hi, bits);
            if !fast {
                return wide(args, inputs, y, counter, Wide::Mul(c.clone()));
            }
            Op::Mul {
                a: inputs[0],
                b: inputs[1],
                y,
                ia: IntOf::new(c.a, bits),
                ib: IntOf::new(c.b, bits),
                rescale,
                limits: limits(c.out, ints(c.out), c.overflow),
                counter,
            }
        }
        Primitive::Sat(c) => {
            let rescale = Rescale::new(c.a.frac, c.out.frac, c.round, bits);
            let (lo, hi) = ints(c.a);
            if !(readable(c.a, bits) && rescale.exact_on(lo, hi, bits)) {
                return wide(args, inputs, y, counter, Wide::Sat(c.clone()));
            }
            Op::Convert {
                a: inputs[0],
                y,
                ia: IntOf::new(c.a, bits),
                rescale,
                limits: limits(c.out, (c.min, c.max), Overflow::Saturate),
                counter,
            }
        }
        Primitive::Shift(c) => match c.by {
            Some(by) => {
                let by = by.min(MAX_AMOUNT as u32);
                let from = match c.dir {
                    Dir::Left => c.a.frac - by as i32,
                    Dir::Right => c.a.frac + by as i32,
                };
                let rescale = Rescale::new(from, c.out.frac, c.round, bits);
                let (lo, hi) = ints(c.a);
                if !(readable(c.a, bits) && rescale.exact_on(lo, hi, bits)) {
                    return wide(args, inputs, y, counter, Wide::Shift(c.clone()));
                }
                Op::Convert {
                    a: inputs[0],
                    y,
                    ia: IntOf::new(c.a, bits),
                    rescale,
                    limits: limits(c.out, ints(c.out), c.overflow),
                    counter,
                }
            }
            None => match barrel(c, formats[inputs[1] as usize], bits) {
                Some(barrel) => Op::Shift {
                    a: inputs[0],
                    k: inputs[1],
                    y,
                    ia: IntOf::new(c.a, bits),
                    barrel,
                    limits: limits(c.out, ints(c.out), c.overflow),
                    counter,
                },
                None => wide(args, inputs, y, counter, Wide::Shift(c.clone())),
            },
        },
        Primitive::Rom(c) => Op::Table {
            a: inputs[0],
            y,
            words: c.words.clone().into_boxed_slice(),
            counter,
        },
        Primitive::Mux(_) if inputs[1..].iter().all(|&s| constant(s).is_some()) => Op::Table {
            a: inputs[0],
            y,
            words: inputs[1..].iter().map(|&s| constant(s).unwrap()).collect(),
            counter,
        },
        Primitive::Mux(c) if c.count == 2 && !may_misfit => Op::Mux2 {
            sel: inputs[0],
            a: inputs[1],
            b: inputs[2],
            y,
        },
        Primitive::Mux(_) => Op::MuxN {
            sel: inputs[0],
            y,
            inputs: push(args, &inputs[1..]),
            counter,
        },
        Primitive::Priority(_) => Op::Priority {
            y,
            inputs: push(args, inputs),
        },
    }
}

/// The fast form of a variable shift, when every amount's exact result and rounding bias fit
/// `bits − 2` bits: then `(x << left + bias) >> right`, with `right` clamped to `bits − 1`,
/// is the exact rescaling for every amount.
fn barrel(c: &Shift, amount: Format, bits: u32) -> Option<Barrel> {
    let (lo, hi) = ints(c.a);
    let amount_max = amount.mask().min(MAX_AMOUNT) as i32;
    let base = c.a.frac - c.out.frac;
    let most_left = match c.dir {
        Dir::Left => (amount_max - base).max(0),
        Dir::Right => (-base).max(0),
    };
    let magnitude = lo.abs().max(hi.abs());
    let fast = readable(c.a, bits)
        && most_left < bits as i32
        && (magnitude << most_left) < 1i128 << (bits - 2);
    fast.then_some(Barrel {
        base,
        left: c.dir == Dir::Left,
        half_up: c.round == Round::HalfUp,
        max_right: bits - 1,
    })
}

/// Where a misfit goes: each counter keeps, per lane, whether the value now on the output
/// misfits (`held`) and how many cycle-evaluations misfitted before (`total`). Evaluating an
/// op `dt` time steps after its last evaluation first credits the held flag for those steps:
/// a skipped evaluation would have seen the same inputs and misfitted the same way.
pub struct MisfitCounters<'a, E: Elem, const L: usize> {
    /// Misfit flag of each counter's current output, per lane.
    pub held: &'a mut [Word<E, L>],
    /// Misfits counted so far, per lane.
    pub total: &'a mut [[u64; L]],
    /// Time steps since the op's segment was last evaluated.
    pub dt: u64,
}

impl<E: Elem, const L: usize> MisfitCounters<'_, E, L> {
    #[inline(always)]
    fn record(&mut self, slot: u32, flags: &Word<E, L>) {
        let (held, total) = (
            &mut self.held[slot as usize],
            &mut self.total[slot as usize],
        );
        for l in 0..L {
            total[l] += held[l].get() * self.dt;
        }
        *held = *flags;
    }
}

/// `yes` where `flag` is nonzero, else `no`, by masks: a select of values, which the compiler
/// would otherwise turn into a select of addresses and a scalar load per lane.
#[inline(always)]
pub fn select<E: Elem>(flag: E, yes: E, no: E) -> E {
    let take = flag.all_if_nonzero();
    (yes & take) | (no & !take)
}

/// `t` rescaled lane by lane from `f`, then limited to `y`, with misfit flags when counted:
/// each step its own loop over plain integers, so that each vectorises.
#[inline(always)]
fn arith<E: Elem, const L: usize>(
    f: impl Fn(usize) -> E::I,
    rescale: Rescale,
    limits: Limits,
    counter: Option<u32>,
    y: &mut Word<E, L>,
    misfits: &mut MisfitCounters<E, L>,
) {
    let mut t = [E::I::default(); L];
    for l in 0..L {
        t[l] = rescale.apply(f(l));
    }
    finish(&t, limits, counter, y, misfits);
}

/// Limits rescaled integers to their output, counting misfits when asked.
#[inline(always)]
fn finish<E: Elem, const L: usize>(
    t: &[E::I; L],
    limits: Limits,
    counter: Option<u32>,
    y: &mut Word<E, L>,
    misfits: &mut MisfitCounters<E, L>,
) {
    let (min, max, mask) = (
        E::I::of(limits.min),
        E::I::of(limits.max),
        E::of(limits.mask),
    );
    if let Some(slot) = counter {
        let mut m = [E::ZERO; L];
        for l in 0..L {
            m[l] = E::bit((t[l] < min) | (t[l] > max));
        }
        misfits.record(slot, &m);
    }
    if limits.clamp {
        for l in 0..L {
            y[l] = E::unsigned(t[l].max(min).min(max)) & mask;
        }
    } else {
        for l in 0..L {
            y[l] = E::unsigned(t[l]) & mask;
        }
    }
}

/// `words[a]` lane by lane, 0 (and a misfit) past the end. Never inlined, so it keeps the
/// baseline instruction set: scalar loads, not the vector gathers the wider instruction sets
/// would be compiled to (microcoded on many CPUs, several times slower under Intel's
/// mitigation of Gather Data Sampling).
#[inline(never)]
fn lookup<E: Elem, const L: usize>(words: &[u64], a: &Word<E, L>, out: &mut Word<E, L>) {
    for l in 0..L {
        out[l] = match words.get(a[l].get() as usize) {
            Some(&w) => E::of(w),
            None => E::ZERO,
        };
    }
}

/// `x op z` lane by lane, the comparison chosen once outside the lane loop.
#[inline(always)]
fn compare<E: Elem, const L: usize>(op: CmpOp, x: &[E::I; L], z: &[E::I; L]) -> Word<E, L> {
    let mut y = [E::ZERO; L];
    macro_rules! lanes {
        ($cmp:tt) => {
            for l in 0..L {
                y[l] = E::bit(x[l] $cmp z[l]);
            }
        };
    }
    match op {
        CmpOp::Lt => lanes!(<),
        CmpOp::Le => lanes!(<=),
        CmpOp::Gt => lanes!(>),
        CmpOp::Ge => lanes!(>=),
        CmpOp::Eq => lanes!(==),
        CmpOp::Ne => lanes!(!=),
    }
    y
}

/// An operand range of `args`.
pub fn range(args: &[u32], (start, end): (u32, u32)) -> &[u32] {
    &args[start as usize..end as usize]
}

impl Op {
    /// The output signal.
    pub fn output(&self) -> u32 {
        match self {
            Op::Slice { y, .. }
            | Op::Concat { y, .. }
            | Op::Cmp { y, .. }
            | Op::CmpConst { y, .. }
            | Op::AddSub { y, .. }
            | Op::Mul { y, .. }
            | Op::Convert { y, .. }
            | Op::Shift { y, .. }
            | Op::Table { y, .. }
            | Op::Mux2 { y, .. }
            | Op::MuxN { y, .. }
            | Op::Priority { y, .. }
            | Op::Wide { y, .. } => *y,
        }
    }

    /// The op's name, for reports and coverage checks.
    pub fn name(&self) -> &'static str {
        match self {
            Op::Slice { .. } => "Slice",
            Op::Concat { .. } => "Concat",
            Op::Cmp { .. } => "Cmp",
            Op::CmpConst { .. } => "CmpConst",
            Op::AddSub { .. } => "AddSub",
            Op::Mul { .. } => "Mul",
            Op::Convert { .. } => "Convert",
            Op::Shift { .. } => "Shift",
            Op::Table { .. } => "Table",
            Op::Mux2 { .. } => "Mux2",
            Op::MuxN { .. } => "MuxN",
            Op::Priority { .. } => "Priority",
            Op::Wide { kind, .. } => match **kind {
                Wide::Add(_) => "WideAdd",
                Wide::Mul(_) => "WideMul",
                Wide::Cmp(_) => "WideCmp",
                Wide::Sat(_) => "WideSat",
                Wide::Shift(_) => "WideShift",
            },
        }
    }

    /// Whether the op is one of the wide ops (the component's own function per lane).
    pub fn is_wide(&self) -> bool {
        matches!(self, Op::Wide { .. })
    }

    /// The op's misfit counter, if it has one.
    pub fn counter(&self) -> Option<u32> {
        match self {
            Op::AddSub { counter, .. }
            | Op::Mul { counter, .. }
            | Op::Convert { counter, .. }
            | Op::Shift { counter, .. }
            | Op::Table { counter, .. }
            | Op::MuxN { counter, .. }
            | Op::Wide { counter, .. } => *counter,
            Op::Slice { .. }
            | Op::Concat { .. }
            | Op::Cmp { .. }
            | Op::CmpConst { .. }
            | Op::Mux2 { .. }
            | Op::Priority { .. } => None,
        }
    }

    /// The signals the op reads.
    pub fn reads(&self, args: &[u32]) -> Vec<u32> {
        match self {
            Op::Slice { a, .. }
            | Op::Convert { a, .. }
            | Op::Table { a, .. }
            | Op::CmpConst { a, .. } => vec![*a],
            Op::Cmp { a, b, .. } | Op::AddSub { a, b, .. } | Op::Mul { a, b, .. } => vec![*a, *b],
            Op::Shift { a, k, .. } => vec![*a, *k],
            Op::Mux2 { sel, a, b, .. } => vec![*sel, *a, *b],
            Op::Concat { parts, .. } => range(args, *parts).iter().step_by(2).copied().collect(),
            Op::MuxN { sel, inputs, .. } => std::iter::once(*sel)
                .chain(range(args, *inputs).iter().copied())
                .collect(),
            Op::Priority { inputs, .. } | Op::Wide { inputs, .. } => range(args, *inputs).to_vec(),
        }
    }

    /// Evaluates the op on every lane.
    #[inline(always)]
    pub fn eval<E: Elem, const L: usize>(
        &self,
        v: &mut [Word<E, L>],
        args: &[u32],
        misfits: &mut MisfitCounters<E, L>,
    ) {
        match self {
            Op::Slice { a, y, shift, mask } => {
                let (a, mask) = (v[*a as usize], E::of(*mask));
                let out = &mut v[*y as usize];
                for l in 0..L {
                    out[l] = (a[l] >> *shift) & mask;
                }
            }
            Op::Concat { y, parts } => {
                let mut out = [E::ZERO; L];
                for pair in range(args, *parts).chunks_exact(2) {
                    let part = &v[pair[0] as usize];
                    for l in 0..L {
                        out[l] = out[l] | (part[l] << pair[1]);
                    }
                }
                v[*y as usize] = out;
            }
            Op::Cmp {
                a,
                b,
                y,
                ia,
                ib,
                sa,
                sb,
                op,
            } => {
                let (a, b) = (&v[*a as usize], &v[*b as usize]);
                let mut x = [E::I::default(); L];
                let mut z = [E::I::default(); L];
                for l in 0..L {
                    x[l] = ia.get(a[l]) << *sa;
                    z[l] = ib.get(b[l]) << *sb;
                }
                v[*y as usize] = compare::<E, L>(*op, &x, &z);
            }
            Op::CmpConst {
                a,
                k,
                y,
                ia,
                sa,
                op,
            } => {
                let a = &v[*a as usize];
                let mut x = [E::I::default(); L];
                for l in 0..L {
                    x[l] = ia.get(a[l]) << *sa;
                }
                v[*y as usize] = compare::<E, L>(*op, &x, &[E::I::of(*k); L]);
            }
            Op::AddSub {
                a,
                b,
                y,
                ia,
                ib,
                sa,
                sb,
                sub,
                rescale,
                limits,
                counter,
            } => {
                let (ia, ib, sa, sb) = (*ia, *ib, *sa, *sb);
                let (a, b) = (v[*a as usize], v[*b as usize]);
                let out = &mut v[*y as usize];
                if *sub {
                    let f = |l: usize| (ia.get(a[l]) << sa) - (ib.get(b[l]) << sb);
                    arith(f, *rescale, *limits, *counter, out, misfits);
                } else {
                    let f = |l: usize| (ia.get(a[l]) << sa) + (ib.get(b[l]) << sb);
                    arith(f, *rescale, *limits, *counter, out, misfits);
                }
            }
            Op::Mul {
                a,
                b,
                y,
                ia,
                ib,
                rescale,
                limits,
                counter,
            } => {
                let (ia, ib) = (*ia, *ib);
                let (a, b) = (v[*a as usize], v[*b as usize]);
                let f = |l: usize| ia.get(a[l]) * ib.get(b[l]);
                arith(f, *rescale, *limits, *counter, &mut v[*y as usize], misfits);
            }
            Op::Convert {
                a,
                y,
                ia,
                rescale,
                limits,
                counter,
            } => {
                let ia = *ia;
                let a = v[*a as usize];
                let f = |l: usize| ia.get(a[l]);
                arith(f, *rescale, *limits, *counter, &mut v[*y as usize], misfits);
            }
            Op::Shift {
                a,
                k,
                y,
                ia,
                barrel,
                limits,
                counter,
            } => {
                let (a, k) = (&v[*a as usize], &v[*k as usize]);
                let mut t = [E::I::default(); L];
                shift_lanes::<E, L>(*ia, *barrel, a, k, &mut t);
                finish(&t, *limits, *counter, &mut v[*y as usize], misfits);
            }
            Op::Table {
                a,
                y,
                words,
                counter,
            } => {
                let addr = v[*a as usize];
                let out = &mut v[*y as usize];
                if L == 1 || words.len() > SMALL_TABLE {
                    lookup(words, &addr, out);
                } else {
                    // a chain of selects, which vectorises
                    let mut w = [E::ZERO; L];
                    for (i, &word) in words.iter().enumerate() {
                        let (i, word) = (E::of(i as u64), E::of(word));
                        for l in 0..L {
                            w[l] = if addr[l] == i { word } else { w[l] };
                        }
                    }
                    *out = w;
                }
                if let Some(slot) = counter {
                    let len = words.len() as u64;
                    let mut m = [E::ZERO; L];
                    for l in 0..L {
                        m[l] = E::bit(addr[l].get() >= len);
                    }
                    misfits.record(*slot, &m);
                }
            }
            Op::Mux2 { sel, a, b, y } => {
                let (s, a, b) = (&v[*sel as usize], &v[*a as usize], &v[*b as usize]);
                let mut out = [E::ZERO; L];
                for l in 0..L {
                    out[l] = select(s[l], b[l], a[l]);
                }
                v[*y as usize] = out;
            }
            Op::MuxN {
                sel,
                y,
                inputs,
                counter,
            } => {
                let inputs = range(args, *inputs);
                let s = v[*sel as usize];
                let mut out = [E::ZERO; L];
                for (i, &signal) in inputs.iter().enumerate() {
                    let (i, input) = (E::of(i as u64), &v[signal as usize]);
                    for l in 0..L {
                        out[l] = if s[l] == i { input[l] } else { out[l] };
                    }
                }
                v[*y as usize] = out;
                if let Some(slot) = counter {
                    let count = inputs.len() as u64;
                    let mut m = [E::ZERO; L];
                    for l in 0..L {
                        m[l] = E::bit(s[l].get() >= count);
                    }
                    misfits.record(*slot, &m);
                }
            }
            Op::Priority { y, inputs } => {
                let inputs = range(args, *inputs);
                let mut out = [E::of(inputs.len() as u64); L];
                for (i, &signal) in inputs.iter().enumerate().rev() {
                    let (bit, i) = (&v[signal as usize], E::of(i as u64));
                    for l in 0..L {
                        out[l] = if bit[l] != E::ZERO { i } else { out[l] };
                    }
                }
                v[*y as usize] = out;
            }
            Op::Wide {
                kind,
                inputs,
                y,
                counter,
            } => {
                let inputs = range(args, *inputs);
                let mut out = [E::ZERO; L];
                let mut m = [E::ZERO; L];
                let mut codes = [0u64; 2];
                for l in 0..L {
                    for (code, &signal) in codes.iter_mut().zip(inputs) {
                        *code = v[signal as usize][l].get();
                    }
                    let (code, f) = kind.eval(&codes[..inputs.len()]);
                    out[l] = E::of(code);
                    m[l] = E::bit(f != Limited::Exact);
                }
                v[*y as usize] = out;
                if let Some(slot) = counter {
                    misfits.record(*slot, &m);
                }
            }
        }
    }
}

/// The barrel shifter's rescaled integers, lane by lane: per-lane shift counts, which the
/// wider instruction sets shift by directly.
#[inline(always)]
fn shift_lanes<E: Elem, const L: usize>(
    ia: IntOf,
    barrel: Barrel,
    a: &Word<E, L>,
    k: &Word<E, L>,
    t: &mut [E::I; L],
) {
    let max_amount = E::of(MAX_AMOUNT);
    let mut s = [0i32; L];
    for l in 0..L {
        let amount = if k[l].get() > MAX_AMOUNT {
            max_amount
        } else {
            k[l]
        };
        let amount = amount.get() as i32;
        s[l] = if barrel.left {
            barrel.base - amount
        } else {
            barrel.base + amount
        };
    }
    for l in 0..L {
        let x = ia.get(a[l]);
        let left = (-s[l]).max(0) as u32;
        let right = (s[l].max(0) as u32).min(barrel.max_right);
        let bias = if barrel.half_up && right > 0 {
            E::I::of(1) << (right - 1)
        } else {
            E::I::of(0)
        };
        t[l] = ((x << left) + bias) >> right;
    }
}
