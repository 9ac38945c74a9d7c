//! Multiplier: the exact product of two fixed-point inputs, rounded and fitted into its output
//! format.

use super::{expect_intermediate, Component, Describe, Env, Fault, Ins, Misfit, Primitive, Source};
use crate::cost;
use crate::format::{FitOutcome, Format, Overflow, Round};
use crate::hdl::{self, Writer};
use crate::range::{self, Interval};
use serde::Deserialize;
use std::fmt::Write;

/// `Mul(name, a, b, format, round, overflow)`: `y = a · b` in `format`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MulDesc {
    /// Component name.
    pub name: String,
    /// First factor.
    pub a: String,
    /// Second factor.
    pub b: String,
    /// Output format.
    pub format: Format,
    /// How bits below the output's LSB are dropped.
    pub round: Round,
    /// What happens when the product does not fit.
    pub overflow: Overflow,
}

/// An elaborated multiplier.
#[derive(Clone, Debug, PartialEq)]
pub struct Mul {
    /// Format of `a`.
    pub a: Format,
    /// Format of `b`.
    pub b: Format,
    /// Output format.
    pub out: Format,
    /// Rounding of the product.
    pub round: Round,
    /// Overflow handling of the product.
    pub overflow: Overflow,
}

impl Describe for MulDesc {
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
        let product_bits = a.width as i64 + b.width as i64;
        let shift_up = (self.format.frac - (a.frac + b.frac)).max(0) as i64;
        expect_intermediate(product_bits + shift_up, "product")?;
        Ok(Primitive::Mul(Mul {
            a,
            b,
            out: self.format,
            round: self.round,
            overflow: self.overflow,
        }))
    }
}

impl Mul {
    /// The product's code and how it fitted.
    #[inline]
    pub fn eval(&self, a: u64, b: u64) -> (u64, FitOutcome) {
        let product = self.a.int_of(a) * self.b.int_of(b);
        self.out.requantize(
            product,
            self.a.frac + self.b.frac,
            self.round,
            self.overflow,
        )
    }
}

impl Component for Mul {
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
        let (a, b) = (inputs[0], inputs[1]);
        let corners = [a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi];
        let exact = Interval {
            lo: *corners.iter().min().unwrap(),
            hi: *corners.iter().max().unwrap(),
        };
        let exact = exact.rescale(self.a.frac + self.b.frac, self.out.frac, self.round);
        range::into_format(exact, self.out, self.overflow)
    }

    fn cost(&self, ins: &[cost::Operand]) -> cost::Cost {
        let (wa, wb) = (self.a.width, self.b.width);
        let w = cost::signed_width(self.a) + cost::signed_width(self.b);
        let (lo_a, hi_a) = ins[0].int_range();
        let (lo_b, hi_b) = ins[1].int_range();
        let corners = [lo_a * lo_b, lo_a * hi_b, hi_a * lo_b, hi_a * hi_b];
        let range = (
            *corners.iter().min().expect("four"),
            *corners.iter().max().expect("four"),
        );
        let rq = cost::Requantize::new(
            w,
            self.a.frac + self.b.frac,
            range,
            self.out,
            self.round,
            self.overflow,
        );
        let top = rq.top.min(wa + wb - 1);
        let core = match (ins[0].constant, ins[1].constant) {
            (Some(k), _) => cost::constant_multiplier(k, self.a, self.b, top),
            (_, Some(k)) => cost::constant_multiplier(k, self.b, self.a, top),
            _ => cost::array_multiplier(self.a, self.b, top),
        };
        core.then(rq.cost(true))
    }

    fn summary(&self, inputs: &[Format]) -> String {
        let f = |i: usize| inputs[i].to_string();
        format!("{} * {} -> {}", f(0), f(1), self.out)
    }

    fn verilog_comment(&self, ins: &[(String, Format)]) -> String {
        let f = |i: usize| ins[i].1.to_string();
        format!(
            "Mul {} * {} -> {}, {:?}, {:?}",
            f(0),
            f(1),
            self.out,
            self.round,
            self.overflow
        )
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], _name: &str) {
        // The product of the raw codes, corrected for each signed factor: a signed code
        // a stands for a − 2^wa·a[msb], so a·b loses b·2^wa when a is negative (and
        // likewise for b); the 2^(wa+wb) term vanishes modulo 2^w.
        let (wa, wb) = (self.a.width, self.b.width);
        let w = hdl::signed_width(self.a) + hdl::signed_width(self.b);
        let product = hdl.helper(y, "exact", w, false);
        let (a, b) = (&ins[0].0, &ins[1].0);
        let a_zext = hdl.int_of(a, Format::uint(wa), w);
        let b_zext = hdl.int_of(b, Format::uint(wb), w);
        let mut expr = format!("{a_zext} * {b_zext}");
        for (signed, sign_of, other, shift) in
            [(self.a.signed, a, b, wa), (self.b.signed, b, a, wb)]
        {
            if signed {
                let mask = hdl.sign_copies(sign_of, w).expect("w > 0");
                let other_w = hdl.width(other);
                let whole = hdl.all(other);
                let shifted = hdl::concat([
                    hdl::zeros(w - other_w - shift),
                    Some(whole),
                    hdl::zeros(shift),
                ]);
                let _ = write!(expr, " - ({mask} & {shifted})");
            }
        }
        hdl.assign(&product, &expr);
        hdl.requantize(
            y,
            &product,
            self.a.frac + self.b.frac,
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

    fn mul(a: &str, b: &str, out: &str, round: Round, overflow: Overflow) -> Primitive {
        let desc = MulDesc {
            name: "m".into(),
            a: "a".into(),
            b: "b".into(),
            format: fmt(out),
            round,
            overflow,
        };
        build(&desc, &[a, b])
    }

    #[test]
    fn rounds_the_exact_product() {
        // 0.75 (u0.2 = 3) · 0.75 = 0.5625 = 9/16; in u0.2: truncate → 0.5 (2), half-up → 0.5 (2.25 → 2).
        let t = mul("u0.2", "u0.2", "u0.2", Round::Truncate, Overflow::Wrap);
        let h = mul("u0.2", "u0.2", "u0.2", Round::HalfUp, Overflow::Wrap);
        assert_eq!(eval(&t, &[3, 3]), (2, FitOutcome::Exact));
        assert_eq!(eval(&h, &[3, 3]), (2, FitOutcome::Exact));
        // 0.75 · 0.5 = 0.375 = 1.5 LSB: truncate 1, half-up 2.
        assert_eq!(eval(&t, &[3, 2]).0, 1);
        assert_eq!(eval(&h, &[3, 2]).0, 2);
    }

    #[test]
    fn signed_products_round_toward_minus_infinity_when_truncated() {
        // −0.375 in s1.2 (3 bits) → −1.5 LSB: truncate → −2, half-up → −1.
        let t = mul("s1.2", "u0.1", "s1.2", Round::Truncate, Overflow::Wrap);
        let h = mul("s1.2", "u0.1", "s1.2", Round::HalfUp, Overflow::Wrap);
        let minus_three_quarters = fmt("s1.2").code_of(-3);
        assert_eq!(
            eval(&t, &[minus_three_quarters, 1]).0,
            fmt("s1.2").code_of(-2)
        );
        assert_eq!(
            eval(&h, &[minus_three_quarters, 1]).0,
            fmt("s1.2").code_of(-1)
        );
    }

    #[test]
    fn saturates_or_wraps() {
        // n = 1000 (u10.0) · log2 = −0.5 (s4.12) = −500, far below s4.12's −8.
        let s = mul(
            "u10.0",
            "s4.12",
            "s4.12",
            Round::Truncate,
            Overflow::Saturate,
        );
        let w = mul("u10.0", "s4.12", "s4.12", Round::Truncate, Overflow::Wrap);
        assert_eq!(eval(&s, &[1000, 0xF800]), (0x8000, FitOutcome::Saturated));
        let (code, fit) = eval(&w, &[1000, 0xF800]);
        assert_eq!(fit, FitOutcome::Wrapped);
        assert_eq!(code, ((-500i64 * 4096) as u64) & 0xFFFF);
        // The most negative times the most negative saturates high.
        let m = mul("s1.3", "s1.3", "s1.3", Round::Truncate, Overflow::Saturate);
        assert_eq!(eval(&m, &[0b1000, 0b1000]), (0b0111, FitOutcome::Saturated));
    }

    #[test]
    fn full_64_bit_operands() {
        let m = mul(
            "u64.0",
            "u32.0",
            "u64.0",
            Round::Truncate,
            Overflow::Saturate,
        );
        assert_eq!(eval(&m, &[u64::MAX, 2]), (u64::MAX, FitOutcome::Saturated));
        let desc = MulDesc {
            name: "m".into(),
            a: "a".into(),
            b: "b".into(),
            format: fmt("u64.0"),
            round: Round::Truncate,
            overflow: Overflow::Wrap,
        };
        let fault = try_build(&desc, &["u64.0", "u64.0"]).unwrap_err();
        assert!(
            fault.message.contains("128") || fault.message.contains("126"),
            "{}",
            fault.message
        );
    }
}
