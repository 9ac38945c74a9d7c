//! Constant: a fixed code, e.g. a comparator threshold or a coefficient. Its value is a number
//! or a coefficient of a minimax fit ([`ConstValue`]).

pub mod value;

use super::{Component, Describe, Env, Fault, Ins, Misfit, Primitive, Source};
use crate::cost;
use crate::format::{FitOutcome, Format};
use crate::hdl::{self, Writer};
use crate::range::Interval;
use serde::Deserialize;
use value::ConstValue;

/// `Const(name, format, value)`: the real `value` rounded to nearest in `format`; `value` is a
/// number or `Fit(…)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstDesc {
    /// Component name.
    pub name: String,
    /// Output format.
    pub format: Format,
    /// The real value; it must lie in the format's range.
    pub value: ConstValue,
}

/// An elaborated constant.
#[derive(Clone, Debug, PartialEq)]
pub struct Const {
    /// Output format.
    pub format: Format,
    /// Output code.
    pub code: u64,
}

impl Describe for ConstDesc {
    fn adjustable_format(&mut self) -> Option<&mut Format> {
        Some(&mut self.format)
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn sources(&self) -> Vec<Source<'_>> {
        Vec::new()
    }

    fn declared_format(&self) -> Option<Format> {
        Some(self.format)
    }

    fn elaborate(&self, _: &[Format], _: &Env) -> Result<Primitive, Fault> {
        let value = self
            .value
            .resolve()
            .map_err(|e| Fault::field("value", format!("{}: {e}", self.value)))?;
        let code = self.format.code_of_real(value, false).map_err(|e| {
            Fault::field(
                "value",
                format!("value {} {e} ({})", self.value, self.format),
            )
        })?;
        Ok(Primitive::Const(Const {
            format: self.format,
            code,
        }))
    }
}

impl Component for Const {
    fn format(&self) -> Format {
        self.format
    }

    fn output_port(&self) -> &'static str {
        "y"
    }

    fn eval(&self, _ins: Ins) -> (u64, FitOutcome) {
        (self.code, FitOutcome::Exact)
    }

    fn misfit(&self) -> Option<Misfit> {
        None
    }

    fn range(&self, _inputs: &[Interval]) -> (bool, Interval) {
        (false, Interval::point(self.format.int_of(self.code)))
    }

    fn cost(&self, _ins: &[cost::Operand]) -> cost::Cost {
        cost::Cost::wiring("constant: wiring")
    }

    fn summary(&self, _inputs: &[Format]) -> String {
        format!("{} = {}", self.format, self.format.decimal_of(self.code))
    }

    fn verilog_comment(&self, _ins: &[(String, Format)]) -> String {
        format!(
            "Const {} = {}",
            self.format,
            self.format.decimal_of(self.code)
        )
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, _ins: &[(String, Format)], _name: &str) {
        hdl.assign(y, &hdl::lit(self.format.width, self.code as i128))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    fn desc(format: &str, value: f64) -> ConstDesc {
        ConstDesc {
            name: "k".into(),
            format: fmt(format),
            value: value.into(),
        }
    }

    #[test]
    fn rounds_value_to_nearest_code() {
        assert_eq!(eval(&build(&desc("s4.12", -0.5), &[]), &[]).0, 0xF800);
        // 0.585 · 2^16 = 38338.56 → 38339.
        assert_eq!(eval(&build(&desc("u0.16", 0.585), &[]), &[]).0, 38339);
    }

    #[test]
    fn value_out_of_range_is_a_fault() {
        let fault = try_build(&desc("u0.16", 1.0), &[]).unwrap_err();
        assert_eq!(fault.field, Some("value"));
        assert!(
            fault.message.contains("outside the format's range"),
            "{}",
            fault.message
        );
    }
}
