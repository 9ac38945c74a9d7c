//! A waveform written on a thread of its own: the simulating thread copies each cycle's values
//! into a batch and hands full batches over; the writer's thread runs the trace on them in
//! order, so the bytes are the same as written inline. Where the trace is [`Split`] and the
//! writer falls behind (its queue is full), the simulating thread formats the batch itself
//! rather than wait, and hands over the bytes: each batch carries the cycle before it, so
//! either side can format it. A writer's error stops the run at the next batch handed over.

use crate::error::{Error, Result};
use crate::sim::{Formatter, Trace};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::thread::{Scope, ScopedJoinHandle};

/// Bytes of values in one batch: enough to make a hand-over rare (each may wake the other
/// thread, which on a shared machine can take tens of microseconds), few enough to keep the
/// memory in flight small.
const BATCH_BYTES: usize = 2 << 20;

/// Cycles in one batch of `signals` values each: [`BATCH_BYTES`]' worth, from 256 to 16,384.
pub(super) fn batch_cycles(signals: usize) -> usize {
    (BATCH_BYTES / (8 * signals.max(1))).clamp(256, 1 << 14)
}

/// Batches on their way to the writer, beyond the one being filled.
const IN_FLIGHT: usize = 2;

/// Consecutive cycles' values: `cycles[k]`'s are `values[k·signals..(k + 1)·signals]`; for a
/// split trace, `before` holds the values of the cycle before the first (none for the run's
/// first batch).
struct Batch {
    before: Vec<u64>,
    cycles: Vec<u64>,
    values: Vec<u64>,
}

enum Message {
    Cycles(Batch),
    /// A batch the simulating thread formatted: its first `len` bytes.
    Formatted(Vec<u8>, usize),
    Finish(u64),
}

/// Buffers on their way back to the simulating thread, for reuse.
enum Spare {
    Batch(Batch),
    Bytes(Vec<u8>),
}

/// The simulating thread's side: a [`Trace`] that hands cycles to the writer's thread.
pub struct Offload<'scope> {
    signals: usize,
    /// Cycles in a full batch.
    batch_cycles: usize,
    filling: Batch,
    to_writer: Option<SyncSender<Message>>,
    /// Batches and byte buffers the writer is done with, for reuse.
    spare: Receiver<Spare>,
    spare_bytes: Vec<Vec<u8>>,
    /// A batch this thread formatted, to fill next.
    formatted_batch: Option<Batch>,
    /// Where the trace is split: a formatter of its batches on this thread.
    formatter: Option<Box<dyn Formatter + Send>>,
    help: Help,
    writer: Option<ScopedJoinHandle<'scope, Result<()>>>,
}

/// When the simulating thread formats a batch of a split trace itself.
#[derive(Clone, Copy)]
enum Help {
    /// When the writer's queue is full.
    WhenBehind,
    /// Every `k`-th batch (from the first), whatever the writer's queue, with the batches
    /// handed over so far: for tests.
    #[cfg(test)]
    Every(u64, u64),
}

impl<'scope> Offload<'scope> {
    /// Starts `inner`'s thread in `scope`; each cycle hands over the first `signals` values.
    pub fn new<'env>(
        scope: &'scope Scope<'scope, 'env>,
        inner: &'scope mut (dyn Trace + Send),
        signals: usize,
    ) -> Offload<'scope> {
        let (to_writer, from_sim) = sync_channel::<Message>(IN_FLIGHT);
        let (to_sim, spare) = sync_channel::<Spare>(2 * IN_FLIGHT + 2);
        let formatter = inner.as_split().map(|split| split.formatter());
        let mut own = inner.as_split().map(|split| split.formatter());
        let writer = scope.spawn(move || {
            let mut bytes = Vec::new();
            for message in from_sim {
                match message {
                    Message::Cycles(mut batch) => {
                        match own.as_mut() {
                            Some(own) => {
                                let before = batch.before();
                                split(inner).write_cycles(
                                    own.as_mut(),
                                    before,
                                    &batch.cycles,
                                    &batch.values,
                                    signals,
                                    &mut bytes,
                                )?;
                            }
                            None => {
                                let rows = batch.values.chunks_exact(signals);
                                for (&cycle, values) in batch.cycles.iter().zip(rows) {
                                    inner.cycle(cycle, values)?;
                                }
                            }
                        }
                        batch.clear();
                        // The simulating thread may have stopped taking spares.
                        let _ = to_sim.try_send(Spare::Batch(batch));
                    }
                    Message::Formatted(formatted, len) => {
                        split(inner).write_formatted(&formatted[..len])?;
                        let _ = to_sim.try_send(Spare::Bytes(formatted));
                    }
                    Message::Finish(cycles) => return inner.finish(cycles),
                }
            }
            Ok(())
        });
        let batch_cycles = batch_cycles(signals);
        Offload {
            signals,
            batch_cycles,
            filling: Batch::with_room(batch_cycles, signals),
            to_writer: Some(to_writer),
            spare,
            spare_bytes: Vec::new(),
            formatted_batch: None,
            formatter,
            help: Help::WhenBehind,
            writer: Some(writer),
        }
    }

    /// Hands the batch being filled over once it is full, and starts the next.
    fn hand_over_if_full(&mut self) -> Result<()> {
        if self.filling.cycles.len() < self.batch_cycles {
            return Ok(());
        }
        let mut next = self.spare_batch();
        if self.formatter.is_some() {
            let last = self.filling.values.len() - self.signals;
            next.before.extend_from_slice(&self.filling.values[last..]);
        }
        let full = std::mem::replace(&mut self.filling, next);
        let Some(to_writer) = self.to_writer.as_ref().filter(|_| self.formatter.is_some()) else {
            return self.send(Message::Cycles(full));
        };
        // Where the writer has room, it formats the batch; else this thread does.
        let mut full = match self.help {
            Help::WhenBehind => match to_writer.try_send(Message::Cycles(full)) {
                Ok(()) => return Ok(()),
                Err(TrySendError::Full(Message::Cycles(full))) => full,
                Err(TrySendError::Full(_)) => unreachable!("the message tried is a batch"),
                Err(TrySendError::Disconnected(message)) => return self.send(message),
            },
            #[cfg(test)]
            Help::Every(k, sent) => {
                self.help = Help::Every(k, sent + 1);
                if !sent.is_multiple_of(k) {
                    return self.send(Message::Cycles(full));
                }
                full
            }
        };
        let mut bytes = self.spare_bytes.pop().unwrap_or_default();
        let formatter = self.formatter.as_mut().expect("a split trace's formatter");
        let len = full.format(formatter.as_mut(), self.signals, &mut bytes);
        full.clear();
        self.formatted_batch = Some(full);
        self.send(Message::Formatted(bytes, len))
    }

    /// A batch to fill: one formatted here, one the writer is done with, or a new one.
    fn spare_batch(&mut self) -> Batch {
        if let Some(batch) = self.formatted_batch.take() {
            return batch;
        }
        while let Ok(spare) = self.spare.try_recv() {
            match spare {
                Spare::Batch(batch) => return batch,
                Spare::Bytes(bytes) => self.spare_bytes.push(bytes),
            }
        }
        Batch::with_room(self.batch_cycles, self.signals)
    }

    /// Hands `message` to the writer; where the writer has stopped, its error.
    fn send(&mut self, message: Message) -> Result<()> {
        let sent = match &self.to_writer {
            Some(to_writer) => to_writer.send(message).is_ok(),
            None => false,
        };
        if sent {
            return Ok(());
        }
        self.to_writer = None;
        Err(self.join().err().unwrap_or_else(|| {
            Error::new("the waveform's writer stopped before the run's end".to_string())
        }))
    }

    /// Waits for the writer's thread and returns what it ended with.
    fn join(&mut self) -> Result<()> {
        match self.writer.take() {
            Some(writer) => writer
                .join()
                .unwrap_or_else(|_| Err(Error::new("the waveform's writer panicked"))),
            None => Ok(()),
        }
    }
}

/// A trace the offload found split, as one.
fn split(trace: &mut (dyn Trace + Send)) -> &mut dyn crate::sim::Split {
    trace
        .as_split()
        .expect("a trace split when the offload began")
}

impl Batch {
    fn with_room(cycles: usize, signals: usize) -> Batch {
        Batch {
            before: Vec::new(),
            cycles: Vec::with_capacity(cycles),
            values: Vec::with_capacity(cycles * signals),
        }
    }

    /// This batch's bytes, formatted by `formatter` into `bytes`; how many were written.
    fn format(&self, formatter: &mut dyn Formatter, signals: usize, bytes: &mut Vec<u8>) -> usize {
        formatter.format(self.before(), &self.cycles, &self.values, signals, bytes)
    }

    /// The values of the cycle before the first, for a split trace (none for the run's
    /// first batch).
    fn before(&self) -> Option<&[u64]> {
        (!self.before.is_empty()).then_some(&self.before[..])
    }

    fn clear(&mut self) {
        self.before.clear();
        self.cycles.clear();
        self.values.clear();
    }
}

impl Trace for Offload<'_> {
    fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()> {
        self.filling.cycles.push(cycle);
        self.filling
            .values
            .extend_from_slice(&values[..self.signals]);
        self.hand_over_if_full()
    }

    fn cycles(&mut self, first: u64, values: &[u64], signals: usize) -> Result<()> {
        assert_eq!(
            signals, self.signals,
            "whole cycles of the signals handed over"
        );
        let (mut first, mut values) = (first, values);
        while !values.is_empty() {
            let room = self.batch_cycles - self.filling.cycles.len();
            let (now, rest) = values.split_at((room * signals).min(values.len()));
            let taken = (now.len() / signals) as u64;
            self.filling.cycles.extend(first..first + taken);
            self.filling.values.extend_from_slice(now);
            self.hand_over_if_full()?;
            (first, values) = (first + taken, rest);
        }
        Ok(())
    }

    fn finish(&mut self, cycles: u64) -> Result<()> {
        let last = std::mem::replace(&mut self.filling, Batch::with_room(0, 0));
        if !last.cycles.is_empty() {
            self.send(Message::Cycles(last))?;
        }
        self.send(Message::Finish(cycles))?;
        self.to_writer = None;
        self.join()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every cycle and value it is given, and the finish, failing at cycle `fail_at`.
    #[derive(Default)]
    struct Record {
        seen: Vec<(u64, Vec<u64>)>,
        finished: Option<u64>,
        fail_at: Option<u64>,
    }

    impl Trace for Record {
        fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()> {
            if self.fail_at == Some(cycle) {
                return Err(Error::new(format!("disk full at cycle {cycle}")));
            }
            self.seen.push((cycle, values.to_vec()));
            Ok(())
        }
        fn finish(&mut self, cycles: u64) -> Result<()> {
            self.finished = Some(cycles);
            Ok(())
        }
    }

    fn values(cycle: u64) -> Vec<u64> {
        (0..5).map(|s| cycle * 10 + s).collect()
    }

    #[test]
    fn every_cycle_reaches_the_writer_in_order() {
        let cycles = 3 * batch_cycles(3) as u64 + 17;
        let mut inner = Record::default();
        std::thread::scope(|scope| {
            let mut front = Offload::new(scope, &mut inner, 3);
            for c in 0..cycles {
                front.cycle(c, &values(c)).unwrap();
            }
            front.finish(cycles).unwrap();
        });
        assert_eq!(inner.finished, Some(cycles));
        assert_eq!(inner.seen.len(), cycles as usize);
        for (k, (cycle, v)) in inner.seen.iter().enumerate() {
            assert_eq!(*cycle, k as u64);
            assert_eq!(v[..], values(k as u64)[..3]);
        }
    }

    #[test]
    fn runs_of_cycles_reach_the_writer_as_single_cycles_do() {
        let signals = 3;
        let mut inner = Record::default();
        let mut cycle = 0u64;
        std::thread::scope(|scope| {
            let mut front = Offload::new(scope, &mut inner, signals);
            // Runs shorter than a batch, across one, of several, and single cycles between.
            let batch = batch_cycles(signals);
            for run in [1, 7, 300, 0, batch, 3 * batch + 5, 2, 255] {
                let run_values: Vec<u64> = (cycle..cycle + run as u64)
                    .flat_map(|c| values(c)[..signals].to_vec())
                    .collect();
                front.cycles(cycle, &run_values, signals).unwrap();
                cycle += run as u64;
                front.cycle(cycle, &values(cycle)).unwrap();
                cycle += 1;
            }
            front.finish(cycle).unwrap();
        });
        assert_eq!(inner.finished, Some(cycle));
        assert_eq!(inner.seen.len(), cycle as usize);
        for (k, (c, v)) in inner.seen.iter().enumerate() {
            assert_eq!(*c, k as u64);
            assert_eq!(v[..], values(k as u64)[..signals]);
        }
    }

    #[test]
    fn a_writers_error_stops_the_run() {
        let mut inner = Record {
            fail_at: Some(300),
            ..Record::default()
        };
        let err = std::thread::scope(|scope| {
            let mut front = Offload::new(scope, &mut inner, 5);
            let mut c = 0;
            loop {
                if let Err(e) = front.cycle(c, &values(c)) {
                    break e;
                }
                c += 1;
                assert!(
                    c < 100 * batch_cycles(5) as u64,
                    "the error never came back"
                );
            }
        });
        assert!(err.to_string().contains("disk full at cycle 300"), "{err}");
        assert_eq!(inner.seen.len(), 300);
        assert_eq!(inner.finished, None);
    }

    /// A VCD of fig2_cosn's signals over `cycles` cycles of made-up values (some held, some
    /// changing), written inline or through an offload whose simulating thread formats as
    /// `help` says.
    fn vcd_bytes(cycles: u64, help: Option<Help>, fail_after: Option<usize>) -> Result<Vec<u8>> {
        let net = crate::netlist::load("fig2_cosn").expect("a built-in pipeline");
        let mut out = Failing {
            bytes: Vec::new(),
            room: fail_after.unwrap_or(usize::MAX),
        };
        {
            let mut vcd = super::super::vcd::VcdTrace::new(&mut out, &net, "test.vcd")?;
            drive(&mut vcd, &net, cycles, help)?;
        }
        Ok(out.bytes)
    }

    /// The same as an FST.
    fn fst_bytes(cycles: u64, help: Option<Help>) -> Result<Vec<u8>> {
        let net = crate::netlist::load("fig2_cosn").expect("a built-in pipeline");
        let mut out = std::io::Cursor::new(Vec::new());
        {
            let mut fst = super::super::fst::FstTrace::new(&mut out, &net, "test.fst")?;
            drive(&mut fst, &net, cycles, help)?;
        }
        Ok(out.into_inner())
    }

    /// Runs `cycles` cycles of made-up values of `net`'s signals through `trace`, inline
    /// or through an offload whose simulating thread formats as `help` says.
    fn drive(
        trace: &mut (dyn Trace + Send),
        net: &crate::netlist::Netlist,
        cycles: u64,
        help: Option<Help>,
    ) -> Result<()> {
        let signals = net.signals.len();
        let values = |c: u64| -> Vec<u64> {
            (0..signals as u64)
                .map(|s| {
                    let mask = net.signals[s as usize].format.mask();
                    // Signal s changes every (s mod 5) + 1 cycles.
                    ((c / (s % 5 + 1)) * 0x9E37_79B9 + s) & mask
                })
                .collect()
        };
        let Some(help) = help else {
            for c in 0..cycles {
                trace.cycle(c, &values(c))?;
            }
            return trace.finish(cycles);
        };
        std::thread::scope(|scope| -> Result<()> {
            let mut front = Offload::new(scope, trace, signals);
            front.help = help;
            let mut c = 0;
            // Single cycles and runs of them, across batches.
            for run in [1u64, 300, 7, 2 * fig2_batch() + 3].iter().cycle() {
                if c >= cycles {
                    break;
                }
                let run = (*run).min(cycles - c);
                if run == 1 {
                    front.cycle(c, &values(c))?;
                } else {
                    let all: Vec<u64> = (c..c + run).flat_map(values).collect();
                    front.cycles(c, &all, signals)?;
                }
                c += run;
            }
            front.finish(cycles)
        })
    }

    /// Cycles in a batch of fig2_cosn's signals.
    fn fig2_batch() -> u64 {
        let net = crate::netlist::load("fig2_cosn").expect("a built-in pipeline");
        batch_cycles(net.signals.len()) as u64
    }

    /// A file that takes `room` bytes, then fails.
    struct Failing {
        bytes: Vec<u8>,
        room: usize,
    }

    impl std::io::Write for Failing {
        fn write(&mut self, data: &[u8]) -> std::io::Result<usize> {
            if self.bytes.len() + data.len() > self.room {
                return Err(std::io::Error::other("disk full"));
            }
            self.bytes.extend_from_slice(data);
            Ok(data.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// Who formats: the writer where it keeps up, this thread every batch, every other
    /// batch (the two formatters' batches interleaved), every third.
    const HELPS: [Help; 4] = [
        Help::WhenBehind,
        Help::Every(1, 0),
        Help::Every(2, 0),
        Help::Every(3, 0),
    ];

    #[test]
    fn a_split_traces_batches_formatted_on_either_thread_are_the_bytes_written_inline() {
        for cycles in [0, 1, 2, fig2_batch(), 5 * fig2_batch() + 41] {
            let inline = vcd_bytes(cycles, None, None).unwrap();
            assert!(inline.len() > 500, "{} bytes", inline.len());
            for (k, help) in HELPS.into_iter().enumerate() {
                let offloaded = vcd_bytes(cycles, Some(help), None).unwrap();
                assert!(
                    inline == offloaded,
                    "{cycles} cycles, help {k}: {} bytes, inline {}",
                    offloaded.len(),
                    inline.len()
                );
            }
        }
    }

    #[test]
    fn fst_batches_gathered_on_either_thread_are_the_bytes_written_inline() {
        // Enough cycles for several sections: 30 batches take a little over 2 MiB of changes.
        let batches = 30 * (super::super::fst::SECTION_BYTES >> 20) as u64;
        for cycles in [0, 1, 2, fig2_batch(), batches * fig2_batch() + 41] {
            let inline = fst_bytes(cycles, None).unwrap();
            // The header's section count (a big-endian u64 after the scope, variable and
            // signal counts, from byte 41).
            let sections = u64::from_be_bytes(inline[65..73].try_into().unwrap());
            assert_eq!(
                sections > 2,
                cycles > batches * fig2_batch(),
                "{sections} sections"
            );
            for (k, help) in HELPS.into_iter().enumerate() {
                let offloaded = fst_bytes(cycles, Some(help)).unwrap();
                assert!(
                    inline == offloaded,
                    "{cycles} cycles, help {k}: {} bytes, inline {}",
                    offloaded.len(),
                    inline.len()
                );
            }
        }
    }

    #[test]
    fn a_split_traces_write_error_stops_the_run() {
        let whole = vcd_bytes(20 * fig2_batch(), None, None).unwrap().len();
        for help in HELPS {
            let err = vcd_bytes(20 * fig2_batch(), Some(help), Some(whole / 2))
                .unwrap_err()
                .to_string();
            assert!(
                err.contains("disk full") && err.contains("test.vcd"),
                "{err}"
            );
        }
    }
}
