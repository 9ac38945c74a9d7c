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

use super::op::{Fits, Word};
use super::{Options, Program, INPUT_GROUP};
use crate::error::{Error, Result};
use crate::sim::{FitCounts, Trace};

/// The results of one stream, compactly: result `k` belongs to the `k`-th valid row (which
/// entered at the cycle equal to its row index).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Run {
    /// Cycles simulated.
    pub cycles: u64,
    /// Cycles stepped one by one (the rest were bubble stretches counted without stepping).
    pub stepped: u64,
    /// Cycle each result came out.
    pub out_cycles: Vec<u64>,
    /// Output codes, `results × outputs`, row-major.
    pub outputs: Vec<u64>,
    /// Saturations, wraps and unmapped reads per node.
    pub fits: Vec<FitCounts>,
}

/// The bookkeeping of one lane.
struct Lane<'s> {
    stream: &'s Stream,
    pending: u64,
    idle_after_last: u64,
    out_cycles: Vec<u64>,
    outputs: Vec<u64>,
    end: Option<Result<(u64, u64, Vec<FitCounts>)>>,
}

use super::Stream;

/// Values, misfit counters and segment times of `L` lanes.
struct State<const L: usize> {
    values: Vec<Word<L>>,
    held: Vec<Word<L>>,
    total: Vec<Word<L>>,
    seg_last: Vec<u64>,
    scratch: Vec<Word<L>>,
}

impl<const L: usize> State<L> {
    /// Power-on: registers at reset, constants set, inputs 0, every segment evaluated.
    fn new(p: &Program) -> State<L> {
        let mut s = State {
            values: vec![[0; L]; p.signals],
            held: vec![[0; L]; p.counters.len()],
            total: vec![[0; L]; p.counters.len()],
            seg_last: vec![0; p.segments.len()],
            scratch: vec![[0; L]; if p.two_phase { p.regs.len() } else { 0 }],
        };
        for &(signal, code) in p.consts.iter().chain(&p.resets) {
            s.values[signal as usize] = [code; L];
        }
        for seg in 0..p.segments.len() {
            s.eval_segment(p, seg, 0);
        }
        s
    }

    #[inline(always)]
    fn eval_segment(&mut self, p: &Program, seg: usize, time: u64) {
        let mut fits = Fits {
            held: &mut self.held,
            total: &mut self.total,
            dt: time - self.seg_last[seg],
        };
        for op in &p.ops[p.segments[seg].ops.clone()] {
            op.eval(&mut self.values, &p.args, &mut fits);
        }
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
                let mut diff = 0;
                for l in 0..L {
                    diff |= next[l] ^ q[l];
                }
                if diff != 0 {
                    changed |= r.group;
                }
                *q = next;
            }
        }
        changed
    }

    /// Misfit counts of lane `l` at time `time`, as if the run ended there.
    fn fits_at(&self, p: &Program, l: usize, time: u64) -> Vec<FitCounts> {
        p.fit_counts((0..p.counters.len()).map(|c| {
            let dt = time - self.seg_last[p.counter_segment[c]];
            self.total[c][l] + self.held[c][l] * dt
        }))
    }
}

#[inline(always)]
fn next_q<const L: usize>(v: &[Word<L>], q: u32, d: u32, en: Option<u32>) -> Word<L> {
    let (q, d) = (&v[q as usize], &v[d as usize]);
    match en {
        None => *d,
        Some(e) => {
            let e = &v[e as usize];
            let mut next = [0; L];
            for l in 0..L {
                next[l] = if e[l] != 0 { d[l] } else { q[l] };
            }
            next
        }
    }
}

/// One stream on one lane, optionally traced.
pub fn run_single(
    p: &Program,
    stream: &Stream,
    trace: Option<&mut dyn Trace>,
    progress: Option<&indicatif::ProgressBar>,
    options: Options,
) -> Result<Run> {
    run::<1>(p, &[stream], trace, progress, options)
        .pop()
        .expect("one lane")
}

/// Up to `L` streams in lockstep; one result per stream, in order.
pub fn run_lanes<const L: usize>(
    p: &Program,
    streams: &[&Stream],
    options: Options,
) -> Vec<Result<Run>> {
    streams
        .chunks(L)
        .flat_map(|chunk| run::<L>(p, chunk, None, None, options))
        .collect()
}

fn run<const L: usize>(
    p: &Program,
    streams: &[&Stream],
    mut trace: Option<&mut dyn Trace>,
    progress: Option<&indicatif::ProgressBar>,
    options: Options,
) -> Vec<Result<Run>> {
    assert!(streams.len() <= L, "at most {L} streams on {L} lanes");
    let width = p.inputs.len();
    let outputs = p.outputs.len();
    let mut lanes: Vec<Lane> = streams
        .iter()
        .map(|&stream| Lane {
            stream,
            pending: 0,
            idle_after_last: 0,
            out_cycles: Vec::with_capacity(stream.rows()),
            outputs: Vec::with_capacity(stream.rows() * outputs),
            end: None,
        })
        .collect();
    let mut s = State::<L>::new(p);
    let skip_stretches = options.skip_stretches && trace.is_none() && p.bubble.is_some();
    // Nothing is known to be at rest before the first edge.
    let mut changed = u64::MAX;
    let mut cycle = 0u64;
    let mut stepped = 0u64;
    loop {
        if skip_stretches && changed & !INPUT_GROUP == 0 {
            let k = restful_stretch(p, &s, &lanes, cycle);
            if k > 0 {
                skip_stretch(p, &mut s, &lanes, cycle, k);
                cycle += k;
                changed |= INPUT_GROUP;
                continue;
            }
        }
        let mut running = 0;
        for (l, lane) in lanes.iter_mut().enumerate() {
            if lane.end.is_some() {
                continue;
            }
            let row = cycle as usize;
            let valid = if row < lane.stream.rows() {
                let codes = &lane.stream.codes[row * width..(row + 1) * width];
                for (&(signal, mask), &code) in p.inputs.iter().zip(codes) {
                    let slot = &mut s.values[signal as usize][l];
                    if *slot != code & mask {
                        *slot = code & mask;
                        changed |= INPUT_GROUP;
                    }
                }
                let valid = lane.stream.valid[row];
                lane.pending += valid as u64;
                valid
            } else if lane.pending == 0 {
                lane.end = Some(Ok((cycle, stepped, s.fits_at(p, l, cycle + 1))));
                continue;
            } else {
                lane.idle_after_last += 1;
                if lane.idle_after_last > p.drain_limit {
                    let delivered = lane.out_cycles.len() as u64;
                    lane.end = Some(Err(Error::new(format!(
                        "the pipeline delivered {delivered} results for {} valid inputs: out_valid did not follow in_valid within {} cycles",
                        delivered + lane.pending,
                        p.drain_limit
                    ))
                    .in_file(p.file.clone())));
                    continue;
                }
                false
            };
            let slot = &mut s.values[p.in_valid as usize][l];
            if *slot != valid as u64 {
                *slot = valid as u64;
                changed |= INPUT_GROUP;
            }
            running += 1;
        }
        if running == 0 {
            break;
        }
        stepped += 1;
        s.settle(p, changed, cycle + 1, options.skip_stages);
        if let Some(t) = trace.as_deref_mut() {
            if L == 1 {
                if let Err(e) = t.cycle(cycle, s.values.as_flattened()) {
                    return vec![Err(e)];
                }
            }
        }
        let out_valid = s.values[p.out_valid as usize];
        for (l, lane) in lanes.iter_mut().enumerate() {
            if lane.end.is_some() || out_valid[l] == 0 {
                continue;
            }
            if lane.pending == 0 {
                lane.end = Some(Err(Error::new(format!(
                    "out_valid is 1 at cycle {cycle} with no valid input waiting"
                ))
                .in_file(p.file.clone())));
                continue;
            }
            lane.pending -= 1;
            lane.out_cycles.push(cycle);
            lane.outputs
                .extend(p.outputs.iter().map(|&o| s.values[o as usize][l]));
        }
        changed = s.clock(p);
        if let Some(bar) = progress {
            if cycle.is_multiple_of(65536) {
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
            let (cycles, stepped, fits) = lane.end.expect("every lane ends")?;
            Ok(Run {
                cycles,
                stepped,
                out_cycles: lane.out_cycles,
                outputs: lane.outputs,
                fits,
            })
        })
        .collect()
}

/// Cycles from `cycle` on that every running lane spends on bubbles into a pipeline at rest
/// (0 when the stretch cannot be skipped).
fn restful_stretch<const L: usize>(p: &Program, s: &State<L>, lanes: &[Lane], cycle: u64) -> u64 {
    let mut k = u64::MAX;
    let row = cycle as usize;
    for (l, lane) in lanes.iter().enumerate() {
        if lane.end.is_some() {
            continue;
        }
        if s.values[p.in_valid as usize][l] != 0 || s.values[p.out_valid as usize][l] != 0 {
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
fn skip_stretch<const L: usize>(p: &Program, s: &mut State<L>, lanes: &[Lane], cycle: u64, k: u64) {
    let plan = p.bubble.as_deref().expect("bubble-safe program");
    if plan.is_empty() {
        return;
    }
    let width = p.inputs.len();
    for c in cycle..cycle + k {
        let row = c as usize;
        for (l, lane) in lanes.iter().enumerate() {
            if lane.end.is_some() {
                continue;
            }
            let codes = &lane.stream.codes[row * width..(row + 1) * width];
            for (&(signal, mask), &code) in p.inputs.iter().zip(codes) {
                s.values[signal as usize][l] = code & mask;
            }
        }
        let time = c + 1;
        for &(seg, o) in plan {
            let mut fits = Fits {
                held: &mut s.held,
                total: &mut s.total,
                dt: time - s.seg_last[seg],
            };
            p.ops[o].eval(&mut s.values, &p.args, &mut fits);
        }
        // Every misfit-counting op on the inputs' side is in the plan, so every such segment
        // has now been counted up to `time`.
        for (seg, info) in p.segments.iter().enumerate() {
            if info.sources & INPUT_GROUP != 0 {
                s.seg_last[seg] = time;
            }
        }
    }
}
