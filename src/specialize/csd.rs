//! A multiplier by a constant rewritten as shifts and adds: the constant's canonical signed digit
//! (non-adjacent) form, one shifted copy of the other operand per digit, summed exactly, the last
//! adder rounding and overflowing exactly as the multiplier did.

use super::draft::Draft;
use crate::component::{add::AddOp, shift::Dir, Add, Mul, Primitive, Shift};
use crate::format::{Format, Overflow, Round};

/// The canonical signed digits of `k`: `(position, ±1)`, lowest first, no two adjacent.
pub fn csd_digits(mut k: i128) -> Vec<(u32, i8)> {
    let mut digits = Vec::new();
    let mut pos = 0;
    while k != 0 {
        if k & 1 == 1 {
            let d: i8 = if k.rem_euclid(4) == 1 { 1 } else { -1 };
            digits.push((pos, d));
            k -= d as i128;
        }
        k >>= 1;
        pos += 1;
    }
    digits
}

/// Digits past which a multiplier by a constant stays a multiplier: three or more terms take
/// two levels of adders, a longer path than the multiplier's own in `glint report`'s model
/// (which already counts a multiplier by a constant as one adder per one bit).
pub const MAX_DIGITS: usize = 2;

/// What a rewrite did, for the file's comments.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rewrite {
    /// The constant's integer (in its own format's scale).
    pub constant: i128,
    /// Its canonical signed digits.
    pub digits: Vec<(u32, i8)>,
    /// Adders and subtractors it costs.
    pub adders: usize,
}

/// The smallest format of signedness `signed` (forced when `lo < 0`) holding every integer in
/// `lo..=hi` at `frac` fraction bits.
fn holding(lo: i128, hi: i128, frac: i32) -> Option<Format> {
    let signed = lo < 0;
    let width = (1..=64u32).find(|&w| {
        if signed {
            lo >= -(1i128 << (w - 1)) && hi < 1i128 << (w - 1)
        } else {
            hi < 1i128 << w
        }
    })?;
    Format::new(signed, width, frac).ok()
}

/// Rewrites node `at`, a multiplier one of whose operands is a constant, into shifts and adds;
/// the node keeps its name and becomes the last adder (or the one shifter). `None` when neither
/// operand is a constant, the constant has more than [`MAX_DIGITS`] digits, or an intermediate
/// sum would not fit 64 bits.
pub fn rewrite(draft: &mut Draft, at: usize) -> Option<Rewrite> {
    let Primitive::Mul(m) = draft.nodes[at].kind.clone() else {
        return None;
    };
    let Mul {
        a,
        b,
        out,
        round,
        overflow,
    } = m;
    let (ka, kb) = (
        draft.constant(draft.nodes[at].inputs[0]),
        draft.constant(draft.nodes[at].inputs[1]),
    );
    let (x, xf, k, kf) = match (ka, kb) {
        (_, Some(code)) => (draft.nodes[at].inputs[0], a, b.int_of(code), b),
        (Some(code), None) => (draft.nodes[at].inputs[1], b, a.int_of(code), a),
        (None, None) => return None,
    };
    let name = draft.nodes[at].name.clone();
    let digits = csd_digits(k);
    if digits.len() > MAX_DIGITS {
        return None;
    }
    if digits.is_empty() {
        let (code, _) = out.requantize(0, xf.frac + kf.frac, round, overflow);
        draft.nodes[at].kind = Primitive::Const(crate::component::Const { format: out, code });
        draft.nodes[at].inputs.clear();
        return Some(Rewrite {
            constant: k,
            digits,
            adders: 0,
        });
    }
    // Term i is x·d_i·2^(e_i − kf.frac): x's own bits, relabelled by the shift (no rounding).
    let term_format = |e: u32| Format::new(xf.signed, xf.width, xf.frac + kf.frac - e as i32);
    let shift = |e: u32| {
        let rel = e as i32 - kf.frac;
        if rel >= 0 {
            (Dir::Left, rel as u32)
        } else {
            (Dir::Right, (-rel) as u32)
        }
    };
    // A positive digit first where there is one, so that the sum starts without a negation.
    let mut order = digits.clone();
    order.sort_by_key(|&(e, d)| (d < 0, std::cmp::Reverse(e)));
    let adders = if order[0].1 > 0 {
        order.len() - 1
    } else {
        order.len()
    };
    let (xlo, xhi) = (xf.min_int(), xf.max_int());
    let mut terms = Vec::new();
    for (i, &(e, _)) in order.iter().enumerate() {
        let (dir, by) = shift(e);
        let last = order.len() == 1 && order[0].1 > 0;
        let (format, r, o) = if last {
            (out, round, overflow)
        } else {
            (term_format(e).ok()?, Round::Truncate, Overflow::Wrap)
        };
        let kind = Primitive::Shift(Shift {
            a: xf,
            out: format,
            dir,
            by: Some(by),
            round: r,
            overflow: o,
        });
        if last {
            draft.nodes[at].kind = kind;
            draft.nodes[at].inputs = vec![x];
            return Some(Rewrite {
                constant: k,
                digits,
                adders,
            });
        }
        terms.push(draft.add(&format!("{name}_t{i}"), kind, vec![x]));
    }
    // Partial sums, exact: x·Σ d_i·2^e_i at the finest term's fraction bits.
    let (mut acc, mut multiple, mut low) = if order[0].1 > 0 {
        (terms[0], 1i128, order[0].0)
    } else {
        let zero = draft.add_const(&format!("{name}_zero"), Format::BIT, 0);
        (zero, 0i128, order[0].0)
    };
    let first = if order[0].1 > 0 { 1 } else { 0 };
    for i in first..order.len() {
        let (e, d) = order[i];
        let new_low = low.min(e);
        multiple <<= low - new_low;
        multiple += (d as i128) << (e - new_low);
        low = new_low;
        let last = i + 1 == order.len();
        let op = if d > 0 { AddOp::Add } else { AddOp::Sub };
        let (acc_format, term) = (draft.format(acc), terms[i]);
        let (format, r, o) = if last {
            (out, round, overflow)
        } else {
            let corners = [xlo * multiple, xhi * multiple];
            let f = holding(
                corners[0].min(corners[1]),
                corners[0].max(corners[1]),
                xf.frac + kf.frac - low as i32,
            )?;
            (f, Round::Truncate, Overflow::Wrap)
        };
        let kind = Primitive::Add(Add {
            op,
            a: acc_format,
            b: draft.format(term),
            out: format,
            round: r,
            overflow: o,
        });
        if last {
            draft.nodes[at].kind = kind;
            draft.nodes[at].inputs = vec![acc, term];
        } else {
            acc = draft.add(&format!("{name}_s{i}"), kind, vec![acc, term]);
        }
    }
    Some(Rewrite {
        constant: k,
        digits,
        adders,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digits_sum_to_the_constant_and_are_not_adjacent() {
        for k in -3000i128..3000 {
            let d = csd_digits(k);
            let sum: i128 = d.iter().map(|&(e, s)| (s as i128) << e).sum();
            assert_eq!(sum, k);
            for w in d.windows(2) {
                assert!(w[1].0 > w[0].0 + 1, "{k}: {d:?}");
            }
        }
        assert_eq!(csd_digits(80), vec![(4, 1), (6, 1)]);
        assert_eq!(csd_digits(7), vec![(0, -1), (3, 1)]);
    }
}
