//! Streaming runs: the stimulus generated or read in chunks straight into the kernel's code
//! columns, the results (CSV, error statistics) and the waveform written as they come out, so
//! that a run of any length holds one chunk of rows and the results in flight.
//!
//! The bytes are those of the in-memory path ([`crate::stimulus`] into [`Program::run`], then
//! [`crate::output::csv::write_results`] and [`Totals::of_outcome`]): the same rows, results,
//! summary and waveform, tested on the same stimuli.

use crate::error::{Error, Result};
use crate::format::Format;
use crate::kernel::{Feed, Options, Program, Stream};
use crate::metrics::ErrorStats;
use crate::netlist::Netlist;
use crate::output::csv::{write_f64, write_header, CountText, PortText};
use crate::reference::{self, Function};
use crate::sim::{MisfitCounts, Outcome, Trace};
use crate::stimulus::{self, CsvColumns, SplitMix64, Stimulus};
use std::collections::VecDeque;
use std::io::{BufRead, Read, Write};
use std::path::Path;
use std::sync::mpsc::{channel, sync_channel, Receiver, Sender, SyncSender};

/// Rows per chunk fed to the kernel. Each chunk is one hand-over between the threads, and on a
/// shared virtual machine a thread that waits for one may lose its CPU for a while: fewer,
/// larger chunks keep them busy (about 2 MiB of codes and values a chunk of two ports).
pub const CHUNK_ROWS: usize = 1 << 16;

/// The longest stimulus line read (a row of numbers needs far less).
pub const MAX_LINE_BYTES: usize = 1 << 16;

/// CSV bytes gathered before they are handed to the writer.
const CSV_BLOCK: usize = 1 << 16;

/// Where a streaming run's rows come from.
pub trait RowSource: Send {
    /// Appends up to `max` rows: codes and valid bits to `chunk`, the real values as given to
    /// `reals` (one per input port, in [`Netlist::inputs`] order). Returns the rows appended,
    /// 0 when none are left.
    fn fill(&mut self, max: usize, chunk: &mut Stream, reals: &mut Vec<f64>) -> Result<usize>;
    /// Rows clamped into their port's range so far.
    fn clamped(&self) -> usize {
        0
    }
}

/// Codes (and reals) drawn at a time by [`RandomRows`] before they are appended to a chunk.
const DRAW_BLOCK: usize = 1024;

/// [`stimulus::random`]'s rows, drawn as they are needed.
pub struct RandomRows {
    draw: stimulus::RandomDraw,
    rng: SplitMix64,
    left: usize,
}

impl RandomRows {
    /// `rows` rows from `seed`, the same as `stimulus::random(net, rows, seed)`.
    pub fn new(net: &Netlist, rows: usize, seed: u64) -> RandomRows {
        RandomRows {
            draw: stimulus::RandomDraw::new(net),
            rng: SplitMix64::new(seed),
            left: rows,
        }
    }
}

impl RowSource for RandomRows {
    fn fill(&mut self, max: usize, chunk: &mut Stream, reals: &mut Vec<f64>) -> Result<usize> {
        let rows = max.min(self.left);
        let width = self.draw.width();
        // Drawn a block at a time on the stack and appended: the chunk's buffers are not
        // zeroed first.
        let (mut codes, mut block) = ([0u64; DRAW_BLOCK], [0f64; DRAW_BLOCK]);
        let per_block = DRAW_BLOCK / width.max(1);
        if per_block == 0 {
            let (at, real_at) = (chunk.codes.len(), reals.len());
            chunk.codes.resize(at + rows * width, 0);
            reals.resize(real_at + rows * width, 0.0);
            let (codes, reals) = (&mut chunk.codes[at..], &mut reals[real_at..]);
            self.draw.rows(&mut self.rng, codes, reals);
        } else {
            chunk.codes.reserve(rows * width);
            reals.reserve(rows * width);
            let mut left = rows;
            while left > 0 {
                let n = left.min(per_block) * width;
                let (codes, block) = (&mut codes[..n], &mut block[..n]);
                self.draw.rows(&mut self.rng, codes, block);
                chunk.codes.extend_from_slice(codes);
                reals.extend_from_slice(block);
                left -= left.min(per_block);
            }
        }
        chunk.valid.resize(chunk.valid.len() + rows, true);
        self.left -= rows;
        Ok(rows)
    }
}

/// The rows of a stimulus held in memory.
pub struct StimulusRows<'s> {
    stimulus: &'s Stimulus,
    next: usize,
}

impl<'s> StimulusRows<'s> {
    /// Every row of `stimulus`, in order.
    pub fn new(stimulus: &'s Stimulus) -> StimulusRows<'s> {
        StimulusRows { stimulus, next: 0 }
    }
}

impl RowSource for StimulusRows<'_> {
    fn fill(&mut self, max: usize, chunk: &mut Stream, reals: &mut Vec<f64>) -> Result<usize> {
        let end = (self.next + max).min(self.stimulus.rows.len());
        for row in &self.stimulus.rows[self.next..end] {
            chunk.codes.extend_from_slice(&row.codes);
            chunk.valid.push(row.valid);
            reals.extend_from_slice(&row.reals);
        }
        let rows = end - self.next;
        self.next = end;
        Ok(rows)
    }

    fn clamped(&self) -> usize {
        self.stimulus.clamped
    }
}

/// A stimulus CSV read line by line ([`stimulus::parse_csv`]'s rows and errors, with no cap
/// on the number of rows).
pub struct CsvRows<'n, R: BufRead> {
    net: &'n Netlist,
    lines: Lines<R>,
    columns: CsvColumns,
    options: stimulus::CsvOptions,
    clamped: usize,
    rows: usize,
}

/// The data lines of a CSV, one at a time.
struct Lines<R: BufRead> {
    reader: R,
    file: String,
    line: String,
    /// 0-based number of the next line read.
    line_no: usize,
}

impl<R: BufRead> Lines<R> {
    /// Reads up to the next data line into `self.line`; its 0-based number, `None` at the end.
    fn next_data_line(&mut self) -> Result<Option<usize>> {
        loop {
            self.line.clear();
            let read = (&mut self.reader)
                .take(MAX_LINE_BYTES as u64 + 1)
                .read_line(&mut self.line)
                .map_err(|e| Error::io(Path::new(&self.file), "read the stimulus", e))?;
            if read == 0 {
                return Ok(None);
            }
            let n = self.line_no;
            if read > MAX_LINE_BYTES {
                return Err(Error::new(format!(
                    "line {} is longer than {MAX_LINE_BYTES} bytes",
                    n + 1
                ))
                .in_file(self.file.clone()));
            }
            self.line_no += 1;
            // As `str::lines` splits: without the `\n` and one `\r` before it.
            if self.line.ends_with('\n') {
                self.line.pop();
                if self.line.ends_with('\r') {
                    self.line.pop();
                }
            }
            if stimulus::is_data_line(&self.line) {
                return Ok(Some(n));
            }
        }
    }
}

impl<'n, R: BufRead> CsvRows<'n, R> {
    /// Reads the header from `reader`; `file` names it in errors.
    pub fn open(
        reader: R,
        file: &str,
        net: &'n Netlist,
        options: stimulus::CsvOptions,
    ) -> Result<CsvRows<'n, R>> {
        let mut lines = Lines {
            reader,
            file: file.to_string(),
            line: String::new(),
            line_no: 0,
        };
        let Some(header_line) = lines.next_data_line()? else {
            return Err(stimulus::empty_error(file));
        };
        let columns = CsvColumns::parse(&lines.line, header_line, file, net)?;
        Ok(CsvRows {
            net,
            lines,
            columns,
            options,
            clamped: 0,
            rows: 0,
        })
    }
}

impl<R: BufRead + Send> RowSource for CsvRows<'_, R> {
    fn fill(&mut self, max: usize, chunk: &mut Stream, reals: &mut Vec<f64>) -> Result<usize> {
        let width = self.net.inputs.len();
        for appended in 0..max {
            let Some(line_no) = self.lines.next_data_line()? else {
                return Ok(appended);
            };
            self.rows += 1;
            let at = chunk.codes.len();
            chunk.codes.resize(at + width, 0);
            reals.resize(at + width, 0.0);
            let (valid, clamped) = self.columns.parse_row(
                &self.lines.line,
                line_no,
                self.rows,
                &self.lines.file,
                self.net,
                self.options,
                &mut chunk.codes[at..],
                &mut reals[at..],
            )?;
            chunk.valid.push(valid);
            self.clamped += clamped as usize;
        }
        Ok(max)
    }

    fn clamped(&self) -> usize {
        self.clamped
    }
}

/// What a run gave, for its summary: the same figures from a streaming run and from a run in
/// memory ([`Totals::of_outcome`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Totals {
    /// Rows fed.
    pub rows: usize,
    /// Rows with `in_valid` high.
    pub valid_rows: usize,
    /// Rows with a value clamped into its port's range.
    pub clamped: usize,
    /// Cycles simulated.
    pub cycles: u64,
    /// Results delivered.
    pub results: usize,
    /// Shortest and longest latency of a result, in cycles.
    pub latency: Option<(u64, u64)>,
    /// Errors against the pipeline's exact function, where it names one.
    pub errors: Option<ErrorStats>,
    /// Input reals of the row with the largest relative error in the highlight.
    pub worst_highlight_inputs: Vec<f64>,
    /// Input reals of the row with the largest absolute error.
    pub worst_abs_inputs: Vec<f64>,
    /// Misfits per node.
    pub misfits: Vec<MisfitCounts>,
}

impl Totals {
    /// The figures of a run in memory.
    pub fn of_outcome(net: &Netlist, stimulus: &Stimulus, outcome: &Outcome) -> Totals {
        let mut measure = Measure::new(net);
        if let Some(first) = stimulus.rows.first() {
            measure.first_row(&first.reals);
        }
        for r in &outcome.results {
            let row = &stimulus.rows[r.row];
            measure.add(net, r.row, r.in_cycle, r.out_cycle, &row.reals, &r.outputs);
        }
        Totals {
            rows: stimulus.rows.len(),
            valid_rows: stimulus.valid_rows(),
            clamped: stimulus.clamped,
            cycles: outcome.cycles,
            misfits: outcome.misfits.clone(),
            ..measure.into_totals()
        }
    }
}

/// The figures gathered result by result.
struct Measure {
    totals: Totals,
    /// The reference's arguments, for the result being added.
    args: Vec<f64>,
    /// The exact value of each output the reference covers, for the result just added.
    exact: Vec<f64>,
    /// Shortest and longest latency so far (`u64::MAX` and 0 before the first result).
    latency: (u64, u64),
    /// The reference, when it has one output of one or two arguments: measured by a loop
    /// made for it ([`Measure::one_rows`]).
    one: Option<One>,
}

/// What [`Measure::one_rows`] gathers: the statistics copied out of the [`Measure`], the rest
/// borrowed.
struct OneAcc<'m> {
    /// The statistics, copied out for the walk (so that they stay in registers) and back.
    stats: ErrorStats,
    worst_highlight_inputs: &'m mut Vec<f64>,
    worst_abs_inputs: &'m mut Vec<f64>,
    latency: (u64, u64),
}

impl OneAcc<'_> {
    /// Adds one result as [`Measure::add`] does: its row, the cycle it came out, the exact and
    /// approximate values, the row's reals.
    #[inline(always)]
    fn add(&mut self, row: usize, out_cycle: u64, exact: f64, approx: f64, reals: &[f64]) {
        self.add_latency(row, out_cycle);
        self.stats.add(row, exact, approx);
        keep_worst_inputs(
            &self.stats,
            row,
            reals,
            self.worst_highlight_inputs,
            self.worst_abs_inputs,
        );
    }

    /// Adds one result as [`OneAcc::add`] does, for an approximation of 0 and a negligible
    /// exact value ([`ErrorStats::add_negligible`]): no worst case changes, so neither do the
    /// worst rows' inputs.
    #[inline(always)]
    fn add_negligible(&mut self, row: usize, out_cycle: u64) {
        self.add_latency(row, out_cycle);
        self.stats.add_negligible();
    }

    /// Widens the latency range by row `row`'s, whose result came out at `out_cycle`.
    #[inline(always)]
    fn add_latency(&mut self, row: usize, out_cycle: u64) {
        let took = out_cycle - row as u64;
        self.latency = (self.latency.0.min(took), self.latency.1.max(took));
    }
}

/// Keeps `reals` as the worst rows' inputs where row `row`, just added to `stats`, is one.
#[inline(always)]
fn keep_worst_inputs(
    stats: &ErrorStats,
    row: usize,
    reals: &[f64],
    highlight: &mut Vec<f64>,
    abs: &mut Vec<f64>,
) {
    // A worst row changes only to a later row: the one just added.
    for (worst, inputs) in [
        (stats.max_rel_highlight.row, highlight),
        (stats.max_abs.row, abs),
    ] {
        if worst == row {
            inputs.clear();
            inputs.extend_from_slice(reals);
        }
    }
}

/// A reference of one output and one or two arguments (cos^n, 2^x), bound to its ports once.
#[derive(Clone, Copy)]
struct One {
    function: Function,
    /// Input port of each argument (the first twice for a function of one).
    args: [usize; 2],
    /// Output port of the result.
    out: usize,
    format: Format,
    /// The format is unsigned and narrower than 64 bits: a code's value is its integer times
    /// `lsb`.
    unsigned: bool,
    /// The value of the format's least significant bit.
    lsb: f64,
}

impl One {
    /// The value of result code `code`: [`Format::real_of`]'s.
    #[inline(always)]
    fn real_of(&self, code: u64) -> f64 {
        if self.unsigned {
            (code as i64) as f64 * self.lsb
        } else {
            self.format.real_of(code)
        }
    }
}

impl Measure {
    fn new(net: &Netlist) -> Measure {
        let reference = net.reference.as_ref();
        let one =
            reference.and_then(
                |r| match (r.function, r.args.as_slice(), r.outs.as_slice()) {
                    (Function::CosPow, &[cos, n], &[out]) => Some((r.function, [cos, n], out)),
                    (Function::Exp2, &[x], &[out]) => Some((r.function, [x, x], out)),
                    _ => None,
                },
            );
        Measure {
            totals: Totals {
                errors: reference.map(|_| ErrorStats::default()),
                ..Totals::default()
            },
            args: vec![0.0; reference.map_or(0, |r| r.args.len())],
            exact: vec![0.0; reference.map_or(0, |r| r.outs.len())],
            latency: (u64::MAX, 0),
            one: one.map(|(function, args, out)| {
                let format = net.outputs[out].format;
                One {
                    function,
                    args,
                    out,
                    format,
                    unsigned: !format.signed && format.width < 64,
                    lsb: crate::format::pow2(-format.frac),
                }
            }),
        }
    }

    /// Measures `chunk`'s valid rows from row `at` on as [`measure_chunk`] does, for a
    /// reference of one output: each result's figures as [`Measure::add`] gives them, with the
    /// exact function chosen once and nothing looked up per row.
    #[inline(always)]
    fn one_rows(
        &mut self,
        one: One,
        net: &Netlist,
        walk: Walk<'_>,
        exact: impl Fn(&[f64]) -> f64,
        log2_bound: impl Fn(&[f64]) -> f64,
    ) -> (usize, usize) {
        let Measure {
            totals, latency, ..
        } = self;
        let Totals {
            results,
            errors,
            worst_highlight_inputs,
            worst_abs_inputs,
            ..
        } = totals;
        let stats = (*errors).expect("a reference has its statistics");
        let mut acc = OneAcc {
            stats,
            worst_highlight_inputs,
            worst_abs_inputs,
            latency: *latency,
        };
        let walked = match walk {
            Walk {
                chunk,
                at,
                out_cycles,
                outputs,
                lines: None,
            } => {
                // No table: the rows and the results in step, nothing indexed. A reference
                // has an argument and an output: neither width is 0.
                let (width, n_out) = (net.inputs.len(), net.outputs.len());
                let mut rows = chunk.stream.valid[at..]
                    .iter()
                    .zip(chunk.reals[at * width..].chunks_exact(width));
                let mut results = out_cycles.iter().zip(outputs.chunks_exact(n_out));
                let (mut next, mut k) = (at, 0);
                'rows: loop {
                    // Rows up to the next that needs the exact function, in a loop of their
                    // own (the few figures they change stay in registers).
                    let (row, out_cycle, approx, reals) = loop {
                        if k == out_cycles.len() {
                            break 'rows;
                        }
                        let Some((&valid, reals)) = rows.next() else {
                            break 'rows;
                        };
                        next += 1;
                        if !valid {
                            continue;
                        }
                        let (&out_cycle, outs) = results.next().expect("a result left");
                        k += 1;
                        let (row, approx) = (chunk.first + next - 1, one.real_of(outs[one.out]));
                        // An approximation of 0 (beyond the highlight's fall-off) against an
                        // exact value bounded below the negligible, with an octave left for
                        // the exact function's rounding: the same figures, to the bit,
                        // without the exact function.
                        if approx == 0.0
                            && log2_bound(reals) < (acc.stats.negligible_log2() - 1) as f64
                        {
                            acc.add_negligible(row, out_cycle);
                        } else {
                            break (row, out_cycle, approx, reals);
                        }
                    };
                    acc.add(row, out_cycle, exact(reals), approx, reals);
                }
                (next, k)
            }
            walk => walk.rows(net, |row, out_cycle, reals, outs, lines| {
                let (exact, approx) = (exact(reals), one.real_of(outs[one.out]));
                acc.add(row, out_cycle, exact, approx, reals);
                if let Some(lines) = lines {
                    lines.exact.push(exact);
                }
            }),
        };
        *latency = acc.latency;
        *errors = Some(acc.stats);
        *results += walked.1;
        walked
    }

    /// Adds one result; returns the exact function's value of each output it covers, where the
    /// pipeline names one.
    #[inline]
    fn add(
        &mut self,
        net: &Netlist,
        row: usize,
        in_cycle: u64,
        out_cycle: u64,
        reals: &[f64],
        outputs: &[u64],
    ) -> Option<&[f64]> {
        let t = &mut self.totals;
        t.results += 1;
        let latency = out_cycle - in_cycle;
        self.latency = (self.latency.0.min(latency), self.latency.1.max(latency));
        let (reference, stats) = net.reference.as_ref().zip(t.errors.as_mut())?;
        for (arg, &a) in self.args.iter_mut().zip(&reference.args) {
            *arg = reals[a];
        }
        // Every output the reference covers (a shading pipeline's r, g, b) is one measurement.
        if let ([o], [exact]) = (reference.outs.as_slice(), self.exact.as_mut_slice()) {
            // One output (cos^n, 2^x): its value alone.
            *exact = reference.function.eval_output(&self.args, 0);
            stats.add(row, *exact, net.outputs[*o].format.real_of(outputs[*o]));
        } else {
            reference.function.eval_all(&self.args, &mut self.exact);
            for (&o, &exact) in reference.outs.iter().zip(&self.exact) {
                stats.add(row, exact, net.outputs[o].format.real_of(outputs[o]));
            }
        }
        keep_worst_inputs(
            stats,
            row,
            reals,
            &mut t.worst_highlight_inputs,
            &mut t.worst_abs_inputs,
        );
        Some(&self.exact)
    }

    /// Row 0's reals: the worst rows before any error has been seen.
    fn first_row(&mut self, reals: &[f64]) {
        self.totals.worst_highlight_inputs = reals.to_vec();
        self.totals.worst_abs_inputs = reals.to_vec();
    }

    fn into_totals(self) -> Totals {
        Totals {
            latency: (self.totals.results > 0).then_some(self.latency),
            ..self.totals
        }
    }
}

/// A chunk of rows as the source gave them: the kernel's codes and valid bits, and the reals.
#[derive(Default)]
struct Rows {
    /// Index of the chunk's first row in the stream.
    first: usize,
    stream: Stream,
    reals: Vec<f64>,
}

/// What the kernel's thread hands the measuring thread, in the order it happens.
enum Message {
    /// Rows fed to the kernel (their copy: the kernel keeps its own).
    Rows(Rows),
    /// Results delivered: their cycles and output codes, for the oldest valid rows pending.
    Results { cycles: Vec<u64>, outputs: Vec<u64> },
    /// The run ended well: write the rest of the table.
    Done,
}

/// Chunks drawn ahead of the kernel (and messages queued for the measuring thread): enough to
/// keep every thread busy, few enough to bound the memory.
const QUEUED: usize = 2;

/// The kernel's feed: chunks from the drawing thread, results to the measuring thread.
struct SimFeed {
    rows: Receiver<Result<Rows>>,
    /// Whether the measuring thread needs the rows' codes (for the table).
    codes: bool,
    measure: SyncSender<Message>,
    /// Emptied result buffers, back from the measuring thread.
    spare_results: Receiver<(Vec<u64>, Vec<u64>)>,
}

/// The measuring thread stopped early (on an error it reports itself).
fn measuring_stopped() -> Error {
    Error::new("the results could not be written")
}

impl Feed for SimFeed {
    fn next_chunk(&mut self, chunk: &mut Stream) -> Result<bool> {
        // The drawing thread only stops early on an error, which it sends first.
        let Ok(rows) = self.rows.recv() else {
            return Ok(false);
        };
        let mut rows = rows?;
        if rows.stream.valid.is_empty() {
            return Ok(false);
        }
        if chunk.valid.is_empty() {
            // The native loop's chunk comes in empty: it takes the drawn codes and gives its
            // buffers to the copy the measuring thread receives (the valid bits, and the codes
            // for the table).
            std::mem::swap(chunk, &mut rows.stream);
            if self.codes {
                rows.stream.codes.extend_from_slice(&chunk.codes);
            }
            rows.stream.valid.extend_from_slice(&chunk.valid);
        } else {
            // The lane engine gathers every chunk into one stream.
            chunk.codes.extend_from_slice(&rows.stream.codes);
            chunk.valid.extend_from_slice(&rows.stream.valid);
        }
        self.measure
            .send(Message::Rows(rows))
            .map_err(|_| measuring_stopped())?;
        Ok(true)
    }

    fn take_results(&mut self, out_cycles: &[u64], outputs: &[u64]) -> Result<()> {
        if out_cycles.is_empty() {
            return Ok(());
        }
        let (mut cycles, mut codes) = self.spare_results.try_recv().unwrap_or_default();
        cycles.extend_from_slice(out_cycles);
        codes.extend_from_slice(outputs);
        self.measure
            .send(Message::Results {
                cycles,
                outputs: codes,
            })
            .map_err(|_| measuring_stopped())
    }
}

/// Draws chunks from `source` until it has none left (an empty chunk) or fails.
fn draw(
    source: &mut dyn RowSource,
    chunk_rows: usize,
    to_kernel: SyncSender<Result<Rows>>,
    spare: Receiver<Rows>,
) {
    let mut first = 0;
    loop {
        let mut rows = spare.try_recv().unwrap_or_default();
        rows.stream.codes.clear();
        rows.stream.valid.clear();
        rows.reals.clear();
        rows.first = first;
        let drawn = source.fill(chunk_rows, &mut rows.stream, &mut rows.reals);
        let last = !matches!(drawn, Ok(n) if n > 0);
        first += *drawn.as_ref().unwrap_or(&0);
        if to_kernel.send(drawn.map(|_| rows)).is_err() || last {
            return;
        }
    }
}

/// The measuring thread's state: the chunks whose valid rows still wait for their results,
/// the figures, the table.
struct Measuring<'a> {
    net: &'a Netlist,
    width: usize,
    /// Chunks fed whose valid rows have not all had their results, oldest first.
    chunks: VecDeque<Rows>,
    /// The next row of the oldest chunk to look at for a result.
    next: usize,
    /// Chunks whose rows all had their results, back to the drawing thread.
    spare_rows: Sender<Rows>,
    rows: usize,
    valid_rows: usize,
    measure: Measure,
    /// The results table's lines being gathered, and where they go, when it is written.
    table: Option<TableFeed>,
}

/// The lines of the results table, handed from the measuring thread to the writing thread:
/// each result's input codes, output codes, exact values and cycle, in order.
#[derive(Default)]
struct TableLines {
    codes: Vec<u64>,
    outputs: Vec<u64>,
    exact: Vec<f64>,
    cycles: Vec<u64>,
}

/// What the measuring thread hands the writing thread, in order.
enum Table {
    /// Lines to write.
    Lines(TableLines),
    /// The run ended well: write the rest and flush.
    Done,
}

/// The measuring thread's end of the table: the lines gathered, the channel to the writing
/// thread, and the emptied line buffers coming back.
struct TableFeed {
    lines: TableLines,
    to_writer: SyncSender<Table>,
    spare: Receiver<TableLines>,
}

impl TableFeed {
    /// Hands the lines gathered to the writing thread.
    fn send(&mut self, table: Table) -> Result<()> {
        self.to_writer.send(table).map_err(|_| measuring_stopped())
    }

    fn send_lines(&mut self) -> Result<()> {
        if self.lines.cycles.is_empty() {
            return Ok(());
        }
        let spare = self.spare.try_recv().unwrap_or_default();
        let lines = std::mem::replace(&mut self.lines, spare);
        self.send(Table::Lines(lines))
    }
}

/// The results CSV, formatted into a buffer handed over in blocks.
struct CsvOut<'w> {
    out: &'w mut (dyn Write + Send),
    path: &'w Path,
    buf: Vec<u8>,
    /// The `value,code,` text of each input port's codes, then each output port's.
    ports: Vec<PortText>,
    cycle: CountText,
}

impl CsvOut<'_> {
    fn error(&self, e: std::io::Error) -> Error {
        Error::io(self.path, "write", e)
    }

    /// Appends one result's line; hands the buffer to the writer once it holds a block.
    #[inline]
    fn line(&mut self, codes: &[u64], outputs: &[u64], exact: &[f64], cycle: u64) -> Result<()> {
        let buf = &mut self.buf;
        let (inputs, outs) = self.ports.split_at_mut(codes.len());
        for (text, &code) in inputs.iter_mut().zip(codes) {
            text.write(code, buf);
        }
        for (text, &code) in outs.iter_mut().zip(outputs) {
            text.write(code, buf);
        }
        for &exact in exact {
            write_f64(exact, buf);
            buf.push(b',');
        }
        self.cycle.write(cycle, buf);
        buf.push(b'\n');
        if buf.len() >= CSV_BLOCK {
            let written = self.out.write_all(buf);
            buf.clear();
            written.map_err(|e| self.error(e))?;
        }
        Ok(())
    }
}

impl Measuring<'_> {
    /// Takes the messages until the kernel's thread is done; ends the table when it says so.
    /// Emptied result buffers go back to the kernel's thread (`spare_results`).
    fn run(
        &mut self,
        messages: Receiver<Message>,
        spare_results: Sender<(Vec<u64>, Vec<u64>)>,
    ) -> Result<()> {
        let taken = self.take(messages, spare_results);
        // The writing thread stops when its channel closes (at once, if the run failed).
        self.table = None;
        taken
    }

    fn take(
        &mut self,
        messages: Receiver<Message>,
        spare_results: Sender<(Vec<u64>, Vec<u64>)>,
    ) -> Result<()> {
        for message in messages {
            match message {
                Message::Rows(rows) => self.rows(rows),
                Message::Results {
                    mut cycles,
                    mut outputs,
                } => {
                    self.results(&cycles, &outputs)?;
                    cycles.clear();
                    outputs.clear();
                    // The kernel's thread may have finished: the buffers are then dropped.
                    let _ = spare_results.send((cycles, outputs));
                }
                Message::Done => {
                    if let Some(table) = &mut self.table {
                        table.send(Table::Done)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn rows(&mut self, rows: Rows) {
        let valid = &rows.stream.valid;
        if self.rows == 0 && !valid.is_empty() {
            self.measure.first_row(&rows.reals[..self.width]);
        }
        self.rows += valid.len();
        self.valid_rows += valid.iter().filter(|&&v| v).count();
        self.chunks.push_back(rows);
    }

    /// Result `k` belongs to the `k`-th valid row fed after those already measured.
    fn results(&mut self, out_cycles: &[u64], outputs: &[u64]) -> Result<()> {
        let n_out = self.net.outputs.len();
        let mut k = 0;
        while k < out_cycles.len() {
            let chunk = self.chunks.front().expect("a chunk fed for every result");
            if self.next == chunk.stream.valid.len() {
                let done = self.chunks.pop_front().expect("a chunk");
                // The drawing thread may have finished: the chunk is then dropped.
                let _ = self.spare_rows.send(done);
                self.next = 0;
                continue;
            }
            let (next, taken) = measure_chunk(
                self.net,
                chunk,
                self.next,
                &out_cycles[k..],
                &outputs[k * n_out..],
                &mut self.measure,
                self.table.as_mut().map(|t| &mut t.lines),
            );
            self.next = next;
            k += taken;
        }
        match &mut self.table {
            Some(table) => {
                // The results' cycles and output codes, as they came, one line each.
                table.lines.cycles.extend_from_slice(out_cycles);
                table.lines.outputs.extend_from_slice(outputs);
                table.send_lines()
            }
            None => Ok(()),
        }
    }
}

/// Measures the results `out_cycles` (their `outputs`) of `chunk`'s valid rows from row `at`
/// on, up to the chunk's end or the last result, gathering their table lines in `lines`; the
/// row to look at next, and the results taken.
fn measure_chunk(
    net: &Netlist,
    chunk: &Rows,
    at: usize,
    out_cycles: &[u64],
    outputs: &[u64],
    measure: &mut Measure,
    lines: Option<&mut TableLines>,
) -> (usize, usize) {
    let walk = Walk {
        chunk,
        at,
        out_cycles,
        outputs,
        lines,
    };
    match measure.one {
        Some(
            one @ One {
                function: Function::CosPow,
                args: [cos, n],
                ..
            },
        ) => measure.one_rows(
            one,
            net,
            walk,
            |reals| reference::cos_pow(reals[cos], reals[n]),
            |reals| reference::cos_pow_log2_bound(reals[cos], reals[n]),
        ),
        Some(
            one @ One {
                function: Function::Exp2,
                args: [x, _],
                ..
            },
        ) => measure.one_rows(
            one,
            net,
            walk,
            |reals| reals[x].exp2(),
            |reals| reference::exp2_log2_bound(reals[x]),
        ),
        _ => walk.rows(net, |row, out_cycle, reals, outs, lines| {
            let exact = measure.add(net, row, row as u64, out_cycle, reals, outs);
            if let Some(lines) = lines {
                lines.exact.extend_from_slice(exact.unwrap_or(&[]));
            }
        }),
    }
}

/// The valid rows of a chunk from row `at` on, paired with their results in order.
struct Walk<'a> {
    chunk: &'a Rows,
    at: usize,
    out_cycles: &'a [u64],
    outputs: &'a [u64],
    lines: Option<&'a mut TableLines>,
}

impl Walk<'_> {
    /// Calls `add` on each valid row with a result (its index in the stream, its result's
    /// cycle, its reals, its output codes, and the table lines, when they are gathered), up
    /// to the chunk's end or the last result, gathering every row's input codes in the table
    /// lines; the row to look at next, and the results taken.
    #[inline(always)]
    fn rows(
        self,
        net: &Netlist,
        mut add: impl FnMut(usize, u64, &[f64], &[u64], Option<&mut TableLines>),
    ) -> (usize, usize) {
        let Walk {
            chunk,
            mut at,
            out_cycles,
            outputs,
            mut lines,
        } = self;
        let width = net.inputs.len();
        let n_out = net.outputs.len();
        let valid = &chunk.stream.valid;
        let codes = &chunk.stream.codes;
        let mut k = 0;
        // The first row of the run of valid rows whose codes are not yet in `lines`.
        let mut run = at;
        while at < valid.len() && k < out_cycles.len() {
            if !valid[at] {
                if let Some(lines) = lines.as_deref_mut() {
                    lines
                        .codes
                        .extend_from_slice(&codes[run * width..at * width]);
                }
                at += 1;
                run = at;
                continue;
            }
            let reals = &chunk.reals[at * width..(at + 1) * width];
            let outs = &outputs[k * n_out..(k + 1) * n_out];
            add(
                chunk.first + at,
                out_cycles[k],
                reals,
                outs,
                lines.as_deref_mut(),
            );
            at += 1;
            k += 1;
        }
        if let Some(lines) = lines {
            lines
                .codes
                .extend_from_slice(&codes[run * width..at * width]);
        }
        (at, k)
    }
}

/// Writes the lines the measuring thread hands over until it says the run is done (or stops);
/// emptied line buffers go back to it (`spare`).
fn write_table(
    csv: &mut CsvOut<'_>,
    net: &Netlist,
    tables: Receiver<Table>,
    spare: Sender<TableLines>,
) -> Result<()> {
    let (width, n_out) = (net.inputs.len(), net.outputs.len());
    let n_exact = net.reference.as_ref().map_or(0, |r| r.outs.len());
    for table in tables {
        match table {
            Table::Lines(mut lines) => {
                for (r, &cycle) in lines.cycles.iter().enumerate() {
                    let codes = &lines.codes[r * width..(r + 1) * width];
                    let outputs = &lines.outputs[r * n_out..(r + 1) * n_out];
                    let exact = &lines.exact[r * n_exact..(r + 1) * n_exact];
                    csv.line(codes, outputs, exact, cycle)?;
                }
                lines.codes.clear();
                lines.outputs.clear();
                lines.exact.clear();
                lines.cycles.clear();
                // The measuring thread may have finished: the buffers are then dropped.
                let _ = spare.send(lines);
            }
            Table::Done => {
                let written = csv.out.write_all(&csv.buf).and_then(|()| csv.out.flush());
                return written.map_err(|e| csv.error(e));
            }
        }
    }
    Ok(())
}

/// Simulates the rows of `source` on the kernel, writing the results table to `csv` (the
/// writer, and the path that names it in errors) and every
/// cycle to `trace` as they come; the run's figures. Holds a few chunks of [`CHUNK_ROWS`] rows
/// and the results in flight at a time.
///
/// Threads work in a pipeline: one draws (or reads) the rows, the calling thread simulates
/// them (and writes the waveform), one measures the results against the exact function, and,
/// with a table, one formats and writes it. Each takes its input in order, so the bytes and
/// figures are the same whatever the threads' timing.
pub fn run(
    program: &Program,
    net: &Netlist,
    source: &mut dyn RowSource,
    csv: Option<(&mut (dyn Write + Send), &Path)>,
    trace: Option<&mut dyn Trace>,
    progress: Option<&indicatif::ProgressBar>,
    options: Options,
) -> Result<Totals> {
    let csv = match csv {
        Some((out, path)) => {
            let mut buf = Vec::with_capacity(CSV_BLOCK + 4096);
            write_header(&mut buf, net).expect("writing to memory");
            let ports = net.inputs.iter().chain(&net.outputs);
            let ports = PortText::for_ports(ports.map(|p| p.format));
            Some(CsvOut {
                out,
                path,
                buf,
                ports,
                cycle: CountText::default(),
            })
        }
        None => None,
    };
    let (to_kernel, rows) = sync_channel(QUEUED);
    let (spare_rows, spare_rows_rx) = channel();
    let (to_measure, messages) = sync_channel(QUEUED);
    let (spare_results_tx, spare_results) = channel();
    let codes = csv.is_some();
    let (to_writer, tables) = sync_channel(QUEUED);
    let (spare_lines_tx, spare_lines) = channel();
    let mut measuring = Measuring {
        net,
        width: net.inputs.len(),
        chunks: VecDeque::new(),
        next: 0,
        spare_rows,
        rows: 0,
        valid_rows: 0,
        measure: Measure::new(net),
        table: csv.is_some().then(|| TableFeed {
            lines: TableLines::default(),
            to_writer,
            spare: spare_lines,
        }),
    };
    let (ran, measured, written) = std::thread::scope(|s| {
        s.spawn(|| draw(source, CHUNK_ROWS, to_kernel, spare_rows_rx));
        let writing =
            csv.map(|mut csv| s.spawn(move || write_table(&mut csv, net, tables, spare_lines_tx)));
        let measuring = s.spawn(|| measuring.run(messages, spare_results_tx));
        let mut feed = SimFeed {
            rows,
            codes,
            measure: to_measure,
            spare_results,
        };
        let ran = program.run_feed(&mut feed, trace, progress, options);
        if ran.is_ok() {
            // The measuring thread may have stopped on an error, which it returns.
            let _ = feed.measure.send(Message::Done);
        }
        // Dropping the feed's ends stops the other threads.
        drop(feed);
        let measured = measuring
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        let written = writing.map(|w| {
            w.join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        });
        (ran, measured, written)
    });
    // An error writing the table came first: the other threads stop when they see it.
    written.unwrap_or(Ok(()))?;
    measured?;
    let run = ran?;
    Ok(Totals {
        rows: measuring.rows,
        valid_rows: measuring.valid_rows,
        clamped: source.clamped(),
        cycles: run.cycles,
        misfits: run.misfits,
        ..measuring.measure.into_totals()
    })
}
