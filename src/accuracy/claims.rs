//! The paper's numerical claims, each measured by glint: the model in real arithmetic and, where
//! a shipped pipeline implements it, the bit-exact pipeline. Where the paper's text is
//! ambiguous, each claim says how glint reads it.

use super::{measure, Backend, Options};
use crate::error::Result;
use crate::reference::minimax::{fit_exp2, horner, ErrorKind, FitRequest};
use crate::reference::models::{self, inflection_cos, schlick, PiecewiseExp2};
use serde::Serialize;

/// One claim beside its measurement.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Claim {
    /// What the paper says.
    pub paper: String,
    /// How glint reads and measures it.
    pub reading: String,
    /// The claimed figure.
    pub claimed: f64,
    /// glint's figure (same unit as `claimed`).
    pub measured: f64,
    /// `relative` (a fraction, printed as %), `absolute` or `bits`.
    pub unit: &'static str,
    /// Everything glint measured for it, as text.
    pub detail: String,
    /// Whether the measurement bears the claim out.
    pub holds: bool,
}

/// Points per unit of x in dense scans of a model.
const DENSITY: f64 = 200_000.0;

/// Largest |g(x)| over `[lo, hi]` on a dense grid: the supremum over (lo, hi] of a continuous g.
fn sup(g: &dyn Fn(f64) -> f64, lo: f64, hi: f64) -> (f64, f64) {
    let steps = ((hi - lo) * DENSITY).ceil() as usize;
    (0..=steps)
        .map(|i| lo + (hi - lo) * i as f64 / steps as f64)
        .map(|x| (g(x).abs(), x))
        .fold((0.0, lo), |a, b| if b.0 > a.0 { b } else { a })
}

/// Largest relative error of each piece of a 2^x model against 2^x over its own closed
/// interval (each piece's own polynomial, also at its open end: the supremum).
fn piece_errors(model: &PiecewiseExp2) -> Vec<(f64, f64)> {
    model
        .pieces
        .iter()
        .filter(|p| p.lo.is_finite())
        .map(|p| {
            sup(
                &|x| horner(&p.coefficients, x - p.origin) / x.exp2() - 1.0,
                p.lo,
                p.hi,
            )
        })
        .collect()
}

fn percent(v: f64) -> String {
    format!("{:.3} %", 100.0 * v)
}

/// Largest relative error of a 2^x pipeline over its x codes in `lo < x ≤ hi`.
fn pipeline_exp2(name: &str, backend: &dyn Backend, lo: f64, hi: f64) -> Result<f64> {
    let net = crate::netlist::load(name)?;
    let report = measure(&net, backend, &Options::default(), None)?;
    let slice = &report.kept[0];
    Ok(slice
        .inner
        .iter()
        .zip(&slice.output)
        .filter(|(&x, _)| x > lo && x <= hi)
        .map(|(&x, &y)| (y / x.exp2() - 1.0).abs())
        .fold(0.0, f64::max))
}

/// Every claim, measured. The end-to-end claim sweeps `fig2_cosn` over every input code.
pub fn claims(
    backend: &dyn Backend,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Vec<Claim>> {
    let mut out = model_claims(backend)?;
    out.push(end_to_end(backend, progress)?);
    Ok(out)
}

/// The claims about the approximations and the ROM (quick: no cos^n sweep).
pub fn model_claims(backend: &dyn Backend) -> Result<Vec<Claim>> {
    let mut out = Vec::new();
    let table = models::paper_table();
    let printed = [
        (0.0, -0.5, 0.585, 0.993, 0.00845),
        (-0.5, -1.0, 0.413, 0.909, 0.00845),
        (-1.0, -2.0, 0.248, 0.736, 0.03816),
        (-2.0, -3.0, 0.124, 0.492, 0.03816),
        (-3.0, -4.0, 0.062, 0.308, 0.03816),
    ];
    let table_errors = piece_errors(&table);
    for (i, (hi, lo, a, b, claimed)) in printed.into_iter().enumerate() {
        let (model, at) = table_errors[i];
        let bit_exact = pipeline_exp2("fig5_exp2", backend, lo, hi)?;
        let best = fit_exp2(&FitRequest::new(lo, hi, 1, ErrorKind::Relative))
            .map_err(crate::error::Error::new)?;
        out.push(Claim {
            paper: format!(
                "eq. (2): {a}·x + {b} on ({lo}, {hi}], δ < {}",
                percent(claimed)
            ),
            reading: "δ = max |p(x)/2^x − 1| over the interval, coefficients as printed".into(),
            claimed,
            measured: model,
            unit: "relative",
            detail: format!(
                "{} {}; fig5_exp2 (its corrected table) bit-exact {}; the best line there (minimax) {}",
                percent(model),
                if at == lo {
                    format!("as x → {lo}")
                } else {
                    format!("at x = {at:.4}")
                },
                percent(bit_exact),
                percent(best.max_error)
            ),
            holds: model < claimed,
        });
    }

    // Two second-degree segments on [−4, 0].
    let free = models::refitted(&[0.0, -2.0, -4.0], 2, ErrorKind::Relative, false)
        .map_err(crate::error::Error::new)?;
    let free_error = piece_errors(&free).iter().map(|e| e.0).fold(0.0, f64::max);
    let mut joined_request = FitRequest::new(-2.0, 0.0, 2, ErrorKind::Relative);
    joined_request.octave = true;
    let joined = fit_exp2(&joined_request).map_err(crate::error::Error::new)?;
    let cheb2 = pipeline_exp2("exp2_cheb2", backend, -4.0, 0.0)?;
    out.push(Claim {
        paper: "second-degree Chebyshev polynomials, two segments on [−4, 0]: δ ≤ 2.4 %".into(),
        reading: "segments (−2, 0] and (−4, −2], each the minimax quadratic in relative error".into(),
        claimed: 0.024,
        measured: free_error,
        unit: "relative",
        detail: format!(
            "{} (but a 2.7 % step where they meet at −2); constrained to join, {}; exp2_cheb2 bit-exact {}",
            percent(free_error),
            percent(joined.max_error),
            percent(cheb2)
        ),
        holds: free_error <= 0.024 && joined.max_error <= 0.024,
    });

    // Schlick up to the inflection point.
    let mut worst = (0.0, 0.0);
    for n in 2..=1000 {
        let n = f64::from(n);
        let t_inflection = inflection_cos(n);
        let e = (0..=2000)
            .map(|i| t_inflection + (1.0 - t_inflection) * f64::from(i) / 2000.0)
            .map(|t| (schlick(t, n) / t.powf(n) - 1.0).abs())
            .fold(0.0, f64::max);
        if e > worst.0 {
            worst = (e, n);
        }
    }
    // Where, for n = 1000, Schlick's error first reaches 12 %.
    let n = 1000.0;
    let twelve = (0..=200_000)
        .map(|i| 1.0 - i as f64 * 1e-7)
        .find(|&t| schlick(t, n) / t.powf(n) - 1.0 >= 0.12)
        .map(|t| t.powf(n))
        .unwrap_or(0.0);
    out.push(Claim {
        paper: "Schlick's t/(n − n·t + t): relative error up to ~12 % before the BRDF's inflection point".into(),
        reading: "max relative error vs cos^n for cos from 1 down to the inflection point, cos = √((n−1)/n), every n 2..1000".into(),
        claimed: 0.12,
        measured: worst.0,
        unit: "relative",
        detail: format!(
            "{} (n = {}, rising with n to its limit (2/3)·√e − 1 = 9.92 %); 12 % is reached just past the inflection, at cos^n = {:.3} (inflection at {:.3}, n = 1000)",
            percent(worst.0),
            worst.1,
            twelve,
            (999.0f64 / 1000.0).powf(500.0)
        ),
        holds: (worst.0 - 0.12).abs() <= 0.005,
    });

    // 0.497 x + 0.977 on [−1, 0].
    let (abs_error, at) = sup(&|x: f64| 0.497 * x + 0.977 - x.exp2(), -1.0, 0.0);
    let best = fit_exp2(&FitRequest::new(-1.0, 0.0, 1, ErrorKind::Absolute))
        .map_err(crate::error::Error::new)?;
    out.push(Claim {
        paper: "0.497·x + 0.977 approximates 2^x with max absolute error 0.022".into(),
        reading: "over [−1, 0] (the one line the text uses for the first interval's slope)".into(),
        claimed: 0.022,
        measured: abs_error,
        unit: "absolute",
        detail: format!(
            "{abs_error:.5} at x = {at:.3}; the best line, {:.4}·x + {:.5}, has {:.5}",
            best.coefficients[1], best.coefficients[0], best.max_error
        ),
        holds: abs_error <= 0.022,
    });

    // ROM sampling: 240 + 495 samples for 0.5 %.
    let (rom_error, rom_at) = paper_rom_error(240, 495);
    let fine_needed = fine_samples_needed();
    out.push(Claim {
        paper: "ROM of log2(cos): 240 samples on [0.99375, 1] and 495 on [0, 0.99375] give δ = 0.5 %".into(),
        reading: "δ = max relative error of the log2 the ROM returns (the nearest of uniformly spaced samples in each sub-interval) against log2 of every u1.15 cosine code (but those whose nearest sample is cos = 0)".into(),
        claimed: 0.005,
        measured: rom_error,
        unit: "relative",
        detail: format!(
            "{} at cos = {rom_at:.6}: near cos = 1 log2 → 0, so a relative error needs a sample at every code there ({fine_needed} codes in [0.99375, 1]); no uniform step on [0, 0.99375] reaches 0.5 % next to 0.99375 with fewer than {} samples",
            percent(rom_error),
            coarse_samples_needed(0.005)
        ),
        holds: rom_error <= 0.005,
    });

    // Bits per sample.
    let k = |delta: f64| (-(delta * 0.99375f64.log2().abs()).log2()).floor();
    out.push(Claim {
        paper: "bits per ROM sample: k = 10 for δ = 1 %, k = 12 for δ = 0.5 %".into(),
        reading: "the paper's k ≤ ⌊−log2(δ·|log2 cos f|)⌋, which gives k(δ/2) = k(δ) + 1 for any f, so 10 and 12 cannot both follow from it; glint evaluates it at the sub-interval boundary cos f = 0.99375".into(),
        claimed: 12.0,
        measured: k(0.005),
        unit: "bits",
        detail: format!("k = {} for 1 %, {} for 0.5 %", k(0.01), k(0.005)),
        holds: k(0.01) == 10.0 && k(0.005) == 12.0,
    });

    Ok(out)
}

/// The end-to-end claim: fig2_cosn over every input code.
pub fn end_to_end(
    backend: &dyn Backend,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Claim> {
    let net = crate::netlist::load("fig2_cosn")?;
    let report = measure(&net, backend, &Options::default(), progress)?;
    let w = &report.over_reals.max_rel_highlight;
    let formula = (0.497 * 0.75f64.log2().abs() * 0.01 + 0.022) / 0.75;
    Ok(Claim {
        paper: "end to end, where cos^n falls from 1 to 0.75, the relative error stays below 4 % (δ1 = 1 %)".into(),
        reading: "fig2_cosn bit-exact, every n 0..=1000 and every cosine code, at the code and ± ½ LSB".into(),
        claimed: 0.04,
        measured: w.error,
        unit: "relative",
        detail: format!(
            "{} at cos = {:.7}, n = {}; the paper's own bound (0.497·n·δ1·|log2 cos| + 0.022)/cos^n gives {} at most",
            percent(w.error),
            w.inputs[0],
            w.inputs[1],
            percent(formula)
        ),
        holds: w.error < 0.04,
    })
}

/// Codes of a u1.15 cosine in [0.99375, 1].
fn fine_samples_needed() -> usize {
    (0..=32768)
        .filter(|&c| f64::from(c) / 32768.0 >= 0.99375)
        .count()
}

/// Fewest uniformly spaced samples on [0, 0.99375] (nearest sample read) giving relative error
/// `delta` at every u1.15 code there: the binding point is next to 0.99375, where
/// |log2(c + h/2) − log2 c| ≤ δ·|log2 c| needs h ≤ 2δ·c·|ln c|.
fn coarse_samples_needed(delta: f64) -> usize {
    let c: f64 = 0.99375;
    let step = 2.0 * delta * c * c.ln().abs();
    (c / step).ceil() as usize + 1
}

/// The paper's ROM layout read as uniformly spaced samples (both ends included) and a nearest
/// sample lookup: the largest relative error of log2 over every u1.15 cosine code in (0, 1)
/// whose nearest sample is not cos = 0 (log2 = −∞ there).
fn paper_rom_error(fine: usize, coarse: usize) -> (f64, f64) {
    let boundary = 0.99375;
    let coarse_step = boundary / (coarse - 1) as f64;
    let nearest = |c: f64, lo: f64, hi: f64, count: usize| {
        let step = (hi - lo) / (count - 1) as f64;
        lo + ((c - lo) / step).round() * step
    };
    (1..32768)
        .map(|code| f64::from(code) / 32768.0)
        .filter(|&c| c >= coarse_step / 2.0)
        .map(|c| {
            let sample = if c >= boundary {
                nearest(c, boundary, 1.0, fine)
            } else {
                nearest(c, 0.0, boundary, coarse).max(f64::MIN_POSITIVE)
            };
            (((sample.log2() - c.log2()) / c.log2()).abs(), c)
        })
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_claims_measured() {
        let claims = model_claims(&crate::accuracy::SimBackend).unwrap();
        let figures: Vec<(f64, bool)> = claims.iter().map(|c| (c.measured, c.holds)).collect();
        let want = [
            (0.009_343, false), // 0.585x + 0.993: 0.934 % > 0.845 %
            (0.008_000, true),  // 0.413x + 0.909: 0.800 %
            (0.040_000, false), // the last three lines: 4.0 % > 3.816 %
            (0.040_000, false),
            (0.040_000, false),
            (0.013_566, true),  // two minimax quadratics: 1.357 % <= 2.4 %
            (0.099_148, false), // Schlick to the inflection: 9.9 %, not 12 %
            (0.023_000, false), // 0.497x + 0.977: 0.0230 > 0.022
            (0.143_1, false),   // 240 + 495 samples: 14 % at a u1.15 code
            (14.0, false),      // k = 13 and 14 bits, not 10 and 12
        ];
        assert_eq!(figures.len(), want.len());
        for (i, ((got, holds), (value, verdict))) in figures.iter().zip(want).enumerate() {
            assert!(
                (got - value).abs() <= 5e-4 * value,
                "claim {}: {got} vs {value}",
                i + 1
            );
            assert_eq!(*holds, verdict, "claim {}", i + 1);
        }
    }

    #[test]
    fn rom_readings() {
        assert_eq!(fine_samples_needed(), 205);
        // h ≤ 2·0.005·0.99375·0.00627 = 6.23e−5: about 16 000 samples.
        let n = coarse_samples_needed(0.005);
        assert!((15_900..16_100).contains(&n), "{n}");
        let (e, at) = paper_rom_error(240, 495);
        assert!(e > 0.05, "{e} at {at}");
    }
}
