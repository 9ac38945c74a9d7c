//! Which components can ever saturate, wrap or read past an end: an interval analysis over the
//! integers each signal can hold (in its own format's scale). Inputs may hold any code of their
//! format; constants hold one value; a register holds its reset value or anything its `d` can.
//! The intervals over-approximate, so "cannot misfit" is a proof and the kernel may leave that
//! component's counter out; "can" only means the counter stays.

use crate::component::{add::AddOp, shift::Dir, Kind};
use crate::format::{rescale, Format, Overflow};
use crate::netlist::{Driver, Netlist};

/// Passes over the registers before the unsettled ones are widened to their format's range.
const PASSES: usize = 8;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Interval {
    lo: i128,
    hi: i128,
}

impl Interval {
    fn of(format: Format) -> Interval {
        Interval {
            lo: format.min_int(),
            hi: format.max_int(),
        }
    }

    fn point(v: i128) -> Interval {
        Interval { lo: v, hi: v }
    }

    fn union(self, o: Interval) -> Interval {
        Interval {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    fn shl(self, s: i32) -> Interval {
        Interval {
            lo: self.lo << s,
            hi: self.hi << s,
        }
    }

    /// Rounding is monotonic, so the ends map to the ends.
    fn rescale(self, from: i32, to: i32, round: crate::format::Round) -> Interval {
        Interval {
            lo: rescale(self.lo, from, to, round),
            hi: rescale(self.hi, from, to, round),
        }
    }

    fn within(self, lo: i128, hi: i128) -> bool {
        self.lo >= lo && self.hi <= hi
    }
}

/// Fits an exact interval into a format: whether it can misfit, and what the output can hold.
fn fit(exact: Interval, out: Format, overflow: Overflow) -> (bool, Interval) {
    if exact.within(out.min_int(), out.max_int()) {
        (false, exact)
    } else {
        let kept = match overflow {
            Overflow::Saturate => Interval {
                lo: exact.lo.clamp(out.min_int(), out.max_int()),
                hi: exact.hi.clamp(out.min_int(), out.max_int()),
            },
            Overflow::Wrap => Interval::of(out),
        };
        (true, kept)
    }
}

/// For each node, whether it can ever produce a result other than `Fit::Exact`.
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
            match &net.nodes[n].kind {
                Kind::Const(c) => ranges[s] = Interval::point(c.format.int_of(c.code)),
                Kind::Reg(r) => ranges[s] = Interval::point(r.format.int_of(r.reset)),
                _ => {}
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
        let at = |i: usize| ranges[node.inputs[i] as usize];
        let (can, out) = match &node.kind {
            Kind::Const(c) => (false, Interval::point(c.format.int_of(c.code))),
            Kind::Reg(_) => unreachable!("registers are not combinational"),
            Kind::Cmp(_) => (false, Interval { lo: 0, hi: 1 }),
            Kind::Slice(c) => {
                let a = at(0);
                let top = c.lo + c.format.width; // one past the highest bit taken
                let exact = !c.format.signed && a.lo >= 0 && a.hi < 1i128 << top;
                if exact {
                    (
                        false,
                        Interval {
                            lo: a.lo >> c.lo,
                            hi: a.hi >> c.lo,
                        },
                    )
                } else {
                    (false, Interval::of(c.format))
                }
            }
            Kind::Concat(c) => (false, Interval::of(c.format)),
            Kind::Priority(c) => (
                false,
                Interval {
                    lo: 0,
                    hi: c.count as i128,
                },
            ),
            Kind::Rom(c) => {
                let addr = at(0);
                let mut words = c.words.iter().map(|&w| c.format.int_of(w));
                let first = Interval::point(words.next().expect("ROMs are not empty"));
                let mut out = words.fold(first, |acc, w| acc.union(Interval::point(w)));
                let can = addr.hi >= c.words.len() as i128;
                if can {
                    out = out.union(Interval::point(0));
                }
                (can, out)
            }
            Kind::Mux(c) => {
                let mut out = at(1);
                for i in 2..=c.count {
                    out = out.union(at(i));
                }
                let can = at(0).hi >= c.count as i128;
                if can {
                    out = out.union(Interval::point(0));
                }
                (can, out)
            }
            Kind::Mul(c) => {
                let (a, b) = (at(0), at(1));
                let corners = [a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi];
                let exact = Interval {
                    lo: *corners.iter().min().unwrap(),
                    hi: *corners.iter().max().unwrap(),
                };
                let exact = exact.rescale(c.a.frac + c.b.frac, c.out.frac, c.round);
                fit(exact, c.out, c.overflow)
            }
            Kind::Add(c) => {
                let frac = c.exact_frac();
                let a = at(0).shl(frac - c.a.frac);
                let b = at(1).shl(frac - c.b.frac);
                let exact = match c.op {
                    AddOp::Add => Interval {
                        lo: a.lo + b.lo,
                        hi: a.hi + b.hi,
                    },
                    AddOp::Sub => Interval {
                        lo: a.lo - b.hi,
                        hi: a.hi - b.lo,
                    },
                };
                fit(exact.rescale(frac, c.out.frac, c.round), c.out, c.overflow)
            }
            Kind::Sat(c) => {
                let exact = at(0).rescale(c.a.frac, c.out.frac, c.round);
                if exact.within(c.min, c.max) {
                    (false, exact)
                } else {
                    (
                        true,
                        Interval {
                            lo: exact.lo.clamp(c.min, c.max),
                            hi: exact.hi.clamp(c.min, c.max),
                        },
                    )
                }
            }
            Kind::Shift(c) => match c.by {
                Some(by) => {
                    let by = by.min(192);
                    let from = match c.dir {
                        Dir::Left => c.a.frac - by as i32,
                        Dir::Right => c.a.frac + by as i32,
                    };
                    fit(at(0).rescale(from, c.out.frac, c.round), c.out, c.overflow)
                }
                None => (true, Interval::of(c.out)),
            },
        };
        misfit[n] = can;
        ranges[node.output as usize] = out;
    }
}
