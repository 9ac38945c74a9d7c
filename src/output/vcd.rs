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

use super::scope::{Scope, WaveOptions, BITS, PERIOD_NS};
use crate::component::Primitive;
use crate::error::{Error, Result};
use crate::netlist::{Driver, Netlist, SignalId};
use crate::sim::Trace;
use std::io::Write;
use vcd::{IdCode, TimescaleUnit, VarType};

/// Bytes gathered before they are handed to the writer.
const BLOCK: usize = 1 << 16;

/// One traced signal: where its value is, its width, what follows its bits on a change line
/// (` <id>\n` for a vector, `<id>\n` for a bit), its last written value.
struct Var {
    signal: usize,
    width: u32,
    tail: [u8; 8],
    tail_len: usize,
    previous: u64,
}

/// The bytes being gathered: a buffer allocated once, filled by index up to `pos`. Writes are
/// whole 8-byte words that advance `pos` by the bytes that count; the rest is overwritten by
/// what follows (the buffer has a cycle's worth of room past the block, and 8 bytes more).
struct Block {
    bytes: Vec<u8>,
    pos: usize,
}

impl Block {
    #[inline]
    fn word(&mut self, word: &[u8; 8], advance: usize) {
        self.bytes[self.pos..self.pos + 8].copy_from_slice(word);
        self.pos += advance;
    }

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
    block: Block,
    stamp: CycleStamp,
    /// The traced signals, constants first (written once, at the first cycle).
    vars: Vec<Var>,
    constants: usize,
    /// Index into `vars` of each traced signal in signal order, as the first cycle dumps them.
    dump_order: Vec<usize>,
    started: bool,
    error_name: String,
}

fn id_of(signal: SignalId) -> IdCode {
    IdCode::from(signal as u64 + 1)
}

impl Var {
    fn new(signal: usize, width: u32) -> Var {
        let id = id_of(signal as SignalId).to_string();
        let tail = if width == 1 {
            format!("{id}\n")
        } else {
            format!(" {id}\n")
        };
        assert!(tail.len() <= 8, "identifiers of at most 6 characters");
        let mut bytes = [0u8; 8];
        bytes[..tail.len()].copy_from_slice(tail.as_bytes());
        Var {
            signal,
            width,
            tail: bytes,
            tail_len: tail.len(),
            previous: 0,
        }
    }

    /// Longest change line.
    fn max_line(&self) -> usize {
        2 + self.width as usize + self.tail_len
    }

    /// Appends the change line for `code`.
    #[inline]
    fn write(&self, block: &mut Block, code: u64) {
        if self.width == 1 {
            block.bytes[block.pos] = b'0' + (code & 1) as u8;
            block.pos += 1;
        } else {
            block.bytes[block.pos] = b'b';
            block.pos += 1;
            // Leading zeros left out (a reader extends a short vector with 0s), one digit kept.
            let digits = (u64::BITS - (code | 1).leading_zeros()).min(self.width);
            let head = digits % 8;
            let mut full = digits / 8;
            if head != 0 {
                // The head's bits at the top of a byte: its first `head` digits are theirs.
                let byte = ((code >> (8 * full)) << (8 - head)) as u8;
                block.word(&BITS[byte as usize], head as usize);
            }
            while full > 0 {
                full -= 1;
                block.word(&BITS[(code >> (8 * full)) as u8 as usize], 8);
            }
        }
        block.word(&self.tail, self.tail_len);
    }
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
        let mut traced = vec![false; netlist.signals.len()];
        root.signals(&mut traced);
        let constant = |s: usize| matches!(netlist.signals[s].driver, Driver::Node(n) if matches!(netlist.nodes[n].kind, Primitive::Const(_)));
        let mut vars: Vec<Var> = traced
            .iter()
            .enumerate()
            .filter(|(_, &t)| t)
            .map(|(s, _)| Var::new(s, netlist.signals[s].format.width))
            .collect();
        // The first cycle dumps them in signal order; after it only the others are compared.
        let mut order: Vec<usize> = (0..vars.len()).collect();
        order.sort_by_key(|&i| !constant(vars[i].signal));
        let constants = order
            .iter()
            .take_while(|&&i| constant(vars[i].signal))
            .count();
        // Room for one more cycle past the block: both timestamps, the clock, every variable.
        let cycle_bytes = 128 + vars.iter().map(Var::max_line).sum::<usize>();
        let mut dump_order = vec![0; order.len()];
        for (at, &i) in order.iter().enumerate() {
            dump_order[i] = at;
        }
        vars = order
            .iter()
            .map(|&i| Var::new(vars[i].signal, vars[i].width))
            .collect();
        let mut trace = VcdTrace {
            out,
            block: Block {
                bytes: vec![0; BLOCK + cycle_bytes],
                pos: 0,
            },
            stamp: CycleStamp::new(1),
            vars,
            constants,
            dump_order,
            started: false,
            error_name: name.to_string(),
        };
        let header = header.writer().split_off(0);
        trace.out.write_all(&header).map_err(|e| trace.error(e))?;
        Ok(trace)
    }

    fn error(&self, e: std::io::Error) -> Error {
        Error::new(format!("cannot write the waveform: {e}")).in_file(self.error_name.clone())
    }

    fn spill(&mut self) -> Result<()> {
        if self.block.pos >= BLOCK {
            let written = self.out.write_all(&self.block.bytes[..self.block.pos]);
            self.block.pos = 0;
            written.map_err(|e| self.error(e))?;
        }
        Ok(())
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
        let block = &mut self.block;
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
            for &i in &self.dump_order {
                let var = &mut self.vars[i];
                var.previous = values[var.signal];
                var.write(block, var.previous);
            }
            block.put(b"$end\n");
        } else {
            block.put(b"1!\n");
            for var in &mut self.vars[self.constants..] {
                let v = values[var.signal];
                if v != var.previous {
                    var.previous = v;
                    var.write(block, v);
                }
            }
        }
        if cycle == 0 {
            block.timestamp(PERIOD_NS / 2);
        } else {
            self.stamp.write(block, b'5');
        }
        block.put(b"0!\n");
        self.spill()
    }

    fn finish(&mut self, cycles: u64) -> Result<()> {
        self.block.timestamp(cycles * PERIOD_NS);
        let written = self
            .out
            .write_all(&self.block.bytes[..self.block.pos])
            .and_then(|()| self.out.flush());
        self.block.pos = 0;
        written.map_err(|e| self.error(e))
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
        let mut block = Block {
            bytes: vec![0; 256],
            pos: 0,
        };
        Var::new(3, 12).write(&mut block, 0xA5C);
        Var::new(3, 1).write(&mut block, 1);
        Var::new(3, 64).write(&mut block, 1 << 63);
        Var::new(3, 8).write(&mut block, 3);
        Var::new(3, 16).write(&mut block, 0);
        Var::new(3, 12).write(&mut block, 0x05C);
        let text = String::from_utf8(block.bytes[..block.pos].to_vec()).unwrap();
        let want = format!(
            "b101001011100 %\n1%\nb1{} %\nb11 %\nb0 %\nb1011100 %\n",
            "0".repeat(63)
        );
        assert_eq!(text, want);
    }
}
