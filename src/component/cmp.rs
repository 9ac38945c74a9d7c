//! Comparator: compares the real values of two inputs of any formats, exactly.

use super::{Component, Describe, Env, Fault, Ins, Misfit, Primitive, Source};
use crate::cost;
use crate::format::{FitOutcome, Format};
use crate::hdl::{self, Writer};
use crate::range::Interval;
use serde::Deserialize;

/// A comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
pub enum CmpOp {
    /// a < b
    Lt,
    /// a <= b
    Le,
    /// a > b
    Gt,
    /// a >= b
    Ge,
    /// a == b
    Eq,
    /// a != b
    Ne,
}

impl CmpOp {
    /// The operator as written in Verilog.
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
            CmpOp::Eq => "==",
            CmpOp::Ne => "!=",
        }
    }
}

/// `Cmp(name, op, a, b)`: output `y` is 1 when `a op b` holds.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmpDesc {
    /// Component name.
    pub name: String,
    /// The comparison.
    pub op: CmpOp,
    /// Left operand.
    pub a: String,
    /// Right operand.
    pub b: String,
}

/// An elaborated comparator.
#[derive(Clone, Debug, PartialEq)]
pub struct Cmp {
    /// The comparison.
    pub op: CmpOp,
    /// Format of `a`.
    pub a: Format,
    /// Format of `b`.
    pub b: Format,
}

impl Describe for CmpDesc {
    fn adjustable_format(&mut self) -> Option<&mut Format> {
        None
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn sources(&self) -> Vec<Source<'_>> {
        vec![Source::field("a", &self.a), Source::field("b", &self.b)]
    }

    fn declared_format(&self) -> Option<Format> {
        Some(Format::BIT)
    }

    fn elaborate(&self, inputs: &[Format], _: &Env) -> Result<Primitive, Fault> {
        let (a, b) = (inputs[0], inputs[1]);
        let frac = a.frac.max(b.frac);
        let bits =
            (a.width as i64 + (frac - a.frac) as i64).max(b.width as i64 + (frac - b.frac) as i64);
        super::expect_intermediate(bits + 1, "alignment of a and b").map_err(|f| Fault {
            field: Some("b"),
            ..f
        })?;
        Ok(Primitive::Cmp(Cmp { op: self.op, a, b }))
    }
}

impl Cmp {
    /// 1 when the comparison holds, else 0.
    #[inline]
    pub fn eval(&self, a: u64, b: u64) -> u64 {
        let frac = self.a.frac.max(self.b.frac);
        let a = self.a.int_of(a) << (frac - self.a.frac) as u32;
        let b = self.b.int_of(b) << (frac - self.b.frac) as u32;
        let holds = match self.op {
            CmpOp::Lt => a < b,
            CmpOp::Le => a <= b,
            CmpOp::Gt => a > b,
            CmpOp::Ge => a >= b,
            CmpOp::Eq => a == b,
            CmpOp::Ne => a != b,
        };
        holds as u64
    }
}

impl Component for Cmp {
    fn format(&self) -> Format {
        Format::BIT
    }

    fn output_port(&self) -> &'static str {
        "y"
    }

    fn eval(&self, ins: Ins) -> (u64, FitOutcome) {
        (self.eval(ins.get(0), ins.get(1)), FitOutcome::Exact)
    }

    fn misfit(&self) -> Option<Misfit> {
        None
    }

    fn range(&self, _inputs: &[Interval]) -> (bool, Interval) {
        (false, Interval { lo: 0, hi: 1 })
    }

    fn cost(&self, ins: &[cost::Operand]) -> cost::Cost {
        compare(self, ins[0].constant, ins[1].constant)
    }

    fn summary(&self, inputs: &[Format]) -> String {
        let f = |i: usize| inputs[i].to_string();
        format!("{} {} {}", f(0), self.op.symbol(), f(1))
    }

    fn verilog_comment(&self, ins: &[(String, Format)]) -> String {
        let f = |i: usize| ins[i].1.to_string();
        format!("Cmp {} {} {}", f(0), self.op.symbol(), f(1))
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], _name: &str) {
        let frac = self.a.frac.max(self.b.frac);
        let (sa, sb) = ((frac - self.a.frac) as u32, (frac - self.b.frac) as u32);
        let w = (hdl::signed_width(self.a) + sa).max(hdl::signed_width(self.b) + sb);
        let a = hdl.aligned(&ins[0].0, self.a, sa, w);
        let b = hdl.aligned(&ins[1].0, self.b, sb, w);
        hdl.assign(
            y,
            &format!("$signed({a}) {} $signed({b})", self.op.symbol()),
        );
    }
}

/// The cost of comparator `c`, given the codes of the constants driving its operands.
fn compare(c: &Cmp, ka: Option<u64>, kb: Option<u64>) -> cost::Cost {
    let frac = c.a.frac.max(c.b.frac);
    let (sa, sb) = ((frac - c.a.frac) as u32, (frac - c.b.frac) as u32);
    let w = (cost::signed_width(c.a) + sa).max(cost::signed_width(c.b) + sb);
    let equality = matches!(c.op, CmpOp::Eq | CmpOp::Ne);
    match (ka, kb) {
        (Some(_), Some(_)) => cost::Cost::wiring("comparison of constants: wiring"),
        (Some(k), None) | (None, Some(k)) => {
            // x op K, written as x >= T (or its negation): the bits of x below T's lowest one
            // cannot change the answer, so the chain starts there.
            let on_left = ka.is_some();
            let (kf, k_shift, x_shift) = if on_left {
                (c.a, sa, sb)
            } else {
                (c.b, sb, sa)
            };
            let op = if on_left { mirror(c.op) } else { c.op };
            let k_int = kf.int_of(k) << k_shift;
            let bits = match op {
                CmpOp::Eq | CmpOp::Ne => w - x_shift,
                CmpOp::Ge | CmpOp::Lt | CmpOp::Gt | CmpOp::Le => {
                    let t = if matches!(op, CmpOp::Ge | CmpOp::Lt) {
                        k_int
                    } else {
                        k_int + 1
                    };
                    let free = if t == 0 { w - 1 } else { t.trailing_zeros() };
                    (w - free.min(w - 1)).min(w - x_shift)
                }
            };
            cost::Cost::new(
                cost::gate::CONST_COMPARE_BIT * bits as f64,
                cost::clog2(bits as u64) + 1,
                format!("comparison with a constant, {bits} bits × 1.25"),
            )
        }
        (None, None) => {
            // Below the coarser operand's LSB it is zero there: those bits of the finer one
            // compare with a constant; with both unsigned, the top (sign) bit is 0 on both sides.
            let against_zero = sa.max(sb) - sa.min(sb);
            let both_unsigned = u32::from(!c.a.signed && !c.b.signed);
            let live = w - sa.max(sb) - both_unsigned;
            let per_bit = if equality {
                cost::gate::EQUAL_BIT
            } else {
                cost::gate::COMPARE_BIT
            };
            cost::Cost::new(
                per_bit * live as f64 + cost::gate::CONST_COMPARE_BIT * against_zero as f64,
                2 * cost::clog2(live as u64) + 3,
                format!(
                    "comparator, {live} bits × {per_bit}{}",
                    if against_zero > 0 {
                        format!(" + {against_zero} bits against 0 × 1.25")
                    } else {
                        String::new()
                    }
                ),
            )
        }
    }
}

/// The comparison with its operands swapped: `a op b` is `b mirror(op) a`.
fn mirror(op: CmpOp) -> CmpOp {
    match op {
        CmpOp::Lt => CmpOp::Gt,
        CmpOp::Gt => CmpOp::Lt,
        CmpOp::Le => CmpOp::Ge,
        CmpOp::Ge => CmpOp::Le,
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    fn cmp(op: CmpOp, a: &str, b: &str) -> Primitive {
        let desc = CmpDesc {
            name: "c".into(),
            op,
            a: "a".into(),
            b: "b".into(),
        };
        build(&desc, &[a, b])
    }

    #[test]
    fn every_operator_at_equal_and_adjacent_values() {
        // s4.12: −0.5 is 0xF800, one LSB above is 0xF801.
        let cases = [
            (CmpOp::Lt, [0, 1, 0]),
            (CmpOp::Le, [1, 1, 0]),
            (CmpOp::Gt, [0, 0, 1]),
            (CmpOp::Ge, [1, 0, 1]),
            (CmpOp::Eq, [1, 0, 0]),
            (CmpOp::Ne, [0, 1, 1]),
        ];
        for (op, want) in cases {
            let c = cmp(op, "s4.12", "s4.12");
            let got = [
                eval(&c, &[0xF800, 0xF800]).0,
                eval(&c, &[0xF800, 0xF801]).0,
                eval(&c, &[0xF801, 0xF800]).0,
            ];
            assert_eq!(got, want, "{op:?}");
        }
    }

    #[test]
    fn compares_real_values_across_formats_and_signs() {
        let c = cmp(CmpOp::Gt, "s4.12", "s2.2");
        // −0.25 (s4.12 0xFC00) > −0.5 (s2.2 code −2 = 0b1110)
        assert_eq!(eval(&c, &[0xFC00, 0b1110]).0, 1);
        // −1.0 > −0.5 is false
        assert_eq!(eval(&c, &[0xF000, 0b1110]).0, 0);
        let u = cmp(CmpOp::Lt, "u0.16", "s1.0");
        // 0.5 < 0 is false even though s1.0 code 1 means −1 and u0.16 code is large
        assert_eq!(eval(&u, &[0x8000, 0]).0, 0);
        assert_eq!(eval(&u, &[0x8000, 1]).0, 0); // 0.5 < −1 false
        let e = cmp(CmpOp::Eq, "u1.15", "u2.2");
        assert_eq!(eval(&e, &[0x8000, 0b0100]).0, 1); // 1.0 == 1.0
    }
}
