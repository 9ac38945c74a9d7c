//! Adder/subtractor: the exact sum or difference of two fixed-point inputs, rounded and fitted
//! into its output format.

use super::{expect_intermediate, Describe, Env, Fault, Primitive, Source};
use crate::format::{Fit, Format, Overflow, Round};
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
    pub fn eval(&self, a: u64, b: u64) -> (u64, Fit) {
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
        assert_eq!(eval(&a, &[1, 1]), (3, Fit::Exact));
        // 1 − c in u1.15: 1.0 − 0.9921875 = 2^-7
        let d = add(
            AddOp::Sub,
            "u1.15",
            "u1.15",
            "u1.15",
            Round::Truncate,
            Overflow::Wrap,
        );
        assert_eq!(eval(&d, &[0x8000, 0x7F00]), (0x100, Fit::Exact));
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
        assert_eq!(eval(&s, &[minus, fifth]), (0, Fit::Saturated));
        let big = fmt("s4.12").code_of_real(1.9, false).unwrap();
        assert_eq!(eval(&s, &[big, 0x8000]), (0xFFFF, Fit::Saturated));
        let w = add(
            AddOp::Add,
            "u4.0",
            "u4.0",
            "u4.0",
            Round::Truncate,
            Overflow::Wrap,
        );
        assert_eq!(eval(&w, &[15, 2]), (1, Fit::Wrapped));
        let ws = add(
            AddOp::Sub,
            "s4.0",
            "s4.0",
            "s4.0",
            Round::Truncate,
            Overflow::Wrap,
        );
        // −8 − 1 wraps to +7
        assert_eq!(eval(&ws, &[8, 1]), (7, Fit::Wrapped));
    }
}
