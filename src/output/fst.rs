//! FST waveforms (GTKWave's compressed format) through the `fst-writer` crate: the same scopes,
//! names, widths and values as the VCD of [`super::vcd`] (the scope tree is [`super::scope`]'s),
//! a port that is another component's output stored once as an FST alias.
//!
//! Times are in nanoseconds, one clock period [`PERIOD_NS`]: at 10·c the clock rises and cycle
//! c's values appear, at 10·c + 5 it falls, and the last time is 10·N after N cycles, as in the
//! VCD. There is no date, so the same run gives the same bytes.
//!
//! How glint drives the writer, for speed: it compares each signal with its last value itself
//! (the writer's own comparison is switched off) and hands over a change as the ASCII digits of
//! the variable's full width (a shorter value would be widened through a fresh allocation). The
//! value changes are gathered in memory and written as one compressed section each time they
//! pass [`SECTION_BYTES`], so memory stays bounded. The writer asks the output for its position
//! before every signal of a section; `std::io::BufWriter` answers by flushing its buffer and
//! asking the OS, one system call per signal, so the output goes through [`Positioned`], which
//! keeps the position and the recent bytes itself.

use super::scope::{Scope, WaveOptions, BITS, PERIOD_NS};
use crate::component::Primitive;
use crate::error::{Error, Result};
use crate::netlist::{Driver, Netlist};
use crate::sim::Trace;
use fst_writer::{
    FstBodyWriter, FstFileType, FstHeaderWriter, FstInfo, FstScopeType, FstSignalId, FstSignalType,
    FstVarDirection, FstVarType, FstWriteError,
};
use std::io::{Seek, SeekFrom, Write};

/// Value-change bytes gathered before they are compressed and written as one section. The
/// writer keeps each signal's changes as a list linked backwards through one buffer and walks
/// every list twice to write a section: a buffer that stays in the cache walks fast (16 MiB
/// sections spent a sixth of the time there, 1 MiB ones a tenth), and sections of 1 MiB take
/// 6 % more bytes.
pub const SECTION_BYTES: usize = 1 << 20;

/// Bytes [`Positioned`] holds before handing them to the output.
const BUFFER: usize = 1 << 20;

/// One traced signal: where its value is, its width, its FST handle, its last written value.
struct Var {
    signal: usize,
    width: u32,
    id: FstSignalId,
    previous: u64,
}

/// Writes a netlist's waveform as FST as it is simulated.
pub struct FstTrace<W: Write + Seek> {
    body: Option<FstBodyWriter<Positioned<W>>>,
    clk: FstSignalId,
    /// Every traced signal once, constants first (written once, at the first cycle).
    vars: Vec<Var>,
    constants: usize,
    started: bool,
    error_name: String,
}

impl<W: Write + Seek> FstTrace<W> {
    /// Writes the header of the full waveform for `netlist` to `out`; `name` labels errors.
    pub fn new(out: W, netlist: &Netlist, name: &str) -> Result<FstTrace<W>> {
        FstTrace::with_options(out, netlist, name, &WaveOptions::default())
    }

    /// Writes the header for `netlist` to `out`, keeping the variables `options` selects (as
    /// the VCD does). A pattern that selects no variable is an error.
    pub fn with_options(
        out: W,
        netlist: &Netlist,
        name: &str,
        options: &WaveOptions,
    ) -> Result<FstTrace<W>> {
        let root = Scope::of(netlist, name, options)?;
        let error = |e: FstWriteError| write_error(name, e);
        let info = FstInfo {
            start_time: 0,
            timescale_exponent: -9,
            version: format!("glint {}", env!("CARGO_PKG_VERSION")),
            date: String::new(),
            file_type: FstFileType::Verilog,
        };
        let mut header = FstHeaderWriter::new(Positioned::new(out), &info).map_err(error)?;
        header
            .scope(&netlist.name, "", FstScopeType::Module)
            .map_err(error)?;
        let clk = declare(&mut header, "clk", 1, None).map_err(error)?;
        let mut ids = vec![None; netlist.signals.len()];
        declare_scope(&mut header, &root, netlist, &mut ids).map_err(error)?;
        header.up_scope().map_err(error)?;
        let mut body = header.finish().map_err(error)?;
        body.set_deduplicate(false);
        let constant = |s: usize| matches!(netlist.signals[s].driver, Driver::Node(n) if matches!(netlist.nodes[n].kind, Primitive::Const(_)));
        let mut vars: Vec<Var> = ids
            .iter()
            .enumerate()
            .filter_map(|(s, id)| {
                id.map(|id| Var {
                    signal: s,
                    width: netlist.signals[s].format.width,
                    id,
                    previous: 0,
                })
            })
            .collect();
        vars.sort_by_key(|v| !constant(v.signal));
        let constants = vars.iter().take_while(|v| constant(v.signal)).count();
        Ok(FstTrace {
            body: Some(body),
            clk,
            vars,
            constants,
            started: false,
            error_name: name.to_string(),
        })
    }
}

fn write_error(name: &str, e: FstWriteError) -> Error {
    let detail = match e {
        FstWriteError::Io(e) => e.to_string(),
        other => other.to_string(),
    };
    Error::new(format!("cannot write the waveform: {detail}")).in_file(name.to_string())
}

/// Declares a variable of `width` bits, a new signal or an alias of one.
fn declare<W: Write + Seek>(
    header: &mut FstHeaderWriter<W>,
    name: &str,
    width: u32,
    alias: Option<FstSignalId>,
) -> fst_writer::Result<FstSignalId> {
    header.var(
        name,
        FstSignalType::bit_vec(width),
        FstVarType::Wire,
        FstVarDirection::Implicit,
        alias,
    )
}

/// Declares a scope's variables (a signal seen before as an alias of its first variable) and
/// its sub-scopes, recording each signal's handle in `ids`.
fn declare_scope<W: Write + Seek>(
    header: &mut FstHeaderWriter<W>,
    scope: &Scope,
    netlist: &Netlist,
    ids: &mut [Option<FstSignalId>],
) -> fst_writer::Result<()> {
    for (name, signal) in &scope.vars {
        let s = *signal as usize;
        let width = netlist.signals[s].format.width;
        ids[s] = Some(declare(header, name, width, ids[s])?);
    }
    for (name, child) in &scope.children {
        header.scope(name, "", FstScopeType::Module)?;
        declare_scope(header, child, netlist, ids)?;
        header.up_scope()?;
    }
    Ok(())
}

/// The last `width` binary digits of `code`, most significant first, in `digits`.
#[inline]
fn digits_of(code: u64, width: u32, digits: &mut [u8; 64]) -> &[u8] {
    let bytes = (width as usize).div_ceil(8);
    for k in 0..bytes {
        let byte = (code >> (8 * k)) as u8;
        digits[56 - 8 * k..64 - 8 * k].copy_from_slice(&BITS[byte as usize]);
    }
    &digits[64 - width as usize..]
}

impl<W: Write + Seek> Trace for FstTrace<W> {
    fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()> {
        self.write_cycle(cycle, values)
            .map_err(|e| write_error(&self.error_name, e))
    }

    fn finish(&mut self, cycles: u64) -> Result<()> {
        let Some(mut body) = self.body.take() else {
            return Ok(());
        };
        let written = body
            .time_change(cycles * PERIOD_NS)
            .and_then(|()| body.finish())
            .and_then(|mut out| out.flush().map_err(FstWriteError::from));
        written.map_err(|e| write_error(&self.error_name, e))
    }
}

impl<W: Write + Seek> FstTrace<W> {
    fn write_cycle(&mut self, cycle: u64, values: &[u64]) -> fst_writer::Result<()> {
        let mut digits = [0u8; 64];
        let (clk, started, constants) = (self.clk, self.started, self.constants);
        let first = if started { constants } else { 0 };
        let body = self.body.as_mut().expect("not finished");
        // A section ends only right before a new time.
        if started && body.size() >= SECTION_BYTES {
            body.flush()?;
        }
        body.time_change(cycle * PERIOD_NS)?;
        body.signal_change(clk, b"1")?;
        for var in &mut self.vars[first..] {
            let v = values[var.signal];
            if !started || v != var.previous {
                var.previous = v;
                body.signal_change(var.id, digits_of(v, var.width, &mut digits))?;
            }
        }
        body.time_change(cycle * PERIOD_NS + PERIOD_NS / 2)?;
        body.signal_change(clk, b"0")?;
        self.started = true;
        Ok(())
    }
}

/// A buffered output that knows its own position: writes gather in memory and go out in large
/// blocks; a seek into the bytes still held moves within them, any other seek writes them out
/// and seeks the output.
pub struct Positioned<W: Write + Seek> {
    out: W,
    /// Bytes not yet written, from output position `base`.
    buffer: Vec<u8>,
    base: u64,
    /// Position within `buffer`.
    cursor: usize,
}

impl<W: Write + Seek> Positioned<W> {
    /// Wraps `out`, whose position must be its start.
    pub fn new(out: W) -> Positioned<W> {
        Positioned {
            out,
            buffer: Vec::with_capacity(BUFFER),
            base: 0,
            cursor: 0,
        }
    }

    fn write_out(&mut self) -> std::io::Result<()> {
        self.out.write_all(&self.buffer)?;
        self.base += self.buffer.len() as u64;
        self.buffer.clear();
        self.cursor = 0;
        Ok(())
    }
}

impl<W: Write + Seek> Write for Positioned<W> {
    fn write(&mut self, data: &[u8]) -> std::io::Result<usize> {
        self.write_all(data)?;
        Ok(data.len())
    }

    fn write_all(&mut self, data: &[u8]) -> std::io::Result<()> {
        let overwrite = data.len().min(self.buffer.len() - self.cursor);
        self.buffer[self.cursor..self.cursor + overwrite].copy_from_slice(&data[..overwrite]);
        self.buffer.extend_from_slice(&data[overwrite..]);
        self.cursor += data.len();
        if self.cursor == self.buffer.len() && self.buffer.len() >= BUFFER {
            self.write_out()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.write_out()?;
        self.out.flush()
    }
}

impl<W: Write + Seek> Seek for Positioned<W> {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        let here = self.base + self.cursor as u64;
        let target = match to {
            SeekFrom::Start(p) => p,
            SeekFrom::Current(d) => here.checked_add_signed(d).ok_or_else(|| {
                std::io::Error::new(std::io::ErrorKind::InvalidInput, "seek before the start")
            })?,
            SeekFrom::End(_) => {
                self.write_out()?;
                self.base = self.out.seek(to)?;
                return Ok(self.base);
            }
        };
        if (self.base..=self.base + self.buffer.len() as u64).contains(&target) {
            self.cursor = (target - self.base) as usize;
        } else {
            self.write_out()?;
            self.base = self.out.seek(SeekFrom::Start(target))?;
        }
        Ok(target)
    }

    fn stream_position(&mut self) -> std::io::Result<u64> {
        Ok(self.base + self.cursor as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    #[test]
    fn digits_cover_the_full_width() {
        let mut d = [0u8; 64];
        assert_eq!(digits_of(0xA5C, 12, &mut d), b"101001011100");
        assert_eq!(digits_of(1, 1, &mut d), b"1");
        assert_eq!(digits_of(3, 10, &mut d), b"0000000011");
        let top = digits_of(1 << 63, 64, &mut d).to_vec();
        assert_eq!(top, format!("1{}", "0".repeat(63)).into_bytes());
    }

    #[test]
    fn seeks_land_where_a_plain_file_would() {
        // The same writes and seeks through `Positioned` (with seeks both inside and before
        // the bytes it holds) and straight into memory.
        let mut plain = Cursor::new(Vec::new());
        let mut held = Positioned::new(Cursor::new(Vec::new()));
        let big = vec![7u8; BUFFER + 10];
        for w in [&mut plain as &mut dyn WriteSeek, &mut held] {
            w.write_all(b"header--").unwrap();
            w.write_all(&big).unwrap();
            let end = w.stream_position().unwrap();
            w.seek(SeekFrom::Start(2)).unwrap();
            w.write_all(b"XY").unwrap();
            w.seek(SeekFrom::Start(end)).unwrap();
            w.write_all(b"tail").unwrap();
            let here = w.stream_position().unwrap();
            w.seek(SeekFrom::Current(-3)).unwrap();
            w.write_all(b"A").unwrap();
            w.seek(SeekFrom::Start(here)).unwrap();
            w.write_all(b"!").unwrap();
            assert_eq!(w.stream_position().unwrap(), here + 1);
            w.flush().unwrap();
        }
        assert_eq!(held.out.into_inner(), plain.into_inner());
    }

    trait WriteSeek: Write + Seek {}
    impl<T: Write + Seek> WriteSeek for T {}
}
