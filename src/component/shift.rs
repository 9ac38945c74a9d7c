//! Shifter: multiplies by 2^k or 2^−k, with k a constant (`by`) or an unsigned input
//! (`amount`, a barrel shifter). The result goes into the output format like any arithmetic
//! result; the defaults, `Truncate` and `Wrap`, are what plain shifted wires do.

use super::{
    expect_intermediate, expect_uint, Component, Describe, Env, Fault, Ins, Misfit, Primitive,
    Source,
};
use crate::cost;
use crate::format::{FitOutcome, Format, Overflow, Round};
use crate::hdl::{self, Writer};
use crate::range::{self, Interval};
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
    fn adjustable_format(&mut self) -> Option<&mut Format> {
        self.format.as_mut()
    }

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
    pub fn eval(&self, ins: Ins) -> (u64, FitOutcome) {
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

impl Component for Shift {
    fn format(&self) -> Format {
        self.out
    }

    fn output_port(&self) -> &'static str {
        "y"
    }

    fn eval(&self, ins: Ins) -> (u64, FitOutcome) {
        self.eval(ins)
    }

    fn misfit(&self) -> Option<Misfit> {
        Some(Misfit::of(self.overflow))
    }

    fn range(&self, inputs: &[Interval]) -> (bool, Interval) {
        match self.by {
            Some(by) => {
                let by = by.min(192);
                let from = match self.dir {
                    Dir::Left => self.a.frac - by as i32,
                    Dir::Right => self.a.frac + by as i32,
                };
                range::into_format(
                    inputs[0].rescale(from, self.out.frac, self.round),
                    self.out,
                    self.overflow,
                )
            }
            None => (true, Interval::of(self.out)),
        }
    }

    fn cost(&self, ins: &[cost::Operand]) -> cost::Cost {
        let format = |i: usize| ins[i].format;
        let (lo, hi) = ins[0].int_range();
        match self.by {
            Some(by) => {
                let frac = match self.dir {
                    Dir::Left => self.a.frac - by as i32,
                    Dir::Right => self.a.frac + by as i32,
                };
                let rq = cost::Requantize::new(
                    cost::signed_width(self.a),
                    frac,
                    (lo, hi),
                    self.out,
                    self.round,
                    self.overflow,
                );
                cost::Cost::wiring(&format!("shift by {by}: wiring")).then(rq.cost(false))
            }
            None => {
                let k = format(1).width;
                let max_amount = (1i128 << k) - 1;
                let (barrel_width, rq) = match self.dir {
                    Dir::Left => {
                        let w = cost::signed_width(self.a) + max_amount as u32;
                        let range = (lo.min(lo << max_amount), hi.max(hi << max_amount));
                        (
                            w,
                            cost::Requantize::new(
                                w,
                                self.a.frac,
                                range,
                                self.out,
                                self.round,
                                self.overflow,
                            ),
                        )
                    }
                    Dir::Right => {
                        let l = (self.out.frac - self.a.frac).max(0);
                        let w = cost::signed_width(self.a) + l as u32;
                        let range = (lo.min(0) << l, hi.max(0) << l);
                        (
                            w,
                            cost::Requantize::new(
                                w,
                                self.a.frac + l,
                                range,
                                self.out,
                                self.round,
                                self.overflow,
                            ),
                        )
                    }
                };
                let live = barrel_width.min(rq.top + 1);
                cost::Cost::new(
                    cost::gate::SHIFT_CELL * (live * k) as f64,
                    k + 1,
                    format!("barrel shifter, {live} bits × {k} stages × 2.9"),
                )
                .then(rq.cost(false))
            }
        }
    }

    fn summary(&self, inputs: &[Format]) -> String {
        let f = |i: usize| inputs[i].to_string();
        let dir = match self.dir {
            crate::component::shift::Dir::Left => "<<",
            crate::component::shift::Dir::Right => ">>",
        };
        let by = self.by.map_or_else(|| f(1), |k| k.to_string());
        format!("{} {dir} {by} -> {}", self.a, self.out)
    }

    fn verilog_comment(&self, ins: &[(String, Format)]) -> String {
        format!(
            "Shift {} {:?} by {} -> {}, {:?}, {:?}",
            self.a,
            self.dir,
            self.by.map_or_else(|| ins[1].0.clone(), |k| k.to_string()),
            self.out,
            self.round,
            self.overflow
        )
    }

    fn verilog(&self, hdl: &mut Writer, y: &str, ins: &[(String, Format)], _name: &str) {
        let a = &ins[0].0;
        let limit = hdl::Limit::of(self.overflow, self.out);
        match (self.by, self.dir) {
            (Some(by), dir) => {
                let src = hdl.int_vector(y, a, self.a);
                let frac = match dir {
                    Dir::Left => self.a.frac - by as i32,
                    Dir::Right => self.a.frac + by as i32,
                };
                hdl.requantize(y, &src, frac, self.out, self.round, limit);
            }
            (None, Dir::Left) => {
                let amount = ins[1].0.clone();
                let max_amount = (1u32 << ins[1].1.width) - 1;
                let w = hdl::signed_width(self.a) + max_amount;
                let t = hdl.helper(y, "shifted", w, false);
                let int = hdl.int_of(a, self.a, w);
                let amount = hdl.all(&amount);
                hdl.assign(&t, &format!("{int} << {amount}"));
                hdl.requantize(y, &t, self.a.frac, self.out, self.round, limit);
            }
            (None, Dir::Right) => {
                // Left-align so that no amount needs a left shift: x = a·2^l has at least the
                // output's fraction bits; then y = round(x / 2^(amount + k)), k ≥ 0.
                let amount = ins[1].0.clone();
                let l = (self.out.frac - self.a.frac).max(0) as u32;
                let k = (self.a.frac + l as i32 - self.out.frac) as u32;
                match self.round {
                    Round::Truncate => {
                        let w = hdl::signed_width(self.a) + l;
                        let x = hdl.helper(y, "aligned", w, true);
                        let aligned = hdl.aligned(a, self.a, l, w);
                        hdl.assign(&x, &aligned);
                        let t = hdl.helper(y, "shifted", w, false);
                        let amount = hdl.all(&amount);
                        let x = hdl.all(&x);
                        hdl.assign(&t, &format!("{x} >>> {amount}"));
                        hdl.requantize(
                            y,
                            &t,
                            self.a.frac + l as i32,
                            self.out,
                            Round::Truncate,
                            limit,
                        );
                    }
                    Round::HalfUp => {
                        // round(x / 2^s) = floor((floor(2x / 2^s) + 1) / 2), and the floor of
                        // 2x / 2^s can be taken in two steps: k bits, then `amount` bits.
                        let w2 = (hdl::signed_width(self.a) + l + 1).max(k + 2);
                        let x2 = hdl.helper(y, "aligned", w2, false);
                        let aligned = hdl.aligned(a, self.a, l + 1, w2);
                        hdl.assign(&x2, &aligned);
                        let ws = w2 - k;
                        let xs = hdl.helper(y, "floor", ws, true);
                        let kept = hdl.bits(&x2, w2 - 1, k);
                        hdl.assign(&xs, &kept);
                        let t = hdl.helper(y, "shifted", ws, false);
                        let amount = hdl.all(&amount);
                        let xs = hdl.all(&xs);
                        hdl.assign(&t, &format!("{xs} >>> {amount}"));
                        let u = hdl.helper(y, "round", ws + 1, false);
                        let ext = hdl.sign_extend(&t, ws + 1);
                        hdl.assign(&u, &format!("{ext} + {}", hdl::lit(ws + 1, 1)));
                        hdl.requantize(y, &u, self.out.frac + 1, self.out, Round::Truncate, limit);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::testing::*;

    fn shift(
        dir: Dir,
        by: Option<u32>,
        amount: bool,
        ins: &[&str],
        out: Option<&str>,
    ) -> Primitive {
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
        assert_eq!(eval(&l, &[9]), (2, FitOutcome::Wrapped));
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
