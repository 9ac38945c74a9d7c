//! A waveform written on a thread of its own: the simulating thread copies each cycle's values
//! into a batch and hands full batches over; the writer's thread compares, formats and writes
//! them, in order, so the bytes are the same as written inline. A writer's error stops the run
//! at the next batch handed over.

use crate::error::{Error, Result};
use crate::sim::Trace;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::{Scope, ScopedJoinHandle};

/// Cycles in one batch: enough to make a hand-over rare, few enough to stay in the cache.
const BATCH_CYCLES: usize = 256;

/// Batches on their way to the writer, beyond the one being filled.
const IN_FLIGHT: usize = 2;

/// Consecutive cycles' values: `cycles[k]`'s are `values[k·signals..(k + 1)·signals]`.
struct Batch {
    cycles: Vec<u64>,
    values: Vec<u64>,
}

enum Message {
    Cycles(Batch),
    Finish(u64),
}

/// The simulating thread's side: a [`Trace`] that hands cycles to the writer's thread.
pub struct Offload<'scope> {
    signals: usize,
    filling: Batch,
    to_writer: Option<SyncSender<Message>>,
    /// Batches the writer is done with, for reuse.
    spare: Receiver<Batch>,
    writer: Option<ScopedJoinHandle<'scope, Result<()>>>,
}

impl<'scope> Offload<'scope> {
    /// Starts `inner`'s thread in `scope`; each cycle hands over the first `signals` values.
    pub fn new<'env>(
        scope: &'scope Scope<'scope, 'env>,
        inner: &'scope mut (dyn Trace + Send),
        signals: usize,
    ) -> Offload<'scope> {
        let (to_writer, from_sim) = sync_channel::<Message>(IN_FLIGHT);
        let (to_sim, spare) = sync_channel::<Batch>(IN_FLIGHT + 1);
        let writer = scope.spawn(move || {
            for message in from_sim {
                match message {
                    Message::Cycles(mut batch) => {
                        let rows = batch.values.chunks_exact(signals);
                        for (&cycle, values) in batch.cycles.iter().zip(rows) {
                            inner.cycle(cycle, values)?;
                        }
                        batch.cycles.clear();
                        batch.values.clear();
                        // The simulating thread may have stopped taking spares.
                        let _ = to_sim.try_send(batch);
                    }
                    Message::Finish(cycles) => return inner.finish(cycles),
                }
            }
            Ok(())
        });
        Offload {
            signals,
            filling: Batch::with_room(signals),
            to_writer: Some(to_writer),
            spare,
            writer: Some(writer),
        }
    }

    /// Hands the batch being filled over once it is full, and starts the next.
    fn hand_over_if_full(&mut self) -> Result<()> {
        if self.filling.cycles.len() == BATCH_CYCLES {
            let next = self
                .spare
                .try_recv()
                .unwrap_or_else(|_| Batch::with_room(self.signals));
            let full = std::mem::replace(&mut self.filling, next);
            self.send(Message::Cycles(full))?;
        }
        Ok(())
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

impl Batch {
    fn with_room(signals: usize) -> Batch {
        Batch {
            cycles: Vec::with_capacity(BATCH_CYCLES),
            values: Vec::with_capacity(BATCH_CYCLES * signals),
        }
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
            let room = BATCH_CYCLES - self.filling.cycles.len();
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
        let last = std::mem::replace(&mut self.filling, Batch::with_room(0));
        self.send(Message::Cycles(last))?;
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
        let cycles = 3 * BATCH_CYCLES as u64 + 17;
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
            for run in [1, 7, 300, 0, BATCH_CYCLES, 3 * BATCH_CYCLES + 5, 2, 255] {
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
                assert!(c < 100 * BATCH_CYCLES as u64, "the error never came back");
            }
        });
        assert!(err.to_string().contains("disk full at cycle 300"), "{err}");
        assert_eq!(inner.seen.len(), 300);
        assert_eq!(inner.finished, None);
    }
}
