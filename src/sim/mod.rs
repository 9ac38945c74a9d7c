//! The cycle simulator. Each cycle: the inputs are applied, the combinational logic settles in
//! levelised order, the outputs are observed, and on the clock edge every register takes its
//! input at once.

pub mod observe;
mod run;

pub use run::{run, Outcome, ResultRow};

use crate::component::{Ins, Primitive};
use crate::error::Result;
use crate::format::Limited;
use crate::netlist::{Netlist, NodeId, SignalId};

/// Sees every settled cycle: waveform writers and recorders implement it.
pub trait Trace {
    /// Called once per cycle after the logic settles, with every signal's code.
    fn cycle(&mut self, cycle: u64, values: &[u64]) -> Result<()>;
    /// Consecutive cycles from `first` at once, `signals` values each (`values` holds whole
    /// cycles): as [`Trace::cycle`] on each in turn, which is what it does unless a trace
    /// takes them faster together.
    fn cycles(&mut self, first: u64, values: &[u64], signals: usize) -> Result<()> {
        for (cycle, values) in (first..).zip(values.chunks_exact(signals)) {
            self.cycle(cycle, values)?;
        }
        Ok(())
    }
    /// Called once after the last cycle; `cycles` is the number simulated.
    fn finish(&mut self, cycles: u64) -> Result<()>;
    /// This trace as one whose cycles can be formatted on other threads ([`Split`]), where it
    /// is one.
    fn as_split(&mut self) -> Option<&mut dyn Split> {
        None
    }
}

/// A trace whose runs of cycles [`Formatter`]s turn into its bytes apart from it (on another
/// thread); the trace writes the bytes in the cycles' order.
pub trait Split {
    /// A formatter of this trace's cycles.
    fn formatter(&self) -> Box<dyn Formatter + Send>;
    /// Writes the bytes a formatter made of the cycles that follow those already written.
    fn write_formatted(&mut self, bytes: &[u8]) -> Result<()>;
    /// Writes the cycles that follow those already written (as [`Formatter::format`] takes
    /// them), as [`Split::write_formatted`] of their bytes from `formatter` (made in `bytes`)
    /// would; a trace that can take them straight, without the bytes between, does.
    fn write_cycles(
        &mut self,
        formatter: &mut dyn Formatter,
        before: Option<&[u64]>,
        cycles: &[u64],
        values: &[u64],
        signals: usize,
        bytes: &mut Vec<u8>,
    ) -> Result<()> {
        let len = formatter.format(before, cycles, values, signals, bytes);
        self.write_formatted(&bytes[..len])
    }
}

/// Turns runs of cycles into a [`Split`] trace's bytes.
pub trait Formatter {
    /// Formats `cycles` (their values `values`, whole cycles of `signals` each), which follow
    /// a cycle whose values were `before` (`None` where the first is the run's first), as
    /// [`Trace::cycle`] on each would write them, into `bytes` from its start (it is grown as
    /// needed, and may end past what was written); returns how many were written.
    fn format(
        &mut self,
        before: Option<&[u64]>,
        cycles: &[u64],
        values: &[u64],
        signals: usize,
        bytes: &mut Vec<u8>,
    ) -> usize;
}

/// A trace that records nothing.
pub struct NoTrace;

impl Trace for NoTrace {
    fn cycle(&mut self, _: u64, _: &[u64]) -> Result<()> {
        Ok(())
    }
    fn finish(&mut self, _: u64) -> Result<()> {
        Ok(())
    }
}

/// How often each component had to saturate, wrap or read past its end.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct MisfitCounts {
    /// Results clamped to the format's range.
    pub saturated: u64,
    /// Results whose high bits were dropped.
    pub wrapped: u64,
    /// Selects or addresses past the last entry.
    pub unmapped: u64,
}

/// The state of one simulated pipeline.
pub struct Simulator<'n> {
    netlist: &'n Netlist,
    values: Vec<u64>,
    next: Vec<u64>,
    misfits: Vec<MisfitCounts>,
    cycle: u64,
}

impl<'n> Simulator<'n> {
    /// A pipeline at power-on: registers at their reset values, inputs 0, logic settled.
    pub fn new(netlist: &'n Netlist) -> Simulator<'n> {
        let mut values = vec![0u64; netlist.signals.len()];
        for &r in &netlist.registers {
            let node = &netlist.nodes[r];
            if let Primitive::Reg(reg) = &node.kind {
                values[node.output as usize] = reg.reset;
            }
        }
        let mut sim = Simulator {
            netlist,
            values,
            next: vec![0; netlist.registers.len()],
            misfits: vec![MisfitCounts::default(); netlist.nodes.len()],
            cycle: 0,
        };
        sim.settle();
        sim
    }

    /// Sets input port `port` (index into [`Netlist::inputs`]) to a code.
    pub fn set_input(&mut self, port: usize, code: u64) {
        let p = &self.netlist.inputs[port];
        self.values[p.signal as usize] = code & p.format.mask();
    }

    /// Sets `in_valid`.
    pub fn set_valid(&mut self, valid: bool) {
        self.values[self.netlist.in_valid as usize] = valid as u64;
    }

    /// Evaluates the combinational logic in order.
    pub fn settle(&mut self) {
        for &n in &self.netlist.comb_order {
            let node = &self.netlist.nodes[n];
            let (code, limited) = node.kind.eval(Ins::new(&self.values, &node.inputs));
            self.values[node.output as usize] = code;
            if limited != Limited::Exact {
                count(&mut self.misfits[n], limited);
            }
        }
    }

    /// The rising clock edge: every enabled register takes its `d`.
    pub fn clock(&mut self) {
        for (slot, &r) in self.next.iter_mut().zip(&self.netlist.registers) {
            let node = &self.netlist.nodes[r];
            let Primitive::Reg(reg) = &node.kind else {
                unreachable!()
            };
            let enabled = !reg.has_enable || self.values[node.inputs[1] as usize] != 0;
            let out = node.output as usize;
            *slot = if enabled {
                self.values[node.inputs[0] as usize]
            } else {
                self.values[out]
            };
        }
        for (&value, &r) in self.next.iter().zip(&self.netlist.registers) {
            self.values[self.netlist.nodes[r].output as usize] = value;
        }
        self.cycle += 1;
    }

    /// The code on a signal.
    pub fn value(&self, signal: SignalId) -> u64 {
        self.values[signal as usize]
    }

    /// Every signal's code.
    pub fn values(&self) -> &[u64] {
        &self.values
    }

    /// Cycles clocked so far.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// Saturations, wraps and unmapped reads of each node so far.
    pub fn misfits(&self, node: NodeId) -> MisfitCounts {
        self.misfits[node]
    }
}

fn count(counts: &mut MisfitCounts, limited: Limited) {
    match limited {
        Limited::Exact => {}
        Limited::Saturated => counts.saturated += 1,
        Limited::Wrapped => counts.wrapped += 1,
        Limited::Unmapped => counts.unmapped += 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::netlist::{load_source, PipelineSource};

    /// An accumulator: a loop through a register, enabled by in_valid, reset to 0.25.
    const ACCUMULATOR: &str = r#"Pipeline(
        name: "acc",
        inputs: [(name: "x", format: "s2.4")],
        outputs: [(name: "sum", format: "s2.4", from: "r")],
        out_valid: "v",
        components: [
            Add(name: "next", a: "r", b: "x", format: "s2.4", round: Truncate, overflow: Saturate),
            Reg(name: "r", d: "next", en: "in_valid", reset: 0.25),
            Reg(name: "v", d: "in_valid"),
        ],
    )"#;

    #[test]
    fn registers_reset_load_when_enabled_and_hold_otherwise() {
        let net = load_source(ACCUMULATOR, &PipelineSource::Text("acc.ron".into())).unwrap();
        let r = net.nodes.iter().find(|n| n.name == "r").unwrap().output;
        let mut sim = Simulator::new(&net);
        assert_eq!(sim.value(r), 4, "power-on value 0.25 in s2.4");
        let steps = [(true, 16), (false, 16), (true, 8), (true, 31), (true, 31)];
        let mut seen = Vec::new();
        for (valid, x) in steps {
            sim.set_valid(valid);
            sim.set_input(0, x);
            sim.settle();
            sim.clock();
            seen.push(sim.value(r));
        }
        // 0.25 + 1 = 1.25; held; + 0.5 = 1.75; + 1.9375 saturates at 1.9375 (31).
        assert_eq!(seen, [20, 20, 28, 31, 31]);
        assert_eq!(sim.cycle(), 5);
        let next = net.nodes.iter().position(|n| n.name == "next").unwrap();
        assert!(sim.misfits(next).saturated >= 2);
    }
}
