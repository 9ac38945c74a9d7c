//! Native code for one stream: the program's ops ([`super::op::Op`], the one lowering of the
//! netlist that the lane engine also runs) compiled at run time by Cranelift into one machine
//! function over one array of `u64` words, with three entries: settle (every stale segment,
//! straight-line code per segment), the clock edge, and a loop over a run of valid rows that
//! does both with the row applied before and its result taken after, one cycle per row, with
//! no call per cycle (see [`StepFn`]).
//!
//! The words are laid out as the signals, a spare word, each misfit counter's held flag, total,
//! time of its last change and bound, the count of ops evaluated and a scratch word (see
//! [`Layout`]). The cycle loop around the function (bubbles, the drain,
//! tracing, the bubble fast-forward, errors) follows [`super::engine`] step for step: the same
//! skipping, the same misfit credits, the same errors at the same cycles; the tests hold both
//! to the reference simulator on every signal of every cycle.
//!
//! Where Cranelift has no backend for the host, [`Native::new`] gives `None` and a stream runs
//! on the lane engine with one lane.

use super::op::{range, Barrel, IntOf, Limits, MisfitCounters, Op, Rescale, Wide};
use super::{Feed, Options, Program, RegOp, Rows, Run, Stream, INPUT_GROUP, UNREAD_GROUP};
use crate::component::CmpOp;
use crate::error::{Error, Result};
use crate::format::Limited;
use crate::sim::Trace;
use cranelift_codegen::ir::condcodes::IntCC;
use cranelift_codegen::ir::{
    types, AbiParam, Block, InstBuilder, MemFlagsData, UserFuncName, Value,
};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext, Variable};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, Linkage, Module};
use std::collections::HashMap;
use std::time::Instant;

const I64: cranelift_codegen::ir::Type = types::I64;

/// Where each kind of word lives in the value array.
///
/// A misfit counter is kept as its held flag (whether the op's current output misfits), the
/// time steps it misfitted before the flag last rose (`total`) and the time it last changed
/// (`since`): its count at time `t` is `total + held · (t − since)`. The code touches the
/// total and the time only when the flag changes, which it seldom does.
///
/// A counter of a limited op has a bound word beside: one past its span while the flag is
/// clear, 0 while it is set, so that one unsigned compare against it tells a value that fits
/// and changes nothing (see [`Emitter::limit`]).
#[derive(Clone, Copy, Debug)]
struct Layout {
    signals: usize,
    /// First held flag; the totals follow the held flags, the times follow the totals, the
    /// bounds follow the times.
    held: usize,
    counters: usize,
    /// Ops evaluated so far.
    ops_evaluated: usize,
    /// A word the wide ops' helper writes its misfit flag to.
    scratch: usize,
    /// The source groups a settle counts as changed.
    stale: usize,
    /// Words in all.
    len: usize,
}

impl Layout {
    /// Counter `c`'s held flag, total and time of its last change.
    fn counter(&self, c: u32) -> (usize, usize, usize) {
        let c = c as usize;
        let held = self.held + c;
        (held, held + self.counters, held + 2 * self.counters)
    }

    /// Counter `c`'s bound word.
    fn bound(&self, c: u32) -> usize {
        self.held + 3 * self.counters + c as usize
    }

    fn new(p: &Program) -> Layout {
        let held = p.signals + 1;
        let counters = p.counters.len();
        let ops_evaluated = held + 4 * counters;
        Layout {
            signals: p.signals,
            held,
            counters,
            ops_evaluated,
            scratch: ops_evaluated + 1,
            stale: ops_evaluated + 2,
            len: ops_evaluated + 3,
        }
    }
}

/// `step(values, ctl, mode) -> changed`: one machine function with three entries (so each
/// op is compiled once). [`MODE_SETTLE`] evaluates every segment whose sources meet
/// `ctl.changed` (every segment when `ctl.every` is all ones) at time `ctl.time`;
/// [`MODE_CLOCK`] is the clock edge, returning the source groups that changed; [`MODE_RUN`]
/// steps rows `ctl.at..ctl.rows`, every one valid, one cycle each (apply the row, settle, take
/// the result where `out_valid` shows one, clock) and hands `ctl` back.
type StepFn = unsafe extern "C" fn(*mut u64, *mut Ctl, u64) -> u64;

/// [`StepFn`]'s settle entry.
const MODE_SETTLE: u64 = 0;
/// [`StepFn`]'s clock entry.
const MODE_CLOCK: u64 = 1;
/// [`StepFn`]'s loop over valid rows.
const MODE_RUN: u64 = 2;

/// What [`StepFn`] reads and (in [`MODE_RUN`]) writes back, word by word.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
struct Ctl {
    /// The rows' codes, `rows × inputs` (read in [`MODE_RUN`]).
    codes: u64,
    /// End of the rows to step: every row before it is valid.
    rows: u64,
    /// The next row.
    at: u64,
    /// The next settle's time: the cycle's number plus one.
    time: u64,
    /// Source groups changed since the last settle.
    changed: u64,
    /// Valid rows whose results have not come out.
    pending: u64,
    /// All ones to evaluate every segment (every group counts as changed), else 0.
    every: u64,
    /// Where result `k`'s cycle is written.
    out_cycles: u64,
    /// Where result `k`'s output codes are written.
    out_codes: u64,
    /// Results written.
    produced: u64,
    /// Where each cycle's settled signal values are copied (traced), `signals` words a
    /// cycle from the cycle of row `trace_from`; 0 when untraced.
    trace: u64,
    /// The row whose cycle's values go first at `trace`.
    trace_from: u64,
}

impl Ctl {
    /// [`Ctl::every`] for evaluating every segment (`all`) or only the stale ones.
    fn every_of(all: bool) -> u64 {
        if all {
            u64::MAX
        } else {
            0
        }
    }

    const CODES: usize = 0;
    const ROWS: usize = 1;
    const AT: usize = 2;
    const TIME: usize = 3;
    const CHANGED: usize = 4;
    const PENDING: usize = 5;
    const EVERY: usize = 6;
    const OUT_CYCLES: usize = 7;
    const OUT_CODES: usize = 8;
    const PRODUCED: usize = 9;
    const TRACE: usize = 10;
    const TRACE_FROM: usize = 11;
}

/// The wide ops' helper: the component's own function on one or two codes, its misfit flag
/// written to `misfit`.
extern "C" fn wide_eval(kind: *const Wide, a: u64, b: u64, n: u64, misfit: *mut u64) -> u64 {
    // SAFETY: the native code passes a `Wide` owned by its `Native` and the scratch word.
    let (kind, misfit) = unsafe { (&*kind, &mut *misfit) };
    let codes = [a, b];
    let (code, limited) = kind.eval(&codes[..n as usize]);
    *misfit = (limited != Limited::Exact) as u64;
    code
}

/// The JIT module, whose memory the functions live in; freed on drop.
struct Code(Option<JITModule>);

impl Drop for Code {
    fn drop(&mut self) {
        if let Some(module) = self.0.take() {
            // SAFETY: the function pointers die with the `Native` that owns this.
            unsafe { module.free_memory() };
        }
    }
}

/// A program compiled to native code.
pub struct Native {
    step: StepFn,
    layout: Layout,
    /// Every signal's value is stored each cycle (the code a traced run needs).
    every_value: bool,
    /// Compile time, milliseconds.
    compile_ms: f64,
    /// The limited ops' counters and their bounds while their flags are clear.
    clear_bounds: Vec<(u32, u64)>,
    // Owned by the code: tables it reads and wide ops it passes to the helper.
    _tables: Vec<Box<[u64]>>,
    // Boxed: the code holds their addresses, which a growing `Vec` would move.
    #[allow(clippy::vec_box)]
    _wides: Vec<Box<Wide>>,
    _code: Code,
}

// SAFETY: the code and the data it reads are immutable once compiled; every call gets its own
// value array.
unsafe impl Send for Native {}
// SAFETY: as above.
unsafe impl Sync for Native {}

impl std::fmt::Debug for Native {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Native")
            .field("layout", &self.layout)
            .field("compile_ms", &self.compile_ms)
            .finish_non_exhaustive()
    }
}

/// Emits one function's body: values of signals computed earlier in the current segment are
/// kept in registers; every output is also stored.
struct Emitter<'a, 'b> {
    b: &'a mut FunctionBuilder<'b>,
    v: Value,
    /// The constant signals' codes: immediates, never loaded.
    constants: &'a HashMap<u32, u64>,
    /// Per signal, whether its value is stored (see [`stored_signals`]).
    stored: &'a [bool],
    known: HashMap<u32, Value>,
    /// Signals' integers (sign-extended codes) made so far, with their sign-extending shift.
    ints: HashMap<u32, (u32, Value)>,
    /// The largest code of signals set so far whose ops bound them (a slice's mask, a limit's
    /// mask or clamp): a table read at such an address needs no clamp to its end.
    largest: HashMap<u32, u64>,
    call_conv: cranelift_codegen::isa::CallConv,
}

impl<'a, 'b> Emitter<'a, 'b> {
    /// An emitter over the value array `v` that knows no value yet.
    fn new(
        b: &'a mut FunctionBuilder<'b>,
        v: Value,
        constants: &'a HashMap<u32, u64>,
        stored: &'a [bool],
        call_conv: cranelift_codegen::isa::CallConv,
    ) -> Self {
        Emitter {
            b,
            v,
            constants,
            stored,
            known: HashMap::new(),
            ints: HashMap::new(),
            largest: HashMap::new(),
            call_conv,
        }
    }

    /// Forgets every value known (they are reloaded where next needed).
    fn forget(&mut self) {
        self.known.clear();
        self.ints.clear();
    }

    fn flags() -> MemFlagsData {
        MemFlagsData::trusted()
    }

    fn word(&mut self, index: usize) -> Value {
        self.b
            .ins()
            .load(I64, Self::flags(), self.v, (8 * index) as i32)
    }

    fn set_word(&mut self, index: usize, x: Value) {
        self.b
            .ins()
            .store(Self::flags(), x, self.v, (8 * index) as i32);
    }

    fn get(&mut self, s: u32) -> Value {
        if let Some(&code) = self.constants.get(&s) {
            return self.konst(code as i64);
        }
        if let Some(&x) = self.known.get(&s) {
            return x;
        }
        let x = self.word(s as usize);
        self.known.insert(s, x);
        x
    }

    fn set(&mut self, s: u32, x: Value) {
        if self.stored[s as usize] {
            self.set_word(s as usize, x);
        }
        self.known.insert(s, x);
        self.ints.remove(&s);
        self.largest.remove(&s);
    }

    /// Words `index` and `index + 1` as one vector (8-byte aligned only).
    fn pair(&mut self, index: u32) -> Value {
        let flags = MemFlagsData::new().with_notrap();
        self.b
            .ins()
            .load(types::I64X2, flags, self.v, (8 * index) as i32)
    }

    /// Stores a vector of two words at signals `s` and `s + 1`, which are then reloaded
    /// where next needed.
    fn set_pair(&mut self, s: u32, x: Value) {
        let flags = MemFlagsData::new().with_notrap();
        self.b.ins().store(flags, x, self.v, (8 * s) as i32);
        for s in [s, s + 1] {
            self.known.remove(&s);
            self.ints.remove(&s);
        }
    }

    /// The OR of a vector's two words.
    fn either(&mut self, pair: Value) -> Value {
        let low = self.b.ins().extractlane(pair, 0);
        let high = self.b.ins().extractlane(pair, 1);
        self.b.ins().bor(low, high)
    }

    fn konst(&mut self, k: i64) -> Value {
        self.b.ins().iconst(I64, k)
    }

    fn bit(&mut self, cc: IntCC, x: Value, z: Value) -> Value {
        let c = self.b.ins().icmp(cc, x, z);
        self.b.ins().uextend(I64, c)
    }

    /// The integer of signal `s`'s code.
    fn int(&mut self, s: u32, i: IntOf) -> Value {
        let shift = i.shift();
        if let Some(&(known, x)) = self.ints.get(&s) {
            if known == shift {
                return x;
            }
        }
        let code = self.get(s);
        let narrow = match shift {
            0 => return code,
            32 => types::I32,
            48 => types::I16,
            56 => types::I8,
            _ => {
                let x = self.b.ins().ishl_imm_s(code, shift as i64);
                let x = self.b.ins().sshr_imm_s(x, shift as i64);
                self.ints.insert(s, (shift, x));
                return x;
            }
        };
        // A byte, half or word: one sign-extending move.
        let x = self.b.ins().ireduce(narrow, code);
        let x = self.b.ins().sextend(I64, x);
        self.ints.insert(s, (shift, x));
        x
    }

    fn shl(&mut self, x: Value, s: u32) -> Value {
        if s == 0 {
            x
        } else {
            self.b.ins().ishl_imm_s(x, s as i64)
        }
    }

    fn rescale(&mut self, x: Value, r: Rescale) -> Value {
        let x = self.shl(x, r.left);
        let x = if r.bias != 0 {
            self.b.ins().iadd_imm_s(x, r.bias)
        } else {
            x
        };
        if r.right == 0 {
            x
        } else {
            self.b.ins().sshr_imm_s(x, r.right as i64)
        }
    }

    /// Counter `c`'s held flag, as a boolean byte (the word is 0 or 1).
    fn held(&mut self, l: &Layout, c: u32) -> Value {
        let (held, _, _) = l.counter(c);
        self.b
            .ins()
            .load(types::I8, Self::flags(), self.v, (8 * held) as i32)
    }

    /// Ends the stretch counter `c` held `was` (0 or 1) at time `time` and holds `now`.
    fn end_stretch(&mut self, l: &Layout, c: u32, was: Value, now: Value, time: Value) {
        let (held, total, since) = l.counter(c);
        let was = self.b.ins().uextend(I64, was);
        let now = self.b.ins().uextend(I64, now);
        let t = self.word(total);
        let from = self.word(since);
        let stretch = self.b.ins().isub(time, from);
        let stretch = self.b.ins().imul(was, stretch);
        let t = self.b.ins().iadd(t, stretch);
        self.set_word(total, t);
        self.set_word(since, time);
        self.set_word(held, now);
    }

    /// Sets the flag of a limited op's counter `c`, known to be `!now`, to `now` at time
    /// `time`, and its bound word to match (`clear` while the flag is clear).
    fn change(&mut self, l: &Layout, c: u32, now: bool, time: Value, clear: u64) {
        let was = self.b.ins().iconst(types::I8, !now as i64);
        let flag = self.b.ins().iconst(types::I8, now as i64);
        self.end_stretch(l, c, was, flag, time);
        let bound = self.konst(if now { 0 } else { clear as i64 });
        self.set_word(l.bound(c), bound);
    }

    /// Holds `misfit` (a boolean byte) in counter `c` at time `time`: where the flag changes
    /// (a cold path), the stretch it held ends in the total.
    fn record(&mut self, l: &Layout, c: Option<u32>, misfit: Value, time: Value) {
        let Some(c) = c else { return };
        // Loaded once for the compare alone, which can then read it from memory.
        let h = self.held(l, c);
        let moved = self.b.ins().icmp(IntCC::NotEqual, h, misfit);
        let (change, after) = (self.b.create_block(), self.b.create_block());
        self.b.set_cold_block(change);
        self.b.ins().brif(moved, change, &[], after, &[]);
        self.b.switch_to_block(change);
        let h = self.held(l, c);
        self.end_stretch(l, c, h, misfit, time);
        self.b.ins().jump(after, &[]);
        self.b.switch_to_block(after);
    }

    /// Limits `t` into `y` as [`Limits::code64`] does, counting a misfit in `c`; `nonneg`
    /// where `t` cannot be negative.
    ///
    /// With a counter, one compare against the counter's bound word and one branch take a
    /// value that fits while the flag is clear (the common case) straight on, with no clamp;
    /// every other case goes through cold blocks that tell a fall, a rise or a held misfit
    /// apart and clamp.
    #[allow(clippy::too_many_arguments)]
    fn limit(
        &mut self,
        l: &Layout,
        y: u32,
        t: Value,
        f: Limits,
        c: Option<u32>,
        time: Value,
        nonneg: bool,
    ) {
        // Clamped into [min, max] within the mask: the mask changes nothing.
        let within_mask = f.min >= 0 && f.max as u64 <= f.mask;
        let t = match c.zip(clear_bound(f)) {
            Some((c, clear)) => {
                let span = clear - 1;
                // Outside [min, max] exactly where `t − min` exceeds `max − min` unsigned.
                let above = match f.min {
                    0 => t,
                    min => self.b.ins().iadd_imm_s(t, min.wrapping_neg()),
                };
                let bound = self.word(l.bound(c));
                let fits_clear = self.b.ins().icmp(IntCC::UnsignedLessThan, above, bound);
                // Out of line (Cranelift orders them: a held misfit takes four jumps).
                let [slow, out, clamp, fall, rise] = [0; 5].map(|_| {
                    let block = self.b.create_block();
                    self.b.set_cold_block(block);
                    block
                });
                let join = self.b.create_block();
                let limited = self.b.append_block_param(join, I64);
                self.b.ins().brif(fits_clear, join, &[t.into()], slow, &[]);
                // Not a fit with the flag clear: a fit with it set, or a misfit.
                self.b.switch_to_block(slow);
                let outside =
                    self.b
                        .ins()
                        .icmp_imm_s(IntCC::UnsignedGreaterThan, above, span as i64);
                self.b.ins().brif(outside, out, &[], fall, &[]);
                // The bound word is 0 exactly while the flag is set: a held misfit.
                self.b.switch_to_block(out);
                self.b.ins().brif(bound, rise, &[], clamp, &[]);
                self.b.switch_to_block(clamp);
                let clamped = if !f.clamp {
                    t
                } else if nonneg && f.min <= 0 {
                    self.konst(f.max)
                } else {
                    let below = self.b.ins().icmp_imm_s(IntCC::SignedLessThan, t, f.min);
                    let (min, max) = (self.konst(f.min), self.konst(f.max));
                    self.b.ins().select(below, min, max)
                };
                self.b.ins().jump(join, &[clamped.into()]);
                self.b.switch_to_block(fall);
                self.change(l, c, false, time, clear);
                self.b.ins().jump(join, &[t.into()]);
                self.b.switch_to_block(rise);
                self.change(l, c, true, time, clear);
                self.b.ins().jump(clamp, &[]);
                self.b.switch_to_block(join);
                if f.clamp && within_mask {
                    self.set_largest(y, limited, f.max as u64);
                    return;
                }
                limited
            }
            _ if !f.clamp => t,
            _ => {
                let t = if nonneg && f.min <= 0 {
                    t
                } else {
                    let min = self.konst(f.min);
                    self.b.ins().smax(t, min)
                };
                let max = self.konst(f.max);
                let t = self.b.ins().smin(t, max);
                if within_mask {
                    self.set_largest(y, t, f.max as u64);
                    return;
                }
                t
            }
        };
        let code = self.b.ins().band_imm_s(t, f.mask as i64);
        self.set_largest(y, code, f.mask);
    }

    /// Sets signal `s` to `x`, whose code is at most `largest`.
    fn set_largest(&mut self, s: u32, x: Value, largest: u64) {
        self.set(s, x);
        self.largest.insert(s, largest);
    }

    /// `(x << left + bias) >> right` with the amount `k` of a barrel shifter.
    fn barrel(&mut self, x: Value, k: Value, br: Barrel) -> Value {
        let max = self.konst(192);
        let amount = self.b.ins().umin(k, max);
        let base = self.konst(br.base as i64);
        let s = if br.left {
            self.b.ins().isub(base, amount)
        } else {
            self.b.ins().iadd(base, amount)
        };
        let zero = self.konst(0);
        let neg = self.b.ins().ineg(s);
        let left = self.b.ins().smax(neg, zero);
        let right = self.b.ins().smax(s, zero);
        let max_right = self.konst(br.max_right as i64);
        let right = self.b.ins().umin(right, max_right);
        let x = self.b.ins().ishl(x, left);
        let x = if br.half_up {
            let one = self.konst(1);
            let r1 = self.b.ins().iadd_imm_s(right, -1);
            let bias = self.b.ins().ishl(one, r1);
            let some = self.b.ins().icmp_imm_s(IntCC::NotEqual, right, 0);
            let bias = self.b.ins().select(some, bias, zero);
            self.b.ins().iadd(x, bias)
        } else {
            x
        };
        self.b.ins().sshr(x, right)
    }
}

/// Segments from which a settle keeps the changed groups in memory rather than in a register
/// (kernel instructions a cycle, callgrind, in memory against in a register: shade_blinn (15
/// segments) 1,752 against 1,806, shade_phong (14) 1,639 against 1,696, shade_blinn_gated
/// (28) 2,016 against 2,101; fig2_cosn (5) 233 against 228, fig5_exp2 (3) 201 against 199).
const STALE_IN_MEMORY: usize = 8;

/// `k · x` for a constant `k`: a shift where `k` is a power of two.
fn times(b: &mut FunctionBuilder, x: Value, k: i64) -> Value {
    if k > 0 && k.count_ones() == 1 {
        b.ins().ishl_imm_s(x, k.trailing_zeros() as i64)
    } else {
        b.ins().imul_imm_s(x, k)
    }
}

/// The condition code of a comparison.
fn cond(op: CmpOp) -> IntCC {
    match op {
        CmpOp::Lt => IntCC::SignedLessThan,
        CmpOp::Le => IntCC::SignedLessThanOrEqual,
        CmpOp::Gt => IntCC::SignedGreaterThan,
        CmpOp::Ge => IntCC::SignedGreaterThanOrEqual,
        CmpOp::Eq => IntCC::Equal,
        CmpOp::Ne => IntCC::NotEqual,
    }
}

/// What lowering an op keeps alive: the tables and wide ops the code points at.
#[derive(Default)]
struct Owned {
    tables: Vec<Box<[u64]>>,
    // Boxed: the code holds their addresses, which a growing `Vec` would move.
    #[allow(clippy::vec_box)]
    wides: Vec<Box<Wide>>,
}

/// Emits one op.
fn emit_op(e: &mut Emitter, p: &Program, l: &Layout, op: &Op, time: Value, owned: &mut Owned) {
    match op {
        Op::Slice { a, y, shift, mask } => {
            let x = e.get(*a);
            let x = if *shift == 0 {
                x
            } else {
                e.b.ins().ushr_imm_s(x, *shift as i64)
            };
            let x = e.b.ins().band_imm_s(x, *mask as i64);
            e.set_largest(*y, x, *mask);
        }
        Op::Concat { y, parts } => {
            let mut out = e.konst(0);
            for pair in range(&p.args, *parts).chunks_exact(2) {
                let x = e.get(pair[0]);
                let x = e.shl(x, pair[1]);
                out = e.b.ins().bor(out, x);
            }
            e.set(*y, out);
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
            let x = e.int(*a, *ia);
            let x = e.shl(x, *sa);
            let z = e.int(*b, *ib);
            let z = e.shl(z, *sb);
            let out = e.bit(cond(*op), x, z);
            e.set(*y, out);
        }
        Op::CmpConst {
            a,
            k,
            y,
            ia,
            sa,
            op,
        } => {
            let x = e.int(*a, *ia);
            let x = e.shl(x, *sa);
            let c = e.b.ins().icmp_imm_s(cond(*op), x, *k);
            let out = e.b.ins().uextend(I64, c);
            e.set(*y, out);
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
            let x = e.int(*a, *ia);
            let x = e.shl(x, *sa);
            let z = e.int(*b, *ib);
            let z = e.shl(z, *sb);
            let t = if *sub {
                e.b.ins().isub(x, z)
            } else {
                e.b.ins().iadd(x, z)
            };
            let t = e.rescale(t, *rescale);
            // A sum of unsigned integers rounded up or down stays non-negative.
            let nonneg = !*sub && ia.unsigned() && ib.unsigned() && rescale.bias >= 0;
            e.limit(l, *y, t, *limits, *counter, time, nonneg);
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
            let x = e.int(*a, *ia);
            let z = e.int(*b, *ib);
            let t = e.b.ins().imul(x, z);
            let t = e.rescale(t, *rescale);
            // A product of unsigned integers, or a square, is non-negative.
            let nonneg = (ia.unsigned() && ib.unsigned() || a == b && ia.shift() == ib.shift())
                && rescale.bias >= 0;
            e.limit(l, *y, t, *limits, *counter, time, nonneg);
        }
        Op::Convert {
            a,
            y,
            ia,
            rescale,
            limits,
            counter,
        } => {
            let x = e.int(*a, *ia);
            let t = e.rescale(x, *rescale);
            let nonneg = ia.unsigned() && rescale.bias >= 0;
            e.limit(l, *y, t, *limits, *counter, time, nonneg);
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
            let x = e.int(*a, *ia);
            let amount = e.get(*k);
            let t = e.barrel(x, amount, *barrel);
            e.limit(l, *y, t, *limits, *counter, time, false);
        }
        Op::Table {
            a,
            y,
            words,
            counter,
        } => {
            let addr = e.get(*a);
            let out = if words.is_empty() {
                e.konst(0)
            } else {
                // One word past the end, 0: an address past the end reads it.
                let table: Box<[u64]> = words.iter().copied().chain([0]).collect();
                let base = e.konst(table.as_ptr() as i64);
                owned.tables.push(table);
                let index = match e.largest.get(a) {
                    Some(&largest) if largest < words.len() as u64 => addr,
                    _ => {
                        let end = e.konst(words.len() as i64);
                        e.b.ins().umin(addr, end)
                    }
                };
                let offset = e.b.ins().ishl_imm_s(index, 3);
                let at = e.b.ins().iadd(base, offset);
                e.b.ins()
                    .load(I64, MemFlagsData::trusted().with_readonly(), at, 0)
            };
            if counter.is_some() {
                let n = e.konst(words.len() as i64);
                let past = e.b.ins().icmp(IntCC::UnsignedGreaterThanOrEqual, addr, n);
                e.record(l, *counter, past, time);
            }
            e.set(*y, out);
        }
        Op::Mux2 { sel, a, b, y } => {
            let s = e.get(*sel);
            let (x, z) = (e.get(*a), e.get(*b));
            let out = e.b.ins().select(s, z, x);
            e.set(*y, out);
        }
        Op::MuxN {
            sel,
            y,
            inputs,
            counter,
        } => {
            let s = e.get(*sel);
            let inputs = range(&p.args, *inputs);
            let mut out = e.konst(0);
            for (i, &signal) in inputs.iter().enumerate() {
                let x = e.get(signal);
                let hit = e.b.ins().icmp_imm_s(IntCC::Equal, s, i as i64);
                out = e.b.ins().select(hit, x, out);
            }
            if counter.is_some() {
                let n = e.konst(inputs.len() as i64);
                let past = e.b.ins().icmp(IntCC::UnsignedGreaterThanOrEqual, s, n);
                e.record(l, *counter, past, time);
            }
            e.set(*y, out);
        }
        Op::Priority { y, inputs } => {
            let inputs = range(&p.args, *inputs);
            let mut out = e.konst(inputs.len() as i64);
            for (i, &signal) in inputs.iter().enumerate().rev() {
                let bit = e.get(signal);
                let i = e.konst(i as i64);
                out = e.b.ins().select(bit, i, out);
            }
            e.set(*y, out);
        }
        Op::Wide {
            kind,
            inputs,
            y,
            counter,
        } => {
            let inputs = range(&p.args, *inputs);
            let kind: Box<Wide> = kind.clone();
            let kind_ptr = e.konst(&*kind as *const Wide as i64);
            owned.wides.push(kind);
            let zero = e.konst(0);
            let a = inputs.first().map_or(zero, |&s| e.get(s));
            let b = inputs.get(1).map_or(zero, |&s| e.get(s));
            let n = e.konst(inputs.len() as i64);
            let scratch = e.b.ins().iadd_imm_s(e.v, (8 * l.scratch) as i64);
            let mut sig = cranelift_codegen::ir::Signature::new(e.call_conv);
            sig.params.extend([AbiParam::new(I64); 5]);
            sig.returns.push(AbiParam::new(I64));
            let sig = e.b.import_signature(sig);
            let callee = e.konst(wide_eval as *const () as i64);
            let call =
                e.b.ins()
                    .call_indirect(sig, callee, &[kind_ptr, a, b, n, scratch]);
            let code = e.b.inst_results(call)[0];
            if counter.is_some() {
                let m =
                    e.b.ins()
                        .load(types::I8, Emitter::flags(), e.v, (8 * l.scratch) as i32);
                e.record(l, *counter, m, time);
            }
            e.set(*y, code);
        }
    }
}

/// A limited op's counter bound while its flag is clear (see [`Layout`]): one past the span of
/// `f`; `None` for a span of 2^64, which every value fits, so nothing is counted.
fn clear_bound(f: Limits) -> Option<u64> {
    (f.max.wrapping_sub(f.min) as u64).checked_add(1)
}

/// The limited ops' counters and their bounds while their flags are clear.
fn clear_bounds(p: &Program) -> Vec<(u32, u64)> {
    p.ops
        .iter()
        .filter_map(|op| match op {
            Op::AddSub {
                limits, counter, ..
            }
            | Op::Mul {
                limits, counter, ..
            }
            | Op::Convert {
                limits, counter, ..
            }
            | Op::Shift {
                limits, counter, ..
            } => counter.zip(clear_bound(*limits)),
            Op::Slice { .. }
            | Op::Concat { .. }
            | Op::Cmp { .. }
            | Op::CmpConst { .. }
            | Op::Table { .. }
            | Op::Mux2 { .. }
            | Op::MuxN { .. }
            | Op::Priority { .. }
            | Op::Wide { .. } => None,
        })
        .collect()
}

/// `changed` with the bit of each group in `moved` (a group and the OR of its registers'
/// `next ^ q`) set where that is not 0. `maybe_set` holds the bits `changed` may already have,
/// and gains the groups'.
///
/// A group's bit is added where `changed` cannot have it (a `lea`) and ORed where it may; a
/// `cmov` on the group's word keeps it: three instructions a group.
fn add_changed_groups(
    e: &mut Emitter,
    mut changed: Value,
    maybe_set: &mut u64,
    moved: Vec<(u64, Value)>,
) -> Value {
    for (group, m) in moved {
        let with = if *maybe_set == 0 {
            // No bit yet: `changed` is 0.
            e.konst(group as i64)
        } else if *maybe_set & group == 0 {
            e.b.ins().iadd_imm_s(changed, group as i64)
        } else {
            e.b.ins().bor_imm_s(changed, group as i64)
        };
        *maybe_set |= group;
        changed = e.b.ins().select(m, with, changed);
    }
    changed
}

/// ORs `diff` into `group`'s entry of `moved`.
fn note_move(e: &mut Emitter, moved: &mut Vec<(u64, Value)>, group: u64, diff: Value) {
    match moved.iter_mut().find(|(g, _)| *g == group) {
        Some((_, m)) => *m = e.b.ins().bor(*m, diff),
        None => moved.push((group, diff)),
    }
}

/// The clock edge of registers that read one another in a loop: every next state first, then
/// every store. Returns the source groups that changed.
fn clock_two_phase(e: &mut Emitter, p: &Program) -> Value {
    let mut moved = Vec::new();
    let mut next = Vec::with_capacity(p.regs.len());
    for r in &p.regs {
        let q = e.get(r.q);
        let d = e.get(r.d);
        let n = match r.en {
            Some(en) => {
                let en = e.get(en);
                e.b.ins().select(en, d, q)
            }
            None => d,
        };
        let diff = e.b.ins().bxor(n, q);
        note_move(e, &mut moved, r.group, diff);
        next.push(n);
    }
    let zero = e.konst(0);
    let changed = add_changed_groups(e, zero, &mut 0, moved);
    for (r, n) in p.regs.iter().zip(next) {
        e.set(r.q, n);
    }
    changed
}

/// Per signal, whether it is a register that holds 1 once enough valid rows have run in a row,
/// and keeps holding it while they go on: a register whose input is `in_valid` or another such
/// register (whatever its enable, it then takes or keeps a 1). These are the stages' valid bits.
fn steady_registers(p: &Program) -> Vec<bool> {
    let mut steady = vec![false; p.signals];
    let one = |steady: &[bool], s: u32| s == p.in_valid || steady[s as usize];
    loop {
        let mut grew = false;
        for r in &p.regs {
            if !steady[r.q as usize] && one(&steady, r.d) {
                steady[r.q as usize] = true;
                grew = true;
            }
        }
        if !grew {
            return steady;
        }
    }
}

/// Whether `r` and `s`, clocked one after the other, copy two adjacent words to two adjacent
/// words apart from them: then one vector load and store do both. (Clocked in order, `s` does
/// not read `r`'s output; the words apart, loading both before storing either changes nothing.)
fn copies_as_pair(r: &RegOp, s: &RegOp) -> bool {
    let step = |a: u32, b: u32| b as i64 - a as i64;
    let (d, q) = (r.d.min(s.d), r.q.min(s.q));
    step(r.q, s.q).abs() == 1 && step(r.d, s.d) == step(r.q, s.q) && (d + 1 < q || q + 1 < d)
}

/// The clock edge in the program's order, in which each register is written after every
/// register that reads it has read; each run of registers sharing an enable is loaded only
/// when the enable is high. Returns the source groups that changed; unless `exact` (inside the
/// loop over valid rows, where a row follows), without the bit of the registers no logic reads
/// ([`UNREAD_GROUP`]), and with `in_valid` known high. With `steady` (see [`steady_registers`]),
/// the registers it marks are known to hold 1 and stay so: they are left as they are, and an
/// enable among them is known high.
fn clock_in_order(e: &mut Emitter, p: &Program, exact: bool, steady: Option<&[bool]>) -> Value {
    let holds_one = |s: u32| steady.is_some_and(|steady| steady[s as usize]);
    // Accumulated in a variable, so that each run's bits are ORed in where they are made
    // rather than all kept alive to the end.
    let changed = e.b.declare_var(I64);
    let zero = e.konst(0);
    e.b.def_var(changed, zero);
    // The group bits `changed` may have so far.
    let mut maybe_set = 0;
    for run in p.regs.chunk_by(|a, b| a.en == b.en) {
        let run: Vec<RegOp> = run.iter().filter(|r| !holds_one(r.q)).copied().collect();
        if run.is_empty() {
            continue;
        }
        // A value loaded for an earlier run is reloaded rather than kept alive (and spilled)
        // across the runs between.
        e.forget();
        let enable = run[0]
            .en
            .filter(|&en| (exact || en != p.in_valid) && !holds_one(en));
        let join = enable.map(|en| {
            let en = e.get(en);
            let (load, join) = (e.b.create_block(), e.b.create_block());
            e.b.ins().brif(en, load, &[], join, &[]);
            e.b.switch_to_block(load);
            join
        });
        let mut moved = Vec::new();
        // Per group, the XOR of pairs loaded together, two words a vector.
        let mut moved_pairs = Vec::new();
        let diffs = |r: &RegOp| exact || r.group != UNREAD_GROUP;
        let mut k = 0;
        while k < run.len() {
            let r = &run[k];
            let pair = run.get(k + 1).filter(|s| {
                copies_as_pair(r, s) && diffs(r) == diffs(s) && (!diffs(r) || r.group == s.group)
            });
            if let Some(s) = pair {
                let (d, q) = (r.d.min(s.d), r.q.min(s.q));
                let x = e.pair(d);
                if diffs(r) {
                    let old = e.pair(q);
                    let diff = e.b.ins().bxor(old, x);
                    note_move(e, &mut moved_pairs, r.group, diff);
                }
                e.set_pair(q, x);
                k += 2;
                continue;
            }
            let d = e.get(r.d);
            if diffs(r) {
                // `q ^ d`, not `d ^ q`: the old value dies here, `d` is stored.
                let q = e.get(r.q);
                let diff = e.b.ins().bxor(q, d);
                note_move(e, &mut moved, r.group, diff);
            }
            e.set(r.q, d);
            k += 1;
        }
        for (group, pairs) in moved_pairs {
            let diff = e.either(pairs);
            note_move(e, &mut moved, group, diff);
        }
        if moved.is_empty() {
            continue_join(e, join);
            continue;
        }
        let so_far = e.b.use_var(changed);
        let so_far = add_changed_groups(e, so_far, &mut maybe_set, moved);
        e.b.def_var(changed, so_far);
        continue_join(e, join);
    }
    e.b.use_var(changed)
}

/// Ends a run of registers loaded under their enable at its join block, past which nothing
/// the run loaded is known.
fn continue_join(e: &mut Emitter, join: Option<cranelift_codegen::ir::Block>) {
    if let Some(join) = join {
        e.b.ins().jump(join, &[]);
        e.b.switch_to_block(join);
        e.forget();
    }
}

/// Per signal, whether the code stores its value: every signal but the outputs of ops that
/// only later ops of their own segment read, which take the value from a register. Those are
/// stored too with `every_value` (a traced run copies every signal out).
fn stored_signals(p: &Program, every_value: bool) -> Vec<bool> {
    let mut stored = vec![true; p.signals];
    if every_value {
        return stored;
    }
    let mut segment_of = vec![usize::MAX; p.signals];
    for (k, seg) in p.segments.iter().enumerate() {
        for op in &p.ops[seg.ops.clone()] {
            segment_of[op.output() as usize] = k;
            stored[op.output() as usize] = false;
        }
    }
    let mut read_elsewhere = |s: u32| stored[s as usize] = true;
    for (k, seg) in p.segments.iter().enumerate() {
        for op in &p.ops[seg.ops.clone()] {
            for s in op.reads(&p.args) {
                if segment_of[s as usize] != k {
                    read_elsewhere(s);
                }
            }
        }
    }
    // The clock, the cycle loop (results, valid bits, counted signals) and the ops a skipped
    // stretch of bubbles evaluates read the array.
    for r in &p.regs {
        for s in std::iter::once(r.d).chain(r.en) {
            read_elsewhere(s);
        }
    }
    for &s in p.outputs.iter().chain(&p.counted) {
        read_elsewhere(s);
    }
    read_elsewhere(p.out_valid);
    for &(_, o) in p.bubble.iter().flatten() {
        for s in p.ops[o].reads(&p.args) {
            read_elsewhere(s);
        }
    }
    stored
}

/// Flags for the code generator: the IR kept in the order it is built, not verified.
fn isa() -> Option<cranelift_codegen::isa::OwnedTargetIsa> {
    let mut flags = settings::builder();
    // This file already keeps values in registers where it pays and folds what it can. The
    // optimiser's rewriting moves pure arithmetic down to its last use, which keeps hundreds
    // of loaded values alive across a cycle and spills them: shade_blinn 2,442 instructions a
    // cycle at "speed" against 2,286 here, Fig. 2 259 both (callgrind, 2026-12-21).
    flags.set("opt_level", "none").ok()?;
    // The IR is built by this file alone and checked by the tests against the reference
    // simulator; verifying it on every compile took a third of the compile time.
    flags.set("enable_verifier", "false").ok()?;
    flags.set("use_colocated_libcalls", "false").ok()?;
    flags.set("is_pic", "false").ok()?;
    let builder = cranelift_native::builder().ok()?;
    builder.finish(settings::Flags::new(flags)).ok()
}

/// What the emitters of the loop's parts share: the program and its layout, which signals are
/// stored, the value array and the control words, and the loop's variables.
#[derive(Clone, Copy)]
struct Cx<'a> {
    p: &'a Program,
    layout: Layout,
    /// The constant signals' codes.
    constants: &'a HashMap<u32, u64>,
    stored: &'a [bool],
    call_conv: cranelift_codegen::isa::CallConv,
    v: Value,
    ctl: Value,
    changed: Variable,
    time: Variable,
    at: Variable,
    pending: Variable,
    produced: Variable,
}

/// Loads control word `f`.
fn field(b: &mut FunctionBuilder, ctl: Value, f: usize) -> Value {
    b.ins()
        .load(I64, MemFlagsData::trusted(), ctl, (8 * f) as i32)
}

/// Applies the row at `at`: each port's code masked and stored, the inputs' group changed where
/// one differs; with `pending`, one more row pending.
fn emit_apply(b: &mut FunctionBuilder, cx: &Cx, pending: bool) {
    let Cx {
        p,
        v,
        stored,
        call_conv,
        ctl,
        changed: changed_var,
        at: at_var,
        pending: pending_var,
        constants,
        ..
    } = *cx;
    let field = |b: &mut FunctionBuilder, f: usize| field(b, ctl, f);
    let width = p.inputs.len() as i64;
    // The fast clock enters here too, past the loop's head.
    let at = b.use_var(at_var);
    let mut e = Emitter::new(b, v, constants, stored, call_conv);
    let row = times(e.b, at, 8 * width);
    let codes = field(e.b, Ctl::CODES);
    let row = e.b.ins().iadd(codes, row);
    let mut diff: Option<Value> = None;
    // Two ports a vector where their signals are adjacent words.
    let mut pairs = None;
    let mut port = 0;
    while port < p.inputs.len() {
        let (signal, mask) = p.inputs[port];
        if let Some(&(next, next_mask)) = p.inputs.get(port + 1) {
            if next == signal + 1 {
                let flags = MemFlagsData::new().with_notrap();
                let code = e.b.ins().load(types::I64X2, flags, row, (8 * port) as i32);
                let bytes: Vec<u8> = [mask, next_mask]
                    .iter()
                    .flat_map(|m| m.to_le_bytes())
                    .collect();
                let masks = e.b.func.dfg.constants.insert(bytes.into());
                let masks = e.b.ins().vconst(types::I64X2, masks);
                let code = e.b.ins().band(code, masks);
                let old = e.pair(signal);
                let d = e.b.ins().bxor(old, code);
                pairs = Some(match pairs {
                    Some(pairs) => e.b.ins().bor(pairs, d),
                    None => d,
                });
                e.set_pair(signal, code);
                port += 2;
                continue;
            }
        }
        let code =
            e.b.ins()
                .load(I64, Emitter::flags(), row, (8 * port) as i32);
        let code = e.b.ins().band_imm_s(code, mask as i64);
        let old = e.word(signal as usize);
        let d = e.b.ins().bxor(old, code);
        diff = Some(match diff {
            Some(diff) => e.b.ins().bor(diff, d),
            None => d,
        });
        e.set_word(signal as usize, code);
        port += 1;
    }
    let moved = match (diff, pairs) {
        (None, None) => None,
        // Vectors alone: whether any lane differs, in one test of the vector.
        (None, Some(pairs)) => Some(e.b.ins().vany_true(pairs)),
        (Some(diff), pairs) => {
            let diff = match pairs {
                Some(pairs) => {
                    let d = e.either(pairs);
                    e.b.ins().bor(diff, d)
                }
                None => diff,
            };
            Some(e.b.ins().icmp_imm_s(IntCC::NotEqual, diff, 0))
        }
    };
    if let Some(moved) = moved {
        let moved = e.b.ins().uextend(I64, moved);
        let changed = e.b.use_var(changed_var);
        let changed = e.b.ins().bor(changed, moved);
        e.b.def_var(changed_var, changed);
    }
    if pending {
        let pending = e.b.use_var(pending_var);
        let pending = e.b.ins().iadd_imm_s(pending, 1);
        e.b.def_var(pending_var, pending);
    }
}

/// Settles: every segment whose sources changed (every one where the control word `every` is
/// set, unless `every` says it is known clear), with `constants` folded; counts the ops
/// evaluated.
fn emit_settle(
    b: &mut FunctionBuilder,
    cx: &Cx,
    constants: &HashMap<u32, u64>,
    owned: &mut Owned,
    every: bool,
) {
    let Cx {
        p,
        layout,
        v,
        stored,
        call_conv,
        ctl,
        changed: changed_var,
        time: time_var,
        ..
    } = *cx;
    let field = |b: &mut FunctionBuilder, f: usize| field(b, ctl, f);
    let (changed, time) = (b.use_var(changed_var), b.use_var(time_var));
    // With `every`, every group counts as changed.
    let changed = if every {
        let every = field(b, Ctl::EVERY);
        b.ins().bor(changed, every)
    } else {
        changed
    };
    // With many segments, kept in memory and loaded by each segment's test: held in a
    // register across them, it was spilled and reloaded two or three times a segment.
    let in_memory = p.segments.len() >= STALE_IN_MEMORY;
    if in_memory {
        b.ins().store(
            MemFlagsData::trusted(),
            changed,
            v,
            (8 * layout.stale) as i32,
        );
    }
    let mut count = b.ins().iconst(I64, 0);
    // The count while it is a constant (before the first segment that may be skipped).
    let mut counted = Some(0);
    for seg in &p.segments {
        if seg.sources == 0 && !every {
            continue;
        }
        let body = b.create_block();
        let next = b.create_block();
        let after = b.append_block_param(next, I64);
        // A segment of no source (constants only) is evaluated only with `every`.
        let stale = if seg.sources == 0 {
            field(b, Ctl::EVERY)
        } else {
            let changed = if in_memory {
                b.ins()
                    .load(I64, MemFlagsData::trusted(), v, (8 * layout.stale) as i32)
            } else {
                changed
            };
            b.ins().band_imm_s(changed, seg.sources as i64)
        };
        b.ins().brif(stale, body, &[], next, &[count.into()]);
        b.switch_to_block(body);
        let mut e = Emitter::new(b, v, constants, stored, call_conv);
        for op in &p.ops[seg.ops.clone()] {
            emit_op(&mut e, p, &layout, op, time, owned);
        }
        let n = match counted.take() {
            Some(k) => b.ins().iconst(I64, (k + seg.ops.len()) as i64),
            None => b.ins().iadd_imm_s(count, seg.ops.len() as i64),
        };
        b.ins().jump(next, &[n.into()]);
        b.switch_to_block(next);
        count = after;
    }
    let mut e = Emitter::new(b, v, constants, stored, call_conv);
    let total = e.word(layout.ops_evaluated);
    let total = e.b.ins().iadd(total, count);
    e.set_word(layout.ops_evaluated, total);
}

/// Writes the row's result: its cycle and output codes, one more produced; with `pending`, one
/// fewer pending.
fn emit_record(b: &mut FunctionBuilder, cx: &Cx, pending: bool) {
    let Cx {
        p,
        v,
        ctl,
        time: time_var,
        pending: pending_var,
        produced: produced_var,
        ..
    } = *cx;
    let field = |b: &mut FunctionBuilder, f: usize| field(b, ctl, f);
    if pending {
        let pending = b.use_var(pending_var);
        let pending = b.ins().iadd_imm_s(pending, -1);
        b.def_var(pending_var, pending);
    }
    let produced = b.use_var(produced_var);
    let at_cycle = b.ins().ishl_imm_s(produced, 3);
    let out_cycles = field(b, Ctl::OUT_CYCLES);
    let at_cycle = b.ins().iadd(out_cycles, at_cycle);
    let cycle = b.use_var(time_var);
    let cycle = b.ins().iadd_imm_s(cycle, -1);
    b.ins().store(MemFlagsData::trusted(), cycle, at_cycle, 0);
    let at_codes = times(b, produced, 8 * p.outputs.len() as i64);
    let out_codes = field(b, Ctl::OUT_CODES);
    let at_codes = b.ins().iadd(out_codes, at_codes);
    for (j, &o) in p.outputs.iter().enumerate() {
        let x = b
            .ins()
            .load(I64, MemFlagsData::trusted(), v, (8 * o as usize) as i32);
        b.ins()
            .store(MemFlagsData::trusted(), x, at_codes, (8 * j) as i32);
    }
    let produced = b.ins().iadd_imm_s(produced, 1);
    b.def_var(produced_var, produced);
}

/// The loop over valid rows with the stages' valid bits (`steady`) all high: entered at
/// `check`, which goes on to the general loop's `apply` where one is low; the run's last row
/// leaves for the exact clock at `clock`.
fn emit_steady_loop(
    b: &mut FunctionBuilder,
    cx: &Cx,
    steady: &[bool],
    [check, apply, clock]: [Block; 3],
    owned: &mut Owned,
) {
    let Cx { p, v, ctl, .. } = *cx;
    let high = || (0..p.signals as u32).filter(|&s| steady[s as usize]);
    let steady_apply = b.create_block();
    b.switch_to_block(check);
    let mut all = None;
    for s in high() {
        let x = b
            .ins()
            .load(I64, MemFlagsData::trusted(), v, (8 * s as usize) as i32);
        all = Some(match all {
            Some(all) => b.ins().band(all, x),
            None => x,
        });
    }
    let all = all.expect("a steady register");
    let all = b.ins().icmp_imm_s(IntCC::NotEqual, all, 0);
    // Not when every segment is to be evaluated (no skipping): the copy tests no `every`.
    let every = field(b, ctl, Ctl::EVERY);
    let skipping = b.ins().icmp_imm_s(IntCC::Equal, every, 0);
    let enter = b.ins().band(all, skipping);
    b.ins().brif(enter, steady_apply, &[], apply, &[]);

    b.switch_to_block(steady_apply);
    let mut known = cx.constants.clone();
    known.extend(high().chain([p.in_valid]).map(|s| (s, 1)));
    // With `out_valid` known high, each row's result comes out as the next goes in.
    let out_every_cycle = known.get(&p.out_valid) == Some(&1);
    emit_apply(b, cx, !out_every_cycle);
    emit_settle(b, cx, &known, owned, false);
    emit_result(b, cx, out_every_cycle);
    emit_next_row(b, cx, Some(steady), clock, steady_apply);
}

/// The row's result, where `out_valid` shows one (a valid row was applied this cycle, so one is
/// pending); every cycle with `out_valid_high`, where the count of rows pending stays (the row
/// applied is not counted either). Goes on in a block of its own.
fn emit_result(b: &mut FunctionBuilder, cx: &Cx, out_valid_high: bool) {
    let next = b.create_block();
    if out_valid_high {
        emit_record(b, cx, false);
    } else {
        let record = b.create_block();
        let out_valid = (8 * cx.p.out_valid as usize) as i32;
        let ov = b.ins().load(I64, MemFlagsData::trusted(), cx.v, out_valid);
        b.ins().brif(ov, record, &[], next, &[]);
        b.switch_to_block(record);
        emit_record(b, cx, true);
    }
    b.ins().jump(next, &[]);
    b.switch_to_block(next);
}

/// Where a row follows, the loop goes on at `then` after a fast clock (with `steady`, see
/// [`clock_in_order`]): the clock need not tell whether registers no logic reads changed (no
/// segment depends on them), and the next row's `in_valid` is already high. The last row's
/// clock is the exact one, at `clock`.
fn emit_next_row(
    b: &mut FunctionBuilder,
    cx: &Cx,
    steady: Option<&[bool]>,
    clock: Block,
    then: Block,
) {
    let fast_clock = b.create_block();
    let next = b.use_var(cx.at);
    let next = b.ins().iadd_imm_s(next, 1);
    let rows = field(b, cx.ctl, Ctl::ROWS);
    let ends = b.ins().icmp(IntCC::UnsignedGreaterThanOrEqual, next, rows);
    b.ins().brif(ends, clock, &[], fast_clock, &[]);
    b.switch_to_block(fast_clock);
    let mut e = Emitter::new(b, cx.v, cx.constants, cx.stored, cx.call_conv);
    let changed = clock_in_order(&mut e, cx.p, false, steady);
    b.def_var(cx.changed, changed);
    b.def_var(cx.at, next);
    let time = b.use_var(cx.time);
    let time = b.ins().iadd_imm_s(time, 1);
    b.def_var(cx.time, time);
    b.ins().jump(then, &[]);
}

impl Native {
    /// Compiles a program, or `None` where Cranelift has no backend for this host; with
    /// `every_value` for traced runs, which read every signal's value every cycle.
    pub fn new(p: &Program, every_value: bool) -> Option<Native> {
        let start = Instant::now();
        let stored = stored_signals(p, every_value);
        let layout = Layout::new(p);
        let mut module = JITModule::new(JITBuilder::with_isa(isa()?, default_libcall_names()));
        let call_conv = module.isa().default_call_conv();
        let mut ctx = module.make_context();
        let mut fctx = FunctionBuilderContext::new();
        let mut owned = Owned::default();
        let constants: HashMap<u32, u64> = p.consts.iter().copied().collect();

        // step(values, ctl, mode) -> changed
        let mut sig = module.make_signature();
        sig.params.extend([AbiParam::new(I64); 3]);
        sig.returns.push(AbiParam::new(I64));
        let step_id = module.declare_function("step", Linkage::Local, &sig).ok()?;
        ctx.func.signature = sig;
        ctx.func.name = UserFuncName::user(0, step_id.as_u32());
        {
            let mut b = FunctionBuilder::new(&mut ctx.func, &mut fctx);
            let entry = b.create_block();
            b.append_block_params_for_function_params(entry);
            b.switch_to_block(entry);
            let (v, ctl, mode) = {
                let ps = b.block_params(entry);
                (ps[0], ps[1], ps[2])
            };
            let field = |b: &mut FunctionBuilder, f: usize| field(b, ctl, f);
            let vars = [(); 5].map(|()| b.declare_var(I64));
            let [changed_var, time_var, at_var, pending_var, produced_var] = vars;
            let cx = Cx {
                p,
                layout,
                constants: &constants,
                stored: &stored,
                call_conv,
                v,
                ctl,
                changed: changed_var,
                time: time_var,
                at: at_var,
                pending: pending_var,
                produced: produced_var,
            };
            for (var, f) in [
                (changed_var, Ctl::CHANGED),
                (time_var, Ctl::TIME),
                (at_var, Ctl::AT),
                (pending_var, Ctl::PENDING),
                (produced_var, Ctl::PRODUCED),
            ] {
                let x = field(&mut b, f);
                b.def_var(var, x);
            }
            // The loop's invariants (the rows, where results go, `every`) are loaded where they
            // are used: held across the loop, they were spilled and stored back every cycle.
            let (not_clock, clock_blk) = (b.create_block(), b.create_block());
            let (loop_head, settle_blk) = (b.create_block(), b.create_block());
            let exit_blk = b.create_block();
            let is_clock = b.ins().icmp_imm_s(IntCC::Equal, mode, MODE_CLOCK as i64);
            b.ins().brif(is_clock, clock_blk, &[], not_clock, &[]);
            b.switch_to_block(not_clock);
            let is_settle = b.ins().icmp_imm_s(IntCC::Equal, mode, MODE_SETTLE as i64);
            b.ins().brif(is_settle, settle_blk, &[], loop_head, &[]);

            // The loop over valid rows: apply the row, settle, take the result, clock.
            b.switch_to_block(loop_head);
            let (first, apply) = (b.create_block(), b.create_block());
            let at = b.use_var(at_var);
            let rows = field(&mut b, Ctl::ROWS);
            let done = b.ins().icmp(IntCC::UnsignedGreaterThanOrEqual, at, rows);
            b.ins().brif(done, exit_blk, &[], first, &[]);
            // Once the stages' valid bits are all high (see `steady_registers`), a second copy
            // of the loop runs with them known: no enable among them tested, none of them
            // clocked. Untraced code only: a traced run's time goes to the waveform.
            let steady = steady_registers(p);
            let steady_check =
                (!every_value && !p.two_phase && steady.contains(&true)).then(|| b.create_block());
            let enter = steady_check.unwrap_or(apply);
            // The run's first row raises `in_valid`, which then stays high.
            b.switch_to_block(first);
            {
                let in_valid = (8 * p.in_valid as usize) as i32;
                let old = b.ins().load(I64, Emitter::flags(), v, in_valid);
                let one = b.ins().iconst(I64, 1);
                b.ins().store(Emitter::flags(), one, v, in_valid);
                // `in_valid` is one of the inputs (group bit 0): it moved where it was 0.
                const _: () = assert!(INPUT_GROUP == 1);
                let moved = b.ins().bxor_imm_s(old, 1);
                let changed = b.use_var(changed_var);
                let changed = b.ins().bor(changed, moved);
                b.def_var(changed_var, changed);
                b.ins().jump(enter, &[]);
            }
            b.switch_to_block(apply);
            emit_apply(&mut b, &cx, true);
            b.ins().jump(settle_blk, &[]);

            // Settle: every stale segment.
            b.switch_to_block(settle_blk);
            emit_settle(&mut b, &cx, &constants, &mut owned, true);
            let (settled, take) = (b.create_block(), b.create_block());
            let is_settle = b.ins().icmp_imm_s(IntCC::Equal, mode, MODE_SETTLE as i64);
            b.ins().brif(is_settle, settled, &[], take, &[]);
            b.switch_to_block(settled);
            let zero = b.ins().iconst(I64, 0);
            b.ins().return_(&[zero]);

            // Traced, the settled values are copied out, 16 bytes a load (the signals are the
            // array's first words). Only code that stores every value is traced.
            b.switch_to_block(take);
            let copied = b.create_block();
            if every_value {
                let copy = b.create_block();
                let trace = field(&mut b, Ctl::TRACE);
                b.ins().brif(trace, copy, &[], copied, &[]);
                b.switch_to_block(copy);
                let at = b.use_var(at_var);
                let from = field(&mut b, Ctl::TRACE_FROM);
                let k = b.ins().isub(at, from);
                let offset = times(&mut b, k, 8 * p.signals as i64);
                let to = b.ins().iadd(trace, offset);
                // Not trapping, but 8-byte aligned only.
                let flags = MemFlagsData::new().with_notrap();
                for w in (0..p.signals).step_by(2) {
                    let at = (8 * w) as i32;
                    if w + 1 < p.signals {
                        let pair = b.ins().load(types::I64X2, flags, v, at);
                        b.ins().store(flags, pair, to, at);
                    } else {
                        let word = b.ins().load(I64, flags, v, at);
                        b.ins().store(flags, word, to, at);
                    }
                }
            }
            b.ins().jump(copied, &[]);

            // The row's result, where `out_valid` shows one (a valid row was applied this
            // cycle, so one is pending).
            b.switch_to_block(copied);
            emit_result(&mut b, &cx, false);
            if p.two_phase {
                // Registers that read one another in a loop: one clock, the exact one.
                b.ins().jump(clock_blk, &[]);
            } else {
                emit_next_row(&mut b, &cx, None, clock_blk, enter);
            }
            if let Some(check) = steady_check {
                emit_steady_loop(&mut b, &cx, &steady, [check, apply, clock_blk], &mut owned);
            }

            // The clock edge.
            b.switch_to_block(clock_blk);
            let mut e = Emitter::new(&mut b, v, &constants, &stored, call_conv);
            let changed = if p.two_phase {
                clock_two_phase(&mut e, p)
            } else {
                clock_in_order(&mut e, p, true, None)
            };
            let (clocked, again) = (b.create_block(), b.create_block());
            let is_clock = b.ins().icmp_imm_s(IntCC::Equal, mode, MODE_CLOCK as i64);
            b.ins().brif(is_clock, clocked, &[], again, &[]);
            b.switch_to_block(clocked);
            b.ins().return_(&[changed]);
            b.switch_to_block(again);
            b.def_var(changed_var, changed);
            let at = b.use_var(at_var);
            let at = b.ins().iadd_imm_s(at, 1);
            b.def_var(at_var, at);
            let time = b.use_var(time_var);
            let time = b.ins().iadd_imm_s(time, 1);
            b.def_var(time_var, time);
            b.ins().jump(loop_head, &[]);

            // Out of the loop: hand the state back.
            b.switch_to_block(exit_blk);
            for (var, f) in [
                (changed_var, Ctl::CHANGED),
                (time_var, Ctl::TIME),
                (at_var, Ctl::AT),
                (pending_var, Ctl::PENDING),
                (produced_var, Ctl::PRODUCED),
            ] {
                let x = b.use_var(var);
                b.ins()
                    .store(MemFlagsData::trusted(), x, ctl, (8 * f) as i32);
            }
            let zero = b.ins().iconst(I64, 0);
            b.ins().return_(&[zero]);
            b.seal_all_blocks();
            b.finalize(module.target_config());
        }
        module.define_function(step_id, &mut ctx).ok()?;

        module.clear_context(&mut ctx);
        module.finalize_definitions().ok()?;
        // SAFETY: the function was compiled with this signature.
        let step = unsafe {
            std::mem::transmute::<*const u8, StepFn>(module.get_finalized_function(step_id))
        };
        Some(Native {
            step,
            layout,
            every_value,
            compile_ms: start.elapsed().as_secs_f64() * 1e3,
            clear_bounds: clear_bounds(p),
            _tables: owned.tables,
            _wides: owned.wides,
            _code: Code(Some(module)),
        })
    }

    /// Time the compilation took, milliseconds.
    pub fn compile_ms(&self) -> f64 {
        self.compile_ms
    }
}

/// The value array of one stream.
struct State<'n> {
    v: Vec<u64>,
    n: &'n Native,
}

impl State<'_> {
    fn new<'n>(p: &Program, n: &'n Native) -> State<'n> {
        let mut s = State {
            v: vec![0; n.layout.len],
            n,
        };
        for &(signal, code) in p.consts.iter().chain(&p.resets) {
            s.v[signal as usize] = code;
        }
        s.match_bounds();
        s.settle(u64::MAX, 0, true);
        s
    }

    /// Sets the limited ops' bound words to match their held flags (see [`Layout`]).
    fn match_bounds(&mut self) {
        let l = self.n.layout;
        for &(c, clear) in &self.n.clear_bounds {
            let held = self.v[l.counter(c).0];
            self.v[l.bound(c)] = if held == 0 { clear } else { 0 };
        }
    }

    /// Evaluates the segments whose sources meet `changed` (all of them with `all`), at time
    /// `time`.
    #[inline(always)]
    fn settle(&mut self, changed: u64, time: u64, all: bool) {
        let mut ctl = Ctl {
            changed,
            time,
            every: Ctl::every_of(all),
            ..Ctl::default()
        };
        // SAFETY: the array has the layout the code was compiled for; this entry reads only
        // `changed`, `time` and `every`.
        unsafe { (self.n.step)(self.v.as_mut_ptr(), &mut ctl, MODE_SETTLE) };
    }

    /// The clock edge; returns the source groups whose registers changed.
    #[inline(always)]
    fn clock(&mut self) -> u64 {
        let mut ctl = Ctl::default();
        // SAFETY: as above; this entry reads nothing of `ctl`.
        unsafe { (self.n.step)(self.v.as_mut_ptr(), &mut ctl, MODE_CLOCK) }
    }

    fn ops_evaluated(&self) -> u64 {
        self.v[self.n.layout.ops_evaluated]
    }

    /// Misfit counts at time `time`, as if the run ended there.
    fn misfits_at(&self, p: &Program, time: u64) -> Vec<crate::sim::MisfitCounts> {
        let l = self.n.layout;
        p.misfit_counts((0..l.counters as u32).map(|c| {
            let (held, total, since) = l.counter(c);
            self.v[total] + self.v[held] * (time - self.v[since])
        }))
    }
}

/// Cycles a traced run of valid rows steps before their values go to the trace.
const TRACE_ROWS: usize = 16;

/// How many of `valid`'s first rows are valid (up to its first bubble): eight a compare
/// (a row at a time, this was 4 % of a batch stream's instructions on Fig. 2).
fn valid_run(valid: &[bool]) -> usize {
    const ALL_VALID: u64 = u64::from_ne_bytes([1; 8]);
    let (eights, _) = valid.as_chunks::<8>();
    let whole = eights
        .iter()
        .position(|eight| u64::from_ne_bytes(eight.map(u8::from)) != ALL_VALID)
        .unwrap_or(eights.len());
    let from = 8 * whole;
    from + valid[from..]
        .iter()
        .position(|&v| !v)
        .unwrap_or(valid.len() - from)
}

/// Cycles between checks for an interrupt.
const CHECK_EVERY: u64 = 1 << 16;

/// Runs one stream natively, optionally traced; the same run as the lane engine's.
pub fn run(
    p: &Program,
    n: &Native,
    rows: Rows<'_>,
    mut trace: Option<&mut dyn Trace>,
    progress: Option<&indicatif::ProgressBar>,
    options: Options,
) -> Result<Run> {
    if trace.is_some() && !n.every_value {
        return Err(Error::new(
            "internal: a traced run needs the native code that stores every value",
        ));
    }
    let width = p.inputs.len();
    let outputs = p.outputs.len();
    // The rows in hand: the whole stream, or the feed's current chunk starting at row `base`.
    let mut own = Stream::default();
    let (mut chunk, mut feed): (&Stream, Option<&mut dyn Feed>) = match rows {
        Rows::Whole(stream) => (stream, None),
        Rows::Fed(feed) => (&own, Some(feed)),
    };
    let mut more = feed.is_some();
    let mut base = 0usize;
    let capacity = if feed.is_some() { 0 } else { chunk.rows() };
    let mut out_cycles = Vec::with_capacity(capacity);
    let mut out_codes = Vec::with_capacity(capacity * outputs);
    // Results handed to the feed so far.
    let mut delivered = 0u64;
    let mut s = State::new(p, n);
    let skip_stretches =
        options.skip_stretches && trace.is_none() && p.bubble.is_some() && p.counted.is_empty();
    let mut counts = vec![0u64; p.counted.len()];
    let mut pending = 0u64;
    let mut idle_after_last = 0u64;
    let mut changed = u64::MAX;
    let mut cycle = 0u64;
    let mut stepped = 0u64;
    let (in_valid, out_valid) = (p.in_valid as usize, p.out_valid as usize);
    // Counting nothing, runs of valid rows are stepped inside the native code; traced, a run
    // copies each cycle's values to `trace_rows`, handed to the trace after it.
    let fast = p.counted.is_empty();
    let traced = trace.is_some();
    let mut trace_rows = vec![0u64; if traced { TRACE_ROWS * p.signals } else { 0 }];
    let end = loop {
        let row = cycle as usize;
        if more && row >= base + chunk.rows() {
            if let Some(f) = feed.as_deref_mut() {
                if let Err(e) = f.take_results(&out_cycles, &out_codes) {
                    break Err(e);
                }
                delivered += out_cycles.len() as u64;
                out_cycles.clear();
                out_codes.clear();
                base += chunk.rows();
                own.codes.clear();
                own.valid.clear();
                match f.next_chunk(&mut own) {
                    Ok(true) => {}
                    Ok(false) => more = false,
                    Err(e) => break Err(e),
                }
                chunk = &own;
                continue;
            }
        }
        let at = row.wrapping_sub(base);
        if skip_stretches
            && changed & !INPUT_GROUP == 0
            && s.v[in_valid] == 0
            && s.v[out_valid] == 0
        {
            let k = chunk
                .valid
                .get(at..)
                .unwrap_or(&[])
                .iter()
                .take_while(|&&v| !v)
                .count() as u64;
            if k > 0 {
                skip_stretch(p, &mut s, chunk, at, cycle, k);
                cycle += k;
                changed |= INPUT_GROUP;
                continue;
            }
        }
        if fast && at < chunk.rows() && chunk.valid[at] {
            // A run of valid rows, stepped inside the native code (up to the next interrupt
            // check): no bubble row, so no stretch to skip, and a result always has its row.
            let end = (at as u64 + CHECK_EVERY - cycle % CHECK_EVERY).min(chunk.rows() as u64);
            let end = if traced {
                end.min((at + TRACE_ROWS) as u64)
            } else {
                end
            };
            // The valid rows up to the first bubble.
            let end = at as u64 + valid_run(&chunk.valid[at..end as usize]) as u64;
            let room = (end - at as u64) as usize;
            out_cycles.reserve(room);
            out_codes.reserve(room * outputs);
            let mut ctl = Ctl {
                codes: chunk.codes.as_ptr() as u64,
                rows: end,
                at: at as u64,
                time: cycle + 1,
                changed,
                pending,
                every: Ctl::every_of(!options.skip_stages),
                out_cycles: out_cycles.spare_capacity_mut().as_mut_ptr() as u64,
                out_codes: out_codes.spare_capacity_mut().as_mut_ptr() as u64,
                produced: 0,
                trace: if traced {
                    trace_rows.as_mut_ptr() as u64
                } else {
                    0
                },
                trace_from: at as u64,
            };
            // SAFETY: the array has the layout the code was compiled for; `codes` holds `end`
            // rows, every one from `at` on valid; each result takes one word of
            // `out_cycles` and `outputs` of `out_codes`, at most one per row, reserved above;
            // traced, each row's cycle takes `signals` words of `trace_rows`, which holds
            // `TRACE_ROWS` cycles' (at most `TRACE_ROWS` rows are stepped).
            unsafe {
                (n.step)(s.v.as_mut_ptr(), &mut ctl, MODE_RUN);
                out_cycles.set_len(out_cycles.len() + ctl.produced as usize);
                out_codes.set_len(out_codes.len() + ctl.produced as usize * outputs);
            }
            let k = ctl.at - at as u64;
            // The rows end before the next multiple of `CHECK_EVERY`: at most the first is one.
            let first = cycle;
            if let Some(t) = trace.as_deref_mut() {
                t.cycles(first, &trace_rows[..k as usize * p.signals], p.signals)?;
            }
            (changed, pending) = (ctl.changed, ctl.pending);
            stepped += k;
            cycle += k;
            if first.is_multiple_of(CHECK_EVERY) {
                crate::interrupt::check()?;
                if let Some(bar) = progress {
                    bar.set_position(first);
                }
            }
            continue;
        }
        if at < chunk.rows() {
            let mut diff = 0;
            let codes = &chunk.codes[at * width..(at + 1) * width];
            for (&code, &(signal, mask)) in codes.iter().zip(&p.inputs) {
                let code = code & mask;
                let slot = &mut s.v[signal as usize];
                diff |= *slot ^ code;
                *slot = code;
            }
            let valid = chunk.valid[at] as u64;
            diff |= s.v[in_valid] ^ valid;
            s.v[in_valid] = valid;
            pending += valid;
            if diff != 0 {
                changed |= INPUT_GROUP;
            }
        } else if pending == 0 {
            break Ok((cycle, s.misfits_at(p, cycle + 1)));
        } else {
            idle_after_last += 1;
            if idle_after_last > p.drain_limit {
                let delivered = delivered + out_cycles.len() as u64;
                break Err(Error::new(format!(
                    "the pipeline delivered {delivered} results for {} valid inputs: out_valid did not follow in_valid within {} cycles",
                    delivered + pending,
                    p.drain_limit
                ))
                .in_file(p.file.clone()));
            }
            if s.v[in_valid] != 0 {
                s.v[in_valid] = 0;
                changed |= INPUT_GROUP;
            }
        }
        stepped += 1;
        s.settle(changed, cycle + 1, !options.skip_stages);
        for (count, &c) in counts.iter_mut().zip(&p.counted) {
            *count += (s.v[c as usize] != 0) as u64;
        }
        if let Some(t) = trace.as_deref_mut() {
            t.cycle(cycle, &s.v[..p.signals])?;
        }
        if s.v[out_valid] != 0 {
            if pending == 0 {
                break Err(Error::new(format!(
                    "out_valid is 1 at cycle {cycle} with no valid input waiting"
                ))
                .in_file(p.file.clone()));
            }
            pending -= 1;
            out_cycles.push(cycle);
            for &o in &p.outputs {
                out_codes.push(s.v[o as usize]);
            }
        }
        changed = s.clock();
        if cycle.is_multiple_of(CHECK_EVERY) {
            crate::interrupt::check()?;
            if let Some(bar) = progress {
                bar.set_position(cycle);
            }
        }
        cycle += 1;
    };
    let (cycles, misfits) = end?;
    if let Some(f) = feed {
        f.take_results(&out_cycles, &out_codes)?;
        out_cycles.clear();
        out_codes.clear();
    }
    if let Some(t) = trace {
        t.finish(cycles)?;
    }
    Ok(Run {
        cycles,
        stepped,
        ops_evaluated: s.ops_evaluated(),
        counts,
        out_cycles,
        outputs: out_codes,
        misfits,
    })
}

/// Counts `k` bubble cycles from `cycle` without stepping: only the misfit-counting ops on the
/// inputs' side see each row (see [`super::engine`]), evaluated by the lane engine's ops on
/// one lane over the same words.
/// `stream` holds the rows from row `at` on, which is cycle `cycle`.
fn skip_stretch(p: &Program, s: &mut State, stream: &Stream, at: usize, cycle: u64, k: u64) {
    let plan = p.bubble.as_deref().expect("bubble-safe program");
    if plan.is_empty() {
        return;
    }
    let l = s.n.layout;
    let width = p.inputs.len();
    let (front, rest) = s.v.split_at_mut(l.held);
    let (held, rest) = rest.split_at_mut(l.counters);
    let (total, rest) = rest.split_at_mut(l.counters);
    let (since, _) = rest.split_at_mut(l.counters);
    let (values, _) = front[..l.signals].as_chunks_mut::<1>();
    let (held, _) = held.as_chunks_mut::<1>();
    // The lane ops credit each held flag for `dt` steps before setting it; with none they only
    // set it, and a flag that changed ends its stretch here as the native code does.
    let mut no_credit = vec![[0u64; 1]; l.counters];
    for c in cycle..cycle + k {
        let row = at + (c - cycle) as usize;
        for (port, &(signal, mask)) in p.inputs.iter().enumerate() {
            values[signal as usize][0] = stream.codes[row * width + port] & mask;
        }
        let time = c + 1;
        for &(_, o) in plan {
            let op = &p.ops[o];
            let counter = op.counter().map(|c| (c as usize, held[c as usize][0]));
            let mut misfits = MisfitCounters {
                held: &mut *held,
                total: &mut no_credit,
                dt: 0,
            };
            op.eval::<u64, 1>(values, &p.args, &mut misfits);
            if let Some((c, before)) = counter {
                if held[c][0] != before {
                    total[c] += before * (time - since[c]);
                    since[c] = time;
                }
            }
        }
    }
    s.v[l.ops_evaluated] += k * plan.len() as u64;
    s.match_bounds();
}

#[cfg(test)]
mod tests {
    use super::valid_run;

    #[test]
    fn a_valid_run_ends_at_the_first_bubble() {
        for len in 0..40 {
            for bubble in 0..=len {
                // A bubble at `bubble` (none where it is `len`), then rows of either kind.
                let valid: Vec<bool> = (0..len)
                    .map(|i| i != bubble && (i < bubble || i % 3 == 0))
                    .collect();
                assert_eq!(valid_run(&valid), bubble, "{len} rows, bubble at {bubble}");
            }
        }
    }
}
