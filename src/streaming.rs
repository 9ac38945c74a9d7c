//! Streaming runs: the stimulus generated or read in chunks straight into the kernel's code
//! columns, the results (CSV, error statistics) and the waveform written as they come out, so
//! that a run of any length holds one chunk of rows and the results in flight.
//!
//! The bytes are those of the in-memory path ([`crate::stimulus`] into [`Program::run`], then
//! [`crate::output::csv::write_results`] and [`Totals::of_outcome`]): the same rows, results,
//! summary and waveform, tested on the same stimuli.

use crate::error::{Error, Result};
use crate::kernel::{Feed, Options, Program, Stream};
use crate::metrics::ErrorStats;
use crate::netlist::Netlist;
use crate::output::csv::{write_f64, write_header};
use crate::sim::{MisfitCounts, Outcome, Trace};
use crate::stimulus::{self, CsvColumns, SplitMix64, Stimulus};
use std::collections::VecDeque;
use std::io::{BufRead, Read, Write};
use std::path::Path;
use std::sync::mpsc::{channel, sync_channel, Receiver, Sender, SyncSender};

/// Rows per chunk fed to the kernel.
pub const CHUNK_ROWS: usize = 1 << 14;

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
        for _ in 0..rows {
            self.draw.row(&mut self.rng, &mut chunk.codes, reals);
            chunk.valid.push(true);
        }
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
    args: Vec<f64>,
    /// The exact value of each output the reference covers, for the result just added.
    exact: Vec<f64>,
}

impl Measure {
    fn new(net: &Netlist) -> Measure {
        Measure {
            totals: Totals {
                errors: net.reference.as_ref().map(|_| ErrorStats::default()),
                ..Totals::default()
            },
            args: Vec::new(),
            exact: Vec::new(),
        }
    }

    /// Adds one result; returns the exact function's value of each output it covers, where the
    /// pipeline names one.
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
        t.latency = Some(match t.latency {
            Some((lo, hi)) => (lo.min(latency), hi.max(latency)),
            None => (latency, latency),
        });
        let (reference, stats) = net.reference.as_ref().zip(t.errors.as_mut())?;
        self.args.clear();
        self.args.extend(reference.args.iter().map(|&a| reals[a]));
        self.exact.clear();
        // Every output the reference covers (a shading pipeline's r, g, b) is one measurement.
        for (k, &o) in reference.outs.iter().enumerate() {
            let exact = reference.function.eval_output(&self.args, k);
            stats.add(row, exact, net.outputs[o].format.real_of(outputs[o]));
            self.exact.push(exact);
        }
        // A worst row changes only to a later row: the one just added.
        if stats.max_rel_highlight.row == row {
            t.worst_highlight_inputs.clear();
            t.worst_highlight_inputs.extend_from_slice(reals);
        }
        if stats.max_abs.row == row {
            t.worst_abs_inputs.clear();
            t.worst_abs_inputs.extend_from_slice(reals);
        }
        Some(&self.exact)
    }

    /// Row 0's reals: the worst rows before any error has been seen.
    fn first_row(&mut self, reals: &[f64]) {
        self.totals.worst_highlight_inputs = reals.to_vec();
        self.totals.worst_abs_inputs = reals.to_vec();
    }

    fn into_totals(self) -> Totals {
        self.totals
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
    csv: Option<CsvOut<'a>>,
}

/// The results CSV, formatted into a buffer handed over in blocks.
struct CsvOut<'w> {
    out: &'w mut (dyn Write + Send),
    path: &'w Path,
    buf: Vec<u8>,
}

impl CsvOut<'_> {
    fn error(&self, e: std::io::Error) -> Error {
        Error::io(self.path, "write", e)
    }
}

fn write_code(code: u64, buf: &mut Vec<u8>) {
    buf.extend_from_slice(itoa::Buffer::new().format(code).as_bytes());
}

impl Measuring<'_> {
    /// Takes the messages until the kernel's thread is done; ends the table when it says so.
    /// Emptied result buffers go back to the kernel's thread (`spare_results`).
    fn run(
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
                    if let Some(csv) = &mut self.csv {
                        let written = csv.out.write_all(&csv.buf).and_then(|()| csv.out.flush());
                        written.map_err(|e| csv.error(e))?;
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

    fn results(&mut self, out_cycles: &[u64], outputs: &[u64]) -> Result<()> {
        let net = self.net;
        let width = self.width;
        let n_out = net.outputs.len();
        for (k, &out_cycle) in out_cycles.iter().enumerate() {
            // Result `k` belongs to the next valid row fed.
            let chunk = loop {
                let chunk = &self.chunks[0];
                match chunk.stream.valid.get(self.next) {
                    Some(true) => break chunk,
                    Some(false) => self.next += 1,
                    None => {
                        let done = self.chunks.pop_front().expect("a chunk");
                        // The drawing thread may have finished: the chunk is then dropped.
                        let _ = self.spare_rows.send(done);
                        self.next = 0;
                    }
                }
            };
            let at = self.next;
            self.next += 1;
            let row = chunk.first + at;
            let reals = &chunk.reals[at * width..(at + 1) * width];
            let outs = &outputs[k * n_out..(k + 1) * n_out];
            let exact = self
                .measure
                .add(net, row, row as u64, out_cycle, reals, outs);
            if let Some(csv) = &mut self.csv {
                let codes = &chunk.stream.codes[at * width..(at + 1) * width];
                let buf = &mut csv.buf;
                let ports = net
                    .inputs
                    .iter()
                    .zip(codes)
                    .chain(net.outputs.iter().zip(outs));
                for (p, &code) in ports {
                    p.format.write_decimal(code, buf);
                    buf.push(b',');
                    write_code(code, buf);
                    buf.push(b',');
                }
                for &exact in exact.unwrap_or(&[]) {
                    write_f64(exact, buf);
                    buf.push(b',');
                }
                write_code(out_cycle, buf);
                buf.push(b'\n');
                if buf.len() >= CSV_BLOCK {
                    let written = csv.out.write_all(buf);
                    buf.clear();
                    written.map_err(|e| csv.error(e))?;
                }
            }
        }
        Ok(())
    }
}

/// Simulates the rows of `source` on the kernel, writing the results table to `csv` (the
/// writer, and the path that names it in errors) and every
/// cycle to `trace` as they come; the run's figures. Holds a few chunks of [`CHUNK_ROWS`] rows
/// and the results in flight at a time.
///
/// Three threads work in a pipeline: one draws (or reads) the rows, the calling thread
/// simulates them (and writes the waveform), one measures the results against the exact
/// function and writes the table. Each takes its input in order, so the bytes and figures are
/// the same whatever the threads' timing.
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
            Some(CsvOut { out, path, buf })
        }
        None => None,
    };
    let (to_kernel, rows) = sync_channel(QUEUED);
    let (spare_rows, spare_rows_rx) = channel();
    let (to_measure, messages) = sync_channel(QUEUED);
    let (spare_results_tx, spare_results) = channel();
    let codes = csv.is_some();
    let mut measuring = Measuring {
        net,
        width: net.inputs.len(),
        chunks: VecDeque::new(),
        next: 0,
        spare_rows,
        rows: 0,
        valid_rows: 0,
        measure: Measure::new(net),
        csv,
    };
    let (ran, measured) = std::thread::scope(|s| {
        s.spawn(|| draw(source, CHUNK_ROWS, to_kernel, spare_rows_rx));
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
        (ran, measured)
    });
    // An error writing the table came first: the kernel's thread stops when it sees it.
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
