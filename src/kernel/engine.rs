//! The cycle loop over `L` lanes, each with its own stimulus stream, in lockstep.
//!
//! Each cycle, as in [`crate::sim::run`]: every lane's row is applied (values and `in_valid`),
//! the stale segments are evaluated, `out_valid` is read lane by lane, and the registers are
//! clocked. A lane ends as a run of its own would (rows done and nothing pending, or an error),
//! and its cycle count and misfit counts are taken at that moment; the others go on.
//!
//! Time for misfit counting is `cycle + 1` (the reference also settles once at power-on, time
//! 0). A counter credits its held flag for every step since its segment was last evaluated.
//!
//! Skipping a stretch: at the top of a cycle where no register changed on the last edge, every
//! running lane had `in_valid` low and shows `out_valid` low, and the next rows of every running
//! lane are bubbles, and where the netlist is *bubble-safe* (no register's next state and not
//! `out_valid` depends on a data input unless the register is enabled by `in_valid` itself),
//! the registers provably stay as they are for the whole stretch: the stretch is counted, not
//! stepped. Only the ops on the inputs' side that count misfits (and what they read) are
//! evaluated per row, so that the counts stay exact; the inputs' side is marked stale so the
//! next stepped cycle re-evaluates it. Signals on the inputs' side would show the bubble rows'
//! values in a waveform, so stretches are skipped only when tracing is off.

// Lane loops index every lane array at the same `l`: the form the vectoriser handles.
#![allow(clippy::needless_range_loop)]

use super::op::{select, MisfitCounters, Op, Word};
use super::word::Elem;
use super::{Isa, Options, Program, INPUT_GROUP};
use crate::error::{Error, Result};
use crate::sim::{MisfitCounts, Trace};

/// The results of one stream, compactly: result `k` belongs to the `k`-th valid row (which
/// entered at the cycle equal to its row index).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Run {
    /// Cycles simulated.
    pub cycles: u64,
    /// Cycles stepped one by one (the rest were bubble stretches counted without stepping).
    pub stepped: u64,
    /// Ops evaluated over the run, power-on included (the rest were skipped as unchanged):
    /// at most `ops × (stepped + 1)`. Shared by the lanes of a lockstep group.
    pub ops_evaluated: u64,
    /// Cycles in which each of the program's counted signals was non-zero
    /// ([`super::Program::counting`]), in its order.
    pub counts: Vec<u64>,
    /// Cycle each result came out.
    pub out_cycles: Vec<u64>,
    /// Output codes, `results × outputs`, row-major.
    pub outputs: Vec<u64>,
    /// Saturations, wraps and unmapped reads per node.
    pub misfits: Vec<MisfitCounts>,
}

/// The bookkeeping of one lane.
struct Lane<'s> {
    stream: &'s Stream,
    idle_after_last: u64,
    counts: Vec<u64>,
    out_cycles: Vec<u64>,
    outputs: Vec<u64>,
    end: Option<Result<(u64, u64, Vec<MisfitCounts>)>>,
}

use super::Stream;

/// Values, misfit counters and segment times of `L` lanes.
struct State<'p, E: Elem, const L: usize> {
    values: Vec<Word<E, L>>,
    held: Vec<Word<E, L>>,
    total: Vec<[u64; L]>,
    seg_last: Vec<u64>,
    scratch: Vec<Word<E, L>>,
    ops_evaluated: u64,
    /// The program's ops compiled for `E`.
    ops: &'p [Op],
}

impl<'p, E: Elem, const L: usize> State<'p, E, L> {
    /// Power-on: registers at reset, constants set, inputs 0, every segment evaluated.
    #[inline(always)]
    fn new(p: &Program, ops: &'p [Op]) -> State<'p, E, L> {
        let mut s = State {
            values: vec![[E::ZERO; L]; p.signals],
            held: vec![[E::ZERO; L]; p.counters.len()],
            total: vec![[0; L]; p.counters.len()],
            seg_last: vec![0; p.segments.len()],
            scratch: vec![[E::ZERO; L]; if p.two_phase { p.regs.len() } else { 0 }],
            ops_evaluated: 0,
            ops,
        };
        for &(signal, code) in p.consts.iter().chain(&p.resets) {
            s.values[signal as usize] = [E::of(code); L];
        }
        for seg in 0..p.segments.len() {
            s.eval_segment(p, seg, 0);
        }
        s
    }

    #[inline(always)]
    fn eval_segment(&mut self, p: &Program, seg: usize, time: u64) {
        let mut misfits = MisfitCounters {
            held: &mut self.held,
            total: &mut self.total,
            dt: time - self.seg_last[seg],
        };
        let ops = &self.ops[p.segments[seg].ops.clone()];
        for op in ops {
            op.eval(&mut self.values, &p.args, &mut misfits);
        }
        self.ops_evaluated += ops.len() as u64;
        self.seg_last[seg] = time;
    }

    /// Evaluates the segments whose sources changed (all of them without skipping).
    #[inline(always)]
    fn settle(&mut self, p: &Program, changed: u64, time: u64, skip: bool) {
        for seg in 0..p.segments.len() {
            if !skip || p.segments[seg].sources & changed != 0 {
                self.eval_segment(p, seg, time);
            }
        }
    }

    /// The clock edge; returns the source groups whose registers changed.
    #[inline(always)]
    fn clock(&mut self, p: &Program) -> u64 {
        let mut changed = 0;
        if p.two_phase {
            for (slot, r) in self.scratch.iter_mut().zip(&p.regs) {
                *slot = next_q(&self.values, r.q, r.d, r.en);
            }
            for (next, r) in self.scratch.iter().zip(&p.regs) {
                if *next != self.values[r.q as usize] {
                    changed |= r.group;
                }
                self.values[r.q as usize] = *next;
            }
        } else {
            for r in &p.regs {
                let next = next_q(&self.values, r.q, r.d, r.en);
                let q = &mut self.values[r.q as usize];
                let mut diff = E::ZERO;
                for l in 0..L {
                    diff = diff | (next[l] ^ q[l]);
                }
                if diff != E::ZERO {
                    changed |= r.group;
                }
                *q = next;
            }
        }
        changed
    }

    /// Misfit counts of lane `l` at time `time`, as if the run ended there.
    fn misfits_at(&self, p: &Program, l: usize, time: u64) -> Vec<MisfitCounts> {
        p.misfit_counts((0..p.counters.len()).map(|c| {
            let dt = time - self.seg_last[p.counter_segment[c]];
            self.total[c][l] + self.held[c][l].get() * dt
        }))
    }
}

#[inline(always)]
fn next_q<E: Elem, const L: usize>(
    v: &[Word<E, L>],
    q: u32,
    d: u32,
    en: Option<u32>,
) -> Word<E, L> {
    let (q, d) = (&v[q as usize], &v[d as usize]);
    match en {
        None => *d,
        Some(e) => {
            let e = &v[e as usize];
            let mut next = [E::ZERO; L];
            for l in 0..L {
                next[l] = select(e[l], d[l], q[l]);
            }
            next
        }
    }
}

/// One stream on one lane of `u64` words (where native code cannot be had, or is not asked
/// for), optionally traced.
pub fn run_single(
    p: &Program,
    stream: &Stream,
    trace: Option<&mut dyn Trace>,
    progress: Option<&indicatif::ProgressBar>,
    options: Options,
) -> Result<Run> {
    run::<u64, 1>(p, &p.ops, &[stream], trace, progress, options)
        .pop()
        .expect("one lane")
}

/// Up to `L` streams in lockstep, in the narrowest lane word the program allows; one result
/// per stream, in order.
pub fn run_lanes<const L: usize>(
    p: &Program,
    streams: &[&Stream],
    options: Options,
) -> Vec<Result<Run>> {
    let mut runs = Vec::with_capacity(streams.len());
    for chunk in streams.chunks(L) {
        runs.extend(match &p.narrow {
            Some(ops) => run::<u32, L>(p, ops, chunk, None, None, options),
            None => run::<u64, L>(p, &p.ops, chunk, None, None, options),
        });
    }
    runs
}

/// Runs the loop compiled for the widest vector instructions this CPU has: the lane loops are
/// the same source, so the results are the same bits on every machine.
fn run<E: Elem, const L: usize>(
    p: &Program,
    ops: &[Op],
    streams: &[&Stream],
    trace: Option<&mut dyn Trace>,
    progress: Option<&indicatif::ProgressBar>,
    options: Options,
) -> Vec<Result<Run>> {
    #[cfg(target_arch = "x86_64")]
    match options.isa.resolve() {
        // SAFETY: `resolve` picks only instruction sets this CPU has.
        Isa::Avx512 => {
            return unsafe { run_avx512::<E, L>(p, ops, streams, trace, progress, options) }
        }
        // SAFETY: as above.
        Isa::Avx2 => return unsafe { run_avx2::<E, L>(p, ops, streams, trace, progress, options) },
        _ => {}
    }
    run_body::<E, L>(p, ops, streams, trace, progress, options)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw,avx2,bmi1,bmi2,popcnt,lzcnt")]
fn run_avx512<E: Elem, const L: usize>(
    p: &Program,
    ops: &[Op],
    streams: &[&Stream],
    trace: Option<&mut dyn Trace>,
    progress: Option<&indicatif::ProgressBar>,
    options: Options,
) -> Vec<Result<Run>> {
    run_body::<E, L>(p, ops, streams, trace, progress, options)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,bmi1,bmi2,popcnt,lzcnt")]
fn run_avx2<E: Elem, const L: usize>(
    p: &Program,
    ops: &[Op],
    streams: &[&Stream],
    trace: Option<&mut dyn Trace>,
    progress: Option<&indicatif::ProgressBar>,
    options: Options,
) -> Vec<Result<Run>> {
    run_body::<E, L>(p, ops, streams, trace, progress, options)
}

/// Rows interleaved at a time: a window small enough to stay in cache and never to need a
/// fresh mapping of memory.
const WINDOW: usize = 256;

/// The streams' rows interleaved by lane, a window of rows at a time,
/// `codes[(row − start) * inputs + port][lane]`, masked to the ports' widths; past a lane's
/// last row its last codes stay (as a simulator's inputs do) and its valid bit is 0.
struct Interleaved<'s, E: Elem, const L: usize> {
    codes: Vec<Word<E, L>>,
    valid: Vec<Word<E, L>>,
    start: usize,
    end: usize,
    rows: usize,
    common: usize,
    streams: &'s [&'s Stream],
    masks: Vec<u64>,
}

impl<'s, E: Elem, const L: usize> Interleaved<'s, E, L> {
    #[inline(always)]
    fn new(p: &Program, streams: &'s [&'s Stream]) -> Interleaved<'s, E, L> {
        let width = p.inputs.len();
        Interleaved {
            codes: vec![[E::ZERO; L]; WINDOW * width],
            valid: vec![[E::ZERO; L]; WINDOW],
            start: 0,
            end: 0,
            rows: streams.iter().map(|s| s.rows()).max().unwrap_or(0),
            common: streams.iter().map(|s| s.rows()).min().unwrap_or(0),
            streams,
            masks: p.inputs.iter().map(|&(_, m)| m).collect(),
        }
    }

    /// Makes `row` readable (rows are read in increasing order).
    #[inline(always)]
    fn load(&mut self, row: usize) {
        if row < self.end || row >= self.rows {
            return;
        }
        let width = self.masks.len();
        self.start = row;
        self.end = (row + WINDOW).min(self.rows);
        let common_end = self.end.min(self.common);
        // Rows every stream has, row by row so that each row's lane words are written
        // together (lane by lane, the window's every line would be written once per lane).
        for r in self.start..common_end {
            let at = r - self.start;
            let dst = &mut self.codes[at * width..(at + 1) * width];
            let valid = &mut self.valid[at];
            for (l, stream) in self.streams.iter().enumerate() {
                let codes = &stream.codes[r * width..(r + 1) * width];
                for ((d, &c), &m) in dst.iter_mut().zip(codes).zip(&self.masks) {
                    d[l] = E::of(c & m);
                }
                valid[l] = E::bit(stream.valid[r]);
            }
        }
        for (l, stream) in self.streams.iter().enumerate() {
            let n = stream.rows();
            if n == 0 {
                continue;
            }
            for r in common_end.max(self.start)..self.end {
                let at = r - self.start;
                let from = r.min(n - 1);
                for port in 0..width {
                    self.codes[at * width + port][l] =
                        E::of(stream.codes[from * width + port] & self.masks[port]);
                }
                self.valid[at][l] = E::bit(r < n && stream.valid[r]);
            }
        }
    }

    /// The (masked) code of input `port` of lane `l` at a loaded `row`.
    #[inline(always)]
    fn code(&self, row: usize, port: usize, l: usize) -> E {
        self.codes[(row - self.start) * self.masks.len() + port][l]
    }

    /// Every lane's codes at a loaded `row`, in port order.
    #[inline(always)]
    fn row(&self, row: usize) -> &[Word<E, L>] {
        let width = self.masks.len();
        &self.codes[(row - self.start) * width..(row - self.start + 1) * width]
    }

    /// Every lane's valid bit at a loaded `row`.
    #[inline(always)]
    fn valid(&self, row: usize) -> &Word<E, L> {
        &self.valid[row - self.start]
    }
}

#[inline(always)]
fn run_body<E: Elem, const L: usize>(
    p: &Program,
    ops: &[Op],
    streams: &[&Stream],
    mut trace: Option<&mut dyn Trace>,
    progress: Option<&indicatif::ProgressBar>,
    options: Options,
) -> Vec<Result<Run>> {
    assert!(streams.len() <= L, "at most {L} streams on {L} lanes");
    let outputs = p.outputs.len();
    let mut lanes: Vec<Lane> = streams
        .iter()
        .map(|&stream| Lane {
            stream,
            idle_after_last: 0,
            counts: vec![0; p.counted.len()],
            out_cycles: Vec::with_capacity(stream.rows()),
            outputs: Vec::with_capacity(stream.rows() * outputs),
            end: None,
        })
        .collect();
    let mut input = Interleaved::<E, L>::new(p, streams);
    // Rows every lane still has: until then no lane can end by running out of rows.
    let common_rows = streams.iter().map(|s| s.rows()).min().unwrap_or(0) as u64;
    let mut pending = [0u64; L];
    let mut all_running = !lanes.is_empty();
    let mut s = State::<E, L>::new(p, ops);
    let mut values_u64 = Vec::new();
    let skip_stretches =
        options.skip_stretches && trace.is_none() && p.bubble.is_some() && p.counted.is_empty();
    // Nothing is known to be at rest before the first edge.
    let mut changed = u64::MAX;
    let mut cycle = 0u64;
    let mut stepped = 0u64;
    loop {
        if skip_stretches && changed & !INPUT_GROUP == 0 {
            let k = restful_stretch(p, &s, &lanes, cycle);
            if k > 0 {
                skip_stretch(p, &mut s, &lanes, &mut input, cycle, k);
                cycle += k;
                changed |= INPUT_GROUP;
                continue;
            }
        }
        let row = cycle as usize;
        if all_running && cycle < common_rows {
            // Every lane has a row: apply them all, lane loops only.
            let mut diff = E::ZERO;
            let applied = p
                .inputs
                .iter()
                .map(|&(signal, _)| signal)
                .chain([p.in_valid]);
            input.load(row);
            let fresh = input.row(row).iter().chain([input.valid(row)]);
            for (signal, new) in applied.zip(fresh) {
                let slot = &mut s.values[signal as usize];
                for l in 0..L {
                    diff = diff | (slot[l] ^ new[l]);
                }
                *slot = *new;
            }
            let valid = input.valid(row);
            for l in 0..L {
                pending[l] += valid[l].get();
            }
            if diff != E::ZERO {
                changed |= INPUT_GROUP;
            }
        } else {
            all_running = false;
            input.load(row);
            let mut running = 0;
            for (l, lane) in lanes.iter_mut().enumerate() {
                if lane.end.is_some() {
                    continue;
                }
                let valid = if row < lane.stream.rows() {
                    for (port, &(signal, _)) in p.inputs.iter().enumerate() {
                        let code = input.code(row, port, l);
                        let slot = &mut s.values[signal as usize][l];
                        if *slot != code {
                            *slot = code;
                            changed |= INPUT_GROUP;
                        }
                    }
                    let valid = lane.stream.valid[row];
                    pending[l] += valid as u64;
                    valid
                } else if pending[l] == 0 {
                    lane.end = Some(Ok((cycle, stepped, s.misfits_at(p, l, cycle + 1))));
                    continue;
                } else {
                    lane.idle_after_last += 1;
                    if lane.idle_after_last > p.drain_limit {
                        let delivered = lane.out_cycles.len() as u64;
                        lane.end = Some(Err(Error::new(format!(
                            "the pipeline delivered {delivered} results for {} valid inputs: out_valid did not follow in_valid within {} cycles",
                            delivered + pending[l],
                            p.drain_limit
                        ))
                        .in_file(p.file.clone())));
                        continue;
                    }
                    false
                };
                let slot = &mut s.values[p.in_valid as usize][l];
                if *slot != E::bit(valid) {
                    *slot = E::bit(valid);
                    changed |= INPUT_GROUP;
                }
                running += 1;
            }
            if running == 0 {
                break;
            }
        }
        stepped += 1;
        s.settle(p, changed, cycle + 1, options.skip_stages);
        if !p.counted.is_empty() {
            for (l, lane) in lanes.iter_mut().enumerate() {
                if lane.end.is_none() {
                    for (count, &c) in lane.counts.iter_mut().zip(&p.counted) {
                        *count += (s.values[c as usize][l] != E::ZERO) as u64;
                    }
                }
            }
        }
        if let Some(t) = trace.as_deref_mut() {
            if L == 1 {
                values_u64.clear();
                values_u64.extend(s.values.iter().map(|w| w[0].get()));
                if let Err(e) = t.cycle(cycle, &values_u64) {
                    return vec![Err(e)];
                }
            }
        }
        let out_valid = s.values[p.out_valid as usize];
        let mut any = E::ZERO;
        for l in 0..L {
            any = any | out_valid[l];
        }
        if any != E::ZERO {
            for (l, lane) in lanes.iter_mut().enumerate() {
                if lane.end.is_some() || out_valid[l] == E::ZERO {
                    continue;
                }
                if pending[l] == 0 {
                    lane.end = Some(Err(Error::new(format!(
                        "out_valid is 1 at cycle {cycle} with no valid input waiting"
                    ))
                    .in_file(p.file.clone())));
                    all_running = false;
                    continue;
                }
                pending[l] -= 1;
                lane.out_cycles.push(cycle);
                for &o in &p.outputs {
                    lane.outputs.push(s.values[o as usize][l].get());
                }
            }
        }
        changed = s.clock(p);
        if cycle.is_multiple_of(1 << 16) {
            if let Err(e) = crate::interrupt::check() {
                return streams.iter().map(|_| Err(e.clone())).collect();
            }
            if let Some(bar) = progress {
                bar.set_position(cycle);
            }
        }
        cycle += 1;
    }
    if let Some(t) = trace {
        if let Some(Ok((cycles, _, _))) = &lanes[0].end {
            if let Err(e) = t.finish(*cycles) {
                return vec![Err(e)];
            }
        }
    }
    lanes
        .into_iter()
        .map(|lane| {
            let (cycles, stepped, misfits) = lane.end.expect("every lane ends")?;
            Ok(Run {
                cycles,
                stepped,
                ops_evaluated: s.ops_evaluated,
                counts: lane.counts,
                out_cycles: lane.out_cycles,
                outputs: lane.outputs,
                misfits,
            })
        })
        .collect()
}

/// Cycles from `cycle` on that every running lane spends on bubbles into a pipeline at rest
/// (0 when the stretch cannot be skipped).
fn restful_stretch<E: Elem, const L: usize>(
    p: &Program,
    s: &State<E, L>,
    lanes: &[Lane],
    cycle: u64,
) -> u64 {
    let mut k = u64::MAX;
    let row = cycle as usize;
    for (l, lane) in lanes.iter().enumerate() {
        if lane.end.is_some() {
            continue;
        }
        if s.values[p.in_valid as usize][l] != E::ZERO
            || s.values[p.out_valid as usize][l] != E::ZERO
        {
            return 0;
        }
        let valid = &lane.stream.valid;
        let bubbles = valid
            .get(row..)
            .unwrap_or(&[])
            .iter()
            .take(k.min(usize::MAX as u64) as usize)
            .take_while(|&&v| !v)
            .count() as u64;
        k = k.min(bubbles);
        if k == 0 {
            return 0;
        }
    }
    if k == u64::MAX {
        0
    } else {
        k
    }
}

/// Counts `k` bubble cycles from `cycle` without stepping: only the misfit-counting ops on the
/// inputs' side see each row.
fn skip_stretch<E: Elem, const L: usize>(
    p: &Program,
    s: &mut State<E, L>,
    lanes: &[Lane],
    input: &mut Interleaved<E, L>,
    cycle: u64,
    k: u64,
) {
    let plan = p.bubble.as_deref().expect("bubble-safe program");
    if plan.is_empty() {
        return;
    }
    let width = p.inputs.len();
    for c in cycle..cycle + k {
        let row = c as usize;
        input.load(row);
        for (l, lane) in lanes.iter().enumerate() {
            if lane.end.is_some() {
                continue;
            }
            for port in 0..width {
                s.values[p.inputs[port].0 as usize][l] = input.code(row, port, l);
            }
        }
        let time = c + 1;
        for &(seg, o) in plan {
            let mut misfits = MisfitCounters {
                held: &mut s.held,
                total: &mut s.total,
                dt: time - s.seg_last[seg],
            };
            s.ops[o].eval(&mut s.values, &p.args, &mut misfits);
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
