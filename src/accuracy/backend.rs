//! The simulation backend accuracy sweeps call: a function from batches of input codes to
//! output codes. The reference simulator is one; the compiled kernel is another, bit-exact
//! (tested against the reference on every shipped pipeline and on random netlists).

use crate::error::{Error, Result};
use crate::kernel::{Options, Program, Stream};
use crate::netlist::Netlist;
use crate::sim::observe::{Observed, Observer};
use crate::sim::Simulator;
use std::sync::{Arc, Mutex};

/// Evaluates a pipeline on rows of input codes, bit-exactly.
pub trait Backend: Sync {
    /// `codes` holds rows of `netlist.inputs.len()` input codes, row after row; the result holds
    /// rows of `netlist.outputs.len()` output codes in the same order.
    fn eval(&self, netlist: &Netlist, codes: &[u64]) -> Result<Vec<u64>>;

    /// Like [`Backend::eval`], and adds to `seen` what every component computed (its range of
    /// codes, its saturations and wraps: see [`crate::sim::observe`]). A backend that cannot see
    /// inside the pipeline leaves this to the reference simulator.
    fn eval_observed(
        &self,
        netlist: &Netlist,
        codes: &[u64],
        seen: &mut Observed,
    ) -> Result<Vec<u64>> {
        SimBackend.eval_observed(netlist, codes, seen)
    }
}

/// The reference cycle simulator: one row enters per clock with `in_valid`, results are taken
/// in order as `out_valid` presents them (so the latency is whatever the netlist has).
#[derive(Clone, Copy, Debug, Default)]
pub struct SimBackend;

impl Backend for SimBackend {
    fn eval(&self, netlist: &Netlist, codes: &[u64]) -> Result<Vec<u64>> {
        simulate(netlist, codes, None)
    }

    fn eval_observed(
        &self,
        netlist: &Netlist,
        codes: &[u64],
        seen: &mut Observed,
    ) -> Result<Vec<u64>> {
        simulate(netlist, codes, Some(seen))
    }
}

/// Runs the rows through the reference simulator, observing every cycle when asked.
fn simulate(netlist: &Netlist, codes: &[u64], mut seen: Option<&mut Observed>) -> Result<Vec<u64>> {
    {
        let inputs = netlist.inputs.len().max(1);
        let rows = codes.len() / inputs;
        let mut observer = seen.is_some().then(|| Observer::new(netlist, rows));
        let mut sim = Simulator::new(netlist);
        let mut out = Vec::with_capacity(rows * netlist.outputs.len());
        let drain_limit = rows + netlist.registers.len() + 1;
        let mut delivered = 0;
        let mut cycle = 0;
        while delivered < rows {
            if cycle < rows {
                for (port, &code) in codes[cycle * inputs..][..netlist.inputs.len()]
                    .iter()
                    .enumerate()
                {
                    sim.set_input(port, code);
                }
                sim.set_valid(true);
            } else {
                sim.set_valid(false);
            }
            if let Some(o) = observer.as_mut() {
                o.before_settle(&sim);
            }
            sim.settle();
            if let (Some(o), Some(seen)) = (observer.as_mut(), seen.as_deref_mut()) {
                o.after_settle(&sim, cycle as u64, codes, seen);
            }
            if sim.value(netlist.out_valid) != 0 {
                if delivered >= (cycle + 1).min(rows) {
                    return Err(Error::new(format!(
                        "out_valid is 1 at cycle {cycle} with no valid input waiting"
                    ))
                    .in_file(netlist.file.clone()));
                }
                out.extend(netlist.outputs.iter().map(|p| sim.value(p.signal)));
                delivered += 1;
            }
            sim.clock();
            cycle += 1;
            if cycle > drain_limit {
                return Err(Error::new(format!(
                    "the pipeline delivered {delivered} results for {rows} valid inputs"
                ))
                .in_file(netlist.file.clone()));
            }
        }
        Ok(out)
    }
}

/// The compiled kernel ([`crate::kernel`]) on one lane: the rows enter one per clock with
/// `in_valid`, as in [`SimBackend`], and the results are the same codes. Each netlist is
/// compiled once (its program and native code kept in [`program_of`]'s cache), however many
/// slices a sweep asks for.
#[derive(Clone, Copy, Debug, Default)]
pub struct KernelBackend;

impl Backend for KernelBackend {
    fn eval(&self, netlist: &Netlist, codes: &[u64]) -> Result<Vec<u64>> {
        let rows = codes.len() / netlist.inputs.len().max(1);
        let stream = Stream {
            codes: codes.to_vec(),
            valid: vec![true; rows],
        };
        let run = program_of(netlist).run_stream(&stream, Options::default())?;
        Ok(run.outputs)
    }
}

/// Netlists whose compiled programs are kept.
const CACHED_PROGRAMS: usize = 8;

/// The program of `netlist`, compiled on its first use and kept for the next calls (the last
/// [`CACHED_PROGRAMS`] netlists, told apart by value, not by address).
fn program_of(netlist: &Netlist) -> Arc<Program> {
    static CACHE: Mutex<Vec<(Netlist, Arc<Program>)>> = Mutex::new(Vec::new());
    let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(at) = cache.iter().position(|(n, _)| n == netlist) {
        let entry = cache.remove(at);
        let program = Arc::clone(&entry.1);
        cache.push(entry);
        return program;
    }
    let program = Arc::new(Program::new(netlist));
    if cache.len() == CACHED_PROGRAMS {
        cache.remove(0);
    }
    cache.push((netlist.clone(), Arc::clone(&program)));
    program
}

/// The kernel's lane engine on one lane (`--backend lanes`): [`KernelBackend`] without
/// native code.
#[derive(Clone, Copy, Debug, Default)]
pub struct LanesBackend;

impl Backend for LanesBackend {
    fn eval(&self, netlist: &Netlist, codes: &[u64]) -> Result<Vec<u64>> {
        let rows = codes.len() / netlist.inputs.len().max(1);
        let stream = Stream {
            codes: codes.to_vec(),
            valid: vec![true; rows],
        };
        let options = Options {
            backend: crate::kernel::Backend::Lanes,
            ..Options::default()
        };
        Ok(Program::new(netlist).run_stream(&stream, options)?.outputs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{run, NoTrace};
    use crate::stimulus;

    #[test]
    fn agrees_with_the_stimulus_runner() {
        let net = crate::netlist::load("fig2_cosn").unwrap();
        let stim = stimulus::random(&net, 3000, 11);
        let outcome = run(&net, &stim, &mut NoTrace, None).unwrap();
        let codes: Vec<u64> = stim.rows.iter().flat_map(|r| r.codes.clone()).collect();
        let got = SimBackend.eval(&net, &codes).unwrap();
        let want: Vec<u64> = outcome.results.iter().map(|r| r.outputs[0]).collect();
        assert_eq!(got, want);
        assert_eq!(KernelBackend.eval(&net, &codes).unwrap(), want);
        assert_eq!(LanesBackend.eval(&net, &codes).unwrap(), want);
        assert!(SimBackend.eval(&net, &[]).unwrap().is_empty());
        assert!(KernelBackend.eval(&net, &[]).unwrap().is_empty());
    }
}
