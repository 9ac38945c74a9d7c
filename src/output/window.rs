//! A waveform of part of a run (`--from-cycle`, `--to-cycle`): every cycle is simulated, the
//! cycles outside the window are not dumped. It also notes the first valid output the waveform
//! holds, where its GTKWave view opens.

use crate::error::{Error, Result};
use crate::netlist::{Netlist, SignalId};
use crate::output::gtkw::Span;
use crate::sim::Trace;

/// Passes the cycles `from..=to` to the waveform it wraps.
pub struct Window<'t> {
    inner: &'t mut dyn Trace,
    from: u64,
    to: Option<u64>,
    out_valid: SignalId,
    first: Option<u64>,
    first_out: Option<u64>,
    end: u64,
}

impl<'t> Window<'t> {
    /// Dumps cycles `from` to `to` (inclusive; `None`: to the end) of a run of `net` to `inner`.
    pub fn new(inner: &'t mut dyn Trace, net: &Netlist, from: u64, to: Option<u64>) -> Window<'t> {
        Window {
            inner,
            from,
            to,
            out_valid: net.out_valid,
            first: None,
            first_out: None,
            end: 0,
        }
    }

    /// What the waveform holds, once the run is over.
    pub fn span(&self) -> Span {
        Span {
            from: self.first.unwrap_or(self.from),
            to: self.end,
            first_out: self.first_out,
        }
    }
}

impl Trace for Window<'_> {
    fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()> {
        if cycle < self.from || self.to.is_some_and(|to| cycle > to) {
            return Ok(());
        }
        self.first.get_or_insert(cycle);
        if self.first_out.is_none() && values[self.out_valid as usize] != 0 {
            self.first_out = Some(cycle);
        }
        self.end = cycle + 1;
        self.inner.cycle(cycle, values)
    }

    fn cycles(&mut self, first: u64, values: &[u64], signals: usize) -> Result<()> {
        let end = first + (values.len() / signals) as u64;
        let from = first.max(self.from);
        let to = self.to.map_or(end, |to| end.min(to + 1));
        if from >= to {
            return Ok(());
        }
        let inside = &values[(from - first) as usize * signals..(to - first) as usize * signals];
        self.first.get_or_insert(from);
        if self.first_out.is_none() {
            let out_valid = self.out_valid as usize;
            let valid = inside.chunks_exact(signals).position(|v| v[out_valid] != 0);
            self.first_out = valid.map(|k| from + k as u64);
        }
        self.end = to;
        self.inner.cycles(from, inside, signals)
    }

    fn finish(&mut self, cycles: u64) -> Result<()> {
        if self.first.is_none() && self.from > 0 {
            return Err(Error::new(format!(
                "--from-cycle {} is past the run's end: it has {cycles} cycles (0..={})",
                self.from,
                cycles.saturating_sub(1)
            )));
        }
        self.inner.finish(cycles.min(self.end))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every cycle it is given and the finish.
    #[derive(Default, PartialEq, Debug)]
    struct Record {
        seen: Vec<(u64, Vec<u64>)>,
        finished: Option<u64>,
    }

    impl Trace for Record {
        fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()> {
            self.seen.push((cycle, values.to_vec()));
            Ok(())
        }
        fn finish(&mut self, cycles: u64) -> Result<()> {
            self.finished = Some(cycles);
            Ok(())
        }
    }

    #[test]
    fn runs_of_cycles_are_windowed_as_single_cycles_are() {
        let net = crate::netlist::load("fig2_cosn").expect("a built-in pipeline");
        let signals = net.signals.len();
        let out_valid = net.out_valid as usize;
        // 100 cycles; out_valid rises at cycles 40 and 41 and 90.
        let values: Vec<u64> = (0..100u64)
            .flat_map(|c| {
                let mut v: Vec<u64> = (0..signals as u64).map(|s| c * 1000 + s).collect();
                v[out_valid] = u64::from(matches!(c, 40 | 41 | 90));
                v
            })
            .collect();
        for (from, to) in [
            (0, None),
            (10, Some(50)),
            (45, None),
            (0, Some(0)),
            (95, Some(200)),
            (99, Some(99)),
        ] {
            let (mut single, mut runs) = (Record::default(), Record::default());
            let mut one = Window::new(&mut single, &net, from, to);
            for (c, v) in values.chunks_exact(signals).enumerate() {
                one.cycle(c as u64, v).unwrap();
            }
            let mut many = Window::new(&mut runs, &net, from, to);
            let mut first = 0;
            for run in [3usize, 1, 36, 2, 17, 0, 41] {
                let part = &values[first * signals..(first + run) * signals];
                many.cycles(first as u64, part, signals).unwrap();
                first += run;
            }
            assert_eq!(first, 100);
            assert_eq!(one.span(), many.span(), "from {from} to {to:?}");
            one.finish(100).unwrap();
            many.finish(100).unwrap();
            assert_eq!(single, runs, "from {from} to {to:?}");
        }
    }
}
