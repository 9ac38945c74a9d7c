//! The compiled simulation kernel: the netlist elaborated once into a flat, levelised program
//! over a dense array of signal words, stepped on `L` independent lanes in lockstep.
//!
//! - Every combinational node becomes one specialised [`op::Op`] with its masks, shifts and
//!   rounding constants precomputed; constants are written once; registers are copied in an
//!   order that needs no second buffer. A cycle allocates nothing, hashes nothing, looks up no
//!   name and dispatches on no component trait.
//! - Values are `values[signal][lane]`, so each op is a loop over lanes the compiler can
//!   vectorise; each lane is fed its own stimulus stream and gives exactly the results, cycle
//!   numbers and misfit counts of a run of its own ([`Program::run_batch`] splits many streams
//!   across cores, results in stream order whatever the thread count).
//! - Idle work is skipped exactly. Ops are grouped into segments by the sources they depend on
//!   (the inputs, or a group of registers sharing an enable); a segment is evaluated only when
//!   one of its sources changed value, so a stage whose valid bit was low (its registers held)
//!   is not evaluated, and what it would have computed is what it holds: every signal value,
//!   and so every waveform, is that of the reference simulator. With tracing off, stretches of
//!   bubble rows reaching a pipeline that has come to rest are counted, not stepped (see
//!   [`engine`]).
//!
//! The semantics are those of [`crate::component`]; [`crate::sim::Simulator`] is the reference
//! the tests hold the kernel to, on every signal of every cycle.

mod engine;
pub mod functional;
mod native;
pub mod op;
pub mod word;

pub use engine::Run;

use crate::component::{Misfit, Primitive};
use crate::error::Result;
use crate::netlist::{Netlist, NodeId};
use crate::sim::{MisfitCounts, Outcome, ResultRow, Trace};
use crate::stimulus::Stimulus;
use op::Op;

/// Source group of the inputs and `in_valid`.
const INPUT_GROUP: u64 = 1;
/// Source group of the registers no logic reads (only registers and ports do).
const UNREAD_GROUP: u64 = 2;
/// Most source groups a program tells apart; the rest share the last bit.
const MAX_GROUPS: usize = 64;

/// A run of ops that depend on the same source groups, evaluated together.
#[derive(Clone, Debug)]
struct Segment {
    ops: std::ops::Range<usize>,
    /// Source groups (bits) whose change makes the segment's values stale.
    sources: u64,
}

/// One register at the clock edge.
#[derive(Clone, Copy, Debug)]
struct RegOp {
    q: u32,
    d: u32,
    en: Option<u32>,
    /// The register's source group.
    group: u64,
}

/// How the kernel may skip work (both on by default), which vector instructions its loops
/// use and what runs a single stream. No option changes a result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// Evaluate a segment only when one of its sources changed.
    pub skip_stages: bool,
    /// With tracing off, count stretches of bubbles into a resting pipeline without stepping.
    pub skip_stretches: bool,
    /// Instruction set of the compiled loops.
    pub isa: Isa,
    /// What runs each stream (in a batch too).
    pub backend: Backend,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            skip_stages: true,
            skip_stretches: true,
            isa: Isa::Auto,
            backend: Backend::Native,
        }
    }
}

/// What runs a single stream (many streams always run on the lane engine).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Native code compiled by Cranelift, or the lane engine on one lane where Cranelift has
    /// no backend for this host.
    #[default]
    Native,
    /// The lane engine on one lane.
    Lanes,
}

/// The instruction set the kernel's loops are compiled for: the same source each time, so the
/// same results; chosen at run time from what the CPU has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// The widest this CPU has.
    Auto,
    /// The target's baseline (SSE2 on x86-64).
    Baseline,
    /// AVX2 with BMI2.
    Avx2,
    /// AVX-512 (F, DQ, VL, BW).
    Avx512,
}

impl Isa {
    /// Every instruction set this CPU can run, narrowest first.
    pub fn available() -> Vec<Isa> {
        let mut isas = vec![Isa::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx2") && has!("bmi1") && has!("bmi2") && has!("popcnt") && has!("lzcnt") {
                isas.push(Isa::Avx2);
                if has!("avx512f") && has!("avx512dq") && has!("avx512vl") && has!("avx512bw") {
                    isas.push(Isa::Avx512);
                }
            }
        }
        isas
    }

    /// The instruction set to use: `Auto` becomes the widest available; one the CPU lacks falls
    /// back to the baseline.
    pub fn resolve(self) -> Isa {
        let available = Isa::available();
        match self {
            Isa::Auto => *available.last().expect("the baseline"),
            isa if available.contains(&isa) => isa,
            _ => Isa::Baseline,
        }
    }
}

/// One stimulus stream in the kernel's form: input codes row by row, and the valid bits.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Stream {
    /// Input codes, `rows × inputs`, row-major, in [`Netlist::inputs`] order.
    pub codes: Vec<u64>,
    /// `in_valid` of each row.
    pub valid: Vec<bool>,
}

impl Stream {
    /// The rows of a stimulus.
    pub fn from_stimulus(stimulus: &Stimulus) -> Stream {
        Stream {
            codes: stimulus
                .rows
                .iter()
                .flat_map(|r| r.codes.iter().copied())
                .collect(),
            valid: stimulus.rows.iter().map(|r| r.valid).collect(),
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.valid.len()
    }
}

/// A stream fed to a run chunk by chunk, its results taken as they come out: a run of any
/// length then holds one chunk of rows and the results of that chunk at a time.
pub trait Feed {
    /// Appends the next rows to `chunk` (handed over empty, or holding every row fed before
    /// where the lane engine gathers the whole stream); `Ok(false)` when no rows are left.
    /// An error ends the run with it.
    fn next_chunk(&mut self, chunk: &mut Stream) -> Result<bool>;
    /// Takes the results delivered since the last call, in order: result `k` belongs to the
    /// `k`-th valid row fed; `out_cycles` holds their cycles, `outputs` their codes (`outputs`
    /// per result, in [`Netlist::outputs`] order). Called before each chunk and once at the end.
    fn take_results(&mut self, out_cycles: &[u64], outputs: &[u64]) -> Result<()>;
}

/// The rows of a run: a whole stream in memory, or a feed.
pub(crate) enum Rows<'a> {
    Whole(&'a Stream),
    Fed(&'a mut dyn Feed),
}

/// A netlist compiled for the kernel.
#[derive(Clone, Debug)]
pub struct Program {
    file: String,
    signals: usize,
    nodes: usize,
    inputs: Vec<(u32, u64)>,
    in_valid: u32,
    out_valid: u32,
    outputs: Vec<u32>,
    consts: Vec<(u32, u64)>,
    resets: Vec<(u32, u64)>,
    /// The ops on `u64` lane words.
    ops: Vec<Op>,
    /// The same ops on `u32` lane words, when every signal fits 32 bits and no op needs a wide
    /// path there that it does not need on `u64`.
    narrow: Option<Vec<Op>>,
    /// The ops compiled to native code, on first use (`None` where Cranelift has no backend
    /// for this host): for untraced runs, and storing every value for traced ones.
    native: [std::sync::OnceLock<Option<std::sync::Arc<native::Native>>>; 2],
    args: Vec<u32>,
    segments: Vec<Segment>,
    regs: Vec<RegOp>,
    /// The registers read one another in a loop: clock through a second buffer.
    two_phase: bool,
    /// Node and kind of each misfit counter.
    counters: Vec<(NodeId, Misfit)>,
    /// Segment of each misfit counter's op.
    counter_segment: Vec<usize>,
    drain_limit: u64,
    /// Ops (segment, op) to evaluate on each bubble row of a skipped stretch, so that misfits
    /// on the inputs' side are counted; `None` when the registers' next state may depend on a
    /// data input while `in_valid` is low, so that no stretch may be skipped.
    bubble: Option<Vec<(usize, usize)>>,
    /// Number of source groups told apart (the inputs' and the unread registers' included).
    groups: usize,
    /// Signals whose non-zero cycles each run counts ([`Program::counting`]).
    counted: Vec<u32>,
}

impl Program {
    /// Compiles a netlist.
    pub fn new(net: &Netlist) -> Program {
        let misfits = crate::netlist::ranges::can_misfit(net);
        let signals = net.signals.len();
        // Source groups: bit 0 the inputs; registers that logic reads grouped by their enable
        // (registers without one each on their own), so that a gated path (its own enable) is
        // its own segment. Registers only other registers (or the ports) read make no segment
        // stale: they share bit 1, which still tells that a register changed.
        let mut read_by_logic = vec![false; signals];
        for &n in &net.comb_order {
            for &s in &net.nodes[n].inputs {
                read_by_logic[s as usize] = true;
            }
        }
        let mut group_of_signal = vec![0u64; signals];
        let mut keys: Vec<(bool, u32)> = Vec::new();
        for &r in &net.registers {
            let node = &net.nodes[r];
            let Primitive::Reg(reg) = &node.kind else {
                unreachable!()
            };
            if !read_by_logic[node.output as usize] {
                group_of_signal[node.output as usize] = UNREAD_GROUP;
                continue;
            }
            let key = if reg.has_enable {
                (true, node.inputs[1])
            } else {
                (false, node.output)
            };
            let index = keys.iter().position(|&k| k == key).unwrap_or_else(|| {
                keys.push(key);
                keys.len() - 1
            });
            group_of_signal[node.output as usize] = 1 << (2 + index).min(MAX_GROUPS - 1);
        }
        group_of_signal[net.in_valid as usize] = INPUT_GROUP;
        for p in &net.inputs {
            group_of_signal[p.signal as usize] = INPUT_GROUP;
        }
        // Each combinational node's sources, in evaluation order.
        let mut sources = group_of_signal.clone();
        let mut consts = Vec::new();
        let mut comb = Vec::new();
        for &n in &net.comb_order {
            let node = &net.nodes[n];
            if let Primitive::Const(c) = &node.kind {
                consts.push((node.output, c.code));
                continue;
            }
            let mask = node.inputs.iter().fold(0, |m, &s| m | sources[s as usize]);
            sources[node.output as usize] = mask;
            comb.push(n);
        }
        // A linear extension of "reads": sources grow along every edge, and equal sources
        // keep their levelised order.
        comb.sort_by_key(|&n| {
            let m = sources[net.nodes[n].output as usize];
            (m.count_ones(), m, net.levels[n])
        });
        let mut constants = vec![None; signals];
        for &(signal, code) in &consts {
            constants[signal as usize] = Some(code);
        }
        let formats: Vec<crate::format::Format> = net.signals.iter().map(|s| s.format).collect();
        let narrow_signals = formats.iter().all(|f| f.width <= 32);
        let mut ops = Vec::new();
        let mut narrow = Vec::new();
        let mut narrow_args = Vec::new();
        let mut args = Vec::new();
        let mut counters = Vec::new();
        let mut segments: Vec<Segment> = Vec::new();
        for &n in &comb {
            let node = &net.nodes[n];
            let counter = misfits[n].then(|| {
                let misfit = node.kind.component().misfit();
                counters.push((n, misfit.expect("a node that can misfit names its misfit")));
                counters.len() as u32 - 1
            });
            let mask = sources[node.output as usize];
            let index = ops.len();
            let compile = |bits: u32, args: &mut Vec<u32>| {
                let c = op::Compile {
                    y: node.output,
                    counter,
                    may_misfit: misfits[n],
                    constants: &constants,
                    formats: &formats,
                    bits,
                };
                op::compile(&node.kind, &node.inputs, c, args)
            };
            ops.push(compile(64, &mut args));
            if narrow_signals {
                narrow.push(compile(32, &mut narrow_args));
            }
            match segments.last_mut() {
                Some(seg) if seg.sources == mask => seg.ops.end = index + 1,
                _ => segments.push(Segment {
                    ops: index..index + 1,
                    sources: mask,
                }),
            }
        }
        let (regs, two_phase) = clock_order(net, &group_of_signal);
        let resets = net
            .registers
            .iter()
            .map(|&r| {
                let Primitive::Reg(reg) = &net.nodes[r].kind else {
                    unreachable!("net.registers holds registers")
                };
                (net.nodes[r].output, reg.reset)
            })
            .collect();
        let mut program = Program {
            file: net.file.clone(),
            signals,
            nodes: net.nodes.len(),
            inputs: net
                .inputs
                .iter()
                .map(|p| (p.signal, p.format.mask()))
                .collect(),
            in_valid: net.in_valid,
            out_valid: net.out_valid,
            outputs: net.outputs.iter().map(|p| p.signal).collect(),
            consts,
            resets,
            narrow: None,
            native: Default::default(),
            ops,
            args,
            segments,
            regs,
            two_phase,
            counter_segment: Vec::new(),
            counters,
            drain_limit: net.registers.len() as u64 + 1,
            bubble: None,
            groups: (keys.len() + 2).min(MAX_GROUPS),
            counted: Vec::new(),
        };
        program.counter_segment = vec![0; program.counters.len()];
        for (s, seg) in program.segments.iter().enumerate() {
            for op in &program.ops[seg.ops.clone()] {
                if let Some(c) = op.counter() {
                    program.counter_segment[c as usize] = s;
                }
            }
        }
        program.bubble = program.bubble_plan(net);
        // Narrow lanes only where they cost no op a wide path (the operand lists are the same).
        let same_paths = narrow.len() == program.ops.len()
            && narrow
                .iter()
                .zip(&program.ops)
                .all(|(n, w)| n.is_wide() == w.is_wide());
        if narrow_signals && same_paths && narrow_args == program.args {
            program.narrow = Some(narrow);
        }
        program
    }

    /// The lane word many lanes run on: 32 or 64 bits.
    pub fn lane_bits(&self) -> u32 {
        if self.narrow.is_some() {
            32
        } else {
            64
        }
    }

    /// The ops a skipped stretch must still evaluate per row, if stretches may be skipped.
    fn bubble_plan(&self, net: &Netlist) -> Option<Vec<(usize, usize)>> {
        // Does a signal depend, through logic, on a data input (not `in_valid`)?
        let mut on_data = vec![false; self.signals];
        for p in &net.inputs {
            on_data[p.signal as usize] = true;
        }
        for &n in &net.comb_order {
            let node = &net.nodes[n];
            on_data[node.output as usize] = node.inputs.iter().any(|&s| on_data[s as usize]);
        }
        if on_data[net.out_valid as usize] {
            return None;
        }
        for reg in &self.regs {
            let en_data = reg.en.is_some_and(|e| on_data[e as usize]);
            let gated = reg.en == Some(net.in_valid);
            if en_data || (on_data[reg.d as usize] && !gated) {
                return None;
            }
        }
        // Misfit-counting ops on the inputs' side, and the input-side ops they read.
        let mut needed = vec![false; self.signals];
        let mut plan = Vec::new();
        for (s, seg) in self.segments.iter().enumerate().rev() {
            if seg.sources & INPUT_GROUP == 0 {
                continue;
            }
            for o in seg.ops.clone().rev() {
                let op = &self.ops[o];
                if op.counter().is_some() || needed[op.output() as usize] {
                    plan.push((s, o));
                    for s in op.reads(&self.args) {
                        needed[s as usize] = true;
                    }
                }
            }
        }
        plan.reverse();
        Some(plan)
    }

    /// Number of signals.
    pub fn signals(&self) -> usize {
        self.signals
    }

    /// Number of compiled ops (combinational nodes other than constants).
    pub fn ops(&self) -> usize {
        self.ops.len()
    }

    /// The compiled ops' names, in evaluation order.
    pub fn op_names(&self) -> Vec<&'static str> {
        self.ops.iter().map(Op::name).collect()
    }

    /// Whether the registers are clocked through a second buffer (they read one another in a
    /// loop).
    pub fn two_phase(&self) -> bool {
        self.two_phase
    }

    /// Number of source groups the segments are told apart by (at most 64: beyond that,
    /// registers of different enables share the last group and their logic is evaluated together).
    pub fn source_groups(&self) -> usize {
        self.groups
    }

    /// The program counting, in every run, the cycles in which each of `signals` is non-zero
    /// ([`Run::counts`], in this order): e.g. a flag that is 1 while a valid pixel holds a gated
    /// path. Stretches of bubbles are then stepped, not skipped; no result changes.
    pub fn counting(mut self, signals: Vec<u32>) -> Program {
        self.counted = signals;
        self
    }

    /// Number of segments the ops are grouped in.
    pub fn segments(&self) -> usize {
        self.segments.len()
    }

    /// Number of misfit counters kept (nodes that can saturate, wrap or read past an end).
    pub fn counters(&self) -> usize {
        self.counters.len()
    }

    /// Whether bubble stretches may be counted without stepping.
    pub fn can_skip_stretches(&self) -> bool {
        self.bubble.is_some()
    }

    /// Simulates one stimulus, with the reference simulator's interface and results: the
    /// drop-in replacement for [`crate::sim::run`].
    pub fn run(
        &self,
        stimulus: &Stimulus,
        trace: Option<&mut dyn Trace>,
        progress: Option<&indicatif::ProgressBar>,
        options: Options,
    ) -> Result<Outcome> {
        let stream = Stream::from_stimulus(stimulus);
        let run = self.run_single(&stream, trace, progress, options)?;
        Ok(run.into_outcome(&stream, self.outputs.len()))
    }

    /// The program's native code for untraced or `traced` runs, compiled on the first call;
    /// `None` where Cranelift has no backend for this host.
    fn native(&self, traced: bool) -> Option<&native::Native> {
        self.native[traced as usize]
            .get_or_init(|| native::Native::new(self, traced).map(std::sync::Arc::new))
            .as_deref()
    }

    /// Compiles the native code for untraced runs if not yet done; the time that took, in
    /// milliseconds (`None` where Cranelift has no backend for this host).
    pub fn native_compile_ms(&self) -> Option<f64> {
        self.native(false).map(native::Native::compile_ms)
    }

    /// What runs a single stream with `options`: the backend asked for, or the lane engine
    /// where native code cannot be had.
    pub fn single_backend(&self, options: Options) -> Backend {
        match options.backend {
            Backend::Native if self.native(false).is_some() => Backend::Native,
            _ => Backend::Lanes,
        }
    }

    /// One stream on one lane: native code, or the lane engine on one lane.
    fn run_single(
        &self,
        stream: &Stream,
        trace: Option<&mut dyn Trace>,
        progress: Option<&indicatif::ProgressBar>,
        options: Options,
    ) -> Result<Run> {
        match (options.backend, self.native(trace.is_some())) {
            (Backend::Native, Some(n)) => {
                native::run(self, n, Rows::Whole(stream), trace, progress, options)
            }
            _ => engine::run_single(self, stream, trace, progress, options),
        }
    }

    /// Simulates the stream `feed` gives, chunk by chunk, handing it the results as they come
    /// out: the same results, cycles, misfits and traced values as [`Program::run_stream`] on
    /// the whole stream, in memory bounded by the chunks. The returned [`Run`] holds no results
    /// (the feed has taken them). Where native code is not used, the lane engine gathers the
    /// whole stream first.
    pub fn run_feed(
        &self,
        feed: &mut dyn Feed,
        trace: Option<&mut dyn Trace>,
        progress: Option<&indicatif::ProgressBar>,
        options: Options,
    ) -> Result<Run> {
        if let (Backend::Native, Some(n)) = (options.backend, self.native(trace.is_some())) {
            return native::run(self, n, Rows::Fed(feed), trace, progress, options);
        }
        let mut stream = Stream::default();
        while feed.next_chunk(&mut stream)? {}
        let mut run = engine::run_single(self, &stream, trace, progress, options)?;
        feed.take_results(&run.out_cycles, &run.outputs)?;
        run.out_cycles.clear();
        run.outputs.clear();
        Ok(run)
    }

    /// Simulates one stream, compact results.
    pub fn run_stream(&self, stream: &Stream, options: Options) -> Result<Run> {
        self.run_single(stream, None, None, options)
    }

    /// Simulates one stream, telling `trace` about every cycle; compact results.
    pub fn trace_stream(
        &self,
        stream: &Stream,
        trace: &mut dyn Trace,
        options: Options,
    ) -> Result<Run> {
        self.run_single(stream, Some(trace), None, options)
    }

    /// Simulates `L` streams in lockstep on one core, one result per stream.
    pub fn run_lanes<const L: usize>(
        &self,
        streams: &[&Stream],
        options: Options,
    ) -> Vec<Result<Run>> {
        engine::run_lanes::<L>(self, streams, options)
    }

    /// Simulates many streams over rayon's thread pool: each in native code (more results a
    /// second per core than the lanes on the shipped pipelines, docs/native.md), or `LANES` at
    /// a time per core on the lane engine (`Backend::Lanes`, or where native code cannot be
    /// had). The results come back in stream order whatever the number of threads.
    pub fn run_batch(&self, streams: &[Stream], options: Options) -> Vec<Result<Run>> {
        use rayon::prelude::*;
        if let (Backend::Native, Some(n)) = (options.backend, self.native(false)) {
            return streams
                .par_iter()
                .map(|s| native::run(self, n, Rows::Whole(s), None, None, options))
                .collect();
        }
        streams
            .par_chunks(LANES)
            .flat_map_iter(|chunk| {
                let refs: Vec<&Stream> = chunk.iter().collect();
                engine::run_lanes::<LANES>(self, &refs, options)
            })
            .collect()
    }

    /// Streams [`Program::run_batch`] steps in lockstep, whose runs each report the ops the
    /// group evaluated (one evaluation serves them all): `LANES` on the lane engine, 1 in
    /// native code.
    pub fn batch_group(&self, options: Options) -> usize {
        match self.single_backend(options) {
            Backend::Native => 1,
            Backend::Lanes => LANES,
        }
    }

    /// Misfit counts per node from counters' totals.
    fn misfit_counts(&self, totals: impl Iterator<Item = u64>) -> Vec<MisfitCounts> {
        let mut misfits = vec![MisfitCounts::default(); self.nodes];
        for (&(node, kind), total) in self.counters.iter().zip(totals) {
            let f = &mut misfits[node];
            match kind {
                Misfit::Saturated => f.saturated += total,
                Misfit::Wrapped => f.wrapped += total,
                Misfit::Unmapped => f.unmapped += total,
            }
        }
        misfits
    }
}

/// Lanes per core in [`Program::run_batch`].
pub const LANES: usize = 16;

/// The clock-edge order: a register is written only after every register reading it has
/// read. Registers reading one another in a loop need a second buffer.
fn clock_order(net: &Netlist, group_of_signal: &[u64]) -> (Vec<RegOp>, bool) {
    let regs: Vec<RegOp> = net
        .registers
        .iter()
        .map(|&r| {
            let node = &net.nodes[r];
            let Primitive::Reg(reg) = &node.kind else {
                unreachable!()
            };
            RegOp {
                q: node.output,
                d: node.inputs[0],
                en: reg.has_enable.then(|| node.inputs[1]),
                group: group_of_signal[node.output as usize],
            }
        })
        .collect();
    // index of the register driving each signal
    let mut reg_of = vec![usize::MAX; net.signals.len()];
    for (i, r) in regs.iter().enumerate() {
        reg_of[r.q as usize] = i;
    }
    // readers[i]: registers that read register i's q; i must come after them.
    let mut pending_readers = vec![0usize; regs.len()];
    let mut read_by: Vec<Vec<usize>> = vec![Vec::new(); regs.len()];
    for (i, r) in regs.iter().enumerate() {
        for s in std::iter::once(r.d).chain(r.en) {
            let j = reg_of[s as usize];
            if j != usize::MAX && j != i {
                pending_readers[j] += 1;
                read_by[i].push(j);
            }
        }
    }
    let mut ready: Vec<usize> = (0..regs.len())
        .filter(|&i| pending_readers[i] == 0)
        .rev()
        .collect();
    // Among the registers ready, one with the last one's enable first, so that registers
    // sharing an enable (a stage) come in runs the native code tests the enable of once.
    let mut order: Vec<RegOp> = Vec::new();
    while !ready.is_empty() {
        let last_en = order.last().map(|r| r.en);
        let pick = ready
            .iter()
            .rposition(|&i| Some(regs[i].en) == last_en)
            .unwrap_or(ready.len() - 1);
        let i = ready.remove(pick);
        order.push(regs[i]);
        for &j in &read_by[i] {
            pending_readers[j] -= 1;
            if pending_readers[j] == 0 {
                ready.push(j);
            }
        }
    }
    if order.len() < regs.len() {
        (regs, true)
    } else {
        (order, false)
    }
}

impl Run {
    /// The reference simulator's form of the results.
    pub fn into_outcome(self, stream: &Stream, outputs: usize) -> Outcome {
        let rows = stream
            .valid
            .iter()
            .enumerate()
            .filter(|(_, &v)| v)
            .map(|(r, _)| r);
        let results = rows
            .zip(&self.out_cycles)
            .enumerate()
            .map(|(k, (row, &out_cycle))| ResultRow {
                row,
                in_cycle: row as u64,
                out_cycle,
                outputs: self.outputs[k * outputs..(k + 1) * outputs].to_vec(),
            })
            .collect();
        Outcome {
            results,
            cycles: self.cycles,
            misfits: self.misfits,
        }
    }
}
