//! ROM contents as files for memory flows: a `$readmemh` hex file (one word per line) and a
//! packed binary image (entry 0 first, each entry's bits LSB first, no padding between entries),
//! the form ROM generators and programmers take.

use crate::component::Rom;
use bitvec::prelude::*;
use std::fmt::Write;

/// The ROM's bits, packed: entry `i`'s bit `b` is bit `i·width + b` of the image.
pub fn image(rom: &Rom) -> BitVec<u8, Lsb0> {
    let width = rom.format.width as usize;
    let mut bits = BitVec::<u8, Lsb0>::with_capacity(rom.words.len() * width);
    for word in &rom.words {
        bits.extend_from_bitslice(&word.view_bits::<Lsb0>()[..width]);
    }
    bits
}

/// The ROM as a `$readmemh` file: a comment naming it, then one word per line, as many hex
/// digits as the width needs.
pub fn hex(rom: &Rom, title: &str) -> String {
    let digits = (rom.format.width as usize).div_ceil(4);
    let mut text = format!(
        "// {title}: {} entries of {} ({} bits), address {} bits\n",
        rom.words.len(),
        rom.format,
        rom.bits(),
        rom.addr_width
    );
    for word in &rom.words {
        let _ = writeln!(text, "{word:0digits$x}");
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::Primitive;

    #[test]
    fn images_pack_entries_lsb_first() {
        let net = crate::netlist::load("fig2_cosn").unwrap();
        for node in &net.nodes {
            let Primitive::Rom(rom) = &node.kind else {
                continue;
            };
            let bytes = image(rom).into_vec();
            let width = rom.format.width as usize;
            assert_eq!(bytes.len(), (rom.words.len() * width).div_ceil(8));
            for (i, &word) in rom.words.iter().enumerate() {
                let unpacked = (0..width).fold(0u64, |acc, b| {
                    let bit = i * width + b;
                    acc | (((bytes[bit / 8] >> (bit % 8)) & 1) as u64) << b
                });
                assert_eq!(unpacked, word, "{} entry {i}", node.name);
            }
            let text = hex(rom, &node.name);
            let words: Vec<u64> = text
                .lines()
                .skip(1)
                .map(|l| u64::from_str_radix(l, 16).unwrap())
                .collect();
            assert_eq!(words, rom.words);
        }
    }
}
