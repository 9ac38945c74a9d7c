//! Exact functions a pipeline approximates, evaluated in `f64` on the real inputs given (before
//! any quantisation), so that errors include the input's own rounding; the approximations the
//! paper compares ([`models`]); and the minimax fitter for 2^x ([`minimax`]).

pub mod minimax;
pub mod models;
pub mod shade;

use serde::Deserialize;

/// An exact function, as a pipeline file names it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ReferenceDesc {
    /// `CosPow(cos: "cos", n: "n", out: "spec")`: out ≈ cos^n.
    CosPow {
        /// Input port holding the cosine.
        cos: String,
        /// Input port holding the exponent.
        n: String,
        /// Output port holding the result.
        out: String,
        /// Declared largest relative error where cos^n ≥ 0.75 (see [`Targets`]).
        #[serde(default)]
        max_rel_highlight: Option<f64>,
        /// Declared largest relative error where cos^n ≥ 1/16.
        #[serde(default)]
        max_rel_visible: Option<f64>,
    },
    /// `Shade(model: Blinn, max_levels: 4)`: the outputs `r`, `g`, `b` ≈ the 8-bit codes of the
    /// shading formula ([`shade`]) of the inputs named in [`shade::INPUTS`].
    Shade {
        /// Blinn or Phong.
        model: shade::Model,
        /// Declared largest error in 8-bit levels over `glint accuracy`'s shading grid.
        #[serde(default)]
        max_levels: Option<f64>,
    },
    /// `Exp2(x: "x", out: "y")`: out ≈ 2^x.
    Exp2 {
        /// Input port holding x.
        x: String,
        /// Output port holding the result.
        out: String,
        /// Declared largest relative error where cos^n ≥ 0.75 (see [`Targets`]).
        #[serde(default)]
        max_rel_highlight: Option<f64>,
        /// Declared largest relative error where cos^n ≥ 1/16.
        #[serde(default)]
        max_rel_visible: Option<f64>,
    },
}

/// Accuracy figures a pipeline declares it meets, over reals (each input code and code ± ½ LSB),
/// written beside the reference's ports: `CosPow(cos: "cos", n: "n", out: "spec",
/// max_rel_highlight: 0.04)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Targets {
    /// Largest relative error where the exact value is ≥ 0.75.
    pub max_rel_highlight: Option<f64>,
    /// Largest relative error where the exact value is ≥ 1/16.
    pub max_rel_visible: Option<f64>,
}

impl Targets {
    /// True when no figure is declared.
    pub fn is_empty(&self) -> bool {
        self.max_rel_highlight.is_none() && self.max_rel_visible.is_none()
    }
}

/// An exact function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    /// cos^n, with cos^0 = 1 (also for cos = 0).
    CosPow,
    /// 2^x.
    Exp2,
    /// The shading formula's 8-bit codes, one output per channel.
    Shade(shade::Model),
}

impl Function {
    /// The function at its arguments, in the order the description names them.
    /// Its first (for cos^n and 2^x its only) output.
    pub fn eval(self, args: &[f64]) -> f64 {
        self.eval_output(args, 0)
    }

    /// Its output `k`, in the order of the reference's output ports.
    pub fn eval_output(self, args: &[f64], k: usize) -> f64 {
        match self {
            Function::CosPow => cos_pow(args[0], args[1]),
            Function::Exp2 => args[0].exp2(),
            Function::Shade(model) => shade::exact_code(model, args, k),
        }
    }

    /// Every output at once into `out` (one per output port): [`Function::eval_output`]'s
    /// values, with what the outputs share (a shading formula's intensities) computed once.
    #[inline]
    pub fn eval_all(self, args: &[f64], out: &mut [f64]) {
        match self {
            Function::Shade(model) => {
                let intensities = shade::intensities(model, args);
                for (out, intensity) in out.iter_mut().zip(intensities) {
                    *out = shade::code(intensity);
                }
            }
            _ => {
                for (k, out) in out.iter_mut().enumerate() {
                    *out = self.eval_output(args, k);
                }
            }
        }
    }

    /// How reports write it.
    pub fn label(self) -> &'static str {
        match self {
            Function::CosPow => "cos^n",
            Function::Exp2 => "2^x",
            Function::Shade(shade::Model::Blinn) => "Blinn shading",
            Function::Shade(shade::Model::Phong) => "Phong shading",
        }
    }
}

impl ReferenceDesc {
    /// The function, its argument ports in order, and its output ports.
    pub fn parts(&self) -> (Function, Vec<&str>, Vec<&str>) {
        match self {
            ReferenceDesc::CosPow { cos, n, out, .. } => {
                (Function::CosPow, vec![cos, n], vec![out])
            }
            ReferenceDesc::Exp2 { x, out, .. } => (Function::Exp2, vec![x], vec![out]),
            ReferenceDesc::Shade { model, .. } => (
                Function::Shade(*model),
                shade::INPUTS.to_vec(),
                shade::OUTPUTS.to_vec(),
            ),
        }
    }

    /// The largest error in 8-bit levels declared (shading references).
    pub fn max_levels(&self) -> Option<f64> {
        match *self {
            ReferenceDesc::Shade { max_levels, .. } => max_levels,
            _ => None,
        }
    }

    /// The accuracy figures declared.
    pub fn targets(&self) -> Targets {
        match *self {
            ReferenceDesc::CosPow {
                max_rel_highlight,
                max_rel_visible,
                ..
            }
            | ReferenceDesc::Exp2 {
                max_rel_highlight,
                max_rel_visible,
                ..
            } => Targets {
                max_rel_highlight,
                max_rel_visible,
            },
            ReferenceDesc::Shade { .. } => Targets::default(),
        }
    }
}

/// Exact cos^n in `f64`; cos^0 = 1 for every cosine.
pub fn cos_pow(cos: f64, n: f64) -> f64 {
    if n == 0.0 {
        1.0
    } else {
        cos.powf(n)
    }
}

/// A cheap upper bound on log2 of [`cos_pow`], rounding included, for `cos` in [0, 1] and
/// `n` ≥ 0 (+∞ elsewhere, where it bounds nothing): cos^n ≤ e^(n·(cos − 1)), as
/// ln c ≤ c − 1. The constant is loosened by 2^-40 of itself, far more than the products'
/// rounding.
#[inline(always)]
pub fn cos_pow_log2_bound(cos: f64, n: f64) -> f64 {
    if (0.0..=1.0).contains(&cos) && n >= 0.0 {
        n * (cos - 1.0) * LOOSE_LOG2_E
    } else {
        f64::INFINITY
    }
}

/// An upper bound on log2 of 2^`x`, rounding included: `x`, a negative one loosened by
/// 2^-40 of itself.
#[inline(always)]
pub fn exp2_log2_bound(x: f64) -> f64 {
    (x * LOOSE).max(x)
}

/// 1 − 2^-40: a negative bound times this is a little higher, whatever the rounding.
const LOOSE: f64 = 1.0 - 1.0 / (1u64 << 40) as f64;
const LOOSE_LOG2_E: f64 = std::f64::consts::LOG2_E * LOOSE;

/// A pipeline's reference bound to its ports.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// The exact function.
    pub function: Function,
    /// Input port index of each argument.
    pub args: Vec<usize>,
    /// Output port index of the approximated result (the first, for several).
    pub out: usize,
    /// Output port index of every result, in the function's output order.
    pub outs: Vec<usize>,
    /// The accuracy figures it declares.
    pub targets: Targets,
    /// The largest error in 8-bit levels it declares (shading).
    pub max_levels: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_functions() {
        assert_eq!(cos_pow(0.0, 0.0), 1.0);
        assert_eq!(cos_pow(0.0, 3.0), 0.0);
        assert_eq!(cos_pow(0.5, 2.0), 0.25);
        assert_eq!(Function::Exp2.eval(&[-3.0]), 0.125);
        assert_eq!(Function::CosPow.eval(&[1.0, 1000.0]), 1.0);
    }
}
