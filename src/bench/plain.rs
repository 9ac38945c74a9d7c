//! Hand-written Rust functions that compute, without any simulation, the same bits as the
//! shipped Fig. 2 and Fig. 5 pipelines deliver for a valid input: the ceiling a simulator of
//! those pipelines is measured against. The tables and coefficients are read from the
//! elaborated netlist (they are data); the arithmetic is written out by hand from the
//! pipeline files, and a test holds it to the simulator on many inputs.

use crate::component::Primitive;
use crate::netlist::Netlist;

/// The Fig. 5 block: 2^x by a six-segment piecewise-linear table, exactly 1 at x = 0.
#[derive(Clone, Debug)]
pub struct Exp2 {
    a: [u64; 6],
    b: [u64; 6],
}

/// The Fig. 2 block: cos^n = 2^(n·log2 cos).
#[derive(Clone, Debug)]
pub struct CosPow {
    rom_fine: Vec<u16>,
    rom_coarse: Vec<u16>,
    exp2: Exp2,
}

/// A hand-written function of a shipped pipeline.
#[derive(Clone, Debug)]
pub enum Plain {
    /// `fig2_cosn`.
    CosPow(CosPow),
    /// `fig5_exp2`.
    Exp2(Exp2),
}

fn code(net: &Netlist, name: &str) -> Option<u64> {
    let node = net.nodes.iter().find(|n| n.name == name)?;
    let Primitive::Const(c) = &node.kind else {
        return None;
    };
    Some(c.code)
}

fn rom(net: &Netlist, name: &str) -> Option<Vec<u16>> {
    let node = net.nodes.iter().find(|n| n.name == name)?;
    let Primitive::Rom(r) = &node.kind else {
        return None;
    };
    Some(r.words.iter().map(|&w| w as u16).collect())
}

impl Exp2 {
    fn from(net: &Netlist, prefix: &str) -> Option<Exp2> {
        let mut a = [0; 6];
        let mut b = [0; 6];
        for i in 0..6 {
            a[i] = code(net, &format!("{prefix}a{i}"))?;
            b[i] = code(net, &format!("{prefix}b{i}"))?;
        }
        Some(Exp2 { a, b })
    }

    /// 2^x for x an s4.12 code; the result is a u1.15 code.
    #[inline]
    pub fn eval(&self, x: u64) -> u64 {
        let x = x as u16 as i16 as i64; // s4.12
        if x == 0 {
            return 1 << 15; // the zero detect selects the constant 1
        }
        // thresholds -0.5, -1, -2, -3, -4 in s4.12
        let seg = if x > -2048 {
            0
        } else if x > -4096 {
            1
        } else if x > -8192 {
            2
        } else if x > -12288 {
            3
        } else if x > -16384 {
            4
        } else {
            5
        };
        let (a, b) = (self.a[seg] as i64, self.b[seg] as i64); // u0.16
                                                               // a·x: 28 fraction bits → s1.17, truncated, saturated
        let p = ((a * x) >> 11).clamp(-(1 << 17), (1 << 17) - 1);
        // b + p at 17 fraction bits → u1.15, half-up, saturated
        let y = ((b << 1) + p + 2) >> 2;
        y.clamp(0, 0xFFFF) as u64
    }
}

impl CosPow {
    /// cos^n for cos a u1.15 code and n a u10.0 code; the result is a u1.15 code.
    #[inline]
    pub fn eval(&self, cos: u64, n: u64) -> u64 {
        let d = 32768u64.wrapping_sub(cos) & 0xFFFF; // 1 − cos, u1.15, wrapping
        let log = if d < 256 {
            // s-5.17 (12 bits) → s4.17
            let w = self.rom_fine[(d & 0xFF) as usize] as i64;
            (w << 52) >> 52
        } else {
            // s4.12 → s4.17
            let w = self.rom_coarse[((d >> 6) & 0x1FF) as usize] as i64;
            ((w << 48) >> 48) << 5
        };
        // n · log2: 17 fraction bits → s4.12, half-up, saturated
        let x = ((n as i64 * log + 16) >> 5).clamp(-32768, 32767);
        self.exp2.eval(x as u64 & 0xFFFF)
    }
}

impl Plain {
    /// The hand-written function of a shipped pipeline, if there is one for it.
    pub fn of(net: &Netlist) -> Option<Plain> {
        match net.name.as_str() {
            "fig2_cosn" => Some(Plain::CosPow(CosPow {
                rom_fine: rom(net, "rom_fine")?,
                rom_coarse: rom(net, "rom_coarse")?,
                exp2: Exp2::from(net, "exp2.")?,
            })),
            "fig5_exp2" => Some(Plain::Exp2(Exp2::from(net, "")?)),
            _ => None,
        }
    }

    /// The output code of every row of `codes` (`rows × inputs`, in the netlist's input
    /// order), written to `out`.
    pub fn eval_rows(&self, codes: &[u64], out: &mut [u64]) {
        match self {
            Plain::CosPow(f) => {
                for (row, y) in codes.chunks_exact(2).zip(out) {
                    *y = f.eval(row[0], row[1]);
                }
            }
            Plain::Exp2(f) => {
                for (&x, y) in codes.iter().zip(out) {
                    *y = f.eval(x);
                }
            }
        }
    }
}
