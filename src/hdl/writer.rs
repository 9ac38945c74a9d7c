//! The writer of one module's body: its namespace, every declared vector and which of its bits
//! something reads (the rest go to the `unused` sink), and the text.

use super::names::Names;
use super::{concat, int_range, lit, pow2_lit, range, rom_module, slit, zeros, Limit, RomStyle};
use crate::format::{Format, Round};
use std::collections::HashMap;
use std::fmt::Write;

/// A declared vector and which of its bits something reads.
struct Tracked {
    width: u32,
    read: Vec<bool>,
}

/// A module body being written.
pub struct Writer {
    /// How ROMs are written.
    pub(crate) rom_style: RomStyle,
    /// Whether each ROM is a module of its own, instantiated in this one.
    pub(crate) rom_modules: bool,
    /// The module's namespace.
    pub(crate) names: Names,
    /// The design's (pipeline's) name, for comments.
    design: String,
    /// This module's name.
    module: String,
    tracked: HashMap<String, Tracked>,
    /// Declaration order of tracked identifiers, for a deterministic `unused` list.
    order: Vec<String>,
    /// The body's statements.
    pub(crate) body: String,
    /// Modules written beside this one (the ROMs when [`Writer::rom_modules`] is set).
    pub(crate) submodules: String,
}

impl Writer {
    /// A writer of module `module` of design `design`, its namespace `names` (ports claimed).
    pub(crate) fn new(
        design: &str,
        module: &str,
        names: Names,
        rom_style: RomStyle,
        rom_modules: bool,
    ) -> Writer {
        Writer {
            rom_style,
            rom_modules,
            names,
            design: design.to_string(),
            module: module.to_string(),
            tracked: HashMap::new(),
            order: Vec::new(),
            body: String::new(),
            submodules: String::new(),
        }
    }

    /// The design's name.
    pub(crate) fn design(&self) -> &str {
        &self.design
    }

    /// The module name of ROM `rom` of this design, when ROMs are modules of their own.
    pub(crate) fn rom_module(&self, rom: &str) -> String {
        rom_module(&self.module, rom)
    }

    pub(crate) fn track(&mut self, id: &str, width: u32) {
        self.tracked.insert(
            id.to_string(),
            Tracked {
                width,
                read: vec![false; width as usize],
            },
        );
        self.order.push(id.to_string());
    }

    pub(crate) fn width(&self, id: &str) -> u32 {
        self.tracked[id].width
    }

    /// Reads every bit of `id`.
    pub(crate) fn all(&mut self, id: &str) -> String {
        let t = self.tracked.get_mut(id).expect("declared");
        t.read.iter_mut().for_each(|b| *b = true);
        id.to_string()
    }

    /// Reads bits `hi..=lo` of `id`.
    pub(crate) fn bits(&mut self, id: &str, hi: u32, lo: u32) -> String {
        let t = self.tracked.get_mut(id).expect("declared");
        let width = t.width;
        assert!(hi < width && lo <= hi, "bits {hi}:{lo} of {id}");
        t.read[lo as usize..=hi as usize]
            .iter_mut()
            .for_each(|b| *b = true);
        if lo == 0 && hi + 1 == width {
            id.to_string()
        } else if hi == lo {
            format!("{id}[{hi}]")
        } else {
            format!("{id}[{hi}:{lo}]")
        }
    }

    /// The top bit of `id`.
    pub(crate) fn msb(&mut self, id: &str) -> String {
        let w = self.width(id);
        self.bits(id, w - 1, w - 1)
    }

    /// `n` copies of the top bit of `id`, or nothing.
    pub(crate) fn sign_copies(&mut self, id: &str, n: u32) -> Option<String> {
        (n > 0).then(|| {
            let msb = self.msb(id);
            if n == 1 {
                msb
            } else {
                format!("{{{n}{{{msb}}}}}")
            }
        })
    }

    /// `id`, a `width`-bit two's complement vector, sign-extended to `to` bits.
    pub(crate) fn sign_extend(&mut self, id: &str, to: u32) -> String {
        let w = self.width(id);
        assert!(to >= w);
        let copies = self.sign_copies(id, to - w);
        let whole = self.all(id);
        concat([copies, Some(whole)])
    }

    /// The integer the code on `id` stands for in format `f`, in `to` bits.
    pub(crate) fn int_of(&mut self, id: &str, f: Format, to: u32) -> String {
        if f.signed {
            self.sign_extend(id, to)
        } else {
            assert!(to >= f.width);
            let whole = self.all(id);
            concat([zeros(to - f.width), Some(whole)])
        }
    }

    /// The integer of `id` in format `f`, times 2^shift, in `to` bits.
    pub(crate) fn aligned(&mut self, id: &str, f: Format, shift: u32, to: u32) -> String {
        let int = self.int_of(id, f, to - shift);
        concat([Some(int), zeros(shift)])
    }

    /// Declares a helper vector for the component whose output is `owner`.
    pub(crate) fn helper(&mut self, owner: &str, what: &str, width: u32, signed: bool) -> String {
        let id = self.names.claim(&format!("{owner}__{what}"));
        let sign = if signed { "signed " } else { "" };
        let _ = writeln!(self.body, "    wire {sign}{}{id};", range(width));
        self.track(&id, width);
        id
    }

    pub(crate) fn assign(&mut self, lhs: &str, rhs: &str) {
        let _ = writeln!(self.body, "    assign {lhs} = {rhs};");
    }

    /// Emits `dest = limit(rescale(src))`: `src` holds a `width`-bit two's complement integer with
    /// `from_frac` fraction bits; the result is `out`'s code, rounded and limited as asked.
    /// This is `Format::requantize` (or `Sat::eval` with a clamp range) in gates.
    pub(crate) fn requantize(
        &mut self,
        dest: &str,
        src: &str,
        from_frac: i32,
        out: Format,
        round: Round,
        limit: Limit,
    ) {
        let width = self.width(src);
        let shift = from_frac - out.frac;
        let q = if shift > 0 {
            let shift = shift as u32;
            let (t, w1) = match round {
                Round::Truncate => {
                    let w1 = width.max(shift + 1);
                    if w1 == width {
                        (src.to_string(), w1)
                    } else {
                        let t = self.helper(dest, "ext", w1, false);
                        let ext = self.sign_extend(src, w1);
                        self.assign(&t, &ext);
                        (t, w1)
                    }
                }
                Round::HalfUp => {
                    let w1 = width.max(shift + 1) + 1;
                    let t = self.helper(dest, "round", w1, false);
                    let ext = self.sign_extend(src, w1);
                    self.assign(&t, &format!("{ext} + {}", pow2_lit(w1, shift - 1)));
                    (t, w1)
                }
            };
            let q = self.helper(dest, "q", w1 - shift, false);
            let kept = self.bits(&t, w1 - 1, shift);
            self.assign(&q, &kept);
            q
        } else if shift < 0 {
            let k = (-shift) as u32;
            let q = self.helper(dest, "q", width + k, false);
            let whole = self.all(src);
            self.assign(&q, &concat([Some(whole), zeros(k)]));
            q
        } else {
            src.to_string()
        };
        self.limit(dest, &q, out, limit);
    }

    /// Emits `dest = out's code of the integer on q`, limited as asked.
    pub(crate) fn limit(&mut self, dest: &str, q: &str, out: Format, limit: Limit) {
        let wq = self.width(q);
        let w = out.width;
        let (qmin, qmax) = int_range(wq);
        let code = |int: i128| lit(w, out.code_of(int) as i128);
        match limit {
            // Every value is out of range on one side: the output is a constant (and q is
            // left to the `unused` sink).
            Limit::Clamp { min, .. } if min > qmax => self.assign(dest, &code(min)),
            Limit::Clamp { max, .. } if max < qmin => self.assign(dest, &code(max)),
            _ => {
                let mut expr = if wq >= w {
                    self.bits(q, w - 1, 0)
                } else {
                    self.sign_extend(q, w)
                };
                if let Limit::Clamp { min, max } = limit {
                    if min > qmin {
                        expr = format!(
                            "($signed({q}) < {}) ? {} : {expr}",
                            slit(wq, min),
                            code(min)
                        );
                    }
                    if max < qmax {
                        expr = format!(
                            "($signed({q}) > {}) ? {} : {expr}",
                            slit(wq, max),
                            code(max)
                        );
                    }
                    self.all(q);
                }
                self.assign(dest, &expr);
            }
        }
    }

    /// The integer of a signal as a vector of its own: the signal itself when signed, else the
    /// code with a 0 above it.
    pub(crate) fn int_vector(&mut self, owner: &str, id: &str, f: Format) -> String {
        if f.signed {
            id.to_string()
        } else {
            let v = self.helper(owner, "int", f.width + 1, false);
            let int = self.int_of(id, f, f.width + 1);
            self.assign(&v, &int);
            v
        }
    }

    /// Ends the body: gathers every unread bit into the `unused` sink; gives the body and the
    /// modules written beside it.
    pub(crate) fn finish(mut self) -> (String, String) {
        let unused: Vec<String> = self
            .order
            .iter()
            .flat_map(|id| unread_ranges(id, &self.tracked[id]))
            .collect();
        if !unused.is_empty() {
            let sink = self.names.claim("unused");
            let _ = writeln!(
                self.body,
                "\n    // Bits computed but not read (Verilator's lint ignores names matching *unused*).\n    wire {sink};\n    assign {sink} = &{{1'b0, {}}};",
                unused.join(", ")
            );
        }
        (self.body, self.submodules)
    }
}

/// The contiguous runs of unread bits of a vector, as part-selects.
fn unread_ranges(id: &str, t: &Tracked) -> Vec<String> {
    let mut out = Vec::new();
    let mut i = 0usize;
    while i < t.read.len() {
        if t.read[i] {
            i += 1;
            continue;
        }
        let lo = i;
        while i < t.read.len() && !t.read[i] {
            i += 1;
        }
        let hi = i - 1;
        out.push(if t.width == 1 {
            id.to_string()
        } else if lo == hi {
            format!("{id}[{lo}]")
        } else {
            format!("{id}[{hi}:{lo}]")
        });
    }
    // Highest bits first reads naturally.
    out.reverse();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unread_bits_are_listed_as_ranges() {
        let t = Tracked {
            width: 8,
            read: vec![false, false, true, true, false, true, true, false],
        };
        assert_eq!(unread_ranges("x", &t), vec!["x[7]", "x[4]", "x[1:0]"]);
        let one = Tracked {
            width: 1,
            read: vec![false],
        };
        assert_eq!(unread_ranges("b", &one), vec!["b"]);
    }
}
