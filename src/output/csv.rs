//! The results table: one row per result, in input order.

use crate::format::Format;
use crate::netlist::Netlist;
use crate::sim::ResultRow;
use crate::stimulus::Stimulus;
use std::io::{self, Write};

/// Writes results as CSV: each input and output port as its exact real value (column named as
/// the port) and raw code (`<port>_raw`), the exact function of the given inputs
/// (`<output>_exact`) where the pipeline names one, and the `cycle` the result came out.
pub fn write_results(
    out: &mut dyn Write,
    netlist: &Netlist,
    stimulus: &Stimulus,
    results: &[ResultRow],
) -> io::Result<()> {
    write_header(out, netlist)?;
    let mut line = String::new();
    for result in results {
        line.clear();
        let row = &stimulus.rows[result.row];
        let ports = netlist
            .inputs
            .iter()
            .zip(&row.codes)
            .chain(netlist.outputs.iter().zip(&result.outputs));
        for (p, &code) in ports {
            line.push_str(&p.format.decimal_of(code));
            line.push(',');
            line.push_str(&code.to_string());
            line.push(',');
        }
        if let Some(r) = &netlist.reference {
            let args: Vec<f64> = r.args.iter().map(|&a| row.reals[a]).collect();
            for k in 0..r.outs.len() {
                line.push_str(&r.function.eval_output(&args, k).to_string());
                line.push(',');
            }
        }
        line.push_str(&result.out_cycle.to_string());
        writeln!(out, "{line}")?;
    }
    Ok(())
}

/// Writes the results table's header line.
pub fn write_header(out: &mut dyn Write, netlist: &Netlist) -> io::Result<()> {
    let mut header: Vec<String> = Vec::new();
    for p in netlist.inputs.iter().chain(&netlist.outputs) {
        header.push(p.name.clone());
        header.push(format!("{}_raw", p.name));
    }
    if let Some(r) = &netlist.reference {
        for &o in &r.outs {
            header.push(format!("{}_exact", netlist.outputs[o].name));
        }
    }
    header.push("cycle".into());
    writeln!(out, "{}", header.join(","))?;
    Ok(())
}

/// Ports of at most this many bits keep the text of each code written ([`PortText`]): 2^16
/// slots of [`SLOT`] bytes, 2 MiB, at most, touched only where codes occur.
pub const CACHED_WIDTH: u32 = 16;

/// The most bytes of slots a table keeps over all its ports ([`PortText::for_ports`]).
pub const CACHED_BYTES: usize = 16 << 20;

/// Bytes of one [`PortText`] slot: the text, then its length in the last byte.
const SLOT: usize = 32;

/// A port's `value,code,` text in the results table (its exact decimal value, its raw code),
/// a pure function of the code: kept, for ports of at most [`CACHED_WIDTH`] bits, as each code
/// is first written, and copied from there afterwards.
pub struct PortText {
    format: Format,
    /// One slot per code (none for wider ports): the text and its length, 0 until written.
    slots: Vec<[u8; SLOT]>,
}

impl PortText {
    /// The text of each format's codes, kept for the narrow ports while their slots fit in
    /// [`CACHED_BYTES`] (in order: the first ports first), written afresh for the others.
    pub fn for_ports(formats: impl IntoIterator<Item = Format>) -> Vec<PortText> {
        let mut left = CACHED_BYTES;
        let texts = formats.into_iter().map(|format| {
            let bytes = SLOT << format.width.min(CACHED_WIDTH + 1);
            let kept = format.width <= CACHED_WIDTH && bytes <= left;
            if kept {
                left -= bytes;
            }
            PortText::with_slots(format, kept)
        });
        texts.collect()
    }

    fn with_slots(format: Format, kept: bool) -> PortText {
        let slots = if kept {
            // Zeroed memory: pages are only touched where codes occur.
            vec![[0u8; SLOT]; 1 << format.width]
        } else {
            Vec::new()
        };
        PortText { format, slots }
    }

    /// Appends `code`'s `value,code,`.
    #[inline]
    pub fn write(&mut self, code: u64, out: &mut Vec<u8>) {
        let Some(slot) = self.slots.get_mut(code as usize) else {
            return write_port(self.format, code, out);
        };
        let len = slot[SLOT - 1] as usize;
        if len != 0 {
            // The whole slot in one fixed-size copy, then only its text kept.
            let at = out.len();
            out.extend_from_slice(slot);
            out.truncate(at + len);
            return;
        }
        let at = out.len();
        write_port(self.format, code, out);
        let text = &out[at..];
        // Every text of a port this narrow fits, but a longer one would simply stay uncached.
        if text.len() < SLOT {
            slot[..text.len()].copy_from_slice(text);
            slot[SLOT - 1] = text.len() as u8;
        }
    }
}

/// Appends `format.decimal_of(code)`, `,`, the code, `,`: a port's two columns.
fn write_port(format: Format, code: u64, out: &mut Vec<u8>) {
    format.write_decimal(code, out);
    out.push(b',');
    out.extend_from_slice(itoa::Buffer::new().format(code).as_bytes());
    out.push(b',');
}

/// A column of counts written in turn (the results' cycles), each most often one more than the
/// last: the digits are stepped in place rather than formatted again.
#[derive(Default)]
pub struct CountText {
    value: u64,
    /// The digits of `value`, right-aligned: `text[start..]`.
    digits: [u8; 20],
    start: usize,
}

impl CountText {
    /// Appends `value`'s decimal digits.
    #[inline]
    pub fn write(&mut self, value: u64, out: &mut Vec<u8>) {
        if value != self.value || self.start == 0 {
            if value == self.value.wrapping_add(1) && self.start > 1 {
                self.step();
            } else {
                let mut buffer = itoa::Buffer::new();
                let text = buffer.format(value).as_bytes();
                self.start = self.digits.len() - text.len();
                self.digits[self.start..].copy_from_slice(text);
            }
            self.value = value;
        }
        out.extend_from_slice(&self.digits[self.start..]);
    }

    /// Adds one to the digits (`start` > 1 leaves room for one more).
    fn step(&mut self) {
        let mut i = self.digits.len() - 1;
        loop {
            if self.digits[i] != b'9' {
                self.digits[i] += 1;
                return;
            }
            self.digits[i] = b'0';
            if i == self.start {
                self.start -= 1;
                self.digits[self.start] = b'1';
                return;
            }
            i -= 1;
        }
    }
}

/// Zeros copied where a number needs them (`Display` writes every zero of 1e-308).
const ZEROS: [u8; 400] = [b'0'; 400];

/// Appends `n` zeros.
#[inline]
fn push_zeros(n: usize, out: &mut Vec<u8>) {
    let mut left = n;
    while left > 0 {
        let k = left.min(ZEROS.len());
        out.extend_from_slice(&ZEROS[..k]);
        left -= k;
    }
}

/// Appends `x` as `x.to_string()` writes it (the shortest digits that read back as `x`, no
/// exponent), through `zmij`'s shortest round-trip digits, without allocating.
pub fn write_f64(x: f64, out: &mut Vec<u8>) {
    if !x.is_finite() || !tie_free(x) {
        out.extend_from_slice(x.to_string().as_bytes());
        return;
    }
    let mut buffer = zmij::Buffer::new();
    let text = buffer.format_finite(x).as_bytes();
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    // zmij writes `d.ddd`, `d.ddde±x`, `de±x` or `0.000ddd`: gather the digits and where the
    // decimal point falls among them. An exponent, `e` and at most four more bytes, ends it.
    let tail = text.len().saturating_sub(5);
    let e = text[tail..]
        .iter()
        .position(|&c| c == b'e')
        .map(|e| tail + e);
    let (mantissa, exponent) = match e {
        Some(e) => (&text[..e], parse_exponent(&text[e + 1..])),
        None => (text, 0),
    };
    if let (Some((&lead, rest)), true) = (mantissa.split_first(), exponent < 0) {
        // Below 10^-5 (the common case of tiny exact values): `d` or `d.ddd` with `d` ≠ 0,
        // written `0.` and −exponent − 1 zeros before the digits.
        if negative {
            out.push(b'-');
        }
        out.extend_from_slice(b"0.");
        push_zeros((-exponent - 1) as usize, out);
        out.push(lead);
        let rest = rest.get(1..).unwrap_or(&[]);
        let end = rest.iter().rposition(|&d| d != b'0').map_or(0, |i| i + 1);
        out.extend_from_slice(&rest[..end]);
        return;
    }
    let (whole, fraction) = match mantissa.iter().position(|&c| c == b'.') {
        Some(p) => (&mantissa[..p], &mantissa[p + 1..]),
        None => (mantissa, &[][..]),
    };
    let mut digits = [0u8; 40];
    digits[..whole.len()].copy_from_slice(whole);
    let count = whole.len() + fraction.len();
    digits[whole.len()..count].copy_from_slice(fraction);
    let mut point = whole.len() as i32 + exponent;
    let mut first = 0;
    while first < count && digits[first] == b'0' {
        first += 1;
        point -= 1;
    }
    let mut count = count;
    while count > first && digits[count - 1] == b'0' {
        count -= 1;
    }
    if negative {
        out.push(b'-');
    }
    let digits = &digits[first..count];
    if digits.is_empty() {
        out.push(b'0');
    } else if point <= 0 {
        out.extend_from_slice(b"0.");
        push_zeros((-point) as usize, out);
        out.extend_from_slice(digits);
    } else if point as usize >= digits.len() {
        out.extend_from_slice(digits);
        push_zeros(point as usize - digits.len(), out);
    } else {
        out.extend_from_slice(&digits[..point as usize]);
        out.push(b'.');
        out.extend_from_slice(&digits[point as usize..]);
    }
}

/// Whether no two shortest decimals can be equally near `x`, so that `zmij` and `Display` pick
/// the same digits (they break such ties differently). A tie `(D + ½)·10^j` with `D` of at most
/// 17 digits has at most 18 significant digits; `x = m·2^-k` (`m` odd) has as many as `m·5^k`,
/// more than 18 once `k ≥ 26`. Zero is written alike by both.
fn tie_free(x: f64) -> bool {
    let bits = x.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1 << 52) - 1);
    if exponent == 0 && fraction == 0 {
        return true;
    }
    let (m, e) = if exponent == 0 {
        (fraction, -1074)
    } else {
        (fraction | 1 << 52, exponent - 1075)
    };
    e + (m.trailing_zeros() as i32) <= -26
}

fn parse_exponent(text: &[u8]) -> i32 {
    let (sign, digits) = match text.split_first() {
        Some((b'-', rest)) => (-1, rest),
        Some((b'+', rest)) => (1, rest),
        _ => (1, text),
    };
    sign * digits
        .iter()
        .fold(0i32, |e, &d| e * 10 + i32::from(d - b'0'))
}

#[cfg(test)]
mod tests {
    use super::{write_f64, CountText, PortText};
    use crate::format::Format;

    #[test]
    fn counts_are_written_as_itoa_writes_them() {
        let mut count = CountText::default();
        let mut values: Vec<u64> = (0..2000).collect();
        values.extend([9, 10, 99, 100, 999, 1000, 5, 5, 5, 1 << 40]);
        values.extend((0..30).map(|k| 10u64.pow(k % 19) - 1));
        values.extend((0..30).map(|k| 10u64.pow(k % 19)));
        values.extend([u64::MAX - 2, u64::MAX - 1, u64::MAX, 0, 1, 0]);
        values.extend(99_999_990..100_000_020);
        for v in values {
            let mut out = b"x".to_vec();
            count.write(v, &mut out);
            assert_eq!(String::from_utf8(out).unwrap(), format!("x{v}"));
        }
    }

    #[test]
    fn port_texts_keep_at_most_the_budget() {
        // Twelve ports of 2 MiB of slots each: the first eight fill the 16 MiB.
        let narrow = Format::new(false, 16, 15).unwrap();
        let mut texts = PortText::for_ports(vec![narrow; 12]);
        let kept: usize = texts.iter().map(|t| t.slots.len() * super::SLOT).sum();
        assert_eq!(kept, super::CACHED_BYTES);
        assert!(texts[..8].iter().all(|t| !t.slots.is_empty()));
        assert!(texts[8..].iter().all(|t| t.slots.is_empty()));
        // Kept or not, the same text.
        for text in &mut texts {
            for _ in 0..2 {
                let mut out = Vec::new();
                text.write(32767, &mut out);
                assert_eq!(out, b"0.999969482421875,32767,");
            }
        }
    }

    #[test]
    fn port_texts_are_each_codes_value_and_code() {
        for (signed, width, frac) in [
            (false, 16, 15),
            (false, 10, 0),
            (true, 16, 12),
            (true, 12, 17),
            (false, 4, -2),
            (true, 1, 0),
            (false, 16, 40),
            (true, 20, 10),
            (false, 64, 3),
        ] {
            let format = Format::new(signed, width, frac).unwrap();
            let mut text = PortText::for_ports([format]).pop().unwrap();
            let mut rng = crate::stimulus::SplitMix64::new(width as u64);
            let codes: Vec<u64> = (0..3000u64)
                .map(|i| match i {
                    0 => 0,
                    1 => format.mask(),
                    _ => rng.next_u64() & format.mask(),
                })
                .collect();
            // Twice: written, then from the slots.
            for _ in 0..2 {
                for &code in &codes {
                    let mut out = b"x".to_vec();
                    text.write(code, &mut out);
                    let want = format!("x{},{code},", format.decimal_of(code));
                    assert_eq!(String::from_utf8(out).unwrap(), want, "{format} {code}");
                }
            }
        }
    }

    fn text(x: f64) -> String {
        let mut out = Vec::new();
        write_f64(x, &mut out);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn floats_are_written_as_display_writes_them() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            1e-7,
            1.5e-300,
            5e-324,
            1e21,
            1.7976931348623157e308,
            123456.789,
            1346570716449980.2,
            0.75,
            0.1,
            0.30000000000000004,
            1e16,
            1e15,
            9.999e-5,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(text(x), x.to_string(), "{x:e}");
        }
        let mut rng = crate::stimulus::SplitMix64::new(3);
        for _ in 0..200_000 {
            let bits = rng.next_u64();
            let x = f64::from_bits(bits);
            assert_eq!(text(x), x.to_string(), "bits {bits:#x}");
            let y = rng.next_f64();
            assert_eq!(text(y), y.to_string());
            let z = y.powf(rng.next_f64() * 1000.0);
            assert_eq!(text(z), z.to_string());
            // Few fractional bits: where shortest decimals can tie.
            let w = (bits >> 11) as f64 * crate::format::pow2(-((bits % 40) as i32));
            assert_eq!(text(w), w.to_string());
        }
    }
}
