//! Which components can ever saturate, wrap or read past an end: an interval analysis over the
//! integers each signal can hold (in its own format's scale). Inputs may hold any code of their
//! format; constants hold one value; a register holds its reset value or anything its `d` can.
//! The intervals over-approximate, so "cannot misfit" is a proof and the kernel may leave that
//! component's counter out; "can" only means the counter stays.

use crate::component::{cmp::CmpOp, Primitive};
use crate::netlist::{Driver, Netlist};
use crate::range::Interval;

/// Passes over the registers before the unsettled ones are widened to their format's range.
const PASSES: usize = 8;

/// For each node, whether it can ever produce a result other than `FitOutcome::Exact`.
pub fn can_misfit(net: &Netlist) -> Vec<bool> {
    analyse(net, &[], None).1
}

/// The smallest and largest integer (in its own format's scale) each signal can hold when input
/// port `i` holds only the codes whose integers lie in `inputs[i]` (ports past the slice's end:
/// any code of their format).
pub fn signal_ranges(net: &Netlist, inputs: &[(i128, i128)]) -> Vec<(i128, i128)> {
    analyse(net, inputs, None)
        .0
        .into_iter()
        .map(|r| (r.lo, r.hi))
        .collect()
}

/// What a caller knows beyond the ports' ranges (`glint specialize`'s analysis).
#[derive(Clone, Copy, Debug, Default)]
pub struct Refinements<'a> {
    /// Registers (by node index; past its end: none) taken to hold only values their `d` gave
    /// them, not their reset: what every valid result sees of a register that only a valid
    /// row's arrival enables. A signal that depends only on such registers never loaded (a loop
    /// of them) holds anything of its format.
    pub loaded: &'a [bool],
    /// Signals (by id) whose interval is intersected with the one given, wherever it is computed.
    pub overrides: &'a [(usize, Interval)],
}

/// As [`signal_ranges`], with [`Refinements`], and with the intervals of comparators (decided
/// when their operands' intervals do not overlap), multiplexers (only the inputs their select
/// reaches) and ROMs (only the words their address reaches) taken from their inputs' intervals.
pub fn signal_ranges_refined(
    net: &Netlist,
    inputs: &[(i128, i128)],
    refine: &Refinements,
) -> Vec<(i128, i128)> {
    analyse(net, inputs, Some(refine))
        .0
        .into_iter()
        .map(|r| (r.lo, r.hi))
        .collect()
}

/// Whether a comparison is decided over the operands' integer intervals (at their fractions).
pub fn decide(op: CmpOp, a: (i128, i128), fa: i32, b: (i128, i128), fb: i32) -> Option<bool> {
    let f = fa.max(fb);
    let (a0, a1) = (a.0 << (f - fa), a.1 << (f - fa));
    let (b0, b1) = (b.0 << (f - fb), b.1 << (f - fb));
    let lt = if a1 < b0 {
        Some(true)
    } else if a0 >= b1 {
        Some(false)
    } else {
        None
    };
    let le = if a1 <= b0 {
        Some(true)
    } else if a0 > b1 {
        Some(false)
    } else {
        None
    };
    let eq = if a0 == a1 && b0 == b1 && a0 == b0 {
        Some(true)
    } else if a1 < b0 || b1 < a0 {
        Some(false)
    } else {
        None
    };
    match op {
        CmpOp::Lt => lt,
        CmpOp::Le => le,
        CmpOp::Gt => le.map(|v| !v),
        CmpOp::Ge => lt.map(|v| !v),
        CmpOp::Eq => eq,
        CmpOp::Ne => eq.map(|v| !v),
    }
}

/// The refined interval of a comparator, multiplexer or ROM from its inputs' intervals.
fn refined(kind: &Primitive, inputs: &[Interval]) -> Option<Interval> {
    match kind {
        Primitive::Cmp(c) => {
            let (a, b) = (inputs[0], inputs[1]);
            let d = decide(c.op, (a.lo, a.hi), c.a.frac, (b.lo, b.hi), c.b.frac)?;
            Some(Interval::point(d as i128))
        }
        Primitive::Mux(m) => {
            let sel = inputs[0];
            let lo = sel.lo.max(0) as usize;
            let hi = (sel.hi.max(0) as usize).min(m.count - 1);
            let mut out = (lo..=hi.max(lo))
                .filter(|&i| i < m.count)
                .map(|i| inputs[1 + i])
                .reduce(Interval::union)?;
            if sel.hi >= m.count as i128 {
                out = out.union(Interval::point(0));
            }
            Some(out)
        }
        Primitive::Rom(r) => {
            let addr = inputs[0];
            let len = r.words.len() as i128;
            let (lo, hi) = (addr.lo.max(0), addr.hi.min(len - 1));
            let mut out = (lo..=hi)
                .map(|a| Interval::point(r.format.int_of(r.words[a as usize])))
                .reduce(Interval::union);
            if addr.hi >= len {
                out = Some(out.map_or(Interval::point(0), |o| o.union(Interval::point(0))));
            }
            out
        }
        _ => None,
    }
}

fn analyse(
    net: &Netlist,
    inputs: &[(i128, i128)],
    refine: Option<&Refinements>,
) -> (Vec<Interval>, Vec<bool>) {
    let loaded = refine.map_or(&[][..], |r| r.loaded);
    let mut overrides: Vec<Option<Interval>> = vec![None; net.signals.len()];
    for &(s, i) in refine.map_or(&[][..], |r| r.overrides) {
        overrides[s] = Some(i);
    }
    let mut ranges: Vec<Interval> = net.signals.iter().map(|s| Interval::of(s.format)).collect();
    // Signals with no value yet: the outputs of registers in `loaded` before their first load.
    let mut empty = vec![false; net.signals.len()];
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
                empty[s] = loaded.get(n).copied().unwrap_or(false);
            }
        }
    }
    for pass in 0.. {
        comb_pass(
            net,
            &mut ranges,
            &mut empty,
            &mut misfit,
            &overrides,
            refine.is_some(),
        );
        let mut changed = false;
        for &r in &net.registers {
            let node = &net.nodes[r];
            let out = node.output as usize;
            let d = node.inputs[0] as usize;
            if empty[d] {
                continue;
            }
            if empty[out] {
                empty[out] = false;
                ranges[out] = within(ranges[d], overrides[out]);
                changed = true;
                continue;
            }
            let grown = within(ranges[out].union(ranges[d]), overrides[out]);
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
    for (s, e) in empty.iter().enumerate() {
        if *e {
            ranges[s] = Interval::of(net.signals[s].format);
        }
    }
    (ranges, misfit)
}

/// `i` intersected with the override, if any (an empty intersection keeps the override: the
/// caller asked about values the signal cannot hold).
fn within(i: Interval, o: Option<Interval>) -> Interval {
    match o {
        Some(o) if i.lo.max(o.lo) <= i.hi.min(o.hi) => Interval {
            lo: i.lo.max(o.lo),
            hi: i.hi.min(o.hi),
        },
        Some(o) => o,
        None => i,
    }
}

/// One evaluation of every combinational node's interval, in order; a node reading a signal
/// with no value yet has none either.
fn comb_pass(
    net: &Netlist,
    ranges: &mut [Interval],
    empty: &mut [bool],
    misfit: &mut [bool],
    overrides: &[Option<Interval>],
    refine: bool,
) {
    for &n in &net.comb_order {
        let node = &net.nodes[n];
        if node.inputs.iter().any(|&s| empty[s as usize]) {
            empty[node.output as usize] = true;
            continue;
        }
        empty[node.output as usize] = false;
        let inputs: Vec<Interval> = node.inputs.iter().map(|&s| ranges[s as usize]).collect();
        let (can, mut out) = node.kind.component().range(&inputs);
        if refine {
            out = refined(&node.kind, &inputs).unwrap_or(out);
        }
        misfit[n] = can;
        ranges[node.output as usize] = within(out, overrides[node.output as usize]);
    }
}

/// The integer interval each port's declared `min..=max` reaches (codes rounded to nearest, as
/// the stimulus rounds them).
pub fn port_ranges(net: &Netlist) -> Vec<(i128, i128)> {
    net.inputs
        .iter()
        .map(|p| {
            let code = |v: f64| {
                p.format
                    .code_of_real(v, true)
                    .expect("declared bounds are numbers")
            };
            (p.format.int_of(code(p.min)), p.format.int_of(code(p.max)))
        })
        .collect()
}
