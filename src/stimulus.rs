//! Stimulus: the rows fed to a pipeline, one per clock, read from CSV or drawn at random.
//!
//! A stimulus CSV has a header naming every input port (any order) and optionally a `valid`
//! column (1 or 0; a 0 row is a bubble: its values are applied with `in_valid` low). Every other
//! line is one row of real numbers. `#` starts a comment line. A port whose format has no
//! fraction bits (`u10.0`) takes only its codes exactly (`2`, not `2.5`): other values are
//! refused unless rounding is asked for ([`CsvOptions::round_inputs`], `glint sim --round-inputs`).
//! Columns naming no input (`x`, `y` and the `<port>_raw` codes `glint render --inputs` writes
//! beside the values) are ignored, as long as every input has its column.

pub mod showcase;

use crate::error::{printable, Error, Pos, Result};
use crate::netlist::Netlist;

/// The most rows a stimulus holds (about 200 bytes each in memory, with their results): longer
/// runs are refused before anything is allocated.
pub const MAX_ROWS: usize = 1 << 24;

/// The largest stimulus file read (far more than [`MAX_ROWS`] rows of two numbers need).
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// Refuses a random stimulus of more than [`MAX_ROWS`] rows, asked for by command-line
/// `option`, before it is drawn.
pub fn check_random_rows(option: &str, rows: usize) -> Result<()> {
    if rows > MAX_ROWS {
        return Err(Error::new(format!(
            "{option} {rows}: at most {MAX_ROWS} rows (2^24) are simulated in one run; \
             split the run over several seeds"
        )));
    }
    Ok(())
}

/// One stimulus row.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Input codes in [`Netlist::inputs`] order.
    pub codes: Vec<u64>,
    /// The real values as given (before rounding to codes), in the same order.
    pub reals: Vec<f64>,
    /// Whether `in_valid` is high for this row.
    pub valid: bool,
}

/// The rows of a stimulus, in order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stimulus {
    /// The rows.
    pub rows: Vec<Row>,
    /// Rows whose values were clamped into their port's range.
    pub clamped: usize,
}

impl Stimulus {
    /// Number of valid rows.
    pub fn valid_rows(&self) -> usize {
        self.rows.iter().filter(|r| r.valid).count()
    }
}

/// How [`parse_csv_with`] treats values that do not fit their port.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CsvOptions {
    /// Clamp values outside a port's range (and count them) instead of failing.
    pub clamp: bool,
    /// Round a value of a port without fraction bits to its nearest code (`2.5` to 3) instead
    /// of failing; the row's real value is then the code's, so errors are measured against
    /// what ran.
    pub round_inputs: bool,
}

/// Whether `text` (a number as written) is exactly the value of `code` of `format`.
fn is_exact_code(format: crate::format::Format, code: u64, text: &str, value: f64) -> bool {
    type Exact = fixed::types::I64F64;
    match (
        text.trim().parse::<Exact>(),
        format.decimal_of(code).parse::<Exact>(),
    ) {
        (Ok(given), Ok(of_code)) => given == of_code,
        _ => format.real_of(code) == value,
    }
}

/// Converts one real value of input port `port` to its code, clamping (and saying so) when
/// asked or when the port saturates; `Err` holds the reason.
pub(crate) fn code_of(
    netlist: &Netlist,
    port: usize,
    value: f64,
    text: Option<&str>,
    clamp: bool,
) -> std::result::Result<(u64, bool), String> {
    let p = &netlist.inputs[port];
    if value.is_nan() {
        return Err(format!("{value} is not a number"));
    }
    let clamp = clamp || p.saturate;
    let mut clamped = false;
    let mut v = value;
    if v < p.min || v > p.max {
        if !clamp {
            return Err(format!(
                "{value} is outside the port's range [{}, {}] (--clamp clamps it)",
                p.min, p.max
            ));
        }
        v = v.clamp(p.min, p.max);
        clamped = true;
    }
    // A number as written is read exactly; a clamped value goes through f64.
    let exact = text
        .filter(|_| !clamped)
        .and_then(|t| p.format.code_of_decimal(t, clamp));
    let code = exact
        .unwrap_or_else(|| p.format.code_of_real(v, clamp))
        .map_err(|e| format!("{value} {e}"))?;
    // Rounding to nearest may step just past a range bound that is not a code itself.
    let real = p.format.real_of(code);
    if real < p.min || real > p.max {
        let inside = if real < p.min { code + 1 } else { code - 1 };
        return Ok((inside & p.format.mask(), clamped));
    }
    Ok((code, clamped))
}

/// The header of a stimulus CSV: the input port (or the `valid` bit) each column holds.
#[derive(Clone, Debug)]
pub struct CsvColumns {
    names: Vec<String>,
    port_of_column: Vec<Option<usize>>,
    valid_column: Option<usize>,
}

/// Whether a line of a stimulus CSV holds data (not blank, not a `#` comment).
pub fn is_data_line(line: &str) -> bool {
    !line.trim().is_empty() && !line.trim_start().starts_with('#')
}

fn at(line: usize, column: usize) -> Option<Pos> {
    Some(Pos {
        line: line + 1,
        column,
    })
}

impl CsvColumns {
    /// Reads the header line `header` (0-based line `header_line` of `file`) for `netlist`.
    pub fn parse(
        header: &str,
        header_line: usize,
        file: &str,
        netlist: &Netlist,
    ) -> Result<CsvColumns> {
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let mut port_of_column = Vec::new();
        let mut valid_column = None;
        let mut unknown = None;
        for (c, name) in names.iter().enumerate() {
            let col = column_offset(header, c);
            if *name == "valid" {
                valid_column = Some(c);
                port_of_column.push(None);
            } else if let Some(p) = netlist.inputs.iter().position(|p| p.name == *name) {
                if port_of_column.contains(&Some(p)) {
                    return Err(
                        Error::new(format!("column `{}` appears twice", printable(name)))
                            .in_file(file)
                            .at(at(header_line, col)),
                    );
                }
                port_of_column.push(Some(p));
            } else {
                // Other columns (`x`, `y`, `<port>_raw` in what `glint render --inputs` writes)
                // are ignored when every input has its column; when one is missing, the first
                // unknown column is likely its misspelling, and the error.
                unknown.get_or_insert(c);
                port_of_column.push(None);
            }
        }
        let missing = netlist
            .inputs
            .iter()
            .enumerate()
            .find(|(p, _)| !port_of_column.contains(&Some(*p)));
        if let (Some(_), Some(c)) = (missing, unknown) {
            let inputs: Vec<&str> = netlist.inputs.iter().map(|p| p.name.as_str()).collect();
            return Err(Error::new(format!(
                "unknown column `{}`: `{}` has inputs {} (and an optional `valid` column)",
                printable(names[c]),
                netlist.name,
                inputs.join(", ")
            ))
            .in_file(file)
            .at(at(header_line, column_offset(header, c))));
        }
        if let Some(missing) = missing {
            return Err(Error::new(format!(
                "the header has no column for input `{}`",
                missing.1.name
            ))
            .in_file(file)
            .at(at(header_line, 1)));
        }
        Ok(CsvColumns {
            names: names.iter().map(|n| n.to_string()).collect(),
            port_of_column,
            valid_column,
        })
    }

    /// Reads data line `line` (0-based line `line_no` of `file`), the `row_label`-th row, into
    /// `codes` and `reals` (one per input port); returns its valid bit and whether a value was
    /// clamped.
    #[allow(clippy::too_many_arguments)]
    pub fn parse_row(
        &self,
        line: &str,
        line_no: usize,
        row_label: usize,
        file: &str,
        netlist: &Netlist,
        options: CsvOptions,
        codes: &mut [u64],
        reals: &mut [f64],
    ) -> Result<(bool, bool)> {
        let columns = &self.names;
        let fields = line.split(',').map(str::trim);
        let count = fields.clone().count();
        if count != columns.len() {
            return Err(
                Error::new(format!("{count} fields, the header has {}", columns.len()))
                    .in_file(file)
                    .at(at(line_no, 1))
                    .about(format!("row {row_label}")),
            );
        }
        let mut valid = true;
        let mut row_clamped = false;
        for (c, field) in fields.enumerate() {
            let fail = |m: String| {
                Error::new(m)
                    .in_file(file)
                    .at(at(line_no, column_offset(line, c)))
                    .about(format!("row {row_label} column `{}`", columns[c]))
            };
            if Some(c) == self.valid_column {
                valid = match field {
                    "1" => true,
                    "0" => false,
                    _ => {
                        return Err(fail(format!(
                            "`{}` is not a valid bit (0 or 1)",
                            printable(field)
                        )))
                    }
                };
                continue;
            }
            let Some(p) = self.port_of_column[c] else {
                continue;
            };
            let value: f64 = field
                .parse()
                .map_err(|_| fail(format!("`{}` is not a number", printable(field))))?;
            if value.is_infinite() {
                return Err(fail(format!("`{}` is infinite", printable(field))));
            }

            let (code, clamped) =
                code_of(netlist, p, value, Some(field), options.clamp).map_err(fail)?;
            let format = netlist.inputs[p].format;
            let mut real = value;
            if format.frac <= 0 && !clamped && !is_exact_code(format, code, field, value) {
                if !options.round_inputs {
                    let codes = if format.frac == 0 {
                        "whole numbers".to_string()
                    } else {
                        format!("multiples of {}", format.lsb())
                    };
                    return Err(fail(format!(
                        "`{}` is not a code of `{}`'s format {format}, which takes {codes} only \
                         (--round-inputs rounds it to the nearest, {})",
                        printable(field),
                        columns[c],
                        format.decimal_of(code)
                    )));
                }
                real = format.real_of(code);
            }
            row_clamped |= clamped;
            codes[p] = code;
            reals[p] = real;
        }
        Ok((valid, row_clamped))
    }
}

/// The error for a stimulus with no header.
pub fn empty_error(file: &str) -> Error {
    Error::new("the stimulus is empty: it needs a header naming the inputs").in_file(file)
}

/// Reads a stimulus CSV for `netlist`; `file` names it in errors. With `clamp`, values out of a
/// port's range are clamped and counted instead of rejected.
pub fn parse_csv(text: &str, file: &str, netlist: &Netlist, clamp: bool) -> Result<Stimulus> {
    let options = CsvOptions {
        clamp,
        round_inputs: false,
    };
    parse_csv_with(text, file, netlist, options)
}

/// Reads a stimulus CSV for `netlist` as [`parse_csv`] does, with `options`.
pub fn parse_csv_with(
    text: &str,
    file: &str,
    netlist: &Netlist,
    options: CsvOptions,
) -> Result<Stimulus> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| is_data_line(l));
    let Some((header_line, header)) = lines.next() else {
        return Err(empty_error(file));
    };
    let columns = CsvColumns::parse(header, header_line, file, netlist)?;
    let mut stimulus = Stimulus::default();
    for (row_index, (line_no, line)) in lines.enumerate() {
        let row_label = row_index + 1;
        if row_label > MAX_ROWS {
            return Err(Error::new(format!(
                "row {row_label}: a stimulus holds at most {MAX_ROWS} rows (2^24); split it into \
                 several files"
            ))
            .in_file(file)
            .at(at(line_no, 1)));
        }
        let mut codes = vec![0u64; netlist.inputs.len()];
        let mut reals = vec![0f64; netlist.inputs.len()];
        let (valid, clamped) = columns.parse_row(
            line, line_no, row_label, file, netlist, options, &mut codes, &mut reals,
        )?;
        stimulus.clamped += clamped as usize;
        stimulus.rows.push(Row {
            codes,
            reals,
            valid,
        });
    }
    Ok(stimulus)
}

/// Character column (from 1) where field `index` of a comma-separated line starts.
fn column_offset(line: &str, index: usize) -> usize {
    let mut column = 1;
    for (i, field) in line.split(',').enumerate() {
        if i == index {
            return column + (field.len() - field.trim_start().len());
        }
        column += field.chars().count() + 1;
    }
    column
}

/// SplitMix64: a tiny, fixed pseudo-random generator, so that `--seed` gives the same rows on
/// every machine and version.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform real in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        // Below 2^53: converted exactly, from `i64` as from `u64`.
        ((self.next_u64() >> 11) as i64) as f64 * crate::format::pow2(-53)
    }
}

/// `rows` random valid rows: each input uniform over its port's range (integers uniform over
/// the integers in range).
pub fn random(netlist: &Netlist, rows: usize, seed: u64) -> Stimulus {
    let mut rng = SplitMix64::new(seed);
    let draw = RandomDraw::new(netlist);
    let mut stimulus = Stimulus::default();
    for _ in 0..rows {
        let mut codes = Vec::with_capacity(netlist.inputs.len());
        let mut reals = Vec::with_capacity(netlist.inputs.len());
        draw.row(&mut rng, &mut codes, &mut reals);
        stimulus.rows.push(Row {
            codes,
            reals,
            valid: true,
        });
    }
    stimulus
}

/// The input ports' ranges and formats, prepared for drawing random rows: each value and its
/// code as `code_of` gives it (clamped into the range), without its general checks.
#[derive(Clone, Debug)]
pub struct RandomDraw {
    ports: Vec<PortDraw>,
}

/// One input port, prepared for [`RandomDraw`].
#[derive(Clone, Copy, Debug)]
struct PortDraw {
    /// An integer port (no fraction bits): draws the integers in `[lo, hi]`.
    integer: bool,
    lo: f64,
    hi: f64,
    /// `hi − lo + 1` for an integer port, `max − min` otherwise.
    span: f64,
    min: f64,
    max: f64,
    format: crate::format::Format,
    /// `2^frac`.
    scale: f64,
    min_int: i128,
    max_int: i128,
    /// The format's integers fit an `i64` (at most 63 bits).
    narrow: bool,
    /// A port of whole numbers (no fraction bits, none below the point) with integers in
    /// range, all below 2^52 and inside the format's range, fewer than 2^52 of them, the top
    /// one not −0: a value drawn is `lo_int` plus its integer draw, and its own code's
    /// integer.
    whole: bool,
    /// `lo` and `hi` as integers (for a `whole` port).
    lo_int: i64,
    hi_int: i64,
    /// A port of non-negative values, below 2^52 once scaled, whose nearest codes never step
    /// outside the format's range or the port's: a value's code is its scaled value rounded
    /// half up, nothing clamped or fixed up.
    plain: bool,
    mask: u64,
}

/// Below this, an `f64` converts to `i64`/`u64` and back exactly.
const EXACT_INT: f64 = (1u64 << 52) as f64;

impl RandomDraw {
    /// The draw of `netlist`'s input ports.
    pub fn new(netlist: &Netlist) -> RandomDraw {
        let ports = netlist
            .inputs
            .iter()
            .map(|port| {
                let integer = port.format.frac <= 0;
                let (lo, hi) = (port.min.ceil(), port.max.floor());
                let narrow = port.format.width < 64;
                let (min_int, max_int) = (port.format.min_int(), port.format.max_int());
                let whole = integer
                    && port.format.frac == 0
                    && narrow
                    && lo <= hi
                    && lo.abs() < EXACT_INT
                    && hi.abs() < EXACT_INT
                    && min_int as f64 <= lo
                    && hi <= max_int as f64
                    && hi - lo + 1.0 < EXACT_INT
                    && !(hi == 0.0 && hi.is_sign_negative());
                let scale = crate::format::pow2(port.format.frac);
                // Rounding is monotonic: the codes of the bounds bound every value's.
                let int_of = |v: f64| crate::format::round_half_up_int(v * scale);
                let real_of = |int: i128| port.format.real_of(int as u64 & port.format.mask());
                let (int_lo, int_hi) = (int_of(port.min), int_of(port.max));
                let plain = narrow
                    && port.min >= 0.0
                    && port.min <= port.max
                    && port.max * scale < EXACT_INT
                    && min_int <= int_lo
                    && int_hi <= max_int
                    && real_of(int_lo) >= port.min
                    && real_of(int_hi) <= port.max;
                PortDraw {
                    integer,
                    lo,
                    hi,
                    span: if integer {
                        hi - lo + 1.0
                    } else {
                        port.max - port.min
                    },
                    min: port.min,
                    max: port.max,
                    format: port.format,
                    scale,
                    min_int,
                    max_int,
                    narrow,
                    whole,
                    lo_int: if whole { lo as i64 } else { 0 },
                    hi_int: if whole { hi as i64 } else { 0 },
                    plain,
                    mask: port.format.mask(),
                }
            })
            .collect();
        RandomDraw { ports }
    }

    /// Appends one row's codes and reals, drawn from `rng`: the rows of [`random`].
    #[inline]
    pub fn row(&self, rng: &mut SplitMix64, codes: &mut Vec<u64>, reals: &mut Vec<f64>) {
        let (at, real_at) = (codes.len(), reals.len());
        codes.resize(at + self.ports.len(), 0);
        reals.resize(real_at + self.ports.len(), 0.0);
        self.rows(rng, &mut codes[at..], &mut reals[real_at..]);
    }

    /// Input ports drawn: the values and codes of a row.
    pub fn width(&self) -> usize {
        self.ports.len()
    }

    /// Fills `codes` and `reals` (as long as each other, a multiple of [`RandomDraw::width`])
    /// with rows drawn from `rng`, one after another, each port in turn (the draws of
    /// [`random`]).
    pub fn rows(&self, rng: &mut SplitMix64, codes: &mut [u64], reals: &mut [f64]) {
        let width = self.ports.len();
        if width == 0 {
            return;
        }
        let rows = codes
            .chunks_exact_mut(width)
            .zip(reals.chunks_exact_mut(width));
        if let [a, b] = self.ports.as_slice() {
            // Two ports (cos^n's cosine and exponent): the loop over them unrolled, made for
            // their ways of drawing.
            let two = match (a.way(), b.way()) {
                (WHOLE, WHOLE) => two_ports::<WHOLE, WHOLE>,
                (WHOLE, PLAIN) => two_ports::<WHOLE, PLAIN>,
                (PLAIN, WHOLE) => two_ports::<PLAIN, WHOLE>,
                (PLAIN, PLAIN) => two_ports::<PLAIN, PLAIN>,
                _ => two_ports::<ANY, ANY>,
            };
            two(a, b, rng, codes, reals);
            return;
        }
        for (codes, reals) in rows {
            for ((p, code), real) in self.ports.iter().zip(codes).zip(reals) {
                (*real, *code) = p.draw(rng.next_f64());
            }
        }
    }
}

/// A way of drawing a port: [`PortDraw::draw`]'s shortcut for `whole` ports, for `plain`
/// ports, or any port.
const WHOLE: u8 = 0;
const PLAIN: u8 = 1;
const ANY: u8 = 2;

/// Fills two ports' rows as [`RandomDraw::rows`] does, `a` drawn the way `A`, `b` the way `B`.
fn two_ports<const A: u8, const B: u8>(
    a: &PortDraw,
    b: &PortDraw,
    rng: &mut SplitMix64,
    codes: &mut [u64],
    reals: &mut [f64],
) {
    for (codes, reals) in codes.chunks_exact_mut(2).zip(reals.chunks_exact_mut(2)) {
        (reals[0], codes[0]) = a.draw_as::<A>(rng.next_f64());
        (reals[1], codes[1]) = b.draw_as::<B>(rng.next_f64());
    }
}

impl PortDraw {
    /// The value drawn from `u` and its code: `(self.value(u), self.code(self.value(u)))`.
    #[inline(always)]
    fn draw(&self, u: f64) -> (f64, u64) {
        if self.whole {
            return self.draw_as::<WHOLE>(u);
        }
        if self.plain {
            return self.draw_as::<PLAIN>(u);
        }
        let value = self.value(u);
        (value, self.code(value))
    }

    /// The shortest way this port is drawn.
    fn way(&self) -> u8 {
        if self.whole {
            WHOLE
        } else if self.plain {
            PLAIN
        } else {
            ANY
        }
    }

    /// [`PortDraw::draw`] for a port drawn the way `WAY` ([`PortDraw::way`], or [`ANY`]).
    #[inline(always)]
    fn draw_as<const WAY: u8>(&self, u: f64) -> (f64, u64) {
        match WAY {
            WHOLE => {
                // `u · span` is in [0, 2^52): truncating is flooring, and the integers add
                // (and convert) exactly. A whole number in `[lo, hi]`, inside the port's range
                // and the format's: its own code's integer.
                let int = (self.lo_int + (u * self.span) as i64).min(self.hi_int);
                (int as f64, int as u64 & self.mask)
            }
            PLAIN => {
                let value = self.value(u);
                (value, self.plain_code(value))
            }
            _ => self.draw(u),
        }
    }

    /// The code of `value` (in `[min, max]`) of a `plain` port.
    #[inline(always)]
    fn plain_code(&self, value: f64) -> u64 {
        // `x` ≥ 0: truncating is flooring; the code is in range and needs no fix-up.
        let x = value.clamp(self.min, self.max) * self.scale;
        let floor = x as i64;
        let int = floor + (x - floor as f64 >= 0.5) as i64;
        int as u64 & self.mask
    }

    /// The value drawn from `u` in [0, 1): uniform over the range, or over its integers.
    #[inline]
    fn value(&self, u: f64) -> f64 {
        if self.integer {
            // Truncating a positive `u · span` is flooring it.
            let x = u * self.span;
            let floor = if x > 0.0 && x < EXACT_INT {
                (x as i64) as f64
            } else {
                x.floor()
            };
            (self.lo + floor).min(self.hi)
        } else {
            self.min + u * self.span
        }
    }

    /// The code of `value` as `code_of(…, None, true)` gives it.
    #[inline]
    fn code(&self, value: f64) -> u64 {
        if self.plain {
            return self.plain_code(value);
        }
        let v = value.clamp(self.min, self.max);
        let x = v * self.scale;
        let code = if self.narrow && x.abs() < EXACT_INT {
            // In 64-bit integers: `round_half_up_int`'s fast path, clamped alike.
            let trunc = x as i64;
            let floor = trunc - (trunc as f64 > x) as i64;
            let int = floor + (x - floor as f64 >= 0.5) as i64;
            (int.clamp(self.min_int as i64, self.max_int as i64) as u64) & self.mask
        } else {
            let int = crate::format::round_half_up_int(x);
            (int.clamp(self.min_int, self.max_int) as u64) & self.mask
        };
        // Rounding to nearest may step just past a range bound that is not a code itself.
        let real = self.format.real_of(code);
        if real < self.min {
            (code + 1) & self.mask
        } else if real > self.max {
            (code - 1) & self.mask
        } else {
            code
        }
    }
}

/// Rows from exact codes (for sweeps over the code space): reals are the codes' values.
pub fn from_codes(netlist: &Netlist, rows: impl IntoIterator<Item = Vec<u64>>) -> Stimulus {
    let rows = rows
        .into_iter()
        .map(|codes| {
            let reals = codes
                .iter()
                .zip(&netlist.inputs)
                .map(|(&c, p)| p.format.real_of(c))
                .collect();
            Row {
                codes,
                reals,
                valid: true,
            }
        })
        .collect();
    Stimulus { rows, clamped: 0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A value of port `p` from `u` and its code, as drawn before [`RandomDraw`]: through the
    /// general `code_of`.
    fn general(net: &Netlist, p: usize, u: f64) -> (f64, u64) {
        let port = &net.inputs[p];
        let value = if port.format.frac <= 0 {
            let (lo, hi) = (port.min.ceil(), port.max.floor());
            (lo + (u * (hi - lo + 1.0)).floor()).min(hi)
        } else {
            port.min + u * (port.max - port.min)
        };
        (value, code_of(net, p, value, None, true).unwrap().0)
    }

    #[test]
    fn rows_are_each_ports_draws_in_turn() {
        for name in ["fig2_cosn", "fig5_exp2", "fig2_onepct", "shade_blinn"] {
            let net = crate::netlist::load(name).unwrap();
            let draw = RandomDraw::new(&net);
            let width = draw.width();
            let (mut codes, mut reals) = (vec![0; 1000 * width], vec![0.0; 1000 * width]);
            draw.rows(&mut SplitMix64::new(5), &mut codes, &mut reals);
            let mut rng = SplitMix64::new(5);
            for i in 0..codes.len() {
                let (value, code) = draw.ports[i % width].draw(rng.next_f64());
                assert_eq!(
                    (reals[i].to_bits(), codes[i]),
                    (value.to_bits(), code),
                    "{name}"
                );
            }
        }
    }

    #[test]
    fn random_draws_give_the_general_values_and_codes() {
        for name in [
            "fig2_cosn",
            "fig5_exp2",
            "fig2_onepct",
            "cosn_visual",
            "shade_blinn",
        ] {
            let net = crate::netlist::load(name).unwrap();
            let draw = RandomDraw::new(&net);
            let mut rng = SplitMix64::new(17);
            for i in 0..100_000 {
                for (p, d) in draw.ports.iter().enumerate() {
                    let u = match i {
                        0 => 0.0,
                        1 => 1.0 - f64::EPSILON / 2.0,
                        _ => rng.next_f64(),
                    };
                    let (value, code) = general(&net, p, u);
                    assert_eq!(
                        d.value(u).to_bits(),
                        value.to_bits(),
                        "{name} port {p} u {u}"
                    );
                    assert_eq!(d.code(value), code, "{name} port {p} value {value}");
                    let (v, c) = d.draw(u);
                    assert_eq!((v.to_bits(), c), (value.to_bits(), code), "{name} port {p}");
                    // Halfway between codes, and outside the range.
                    let lsb = d.format.lsb();
                    let port = &net.inputs[p];
                    for v in [
                        value + lsb / 2.0,
                        value - lsb / 2.0,
                        port.min - lsb * u,
                        port.max + lsb * u,
                    ] {
                        let want = code_of(&net, p, v, None, true).unwrap().0;
                        assert_eq!(d.code(v), want, "{name} port {p} value {v}");
                    }
                }
            }
        }
    }
}
