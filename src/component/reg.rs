//! Register: a D flip-flop of any width, with an optional enable and a reset value. It takes `d`
//! on the rising clock edge when `en` is 1 (or always, without `en`), and holds it otherwise.

use super::{
    expect_bit, expect_format, Component, Describe, Env, Fault, Ins, Misfit, Primitive, Source,
};
use crate::cost;
use crate::format::{FitOutcome, Format};
use crate::hdl::{self, Writer};
use crate::range::Interval;
use serde::Deserialize;
use std::fmt::Write;

/// `Reg(name, d, en, reset, format)`: output `q`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegDesc {
    /// Component name.
    pub name: String,
    /// Data input.
    pub d: String,
    /// Enable (a 1-bit flag); without it the register loads every clock.
    #[serde(default)]
    pub en: Option<String>,
    /// Value at power-on and reset (a real number in the register's format; default 0).
    #[serde(default)]
    pub reset: f64,
    /// The register's format; needed only where `d`'s format depends on `q` through a loop.
    #[serde(default)]
    pub format: Option<Format>,
}

/// An elaborated register.
#[derive(Clone, Debug, PartialEq)]
pub struct Reg {
    /// Format of `d` and `q`.
    pub format: Format,
    /// Code of `q` at power-on.
    pub reset: u64,
    /// Whether the register has an enable input (its second input).
    pub has_enable: bool,
}

impl Describe for RegDesc {
    fn adjustable_format(&mut self) -> Option<&mut Format> {
        self.format.as_mut()
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn sources(&self) -> Vec<Source<'_>> {
        let mut s = vec![Source::field("d", &self.d)];
        if let Some(en) = &self.en {
            s.push(Source::field("en", en));
        }
        s
    }

    fn declared_format(&self) -> Option<Format> {
        self.format
    }

    fn elaborate(&self, inputs: &[Format], _: &Env) -> Result<Primitive, Fault> {
        let sources = self.sources();
        let format = self.format.unwrap_or(inputs[0]);
        expect_format(&sources[0], inputs[0], format)?;
        if let Some(en) = sources.get(1) {
            expect_bit(en, inputs[1])?;
        }
        let reset = format.code_of_real(self.reset, false).map_err(|e| {
            Fault::field(
                "reset",
                format!("reset value {} {e} ({format})", self.reset),
            )
        })?;
        Ok(Primitive::Reg(Reg {
            format,
            reset,
            has_enable: self.en.is_some(),
        }))
    }
}

impl Component for Reg {
    fn format(&self) -> Format {
        self.format
    }

    fn output_port(&self) -> &'static str {
        "q"
    }

    fn eval(&self, _ins: Ins) -> (u64, FitOutcome) {
        unreachable!("register `{self:?}` has no combinational function")
    }

    fn misfit(&self) -> Option<Misfit> {
        None
    }

    fn range(&self, _inputs: &[Interval]) -> (bool, Interval) {
        unreachable!("registers are not combinational")
    }

    fn cost(&self, _ins: &[cost::Operand]) -> cost::Cost {
        let w = self.format.width as f64;
        if self.has_enable {
            cost::Cost::new(
                w * (cost::gate::DFF + cost::gate::MUX2),
                0,
                format!("{w} flip-flops with enable × (DFF 4 + MUX2 3)"),
            )
        } else {
            cost::Cost::new(w * cost::gate::DFF, 0, format!("{w} flip-flops × DFF 4"))
        }
    }

    fn summary(&self, _inputs: &[Format]) -> String {
        if self.has_enable {
            format!("{}, enable", self.format)
        } else {
            self.format.to_string()
        }
    }

    fn verilog_comment(&self, _ins: &[(String, Format)]) -> String {
        format!(
            "Reg {}{}, power-on {}",
            self.format,
            if self.has_enable { " with enable" } else { "" },
            self.format.decimal_of(self.reset)
        )
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], _name: &str) {
        let d = hdl.all(&ins[0].0);
        let clk = hdl.all("clk");
        let _ = writeln!(
            hdl.body,
            "    initial {y} = {};",
            hdl::lit(self.format.width, self.reset as i128)
        );
        if self.has_enable {
            let en = hdl.all(&ins[1].0);
            let _ = writeln!(
                hdl.body,
                "    always @(posedge {clk}) begin\n        if ({en}) {y} <= {d};\n    end"
            );
        } else {
            let _ = writeln!(hdl.body, "    always @(posedge {clk}) {y} <= {d};");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    #[test]
    fn reset_value_and_enable() {
        let desc = RegDesc {
            name: "r".into(),
            d: "x".into(),
            en: Some("v".into()),
            reset: -1.0,
            format: None,
        };
        let Primitive::Reg(r) = build(&desc, &["s4.12", "u1.0"]) else {
            panic!()
        };
        assert_eq!(r.reset, 0xF000);
        assert!(r.has_enable);
        let fault = try_build(&desc, &["s4.12", "u2.0"]).unwrap_err();
        assert_eq!(fault.port.as_deref(), Some("en"));
        let bad_reset = RegDesc {
            reset: 9.0,
            ..desc.clone()
        };
        assert_eq!(
            try_build(&bad_reset, &["s4.12", "u1.0"]).unwrap_err().field,
            Some("reset")
        );
        let declared = RegDesc {
            format: Some(fmt("s4.11")),
            ..desc
        };
        assert!(try_build(&declared, &["s4.12", "u1.0"])
            .unwrap_err()
            .message
            .contains("format mismatch"));
    }
}
