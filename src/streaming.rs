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
use std::io::{BufRead, Read, Write};
use std::path::Path;

/// Rows per chunk fed to the kernel.
pub const CHUNK_ROWS: usize = 1 << 14;

/// The longest stimulus line read (a row of numbers needs far less).
pub const MAX_LINE_BYTES: usize = 1 << 16;

/// CSV bytes gathered before they are handed to the writer.
const CSV_BLOCK: usize = 1 << 16;

/// Where a streaming run's rows come from.
pub trait RowSource {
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
pub struct RandomRows<'n> {
    net: &'n Netlist,
    rng: SplitMix64,
    left: usize,
}

impl<'n> RandomRows<'n> {
    /// `rows` rows from `seed`, the same as `stimulus::random(net, rows, seed)`.
    pub fn new(net: &'n Netlist, rows: usize, seed: u64) -> RandomRows<'n> {
        RandomRows {
            net,
            rng: SplitMix64::new(seed),
            left: rows,
        }
    }
}

impl RowSource for RandomRows<'_> {
    fn fill(&mut self, max: usize, chunk: &mut Stream, reals: &mut Vec<f64>) -> Result<usize> {
        let rows = max.min(self.left);
        for _ in 0..rows {
            stimulus::random_row(self.net, &mut self.rng, &mut chunk.codes, reals);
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

impl<R: BufRead> RowSource for CsvRows<'_, R> {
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

/// The kernel's feed: rows from a source, results into the measure and the CSV.
struct SimFeed<'a> {
    net: &'a Netlist,
    source: &'a mut dyn RowSource,
    chunk_rows: usize,
    /// Valid rows fed whose results have not come out: row index, codes, reals.
    pending_rows: Vec<usize>,
    pending_codes: Vec<u64>,
    pending_reals: Vec<f64>,
    /// Pending rows whose results have been taken (dropped at the next chunk).
    taken: usize,
    reals: Vec<f64>,
    rows: usize,
    valid_rows: usize,
    measure: Measure,
    csv: Option<CsvOut<'a>>,
}

/// The results CSV, formatted into a buffer handed over in blocks.
struct CsvOut<'w> {
    out: &'w mut dyn Write,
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

impl Feed for SimFeed<'_> {
    fn next_chunk(&mut self, chunk: &mut Stream) -> Result<bool> {
        let width = self.net.inputs.len();
        self.pending_rows.drain(..self.taken);
        self.pending_codes.drain(..self.taken * width);
        self.pending_reals.drain(..self.taken * width);
        self.taken = 0;
        self.reals.clear();
        let rows = self.source.fill(self.chunk_rows, chunk, &mut self.reals)?;
        if self.rows == 0 && rows > 0 {
            self.measure.first_row(&self.reals[..width]);
        }
        for (i, &valid) in chunk.valid.iter().enumerate() {
            if valid {
                self.pending_rows.push(self.rows + i);
                self.pending_codes
                    .extend_from_slice(&chunk.codes[i * width..(i + 1) * width]);
                self.pending_reals
                    .extend_from_slice(&self.reals[i * width..(i + 1) * width]);
                self.valid_rows += 1;
            }
        }
        self.rows += rows;
        Ok(rows > 0)
    }

    fn take_results(&mut self, out_cycles: &[u64], outputs: &[u64]) -> Result<()> {
        let net = self.net;
        let width = net.inputs.len();
        let n_out = net.outputs.len();
        for (k, &out_cycle) in out_cycles.iter().enumerate() {
            let at = self.taken + k;
            let row = self.pending_rows[at];
            let codes = &self.pending_codes[at * width..(at + 1) * width];
            let reals = &self.pending_reals[at * width..(at + 1) * width];
            let outs = &outputs[k * n_out..(k + 1) * n_out];
            let exact = self
                .measure
                .add(net, row, row as u64, out_cycle, reals, outs);
            if let Some(csv) = &mut self.csv {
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
        self.taken += out_cycles.len();
        Ok(())
    }
}

/// Simulates the rows of `source` on the kernel, writing the results table to `csv` (the
/// writer, and the path that names it in errors) and every
/// cycle to `trace` as they come; the run's figures. Holds [`CHUNK_ROWS`] rows and the results in
/// flight at a time.
pub fn run(
    program: &Program,
    net: &Netlist,
    source: &mut dyn RowSource,
    csv: Option<(&mut dyn Write, &Path)>,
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
    let mut feed = SimFeed {
        net,
        source,
        chunk_rows: CHUNK_ROWS,
        pending_rows: Vec::new(),
        pending_codes: Vec::new(),
        pending_reals: Vec::new(),
        taken: 0,
        reals: Vec::new(),
        rows: 0,
        valid_rows: 0,
        measure: Measure::new(net),
        csv,
    };
    let run = program.run_feed(&mut feed, trace, progress, options)?;
    if let Some(csv) = &mut feed.csv {
        let written = csv.out.write_all(&csv.buf).and_then(|()| csv.out.flush());
        written.map_err(|e| csv.error(e))?;
    }
    Ok(Totals {
        rows: feed.rows,
        valid_rows: feed.valid_rows,
        clamped: feed.source.clamped(),
        cycles: run.cycles,
        misfits: run.misfits,
        ..feed.measure.into_totals()
    })
}
