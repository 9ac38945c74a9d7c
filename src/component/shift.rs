//! Shifter: multiplies by 2^k or 2^−k, with k a constant (`by`) or an unsigned input
//! (`amount`, a barrel shifter). The result goes into the output format like any arithmetic
//! result; the defaults, `Truncate` and `Wrap`, are what plain shifted wires do.

use super::{expect_intermediate, expect_uint, Describe, Env, Fault, Ins, Primitive, Source};
use crate::format::{Fit, Format, Overflow, Round};
use serde::Deserialize;

/// Shift direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
pub enum Dir {
    /// Towards the MSB: multiply by 2^k.
    Left,
    /// Towards the LSB: multiply by 2^−k (arithmetic for signed inputs).
    Right,
}

fn truncate() -> Round {
    Round::Truncate
}

fn wrap() -> Overflow {
    Overflow::Wrap
}

/// `Shift(name, a, dir, by | amount, format, round, overflow)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShiftDesc {
    /// Component name.
    pub name: String,
    /// The value shifted.
    pub a: String,
    /// Direction.
    pub dir: Dir,
    /// A constant shift amount.
    #[serde(default)]
    pub by: Option<u32>,
    /// A variable shift amount (an unsigned integer signal).
    #[serde(default)]
    pub amount: Option<String>,
    /// Output format; `a`'s format when left out.
    #[serde(default)]
    pub format: Option<Format>,
    /// How bits below the output's LSB are dropped (default `Truncate`).
    #[serde(default = "truncate")]
    pub round: Round,
    /// What happens when the result does not fit (default `Wrap`).
    #[serde(default = "wrap")]
    pub overflow: Overflow,
}

/// An elaborated shifter.
#[derive(Clone, Debug, PartialEq)]
pub struct Shift {
    /// Input format.
    pub a: Format,
    /// Output format.
    pub out: Format,
    /// Direction.
    pub dir: Dir,
    /// The constant amount, or `None` when the amount is the second input.
    pub by: Option<u32>,
    /// Rounding.
    pub round: Round,
    /// Overflow handling.
    pub overflow: Overflow,
}

impl Describe for ShiftDesc {
    fn name(&self) -> &str {
        &self.name
    }

    fn sources(&self) -> Vec<Source<'_>> {
        let mut s = vec![Source::field("a", &self.a)];
        if let Some(amount) = &self.amount {
            s.push(Source::field("amount", amount));
        }
        s
    }

    fn declared_format(&self) -> Option<Format> {
        self.format
    }

    fn elaborate(&self, inputs: &[Format], _: &Env) -> Result<Primitive, Fault> {
        let a = inputs[0];
        let out = self.format.unwrap_or(a);
        let max_amount: u64 = match (self.by, &self.amount) {
            (Some(by), None) => by as u64,
            (None, Some(_)) => {
                let sources = self.sources();
                expect_uint(&sources[1], inputs[1])?;
                if inputs[1].width >= 32 {
                    return Err(Fault::port(
                        &sources[1],
                        "a shift amount wider than 31 bits is not supported",
                    ));
                }
                (1u64 << inputs[1].width) - 1
            }
            _ => {
                return Err(Fault::field(
                    "by",
                    "give exactly one of `by` (a constant) and `amount` (a signal)",
                ))
            }
        };
        if self.dir == Dir::Left {
            let bits = a.width as i64 + max_amount as i64 + (out.frac - a.frac).max(0) as i64;
            expect_intermediate(bits, "left shift").map_err(|f| Fault {
                field: Some(if self.by.is_some() { "by" } else { "amount" }),
                ..f
            })?;
        }
        Ok(Primitive::Shift(Shift {
            a,
            out,
            dir: self.dir,
            by: self.by,
            round: self.round,
            overflow: self.overflow,
        }))
    }
}

impl Shift {
    /// The shifted value's code and how it fitted.
    #[inline]
    pub fn eval(&self, ins: Ins) -> (u64, Fit) {
        // Past 192 places every bit of any format is gone; clamping keeps the arithmetic in range.
        let amount = self.by.map_or_else(|| ins.get(1), u64::from).min(192) as i32;
        let int = self.a.int_of(ins.get(0));
        // Shifting moves the binary point: a·2^k has a's bits with k fewer fraction bits.
        let frac = match self.dir {
            Dir::Left => self.a.frac - amount,
            Dir::Right => self.a.frac + amount,
        };
        self.out.requantize(int, frac, self.round, self.overflow)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    fn shift(dir: Dir, by: Option<u32>, amount: bool, ins: &[&str], out: Option<&str>) -> Primitive {
        let desc = ShiftDesc {
            name: "sh".into(),
            a: "a".into(),
            dir,
            by,
            amount: amount.then(|| "k".to_string()),
            format: out.map(fmt),
            round: Round::Truncate,
            overflow: Overflow::Wrap,
        };
        build(&desc, ins)
    }

    #[test]
    fn constant_shifts_keep_the_format() {
        let r = shift(Dir::Right, Some(2), false, &["s4.12"], None);
        // −1.0 >> 2 = −0.25 (arithmetic)
        assert_eq!(eval(&r, &[0xF000]).0, 0xFC00);
        // smallest negative step floors: −1 LSB >> 1 stays −1 LSB
        let r1 = shift(Dir::Right, Some(1), false, &["s4.12"], None);
        assert_eq!(eval(&r1, &[0xFFFF]).0, 0xFFFF);
        let l = shift(Dir::Left, Some(1), false, &["u4.0"], None);
        assert_eq!(eval(&l, &[9]), (2, Fit::Wrapped));
    }

    #[test]
    fn variable_amounts() {
        let r = shift(Dir::Right, None, true, &["u1.15", "u3.0"], None);
        assert_eq!(eval(&r, &[0x8000, 3]).0, 0x1000);
        assert_eq!(eval(&r, &[0x8000, 7]).0, 0x0100);
        let into_wider = shift(Dir::Right, None, true, &["u1.7", "u2.0"], Some("u1.15"));
        assert_eq!(eval(&into_wider, &[0x81, 1]).0, 0x8100 >> 1);
    }

    #[test]
    fn exactly_one_amount() {
        let desc = ShiftDesc {
            name: "sh".into(),
            a: "a".into(),
            dir: Dir::Left,
            by: Some(1),
            amount: Some("k".into()),
            format: None,
            round: Round::Truncate,
            overflow: Overflow::Wrap,
        };
        assert!(try_build(&desc, &["u4.0", "u2.0"])
            .unwrap_err()
            .message
            .contains("exactly one"));
        let huge = ShiftDesc {
            amount: None,
            by: Some(100),
            ..desc.clone()
        };
        assert!(try_build(&huge, &["u40.0"])
            .unwrap_err()
            .message
            .contains("126"));
        let far_right = ShiftDesc {
            amount: None,
            by: Some(u32::MAX),
            dir: Dir::Right,
            ..desc
        };
        let far_right = build(&far_right, &["s8.0"]);
        assert_eq!(
            eval(&far_right, &[0x80]).0,
            0xFF,
            "−128 shifted away floors to −1"
        );
        assert_eq!(eval(&far_right, &[0x7F]).0, 0);
    }
}
