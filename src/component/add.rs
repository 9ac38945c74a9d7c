//! Adder/subtractor: the exact sum or difference of two fixed-point inputs, rounded and fitted
//! into its output format.

use super::{expect_intermediate, Component, Describe, Env, Fault, Ins, Misfit, Primitive, Source};
use crate::cost;
use crate::format::{FitOutcome, Format, Overflow, Round};
use crate::hdl::{self, Writer};
use crate::range::{self, Interval};
use serde::Deserialize;

/// Add or subtract.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
pub enum AddOp {
    /// y = a + b
    Add,
    /// y = a − b
    Sub,
}

fn default_op() -> AddOp {
    AddOp::Add
}

/// `Add(name, a, b, op, format, round, overflow)`: `y = a ± b` in `format`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AddDesc {
    /// Component name.
    pub name: String,
    /// First operand.
    pub a: String,
    /// Second operand.
    pub b: String,
    /// `Add` (the default) or `Sub`.
    #[serde(default = "default_op")]
    pub op: AddOp,
    /// Output format.
    pub format: Format,
    /// How bits below the output's LSB are dropped.
    pub round: Round,
    /// What happens when the result does not fit.
    pub overflow: Overflow,
}

/// An elaborated adder/subtractor.
#[derive(Clone, Debug, PartialEq)]
pub struct Add {
    /// Add or subtract.
    pub op: AddOp,
    /// Format of `a`.
    pub a: Format,
    /// Format of `b`.
    pub b: Format,
    /// Output format.
    pub out: Format,
    /// Rounding of the result.
    pub round: Round,
    /// Overflow handling of the result.
    pub overflow: Overflow,
}

impl Add {
    /// Fraction bits of the exact sum: the finer of the two inputs.
    pub fn exact_frac(&self) -> i32 {
        self.a.frac.max(self.b.frac)
    }

    /// The result's code and how it fitted.
    #[inline]
    pub fn eval(&self, a: u64, b: u64) -> (u64, FitOutcome) {
        let frac = self.exact_frac();
        let a = self.a.int_of(a) << (frac - self.a.frac) as u32;
        let b = self.b.int_of(b) << (frac - self.b.frac) as u32;
        let exact = match self.op {
            AddOp::Add => a + b,
            AddOp::Sub => a - b,
        };
        self.out.requantize(exact, frac, self.round, self.overflow)
    }
}

impl Describe for AddDesc {
    fn adjustable_format(&mut self) -> Option<&mut Format> {
        Some(&mut self.format)
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn sources(&self) -> Vec<Source<'_>> {
        vec![Source::field("a", &self.a), Source::field("b", &self.b)]
    }

    fn declared_format(&self) -> Option<Format> {
        Some(self.format)
    }

    fn elaborate(&self, inputs: &[Format], _: &Env) -> Result<Primitive, Fault> {
        let (a, b) = (inputs[0], inputs[1]);
        let frac = a.frac.max(b.frac).max(self.format.frac);
        let aligned = |f: Format| f.width as i64 + (frac - f.frac) as i64;
        expect_intermediate(aligned(a).max(aligned(b)) + 1, "sum")?;
        Ok(Primitive::Add(Add {
            op: self.op,
            a,
            b,
            out: self.format,
            round: self.round,
            overflow: self.overflow,
        }))
    }
}

impl Component for Add {
    fn format(&self) -> Format {
        self.out
    }

    fn output_port(&self) -> &'static str {
        "y"
    }

    fn eval(&self, ins: Ins) -> (u64, FitOutcome) {
        self.eval(ins.get(0), ins.get(1))
    }

    fn misfit(&self) -> Option<Misfit> {
        Some(Misfit::of(self.overflow))
    }

    fn range(&self, inputs: &[Interval]) -> (bool, Interval) {
        let frac = self.exact_frac();
        let a = inputs[0].shifted_left(frac - self.a.frac);
        let b = inputs[1].shifted_left(frac - self.b.frac);
        let exact = match self.op {
            AddOp::Add => Interval {
                lo: a.lo + b.lo,
                hi: a.hi + b.hi,
            },
            AddOp::Sub => Interval {
                lo: a.lo - b.hi,
                hi: a.hi - b.lo,
            },
        };
        range::into_format(
            exact.rescale(frac, self.out.frac, self.round),
            self.out,
            self.overflow,
        )
    }

    fn cost(&self, ins: &[cost::Operand]) -> cost::Cost {
        let frac = self.exact_frac();
        let (sa, sb) = ((frac - self.a.frac) as u32, (frac - self.b.frac) as u32);
        let w = (cost::signed_width(self.a) + sa).max(cost::signed_width(self.b) + sb) + 1;
        let (lo_a, hi_a) = ins[0].int_range();
        let (lo_b, hi_b) = ins[1].int_range();
        let (lo_b, hi_b) = (lo_b << sb, hi_b << sb);
        let (lo_a, hi_a) = (lo_a << sa, hi_a << sa);
        let range = match self.op {
            AddOp::Add => (lo_a + lo_b, hi_a + hi_b),
            AddOp::Sub => (lo_a - hi_b, hi_a - lo_b),
        };
        let rq = cost::Requantize::new(w, frac, range, self.out, self.round, self.overflow);
        // Below the coarser operand's LSB one operand is zero: the sum bits are wires.
        let low = sa.max(sb);
        let bits = (rq.top + 1).saturating_sub(low);
        let adder = if ins[0].constant.is_some() || ins[1].constant.is_some() {
            let cells = bits.saturating_sub(1);
            cost::Cost::new(
                cells as f64 * cost::gate::HALF_ADDER,
                bits,
                format!("adder with a constant, {cells} half adders × 4.5 (the LSB is a wire)"),
            )
        } else {
            let cells = bits.saturating_sub(1);
            cost::Cost::new(
                cells as f64 * cost::gate::FULL_ADDER
                    + if bits > 0 {
                        cost::gate::HALF_ADDER
                    } else {
                        0.0
                    },
                2 * bits,
                format!(
                    "ripple-carry adder, {cells} full adders × 9 + a half adder 4.5 at the LSB"
                ),
            )
        };
        adder.then(rq.cost(true))
    }

    fn summary(&self, inputs: &[Format]) -> String {
        let f = |i: usize| inputs[i].to_string();
        let op = match self.op {
            crate::component::AddOp::Add => "+",
            crate::component::AddOp::Sub => "-",
        };
        format!("{} {op} {} -> {}", f(0), f(1), self.out)
    }

    fn verilog_comment(&self, ins: &[(String, Format)]) -> String {
        let f = |i: usize| ins[i].1.to_string();
        format!(
            "Add {} {} {} -> {}, {:?}, {:?}",
            f(0),
            if self.op == AddOp::Add { "+" } else { "-" },
            f(1),
            self.out,
            self.round,
            self.overflow
        )
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], _name: &str) {
        let frac = self.exact_frac();
        let (sa, sb) = ((frac - self.a.frac) as u32, (frac - self.b.frac) as u32);
        let w = (hdl::signed_width(self.a) + sa).max(hdl::signed_width(self.b) + sb) + 1;
        let sum = hdl.helper(y, "exact", w, false);
        let a = hdl.aligned(&ins[0].0, self.a, sa, w);
        let b = hdl.aligned(&ins[1].0, self.b, sb, w);
        let op = match self.op {
            AddOp::Add => "+",
            AddOp::Sub => "-",
        };
        hdl.assign(&sum, &format!("{a} {op} {b}"));
        hdl.requantize(
            y,
            &sum,
            frac,
            self.out,
            self.round,
            hdl::Limit::of(self.overflow, self.out),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    fn add(op: AddOp, a: &str, b: &str, out: &str, round: Round, overflow: Overflow) -> Primitive {
        let desc = AddDesc {
            name: "s".into(),
            a: "a".into(),
            b: "b".into(),
            op,
            format: fmt(out),
            round,
            overflow,
        };
        build(&desc, &[a, b])
    }

    #[test]
    fn aligns_binary_points() {
        // 0.5 (u0.1) + 0.25 (u0.2) = 0.75 in u0.2
        let a = add(
            AddOp::Add,
            "u0.1",
            "u0.2",
            "u0.2",
            Round::Truncate,
            Overflow::Wrap,
        );
        assert_eq!(eval(&a, &[1, 1]), (3, FitOutcome::Exact));
        // 1 − c in u1.15: 1.0 − 0.9921875 = 2^-7
        let d = add(
            AddOp::Sub,
            "u1.15",
            "u1.15",
            "u1.15",
            Round::Truncate,
            Overflow::Wrap,
        );
        assert_eq!(eval(&d, &[0x8000, 0x7F00]), (0x100, FitOutcome::Exact));
    }

    #[test]
    fn rounds_when_the_output_is_coarser() {
        // 0.375 = 3/8 into u0.2: 1.5 LSB → truncate 1, half-up 2
        let t = add(
            AddOp::Add,
            "u0.3",
            "u0.3",
            "u0.2",
            Round::Truncate,
            Overflow::Wrap,
        );
        let h = add(
            AddOp::Add,
            "u0.3",
            "u0.3",
            "u0.2",
            Round::HalfUp,
            Overflow::Wrap,
        );
        assert_eq!(eval(&t, &[1, 2]).0, 1);
        assert_eq!(eval(&h, &[1, 2]).0, 2);
        // −0.375 into s1.2: truncate −2 (−0.5), half-up −1 (−0.25)
        let t = add(
            AddOp::Sub,
            "u0.3",
            "u0.3",
            "s1.2",
            Round::Truncate,
            Overflow::Wrap,
        );
        let h = add(
            AddOp::Sub,
            "u0.3",
            "u0.3",
            "s1.2",
            Round::HalfUp,
            Overflow::Wrap,
        );
        assert_eq!(eval(&t, &[0, 3]).0, fmt("s1.2").code_of(-2));
        assert_eq!(eval(&h, &[0, 3]).0, fmt("s1.2").code_of(-1));
    }

    #[test]
    fn saturates_both_ways_and_wraps() {
        let s = add(
            AddOp::Add,
            "s4.12",
            "u0.16",
            "u1.15",
            Round::Truncate,
            Overflow::Saturate,
        );
        // −0.3 + 0.2 < 0 → 0; 1.9 + 0.5 > max → 0xFFFF
        let minus = fmt("s4.12").code_of_real(-0.3, false).unwrap();
        let fifth = fmt("u0.16").code_of_real(0.2, false).unwrap();
        assert_eq!(eval(&s, &[minus, fifth]), (0, FitOutcome::Saturated));
        let big = fmt("s4.12").code_of_real(1.9, false).unwrap();
        assert_eq!(eval(&s, &[big, 0x8000]), (0xFFFF, FitOutcome::Saturated));
        let w = add(
            AddOp::Add,
            "u4.0",
            "u4.0",
            "u4.0",
            Round::Truncate,
            Overflow::Wrap,
        );
        assert_eq!(eval(&w, &[15, 2]), (1, FitOutcome::Wrapped));
        let ws = add(
            AddOp::Sub,
            "s4.0",
            "s4.0",
            "s4.0",
            Round::Truncate,
            Overflow::Wrap,
        );
        // −8 − 1 wraps to +7
        assert_eq!(eval(&ws, &[8, 1]), (7, FitOutcome::Wrapped));
    }
}
