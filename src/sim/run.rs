//! Runs a stimulus through a pipeline: one row enters per clock with its valid bit, and each
//! result is matched to its input by order, so latency is measured, not assumed.

use super::{MisfitCounts, Simulator, Trace};
use crate::error::{Error, Result};
use crate::netlist::Netlist;
use crate::stimulus::Stimulus;
use std::collections::VecDeque;

/// One result: the input row it belongs to, when each went in and came out, the output codes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ResultRow {
    /// Index of the stimulus row.
    pub row: usize,
    /// Cycle at which the row was applied.
    pub in_cycle: u64,
    /// Cycle at which `out_valid` presented the result.
    pub out_cycle: u64,
    /// Output codes, in [`Netlist::outputs`] order.
    pub outputs: Vec<u64>,
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// One result per valid stimulus row, in input order.
    pub results: Vec<ResultRow>,
    /// Cycles simulated.
    pub cycles: u64,
    /// Saturations, wraps and unmapped reads per node.
    pub misfits: Vec<MisfitCounts>,
}

impl Outcome {
    /// Smallest and largest latency seen, in cycles.
    pub fn latency(&self) -> Option<(u64, u64)> {
        let lat = self.results.iter().map(|r| r.out_cycle - r.in_cycle);
        Some((lat.clone().min()?, lat.max()?))
    }
}

/// Simulates `stimulus`, telling `trace` about every cycle. Fails if `out_valid` rises with no
/// input waiting, or the pipeline does not deliver every valid input.
pub fn run(
    netlist: &Netlist,
    stimulus: &Stimulus,
    trace: &mut dyn Trace,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Outcome> {
    let mut sim = Simulator::new(netlist);
    let mut pending: VecDeque<(usize, u64)> = VecDeque::new();
    let mut results = Vec::with_capacity(stimulus.rows.len());
    let drain_limit = netlist.registers.len() as u64 + 1;
    let mut idle_after_last = 0u64;
    let mut row = 0usize;
    loop {
        let cycle = sim.cycle();
        if let Some(r) = stimulus.rows.get(row) {
            for (port, &code) in r.codes.iter().enumerate() {
                sim.set_input(port, code);
            }
            sim.set_valid(r.valid);
            if r.valid {
                pending.push_back((row, cycle));
            }
            row += 1;
        } else {
            sim.set_valid(false);
            if pending.is_empty() {
                break;
            }
            idle_after_last += 1;
            if idle_after_last > drain_limit {
                return Err(Error::new(format!(
                    "the pipeline delivered {} results for {} valid inputs: out_valid did not follow in_valid within {drain_limit} cycles",
                    results.len(),
                    results.len() + pending.len()
                ))
                .in_file(netlist.file.clone()));
            }
        }
        sim.settle();
        trace.cycle(cycle, sim.values())?;
        if sim.value(netlist.out_valid) != 0 {
            let Some((input_row, in_cycle)) = pending.pop_front() else {
                return Err(Error::new(format!(
                    "out_valid is 1 at cycle {cycle} with no valid input waiting"
                ))
                .in_file(netlist.file.clone()));
            };
            results.push(ResultRow {
                row: input_row,
                in_cycle,
                out_cycle: cycle,
                outputs: netlist
                    .outputs
                    .iter()
                    .map(|p| sim.value(p.signal))
                    .collect(),
            });
        }
        sim.clock();
        if cycle.is_multiple_of(1 << 16) {
            crate::interrupt::check()?;
            if let Some(bar) = progress {
                bar.set_position(cycle);
            }
        }
    }
    let cycles = sim.cycle();
    trace.finish(cycles)?;
    Ok(Outcome {
        results,
        cycles,
        misfits: (0..netlist.nodes.len()).map(|n| sim.misfits(n)).collect(),
    })
}
