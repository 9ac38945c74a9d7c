//! What a run sees inside a pipeline: each component's range of output codes, and how often it
//! saturated, wrapped or read past its end, counted only while the component computes on input
//! data (not on power-on register values, nor again on the last row while the pipeline drains).
//!
//! Each component is live in a window of cycles fixed by its register depth from the inputs:
//! a component `lo..=hi` registers after the inputs (over all paths) computes on rows entered at
//! cycles `c − hi ..= c − lo`, so with rows entered at cycles `0..rows` it sees only input data
//! from cycle `hi` to cycle `rows − 1 + lo`, and each row exactly once when `lo = hi` (a balanced
//! pipeline). Components fed by constants alone are counted once.

use super::MisfitCounts;
use crate::component::Primitive;
use crate::format::Limited;
use crate::netlist::{Driver, Netlist, NodeId};

/// One evaluation that did not fit its format.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FirstMisfit {
    /// The input codes of the row it computed on, in [`Netlist::inputs`] order.
    pub inputs: Vec<u64>,
    /// How it did not fit.
    pub how: Limited,
}

/// What runs saw of every component (indexed like [`Netlist::nodes`]).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Observed {
    /// Smallest and largest output integer (`Format::int_of` of the code) while live.
    pub range: Vec<Option<(i128, i128)>>,
    /// Saturations, wraps and unmapped reads while live.
    pub misfits: Vec<MisfitCounts>,
    /// A misfit of each component that had one: the first seen in a run; across merged runs,
    /// the one whose inputs have the smallest key.
    pub first_misfit: Vec<Option<FirstMisfit>>,
}

impl Observed {
    /// Nothing seen yet, for `netlist`.
    pub fn new(netlist: &Netlist) -> Observed {
        let n = netlist.nodes.len();
        Observed {
            range: vec![None; n],
            misfits: vec![MisfitCounts::default(); n],
            first_misfit: vec![None; n],
        }
    }

    /// Adds what another run saw; of two misfits of one component, keeps the one whose inputs
    /// have the smaller `key` (e.g. their position in a sweep), so merging is order-free.
    pub fn merge<K: Ord>(&mut self, other: Observed, key: impl Fn(&[u64]) -> K) {
        for (mine, theirs) in self.range.iter_mut().zip(other.range) {
            *mine = match (*mine, theirs) {
                (Some((a, b)), Some((c, d))) => Some((a.min(c), b.max(d))),
                (x, None) | (None, x) => x,
            };
        }
        for (mine, theirs) in self.misfits.iter_mut().zip(other.misfits) {
            mine.saturated += theirs.saturated;
            mine.wrapped += theirs.wrapped;
            mine.unmapped += theirs.unmapped;
        }
        for (mine, theirs) in self.first_misfit.iter_mut().zip(other.first_misfit) {
            if let Some(t) = theirs {
                if mine
                    .as_ref()
                    .is_none_or(|m| key(&t.inputs) < key(&m.inputs))
                {
                    *mine = Some(t);
                }
            }
        }
    }
}

/// Register depth of each node from the inputs: `Some((lo, hi))` over all paths, `None` for
/// nodes fed by constants alone. Feedback loops are followed until the depth passes the number
/// of registers, which leaves their live window short but never wrong.
pub fn depths(netlist: &Netlist) -> Vec<Option<(u64, u64)>> {
    let cap = netlist.registers.len() as u64 + 1;
    let mut depth: Vec<Option<(u64, u64)>> = vec![None; netlist.nodes.len()];
    let of_signal = |depth: &[Option<(u64, u64)>], s: u32| match netlist.signals[s as usize].driver
    {
        Driver::InValid | Driver::Input(_) => Some((0, 0)),
        Driver::Node(n) => depth[n],
    };
    let combine = |a: Option<(u64, u64)>, b: Option<(u64, u64)>| match (a, b) {
        (Some((a, b)), Some((c, d))) => Some((a.min(c), b.max(d))),
        (x, None) | (None, x) => x,
    };
    for _ in 0..=cap {
        for &n in &netlist.comb_order {
            let d = netlist.nodes[n]
                .inputs
                .iter()
                .fold(None, |acc, &s| combine(acc, of_signal(&depth, s)));
            depth[n] = d;
        }
        let mut changed = false;
        for &r in &netlist.registers {
            let node = &netlist.nodes[r];
            let d = of_signal(&depth, node.inputs[0])
                .map(|(lo, hi)| ((lo + 1).min(cap), (hi + 1).min(cap)));
            changed |= d != depth[r];
            depth[r] = d;
        }
        if !changed {
            break;
        }
    }
    depth
}

/// Records, cycle by cycle, what the live components of a run compute.
pub struct Observer<'n> {
    netlist: &'n Netlist,
    /// Live window of each combinational node (cycles), `None` when fed by constants alone.
    window: Vec<Option<(u64, u64)>>,
    counted_constant: Vec<bool>,
    before: Vec<MisfitCounts>,
    rows: u64,
}

impl<'n> Observer<'n> {
    /// An observer of a run where `rows` rows enter at cycles `0..rows`.
    pub fn new(netlist: &'n Netlist, rows: usize) -> Observer<'n> {
        let rows = rows as u64;
        let window = depths(netlist)
            .into_iter()
            .map(|d| d.map(|(lo, hi)| (hi, (rows + lo).saturating_sub(1))))
            .collect();
        Observer {
            netlist,
            window,
            counted_constant: vec![false; netlist.nodes.len()],
            before: vec![MisfitCounts::default(); netlist.nodes.len()],
            rows,
        }
    }

    /// Takes the misfit counts before the cycle's settle (the simulator's counters are cumulative).
    pub fn before_settle(&mut self, sim: &super::Simulator) {
        for &n in &self.netlist.comb_order {
            self.before[n] = sim.misfits(n);
        }
    }

    /// Records the settled cycle `cycle`; `codes` are the run's input rows.
    pub fn after_settle(
        &mut self,
        sim: &super::Simulator,
        cycle: u64,
        codes: &[u64],
        seen: &mut Observed,
    ) {
        let inputs = self.netlist.inputs.len();
        for &n in &self.netlist.comb_order {
            let node = &self.netlist.nodes[n];
            if matches!(node.kind, Primitive::Const(_)) {
                continue;
            }
            let row = match self.window[n] {
                Some((first, last))
                    if (first..=last).contains(&cycle) && cycle - first < self.rows =>
                {
                    Some(cycle - first)
                }
                Some(_) => continue,
                None if self.counted_constant[n] => continue,
                None => {
                    self.counted_constant[n] = true;
                    None
                }
            };
            let format = node.kind.format();
            let int = format.int_of(sim.value(node.output));
            let r = &mut seen.range[n];
            *r = Some(r.map_or((int, int), |(lo, hi)| (lo.min(int), hi.max(int))));
            let now = sim.misfits(n);
            let was = self.before[n];
            if now == was {
                continue;
            }
            let how = if now.wrapped > was.wrapped {
                Limited::Wrapped
            } else if now.unmapped > was.unmapped {
                Limited::Unmapped
            } else {
                Limited::Saturated
            };
            let f = &mut seen.misfits[n];
            f.saturated += now.saturated - was.saturated;
            f.wrapped += now.wrapped - was.wrapped;
            f.unmapped += now.unmapped - was.unmapped;
            if seen.first_misfit[n].is_none() {
                let row = row.unwrap_or(0) as usize;
                let inputs = codes
                    .get(row * inputs..(row + 1) * inputs)
                    .map(<[u64]>::to_vec)
                    .unwrap_or_default();
                seen.first_misfit[n] = Some(FirstMisfit { inputs, how });
            }
        }
    }
}

/// The nodes an observation reports on: every combinational node but constants.
pub fn observed_nodes(netlist: &Netlist) -> impl Iterator<Item = NodeId> + '_ {
    netlist
        .comb_order
        .iter()
        .copied()
        .filter(|&n| !matches!(netlist.nodes[n].kind, Primitive::Const(_)))
}
