//! Approximations of the specular term cos^n λ, as the paper and the methods it compares against
//! write them, in `f64` on real inputs (no fixed point): the models that glint's bit-exact
//! pipelines are compared with, and that `glint accuracy --claims` and `--plot` evaluate.
//!
//! Every function takes `t = cos λ` in [0, 1] and the shininess `n ≥ 0`.

use super::minimax::{fit_exp2, horner, ErrorKind, FitRequest};

/// Schlick (Graphics Gems IV, 1994): `t / (n − n·t + t)`. At t = 0 and n = 0 it is 0/0; glint
/// gives 1 there, the limit along t → 0 at n = 0.
pub fn schlick(t: f64, n: f64) -> f64 {
    let denominator = n - n * t + t;
    if denominator == 0.0 {
        1.0
    } else {
        t / denominator
    }
}

/// Lyon (Apple TR 43, 1993), as glint reads it: cos^n = (1 − (1 − t))^n is approximated by
/// `(1 − n·(1 − t)/2^k)^(2^k)`, computed by k squarings (Lyon writes 1 − t = D²/2 with D = |N − H|
/// the chord, so that no angle is needed). The base is clamped at 0: past n·(1 − t) = 2^k the
/// squarings would make the highlight rise again, which no hardware of this kind lets through.
pub fn lyon(t: f64, n: f64, k: u32) -> f64 {
    let steps = f64::from(1u32 << k);
    let base = (1.0 - n * (1.0 - t) / steps).max(0.0);
    (0..k).fold(base, |v, _| v * v)
}

/// Romanyuk and Chornyi (2004): `cos^k(sqrt(n/k)·λ)` with λ = arccos t, the angle scaled so that
/// a low power of a cosine follows the high one. Past a scaled angle of π/2 the result is 0 (the
/// cosine's lobe has ended; for even k it would rise again).
pub fn romanyuk_chornyi(t: f64, n: f64, k: u32) -> f64 {
    if n == 0.0 {
        return 1.0;
    }
    let angle = (n / f64::from(k)).sqrt() * t.clamp(-1.0, 1.0).acos();
    if angle >= std::f64::consts::FRAC_PI_2 {
        0.0
    } else {
        angle.cos().powi(k as i32)
    }
}

/// One piece of a piecewise polynomial: `Σ c_k (x − origin)^k` on `lo < x ≤ hi`.
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    /// Open left end (−∞ for the last piece).
    pub lo: f64,
    /// Closed right end.
    pub hi: f64,
    /// Coefficients of `(x − origin)^k`.
    pub coefficients: Vec<f64>,
    /// Expansion point.
    pub origin: f64,
}

/// A piecewise polynomial approximation of 2^x for x ≤ 0, clamped at 0 from below.
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseExp2 {
    /// The pieces, right to left.
    pub pieces: Vec<Piece>,
}

impl PiecewiseExp2 {
    /// The approximation at `x` (0 left of the last piece or where it goes negative; for x > 0
    /// the first piece is extended).
    pub fn eval(&self, x: f64) -> f64 {
        let piece = self
            .pieces
            .iter()
            .find(|p| x > p.lo)
            .or(self.pieces.last().filter(|p| p.lo == f64::NEG_INFINITY));
        match piece {
            Some(p) => horner(&p.coefficients, x - p.origin).max(0.0),
            None => 0.0,
        }
    }

    /// cos^n as `2^(n·log2 t)` through this approximation (log2 exact).
    pub fn cos_pow(&self, t: f64, n: f64) -> f64 {
        if n == 0.0 {
            return self.eval(0.0);
        }
        if t <= 0.0 {
            return self.eval(f64::NEG_INFINITY);
        }
        self.eval(n * t.log2())
    }
}

fn line(lo: f64, hi: f64, a: f64, b: f64) -> Piece {
    Piece {
        lo,
        hi,
        coefficients: vec![b, a],
        origin: 0.0,
    }
}

/// The paper's equation (2), literally: five lines on (−0.5, 0], (−1, −0.5], (−2, −1], (−3, −2],
/// (−4, −3]; for x ≤ −4, where the paper gives nothing, glint's continuation of the table's
/// own pattern (as `pipelines/fig5_exp2.ron`): a = 0.031, b = 0.184, meeting the fifth line at
/// x = −4 and clamped at 0 (it reaches 0 at x = −5.94).
pub fn paper_table() -> PiecewiseExp2 {
    PiecewiseExp2 {
        pieces: vec![
            line(-0.5, 0.0, 0.585, 0.993),
            line(-1.0, -0.5, 0.413, 0.909),
            line(-2.0, -1.0, 0.248, 0.736),
            line(-3.0, -2.0, 0.124, 0.492),
            line(-4.0, -3.0, 0.062, 0.308),
            line(f64::NEG_INFINITY, -4.0, 0.031, 0.184),
        ],
    }
}

/// The boundaries of the paper's five pieces, right to left.
pub const PAPER_BREAKS: [f64; 6] = [0.0, -0.5, -1.0, -2.0, -3.0, -4.0];

/// Piecewise minimax polynomials on consecutive intervals, `breaks` right to left (e.g.
/// `[0, −2, −4]` for two pieces), each fitted on its own, expanded about its right end. Left of
/// the last break the last piece is extended to −∞ (clamped at 0) when `extend` is true.
pub fn refitted(
    breaks: &[f64],
    degree: usize,
    error: ErrorKind,
    extend: bool,
) -> Result<PiecewiseExp2, String> {
    let mut pieces = Vec::new();
    for pair in breaks.windows(2) {
        let (hi, lo) = (pair[0], pair[1]);
        let mut request = FitRequest::new(lo, hi, degree, error);
        request.origin = hi;
        let fit = fit_exp2(&request)?;
        pieces.push(Piece {
            lo,
            hi,
            coefficients: fit.coefficients,
            origin: hi,
        });
    }
    if extend {
        if let Some(last) = pieces.last_mut() {
            last.lo = f64::NEG_INFINITY;
        }
    }
    Ok(PiecewiseExp2 { pieces })
}

/// The paper's five lines refitted by glint's minimax fitter (relative error), with the same
/// continuation below −4 as [`paper_table`]: the fifth refitted line halved and shifted by an
/// octave, so it meets the fifth at −4.
pub fn paper_refitted() -> PiecewiseExp2 {
    let mut model =
        refitted(&PAPER_BREAKS, 1, ErrorKind::Relative, false).expect("the paper's intervals fit");
    let fifth = model.pieces[4].clone();
    // p5(x) = p4(x + 1) / 2: the same line an octave further down.
    model.pieces.push(Piece {
        lo: f64::NEG_INFINITY,
        hi: -4.0,
        coefficients: fifth.coefficients.iter().map(|c| c / 2.0).collect(),
        origin: fifth.origin - 1.0,
    });
    model
}

/// Range reduction: `2^x = 2^f · 2^i` with i = ⌈x⌉ and f = x − i in (−1, 0], `2^f` by one
/// polynomial on [−1, 0] (the paper's Fig. 4 idea, accurate for every x).
pub fn range_reduced(
    degree: usize,
    error: ErrorKind,
    octave: bool,
) -> Result<RangeReduced, String> {
    let mut request = FitRequest::new(-1.0, 0.0, degree, error);
    request.octave = octave;
    Ok(RangeReduced {
        coefficients: fit_exp2(&request)?.coefficients,
    })
}

/// 2^x by range reduction and one polynomial on [−1, 0].
#[derive(Clone, Debug, PartialEq)]
pub struct RangeReduced {
    /// Coefficients of f^k, f in (−1, 0].
    pub coefficients: Vec<f64>,
}

impl RangeReduced {
    /// The approximation at x.
    pub fn eval(&self, x: f64) -> f64 {
        if x == f64::NEG_INFINITY {
            return 0.0;
        }
        let i = x.ceil();
        horner(&self.coefficients, x - i) * i.exp2()
    }

    /// cos^n as `2^(n·log2 t)` through this approximation.
    pub fn cos_pow(&self, t: f64, n: f64) -> f64 {
        if n == 0.0 {
            return self.eval(0.0);
        }
        if t <= 0.0 {
            return 0.0;
        }
        self.eval(n * t.log2())
    }
}

/// The cosine at the specular lobe's inflection point, where d²/dλ² cos^n λ = 0: tan²λ = 1/(n−1),
/// so cos λ = sqrt((n − 1)/n) (n > 1).
pub fn inflection_cos(n: f64) -> f64 {
    ((n - 1.0) / n).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn schlick_by_hand() {
        // t = 0.5, n = 2: 0.5 / (2 − 1 + 0.5) = 1/3; exact 0.25.
        assert!(close(schlick(0.5, 2.0), 1.0 / 3.0, 1e-15));
        assert_eq!(schlick(1.0, 1000.0), 1.0);
        assert_eq!(schlick(0.0, 5.0), 0.0);
        assert_eq!(schlick(0.0, 0.0), 1.0);
        // n = 1 is exact: t / (1 − t + t) = t.
        assert!(close(schlick(0.3, 1.0), 0.3, 1e-15));
    }

    #[test]
    fn lyon_by_hand() {
        // k = 3: (1 − 10·0.01/8)^8 = 0.9875^8 = 0.904267317; exact 0.99^10 = 0.904382075.
        assert!(close(lyon(0.99, 10.0, 3), 0.904_267_317_000_962, 1e-15));
        // k = 4 squares four times: (1 − 2·0.5/16)^16 = (15/16)^16 = 0.356074130.
        assert!(close(lyon(0.5, 2.0, 4), 0.356_074_130_451_792_8, 1e-15));
        // Past n(1 − t) = 2^k the base clamps at 0.
        assert_eq!(lyon(0.9, 100.0, 3), 0.0);
        assert_eq!(lyon(1.0, 1000.0, 4), 1.0);
    }

    #[test]
    fn romanyuk_chornyi_by_hand() {
        // n = k: cos^k(λ) itself.
        assert!(close(romanyuk_chornyi(0.8, 4.0, 4), 0.8f64.powi(4), 1e-15));
        // n = 8, k = 2: cos²(2λ) = (2t² − 1)², t = 0.9: (1.62 − 1)² = 0.3844.
        assert!(close(romanyuk_chornyi(0.9, 8.0, 2), 0.3844, 1e-12));
        // Past a scaled angle of π/2: 0. t = 0: λ = π/2, any n > k scales past it.
        assert_eq!(romanyuk_chornyi(0.0, 16.0, 8), 0.0);
        assert_eq!(romanyuk_chornyi(0.3, 0.0, 2), 1.0);
    }

    #[test]
    fn the_paper_table_literally() {
        let p = paper_table();
        assert_eq!(p.eval(0.0), 0.993);
        assert!(close(p.eval(-0.25), 0.993 - 0.585 * 0.25, 1e-15));
        assert!(close(p.eval(-0.5), 0.909 - 0.413 * 0.5, 1e-15)); // −0.5 belongs to the second piece
        assert!(close(p.eval(-3.5), 0.308 - 0.062 * 3.5, 1e-15));
        // The continuation meets the fifth line at −4 and reaches 0 at −5.94.
        assert!(close(p.eval(-4.0), 0.308 - 0.248, 1e-15));
        assert!(close(0.184 - 0.031 * 4.0, 0.06, 1e-15));
        assert_eq!(p.eval(-6.0), 0.0);
        assert_eq!(p.eval(f64::NEG_INFINITY), 0.0);
        // cos^n at t = 0.9, n = 3: x = 3·log2 0.9 = −0.456; first piece.
        let x = 3.0 * 0.9f64.log2();
        assert!(close(p.cos_pow(0.9, 3.0), 0.993 + 0.585 * x, 1e-15));
        assert_eq!(p.cos_pow(0.0, 5.0), 0.0);
    }

    #[test]
    fn refitted_pieces_beat_the_printed_ones() {
        let printed = paper_table();
        let refit = paper_refitted();
        let worst = |m: &PiecewiseExp2, lo: f64, hi: f64| {
            (0..=20000)
                .map(|i| lo + (hi - lo) * i as f64 / 20000.0)
                .filter(|&x| x > lo)
                .map(|x| (m.eval(x) / x.exp2() - 1.0).abs())
                .fold(0.0, f64::max)
        };
        for pair in PAPER_BREAKS.windows(2) {
            let (hi, lo) = (pair[0], pair[1]);
            assert!(worst(&refit, lo, hi) < worst(&printed, lo, hi));
        }
        // An octave's best line has 2.98 %; a half-octave's 0.76 %.
        assert!(close(worst(&refit, -2.0, -1.0), 0.029_822, 2e-6));
        // The continuation is the fifth line an octave down: it meets it at −4.
        assert!(close(
            refit.eval(-4.0),
            refit.pieces[4].coefficients[0] - refit.pieces[4].coefficients[1],
            1e-12
        ));
    }

    #[test]
    fn range_reduction_is_accurate_everywhere() {
        let r = range_reduced(2, ErrorKind::Relative, false).unwrap();
        for x in [-0.1, -0.9, -3.3, -7.999, -20.5] {
            assert!((r.eval(x) / x.exp2() - 1.0).abs() < 0.0018, "x = {x}");
        }
        assert_eq!(r.eval(f64::NEG_INFINITY), 0.0);
    }

    #[test]
    fn inflection_by_hand() {
        // n = 2: cos² λ'' = 2cos2λ → 0 at λ = 45°.
        assert!(close(
            inflection_cos(2.0),
            std::f64::consts::FRAC_1_SQRT_2,
            1e-15
        ));
    }
}
