//! Property tests: every arithmetic component against an independent reference in i128 written
//! with division and remainder (not the shifts and masks the components use), over random
//! widths, signedness, binary points, rounding and overflow modes.

use glint::component::{
    self, AddDesc, AddOp, CmpDesc, CmpOp, Describe, Env, Ins, MulDesc, Primitive, SatDesc,
    ShiftDesc,
};
use glint::format::{Format, Overflow, Round};
use proptest::prelude::*;

fn format() -> impl Strategy<Value = Format> {
    (any::<bool>(), 1u32..=40, -8i32..=40).prop_map(|(s, w, f)| Format::new(s, w, f).unwrap())
}

fn round() -> impl Strategy<Value = Round> {
    prop_oneof![Just(Round::Truncate), Just(Round::HalfUp)]
}

fn overflow() -> impl Strategy<Value = Overflow> {
    prop_oneof![Just(Overflow::Wrap), Just(Overflow::Saturate)]
}

/// A format and a code of it.
fn operand() -> impl Strategy<Value = (Format, u64)> {
    format().prop_flat_map(|f| (Just(f), 0..=f.mask()))
}

/// An operand of at most 24 bits, so that products are exact in `f64`.
fn narrow_operand() -> impl Strategy<Value = (Format, u64)> {
    (any::<bool>(), 1u32..=24, -4i32..=24)
        .prop_map(|(s, w, f)| Format::new(s, w, f).unwrap())
        .prop_flat_map(|f| (Just(f), 0..=f.mask()))
}

/// The integer a code stands for, by arithmetic on the code.
fn value(f: Format, code: u64) -> i128 {
    let code = code as i128;
    if f.signed && code >= 1i128 << (f.width - 1) {
        code - (1i128 << f.width)
    } else {
        code
    }
}

fn pow2(k: i32) -> i128 {
    1i128 << k
}

/// `v · 2^(to − from)` rounded as asked: floor division for truncation, floor of `v + half`
/// for half-up.
fn rescale(v: i128, from: i32, to: i32, round: Round) -> i128 {
    if from <= to {
        return v * pow2(to - from);
    }
    let k = from - to;
    if k > 126 {
        return match round {
            Round::Truncate => {
                if v < 0 {
                    -1
                } else {
                    0
                }
            }
            Round::HalfUp => 0,
        };
    }
    match round {
        Round::Truncate => v.div_euclid(pow2(k)),
        Round::HalfUp => (v + pow2(k - 1)).div_euclid(pow2(k)),
    }
}

fn range(f: Format) -> (i128, i128) {
    if f.signed {
        (-pow2(f.width as i32 - 1), pow2(f.width as i32 - 1) - 1)
    } else {
        (0, pow2(f.width as i32) - 1)
    }
}

fn fit(v: i128, f: Format, overflow: Overflow) -> u64 {
    let (lo, hi) = range(f);
    let v = match overflow {
        Overflow::Saturate => v.clamp(lo, hi),
        Overflow::Wrap => v,
    };
    v.rem_euclid(pow2(f.width as i32)) as u64
}

fn build(desc: &dyn Describe, inputs: &[Format]) -> Option<Primitive> {
    desc.elaborate(inputs, &Env { dir: None }).ok()
}

fn eval(kind: &Primitive, codes: &[u64]) -> u64 {
    let ids: Vec<u32> = (0..codes.len() as u32).collect();
    kind.eval(Ins::new(codes, &ids)).0
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn multiplier((fa, a) in operand(), (fb, b) in operand(), out in format(), round in round(), overflow in overflow()) {
        let desc = MulDesc { name: "m".into(), a: "a".into(), b: "b".into(), format: out, round, overflow };
        let Some(kind) = build(&desc, &[fa, fb]) else { return Ok(()) };
        let exact = value(fa, a) * value(fb, b);
        let want = fit(rescale(exact, fa.frac + fb.frac, out.frac, round), out, overflow);
        prop_assert_eq!(eval(&kind, &[a, b]), want);
    }

    #[test]
    fn adder_and_subtractor((fa, a) in operand(), (fb, b) in operand(), out in format(), sub in any::<bool>(), round in round(), overflow in overflow()) {
        let op = if sub { AddOp::Sub } else { AddOp::Add };
        let desc = AddDesc { name: "s".into(), a: "a".into(), b: "b".into(), op, format: out, round, overflow };
        let Some(kind) = build(&desc, &[fa, fb]) else { return Ok(()) };
        let frac = fa.frac.max(fb.frac);
        let (va, vb) = (value(fa, a) * pow2(frac - fa.frac), value(fb, b) * pow2(frac - fb.frac));
        let exact = if sub { va - vb } else { va + vb };
        prop_assert_eq!(eval(&kind, &[a, b]), fit(rescale(exact, frac, out.frac, round), out, overflow));
    }

    #[test]
    fn comparator((fa, a) in operand(), (fb, b) in operand(), op in 0usize..6) {
        let ops = [CmpOp::Lt, CmpOp::Le, CmpOp::Gt, CmpOp::Ge, CmpOp::Eq, CmpOp::Ne];
        let desc = CmpDesc { name: "c".into(), op: ops[op], a: "a".into(), b: "b".into() };
        let Some(kind) = build(&desc, &[fa, fb]) else { return Ok(()) };
        let frac = fa.frac.max(fb.frac);
        let (va, vb) = (value(fa, a) * pow2(frac - fa.frac), value(fb, b) * pow2(frac - fb.frac));
        let holds = [va < vb, va <= vb, va > vb, va >= vb, va == vb, va != vb][op];
        prop_assert_eq!(eval(&kind, &[a, b]), holds as u64);
    }

    #[test]
    fn saturating_converter((fa, a) in operand(), out in format(), round in round(), bounds in proptest::option::of((-4.0f64..4.0, 0.0f64..4.0))) {
        let (min, max) = match bounds {
            Some((lo, width)) => (Some(lo), Some(lo + width)),
            None => (None, None),
        };
        let desc = SatDesc { name: "s".into(), a: "a".into(), format: out, round, min, max };
        let Some(kind) = build(&desc, &[fa]) else { return Ok(()) };
        let (mut lo, mut hi) = range(out);
        if let (Some(mn), Some(mx)) = (min, max) {
            let code = |v: f64| value(out, out.code_of_real(v, false).unwrap());
            lo = code(mn);
            hi = code(mx);
        }
        let want = rescale(value(fa, a), fa.frac, out.frac, round).clamp(lo, hi);
        prop_assert_eq!(eval(&kind, &[a]), fit(want, out, Overflow::Wrap));
    }

    #[test]
    fn shifter((fa, a) in operand(), k in 0u64..48, left in any::<bool>(), variable in any::<bool>(), out in proptest::option::of(format()), round in round(), overflow in overflow()) {
        let dir = if left { component::shift::Dir::Left } else { component::shift::Dir::Right };
        let desc = ShiftDesc {
            name: "sh".into(), a: "a".into(), dir,
            by: (!variable).then_some(k as u32), amount: variable.then(|| "k".to_string()),
            format: out, round, overflow,
        };
        let inputs: Vec<Format> = if variable { vec![fa, Format::uint(6)] } else { vec![fa] };
        let Some(kind) = build(&desc, &inputs) else { return Ok(()) };
        let out = out.unwrap_or(fa);
        let from = if left { fa.frac - k as i32 } else { fa.frac + k as i32 };
        let want = fit(rescale(value(fa, a), from, out.frac, round), out, overflow);
        let codes: Vec<u64> = if variable { vec![a, k] } else { vec![a] };
        prop_assert_eq!(eval(&kind, &codes), want);
    }

    #[test]
    fn products_are_within_an_lsb_of_the_real_product((fa, a) in narrow_operand(), (fb, b) in narrow_operand(), out in format(), round in round()) {
        // Where nothing overflows, the code is the real product rounded as asked.
        let desc = MulDesc { name: "m".into(), a: "a".into(), b: "b".into(), format: out, round, overflow: Overflow::Saturate };
        let Some(kind) = build(&desc, &[fa, fb]) else { return Ok(()) };
        let real = fa.real_of(a) * fb.real_of(b);
        if real < out.min_real() || real > out.max_real() {
            return Ok(());
        }
        let got = out.real_of(eval(&kind, &[a, b]));
        // In LSBs of the output; the f64 subtraction may round a hair onto the interval's end.
        let err = (got - real) / out.lsb();
        let slack = 1e-9;
        match round {
            Round::Truncate => prop_assert!(err <= slack && err > -1.0 - slack, "{} vs {}", got, real),
            Round::HalfUp => prop_assert!(err.abs() <= 0.5 + slack, "{} vs {}", got, real),
        }
    }
}
