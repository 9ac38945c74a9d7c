//! Which components can ever saturate, wrap or read past an end: an interval analysis over the
//! integers each signal can hold (in its own format's scale). Inputs may hold any code of their
//! format; constants hold one value; a register holds its reset value or anything its `d` can.
//! The intervals over-approximate, so "cannot misfit" is a proof and the kernel may leave that
//! component's counter out; "can" only means the counter stays.

use crate::component::Primitive;
use crate::netlist::{Driver, Netlist};
use crate::range::Interval;

/// Passes over the registers before the unsettled ones are widened to their format's range.
const PASSES: usize = 8;

/// For each node, whether it can ever produce a result other than `FitOutcome::Exact`.
pub fn can_misfit(net: &Netlist) -> Vec<bool> {
    analyse(net, &[]).1
}

/// The smallest and largest integer (in its own format's scale) each signal can hold when input
/// port `i` holds only the codes whose integers lie in `inputs[i]` (ports past the slice's end:
/// any code of their format).
pub fn signal_ranges(net: &Netlist, inputs: &[(i128, i128)]) -> Vec<(i128, i128)> {
    analyse(net, inputs)
        .0
        .into_iter()
        .map(|r| (r.lo, r.hi))
        .collect()
}

fn analyse(net: &Netlist, inputs: &[(i128, i128)]) -> (Vec<Interval>, Vec<bool>) {
    let mut ranges: Vec<Interval> = net.signals.iter().map(|s| Interval::of(s.format)).collect();
    for (port, &(lo, hi)) in net.inputs.iter().zip(inputs) {
        ranges[port.signal as usize] = Interval { lo, hi };
    }
    let mut misfit = vec![false; net.nodes.len()];
    for (s, signal) in net.signals.iter().enumerate() {
        if let Driver::Node(n) = signal.driver {
            if let Primitive::Const(c) = &net.nodes[n].kind {
                ranges[s] = Interval::point(c.format.int_of(c.code));
            } else if let Primitive::Reg(r) = &net.nodes[n].kind {
                ranges[s] = Interval::point(r.format.int_of(r.reset));
            }
        }
    }
    for pass in 0.. {
        comb_pass(net, &mut ranges, &mut misfit);
        let mut changed = false;
        for &r in &net.registers {
            let node = &net.nodes[r];
            let out = node.output as usize;
            let grown = ranges[out].union(ranges[node.inputs[0] as usize]);
            if grown != ranges[out] {
                changed = true;
                // Past the last pass, an unsettled register may hold anything of its format
                // (every interval lies inside its format, so this settles at once).
                ranges[out] = if pass >= PASSES {
                    Interval::of(node.kind.format())
                } else {
                    grown
                };
            }
        }
        if !changed {
            break;
        }
    }
    (ranges, misfit)
}

/// One evaluation of every combinational node's interval, in order.
fn comb_pass(net: &Netlist, ranges: &mut [Interval], misfit: &mut [bool]) {
    for &n in &net.comb_order {
        let node = &net.nodes[n];
        let inputs: Vec<Interval> = node.inputs.iter().map(|&s| ranges[s as usize]).collect();
        let (can, out) = node.kind.component().range(&inputs);
        misfit[n] = can;
        ranges[node.output as usize] = out;
    }
}
