//! The alternative the paper argues against: a direct 2-D table of cos^n addressed by the cosine
//! and the exponent. Its size is computed, not simulated, for a pipeline whose exact function
//! is cos^n (`reference: CosPow(...)`), in two ways:
//!
//! - **Same formats**: one entry per cosine code of the pipeline's cosine input over its range,
//!   per exponent, each entry as wide as the output. This table returns what the pipeline's
//!   ports can carry, exactly rounded.
//! - **Same accuracy**: the smallest uniform table meeting the paper's bound, relative error at
//!   most `E` = 4 % where cos^n ≥ 0.75 (the highlight), for every exponent up to `n_max`.
//!   Half the budget goes to rounding the entries: `F` fraction bits with 2^−(F+1) ≤ (E/2)·0.75,
//!   plus one integer bit to hold 1. Half goes to sampling the cosine: with nearest samples
//!   `δ` apart the cosine is off by at most δ/2, and (c/(c − δ/2))^n ≤ 1 + E/2 for the smallest
//!   highlight cosine c = 0.75^(1/n_max) gives δ = 2c·(1 − (1 + E/2)^(−1/n_max)); the table
//!   holds ⌈1/δ⌉ + 1 samples over [0, 1].
//!
//! Both also get the address decoding the cost model gives a ROM of that many entries.

use crate::cost;
use crate::netlist::Netlist;
use crate::reference::Function;

/// The relative error the paper allows in the highlight.
pub const TARGET_RELATIVE_ERROR: f64 = 0.04;
/// Where the highlight starts: cos^n ≥ this.
pub const HIGHLIGHT: f64 = 0.75;

/// One way of sizing the table.
#[derive(Clone, Debug, PartialEq)]
pub struct TableSize {
    /// Cosine samples (rows).
    pub cosines: u64,
    /// Exponents (columns).
    pub exponents: u64,
    /// Bits per entry.
    pub entry_bits: u32,
    /// cosines × exponents × entry_bits.
    pub bits: u128,
    /// Address decoding by the cost model's ROM formula, NAND2 equivalents.
    pub decode_gates: f64,
}

impl TableSize {
    fn new(cosines: u64, exponents: u64, entry_bits: u32) -> TableSize {
        let entries = cosines as u128 * exponents as u128;
        let a = 128 - (entries.max(2) - 1).leading_zeros();
        let predecode = (1u128 << a.div_ceil(2)) + (1u128 << (a / 2));
        TableSize {
            cosines,
            exponents,
            entry_bits,
            bits: entries * entry_bits as u128,
            decode_gates: cost::gate::AND2 * (entries + predecode) as f64
                + cost::gate::INV * a as f64,
        }
    }

    /// Entries of the table.
    pub fn entries(&self) -> u128 {
        self.cosines as u128 * self.exponents as u128
    }
}

/// The two tables, and the quantities the accurate one follows from.
#[derive(Clone, Debug, PartialEq)]
pub struct DirectTable {
    /// The cosine input's name and format, e.g. `cos u1.15`.
    pub cosine: String,
    /// The exponent input's name and its range.
    pub exponent: String,
    /// One entry per code of the pipeline's own formats.
    pub same_formats: TableSize,
    /// Smallest uniform table within [`TARGET_RELATIVE_ERROR`] in the highlight.
    pub same_accuracy: TableSize,
    /// The smallest cosine in the highlight at the largest exponent.
    pub cos_min: f64,
    /// The cosine step the accurate table needs.
    pub cos_step: f64,
    /// Fraction bits of its entries.
    pub entry_frac: u32,
}

/// The direct tables for a cos^n pipeline; `None` when the pipeline's function is not cos^n.
pub fn direct_table(net: &Netlist) -> Option<DirectTable> {
    let reference = net.reference.as_ref()?;
    if reference.function != Function::CosPow {
        return None;
    }
    let cos = &net.inputs[reference.args[0]];
    let n = &net.inputs[reference.args[1]];
    let out = &net.outputs[reference.out];
    let code = |p: &crate::netlist::Port, v: f64| {
        p.format
            .code_of_real(v, true)
            .map(|c| p.format.int_of(c))
            .unwrap_or(0)
    };
    let cos_codes = (code(cos, cos.max) - code(cos, cos.min) + 1) as u64;
    let n_min = n.min.ceil().max(0.0);
    let n_max = n.max.floor().max(1.0);
    let exponents = (n_max - n_min + 1.0) as u64;
    let same_formats = TableSize::new(cos_codes, exponents, out.format.width);

    let e = TARGET_RELATIVE_ERROR;
    let entry_frac = (1.0 / (e * HIGHLIGHT)).log2().ceil() as u32;
    let cos_min = HIGHLIGHT.powf(1.0 / n_max);
    let cos_step = 2.0 * cos_min * (1.0 - (1.0 + e / 2.0).powf(-1.0 / n_max));
    let cosines = (1.0 / cos_step).ceil() as u64 + 1;
    let same_accuracy = TableSize::new(cosines, exponents, entry_frac + 1);
    Some(DirectTable {
        cosine: format!("{} {}", cos.name, cos.format),
        exponent: format!("{} {}..={}", n.name, n_min, n_max),
        same_formats,
        same_accuracy,
        cos_min,
        cos_step,
        entry_frac,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fig2_direct_tables() {
        let net = crate::netlist::load("fig2_cosn").unwrap();
        let t = direct_table(&net).unwrap();
        // u1.15 over [0, 1]: codes 0..=32768; n = 0..=1000; u1.15 entries.
        assert_eq!(t.same_formats.cosines, 32769);
        assert_eq!(t.same_formats.exponents, 1001);
        assert_eq!(t.same_formats.bits, 32769 * 1001 * 16);
        // 2^-(F+1) <= 0.02 · 0.75 = 0.015 needs F = 6 (2^-7 = 0.0078; F = 5 gives 0.0156).
        assert_eq!(t.entry_frac, 6);
        assert_eq!(t.same_accuracy.entry_bits, 7);
        // Check the cosine step against its defining inequality, at both ends.
        let c = t.cos_min;
        let worst = |d: f64| (c / (c - d / 2.0)).powf(1000.0);
        assert!(worst(t.cos_step) <= 1.02 + 1e-12);
        assert!(worst(t.cos_step * 1.001) > 1.02);
        assert!((c.powf(1000.0) - 0.75).abs() < 1e-12);
        assert!(t.same_accuracy.bits > 4 * 8 * 1024 * 1024, "more than 4 MB");
        assert!(direct_table(&crate::netlist::load("fig5_exp2").unwrap()).is_none());
    }
}
