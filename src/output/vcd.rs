//! VCD waveforms for GTKWave: the header through the `vcd` crate, the value changes by a
//! buffered emitter of the same format.
//!
//! Layout (shared with FST, see [`super::scope`]): a top scope named after the pipeline with
//! `clk`, `in_valid`, the ports and `out_valid`; inside it one scope per component (nested by
//! instance) holding its input ports and its output port, each a vector of its real width. A
//! port that is another component's output shares that signal's identifier, so every value is
//! written once. Values are written only when they change; identifiers follow signal order and there is no date, so the same run
//! gives the same bytes. One clock period is 10 ns: the rising edge at 10·c starts cycle c.
//!
//! The value changes are formatted into a buffer (bits through a byte table, identifiers
//! formatted once) and handed to the writer in large blocks. A vector is written without its
//! leading zeros (IEEE 1364 §18.2.1: a reader extends a value shorter than its variable with
//! 0s; one digit is kept), as the `vcd` crate's writer writes the significant bits alone.
//! [`WaveOptions::signals`] keeps only the variables whose names match a pattern (and `clk`).

use super::changes::Changes;
use super::scope::{Scope, WaveOptions, BITS, PERIOD_NS};
use crate::error::{Error, Result};
use crate::netlist::{Netlist, SignalId};
use crate::sim::{Formatter, Split, Trace};
use std::io::Write;
use vcd::{IdCode, TimescaleUnit, VarType};

/// Bytes gathered before they are handed to the writer.
const BLOCK: usize = 1 << 16;

/// How a traced signal's change is written: its width, and what follows its bits (` <id>\n`
/// for a vector, `<id>\n` for a bit).
#[derive(Clone, Copy, Default)]
struct Line {
    tail: [u8; 8],
    width: u32,
    tail_len: u8,
}

/// Room a change line may take in the buffer: its `b`, 64 digits, its tail (the digits are
/// written a word at a time, past the line's end).
const LINE_ROOM: usize = 1 + 64 + 8;

/// The bytes being gathered: a buffer allocated once, filled by index up to `pos`. A change
/// line writes whole 8-byte words and advances `pos` by the bytes that count; the rest is
/// overwritten by what follows (the buffer has a cycle's worth of room past the block, and a
/// line's room more).
#[derive(Clone)]
struct Block {
    bytes: Vec<u8>,
    pos: usize,
}

impl Block {
    #[inline]
    fn put(&mut self, data: &[u8]) {
        self.bytes[self.pos..self.pos + data.len()].copy_from_slice(data);
        self.pos += data.len();
    }

    /// `#<time>` and a newline.
    #[inline]
    fn timestamp(&mut self, time: u64) {
        let digits = time.checked_ilog10().unwrap_or(0) as usize + 1;
        self.bytes[self.pos] = b'#';
        let mut n = time;
        for k in (1..=digits).rev() {
            self.bytes[self.pos + k] = b'0' + (n % 10) as u8;
            n /= 10;
        }
        self.bytes[self.pos + digits + 1] = b'\n';
        self.pos += digits + 2;
    }
}

/// A cycle's timestamp lines, `#<c>0` and `#<c>5` (one period is 10 ns): the digits of `c`
/// kept by counting from one cycle to the next rather than formatted each time.
#[derive(Clone)]
struct CycleStamp {
    /// `#`, the digits, a digit for the half period and a newline.
    text: [u8; 24],
    len: usize,
    cycle: u64,
}

const _: () = assert!(
    PERIOD_NS == 10,
    "a timestamp is the cycle's digits and one more"
);

impl CycleStamp {
    fn new(cycle: u64) -> CycleStamp {
        let digits = cycle.to_string();
        let mut text = [0u8; 24];
        text[0] = b'#';
        text[1..=digits.len()].copy_from_slice(digits.as_bytes());
        text[digits.len() + 2] = b'\n';
        CycleStamp {
            text,
            len: digits.len() + 3,
            cycle,
        }
    }

    /// Moves to cycle `cycle` (at least 1, whose times have two digits or more).
    #[inline]
    fn seek(&mut self, cycle: u64) {
        if cycle == self.cycle + 1 {
            // Add one to the digits, right to left, while they carry.
            let mut k = self.len - 3;
            while k > 0 && self.text[k] == b'9' {
                self.text[k] = b'0';
                k -= 1;
            }
            if k > 0 {
                self.text[k] += 1;
                self.cycle = cycle;
                return;
            }
        }
        if cycle != self.cycle {
            *self = CycleStamp::new(cycle);
        }
    }

    /// Appends the line of time `10·cycle + half` (`half` the digit `0` or `5`).
    #[inline]
    fn write(&mut self, block: &mut Block, half: u8) {
        self.text[self.len - 2] = half;
        block.bytes[block.pos..block.pos + 24].copy_from_slice(&self.text);
        block.pos += self.len;
    }
}

/// Writes a netlist's waveform as it is simulated.
pub struct VcdTrace<W: Write> {
    out: W,
    body: Body,
    error_name: String,
}

/// What formats the value changes: each signal's change line, the signals traced, their
/// values the cycle before and the timestamps, into a block of bytes.
#[derive(Clone)]
struct Body {
    block: Block,
    stamp: CycleStamp,
    /// Each signal's change line, by signal (those of signals not traced are never written).
    lines: Vec<Line>,
    /// The traced signals in signal order, as the first cycle dumps them.
    traced: Vec<usize>,
    /// The traced signals that are not constants, compared from one cycle to the next.
    changes: Changes,
    started: bool,
    /// Room one cycle may take: both timestamps, the clock, every variable.
    cycle_bytes: usize,
}

/// Formats runs of a [`VcdTrace`]'s cycles on another thread (see [`Split`]).
struct VcdFormatter(Body);

fn id_of(signal: SignalId) -> IdCode {
    IdCode::from(signal as u64 + 1)
}

impl Line {
    fn new(signal: usize, width: u32) -> Line {
        let id = id_of(signal as SignalId).to_string();
        let tail = if width == 1 {
            format!("{id}\n")
        } else {
            format!(" {id}\n")
        };
        assert!(tail.len() <= 8, "identifiers of at most 6 characters");
        let mut bytes = [0u8; 8];
        bytes[..tail.len()].copy_from_slice(tail.as_bytes());
        Line {
            tail: bytes,
            width,
            tail_len: tail.len() as u8,
        }
    }

    /// Longest change line.
    fn max_len(&self) -> usize {
        2 + self.width as usize + usize::from(self.tail_len)
    }

    /// Appends the change line for `code`, without a branch on its value: a bit is its digit;
    /// a vector is `b`, its bits without leading zeros (a reader extends a short vector with
    /// 0s; one digit is kept) and its tail. The digits are written 32 at a time (64 past 32
    /// bits), with AVX2 where `AVX2` (only where the processor has it: see
    /// [`write_changes`]), else from a byte table a word at a time; what lies past the last
    /// digit is overwritten by the tail.
    #[inline(always)]
    fn write<const AVX2: bool>(&self, bytes: &mut [u8], at: usize, code: u64) -> usize {
        let room: &mut [u8; LINE_ROOM] = (&mut bytes[at..at + LINE_ROOM])
            .try_into()
            .expect("a line's room");
        room[0] = b'b';
        // A bit's digit goes where a vector's `b` is.
        let start = usize::from(self.width > 1);
        let digits = (u64::BITS - (code | 1).leading_zeros()).min(self.width) as usize;
        // The digits at the top of a word, the first digit its most significant bit.
        let top = code << (64 - digits);
        let (out, wide) = (&mut room[start..], self.width > 32);
        match AVX2 {
            // SAFETY: `write::<true>` runs only where the processor has AVX2.
            #[cfg(target_arch = "x86_64")]
            true => unsafe { put_digits_avx2(out, top, wide) },
            _ if wide => put_digits::<8>(out, top),
            _ => put_digits::<4>(out, top),
        }
        let end = start + digits;
        room[end..end + 8].copy_from_slice(&self.tail);
        at + end + usize::from(self.tail_len)
    }
}

/// Writes the top `8·WORDS` bits of `top` to `out` as binary digits, a byte table's word at a
/// time.
#[inline(always)]
fn put_digits<const WORDS: usize>(out: &mut [u8], top: u64) {
    for (w, word) in out[..8 * WORDS]
        .as_chunks_mut::<8>()
        .0
        .iter_mut()
        .enumerate()
    {
        *word = BITS[(top >> (56 - 8 * w)) as u8 as usize];
    }
}

/// Writes the top 32 bits of `top` to `out` as binary digits (its 64 bits if `wide`), 32 a
/// store: each byte takes the byte of `top` holding its bit, keeps that bit alone and becomes
/// `0` or `1`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn put_digits_avx2(out: &mut [u8], top: u64, wide: bool) {
    use std::arch::x86_64::{
        __m256i, _mm256_and_si256, _mm256_cmpeq_epi8, _mm256_set1_epi32, _mm256_set1_epi64x,
        _mm256_set1_epi8, _mm256_setr_epi8, _mm256_shuffle_epi8, _mm256_storeu_si256,
        _mm256_sub_epi8,
    };
    assert!(out.len() >= 64);
    let digits = |word: u32| {
        // Both 128-bit halves hold the word's bytes; the first 8 digits come from its top
        // byte (byte 3), the last 8 from byte 0.
        let spread = _mm256_shuffle_epi8(
            _mm256_set1_epi32(word as i32),
            _mm256_setr_epi8(
                3, 3, 3, 3, 3, 3, 3, 3, 2, 2, 2, 2, 2, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0,
                0, 0, 0, 0,
            ),
        );
        // Byte j of each 8 keeps bit 7 − j: all ones where it is set, and '0' − (−1) is '1'.
        let bit = _mm256_set1_epi64x(0x0102_0408_1020_4080);
        let set = _mm256_cmpeq_epi8(_mm256_and_si256(spread, bit), bit);
        _mm256_sub_epi8(_mm256_set1_epi8(b'0' as i8), set)
    };
    let out = out.as_mut_ptr().cast::<__m256i>();
    // SAFETY: `out` holds at least 64 bytes (asserted above), written unaligned.
    unsafe {
        _mm256_storeu_si256(out, digits((top >> 32) as u32));
        if wide {
            _mm256_storeu_si256(out.add(1), digits(top as u32));
        }
    }
}

/// Appends the change lines of the watched signals in `values` that changed to `bytes` from
/// `at` (see [`Changes::scan`]); where the first line's room ends.
#[inline]
fn write_changes(
    changes: &mut Changes,
    lines: &[Line],
    bytes: &mut [u8],
    at: usize,
    values: &[u64],
) -> usize {
    #[cfg(target_arch = "x86_64")]
    if changes.has_avx2() {
        // SAFETY: the processor has AVX2 (detected at run time).
        return unsafe { write_changes_avx2(changes, lines, bytes, at, values) };
    }
    changes.scan(values, at, |at, signal, code| {
        lines[signal].write::<false>(bytes, at, code)
    })
}

/// [`write_changes`] compiled for AVX2, the digits 32 at a time.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn write_changes_avx2(
    changes: &mut Changes,
    lines: &[Line],
    bytes: &mut [u8],
    at: usize,
    values: &[u64],
) -> usize {
    changes.scan(values, at, |at, signal, code| {
        lines[signal].write::<true>(bytes, at, code)
    })
}

impl<W: Write> VcdTrace<W> {
    /// Writes the header of the full waveform for `netlist` to `out`; `name` labels errors.
    pub fn new(out: W, netlist: &Netlist, name: &str) -> Result<VcdTrace<W>> {
        VcdTrace::with_options(out, netlist, name, &WaveOptions::default())
    }

    /// Writes the header for `netlist` to `out`, keeping the variables `options` selects.
    /// A pattern that selects no variable is an error.
    pub fn with_options(
        out: W,
        netlist: &Netlist,
        name: &str,
        options: &WaveOptions,
    ) -> Result<VcdTrace<W>> {
        let root = Scope::of(netlist, name, options)?;
        let mut header = vcd::Writer::new(Vec::new());
        let write_header = |w: &mut vcd::Writer<Vec<u8>>| -> std::io::Result<()> {
            w.comment(&format!(
                "glint {}: pipeline {} ({})",
                env!("CARGO_PKG_VERSION"),
                netlist.name,
                netlist.file
            ))?;
            w.timescale(1, TimescaleUnit::NS)?;
            w.add_module(&netlist.name)?;
            w.var_def(VarType::Wire, 1, IdCode::FIRST, "clk", None)?;
            write_scope(w, &root, netlist)?;
            w.upscope()?;
            w.enddefinitions()
        };
        write_header(&mut header).expect("writing to memory");
        let signals = netlist.signals.len();
        let mut is_traced = vec![false; signals];
        root.signals(&mut is_traced);
        let traced: Vec<usize> = (0..signals).filter(|&s| is_traced[s]).collect();
        let mut lines = vec![Line::default(); signals];
        for &s in &traced {
            lines[s] = Line::new(s, netlist.signals[s].format.width);
        }
        // Room for one more cycle past the block: both timestamps, the clock, every variable.
        let cycle_bytes =
            128 + LINE_ROOM + traced.iter().map(|&s| lines[s].max_len()).sum::<usize>();
        let changes = Changes::of_traced(netlist, traced.iter().copied());
        let mut trace = VcdTrace {
            out,
            body: Body {
                block: Block {
                    bytes: vec![0; BLOCK + cycle_bytes],
                    pos: 0,
                },
                stamp: CycleStamp::new(1),
                lines,
                traced,
                changes,
                started: false,
                cycle_bytes,
            },
            error_name: name.to_string(),
        };
        let header = header.writer().split_off(0);
        trace.out.write_all(&header).map_err(|e| trace.error(e))?;
        Ok(trace)
    }

    fn error(&self, e: std::io::Error) -> Error {
        Error::new(format!("cannot write the waveform: {e}")).in_file(self.error_name.clone())
    }

    /// Writes the bytes gathered, once there are `at_least`.
    fn spill(&mut self, at_least: usize) -> Result<()> {
        let block = &mut self.body.block;
        if block.pos >= at_least {
            let written = self.out.write_all(&block.bytes[..block.pos]);
            block.pos = 0;
            written.map_err(|e| self.error(e))?;
        }
        Ok(())
    }
}

impl Body {
    /// Appends cycle `cycle`'s lines: its timestamps and clock, and the values that changed
    /// (every value, for the run's first cycle). The block grows where it has not a cycle's
    /// room left.
    #[inline]
    fn cycle(&mut self, cycle: u64, values: &[u64]) {
        let block = &mut self.block;
        if block.bytes.len() < block.pos + self.cycle_bytes {
            let room = (block.pos + self.cycle_bytes).max(2 * block.bytes.len());
            block.bytes.resize(room, 0);
        }
        // Cycle 0's times, 0 and 5, have one digit.
        if cycle == 0 {
            block.timestamp(0);
        } else {
            self.stamp.seek(cycle);
            self.stamp.write(block, b'0');
        }
        if !self.started {
            self.started = true;
            block.put(b"$dumpvars\n1!\n");
            for &signal in &self.traced {
                block.pos =
                    self.lines[signal].write::<false>(&mut block.bytes, block.pos, values[signal]);
            }
            block.put(b"$end\n");
            self.changes.reset(values);
        } else {
            block.put(b"1!\n");
            block.pos = write_changes(
                &mut self.changes,
                &self.lines,
                &mut block.bytes,
                block.pos,
                values,
            );
        }
        if cycle == 0 {
            block.timestamp(PERIOD_NS / 2);
        } else {
            self.stamp.write(block, b'5');
        }
        block.put(b"0!\n");
    }
}

impl Formatter for VcdFormatter {
    fn format(
        &mut self,
        before: Option<&[u64]>,
        cycles: &[u64],
        values: &[u64],
        signals: usize,
        bytes: &mut Vec<u8>,
    ) -> usize {
        let body = &mut self.0;
        std::mem::swap(&mut body.block.bytes, bytes);
        body.block.pos = 0;
        body.started = before.is_some();
        if let Some(before) = before {
            body.changes.reset(before);
        }
        for (&cycle, values) in cycles.iter().zip(values.chunks_exact(signals)) {
            body.cycle(cycle, values);
        }
        std::mem::swap(&mut body.block.bytes, bytes);
        body.block.pos
    }
}

impl<W: Write> Split for VcdTrace<W> {
    fn formatter(&self) -> Box<dyn Formatter + Send> {
        let mut body = self.body.clone();
        body.block = Block {
            bytes: Vec::new(),
            pos: 0,
        };
        Box::new(VcdFormatter(body))
    }

    fn write_formatted(&mut self, bytes: &[u8]) -> Result<()> {
        // Any cycles written here before come first.
        self.spill(1)?;
        self.out.write_all(bytes).map_err(|e| self.error(e))
    }
}

fn write_scope<W: Write>(
    w: &mut vcd::Writer<W>,
    scope: &Scope,
    netlist: &Netlist,
) -> std::io::Result<()> {
    for (name, signal) in &scope.vars {
        let width = netlist.signals[*signal as usize].format.width;
        w.var_def(VarType::Wire, width, id_of(*signal), name, None)?;
    }
    for (name, child) in &scope.children {
        w.add_module(name)?;
        write_scope(w, child, netlist)?;
        w.upscope()?;
    }
    Ok(())
}

impl<W: Write> Trace for VcdTrace<W> {
    fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()> {
        self.body.cycle(cycle, values);
        self.spill(BLOCK)
    }

    fn finish(&mut self, cycles: u64) -> Result<()> {
        let block = &mut self.body.block;
        block.timestamp(cycles * PERIOD_NS);
        let written = self
            .out
            .write_all(&block.bytes[..block.pos])
            .and_then(|()| self.out.flush());
        block.pos = 0;
        written.map_err(|e| self.error(e))
    }

    fn as_split(&mut self) -> Option<&mut dyn Split> {
        Some(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counted_timestamps_are_the_formatted_ones() {
        let mut stamp = CycleStamp::new(1);
        // Steps across every carry up to 10^4, then jumps back and forth.
        let cycles = (1..10_050u64).chain([99_999, 100_000, 7, 8, 1 << 40, (1 << 40) + 1]);
        for cycle in cycles {
            let mut block = Block {
                bytes: vec![0; 64],
                pos: 0,
            };
            stamp.seek(cycle);
            stamp.write(&mut block, b'0');
            stamp.write(&mut block, b'5');
            let text = String::from_utf8(block.bytes[..block.pos].to_vec()).unwrap();
            assert_eq!(text, format!("#{}\n#{}\n", 10 * cycle, 10 * cycle + 5));
        }
    }

    #[test]
    fn bits_are_written_most_significant_first() {
        let mut bytes = vec![0; 512];
        let mut at = 0;
        for (width, code) in [
            (12, 0xA5C),
            (1, 1),
            (64, 1 << 63),
            (8, 3),
            (16, 0),
            (12, 0x05C),
        ] {
            at = writers()[0](&Line::new(3, width), &mut bytes, at, code);
        }
        let text = String::from_utf8(bytes[..at].to_vec()).unwrap();
        let want = format!(
            "b101001011100 %\n1%\nb1{} %\nb11 %\nb0 %\nb1011100 %\n",
            "0".repeat(63)
        );
        assert_eq!(text, want);
    }

    #[test]
    fn lines_are_the_formatted_ones_at_every_width() {
        for write in writers() {
            lines_at_every_width(write);
        }
    }

    type WriteLine = fn(&Line, &mut [u8], usize, u64) -> usize;

    /// [`Line::write`] as each processor runs it: from the byte table, and with AVX2 where
    /// this one has it.
    fn writers() -> Vec<WriteLine> {
        let mut writers: Vec<WriteLine> =
            vec![|line, bytes, at, code| line.write::<false>(bytes, at, code)];
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            #[target_feature(enable = "avx2")]
            fn with_avx2(line: &Line, bytes: &mut [u8], at: usize, code: u64) -> usize {
                line.write::<true>(bytes, at, code)
            }
            // SAFETY: the processor has AVX2.
            writers.push(|line, bytes, at, code| unsafe { with_avx2(line, bytes, at, code) });
        }
        writers
    }

    fn lines_at_every_width(write: WriteLine) {
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut bytes = vec![0; 64 * LINE_ROOM];
        for width in 1..=64u32 {
            let line = Line::new(700, width);
            let id = id_of(700);
            let mut at = 0;
            let mut want = String::new();
            for _ in 0..50 {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                // Codes of every length up to the width.
                let code = (seed >> (seed % 64)) & (u64::MAX >> (64 - width));
                at = write(&line, &mut bytes, at, code);
                want += &match width {
                    1 => format!("{code}{id}\n"),
                    _ => format!("b{code:b} {id}\n"),
                };
                if at > bytes.len() - LINE_ROOM {
                    assert_eq!(String::from_utf8(bytes[..at].to_vec()).unwrap(), want);
                    (at, want) = (0, String::new());
                }
            }
            assert_eq!(
                String::from_utf8(bytes[..at].to_vec()).unwrap(),
                want,
                "width {width}"
            );
        }
    }
}
