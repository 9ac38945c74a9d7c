//! Fixed-point formats and the arithmetic every component shares.
//!
//! A signal's value is held as a raw code: its bit pattern in the low `width` bits of a `u64`,
//! the bits above `width` zero. The format says how to read the code: unsigned or two's
//! complement, and how many of its bits lie right of the binary point (`frac`). The real value
//! is `code · 2^-frac`.
//!
//! Formats are written `u<I>.<F>` or `s<I>.<F>`: `I` integer bits (for `s`, counting the sign
//! bit) and `F` fraction bits, width `I + F`. `I` may be negative when every value is below
//! `2^I` in magnitude: `s-4.16` is 12 bits holding values in [−2^−5, 2^−5).

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// Widest signal glint holds.
pub const MAX_WIDTH: u32 = 64;
/// Largest fraction-bit count (and its negation the smallest).
pub const MAX_FRAC: i32 = 64;

/// A fixed-point format: signedness, width in bits and fraction bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Format {
    /// Two's complement when true, unsigned otherwise.
    pub signed: bool,
    /// Number of bits, 1..=64.
    pub width: u32,
    /// Bits right of the binary point; may exceed `width` or be negative.
    pub frac: i32,
}

/// How a result loses the bits below its format's LSB.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Round {
    /// Drop the bits (two's complement: rounds toward −∞).
    Truncate,
    /// Add half an LSB, then drop the bits (ties round toward +∞).
    HalfUp,
}

/// What a result does when it does not fit its format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Overflow {
    /// Keep the low `width` bits.
    Wrap,
    /// Clamp to the nearest representable value.
    Saturate,
}

/// How a value was limited to a format's code space: not at all, clamped, wrapped, or (a read
/// past the end) replaced by 0.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
pub enum Limited {
    /// It was a code of the format: nothing was limited.
    #[default]
    Exact,
    /// It was clamped to the format's range.
    Saturated,
    /// Its high bits were dropped.
    Wrapped,
    /// A select or address past the last entry read 0.
    Unmapped,
}

impl Format {
    /// A format, checked against glint's limits.
    pub fn new(signed: bool, width: u32, frac: i32) -> Result<Format, String> {
        if width == 0 || width > MAX_WIDTH {
            return Err(format!("width {width} is outside 1..={MAX_WIDTH} bits"));
        }
        if frac.abs() > MAX_FRAC {
            return Err(format!(
                "{frac} fraction bits is outside -{MAX_FRAC}..={MAX_FRAC}"
            ));
        }
        Ok(Format {
            signed,
            width,
            frac,
        })
    }

    /// An unsigned integer format of `width` bits.
    pub fn uint(width: u32) -> Format {
        Format {
            signed: false,
            width,
            frac: 0,
        }
    }

    /// The one-bit flag format `u1.0`.
    pub const BIT: Format = Format {
        signed: false,
        width: 1,
        frac: 0,
    };

    /// Integer bits `I` of the `u<I>.<F>` notation.
    pub fn int_bits(self) -> i32 {
        self.width as i32 - self.frac
    }

    /// Mask of the code's `width` low bits.
    pub fn mask(self) -> u64 {
        if self.width == 64 {
            u64::MAX
        } else {
            (1u64 << self.width) - 1
        }
    }

    /// Smallest integer the code can hold.
    pub fn min_int(self) -> i128 {
        if self.signed {
            -(1i128 << (self.width - 1))
        } else {
            0
        }
    }

    /// Largest integer the code can hold.
    pub fn max_int(self) -> i128 {
        if self.signed {
            (1i128 << (self.width - 1)) - 1
        } else {
            (1i128 << self.width) - 1
        }
    }

    /// The integer a code stands for (sign-extended when signed).
    #[inline]
    pub fn int_of(self, code: u64) -> i128 {
        if self.signed {
            let shift = 64 - self.width;
            (((code << shift) as i64) >> shift) as i128
        } else {
            code as i128
        }
    }

    /// The code of an integer already known to be in range.
    #[inline]
    pub fn code_of(self, int: i128) -> u64 {
        (int as u64) & self.mask()
    }

    /// Limits an integer (in this format's scale) to the code space.
    #[inline]
    pub fn limit(self, int: i128, overflow: Overflow) -> (u64, Limited) {
        if int < self.min_int() || int > self.max_int() {
            match overflow {
                Overflow::Saturate => {
                    let clamped = int.clamp(self.min_int(), self.max_int());
                    (self.code_of(clamped), Limited::Saturated)
                }
                Overflow::Wrap => (self.code_of(int), Limited::Wrapped),
            }
        } else {
            (self.code_of(int), Limited::Exact)
        }
    }

    /// Re-scales an integer with `from_frac` fraction bits into this format.
    #[inline]
    pub fn requantize(
        self,
        int: i128,
        from_frac: i32,
        round: Round,
        overflow: Overflow,
    ) -> (u64, Limited) {
        self.limit(rescale(int, from_frac, self.frac, round), overflow)
    }

    /// Smallest real value.
    pub fn min_real(self) -> f64 {
        self.min_int() as f64 * pow2(-self.frac)
    }

    /// Largest real value.
    pub fn max_real(self) -> f64 {
        self.max_int() as f64 * pow2(-self.frac)
    }

    /// Value of one LSB.
    pub fn lsb(self) -> f64 {
        pow2(-self.frac)
    }

    /// The real value of a code (nearest `f64` when the code has more than 53 significant bits).
    #[inline]
    pub fn real_of(self, code: u64) -> f64 {
        // The integer fits 64 bits: converted from `i64`/`u64`, it rounds as from `i128`.
        let int = if self.signed {
            let shift = 64 - self.width;
            (((code << shift) as i64) >> shift) as f64
        } else if self.width < 64 {
            // Below 2^63: the same value, in one instruction.
            (code as i64) as f64
        } else {
            code as f64
        };
        int * pow2(-self.frac)
    }

    /// The code nearest to a real value (ties round up). Out of range is an error unless
    /// `saturate`, which clamps; NaN is always an error.
    pub fn code_of_real(self, value: f64, saturate: bool) -> Result<u64, RealError> {
        if value.is_nan() {
            return Err(RealError::NotANumber);
        }
        // `as` saturates: ±∞ and values beyond i128 land outside every format's range.
        let int = round_half_up_int(value * pow2(self.frac));
        self.code_in_range(int, saturate)
    }

    /// The code nearest to a decimal number written out, e.g. `0.99993896484375`, read exactly
    /// (to 2^−64) with the `fixed` crate rather than through an `f64`, which keeps only 53
    /// significant bits. `None` when the text is not a finite number `fixed` reads (`inf`,
    /// `NaN`) or is beyond ±2^63: read those with [`Format::code_of_real`].
    pub fn code_of_decimal(self, text: &str, saturate: bool) -> Option<Result<u64, RealError>> {
        let exact: fixed::types::I64F64 = text.trim().parse().ok()?;
        let int = rescale(exact.to_bits(), 64, self.frac, Round::HalfUp);
        Some(self.code_in_range(int, saturate))
    }

    fn code_in_range(self, int: i128, saturate: bool) -> Result<u64, RealError> {
        if int < self.min_int() || int > self.max_int() {
            if !saturate {
                return Err(RealError::OutOfRange {
                    min: self.min_real(),
                    max: self.max_real(),
                });
            }
            return Ok(self.code_of(int.clamp(self.min_int(), self.max_int())));
        }
        Ok(self.code_of(int))
    }

    /// The exact decimal value of a code: a dyadic rational always ends, so nothing is rounded.
    pub fn decimal_of(self, code: u64) -> String {
        let mut text = Vec::new();
        self.write_decimal(code, &mut text);
        String::from_utf8(text).expect("ASCII digits")
    }

    /// Appends [`Format::decimal_of`]'s text to `out`, without allocating.
    pub fn write_decimal(self, code: u64, out: &mut Vec<u8>) {
        exact_decimal(self.int_of(code), self.frac, out)
    }
}

/// Why a real value has no code.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RealError {
    /// The value is NaN.
    NotANumber,
    /// The value lies outside the format's range.
    OutOfRange {
        /// Smallest representable value.
        min: f64,
        /// Largest representable value.
        max: f64,
    },
}

impl fmt::Display for RealError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RealError::NotANumber => write!(f, "is not a number"),
            RealError::OutOfRange { min, max } => {
                write!(f, "is outside the format's range [{min}, {max}]")
            }
        }
    }
}

/// `2^e` as an `f64`, exact for every exponent glint uses.
#[inline]
pub fn pow2(e: i32) -> f64 {
    if (-1022..=1023).contains(&e) {
        // A normal power of two: its exponent bits, the value `f64::powi(2.0, e)` computes.
        f64::from_bits(((e + 1023) as u64) << 52)
    } else {
        // `powi`'s squarings, written out so that the compiler does not call it for every
        // exponent: 2^|e| (∞ beyond 2^1023), then its reciprocal for a negative `e`.
        let (mut base, mut n, mut power) = (2.0f64, e.unsigned_abs(), 1.0f64);
        loop {
            if n & 1 == 1 {
                power *= base;
            }
            n >>= 1;
            if n == 0 {
                break;
            }
            base *= base;
        }
        if e < 0 {
            1.0 / power
        } else {
            power
        }
    }
}

/// Nearest integer, ties toward +∞, without the rounding error of `floor(x + 0.5)`.
pub fn round_half_up(x: f64) -> f64 {
    let floor = x.floor();
    if x - floor >= 0.5 {
        floor + 1.0
    } else {
        floor
    }
}

/// `round_half_up(x) as i128`, through 64-bit integers where `x` is well inside their range.
#[inline]
pub(crate) fn round_half_up_int(x: f64) -> i128 {
    const LIMIT: f64 = (1u64 << 52) as f64;
    if x.abs() < LIMIT {
        // `x as i64` truncates toward zero: one below it is the floor of a negative fraction.
        let trunc = x as i64;
        let floor = trunc - (trunc as f64 > x) as i64;
        (floor + (x - floor as f64 >= 0.5) as i64) as i128
    } else {
        round_half_up(x) as i128
    }
}

/// Moves an integer from `from_frac` to `to_frac` fraction bits, rounding as asked.
#[inline]
pub fn rescale(int: i128, from_frac: i32, to_frac: i32, round: Round) -> i128 {
    let shift = from_frac - to_frac;
    if shift > 0 {
        let shift = shift.min(127) as u32;
        match round {
            Round::Truncate => int >> shift,
            Round::HalfUp => (int + (1i128 << (shift - 1))) >> shift,
        }
    } else {
        int << (-shift) as u32
    }
}

fn exact_decimal(int: i128, frac: i32, text: &mut Vec<u8>) {
    let mut digits = itoa::Buffer::new();
    if frac <= 0 {
        text.extend_from_slice(digits.format(int << (-frac) as u32).as_bytes());
        return;
    }
    let negative = int < 0;
    let magnitude = int.unsigned_abs();
    let frac = frac as u32;
    let whole = if frac >= 128 { 0 } else { magnitude >> frac };
    let mask = if frac >= 128 {
        u128::MAX
    } else {
        (1u128 << frac) - 1
    };
    let rest = magnitude & mask;
    if negative && magnitude != 0 {
        text.push(b'-');
    }
    match u64::try_from(whole) {
        Ok(whole) => text.extend_from_slice(digits.format(whole).as_bytes()),
        Err(_) => text.extend_from_slice(digits.format(whole).as_bytes()),
    }
    if rest != 0 {
        text.push(b'.');
        fraction_digits(rest, frac, text);
    }
}

/// `5^k` for every `k` whose `10^k` fits a `u128`.
const POW5: [u128; 39] = {
    let mut p = [1u128; 39];
    let mut k = 1;
    while k < 39 {
        p[k] = p[k - 1] * 5;
        k += 1;
    }
    p
};

/// Appends the decimal digits of `rest / 2^frac` (`0 < rest < 2^frac`) after the point, up to
/// the last non-zero one: `rest · 5^frac` written on `frac` digits, for `frac` up to 38.
fn fraction_digits(rest: u128, frac: u32, text: &mut Vec<u8>) {
    let mut buffer = itoa::Buffer::new();
    let digits = if frac <= 19 {
        // rest·5^frac < 10^frac ≤ 10^19 < 2^64.
        buffer.format(rest as u64 * POW5[frac as usize] as u64)
    } else if frac <= 38 {
        buffer.format(rest * POW5[frac as usize])
    } else {
        return long_fraction_digits(rest, frac, text);
    };
    let at = text.len();
    text.resize(at + frac as usize - digits.len(), b'0');
    // Up to the last non-zero digit (there is one: rest ≠ 0).
    let digits = digits.as_bytes();
    let end = digits.iter().rposition(|&d| d != b'0').map_or(0, |i| i + 1);
    text.extend_from_slice(&digits[..end]);
}

/// [`fraction_digits`] one digit at a time, for any `frac` (`rest · 10` fits a `u128` since
/// `rest < 2^frac ≤ 2^64`).
fn long_fraction_digits(mut rest: u128, frac: u32, text: &mut Vec<u8>) {
    let mask = if frac >= 128 {
        u128::MAX
    } else {
        (1u128 << frac) - 1
    };
    while rest != 0 {
        rest *= 10;
        text.push(b'0' + (rest >> frac) as u8);
        rest &= mask;
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sign = if self.signed { 's' } else { 'u' };
        write!(f, "{sign}{}.{}", self.int_bits(), self.frac)
    }
}

impl FromStr for Format {
    type Err = String;

    fn from_str(text: &str) -> Result<Format, String> {
        let bad = || {
            format!("`{text}` is not a format; write u<int>.<frac> or s<int>.<frac>, e.g. u1.15 or s4.12")
        };
        let signed = match text.chars().next() {
            Some('u') => false,
            Some('s') => true,
            _ => return Err(bad()),
        };
        let (int, frac) = text[1..].split_once('.').ok_or_else(bad)?;
        let int: i64 = int.parse().map_err(|_| bad())?;
        let frac: i64 = frac.parse().map_err(|_| bad())?;
        let width = int + frac;
        if width < 1 || width > MAX_WIDTH as i64 {
            return Err(format!(
                "format `{text}` is {width} bits wide; widths must be 1..={MAX_WIDTH}"
            ));
        }
        let frac = i32::try_from(frac).map_err(|_| bad())?;
        Format::new(signed, width as u32, frac).map_err(|e| format!("format `{text}`: {e}"))
    }
}

impl Serialize for Format {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Format {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Format, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(text: &str) -> Format {
        text.parse().unwrap()
    }

    #[test]
    fn parses_and_prints_formats() {
        assert_eq!(
            f("u1.15"),
            Format {
                signed: false,
                width: 16,
                frac: 15
            }
        );
        assert_eq!(
            f("s4.12"),
            Format {
                signed: true,
                width: 16,
                frac: 12
            }
        );
        assert_eq!(
            f("s-4.16"),
            Format {
                signed: true,
                width: 12,
                frac: 16
            }
        );
        assert_eq!(f("u10.0").to_string(), "u10.0");
        assert_eq!(f("s-4.16").to_string(), "s-4.16");
        assert!("u65.0".parse::<Format>().unwrap_err().contains("65 bits"));
        assert!("u0.0".parse::<Format>().is_err());
        assert!("x1.2".parse::<Format>().is_err());
        assert!("u1".parse::<Format>().is_err());
        assert!("u-2147483648.2147483647".parse::<Format>().is_err());
        assert!("s9999999999.-9999999990".parse::<Format>().is_err());
        assert!("u-60.65"
            .parse::<Format>()
            .unwrap_err()
            .contains("fraction bits"));
    }

    #[test]
    fn ranges_of_signed_and_unsigned() {
        assert_eq!(
            (f("s4.12").min_int(), f("s4.12").max_int()),
            (-32768, 32767)
        );
        assert_eq!(f("s4.12").min_real(), -8.0);
        assert_eq!(f("u1.15").max_real(), 2.0 - 1.0 / 32768.0);
        assert_eq!(f("u64.0").max_int(), u64::MAX as i128);
        assert_eq!(f("s64.0").min_int(), i64::MIN as i128);
    }

    #[test]
    fn sign_extension_of_codes() {
        let s = f("s4.12");
        assert_eq!(s.int_of(0xFFFF), -1);
        assert_eq!(s.int_of(0x8000), -32768);
        assert_eq!(s.code_of(-1), 0xFFFF);
        assert_eq!(f("s64.0").int_of(u64::MAX), -1);
        assert_eq!(f("u64.0").int_of(u64::MAX), u64::MAX as i128);
    }

    #[test]
    fn real_to_code_rounds_to_nearest_ties_up() {
        let u = f("u0.4");
        assert_eq!(u.code_of_real(0.5, false), Ok(8));
        assert_eq!(u.code_of_real(0.5 + 1.0 / 32.0, false), Ok(9)); // tie → up
        assert_eq!(u.code_of_real(0.5 + 1.0 / 33.0, false), Ok(8));
        let s = f("s1.3");
        assert_eq!(s.code_of_real(-1.0 / 16.0, false), Ok(0)); // tie −0.5 LSB → 0
        assert_eq!(s.code_of_real(-0.1875, false), Ok(s.code_of(-1))); // −1.5 LSB → −1
    }

    #[test]
    fn real_out_of_range_is_an_error_unless_saturating() {
        let u = f("u1.15");
        assert!(matches!(
            u.code_of_real(2.0, false),
            Err(RealError::OutOfRange { .. })
        ));
        assert_eq!(u.code_of_real(2.0, true), Ok(0xFFFF));
        assert_eq!(u.code_of_real(-0.1, true), Ok(0));
        assert_eq!(u.code_of_real(f64::NAN, true), Err(RealError::NotANumber));
        assert_eq!(u.code_of_real(f64::INFINITY, true), Ok(0xFFFF));
        assert!(u.code_of_real(f64::NEG_INFINITY, false).is_err());
    }

    #[test]
    fn requantize_rounds_and_overflows() {
        let out = f("s2.2");
        // 0.625 = 10/16 at 4 fraction bits → 2.5 LSBs of 2 fraction bits.
        assert_eq!(
            out.requantize(10, 4, Round::Truncate, Overflow::Wrap),
            (2, Limited::Exact)
        );
        assert_eq!(
            out.requantize(10, 4, Round::HalfUp, Overflow::Wrap),
            (3, Limited::Exact)
        );
        // −0.625 → −2.5 LSBs: truncate floors to −3, half-up gives −2.
        assert_eq!(
            out.requantize(-10, 4, Round::Truncate, Overflow::Wrap).0,
            out.code_of(-3)
        );
        assert_eq!(
            out.requantize(-10, 4, Round::HalfUp, Overflow::Wrap).0,
            out.code_of(-2)
        );
        // 2.0 does not fit s2.2 (max 1.75).
        assert_eq!(
            out.requantize(8, 2, Round::Truncate, Overflow::Saturate),
            (7, Limited::Saturated)
        );
        assert_eq!(
            out.requantize(8, 2, Round::Truncate, Overflow::Wrap),
            (8, Limited::Wrapped)
        );
        assert_eq!(out.int_of(8), -8);
        assert_eq!(
            out.requantize(-9, 2, Round::Truncate, Overflow::Saturate),
            (8, Limited::Saturated)
        );
        // Moving to more fraction bits shifts left.
        assert_eq!(
            f("s4.8").requantize(3, 2, Round::Truncate, Overflow::Wrap),
            (192, Limited::Exact)
        );
    }

    #[test]
    fn wide_formats_read_decimals_exactly() {
        // 2^39 + 3·2^-24 needs 64 significant bits: an f64 rounds the 3 LSBs away.
        let wide = f("u40.24");
        let text = "549755813888.000000178813934326171875";
        assert_eq!(
            wide.code_of_decimal(text, false),
            Some(Ok((1u64 << 63) | 3))
        );
        assert_eq!(
            wide.code_of_real(text.parse().unwrap(), false),
            Ok(1u64 << 63)
        );
        assert_eq!(
            f("u0.4").code_of_decimal("0.53125", false),
            Some(Ok(9)),
            "ties up"
        );
        assert_eq!(f("s1.3").code_of_decimal("-0.0625", false), Some(Ok(0)));
        assert!(matches!(
            f("u0.4").code_of_decimal("1.0", false),
            Some(Err(RealError::OutOfRange { .. }))
        ));
        assert_eq!(f("u0.4").code_of_decimal("1.0", true), Some(Ok(15)));
        assert_eq!(f("u0.4").code_of_decimal("1e-3", false), Some(Ok(0)));
        assert_eq!(f("u0.4").code_of_decimal("inf", false), None);
        assert!(
            f("u64.0").code_of_real(1.9e19, false).is_err(),
            "beyond 2^64 − 1"
        );
        assert_eq!(f("u64.0").code_of_real(1.9e19, true), Ok(u64::MAX));
    }

    #[test]
    fn fast_paths_give_the_values_of_the_general_ones() {
        for e in (-1100..=1100).chain([-5000, 5000]) {
            assert_eq!(pow2(e).to_bits(), f64::powi(2.0, e).to_bits(), "2^{e}");
        }
        // A 64-bit xorshift: this module is below the stimulus generators.
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..200_000 {
            let signed = next() & 1 == 1;
            let width = 1 + (next() % 64) as u32;
            let frac = (next() % 129) as i32 - 64;
            let format = Format::new(signed, width, frac).unwrap();
            let code = next() & format.mask();
            let want = format.int_of(code) as f64 * f64::powi(2.0, -frac);
            assert_eq!(
                format.real_of(code).to_bits(),
                want.to_bits(),
                "{format} {code}"
            );
            // Reals near codes, halfway between them and anywhere, of either sign.
            let scale = f64::powi(2.0, frac);
            let x = match next() % 4 {
                0 => format.real_of(code),
                1 => (format.int_of(code) as f64 + 0.5) / scale,
                2 => -(format.int_of(code) as f64 + 0.5) / scale,
                _ => f64::from_bits(next()),
            };
            if x.is_nan() {
                continue;
            }
            let want = format.code_in_range(round_half_up(x * scale) as i128, true);
            assert_eq!(format.code_of_real(x, true), want, "{format} {x:e}");
            // Fraction digits against the digit-by-digit loop.
            let frac = 1 + (next() % 64) as u32;
            let rest = (next() as u128) >> (64 - frac);
            if rest != 0 {
                let (mut fast, mut slow) = (Vec::new(), Vec::new());
                fraction_digits(rest, frac, &mut fast);
                long_fraction_digits(rest, frac, &mut slow);
                assert_eq!(fast, slow, "{rest} / 2^{frac}");
            }
        }
    }

    #[test]
    fn exact_decimals() {
        assert_eq!(f("u0.16").decimal_of(3), "0.0000457763671875");
        assert_eq!(f("s4.12").decimal_of(0xF800), "-0.5");
        assert_eq!(f("u1.15").decimal_of(0x8000), "1");
        assert_eq!(f("u0.4").decimal_of(0), "0");
        assert_eq!(f("u4.-2").decimal_of(3), "12");
        assert_eq!(
            f("u0.64").decimal_of(1),
            "0.0000000000000000000542101086242752217003726400434970855712890625"
        );
    }

    #[test]
    fn exact_decimals_parse_back_with_the_fixed_crate() {
        use fixed::types::I64F64;
        // A 64-bit xorshift: this module is below the stimulus generators.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..2000 {
            let signed = next() & 1 == 1;
            let width = 1 + (next() % 40) as u32;
            let frac = (next() % 60) as i32 - 10;
            let format = Format::new(signed, width, frac).unwrap();
            let code = next() & format.mask();
            let text = format.decimal_of(code);
            let parsed: I64F64 = text.parse().unwrap();
            let want = format.int_of(code) << (64 - frac);
            assert_eq!(
                parsed.to_bits(),
                want,
                "{format} code {code} printed {text}"
            );
        }
    }
}
