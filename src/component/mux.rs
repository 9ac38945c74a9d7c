//! Multiplexer: N data inputs of one format, an unsigned select.

use super::{
    expect_format, expect_uint, Component, Describe, Env, Fault, Ins, Misfit, Primitive, Source,
    MAX_FAN_IN,
};
use crate::cost;
use crate::format::{FitOutcome, Format};
use crate::hdl::{self, Writer};
use crate::range::Interval;
use serde::Deserialize;
use std::fmt::Write;

/// `Mux(name, sel, inputs: [...])`: `y = inputs[sel]`; a select past the last input gives 0.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuxDesc {
    /// Component name.
    pub name: String,
    /// Select signal (unsigned integer).
    pub sel: String,
    /// Data inputs, all of the same format; ports `in0`, `in1`, ….
    pub inputs: Vec<String>,
}

/// An elaborated multiplexer.
#[derive(Clone, Debug, PartialEq)]
pub struct Mux {
    /// Format of every data input and of the output.
    pub format: Format,
    /// Number of data inputs.
    pub count: usize,
}

impl Describe for MuxDesc {
    fn adjustable_format(&mut self) -> Option<&mut Format> {
        None
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn sources(&self) -> Vec<Source<'_>> {
        let mut s = vec![Source::field("sel", &self.sel)];
        s.extend(Source::list("inputs", "in", &self.inputs));
        s
    }

    fn declared_format(&self) -> Option<Format> {
        None
    }

    fn elaborate(&self, inputs: &[Format], _: &Env) -> Result<Primitive, Fault> {
        let sources = self.sources();
        if self.inputs.len() < 2 {
            return Err(Fault::field(
                "inputs",
                "a multiplexer needs at least 2 inputs",
            ));
        }
        if self.inputs.len() > MAX_FAN_IN {
            return Err(Fault::field(
                "inputs",
                format!(
                    "{} inputs is more than the limit of {MAX_FAN_IN}",
                    self.inputs.len()
                ),
            ));
        }
        expect_uint(&sources[0], inputs[0])?;
        let reach = 1u128 << inputs[0].width.min(64);
        if reach < self.inputs.len() as u128 {
            return Err(Fault::port(
                &sources[0],
                format!(
                    "width mismatch: a {}-bit select reaches {reach} inputs, not {}",
                    inputs[0].width,
                    self.inputs.len()
                ),
            ));
        }
        let format = inputs[1];
        for (source, &got) in sources[2..].iter().zip(&inputs[2..]) {
            expect_format(source, got, format)?;
        }
        Ok(Primitive::Mux(Mux {
            format,
            count: self.inputs.len(),
        }))
    }
}

impl Mux {
    /// The selected input; 0 (reported as unmapped) when the select is past the last input.
    #[inline]
    pub fn eval(&self, ins: Ins) -> (u64, FitOutcome) {
        let sel = ins.get(0);
        if sel < self.count as u64 {
            (ins.get(1 + sel as usize), FitOutcome::Exact)
        } else {
            (0, FitOutcome::Unmapped)
        }
    }
}

impl Component for Mux {
    fn format(&self) -> Format {
        self.format
    }

    fn output_port(&self) -> &'static str {
        "y"
    }

    fn eval(&self, ins: Ins) -> (u64, FitOutcome) {
        self.eval(ins)
    }

    fn misfit(&self) -> Option<Misfit> {
        Some(Misfit::Unmapped)
    }

    fn range(&self, inputs: &[Interval]) -> (bool, Interval) {
        let mut out = inputs[2..=self.count]
            .iter()
            .fold(inputs[1], |acc, &d| acc.union(d));
        let can = inputs[0].hi >= self.count as i128;
        if can {
            out = out.union(Interval::point(0));
        }
        (can, out)
    }

    fn cost(&self, ins: &[cost::Operand]) -> cost::Cost {
        let format = |i: usize| ins[i].format;
        let sel_bits = format(0).width;
        let data: Vec<Option<u64>> = (1..ins.len()).map(|i| ins[i].constant).collect();
        let count = self.count as u64;
        let gates = cost::mux_tree(
            &data,
            ins[1..].iter().map(|o| o.signal).collect(),
            sel_bits,
            self.format.width,
        );
        let delay = if count <= 2 {
            1
        } else {
            2 * cost::clog2(count)
        };
        cost::Cost::new(
                gates,
                delay,
                format!(
                    "{count}-input multiplexer of {} bits: MUX2 tree, 3 per bit per input beyond the first, constants folded",
                    self.format.width
                ),
            )
    }

    fn summary(&self, inputs: &[Format]) -> String {
        let f = |i: usize| inputs[i].to_string();
        format!("{} × {}, sel {}", self.count, self.format, f(0))
    }

    fn verilog_comment(&self, _ins: &[(String, Format)]) -> String {
        format!(
            "Mux {} inputs of {}; 0 past the end",
            self.count, self.format
        )
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], _name: &str) {
        let w = self.format.width;
        let sel = hdl.all(&ins[0].0);
        let sw = ins[0].1.width;
        let f = hdl.names.claim(&format!("{y}__select"));
        let sel_arg = hdl.names.claim(&format!("{y}__sel"));
        let data_arg = hdl.names.claim(&format!("{y}__data"));
        let mut text = format!(
            "    function {}{f};\n        input {}{sel_arg};\n        input [{}:0] {data_arg};\n        begin\n            case ({sel_arg})\n",
            hdl::range(w),
            hdl::range(sw),
            self.count as u32 * w - 1
        );
        for i in 0..self.count as u32 {
            let part = if w == 1 {
                format!("{data_arg}[{i}]")
            } else {
                format!("{data_arg}[{}:{}]", i * w + w - 1, i * w)
            };
            let _ = writeln!(text, "                {sw}'d{i}: {f} = {part};");
        }
        let _ = writeln!(
            text,
            "                default: {f} = {};\n            endcase\n        end\n    endfunction",
            hdl::lit(w, 0)
        );
        hdl.body.push_str(&text);
        let data: Vec<Option<String>> = ins[1..]
            .iter()
            .rev()
            .map(|(id, _)| Some(hdl.all(id)))
            .collect();
        hdl.assign(y, &format!("{f}({sel}, {})", hdl::concat(data)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    fn desc(n: usize) -> MuxDesc {
        MuxDesc {
            name: "m".into(),
            sel: "s".into(),
            inputs: (0..n).map(|i| format!("d{i}")).collect(),
        }
    }

    #[test]
    fn selects_and_zeroes_past_the_end() {
        let m = build(&desc(3), &["u2.0", "s4.12", "s4.12", "s4.12"]);
        assert_eq!(eval(&m, &[0, 10, 20, 30]), (10, FitOutcome::Exact));
        assert_eq!(eval(&m, &[2, 10, 20, 30]), (30, FitOutcome::Exact));
        assert_eq!(eval(&m, &[3, 10, 20, 30]), (0, FitOutcome::Unmapped));
    }

    #[test]
    fn rejects_mixed_formats_and_narrow_selects() {
        let f = try_build(&desc(3), &["u2.0", "s4.12", "s4.11", "s4.12"]).unwrap_err();
        assert_eq!((f.port.as_deref(), f.index), (Some("in1"), Some(1)));
        assert!(f.message.contains("format mismatch"), "{}", f.message);
        let f = try_build(&desc(3), &["u1.0", "s4.12", "s4.12", "s4.12"]).unwrap_err();
        assert!(
            f.message.contains("reaches 2 inputs, not 3"),
            "{}",
            f.message
        );
        let f = try_build(&desc(2), &["s2.0", "s4.12", "s4.12"]).unwrap_err();
        assert!(f.message.contains("unsigned integer"), "{}", f.message);
    }

    #[test]
    fn refuses_absurd_fan_in() {
        let f = try_build(&desc(MAX_FAN_IN + 1), &["u13.0"; MAX_FAN_IN + 2]).unwrap_err();
        assert!(f.message.contains("limit of 4096"), "{}", f.message);
    }
}
