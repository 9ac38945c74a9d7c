//! Verilog-2005 text for the body of one module: literals, part-selects, sized concatenations,
//! and the [`Writer`] that each component writes its logic through
//! ([`crate::component::Component::verilog`]). Nothing here knows a netlist: the exporter
//! ([`crate::export::verilog`]) walks the netlist, names its signals and hands every component
//! the writer.
//!
//! Every signal is a plain unsigned vector holding its raw code. Arithmetic happens in explicitly
//! sized two's complement intermediates, wide enough to hold the exact result: operands are
//! sign- or zero-extended by concatenation (never by Verilog's context rules), and the only
//! signed operations are comparisons and `>>>` on values declared or cast `$signed` on both sides.
//! Rounding, overflow and the reads past the end of a table follow each component's `eval`:
//! `Truncate` drops bits (an arithmetic shift, floor), `HalfUp` adds half an LSB first,
//! `Saturate` clamps, `Wrap` keeps the low bits; multiplexers, ROMs and the priority encoder
//! give what the simulator gives for every select. Registers take their power-on value in an
//! `initial` statement (no reset input), which Icarus Verilog, Verilator and Yosys all honour.
//!
//! Bits that are computed but never read are gathered into one wire named `unused`, so that
//! `verilator --lint-only -Wall` passes without waivers.

pub mod names;
mod writer;

pub use writer::Writer;

use crate::format::{Format, Overflow};

/// How ROMs are written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RomStyle {
    /// A function with a case statement: what synthesis tools read as a ROM.
    #[default]
    Case,
    /// A memory array given its words in an `initial` block, read by index (guarded, 0 past
    /// the last word): the form a simulator turns into a table lookup. Verilator 5 compiles a
    /// case statement into a tree of branches on the address bits instead, about 20 times
    /// slower on Fig. 2.
    Array,
}

/// The name of the module of ROM `rom` in the design whose module is `module`, when each ROM is
/// written as its own module.
pub(crate) fn rom_module(module: &str, rom: &str) -> String {
    format!("{module}__rom__{}", names::legal(rom))
}

/// How a result that does not fit is limited.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Limit {
    /// Keep the low bits.
    Wrap,
    /// Clamp to [min, max], integers of the output format.
    Clamp { min: i128, max: i128 },
}

impl Limit {
    pub(crate) fn of(overflow: Overflow, out: Format) -> Limit {
        match overflow {
            Overflow::Wrap => Limit::Wrap,
            Overflow::Saturate => Limit::Clamp {
                min: out.min_int(),
                max: out.max_int(),
            },
        }
    }
}

/// Bits of the narrowest two's complement vector holding every integer of `f`.
pub(crate) fn signed_width(f: Format) -> u32 {
    f.width + u32::from(!f.signed)
}

/// `[w-1:0] ` for vectors, nothing for scalars.
pub(crate) fn range(width: u32) -> String {
    if width == 1 {
        String::new()
    } else {
        format!("[{}:0] ", width - 1)
    }
}

/// Hexadecimal digits of the two's complement of `value` in `width` bits.
pub(crate) fn hex_digits(width: u32, value: i128) -> String {
    let bit = |i: u32| -> bool {
        if i < 127 {
            (value >> i) & 1 == 1
        } else {
            value < 0
        }
    };
    let digits = width.div_ceil(4);
    (0..digits)
        .rev()
        .map(|d| {
            let nibble = (0..4)
                .filter(|&k| 4 * d + k < width && bit(4 * d + k))
                .fold(0u32, |acc, k| acc | 1 << k);
            char::from_digit(nibble, 16).expect("a nibble")
        })
        .collect()
}

/// An unsigned literal: `value` (two's complement) in `width` bits.
pub(crate) fn lit(width: u32, value: i128) -> String {
    format!("{width}'h{}", hex_digits(width, value))
}

/// A signed literal, for comparisons with `$signed` operands.
pub(crate) fn slit(width: u32, value: i128) -> String {
    format!("{width}'sh{}", hex_digits(width, value))
}

/// The literal 2^k in `width` bits (k may exceed 127).
pub(crate) fn pow2_lit(width: u32, k: u32) -> String {
    let digits = width.div_ceil(4);
    let text: String = (0..digits)
        .rev()
        .map(|d| {
            if k / 4 == d {
                char::from_digit(1 << (k % 4), 16).expect("a nibble")
            } else {
                '0'
            }
        })
        .collect();
    format!("{width}'h{text}")
}

/// `n` zero bits, or nothing.
pub(crate) fn zeros(n: u32) -> Option<String> {
    (n > 0).then(|| format!("{n}'h0"))
}

/// A concatenation of the parts given; a single part stands alone.
pub(crate) fn concat(parts: impl IntoIterator<Item = Option<String>>) -> String {
    let parts: Vec<String> = parts.into_iter().flatten().collect();
    if parts.len() == 1 {
        parts.into_iter().next().expect("one part")
    } else {
        format!("{{{}}}", parts.join(", "))
    }
}

/// Integer range of a `width`-bit two's complement vector, clamped to what i128 holds.
pub(crate) fn int_range(width: u32) -> (i128, i128) {
    if width >= 127 {
        (i128::MIN, i128::MAX)
    } else {
        (-(1i128 << (width - 1)), (1i128 << (width - 1)) - 1)
    }
}

/// The text with every character outside printable ASCII replaced, for comments.
pub(crate) fn ascii(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            '·' | '×' => '*',
            '−' | '–' | '—' => '-',
            c if c.is_ascii_graphic() || c == ' ' => c,
            _ => '?',
        })
        .collect::<String>()
        .replace('→', "->")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_are_twos_complement_of_their_width() {
        assert_eq!(lit(16, 0x8000), "16'h8000");
        assert_eq!(lit(5, -1), "5'h1f");
        assert_eq!(lit(1, 1), "1'h1");
        assert_eq!(slit(12, -2048), "12'sh800");
        assert_eq!(lit(130, -1), format!("130'h3{}", "f".repeat(32)));
        assert_eq!(pow2_lit(10, 9), "10'h200");
        assert_eq!(pow2_lit(131, 129), format!("131'h2{}", "0".repeat(32)));
    }
}
