//! The single-lane engine: the program's ops re-encoded for one lane, so that a cycle is a
//! short loop of small scalar instructions with no lane loops around them.
//!
//! Every value (the signals, a constant 1 for registers without an enable, the misfit
//! counters) lives in one array of 2^16 words addressed by 16-bit slots, so no access needs a
//! bounds check; a netlist with more slots runs on the lane engine with one lane instead. The
//! cycle follows [`super::engine`] step for step (the same skipping, the same misfit credits,
//! the same errors at the same cycles), and the tests hold both to the reference simulator on
//! every signal of every cycle.

use super::op::{Barrel, FitTo, Fits, IntOf, Op, Rescale, Wide};
use super::{Feed, Options, Program, Rows, Run, Stream, INPUT_GROUP};
use crate::component::CmpOp;
use crate::error::{Error, Result};
use crate::format::FitOutcome;
use crate::sim::Trace;

/// A value's index.
type Slot = u16;
/// Every slot the engine has.
const SLOTS: usize = 1 << 16;
/// The value array.
type Values = [u64; SLOTS];

/// A misfit counter's two slots: the held flag and the total.
#[derive(Clone, Copy, Debug)]
struct Counter {
    held: Slot,
    total: Slot,
}

/// One single-lane instruction.
#[derive(Clone, Debug)]
enum Inst {
    Slice {
        a: Slot,
        y: Slot,
        shift: u32,
        mask: u64,
    },
    Concat {
        y: Slot,
        parts: Box<[(Slot, u32)]>,
    },
    Cmp {
        a: Slot,
        b: Slot,
        y: Slot,
        ia: IntOf,
        ib: IntOf,
        sa: u32,
        sb: u32,
        op: CmpOp,
    },
    /// `y = (x − lo <= hi − lo, unsigned) ^ invert` for the aligned integer x: every
    /// comparison with a constant is a range test.
    InRange {
        a: Slot,
        y: Slot,
        ia: IntOf,
        sa: u32,
        lo: i64,
        span: u64,
        invert: u64,
    },
    /// A sum or difference (`negate` is 0 or all ones) that always fits its output.
    AddSub {
        a: Slot,
        b: Slot,
        y: Slot,
        ia: IntOf,
        ib: IntOf,
        sa: u32,
        sb: u32,
        negate: i64,
        rescale: Rescale,
        mask: u64,
    },
    /// The same, clamped or counted.
    AddSubFit {
        a: Slot,
        b: Slot,
        y: Slot,
        ia: IntOf,
        ib: IntOf,
        sa: u32,
        sb: u32,
        negate: i64,
        rescale: Rescale,
        fit_to: FitTo,
        counter: Option<Counter>,
    },
    Mul {
        a: Slot,
        b: Slot,
        y: Slot,
        ia: IntOf,
        ib: IntOf,
        rescale: Rescale,
        mask: u64,
    },
    MulFit {
        a: Slot,
        b: Slot,
        y: Slot,
        ia: IntOf,
        ib: IntOf,
        rescale: Rescale,
        fit_to: FitTo,
        counter: Option<Counter>,
    },
    Convert {
        a: Slot,
        y: Slot,
        ia: IntOf,
        rescale: Rescale,
        mask: u64,
    },
    ConvertFit {
        a: Slot,
        y: Slot,
        ia: IntOf,
        rescale: Rescale,
        fit_to: FitTo,
        counter: Option<Counter>,
    },
    Shift {
        a: Slot,
        k: Slot,
        y: Slot,
        ia: IntOf,
        barrel: Barrel,
        fit_to: FitTo,
        counter: Option<Counter>,
    },
    Table {
        a: Slot,
        y: Slot,
        words: Box<[u64]>,
        counter: Option<Counter>,
    },
    Mux2 {
        sel: Slot,
        a: Slot,
        b: Slot,
        y: Slot,
    },
    MuxN {
        sel: Slot,
        y: Slot,
        inputs: Box<[Slot]>,
        counter: Option<Counter>,
    },
    Priority {
        y: Slot,
        inputs: Box<[Slot]>,
    },
    Wide {
        kind: Box<Wide>,
        inputs: Box<[Slot]>,
        y: Slot,
        counter: Option<Counter>,
    },
}

/// A segment's instructions and sources.
#[derive(Clone, Debug)]
struct Segment {
    insts: std::ops::Range<usize>,
    /// Ops of the program the instructions stand for.
    ops: u64,
    sources: u64,
}

/// One register at the clock edge; `en` is the constant-1 slot when it has no enable.
#[derive(Clone, Copy, Debug)]
struct Reg {
    q: Slot,
    d: Slot,
    en: Slot,
    group: u64,
}

/// A program compiled for one lane.
#[derive(Clone, Debug)]
pub struct Scalar {
    insts: Vec<Inst>,
    segments: Vec<Segment>,
    regs: Vec<Reg>,
    /// Slot holding 1.
    one: Slot,
    /// First held-flag slot; totals follow the held flags.
    held: usize,
    counters: usize,
}

impl Scalar {
    /// The single-lane form of a program, if its values fit the slot space.
    pub fn new(p: &Program) -> Option<Scalar> {
        let counters = p.counters.len();
        if p.signals + 1 + 2 * counters > SLOTS {
            return None;
        }
        let one = p.signals as Slot;
        let held = p.signals + 1;
        let slot = |s: u32| s as Slot;
        let counter = |fit: Option<u32>| {
            fit.map(|c| Counter {
                held: (held + c as usize) as Slot,
                total: (held + counters + c as usize) as Slot,
            })
        };
        let list = |r: (u32, u32)| -> Box<[Slot]> {
            super::op::range(&p.args, r)
                .iter()
                .map(|&s| slot(s))
                .collect()
        };
        let mut insts = Vec::with_capacity(p.ops.len());
        let mut segments = Vec::with_capacity(p.segments.len());
        for seg in &p.segments {
            let start = insts.len();
            for op in &p.ops[seg.ops.clone()] {
                insts.push(match op {
                    Op::Slice { a, y, shift, mask } => Inst::Slice {
                        a: slot(*a),
                        y: slot(*y),
                        shift: *shift,
                        mask: *mask,
                    },
                    Op::Concat { y, parts } => Inst::Concat {
                        y: slot(*y),
                        parts: super::op::range(&p.args, *parts)
                            .chunks_exact(2)
                            .map(|pair| (slot(pair[0]), pair[1]))
                            .collect(),
                    },
                    Op::Cmp {
                        a,
                        b,
                        y,
                        ia,
                        ib,
                        sa,
                        sb,
                        op,
                    } => Inst::Cmp {
                        a: slot(*a),
                        b: slot(*b),
                        y: slot(*y),
                        ia: *ia,
                        ib: *ib,
                        sa: *sa,
                        sb: *sb,
                        op: *op,
                    },
                    Op::CmpConst {
                        a,
                        k,
                        y,
                        ia,
                        sa,
                        op,
                    } => {
                        let (lo, hi, invert) = match op {
                            CmpOp::Lt => (i64::MIN, k - 1, 0),
                            CmpOp::Le => (i64::MIN, *k, 0),
                            CmpOp::Gt => (k + 1, i64::MAX, 0),
                            CmpOp::Ge => (*k, i64::MAX, 0),
                            CmpOp::Eq => (*k, *k, 0),
                            CmpOp::Ne => (*k, *k, 1),
                        };
                        Inst::InRange {
                            a: slot(*a),
                            y: slot(*y),
                            ia: *ia,
                            sa: *sa,
                            lo,
                            span: hi.wrapping_sub(lo) as u64,
                            invert,
                        }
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
                        let negate = -(*sub as i64);
                        if fit.is_none() && !fit_to.clamp {
                            Inst::AddSub {
                                a: slot(*a),
                                b: slot(*b),
                                y: slot(*y),
                                ia: *ia,
                                ib: *ib,
                                sa: *sa,
                                sb: *sb,
                                negate,
                                rescale: *rescale,
                                mask: fit_to.mask,
                            }
                        } else {
                            Inst::AddSubFit {
                                a: slot(*a),
                                b: slot(*b),
                                y: slot(*y),
                                ia: *ia,
                                ib: *ib,
                                sa: *sa,
                                sb: *sb,
                                negate,
                                rescale: *rescale,
                                fit_to: *fit_to,
                                counter: counter(*fit),
                            }
                        }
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
                        if fit.is_none() && !fit_to.clamp {
                            Inst::Mul {
                                a: slot(*a),
                                b: slot(*b),
                                y: slot(*y),
                                ia: *ia,
                                ib: *ib,
                                rescale: *rescale,
                                mask: fit_to.mask,
                            }
                        } else {
                            Inst::MulFit {
                                a: slot(*a),
                                b: slot(*b),
                                y: slot(*y),
                                ia: *ia,
                                ib: *ib,
                                rescale: *rescale,
                                fit_to: *fit_to,
                                counter: counter(*fit),
                            }
                        }
                    }
                    Op::Convert {
                        a,
                        y,
                        ia,
                        rescale,
                        fit_to,
                        fit,
                    } => {
                        if fit.is_none() && !fit_to.clamp {
                            Inst::Convert {
                                a: slot(*a),
                                y: slot(*y),
                                ia: *ia,
                                rescale: *rescale,
                                mask: fit_to.mask,
                            }
                        } else {
                            Inst::ConvertFit {
                                a: slot(*a),
                                y: slot(*y),
                                ia: *ia,
                                rescale: *rescale,
                                fit_to: *fit_to,
                                counter: counter(*fit),
                            }
                        }
                    }
                    Op::Shift {
                        a,
                        k,
                        y,
                        ia,
                        barrel,
                        fit_to,
                        fit,
                    } => Inst::Shift {
                        a: slot(*a),
                        k: slot(*k),
                        y: slot(*y),
                        ia: *ia,
                        barrel: *barrel,
                        fit_to: *fit_to,
                        counter: counter(*fit),
                    },
                    Op::Table { a, y, words, fit } => Inst::Table {
                        a: slot(*a),
                        y: slot(*y),
                        words: words.clone(),
                        counter: counter(*fit),
                    },
                    Op::Mux2 { sel, a, b, y } => Inst::Mux2 {
                        sel: slot(*sel),
                        a: slot(*a),
                        b: slot(*b),
                        y: slot(*y),
                    },
                    Op::MuxN {
                        sel,
                        y,
                        inputs,
                        fit,
                    } => Inst::MuxN {
                        sel: slot(*sel),
                        y: slot(*y),
                        inputs: list(*inputs),
                        counter: counter(*fit),
                    },
                    Op::Priority { y, inputs } => Inst::Priority {
                        y: slot(*y),
                        inputs: list(*inputs),
                    },
                    Op::Wide {
                        kind,
                        inputs,
                        y,
                        fit,
                    } => Inst::Wide {
                        kind: kind.clone(),
                        inputs: list(*inputs),
                        y: slot(*y),
                        counter: counter(*fit),
                    },
                });
            }
            segments.push(Segment {
                insts: start..insts.len(),
                ops: seg.ops.len() as u64,
                sources: seg.sources,
            });
        }
        let regs = p
            .regs
            .iter()
            .map(|r| Reg {
                q: slot(r.q),
                d: slot(r.d),
                en: r.en.map_or(one, slot),
                group: r.group,
            })
            .collect();
        Some(Scalar {
            insts,
            segments,
            regs,
            one,
            held,
            counters,
        })
    }
}

/// Credits a counter's held flag for the `dt` steps since its last evaluation, then holds the
/// new flag.
#[inline(always)]
fn record(v: &mut Values, c: Option<Counter>, misfit: bool, dt: u64) {
    if let Some(c) = c {
        v[c.total as usize] += v[c.held as usize] * dt;
        v[c.held as usize] = misfit as u64;
    }
}

impl Inst {
    #[inline(always)]
    fn eval(&self, v: &mut Values, dt: u64) {
        macro_rules! at {
            ($s:expr) => {
                v[$s as usize]
            };
        }
        match self {
            Inst::Slice { a, y, shift, mask } => at!(*y) = (at!(*a) >> shift) & mask,
            Inst::Concat { y, parts } => {
                let mut out = 0;
                for &(s, offset) in parts.iter() {
                    out |= at!(s) << offset;
                }
                at!(*y) = out;
            }
            Inst::Cmp {
                a,
                b,
                y,
                ia,
                ib,
                sa,
                sb,
                op,
            } => {
                let x = ia.get64(at!(*a)) << sa;
                let z = ib.get64(at!(*b)) << sb;
                at!(*y) = match op {
                    CmpOp::Lt => x < z,
                    CmpOp::Le => x <= z,
                    CmpOp::Gt => x > z,
                    CmpOp::Ge => x >= z,
                    CmpOp::Eq => x == z,
                    CmpOp::Ne => x != z,
                } as u64;
            }
            Inst::InRange {
                a,
                y,
                ia,
                sa,
                lo,
                span,
                invert,
            } => {
                let x = ia.get64(at!(*a)) << sa;
                at!(*y) = ((x.wrapping_sub(*lo) as u64 <= *span) as u64) ^ invert;
            }
            Inst::AddSub {
                a,
                b,
                y,
                ia,
                ib,
                sa,
                sb,
                negate,
                rescale,
                mask,
            } => {
                let x = (ia.get64(at!(*a)) << sa) + (((ib.get64(at!(*b)) << sb) ^ negate) - negate);
                at!(*y) = rescale.apply64(x) as u64 & mask;
            }
            Inst::AddSubFit {
                a,
                b,
                y,
                ia,
                ib,
                sa,
                sb,
                negate,
                rescale,
                fit_to,
                counter,
            } => {
                let x = (ia.get64(at!(*a)) << sa) + (((ib.get64(at!(*b)) << sb) ^ negate) - negate);
                let (code, misfit) = fit_to.code64(rescale.apply64(x));
                at!(*y) = code;
                record(v, *counter, misfit, dt);
            }
            Inst::Mul {
                a,
                b,
                y,
                ia,
                ib,
                rescale,
                mask,
            } => {
                let x = ia.get64(at!(*a)) * ib.get64(at!(*b));
                at!(*y) = rescale.apply64(x) as u64 & mask;
            }
            Inst::MulFit {
                a,
                b,
                y,
                ia,
                ib,
                rescale,
                fit_to,
                counter,
            } => {
                let x = ia.get64(at!(*a)) * ib.get64(at!(*b));
                let (code, misfit) = fit_to.code64(rescale.apply64(x));
                at!(*y) = code;
                record(v, *counter, misfit, dt);
            }
            Inst::Convert {
                a,
                y,
                ia,
                rescale,
                mask,
            } => at!(*y) = rescale.apply64(ia.get64(at!(*a))) as u64 & mask,
            Inst::ConvertFit {
                a,
                y,
                ia,
                rescale,
                fit_to,
                counter,
            } => {
                let (code, misfit) = fit_to.code64(rescale.apply64(ia.get64(at!(*a))));
                at!(*y) = code;
                record(v, *counter, misfit, dt);
            }
            Inst::Shift {
                a,
                k,
                y,
                ia,
                barrel,
                fit_to,
                counter,
            } => {
                let amount = at!(*k).min(192);
                let (code, misfit) = fit_to.code64(barrel.apply64(ia.get64(at!(*a)), amount));
                at!(*y) = code;
                record(v, *counter, misfit, dt);
            }
            Inst::Table {
                a,
                y,
                words,
                counter,
            } => {
                let (code, misfit) = match words.get(at!(*a) as usize) {
                    Some(&w) => (w, false),
                    None => (0, true),
                };
                at!(*y) = code;
                record(v, *counter, misfit, dt);
            }
            Inst::Mux2 { sel, a, b, y } => {
                at!(*y) = if at!(*sel) != 0 { at!(*b) } else { at!(*a) };
            }
            Inst::MuxN {
                sel,
                y,
                inputs,
                counter,
            } => {
                let (code, misfit) = match inputs.get(at!(*sel) as usize) {
                    Some(&s) => (at!(s), false),
                    None => (0, true),
                };
                at!(*y) = code;
                record(v, *counter, misfit, dt);
            }
            Inst::Priority { y, inputs } => {
                let first = inputs.iter().position(|&s| at!(s) != 0);
                at!(*y) = first.unwrap_or(inputs.len()) as u64;
            }
            Inst::Wide {
                kind,
                inputs,
                y,
                counter,
            } => {
                let mut codes = [0u64; 2];
                for (code, &s) in codes.iter_mut().zip(inputs.iter()) {
                    *code = at!(s);
                }
                let (code, fit) = kind.eval(&codes[..inputs.len()]);
                at!(*y) = code;
                record(v, *counter, fit != FitOutcome::Exact, dt);
            }
        }
    }
}

/// The values and segment times of one lane.
struct State {
    v: Box<Values>,
    seg_last: Vec<u64>,
    ops_evaluated: u64,
}

impl State {
    fn new(p: &Program, sc: &Scalar) -> State {
        let v: Box<Values> = vec![0u64; SLOTS]
            .into_boxed_slice()
            .try_into()
            .expect("SLOTS words");
        let mut s = State {
            v,
            seg_last: vec![0; sc.segments.len()],
            ops_evaluated: 0,
        };
        s.v[sc.one as usize] = 1;
        for &(signal, code) in p.consts.iter().chain(&p.resets) {
            s.v[signal as usize] = code;
        }
        for seg in 0..sc.segments.len() {
            s.eval_segment(sc, seg, 0);
        }
        s
    }

    #[inline(always)]
    fn eval_segment(&mut self, sc: &Scalar, seg: usize, time: u64) {
        let info = &sc.segments[seg];
        let dt = time - self.seg_last[seg];
        for inst in &sc.insts[info.insts.clone()] {
            inst.eval(&mut self.v, dt);
        }
        self.ops_evaluated += info.ops;
        self.seg_last[seg] = time;
    }

    /// The clock edge; returns the source groups whose registers changed.
    #[inline(always)]
    fn clock(&mut self, p: &Program, sc: &Scalar) -> u64 {
        let v = &mut self.v;
        let mut changed = 0;
        if p.two_phase {
            let next: Vec<u64> = sc
                .regs
                .iter()
                .map(|r| {
                    if v[r.en as usize] != 0 {
                        v[r.d as usize]
                    } else {
                        v[r.q as usize]
                    }
                })
                .collect();
            for (r, next) in sc.regs.iter().zip(next) {
                if v[r.q as usize] != next {
                    changed |= r.group;
                }
                v[r.q as usize] = next;
            }
        } else {
            for r in &sc.regs {
                if v[r.en as usize] != 0 {
                    let d = v[r.d as usize];
                    if v[r.q as usize] != d {
                        changed |= r.group;
                    }
                    v[r.q as usize] = d;
                }
            }
        }
        changed
    }

    /// Misfit counts at time `time`, as if the run ended there.
    fn fits_at(&self, p: &Program, sc: &Scalar, time: u64) -> Vec<crate::sim::FitCounts> {
        p.fit_counts((0..sc.counters).map(|c| {
            let dt = time - self.seg_last[p.counter_segment[c]];
            self.v[sc.held + sc.counters + c] + self.v[sc.held + c] * dt
        }))
    }
}

/// Runs one stream on one lane, optionally traced; the same run as the lane engine's.
pub fn run(
    p: &Program,
    sc: &Scalar,
    rows: Rows<'_>,
    mut trace: Option<&mut dyn Trace>,
    progress: Option<&indicatif::ProgressBar>,
    options: Options,
) -> Result<Run> {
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
    let mut s = State::new(p, sc);
    let skip_stretches = options.skip_stretches && trace.is_none() && p.bubble.is_some();
    let skip = options.skip_stages;
    let mut pending = 0u64;
    let mut idle_after_last = 0u64;
    let mut changed = u64::MAX;
    let mut cycle = 0u64;
    let mut stepped = 0u64;
    let (in_valid, out_valid) = (p.in_valid as usize, p.out_valid as usize);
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
                skip_stretch(p, sc, &mut s, chunk, at, cycle, k);
                cycle += k;
                changed |= INPUT_GROUP;
                continue;
            }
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
            break Ok((cycle, s.fits_at(p, sc, cycle + 1)));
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
        let time = cycle + 1;
        for seg in 0..sc.segments.len() {
            if !skip || sc.segments[seg].sources & changed != 0 {
                s.eval_segment(sc, seg, time);
            }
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
        changed = s.clock(p, sc);
        if cycle.is_multiple_of(1 << 16) {
            crate::interrupt::check()?;
            if let Some(bar) = progress {
                bar.set_position(cycle);
            }
        }
        cycle += 1;
    };
    let (cycles, fits) = end?;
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
        ops_evaluated: s.ops_evaluated,
        out_cycles,
        outputs: out_codes,
        fits,
    })
}

/// Counts `k` bubble cycles from `cycle` without stepping: only the misfit-counting ops on the
/// inputs' side see each row (see [`super::engine`]).
/// `stream` holds the rows from `cycle`'s at index `at`.
fn skip_stretch(
    p: &Program,
    sc: &Scalar,
    s: &mut State,
    stream: &Stream,
    at: usize,
    cycle: u64,
    k: u64,
) {
    let plan = p.bubble.as_deref().expect("bubble-safe program");
    if plan.is_empty() {
        return;
    }
    let width = p.inputs.len();
    let (front, rest) = s.v.split_at_mut(sc.held);
    let (held, rest) = rest.split_at_mut(sc.counters);
    let (values, _) = front[..p.signals].as_chunks_mut::<1>();
    let (held, _) = held.as_chunks_mut::<1>();
    let (total, _) = rest[..sc.counters].as_chunks_mut::<1>();
    for c in cycle..cycle + k {
        let row = at + (c - cycle) as usize;
        for (port, &(signal, mask)) in p.inputs.iter().enumerate() {
            values[signal as usize][0] = stream.codes[row * width + port] & mask;
        }
        let time = c + 1;
        for &(seg, o) in plan {
            let mut fits = Fits {
                held: &mut *held,
                total: &mut *total,
                dt: time - s.seg_last[seg],
            };
            p.ops[o].eval::<u64, 1>(values, &p.args, &mut fits);
        }
        s.ops_evaluated += plan.len() as u64;
        // Every misfit-counting op on the inputs' side is in the plan, so every such segment
        // has now been counted up to `time`.
        for (seg, info) in p.segments.iter().enumerate() {
            if info.sources & INPUT_GROUP != 0 {
                s.seg_last[seg] = time;
            }
        }
    }
}
