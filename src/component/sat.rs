//! Saturate/clamp: converts a value into another format, clamping what does not fit, and
//! optionally clamps it further to a real range [min, max].

use super::{Component, Describe, Env, Fault, Ins, Misfit, Primitive, Source};
use crate::cost;
use crate::format::{FitOutcome, Format, Round};
use crate::hdl::{self, Writer};
use crate::range::Interval;
use serde::Deserialize;

fn truncate() -> Round {
    Round::Truncate
}

/// `Sat(name, a, format, round, min, max)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SatDesc {
    /// Component name.
    pub name: String,
    /// The input.
    pub a: String,
    /// Output format.
    pub format: Format,
    /// How bits below the output's LSB are dropped (default `Truncate`).
    #[serde(default = "truncate")]
    pub round: Round,
    /// Lower clamp (a real value, rounded to the output format).
    #[serde(default)]
    pub min: Option<f64>,
    /// Upper clamp.
    #[serde(default)]
    pub max: Option<f64>,
}

/// An elaborated saturating converter.
#[derive(Clone, Debug, PartialEq)]
pub struct Sat {
    /// Input format.
    pub a: Format,
    /// Output format.
    pub out: Format,
    /// Rounding.
    pub round: Round,
    /// Lower clamp as an integer of the output format.
    pub min: i128,
    /// Upper clamp as an integer of the output format.
    pub max: i128,
}

impl Describe for SatDesc {
    fn adjustable_format(&mut self) -> Option<&mut Format> {
        Some(&mut self.format)
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn sources(&self) -> Vec<Source<'_>> {
        vec![Source::field("a", &self.a)]
    }

    fn declared_format(&self) -> Option<Format> {
        Some(self.format)
    }

    fn elaborate(&self, inputs: &[Format], _: &Env) -> Result<Primitive, Fault> {
        let out = self.format;
        let bound = |value: Option<f64>, field: &'static str, default: i128| match value {
            None => Ok(default),
            Some(v) => out
                .code_of_real(v, false)
                .map(|code| out.int_of(code))
                .map_err(|e| Fault::field(field, format!("{field} {v} {e} ({out})"))),
        };
        let min = bound(self.min, "min", out.min_int())?;
        let max = bound(self.max, "max", out.max_int())?;
        if min > max {
            return Err(Fault::field(
                "min",
                format!(
                    "min {} is above max {}",
                    out.decimal_of(out.code_of(min)),
                    out.decimal_of(out.code_of(max))
                ),
            ));
        }
        let a = inputs[0];
        let shift_up = (out.frac - a.frac).max(0) as i64;
        super::expect_intermediate(a.width as i64 + shift_up, "conversion")?;
        Ok(Primitive::Sat(Sat {
            a,
            out,
            round: self.round,
            min,
            max,
        }))
    }
}

impl Sat {
    /// The converted, clamped code and whether it was clamped.
    #[inline]
    pub fn eval(&self, a: u64) -> (u64, FitOutcome) {
        let int = crate::format::rescale(self.a.int_of(a), self.a.frac, self.out.frac, self.round);
        if int < self.min || int > self.max {
            (
                self.out.code_of(int.clamp(self.min, self.max)),
                FitOutcome::Saturated,
            )
        } else {
            (self.out.code_of(int), FitOutcome::Exact)
        }
    }
}

impl Component for Sat {
    fn format(&self) -> Format {
        self.out
    }

    fn output_port(&self) -> &'static str {
        "y"
    }

    fn eval(&self, ins: Ins) -> (u64, FitOutcome) {
        self.eval(ins.get(0))
    }

    fn misfit(&self) -> Option<Misfit> {
        Some(Misfit::Saturated)
    }

    fn range(&self, inputs: &[Interval]) -> (bool, Interval) {
        let exact = inputs[0].rescale(self.a.frac, self.out.frac, self.round);
        if exact.within(self.min, self.max) {
            (false, exact)
        } else {
            (
                true,
                Interval {
                    lo: exact.lo.clamp(self.min, self.max),
                    hi: exact.hi.clamp(self.min, self.max),
                },
            )
        }
    }

    fn cost(&self, ins: &[cost::Operand]) -> cost::Cost {
        let (lo, hi) = ins[0].int_range();
        let limit = Some((self.min, self.max));
        let rq = cost::Requantize::with_limit(
            cost::signed_width(self.a),
            self.a.frac,
            (lo, hi),
            self.out,
            self.round,
            limit,
        );
        cost::Cost::wiring("conversion").then(rq.cost(false))
    }

    fn summary(&self, _inputs: &[Format]) -> String {
        format!("{} -> {}", self.a, self.out)
    }

    fn verilog_comment(&self, _ins: &[(String, Format)]) -> String {
        format!(
            "Sat {} -> {}, {:?}, clamped to [{}, {}]",
            self.a,
            self.out,
            self.round,
            self.out.decimal_of(self.out.code_of(self.min)),
            self.out.decimal_of(self.out.code_of(self.max))
        )
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], _name: &str) {
        let src = hdl.int_vector(y, &ins[0].0, self.a);
        let limit = hdl::Limit::Clamp {
            min: self.min,
            max: self.max,
        };
        hdl.requantize(y, &src, self.a.frac, self.out, self.round, limit);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    fn sat(a: &str, out: &str, min: Option<f64>, max: Option<f64>) -> Primitive {
        let desc = SatDesc {
            name: "s".into(),
            a: "a".into(),
            format: fmt(out),
            round: Round::Truncate,
            min,
            max,
        };
        build(&desc, &[a])
    }

    #[test]
    fn narrows_with_saturation() {
        let s = sat("s14.16", "s4.12", None, None);
        assert_eq!(
            eval(&s, &[fmt("s14.16").code_of(-500 << 16)]),
            (0x8000, FitOutcome::Saturated)
        );
        assert_eq!(
            eval(&s, &[fmt("s14.16").code_of(-1 << 15)]),
            (0xF800, FitOutcome::Exact)
        );
        let widen = sat("s-4.16", "s4.16", None, None);
        assert_eq!(
            eval(&widen, &[0x800]),
            (fmt("s4.16").code_of(-2048), FitOutcome::Exact)
        );
    }

    #[test]
    fn clamps_to_a_range() {
        let s = sat("s4.12", "s4.12", Some(-4.0), Some(0.0));
        assert_eq!(eval(&s, &[0x1000]), (0, FitOutcome::Saturated)); // 1.0 → 0
        assert_eq!(eval(&s, &[0x8000]), (0xC000, FitOutcome::Saturated)); // −8 → −4
        assert_eq!(eval(&s, &[0xF000]), (0xF000, FitOutcome::Exact));
        let desc = SatDesc {
            name: "s".into(),
            a: "a".into(),
            format: fmt("u1.15"),
            round: Round::Truncate,
            min: Some(1.0),
            max: Some(0.5),
        };
        assert_eq!(try_build(&desc, &["u1.15"]).unwrap_err().field, Some("min"));
    }
}
