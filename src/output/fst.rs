//! FST waveforms (GTKWave's compressed format): the same scopes, names, widths and values as
//! the VCD of [`super::vcd`] (the scope tree is [`super::scope`]'s), a port that is another
//! component's output stored once as an FST alias.
//!
//! Times are in nanoseconds, one clock period [`PERIOD_NS`]: at 10·c the clock rises and cycle
//! c's values appear, at 10·c + 5 it falls, and the last time is 10·N after N cycles, as in the
//! VCD. There is no date, so the same run gives the same bytes.
//!
//! The `fst-writer` crate writes the header, the hierarchy and the geometry; glint writes the
//! value-change sections itself, in the layout that crate writes (`VcDataDynamicAlias2` blocks:
//! the frame of every value at the section's start, each signal's changes, LZ4-compressed where
//! that is shorter, the offsets, the zlib-compressed time table), and fills in the header's end
//! time and counts at the end. The crate's own value-change writer took each change as ASCII
//! digits, checked and packed them one character at a time into linked lists that it walked
//! twice per section: 0.13 to 0.33 of the VCD's speed. Here cycles are recorded a batch at a
//! time (the batches [`Offload`] hands over): each signal is compared with its last value and
//! a change appended, its code packed straight into bytes, to that signal's list in the
//! section. The trace is [`Split`]: when the writer's thread falls behind, the simulating
//! thread gathers batches too, apart from the section, with a [`Gatherer`], which keeps each
//! signal's run of changes and reads its first change back apart at the batch's end (where
//! that one goes depends on the batches before); the trace then places the runs in its
//! section in order. Each time the changes pass [`SECTION_BYTES`] at the end of a batch, the
//! section goes to a thread of its own that compresses what shrinks while the next is
//! gathered ([`Compressor`]), so memory stays bounded and the bytes are the same whatever the
//! threads' timing; the lists stored as they are then go out from where they were recorded,
//! in one vectored write. The output goes through [`Positioned`], which keeps its position
//! and the recent bytes itself (the crate asks for the position often, and
//! `std::io::BufWriter` answers by flushing and asking the OS).

use super::changes::{Changes, BLOCK};
use super::offload::batch_cycles;
#[cfg(doc)]
use super::offload::Offload;
use super::scope::{Scope, WaveOptions, BITS, PERIOD_NS};
use crate::error::{Error, Result};
use crate::netlist::Netlist;
use crate::sim::{Formatter, Split, Trace};
use fst_writer::{
    FstFileType, FstHeaderWriter, FstInfo, FstScopeType, FstSignalId, FstSignalType,
    FstVarDirection, FstVarType, FstWriteError,
};
use std::io::{IoSlice, Seek, SeekFrom, Write};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::thread::JoinHandle;

/// Value-change bytes gathered before they are compressed and written as one section (each
/// section also carries a frame of every value, under a kilobyte for fig2_cosn). Sections of
/// 256 KiB take 4 % more bytes, and more time to compress (LZ4 clears its table each time).
/// Sections of 4 MiB took shade_blinn's compressing thread 68 % fewer instructions, but
/// each of the sections in flight is new memory to the run: in `glint bench` both
/// pipelines' FSTs ran no faster, Fig. 2's slower (docs/sim.md, 2026-12-24).
pub const SECTION_BYTES: usize = 1 << 20;

/// Bytes [`Positioned`] holds before handing them to the output.
const BUFFER: usize = 1 << 20;

/// The block type of a value-change section with dynamic aliases (the FST format's
/// `FST_BL_VCDATA_DYN_ALIAS2`).
const VALUE_CHANGE_BLOCK: u8 = 8;

/// A signal's changes shorter than this are stored as they are (as the crate does).
const MIN_COMPRESSED: usize = 32;

/// Sections handed to the encoding thread and not yet written, at most: the simulation waits
/// only when the thread is that far behind.
const IN_FLIGHT: usize = 4;

/// Bytes of a signal's changes tried before the whole is compressed ([`Compressor`]).
const SAMPLE: usize = 1024;

/// Sections a signal's changes are stored as they are, untried, after they did not shrink
/// ([`Compressor`]).
const UNTRIED: u8 = 7;

/// zlib level of the time table: the fastest. Nearly all its entries are the same half
/// period; the crate's level 3 made `glint sim fig2_cosn --random 200000` 0.02 % smaller for
/// 40 % more instructions on the compressing thread.
const TIME_TABLE_LEVEL: u8 = 1;

/// Where the header's end time is, and the scope count that the variable count, the signal
/// count and the section count follow (big-endian u64s).
const HEADER_END_TIME: u64 = 17;
const HEADER_COUNTS: u64 = 41;

/// One traced signal: where its value is, its width, its FST handle (0 is the clock) and where
/// its digits start in the frame.
struct Var {
    signal: usize,
    width: u32,
    handle: usize,
    frame: usize,
}

/// One traced signal's changes in the section being gathered, by signal: the changes, the
/// section's time index of the last, how its value is packed. A signal's changes are kept
/// with what records them, and go to the section (by handle) only when it is handed over.
#[derive(Clone, Default)]
struct Changing {
    changes: Vec<u8>,
    last: u32,
    /// 1 for a bit (its value goes in the integer), 0 for a vector.
    bit: u8,
    /// Where the index difference starts in the integer: past the value's bit for a bit.
    index_shift: u8,
    /// Bytes of a change whose integer takes one: it and a vector's bits (none for a bit).
    short_len: u8,
    /// The shift that puts the value's most significant bit at the top of a word.
    shift: u8,
}

impl Changing {
    fn new(width: u32) -> Changing {
        let bit = width == 1;
        Changing {
            changes: Vec::new(),
            last: 0,
            bit: u8::from(bit),
            index_shift: 1 + u8::from(bit),
            short_len: if bit { 1 } else { 1 + width.div_ceil(8) as u8 },
            shift: (64 - width) as u8,
        }
    }

    /// Records that the signal takes `value` at time index `index`: the difference from its
    /// last change's index (and for a bit the value) as an integer, then a vector's bits
    /// packed most significant first. The bytes recorded.
    #[inline(always)]
    fn record(&mut self, index: u32, value: u64) -> usize {
        let delta = u64::from(index - self.last);
        self.last = index;
        let head = (delta << self.index_shift) | ((value & u64::from(self.bit)) << 1);
        let top = value << self.shift;
        if head >= 0x80 {
            let bytes = self.vector_bytes();
            return record_long(&mut self.changes, head, bytes, top);
        }
        // The integer is one byte (the signal changed within the last 63 times, 31 for a
        // bit): it and the bits as one 8-byte store (two past 7 bytes of bits), of which the
        // bytes that count are kept.
        let n = usize::from(self.short_len);
        let out = &mut self.changes;
        out.reserve(16);
        let len = out.len();
        // SAFETY: `reserve` left room for the 16 bytes past `len`; the first `n` are kept.
        unsafe {
            let at = out.as_mut_ptr().add(len);
            at.cast::<u64>()
                .write_unaligned(((head << 56) | (top >> 8)).to_be());
            if n > 8 {
                at.add(1).cast::<u64>().write_unaligned(top.to_be());
            }
            out.set_len(len + n);
        }
        n
    }

    /// Bytes of a vector's bits in a change (none for a bit).
    fn vector_bytes(&self) -> usize {
        usize::from(self.short_len - 1)
    }

    /// The first change of those recorded from index 0: its index, its value and the bytes
    /// it takes.
    fn first(&self) -> (u32, u64, usize) {
        let (head, mut at) = read_varint(&self.changes);
        let index = (head >> self.index_shift) as u32;
        let value = if self.bit == 1 {
            (head >> 1) & 1
        } else {
            let bytes = self.vector_bytes();
            let mut top = [0u8; 8];
            top[..bytes].copy_from_slice(&self.changes[at..at + bytes]);
            at += bytes;
            u64::from_be_bytes(top) >> self.shift
        };
        (index, value, at)
    }
}

/// Gathers the changes of a batch of cycles apart from the trace (on either thread, see
/// [`Split`]): each signal's run of changes packed as a section holds them, but for the first
/// change, kept as its cycle in the batch and its value, since its index in the section (and
/// so its bytes) depends on the batches before.
///
/// A gathered batch is bytes, in native order: its cycles (a `u32` count of bytes, then a
/// `u64` each); a byte, 1 where the batch is the run's first, and then the first cycle's
/// values (a `u64` per traced signal), which are not compared; the last cycle's values; a
/// `u32` count of runs, then each run's signal, first change's cycle and last change's time
/// entry (`u32`s, two entries a cycle), first change's value (`u64`), and the rest of its
/// changes (counted bytes).
#[derive(Clone)]
struct Gatherer {
    /// The traced signals, in signal order.
    traced: Vec<usize>,
    changes: Changes,
    /// By signal: its changes in the batch being gathered, indexed by the batch's time
    /// entries (the first recorded as if from entry 0, and unpacked when the batch ends).
    runs: Vec<Changing>,
    /// One bit per signal (by blocks of [`BLOCK`]), set for those with a run.
    changed: Vec<u64>,
}

impl Gatherer {
    fn new(netlist: &Netlist, vars: &[Var]) -> Gatherer {
        let traced: Vec<usize> = vars.iter().map(|v| v.signal).collect();
        let mut runs = vec![Changing::default(); netlist.signals.len()];
        for var in vars {
            runs[var.signal] = Changing::new(var.width);
        }
        Gatherer {
            changes: Changes::of_traced(netlist, traced.iter().copied()),
            traced,
            runs,
            changed: vec![0; netlist.signals.len().div_ceil(BLOCK)],
        }
    }
}

/// Gathers a batch (see [`Gatherer`]): `cycles` (whole cycles of `signals` values each in
/// `values`), which follow a cycle whose values were `before` (`None` for the run's first).
impl Formatter for Gatherer {
    fn format(
        &mut self,
        before: Option<&[u64]>,
        cycles: &[u64],
        values: &[u64],
        signals: usize,
        out: &mut Vec<u8>,
    ) -> usize {
        assert!(
            !cycles.is_empty() && values.len() == cycles.len() * signals,
            "a batch is whole cycles"
        );
        out.clear();
        put_int(out, 8 * cycles.len());
        for &cycle in cycles {
            out.extend_from_slice(&cycle.to_ne_bytes());
        }
        let put_values = |out: &mut Vec<u8>, row: &[u64]| {
            for &s in &self.traced {
                out.extend_from_slice(&row[s].to_ne_bytes());
            }
        };
        let compared = match before {
            Some(before) => {
                out.push(0);
                self.changes.reset(before);
                0
            }
            None => {
                out.push(1);
                put_values(out, &values[..signals]);
                self.changes.reset(&values[..signals]);
                1
            }
        };
        put_values(out, &values[values.len() - signals..]);
        let (runs, changed) = (&mut self.runs, &mut self.changed);
        for (k, row) in values.chunks_exact(signals).enumerate().skip(compared) {
            let k = 2 * k as u32;
            self.changes.scan_marking(row, changed, (), |(), s, v| {
                debug_assert!(s < runs.len());
                // SAFETY: a changed signal is a signal of the netlist, and there is a run
                // for each (see `Gatherer::new`).
                unsafe { runs.get_unchecked_mut(s) }.record(k, v);
            });
        }
        let count = changed.iter().map(|block| block.count_ones()).sum::<u32>();
        put_int(out, count as usize);
        for (b, block) in changed.iter_mut().enumerate() {
            while *block != 0 {
                let s = BLOCK * b + block.trailing_zeros() as usize;
                *block &= *block - 1;
                let run = &mut runs[s];
                let (index, value, first_bytes) = run.first();
                for int in [s as u32, index / 2, run.last] {
                    put_int(out, int as usize);
                }
                out.extend_from_slice(&value.to_ne_bytes());
                let rest = &run.changes[first_bytes..];
                put_int(out, rest.len());
                out.extend_from_slice(rest);
                run.changes.clear();
                run.last = 0;
            }
        }
        out.len()
    }
}

/// Appends `int` (below 2^32) as a `u32`.
fn put_int(out: &mut Vec<u8>, int: usize) {
    let int = u32::try_from(int).expect("a batch's counts fit 32 bits");
    out.extend_from_slice(&int.to_ne_bytes());
}

/// The `u64` in 8 bytes.
fn word(bytes: &[u8]) -> u64 {
    u64::from_ne_bytes(bytes.try_into().expect("8 bytes"))
}

/// Reads a gathered batch ([`Gatherer`]) from the front.
struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> &'a [u8] {
        let (taken, rest) = self.0.split_at(n);
        self.0 = rest;
        taken
    }

    fn byte(&mut self) -> u8 {
        self.take(1)[0]
    }

    fn int(&mut self) -> u32 {
        u32::from_ne_bytes(self.take(4).try_into().expect("4 bytes"))
    }

    /// Bytes after their count.
    fn bytes(&mut self) -> &'a [u8] {
        let n = self.int() as usize;
        self.take(n)
    }
}

/// Cycles given one at a time and not yet gathered, and the values of the cycle before them
/// (none before the first batch).
#[derive(Default)]
struct Batch {
    before: Vec<u64>,
    cycles: Vec<u64>,
    values: Vec<u64>,
}

/// Writes a netlist's waveform as FST as it is simulated.
pub struct FstTrace<W: Write + Seek> {
    out: Positioned<W>,
    section: Section,
    encoder: Encoder,
    /// The last time of the sections written.
    end_time: u64,
    /// Every traced signal once, in signal order.
    vars: Vec<Var>,
    /// Each signal's handle, width and last change (of those traced).
    changing: Vec<Changing>,
    /// Each traced signal's value (in `vars`' order) at the last cycle placed: a section's
    /// frame.
    last_values: Vec<u64>,
    /// What gathers batches on other threads ([`Split::formatter`] gives copies); its
    /// comparison of each cycle with the last serves [`FstTrace::record`].
    gatherer: Gatherer,
    /// The cycles given one at a time ([`Trace::cycle`]), not yet recorded.
    batch: Batch,
    /// Cycles in a batch (as [`Offload`] hands them over).
    batch_cycles: usize,
    /// Values in a cycle.
    signals: usize,
    started: bool,
    finished: bool,
    /// Scopes and variables declared, for the header.
    scopes: u64,
    var_count: u64,
    sections: u64,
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
        let mut out = Positioned::new(out);
        let mut declared = Declared {
            ids: vec![None; netlist.signals.len()],
            widths: Vec::new(),
            scopes: 1,
            vars: 0,
        };
        {
            let mut header = FstHeaderWriter::new(&mut out, &info).map_err(error)?;
            header
                .scope(&netlist.name, "", FstScopeType::Module)
                .map_err(error)?;
            declared.var(&mut header, "clk", 1, None).map_err(error)?;
            declare_scope(&mut header, &root, netlist, &mut declared).map_err(error)?;
            header.up_scope().map_err(error)?;
            // The hierarchy and the geometry; the crate's value-change writer is not used.
            header.finish().map_err(error)?;
        }
        let mut frames = vec![0; declared.widths.len() + 1];
        for (h, w) in declared.widths.iter().enumerate() {
            frames[h + 1] = frames[h] + *w as usize;
        }
        let vars: Vec<Var> = declared
            .ids
            .iter()
            .enumerate()
            .filter_map(|(s, id)| {
                id.map(|(_, handle)| Var {
                    signal: s,
                    width: netlist.signals[s].format.width,
                    handle,
                    frame: frames[handle],
                })
            })
            .collect();
        let signals = netlist.signals.len();
        let mut changing = vec![Changing::default(); signals];
        for var in &vars {
            changing[var.signal] = Changing::new(var.width);
        }
        let gatherer = Gatherer::new(netlist, &vars);
        Ok(FstTrace {
            out,
            section: Section {
                gathered: Gathered::new(declared.widths.len(), frames[declared.widths.len()]),
                clk: Changing::new(1),
                pending: 0,
            },
            encoder: Encoder::new(),
            end_time: 0,
            last_values: vec![0; vars.len()],
            vars,
            changing,
            gatherer,
            batch: Batch::default(),
            batch_cycles: batch_cycles(signals),
            signals,
            started: false,
            finished: false,
            scopes: declared.scopes,
            var_count: declared.vars,
            sections: 0,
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

/// What the header declares: each signal's FST id and handle, each handle's width (handle 0 is
/// the clock), the scopes and variables.
struct Declared {
    ids: Vec<Option<(FstSignalId, usize)>>,
    widths: Vec<u32>,
    scopes: u64,
    vars: u64,
}

impl Declared {
    /// Declares a variable of `width` bits, a new signal or an alias of `alias`; its handle.
    fn var<W: Write + Seek>(
        &mut self,
        header: &mut FstHeaderWriter<W>,
        name: &str,
        width: u32,
        alias: Option<(FstSignalId, usize)>,
    ) -> fst_writer::Result<(FstSignalId, usize)> {
        let id = header.var(
            name,
            FstSignalType::bit_vec(width),
            FstVarType::Wire,
            FstVarDirection::Implicit,
            alias.map(|a| a.0),
        )?;
        self.vars += 1;
        Ok(match alias {
            Some(a) => a,
            None => {
                self.widths.push(width);
                (id, self.widths.len() - 1)
            }
        })
    }
}

/// Declares a scope's variables (a signal seen before as an alias of its first variable) and
/// its sub-scopes.
fn declare_scope<W: Write + Seek>(
    header: &mut FstHeaderWriter<W>,
    scope: &Scope,
    netlist: &Netlist,
    declared: &mut Declared,
) -> fst_writer::Result<()> {
    for (name, signal) in &scope.vars {
        let s = *signal as usize;
        let width = netlist.signals[s].format.width;
        let id = declared.var(header, name, width, declared.ids[s])?;
        declared.ids[s] = Some(id);
    }
    for (name, child) in &scope.children {
        header.scope(name, "", FstScopeType::Module)?;
        declared.scopes += 1;
        declare_scope(header, child, netlist, declared)?;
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

/// Appends `value` as an FST variable-length integer (7 bits a byte, least significant first).
#[inline]
fn varint(out: &mut Vec<u8>, mut value: u64) {
    while value >= 0x80 {
        out.push(value as u8 | 0x80);
        value >>= 7;
    }
    out.push(value as u8);
}

/// The variable-length integer at the start of `bytes` (as [`varint`] writes it) and the
/// bytes it takes.
fn read_varint(bytes: &[u8]) -> (u64, usize) {
    let mut value = 0;
    for (k, &byte) in bytes.iter().enumerate() {
        value |= u64::from(byte & 0x7F) << (7 * k);
        if byte < 0x80 {
            return (value, k + 1);
        }
    }
    panic!("a variable-length integer ends within its bytes")
}

/// Appends `value` as a signed variable-length integer (two's complement, 7 bits a byte).
fn signed_varint(out: &mut Vec<u8>, mut value: i64) {
    loop {
        let byte = (value & 0x7f) as u8;
        value >>= 7;
        if (value == 0 && byte & 0x40 == 0) || (value == -1 && byte & 0x40 != 0) {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

/// The value changes of one section: the frame (every value at the section's start, as
/// digits), the time table, each signal's changes.
struct Gathered {
    start_time: u64,
    /// The last time of the table (the start time while it is empty).
    end_time: u64,
    frame: Vec<u8>,
    /// Times, each the difference from the one before (the first from 0).
    times: Vec<u8>,
    entries: u32,
    /// Per handle: its changes, each the time-table index since its previous change (and for
    /// one bit its value) as an integer, then a vector's bits packed most significant first.
    /// Empty while the section is gathered (the changes are with [`Changing`]).
    changes: Vec<Vec<u8>>,
}

impl Gathered {
    /// Empty, for `handles` signals and a frame of `frame` digits.
    fn new(handles: usize, frame: usize) -> Gathered {
        Gathered {
            start_time: 0,
            end_time: 0,
            frame: vec![b'x'; frame],
            times: Vec::new(),
            entries: 0,
            changes: vec![Vec::new(); handles],
        }
    }

    /// Empties it for the section that starts at `time`.
    fn restart(&mut self, time: u64) {
        self.start_time = time;
        self.end_time = time;
        self.times.clear();
        self.entries = 0;
        for c in &mut self.changes {
            c.clear();
        }
    }
}

/// Compresses the signals' changes section after section, with LZ4 where that is shorter.
/// Most of the time compressing goes on changes that shrink little (a signal of random
/// values), so a long run of changes is tried on its first [`SAMPLE`] bytes first: unless those
/// shrink by a quarter the whole is stored as it is. (Against a threshold of an eighth, on
/// `glint sim fig2_cosn --random 200000`, the file is 5 % larger and compressing takes 23 %
/// fewer instructions.) A signal whose changes did not shrink is then not tried for the next
/// [`UNTRIED`] sections: a signal's values tend to stay as random as they were. The sections
/// go through one `Compressor` in order, so the bytes are the same whatever the threads'
/// timing.
#[derive(Default)]
struct Compressor {
    /// By handle, the sections still to be stored untried.
    untried: Vec<u8>,
}

impl Compressor {
    /// The changes `data` of signal `handle` compressed into `into`, when they are tried and
    /// that is shorter: the compressed length (`into` is grown as needed and may end past it).
    fn compress(&mut self, handle: usize, data: &[u8], into: &mut Vec<u8>) -> Option<usize> {
        if data.len() < MIN_COMPRESSED {
            return None;
        }
        if handle >= self.untried.len() {
            self.untried.resize(handle + 1, 0);
        }
        let untried = &mut self.untried[handle];
        if *untried > 0 {
            *untried -= 1;
            return None;
        }
        let sample_shrinks =
            data.len() < 4 * SAMPLE || 4 * lz4_flex::compress(&data[..SAMPLE]).len() <= 3 * SAMPLE;
        let compressed = sample_shrinks
            .then(|| {
                let room = lz4_flex::block::get_maximum_output_size(data.len());
                if into.len() < room {
                    into.resize(room, 0);
                }
                lz4_flex::compress_into(data, into).expect("room for the worst case")
            })
            .filter(|&len| len < data.len());
        if compressed.is_none() {
            *untried = UNTRIED;
        }
        compressed
    }
}

/// What a section takes besides its lists of changes, as `fst-writer` writes it: what is
/// compressed is compressed first, so that the section's length is known before its first
/// byte, and the lists stored as they are go out from where they were gathered.
#[derive(Default)]
struct Encoded {
    /// From the block type to the frame and the count of handles.
    head: Vec<u8>,
    /// The compressed changes, each after the varint of its length before compression.
    packed: Vec<u8>,
    /// By handle with changes, in order: where its compressed changes end in `packed`, or
    /// `None` where they are stored as they are.
    ends: Vec<Option<usize>>,
    /// The offsets table and the time table.
    tail: Vec<u8>,
}

/// A varint 0: the length before compression of changes stored as they are.
const STORED: [u8; 1] = [0];

impl Encoded {
    /// Encodes `section`, compressing with `compressor`.
    fn encode(&mut self, section: &Gathered, compressor: &mut Compressor, room: &mut Vec<u8>) {
        let (head, tail) = (&mut self.head, &mut self.tail);
        head.clear();
        head.push(VALUE_CHANGE_BLOCK);
        // Section length (from here) and memory needed, filled in below.
        head.extend_from_slice(&0u64.to_be_bytes());
        head.extend_from_slice(&section.start_time.to_be_bytes());
        head.extend_from_slice(&section.end_time.to_be_bytes());
        head.extend_from_slice(&0u64.to_be_bytes());
        // The frame, uncompressed.
        varint(head, section.frame.len() as u64);
        varint(head, section.frame.len() as u64);
        varint(head, section.changes.len() as u64);
        head.extend_from_slice(&section.frame);
        varint(head, section.changes.len() as u64);
        head.push(b'4');
        // Each signal's changes, LZ4 where that is shorter, and the offsets table (in
        // `tail`): a run of signals without changes as a count, the others as the distance
        // from the one before.
        self.packed.clear();
        self.ends.clear();
        tail.clear();
        let mut at = head.len();
        let mut previous = at - 1;
        let mut zeros = 0u64;
        let mut memory = 0u64;
        for (handle, data) in section.changes.iter().enumerate() {
            if data.is_empty() {
                zeros += 1;
                continue;
            }
            if zeros > 0 {
                varint(tail, zeros << 1);
                zeros = 0;
            }
            memory += data.len() as u64;
            let start = at;
            match compressor.compress(handle, data, room) {
                Some(len) => {
                    let from = self.packed.len();
                    varint(&mut self.packed, data.len() as u64);
                    self.packed.extend_from_slice(&room[..len]);
                    at += self.packed.len() - from;
                    self.ends.push(Some(self.packed.len()));
                }
                None => {
                    at += STORED.len() + data.len();
                    self.ends.push(None);
                }
            }
            signed_varint(tail, (((start - previous) as i64) << 1) | 1);
            previous = start;
        }
        if zeros > 0 {
            varint(tail, zeros << 1);
        }
        let offsets = tail.len() as u64;
        tail.extend_from_slice(&offsets.to_be_bytes());
        // The time table, compressed where that is shorter, then its lengths and entries.
        let compressed =
            miniz_oxide::deflate::compress_to_vec_zlib(&section.times, TIME_TABLE_LEVEL);
        let table = if compressed.len() < section.times.len() {
            &compressed
        } else {
            &section.times
        };
        tail.extend_from_slice(table);
        tail.extend_from_slice(&(section.times.len() as u64).to_be_bytes());
        tail.extend_from_slice(&(table.len() as u64).to_be_bytes());
        tail.extend_from_slice(&u64::from(section.entries).to_be_bytes());
        let len = (at + tail.len() - 1) as u64;
        head[1..9].copy_from_slice(&len.to_be_bytes());
        head[25..33].copy_from_slice(&memory.to_be_bytes());
    }

    /// The section's bytes in order: these parts, and `section`'s lists stored as they are.
    fn parts<'a>(&'a self, section: &'a Gathered) -> Vec<IoSlice<'a>> {
        let mut parts = Vec::with_capacity(2 * self.ends.len() + 2);
        parts.push(IoSlice::new(&self.head));
        let mut packed_from = 0;
        let changed = section.changes.iter().filter(|data| !data.is_empty());
        for (data, end) in changed.zip(&self.ends) {
            match *end {
                Some(end) => {
                    parts.push(IoSlice::new(&self.packed[packed_from..end]));
                    packed_from = end;
                }
                None => {
                    parts.push(IoSlice::new(&STORED));
                    parts.push(IoSlice::new(data));
                }
            }
        }
        parts.push(IoSlice::new(&self.tail));
        parts
    }
}

/// Encodes and compresses the sections on a thread of its own while the next is gathered,
/// handing each back in order with what it takes besides its lists; the lists go out from
/// where they were gathered, and the section's buffers are then reused.
struct Encoder {
    sections: Option<Sender<Gathered>>,
    encoded: Receiver<(Gathered, Encoded)>,
    /// What sections already written took, back to the thread for reuse.
    written: Sender<Encoded>,
    worker: Option<JoinHandle<()>>,
    /// Sections sent and not yet written.
    in_flight: usize,
    /// Sections written, their buffers to gather the next in.
    spare: Vec<Gathered>,
}

impl Encoder {
    fn new() -> Encoder {
        let (sections, to_encode) = channel::<Gathered>();
        let (done, encoded) = channel();
        let (written, reuse) = channel::<Encoded>();
        let worker = std::thread::spawn(move || {
            let mut compressor = Compressor::default();
            let mut room = Vec::new();
            for gathered in to_encode {
                let mut encoded = reuse.try_recv().unwrap_or_default();
                encoded.encode(&gathered, &mut compressor, &mut room);
                if done.send((gathered, encoded)).is_err() {
                    return;
                }
            }
        });
        Encoder {
            sections: Some(sections),
            encoded,
            written,
            worker: Some(worker),
            in_flight: 0,
            spare: Vec::new(),
        }
    }

    /// The buffers of a section already written, if one is back.
    fn spare(&mut self) -> Option<Gathered> {
        self.spare.pop()
    }

    /// Writes to `out` the sections already encoded (waiting while [`IN_FLIGHT`] are not) and
    /// hands `gathered` over to be encoded.
    fn send<W: Write + Seek>(
        &mut self,
        gathered: Gathered,
        out: &mut Positioned<W>,
    ) -> std::io::Result<()> {
        while let Ok(encoded) = self.encoded.try_recv() {
            self.in_flight -= 1;
            self.write(encoded, out)?;
        }
        while self.in_flight >= IN_FLIGHT {
            self.write_next(out)?;
        }
        let sent = self.sections.as_ref().map(|s| s.send(gathered));
        if sent.is_none_or(|s| s.is_err()) {
            self.stopped();
        }
        self.in_flight += 1;
        Ok(())
    }

    /// Waits for the next section encoded and writes it to `out`.
    fn write_next<W: Write + Seek>(&mut self, out: &mut Positioned<W>) -> std::io::Result<()> {
        match self.encoded.recv() {
            Ok(encoded) => self.write(encoded, out)?,
            Err(_) => self.stopped(),
        }
        self.in_flight -= 1;
        Ok(())
    }

    /// Writes an encoded section to `out` and keeps its buffers.
    fn write<W: Write + Seek>(
        &mut self,
        (gathered, encoded): (Gathered, Encoded),
        out: &mut Positioned<W>,
    ) -> std::io::Result<()> {
        out.write_parts(&mut encoded.parts(&gathered))?;
        self.spare.push(gathered);
        // The thread may have ended (at the run's end).
        let _ = self.written.send(encoded);
        Ok(())
    }

    /// Hands the `last` section over, writes every section still to be written to `out`,
    /// and ends the thread.
    fn finish<W: Write + Seek>(
        &mut self,
        last: Gathered,
        out: &mut Positioned<W>,
    ) -> std::io::Result<()> {
        self.send(last, out)?;
        self.sections = None;
        while self.in_flight > 0 {
            self.write_next(out)?;
        }
        if let Some(worker) = self.worker.take() {
            worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        }
        Ok(())
    }

    /// The thread stopped before its work was done: it panicked, and so does this.
    fn stopped(&mut self) -> ! {
        let worker = self.worker.take().expect("the encoder's thread");
        match worker.join() {
            Err(panic) => std::panic::resume_unwind(panic),
            Ok(()) => panic!("the FST encoder's thread stopped early"),
        }
    }
}

/// The section being gathered, and what it needs that is not written.
struct Section {
    gathered: Gathered,
    /// How the clock's changes are recorded (each variable keeps its own).
    clk: Changing,
    /// Bytes of changes gathered.
    pending: usize,
}

impl Section {
    /// Starts the table's next time, later than the last; its index.
    #[inline]
    fn time(&mut self, time: u64) -> u32 {
        let g = &mut self.gathered;
        let from = if g.entries == 0 { 0 } else { g.end_time };
        varint(&mut g.times, time - from);
        g.end_time = time;
        g.entries += 1;
        g.entries - 1
    }

    /// Records the clock's level at time index `index`.
    #[inline]
    fn clock(&mut self, index: u32, level: u64) {
        self.pending += self.clk.record(index, level);
    }

    /// Both times of the cycle after the last, and the clock's edges at them: half a period
    /// after the time before each, the clock changing at the entry after its last change,
    /// so every byte is known (as [`Section::time`] and [`Section::clock`] would write them).
    #[inline]
    fn next_cycle(&mut self) {
        const HALF: u8 = (PERIOD_NS / 2) as u8;
        // A change one entry after the last: (1 << 2) | (level << 1).
        const EDGES: [u8; 2] = [0b110, 0b100];
        let g = &mut self.gathered;
        debug_assert!(g.entries > 0 && self.clk.last + 1 == g.entries);
        g.times.extend_from_slice(&[HALF, HALF]);
        g.end_time += PERIOD_NS;
        g.entries += 2;
        self.clk.changes.extend_from_slice(&EDGES);
        self.clk.last += 2;
        self.pending += 2;
    }
}

const _: () = assert!(PERIOD_NS / 2 < 0x80, "half a period is a one-byte integer");

/// [`Changing::record`] of a change whose integer takes more than one byte: `head`, then
/// `bytes` of `top` (the value's bits at the top of a word).
#[cold]
fn record_long(out: &mut Vec<u8>, head: u64, bytes: usize, top: u64) -> usize {
    let len = out.len();
    varint(out, head);
    out.extend_from_slice(&top.to_be_bytes()[..bytes]);
    out.len() - len
}

impl<W: Write + Seek> Trace for FstTrace<W> {
    fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()> {
        self.batch.cycles.push(cycle);
        self.batch.values.extend_from_slice(&values[..self.signals]);
        if self.batch.cycles.len() < self.batch_cycles {
            return Ok(());
        }
        self.gather_batch()
    }

    fn finish(&mut self, cycles: u64) -> Result<()> {
        if self.finished {
            return Ok(());
        }
        self.gather_batch()?;
        self.finished = true;
        let end = cycles * PERIOD_NS;
        if end > self.section.gathered.end_time {
            self.section.time(end);
        }
        self.hand_over_changes();
        let last = std::mem::replace(&mut self.section.gathered, Gathered::new(0, 0));
        self.sections += 1;
        self.end_time = last.end_time;
        let handles = last.changes.len();
        self.encoder
            .finish(last, &mut self.out)
            .and_then(|()| self.write_counts(handles))
            .map_err(|e| write_error(&self.error_name, e.into()))
    }

    fn as_split(&mut self) -> Option<&mut dyn Split> {
        Some(self)
    }
}

impl<W: Write + Seek> Split for FstTrace<W> {
    fn formatter(&self) -> Box<dyn Formatter + Send> {
        Box::new(self.gatherer.clone())
    }

    fn write_formatted(&mut self, bytes: &[u8]) -> Result<()> {
        // Any cycles given here before come first.
        self.gather_batch()?;
        self.place(bytes)
            .map_err(|e| write_error(&self.error_name, e.into()))
    }

    fn write_cycles(
        &mut self,
        _: &mut dyn Formatter,
        before: Option<&[u64]>,
        cycles: &[u64],
        values: &[u64],
        signals: usize,
        _: &mut Vec<u8>,
    ) -> Result<()> {
        debug_assert_eq!(signals, self.signals);
        self.gather_batch()?;
        self.record(before, cycles, values)
            .map_err(|e| write_error(&self.error_name, e.into()))
    }
}

impl<W: Write + Seek> FstTrace<W> {
    /// Records the cycles given one at a time, if any.
    fn gather_batch(&mut self) -> Result<()> {
        let mut batch = std::mem::take(&mut self.batch);
        if batch.cycles.is_empty() {
            self.batch = batch;
            return Ok(());
        }
        let before = (!batch.before.is_empty()).then_some(&batch.before[..]);
        let recorded = self.record(before, &batch.cycles, &batch.values);
        let last = batch.values.len() - self.signals;
        batch.before.clear();
        batch.before.extend_from_slice(&batch.values[last..]);
        batch.cycles.clear();
        batch.values.clear();
        self.batch = batch;
        recorded.map_err(|e| write_error(&self.error_name, e.into()))
    }

    /// Records `cycles` (whole cycles of `signals` values each in `values`, after a cycle
    /// whose values were `before`, `None` for the run's first) in the section, after the
    /// cycles before them: the bytes placing what a [`Gatherer`] gathered of them gives,
    /// each change recorded straight into its signal's list. A section ends only between
    /// batches.
    fn record(
        &mut self,
        before: Option<&[u64]>,
        cycles: &[u64],
        values: &[u64],
    ) -> std::io::Result<()> {
        let signals = self.signals;
        let first_values = before.is_none().then(|| {
            self.vars
                .iter()
                .map(|var| values[var.signal])
                .collect::<Vec<_>>()
        });
        let (base, missing) = self.place_cycles(cycles.iter().copied(), first_values.as_deref())?;
        let changes = &mut self.gatherer.changes;
        let compared = match before {
            Some(before) => {
                changes.reset(before);
                0
            }
            None => {
                changes.reset(&values[..signals]);
                1
            }
        };
        let changing = &mut self.changing;
        let mut pending = 0;
        for (k, row) in values.chunks_exact(signals).enumerate().skip(compared) {
            let index = base + 2 * k as u32 - missing;
            pending = changes.scan(row, pending, |pending, s, v| {
                debug_assert!(s < changing.len());
                // SAFETY: a changed signal is a signal of the netlist, and there is a
                // `Changing` for each.
                pending + unsafe { changing.get_unchecked_mut(s) }.record(index, v)
            });
        }
        self.section.pending += pending;
        let last = &values[values.len() - signals..];
        for (value, var) in self.last_values.iter_mut().zip(&self.vars) {
            *value = last[var.signal];
        }
        self.started = true;
        Ok(())
    }

    /// Places a batch a [`Gatherer`] gathered in the section, after the cycles before
    /// it: its times and clock edges, then each signal's run of changes, its first change
    /// packed now that its index is known. A section ends only between batches.
    fn place(&mut self, gathered: &[u8]) -> std::io::Result<()> {
        let mut read = Reader(gathered);
        let cycles = read.bytes();
        let first_values = (read.byte() == 1).then(|| {
            read.take(8 * self.vars.len())
                .chunks_exact(8)
                .map(word)
                .collect::<Vec<_>>()
        });
        let last_values = read.take(8 * self.vars.len());
        let (base, missing) =
            self.place_cycles(cycles.chunks_exact(8).map(word), first_values.as_deref())?;
        let section = &mut self.section;
        for _ in 0..read.int() {
            let signal = read.int() as usize;
            let (first_cycle, last_entry) = (read.int(), read.int());
            let first_value = word(read.take(8));
            let rest = read.bytes();
            let changing = &mut self.changing[signal];
            section.pending += changing.record(base + 2 * first_cycle - missing, first_value);
            changing.changes.extend_from_slice(rest);
            section.pending += rest.len();
            changing.last = base + last_entry - missing;
        }
        for (last, value) in self.last_values.iter_mut().zip(last_values.chunks_exact(8)) {
            *last = word(value);
        }
        self.started = true;
        Ok(())
    }

    /// Ends the section if it is full, then places a batch's `cycles` in it: their times and
    /// clock edges, and for the run's first batch its first cycle's `first_values` (of the
    /// traced signals, in `vars`' order): the frame, or changes. The section's time entries
    /// before the batch, and those its first cycle has not (1 where its values are the frame:
    /// the run's first cycle at the start of the first section has no rising edge), so that
    /// the `k`-th cycle rises at entry `base + 2·k - missing`.
    fn place_cycles(
        &mut self,
        cycles: impl Iterator<Item = u64>,
        first_values: Option<&[u64]>,
    ) -> std::io::Result<(u32, u32)> {
        if self.started && self.section.pending >= SECTION_BYTES {
            self.write_section()?;
        }
        let section = &mut self.section;
        let base = section.gathered.entries;
        let mut missing = 0;
        let mut last_cycle = None;
        for (k, cycle) in cycles.enumerate() {
            let consecutive = last_cycle.is_some_and(|last| last + 1 == cycle);
            last_cycle = Some(cycle);
            if consecutive {
                section.next_cycle();
                continue;
            }
            let time = cycle * PERIOD_NS;
            match first_values.filter(|_| k == 0) {
                Some(values) if time == section.gathered.start_time => {
                    // The first values of the run are the first section's frame.
                    let frame = &mut section.gathered.frame;
                    frame[0] = b'1';
                    let mut digits = [0u8; 64];
                    for (var, &value) in self.vars.iter().zip(values) {
                        let d = digits_of(value, var.width, &mut digits);
                        frame[var.frame..var.frame + d.len()].copy_from_slice(d);
                    }
                    missing = 1;
                }
                Some(values) => {
                    // The run's first cycle past the section's start: every value is a change.
                    let index = section.time(time);
                    section.clock(index, 1);
                    for (var, &value) in self.vars.iter().zip(values) {
                        section.pending += self.changing[var.signal].record(index, value);
                    }
                }
                None => {
                    let index = section.time(time);
                    section.clock(index, 1);
                }
            }
            let index = section.time(time + PERIOD_NS / 2);
            section.clock(index, 0);
        }
        Ok((base, missing))
    }

    /// Hands the section gathered over to be written and starts the next from the values now.
    fn write_section(&mut self) -> std::io::Result<()> {
        self.hand_over_changes();
        let g = &self.section.gathered;
        let end = g.end_time;
        let next = self
            .encoder
            .spare()
            .unwrap_or_else(|| Gathered::new(g.changes.len(), g.frame.len()));
        let full = std::mem::replace(&mut self.section.gathered, next);
        self.encoder.send(full, &mut self.out)?;
        self.sections += 1;
        self.end_time = end;
        let section = &mut self.section;
        section.gathered.restart(end);
        section.clk.last = 0;
        section.pending = 0;
        let frame = &mut section.gathered.frame;
        // The clock is low between cycles.
        frame[0] = b'0';
        let mut digits = [0u8; 64];
        for (v, var) in self.vars.iter().enumerate() {
            self.changing[var.signal].last = 0;
            let d = digits_of(self.last_values[v], var.width, &mut digits);
            frame[var.frame..var.frame + d.len()].copy_from_slice(d);
        }
        Ok(())
    }

    /// Swaps each signal's changes with the section's list of its handle (empty while the
    /// section is gathered): the section takes the changes, the signal an empty list.
    fn hand_over_changes(&mut self) {
        let lists = &mut self.section.gathered.changes;
        let swap = |changes: &mut Vec<u8>, list: &mut Vec<u8>| {
            std::mem::swap(changes, list);
            // A new section's list grows at once to the last one's length, not by doubling.
            changes.reserve(list.len());
        };
        swap(&mut self.section.clk.changes, &mut lists[0]);
        for var in &self.vars {
            swap(
                &mut self.changing[var.signal].changes,
                &mut lists[var.handle],
            );
        }
    }

    /// Fills in the header's end time and counts, then writes everything out.
    fn write_counts(&mut self, handles: usize) -> std::io::Result<()> {
        let out = &mut self.out;
        out.seek(SeekFrom::Start(HEADER_END_TIME))?;
        out.write_all(&self.end_time.to_be_bytes())?;
        out.seek(SeekFrom::Start(HEADER_COUNTS))?;
        for count in [self.scopes, self.var_count, handles as u64, self.sections] {
            out.write_all(&count.to_be_bytes())?;
        }
        out.flush()
    }
}

/// A buffered output that knows its own position: writes gather in memory and go out in large
/// blocks; a seek into the bytes still held moves within them, any other seek writes them out
/// and seeks the output.
struct Positioned<W: Write + Seek> {
    out: W,
    /// Bytes not yet written, from output position `base`.
    buffer: Vec<u8>,
    base: u64,
    /// Position within `buffer`.
    cursor: usize,
}

impl<W: Write + Seek> Positioned<W> {
    /// Wraps `out`, whose position must be its start.
    fn new(out: W) -> Positioned<W> {
        Positioned {
            out,
            buffer: Vec::with_capacity(BUFFER),
            base: 0,
            cursor: 0,
        }
    }

    /// Writes `parts` in order straight to the output, after the bytes held.
    fn write_parts(&mut self, mut parts: &mut [IoSlice<'_>]) -> std::io::Result<()> {
        debug_assert_eq!(self.cursor, self.buffer.len(), "parts go at the end");
        self.write_out()?;
        IoSlice::advance_slices(&mut parts, 0);
        while !parts.is_empty() {
            let n = match self.out.write_vectored(parts) {
                Ok(0) => return Err(std::io::ErrorKind::WriteZero.into()),
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            self.base += n as u64;
            IoSlice::advance_slices(&mut parts, n);
        }
        Ok(())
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
    fn changes_are_packed_as_the_crate_packs_digits() {
        let (mut bit, mut vector) = (Changing::new(1), Changing::new(12));
        // A bit: (delta << 2) | (value << 1), one byte while the delta is under 32.
        assert_eq!(bit.record(3, 1), 1);
        assert_eq!(bit.changes, [(3 << 2) | 2]);
        // A vector: delta << 1, then the bits most significant first, the last byte padded.
        vector.last = 3;
        assert_eq!(vector.record(4, 0xA5C), 3);
        assert_eq!(vector.changes, [1 << 1, 0xA5, 0xC0]);
        let mut wide = Changing {
            last: 4,
            ..Changing::new(64)
        };
        assert_eq!(wide.record(5, 1 << 63 | 1), 9);
        assert_eq!(wide.changes, [2, 0x80, 0, 0, 0, 0, 0, 0, 1]);
        // Far apart: the integer takes two bytes.
        bit.last = 5;
        assert_eq!(bit.record(5 + 200, 0), 2);
        assert_eq!(bit.changes, [(3 << 2) | 2, 0xa0, 0x06]);
        let mut nine = Changing {
            last: 205,
            ..Changing::new(9)
        };
        assert_eq!(nine.record(205 + 100, 0x1FF), 4);
        assert_eq!(nine.changes, [0xc8, 0x01, 0xFF, 0x80]);
        assert_eq!(nine.last, 305);
        // Appended after the changes before, only the bytes that count.
        assert_eq!(vector.record(6, 0x001), 3);
        assert_eq!(vector.changes, [1 << 1, 0xA5, 0xC0, 2 << 1, 0x00, 0x10]);
    }

    #[test]
    fn a_runs_first_change_is_read_back_as_recorded() {
        // Bits, vectors of one to eight bytes, and first indices whose integer takes one
        // byte and more.
        for width in [1, 2, 7, 8, 9, 12, 31, 32, 33, 48, 56, 57, 63, 64] {
            let mask = u64::MAX >> (64 - width);
            let firsts = [
                (0, 0),
                (2, 1),
                (62, mask),
                (64, 0x5A5A_5A5A_5A5A_5A5A & mask),
                (40_000, mask >> 1),
                (u32::MAX - 3, 0x8000_0001 & mask),
            ];
            for (index, value) in firsts {
                let mut run = Changing::new(width);
                let bytes = run.record(index, value);
                run.record(index + 2, !value & mask);
                assert_eq!(
                    run.first(),
                    (index, value, bytes),
                    "width {width}, index {index}, value {value:#x}"
                );
            }
        }
    }

    #[test]
    fn integers_are_written_as_the_crate_writes_them() {
        let mut out = Vec::new();
        for v in [0, 1, 127, 128, 300, u64::MAX] {
            varint(&mut out, v);
        }
        assert_eq!(
            out,
            [
                0, 1, 127, 0x80, 1, 0xac, 2, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,
                1
            ]
        );
        // And read back.
        let mut at = 0;
        for v in [0, 1, 127, 128, 300, u64::MAX] {
            let (read, len) = read_varint(&out[at..]);
            assert_eq!(read, v);
            at += len;
        }
        assert_eq!(at, out.len());
        out.clear();
        for v in [0, 63, 64, -1, -64, -65, 8191] {
            signed_varint(&mut out, v);
        }
        assert_eq!(out, [0, 63, 0xc0, 0, 0x7f, 0x40, 0xbf, 0x7f, 0xff, 0x3f]);
    }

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

    #[test]
    fn parts_go_out_where_plain_writes_would() {
        // Parts written straight out after bytes still held, then a seek back into them (as
        // the header's counts are filled in).
        let mut plain = Cursor::new(Vec::new());
        let mut held = Positioned::new(Cursor::new(Vec::new()));
        let big = vec![9u8; BUFFER + 3];
        let parts: [&[u8]; 4] = [b"head", &[], &big, b"tail"];
        for w in [&mut plain as &mut dyn WriteSeek, &mut held] {
            w.write_all(b"pre-").unwrap();
        }
        for part in parts {
            plain.write_all(part).unwrap();
        }
        let mut slices: Vec<IoSlice> = parts.iter().map(|p| IoSlice::new(p)).collect();
        held.write_parts(&mut slices).unwrap();
        for w in [&mut plain as &mut dyn WriteSeek, &mut held] {
            assert_eq!(w.stream_position().unwrap(), (BUFFER + 15) as u64);
            w.write_all(b"end").unwrap();
            w.seek(SeekFrom::Start(1)).unwrap();
            w.write_all(b"EA").unwrap();
            w.flush().unwrap();
        }
        assert_eq!(held.out.into_inner(), plain.into_inner());
    }

    /// `len` bytes that LZ4 does not shrink.
    fn random_bytes(len: usize, mut state: u64) -> Vec<u8> {
        (0..len)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                state as u8
            })
            .collect()
    }

    #[test]
    fn changes_that_did_not_shrink_are_left_untried_for_a_while() {
        let mut compressor = Compressor::default();
        let mut room = Vec::new();
        let random = random_bytes(6 * SAMPLE, 5);
        let alike: Vec<u8> = (0..6 * SAMPLE).map(|i| (i % 3) as u8).collect();
        let decisions: Vec<(Option<usize>, Option<usize>)> = (0..2 * (UNTRIED as usize + 1))
            .map(|_| {
                let kept = compressor.compress(1, &random, &mut room);
                let shrunk = compressor.compress(2, &alike, &mut room);
                if let Some(len) = shrunk {
                    let back = lz4_flex::decompress(&room[..len], alike.len()).unwrap();
                    assert_eq!(back, alike);
                }
                (kept, shrunk)
            })
            .collect();
        // The random changes are tried (and kept as they are) once every UNTRIED + 1
        // sections; those that shrink are compressed every time.
        for (section, (kept, shrunk)) in decisions.iter().enumerate() {
            assert_eq!(*kept, None, "section {section}");
            assert!(
                shrunk.is_some_and(|len| len < alike.len() / 4),
                "section {section}"
            );
        }
        let untried_after = |sections: usize| {
            let mut compressor = Compressor::default();
            for _ in 0..sections {
                compressor.compress(0, &random, &mut room);
            }
            compressor.untried[0]
        };
        let counts: Vec<u8> = (1..=UNTRIED as usize + 2).map(untried_after).collect();
        let mut expected: Vec<u8> = (0..=UNTRIED).rev().collect();
        expected.push(UNTRIED);
        assert_eq!(counts, expected);
        // Short changes are never tried, and leave no count.
        let mut short = Compressor::default();
        assert_eq!(
            short.compress(3, &alike[..MIN_COMPRESSED - 1], &mut room),
            None
        );
        assert!(short.untried.is_empty());
    }

    trait WriteSeek: Write + Seek {}
    impl<T: Write + Seek> WriteSeek for T {}
}
