//! The results table: one row per result, in input order.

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

/// Appends `x` as `x.to_string()` writes it (the shortest digits that read back as `x`, no
/// exponent), through `ryu`'s shortest round-trip digits, without allocating.
pub fn write_f64(x: f64, out: &mut Vec<u8>) {
    if !x.is_finite() || !tie_free(x) {
        out.extend_from_slice(x.to_string().as_bytes());
        return;
    }
    let mut buffer = ryu::Buffer::new();
    let text = buffer.format_finite(x).as_bytes();
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    // ryu writes `d.ddd`, `d.ddde±x`, `de±x` or `0.000ddd`: gather the digits and where the
    // decimal point falls among them.
    let (mantissa, exponent) = match text.iter().position(|&c| c == b'e') {
        Some(e) => (&text[..e], parse_exponent(&text[e + 1..])),
        None => (text, 0),
    };
    let mut digits = [0u8; 40];
    let mut count = 0;
    let mut point = mantissa.len() as i32;
    for &c in mantissa {
        if c == b'.' {
            point = count as i32;
        } else {
            digits[count] = c;
            count += 1;
        }
    }
    point += exponent;
    let mut first = 0;
    while first < count && digits[first] == b'0' {
        first += 1;
        point -= 1;
    }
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
        out.resize(out.len() + (-point) as usize, b'0');
        out.extend_from_slice(digits);
    } else if point as usize >= digits.len() {
        out.extend_from_slice(digits);
        out.resize(out.len() + point as usize - digits.len(), b'0');
    } else {
        out.extend_from_slice(&digits[..point as usize]);
        out.push(b'.');
        out.extend_from_slice(&digits[point as usize..]);
    }
}

/// Whether no two shortest decimals can be equally near `x`, so that `ryu` and `Display` pick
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
        _ => (1, text),
    };
    sign * digits
        .iter()
        .fold(0i32, |e, &d| e * 10 + i32::from(d - b'0'))
}

#[cfg(test)]
mod tests {
    use super::write_f64;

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
