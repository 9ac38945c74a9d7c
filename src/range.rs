//! Interval arithmetic over the integers a signal can hold (in its own format's scale): what
//! each component kind's range transfer (`Component::range`) computes with, and what the
//! netlist's range analysis ([`crate::netlist::ranges`]) propagates.

use crate::format::{rescale, Format, Overflow};

/// The integers a signal can hold, in its format's scale: `lo..=hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Smallest.
    pub lo: i128,
    /// Largest.
    pub hi: i128,
}

impl Interval {
    pub fn of(format: Format) -> Interval {
        Interval {
            lo: format.min_int(),
            hi: format.max_int(),
        }
    }

    pub fn point(v: i128) -> Interval {
        Interval { lo: v, hi: v }
    }

    pub fn union(self, o: Interval) -> Interval {
        Interval {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    pub fn shifted_left(self, s: i32) -> Interval {
        Interval {
            lo: self.lo << s,
            hi: self.hi << s,
        }
    }

    /// Rounding is monotonic, so the ends map to the ends.
    pub fn rescale(self, from: i32, to: i32, round: crate::format::Round) -> Interval {
        Interval {
            lo: rescale(self.lo, from, to, round),
            hi: rescale(self.hi, from, to, round),
        }
    }

    pub fn within(self, lo: i128, hi: i128) -> bool {
        self.lo >= lo && self.hi <= hi
    }
}

/// Limits an exact interval to a format: whether it can misfit, and what the output can hold.
pub fn into_format(exact: Interval, out: Format, overflow: Overflow) -> (bool, Interval) {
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
