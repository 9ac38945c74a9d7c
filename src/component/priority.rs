//! Priority encoder: the index of the first input that is 1, or the number of inputs when none
//! is. It turns a row of comparator outputs into a multiplexer select.

use super::{
    expect_bit, Component, Describe, Env, Fault, Ins, Misfit, Primitive, Source, MAX_FAN_IN,
};
use crate::cost;
use crate::format::{FitOutcome, Format};
use crate::hdl::{self, Writer};
use crate::range::Interval;
use serde::Deserialize;
use std::fmt::Write;

/// `Priority(name, inputs: [...])`: `y = min { i : inputs[i] = 1 }`, or `len(inputs)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PriorityDesc {
    /// Component name.
    pub name: String,
    /// One-bit requests, highest priority first; ports `in0`, `in1`, ….
    pub inputs: Vec<String>,
}

/// An elaborated priority encoder.
#[derive(Clone, Debug, PartialEq)]
pub struct Priority {
    /// Number of requests.
    pub count: usize,
    /// Output format: the narrowest unsigned integer holding `count`.
    pub format: Format,
}

/// Bits of the narrowest unsigned integer holding `n`.
pub fn bits_for(n: usize) -> u32 {
    (usize::BITS - n.leading_zeros()).max(1)
}

impl Describe for PriorityDesc {
    fn adjustable_format(&mut self) -> Option<&mut Format> {
        None
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn sources(&self) -> Vec<Source<'_>> {
        Source::list("inputs", "in", &self.inputs)
    }

    fn declared_format(&self) -> Option<Format> {
        (!self.inputs.is_empty() && self.inputs.len() <= MAX_FAN_IN)
            .then(|| Format::uint(bits_for(self.inputs.len())))
    }

    fn elaborate(&self, inputs: &[Format], _: &Env) -> Result<Primitive, Fault> {
        let format = self.declared_format().ok_or_else(|| {
            Fault::field(
                "inputs",
                format!("a priority encoder takes 1..={MAX_FAN_IN} inputs"),
            )
        })?;
        for (source, &got) in self.sources().iter().zip(inputs) {
            expect_bit(source, got)?;
        }
        Ok(Primitive::Priority(Priority {
            count: self.inputs.len(),
            format,
        }))
    }
}

impl Priority {
    /// The encoded index.
    #[inline]
    pub fn eval(&self, ins: Ins) -> u64 {
        (0..self.count)
            .find(|&i| ins.get(i) != 0)
            .unwrap_or(self.count) as u64
    }
}

impl Component for Priority {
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
        (
            false,
            Interval {
                lo: 0,
                hi: self.count as i128,
            },
        )
    }

    fn cost(&self, _ins: &[cost::Operand]) -> cost::Cost {
        let n = self.count as f64;
        cost::Cost::new(
            (3.0 * (n - 1.0)).max(cost::gate::INV),
            self.count as u32,
            format!("{} requests: 3 × ({} − 1)", self.count, self.count),
        )
    }

    fn summary(&self, _inputs: &[Format]) -> String {
        format!("{} -> {}", self.count, self.format)
    }

    fn verilog_comment(&self, _ins: &[(String, Format)]) -> String {
        format!("Priority {} requests -> {}", self.count, self.format)
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], _name: &str) {
        let w = self.format.width;
        let f = hdl.names.claim(&format!("{y}__encode"));
        let arg = hdl.names.claim(&format!("{y}__requests"));
        let mut text = format!(
            "    function {}{f};\n        input {}{arg};\n        begin\n            {f} = {w}'d{};\n",
            hdl::range(w),
            hdl::range(self.count as u32),
            self.count
        );
        for i in (0..self.count).rev() {
            let bit = if self.count == 1 {
                arg.clone()
            } else {
                format!("{arg}[{i}]")
            };
            let _ = writeln!(text, "            if ({bit}) {f} = {w}'d{i};");
        }
        text.push_str("        end\n    endfunction\n");
        hdl.body.push_str(&text);
        let requests: Vec<Option<String>> =
            ins.iter().rev().map(|(id, _)| Some(hdl.all(id))).collect();
        hdl.assign(y, &format!("{f}({})", hdl::concat(requests)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    #[test]
    fn first_request_wins() {
        let desc = PriorityDesc {
            name: "p".into(),
            inputs: (0..5).map(|i| format!("c{i}")).collect(),
        };
        let p = build(&desc, &["u1.0"; 5]);
        assert_eq!(p.format(), fmt("u3.0"));
        assert_eq!(eval(&p, &[1, 1, 1, 1, 1]).0, 0);
        assert_eq!(eval(&p, &[0, 0, 1, 0, 1]).0, 2);
        assert_eq!(eval(&p, &[0, 0, 0, 0, 0]).0, 5);
        let f = try_build(&desc, &["u1.0", "u1.0", "s1.0", "u1.0", "u1.0"]).unwrap_err();
        assert_eq!(f.port.as_deref(), Some("in2"));
        assert_eq!((bits_for(1), bits_for(3), bits_for(4)), (1, 2, 3));
    }
}
