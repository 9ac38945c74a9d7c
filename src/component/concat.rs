//! Concatenation: bit fields side by side, the first part in the high bits. Wiring only.

use super::{Component, Describe, Env, Fault, Ins, Misfit, Primitive, Source, MAX_FAN_IN};
use crate::cost;
use crate::format::{FitOutcome, Format};
use crate::hdl::{self, Writer};
use crate::range::Interval;
use serde::Deserialize;

/// `Concat(name, parts: [...], format)`: `y = {parts[0], parts[1], …}`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConcatDesc {
    /// Component name.
    pub name: String,
    /// The fields, most significant first; ports `in0`, `in1`, ….
    pub parts: Vec<String>,
    /// How to read the result; `u<total width>.0` when left out.
    #[serde(default)]
    pub format: Option<Format>,
}

/// An elaborated concatenation.
#[derive(Clone, Debug, PartialEq)]
pub struct Concat {
    /// Width of each part, most significant first.
    pub widths: Vec<u32>,
    /// Output format.
    pub format: Format,
}

impl Describe for ConcatDesc {
    fn adjustable_format(&mut self) -> Option<&mut Format> {
        None
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn sources(&self) -> Vec<Source<'_>> {
        Source::list("parts", "in", &self.parts)
    }

    fn declared_format(&self) -> Option<Format> {
        self.format
    }

    fn elaborate(&self, inputs: &[Format], _: &Env) -> Result<Primitive, Fault> {
        if self.parts.is_empty() || self.parts.len() > MAX_FAN_IN {
            return Err(Fault::field(
                "parts",
                format!("a concatenation takes 1..={MAX_FAN_IN} parts"),
            ));
        }
        let total: u64 = inputs.iter().map(|f| f.width as u64).sum();
        if total > 64 {
            return Err(Fault::field(
                "parts",
                format!("width mismatch: the parts add up to {total} bits; at most 64"),
            ));
        }
        let format = self.format.unwrap_or(Format::uint(total as u32));
        if format.width as u64 != total {
            return Err(Fault::field(
                "format",
                format!(
                    "width mismatch: {format} is {} bits, the parts add up to {total}",
                    format.width
                ),
            ));
        }
        Ok(Primitive::Concat(Concat {
            widths: inputs.iter().map(|f| f.width).collect(),
            format,
        }))
    }
}

impl Concat {
    /// The concatenated code.
    #[inline]
    pub fn eval(&self, ins: Ins) -> u64 {
        self.widths.iter().enumerate().fold(0u64, |acc, (i, &w)| {
            let shifted = if w == 64 { 0 } else { acc << w };
            shifted | ins.get(i)
        })
    }
}

impl Component for Concat {
    fn format(&self) -> Format {
        self.format
    }

    fn output_port(&self) -> &'static str {
        "y"
    }

    fn eval(&self, ins: Ins) -> (u64, FitOutcome) {
        (self.eval(ins), FitOutcome::Exact)
    }

    fn misfit(&self) -> Option<Misfit> {
        None
    }

    fn range(&self, _inputs: &[Interval]) -> (bool, Interval) {
        (false, Interval::of(self.format))
    }

    fn cost(&self, _ins: &[cost::Operand]) -> cost::Cost {
        cost::Cost::wiring("concatenation: wiring")
    }

    fn summary(&self, inputs: &[Format]) -> String {
        let f = |i: usize| inputs[i].to_string();
        let parts: Vec<String> = (0..inputs.len()).map(f).collect();
        format!("{{{}}} -> {}", parts.join(", "), self.format)
    }

    fn verilog_comment(&self, _ins: &[(String, Format)]) -> String {
        format!("Concat {} parts -> {}", self.widths.len(), self.format)
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], _name: &str) {
        let parts: Vec<Option<String>> = ins.iter().map(|(id, _)| Some(hdl.all(id))).collect();
        hdl.assign(y, &hdl::concat(parts));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    #[test]
    fn first_part_is_most_significant() {
        let desc = ConcatDesc {
            name: "c".into(),
            parts: vec!["a".into(), "b".into(), "c".into()],
            format: None,
        };
        let c = build(&desc, &["u1.0", "s2.2", "u3.0"]);
        assert_eq!(c.format(), fmt("u8.0"));
        assert_eq!(eval(&c, &[1, 0b1010, 0b011]).0, 0b1101_0011);
        let too_wide = try_build(&desc, &["u32.0", "u32.0", "u1.0"]).unwrap_err();
        assert!(too_wide.message.contains("65 bits"), "{}", too_wide.message);
        let full = ConcatDesc {
            parts: vec!["a".into()],
            ..desc
        };
        assert_eq!(eval(&build(&full, &["u64.0"]), &[u64::MAX]).0, u64::MAX);
    }
}
