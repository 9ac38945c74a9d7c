//! Bit slice: bits `hi..=lo` of a code, read as an unsigned integer unless a format says
//! otherwise. No arithmetic: it is wiring.

use super::{Component, Describe, Env, Fault, Ins, Misfit, Primitive, Source};
use crate::cost;
use crate::format::{FitOutcome, Format};
use crate::hdl::Writer;
use crate::range::Interval;
use serde::Deserialize;

/// `Slice(name, a, hi, lo, format)`: `y = a[hi:lo]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SliceDesc {
    /// Component name.
    pub name: String,
    /// The sliced signal.
    pub a: String,
    /// Highest bit taken (0 is the LSB).
    pub hi: u32,
    /// Lowest bit taken.
    pub lo: u32,
    /// How to read the slice; `u<hi−lo+1>.0` when left out. Its width must be `hi − lo + 1`.
    #[serde(default)]
    pub format: Option<Format>,
}

/// An elaborated bit slice.
#[derive(Clone, Debug, PartialEq)]
pub struct Slice {
    /// Lowest bit taken.
    pub lo: u32,
    /// Output format.
    pub format: Format,
}

impl SliceDesc {
    fn width(&self) -> Option<u32> {
        (self.hi >= self.lo)
            .then(|| self.hi - self.lo)
            .and_then(|w| w.checked_add(1))
    }
}

impl Describe for SliceDesc {
    fn adjustable_format(&mut self) -> Option<&mut Format> {
        None
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn sources(&self) -> Vec<Source<'_>> {
        vec![Source::field("a", &self.a)]
    }

    fn declared_format(&self) -> Option<Format> {
        self.format
            .or_else(|| self.width().filter(|&w| w <= 64).map(Format::uint))
    }

    fn elaborate(&self, inputs: &[Format], _: &Env) -> Result<Primitive, Fault> {
        let a = inputs[0];
        if self.hi >= a.width {
            return Err(Fault::field(
                "hi",
                format!(
                    "bit {} does not exist: `{}` is {} ({} bits)",
                    self.hi, self.a, a, a.width
                ),
            ));
        }
        let width = self.width().ok_or_else(|| {
            Fault::field("lo", format!("lo = {} is above hi = {}", self.lo, self.hi))
        })?;
        let format = self.format.unwrap_or(Format::uint(width));
        if format.width != width {
            return Err(Fault::field(
                "format",
                format!(
                    "width mismatch: {format} is {} bits, the slice is {width}",
                    format.width
                ),
            ));
        }
        Ok(Primitive::Slice(Slice {
            lo: self.lo,
            format,
        }))
    }
}

impl Slice {
    /// The slice's code.
    #[inline]
    pub fn eval(&self, a: u64) -> u64 {
        (a >> self.lo) & self.format.mask()
    }
}

impl Component for Slice {
    fn format(&self) -> Format {
        self.format
    }

    fn output_port(&self) -> &'static str {
        "y"
    }

    fn eval(&self, ins: Ins) -> (u64, FitOutcome) {
        (self.eval(ins.get(0)), FitOutcome::Exact)
    }

    fn misfit(&self) -> Option<Misfit> {
        None
    }

    fn range(&self, inputs: &[Interval]) -> (bool, Interval) {
        let a = inputs[0];
        let top = self.lo + self.format.width; // one past the highest bit taken
        let exact = !self.format.signed && a.lo >= 0 && a.hi < 1i128 << top;
        if exact {
            (
                false,
                Interval {
                    lo: a.lo >> self.lo,
                    hi: a.hi >> self.lo,
                },
            )
        } else {
            (false, Interval::of(self.format))
        }
    }

    fn cost(&self, _ins: &[cost::Operand]) -> cost::Cost {
        cost::Cost::wiring("slice: wiring")
    }

    fn summary(&self, inputs: &[Format]) -> String {
        let f = |i: usize| inputs[i].to_string();
        format!(
            "{}[{}:{}] -> {}",
            f(0),
            self.lo + self.format.width - 1,
            self.lo,
            self.format
        )
    }

    fn verilog_comment(&self, _ins: &[(String, Format)]) -> String {
        format!(
            "Slice bits {}..{} as {}",
            self.lo + self.format.width - 1,
            self.lo,
            self.format
        )
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], _name: &str) {
        let bits = hdl.bits(&ins[0].0, self.lo + self.format.width - 1, self.lo);
        hdl.assign(y, &bits);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    fn desc(hi: u32, lo: u32, format: Option<&str>) -> SliceDesc {
        SliceDesc {
            name: "s".into(),
            a: "a".into(),
            hi,
            lo,
            format: format.map(fmt),
        }
    }

    #[test]
    fn takes_bits() {
        let s = build(&desc(14, 6, None), &["u1.15"]);
        assert_eq!(s.format(), fmt("u9.0"));
        assert_eq!(eval(&s, &[0b1011_1111_1100_0000]).0, 0b011111111);
        let top = build(&desc(63, 63, None), &["s64.0"]);
        assert_eq!(eval(&top, &[u64::MAX]).0, 1);
        let signed = build(&desc(3, 0, Some("s1.3")), &["u8.0"]);
        assert_eq!(signed.format(), fmt("s1.3"));
    }

    #[test]
    fn rejects_bits_that_do_not_exist() {
        assert_eq!(
            try_build(&desc(16, 0, None), &["u1.15"]).unwrap_err().field,
            Some("hi")
        );
        assert_eq!(
            try_build(&desc(2, 3, None), &["u1.15"]).unwrap_err().field,
            Some("lo")
        );
        assert!(try_build(&desc(3, 0, Some("u2.0")), &["u8.0"])
            .unwrap_err()
            .message
            .contains("width mismatch"));
    }
}
