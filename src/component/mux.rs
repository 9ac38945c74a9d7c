//! Multiplexer: N data inputs of one format, an unsigned select.

use super::{expect_format, expect_uint, Describe, Env, Fault, Ins, Primitive, Source, MAX_FAN_IN};
use crate::format::{Fit, Format};
use serde::Deserialize;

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
    pub fn eval(&self, ins: Ins) -> (u64, Fit) {
        let sel = ins.get(0);
        if sel < self.count as u64 {
            (ins.get(1 + sel as usize), Fit::Exact)
        } else {
            (0, Fit::Unmapped)
        }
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
        assert_eq!(eval(&m, &[0, 10, 20, 30]), (10, Fit::Exact));
        assert_eq!(eval(&m, &[2, 10, 20, 30]), (30, Fit::Exact));
        assert_eq!(eval(&m, &[3, 10, 20, 30]), (0, Fit::Unmapped));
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
