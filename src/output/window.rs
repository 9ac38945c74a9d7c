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
