//! The kernel's instructions: each combinational component compiled once into a specialised
//! operation over signal indices, with its masks, shifts, alignments and rounding constants
//! precomputed, evaluated on `L` lanes at a time (`values[signal][lane]`).
//!
//! Arithmetic whose exact intermediate provably fits 61 bits runs in `i64` with the rounding
//! folded into one shift-add-shift; anything wider calls the component's own `eval` (the
//! definition of its semantics) lane by lane, so that the fast paths never have to be trusted
//! beyond the formats they were chosen for.

// Lane loops index every lane array at the same `l`: the form the vectoriser handles.
#![allow(clippy::needless_range_loop)]

use crate::component::{
    add::AddOp, shift::Dir, Add, CmpOp, Compare, Ins, Kind, Mul, Saturate, Shift,
};
use crate::format::{Fit, Format, Overflow, Round};

/// `L` lanes of one signal.
pub type Word<const L: usize> = [u64; L];

/// Largest bit length of an exact intermediate that the `i64` fast paths accept: every value
/// and every rounding bias then stays below 2^62 in magnitude.
const FAST_BITS: i64 = 61;

/// Reads a code as its integer: a left shift then an arithmetic right shift by `64 − width`
/// sign-extends a signed code; unsigned codes (at most 63 bits here) use a shift of 0.
#[derive(Clone, Copy, Debug)]
pub struct IntOf {
    shift: u32,
}

impl IntOf {
    fn new(format: Format) -> IntOf {
        IntOf {
            shift: if format.signed { 64 - format.width } else { 0 },
        }
    }

    #[inline(always)]
    fn get(self, code: u64) -> i64 {
        ((code << self.shift) as i64) >> self.shift
    }
}

/// Moves an integer between fraction-bit counts, rounding: `((x << left) + bias) >> right`.
#[derive(Clone, Copy, Debug)]
pub struct Rescale {
    left: u32,
    bias: i64,
    right: u32,
}

impl Rescale {
    /// The rescaling from `from` to `to` fraction bits, valid for |x| < 2^61.
    fn new(from: i32, to: i32, round: Round) -> Rescale {
        let shift = from - to;
        if shift <= 0 {
            return Rescale {
                left: (-shift) as u32,
                bias: 0,
                right: 0,
            };
        }
        // A right shift of 63 or more leaves only the sign (truncate) or 0 (half-up: x plus a
        // bias larger than |x| is positive and below 2^shift); 63 with bias 2^62 does both.
        let right = shift.min(63) as u32;
        let bias = match round {
            Round::Truncate => 0,
            Round::HalfUp if shift >= 63 => 1 << 62,
            Round::HalfUp => 1 << (shift - 1),
        };
        Rescale {
            left: 0,
            bias,
            right,
        }
    }

    #[inline(always)]
    fn apply(self, x: i64) -> i64 {
        ((x << self.left) + self.bias) >> self.right
    }
}

/// How a rescaled integer goes into its output: clamped or wrapped into `[min, max]`, masked to
/// the output's width.
#[derive(Clone, Copy, Debug)]
pub struct FitTo {
    min: i64,
    max: i64,
    mask: u64,
    saturate: bool,
}

impl FitTo {
    fn new(format: Format, min: i128, max: i128, overflow: Overflow) -> FitTo {
        // Values reaching here are below 2^62 in magnitude, so clipping the bounds to i64
        // changes no comparison.
        let clip = |v: i128| v.clamp(i64::MIN as i128, i64::MAX as i128) as i64;
        FitTo {
            min: clip(min),
            max: clip(max),
            mask: format.mask(),
            saturate: overflow == Overflow::Saturate,
        }
    }
}

/// A compiled combinational operation. Signal operands are indices into the value array;
/// `fit` is the index of the operation's misfit counter when it can saturate, wrap or read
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
    /// Aligned sum or difference, rescaled and fitted.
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
        fit_to: FitTo,
        fit: Option<u32>,
    },
    /// Product, rescaled and fitted.
    Mul {
        a: u32,
        b: u32,
        y: u32,
        ia: IntOf,
        ib: IntOf,
        rescale: Rescale,
        fit_to: FitTo,
        fit: Option<u32>,
    },
    /// One input rescaled and fitted: a saturating converter or a constant shift.
    Convert {
        a: u32,
        y: u32,
        ia: IntOf,
        rescale: Rescale,
        fit_to: FitTo,
        fit: Option<u32>,
    },
    /// `y = table[a]`, 0 past the end.
    Table {
        a: u32,
        y: u32,
        words: Box<[u64]>,
        fit: Option<u32>,
    },
    /// `y = sel ? b : a` (a two-input multiplexer with a 1-bit select).
    Mux2 { sel: u32, a: u32, b: u32, y: u32 },
    /// `y = inputs[sel]` over `args[inputs]`, 0 past the end.
    MuxN {
        sel: u32,
        y: u32,
        inputs: (u32, u32),
        fit: Option<u32>,
    },
    /// Index of the first nonzero input of `args[inputs]`, else their number.
    Priority { y: u32, inputs: (u32, u32) },
    /// Anything wider than the fast paths: the component's own function, lane by lane.
    Wide {
        kind: Box<Wide>,
        inputs: (u32, u32),
        y: u32,
        fit: Option<u32>,
    },
}

/// A component evaluated by its own `eval` (intermediates wider than 61 bits, variable shifts).
#[derive(Clone, Debug)]
pub enum Wide {
    /// See [`Add`].
    Add(Add),
    /// See [`Mul`].
    Mul(Mul),
    /// See [`Compare`].
    Cmp(Compare),
    /// See [`Saturate`].
    Sat(Saturate),
    /// See [`Shift`].
    Shift(Shift),
}

impl Wide {
    #[inline]
    fn eval(&self, ins: &[u64]) -> (u64, Fit) {
        match self {
            Wide::Add(c) => c.eval(ins[0], ins[1]),
            Wide::Mul(c) => c.eval(ins[0], ins[1]),
            Wide::Cmp(c) => (c.eval(ins[0], ins[1]), Fit::Exact),
            Wide::Sat(c) => c.eval(ins[0]),
            Wide::Shift(c) => {
                let ids: [u32; 2] = [0, 1];
                c.eval(Ins::new(ins, &ids[..ins.len()]))
            }
        }
    }
}

/// Bits needed for the magnitude of a format's integers: |int| ≤ 2^bits.
fn magnitude_bits(f: Format) -> i64 {
    if f.signed {
        f.width as i64 - 1
    } else {
        f.width as i64
    }
}

/// Whether a code of this format reads as an `i64` through [`IntOf`].
fn readable(f: Format) -> bool {
    f.signed || f.width <= 63
}

/// Appends an operand list to `args`, returning its range.
fn push(args: &mut Vec<u32>, items: &[u32]) -> (u32, u32) {
    let start = args.len() as u32;
    args.extend_from_slice(items);
    (start, args.len() as u32)
}

fn wide(args: &mut Vec<u32>, inputs: &[u32], y: u32, fit: Option<u32>, kind: Wide) -> Op {
    Op::Wide {
        kind: Box::new(kind),
        inputs: push(args, inputs),
        y,
        fit,
    }
}

/// Compiles a combinational node. `args` receives variable-length operand lists; `fit` is the
/// misfit counter to use when the node can misfit; `constants` holds the code of each signal
/// driven by a constant (folded into the op).
pub fn compile(
    kind: &Kind,
    inputs: &[u32],
    y: u32,
    fit: Option<u32>,
    constants: &[Option<u64>],
    args: &mut Vec<u32>,
) -> Op {
    let constant = |s: u32| constants[s as usize];
    match kind {
        Kind::Const(_) | Kind::Reg(_) => unreachable!("constants and registers are not ops"),
        Kind::Slice(c) => Op::Slice {
            a: inputs[0],
            y,
            shift: c.lo,
            mask: c.format.mask(),
        },
        Kind::Concat(c) => {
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
        Kind::Cmp(c) => {
            let frac = c.a.frac.max(c.b.frac);
            let (sa, sb) = ((frac - c.a.frac) as u32, (frac - c.b.frac) as u32);
            let bits = (magnitude_bits(c.a) + sa as i64).max(magnitude_bits(c.b) + sb as i64);
            if bits <= FAST_BITS && readable(c.a) && readable(c.b) {
                let aligned = |f: Format, code: u64, s: u32| IntOf::new(f).get(code) << s;
                let mirrored = match c.op {
                    CmpOp::Lt => CmpOp::Gt,
                    CmpOp::Le => CmpOp::Ge,
                    CmpOp::Gt => CmpOp::Lt,
                    CmpOp::Ge => CmpOp::Le,
                    other => other,
                };
                match (constant(inputs[0]), constant(inputs[1])) {
                    (_, Some(kb)) => {
                        return Op::CmpConst {
                            a: inputs[0],
                            k: aligned(c.b, kb, sb),
                            y,
                            ia: IntOf::new(c.a),
                            sa,
                            op: c.op,
                        }
                    }
                    (Some(ka), None) => {
                        return Op::CmpConst {
                            a: inputs[1],
                            k: aligned(c.a, ka, sa),
                            y,
                            ia: IntOf::new(c.b),
                            sa: sb,
                            op: mirrored,
                        }
                    }
                    (None, None) => {}
                }
                Op::Cmp {
                    a: inputs[0],
                    b: inputs[1],
                    y,
                    ia: IntOf::new(c.a),
                    ib: IntOf::new(c.b),
                    sa,
                    sb,
                    op: c.op,
                }
            } else {
                wide(args, inputs, y, fit, Wide::Cmp(c.clone()))
            }
        }
        Kind::Add(c) => {
            let frac = c.exact_frac();
            let (sa, sb) = ((frac - c.a.frac) as u32, (frac - c.b.frac) as u32);
            let rescale = Rescale::new(frac, c.out.frac, c.round);
            let bits = (magnitude_bits(c.a) + sa as i64).max(magnitude_bits(c.b) + sb as i64) + 1;
            if bits + rescale.left as i64 <= FAST_BITS && readable(c.a) && readable(c.b) {
                Op::AddSub {
                    a: inputs[0],
                    b: inputs[1],
                    y,
                    ia: IntOf::new(c.a),
                    ib: IntOf::new(c.b),
                    sa,
                    sb,
                    sub: c.op == AddOp::Sub,
                    rescale,
                    fit_to: FitTo::new(c.out, c.out.min_int(), c.out.max_int(), c.overflow),
                    fit,
                }
            } else {
                wide(args, inputs, y, fit, Wide::Add(c.clone()))
            }
        }
        Kind::Mul(c) => {
            let rescale = Rescale::new(c.a.frac + c.b.frac, c.out.frac, c.round);
            let bits = magnitude_bits(c.a) + magnitude_bits(c.b);
            if bits + rescale.left as i64 <= FAST_BITS && readable(c.a) && readable(c.b) {
                Op::Mul {
                    a: inputs[0],
                    b: inputs[1],
                    y,
                    ia: IntOf::new(c.a),
                    ib: IntOf::new(c.b),
                    rescale,
                    fit_to: FitTo::new(c.out, c.out.min_int(), c.out.max_int(), c.overflow),
                    fit,
                }
            } else {
                wide(args, inputs, y, fit, Wide::Mul(c.clone()))
            }
        }
        Kind::Sat(c) => {
            let rescale = Rescale::new(c.a.frac, c.out.frac, c.round);
            if magnitude_bits(c.a) + rescale.left as i64 <= FAST_BITS && readable(c.a) {
                Op::Convert {
                    a: inputs[0],
                    y,
                    ia: IntOf::new(c.a),
                    rescale,
                    fit_to: FitTo::new(c.out, c.min, c.max, Overflow::Saturate),
                    fit,
                }
            } else {
                wide(args, inputs, y, fit, Wide::Sat(c.clone()))
            }
        }
        Kind::Shift(c) => match c.by {
            Some(by) => {
                // As the component does: past 192 places every bit of any format is gone.
                let by = by.min(192);
                let from = match c.dir {
                    Dir::Left => c.a.frac - by as i32,
                    Dir::Right => c.a.frac + by as i32,
                };
                let rescale = Rescale::new(from, c.out.frac, c.round);
                if magnitude_bits(c.a) + rescale.left as i64 <= FAST_BITS && readable(c.a) {
                    Op::Convert {
                        a: inputs[0],
                        y,
                        ia: IntOf::new(c.a),
                        rescale,
                        fit_to: FitTo::new(c.out, c.out.min_int(), c.out.max_int(), c.overflow),
                        fit,
                    }
                } else {
                    wide(args, inputs, y, fit, Wide::Shift(c.clone()))
                }
            }
            None => wide(args, inputs, y, fit, Wide::Shift(c.clone())),
        },
        Kind::Rom(c) => Op::Table {
            a: inputs[0],
            y,
            words: c.words.clone().into_boxed_slice(),
            fit,
        },
        Kind::Mux(_) if inputs[1..].iter().all(|&s| constant(s).is_some()) => Op::Table {
            a: inputs[0],
            y,
            words: inputs[1..].iter().map(|&s| constant(s).unwrap()).collect(),
            fit,
        },
        Kind::Mux(c) if c.count == 2 && fit.is_none() => Op::Mux2 {
            sel: inputs[0],
            a: inputs[1],
            b: inputs[2],
            y,
        },
        Kind::Mux(_) => Op::MuxN {
            sel: inputs[0],
            y,
            inputs: push(args, &inputs[1..]),
            fit,
        },
        Kind::Priority(_) => Op::Priority {
            y,
            inputs: push(args, inputs),
        },
    }
}

/// Where a misfit goes: each counter keeps, per lane, whether the value now on the output
/// misfits (`held`) and how many cycle-evaluations misfitted before (`total`). Evaluating an
/// op `dt` time steps after its last evaluation first credits the held flag for those steps:
/// a skipped evaluation would have seen the same inputs and misfitted the same way.
pub struct Fits<'a, const L: usize> {
    /// Misfit flag of each counter's current output, per lane.
    pub held: &'a mut [Word<L>],
    /// Misfits counted so far, per lane.
    pub total: &'a mut [Word<L>],
    /// Time steps since the op's segment was last evaluated.
    pub dt: u64,
}

impl<const L: usize> Fits<'_, L> {
    #[inline(always)]
    fn record(&mut self, slot: Option<u32>, flags: &Word<L>) {
        if let Some(s) = slot {
            let (held, total) = (&mut self.held[s as usize], &mut self.total[s as usize]);
            for l in 0..L {
                total[l] += held[l] * self.dt;
            }
            *held = *flags;
        }
    }
}

#[inline(always)]
fn map1<const L: usize>(a: &Word<L>, f: impl Fn(u64) -> u64) -> Word<L> {
    let mut y = [0; L];
    for l in 0..L {
        y[l] = f(a[l]);
    }
    y
}

#[inline(always)]
fn map1_fit<const L: usize>(a: &Word<L>, f: impl Fn(u64) -> (u64, u64)) -> (Word<L>, Word<L>) {
    let mut y = [0; L];
    let mut m = [0; L];
    for l in 0..L {
        (y[l], m[l]) = f(a[l]);
    }
    (y, m)
}

/// `f` lane by lane, rescaled and fitted: each step its own loop over plain integers, so
/// that each vectorises.
#[inline(always)]
fn arith<const L: usize>(
    a: &Word<L>,
    b: &Word<L>,
    f: impl Fn(u64, u64) -> i64,
    rescale: Rescale,
    fit_to: FitTo,
) -> (Word<L>, Word<L>) {
    let mut t = [0i64; L];
    for l in 0..L {
        t[l] = rescale.apply(f(a[l], b[l]));
    }
    let (min, max, mask) = (fit_to.min, fit_to.max, fit_to.mask);
    let mut y = [0; L];
    let mut m = [0; L];
    for l in 0..L {
        m[l] = ((t[l] < min) | (t[l] > max)) as u64;
    }
    if fit_to.saturate {
        for l in 0..L {
            y[l] = (t[l].max(min).min(max) as u64) & mask;
        }
    } else {
        for l in 0..L {
            y[l] = (t[l] as u64) & mask;
        }
    }
    (y, m)
}

/// `yes` where `flag` is nonzero, else `no`, by masks: a select of values, which the compiler
/// would otherwise turn into a select of addresses and a scalar load per lane.
#[inline(always)]
pub fn select(flag: u64, yes: u64, no: u64) -> u64 {
    let take = ((flag != 0) as u64).wrapping_neg();
    (yes & take) | (no & !take)
}

/// `words[a]` lane by lane, 0 (and a misfit) past the end. Never inlined, so it keeps the
/// baseline instruction set: scalar loads beat vector gathers on CPUs whose gathers are
/// microcoded (Intel's mitigation of Gather Data Sampling makes them several times slower).
#[inline(never)]
fn lookup<const L: usize>(words: &[u64], a: &Word<L>, out: &mut Word<L>, misfit: &mut Word<L>) {
    for l in 0..L {
        (out[l], misfit[l]) = match words.get(a[l] as usize) {
            Some(&w) => (w, 0),
            None => (0, 1),
        };
    }
}

/// `x op z` lane by lane, the comparison chosen once outside the lane loop.
#[inline(always)]
fn compare<const L: usize>(op: CmpOp, x: &[i64; L], z: &[i64; L]) -> Word<L> {
    let mut y = [0; L];
    macro_rules! lanes {
        ($cmp:tt) => {
            for l in 0..L {
                y[l] = (x[l] $cmp z[l]) as u64;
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

fn range(args: &[u32], (start, end): (u32, u32)) -> &[u32] {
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

    /// The op's misfit counter, if it has one.
    pub fn fit(&self) -> Option<u32> {
        match self {
            Op::AddSub { fit, .. }
            | Op::Mul { fit, .. }
            | Op::Convert { fit, .. }
            | Op::Table { fit, .. }
            | Op::MuxN { fit, .. }
            | Op::Wide { fit, .. } => *fit,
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
    pub fn eval<const L: usize>(&self, v: &mut [Word<L>], args: &[u32], fits: &mut Fits<L>) {
        match self {
            Op::Slice { a, y, shift, mask } => {
                v[*y as usize] = map1(&v[*a as usize], |a| (a >> shift) & mask);
            }
            Op::Concat { y, parts } => {
                let mut out = [0; L];
                for pair in range(args, *parts).chunks_exact(2) {
                    let part = &v[pair[0] as usize];
                    for l in 0..L {
                        out[l] |= part[l] << pair[1];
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
                let mut x = [0i64; L];
                let mut z = [0i64; L];
                for l in 0..L {
                    x[l] = ia.get(a[l]) << sa;
                    z[l] = ib.get(b[l]) << sb;
                }
                v[*y as usize] = compare(*op, &x, &z);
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
                let mut x = [0i64; L];
                for l in 0..L {
                    x[l] = ia.get(a[l]) << sa;
                }
                v[*y as usize] = compare(*op, &x, &[*k; L]);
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
                fit_to,
                fit,
            } => {
                let (ia, ib, sa, sb) = (*ia, *ib, *sa, *sb);
                let (a, b) = (&v[*a as usize], &v[*b as usize]);
                let (out, m) = if *sub {
                    arith(
                        a,
                        b,
                        |a, b| (ia.get(a) << sa) - (ib.get(b) << sb),
                        *rescale,
                        *fit_to,
                    )
                } else {
                    arith(
                        a,
                        b,
                        |a, b| (ia.get(a) << sa) + (ib.get(b) << sb),
                        *rescale,
                        *fit_to,
                    )
                };
                v[*y as usize] = out;
                fits.record(*fit, &m);
            }
            Op::Mul {
                a,
                b,
                y,
                ia,
                ib,
                rescale,
                fit_to,
                fit,
            } => {
                let (ia, ib) = (*ia, *ib);
                let (a, b) = (&v[*a as usize], &v[*b as usize]);
                let (out, m) = arith(a, b, |a, b| ia.get(a) * ib.get(b), *rescale, *fit_to);
                v[*y as usize] = out;
                fits.record(*fit, &m);
            }
            Op::Convert {
                a,
                y,
                ia,
                rescale,
                fit_to,
                fit,
            } => {
                let ia = *ia;
                let a = &v[*a as usize];
                let (out, m) = arith(a, a, |a, _| ia.get(a), *rescale, *fit_to);
                v[*y as usize] = out;
                fits.record(*fit, &m);
            }
            Op::Table { a, y, words, fit } => {
                let (out, m) = if L == 1 {
                    map1_fit(&v[*a as usize], |a| match words.get(a as usize) {
                        Some(&w) => (w, 0),
                        None => (0, 1),
                    })
                } else {
                    let addr = v[*a as usize];
                    let mut m = [0; L];
                    lookup(words, &addr, &mut v[*y as usize], &mut m);
                    fits.record(*fit, &m);
                    return;
                };
                v[*y as usize] = out;
                fits.record(*fit, &m);
            }
            Op::Mux2 { sel, a, b, y } => {
                let (s, a, b) = (&v[*sel as usize], &v[*a as usize], &v[*b as usize]);
                let mut out = [0; L];
                for l in 0..L {
                    out[l] = select(s[l], b[l], a[l]);
                }
                v[*y as usize] = out;
            }
            Op::MuxN {
                sel,
                y,
                inputs,
                fit,
            } => {
                let inputs = range(args, *inputs);
                let s = v[*sel as usize];
                let mut out = [0; L];
                let mut m = [0; L];
                for l in 0..L {
                    match inputs.get(s[l] as usize) {
                        Some(&signal) => out[l] = v[signal as usize][l],
                        None => m[l] = 1,
                    }
                }
                v[*y as usize] = out;
                fits.record(*fit, &m);
            }
            Op::Priority { y, inputs } => {
                let inputs = range(args, *inputs);
                let mut out = [inputs.len() as u64; L];
                for (i, &signal) in inputs.iter().enumerate().rev() {
                    let bit = &v[signal as usize];
                    for l in 0..L {
                        out[l] = if bit[l] != 0 { i as u64 } else { out[l] };
                    }
                }
                v[*y as usize] = out;
            }
            Op::Wide {
                kind,
                inputs,
                y,
                fit,
            } => {
                let inputs = range(args, *inputs);
                let mut out = [0; L];
                let mut m = [0; L];
                let mut codes = [0u64; 2];
                for l in 0..L {
                    for (code, &signal) in codes.iter_mut().zip(inputs) {
                        *code = v[signal as usize][l];
                    }
                    let (code, f) = kind.eval(&codes[..inputs.len()]);
                    out[l] = code;
                    m[l] = (f != Fit::Exact) as u64;
                }
                v[*y as usize] = out;
                fits.record(*fit, &m);
            }
        }
    }
}
