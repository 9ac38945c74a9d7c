//! Minimax polynomial fits by the Remez exchange algorithm: the polynomial of a given degree
//! whose largest error over an interval is the smallest possible, under absolute error
//! `p(x) − f(x)` or relative error `(p(x) − f(x)) / f(x)`.
//!
//! The best fit's error equioscillates: it reaches its maximum magnitude with alternating signs
//! at `degree + 2` points (Chebyshev's alternation theorem). Remez's algorithm solves for a
//! polynomial that levels the error on a reference set of that many points, moves the reference
//! to the error's extrema, and repeats until the levelled error and the true maximum agree.
//!
//! An optional octave constraint, `p(lo) = p(hi) · 2^(lo − hi)`, makes copies of the polynomial
//! scaled by powers of two join without a step where range reduction puts them side by side
//! (2^x = 2^f · 2^i). It ties the error at both ends together, which the exchange cannot handle;
//! that fit is found by Lawson's algorithm instead.

use serde::{Deserialize, Serialize};

/// Which error a fit minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
pub enum ErrorKind {
    /// `p(x) − f(x)`.
    Absolute,
    /// `(p(x) − f(x)) / f(x)`.
    Relative,
}

/// What to fit: a polynomial of `degree` in `(x − origin)` over `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitRequest {
    /// Left end of the interval.
    pub lo: f64,
    /// Right end of the interval.
    pub hi: f64,
    /// Polynomial degree, 1..=3.
    pub degree: usize,
    /// The error minimised.
    pub error: ErrorKind,
    /// The point the polynomial is expanded about: `p(x) = Σ c_k (x − origin)^k`.
    pub origin: f64,
    /// Constrain `p(lo) = p(hi) · 2^(lo − hi)`.
    pub octave: bool,
}

impl FitRequest {
    /// An unconstrained fit about 0.
    pub fn new(lo: f64, hi: f64, degree: usize, error: ErrorKind) -> FitRequest {
        FitRequest {
            lo,
            hi,
            degree,
            error,
            origin: 0.0,
            octave: false,
        }
    }
}

/// A fitted polynomial and its error.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Approximation {
    /// `c_k` of `(x − origin)^k`, k = 0..=degree.
    pub coefficients: Vec<f64>,
    /// The expansion point.
    pub origin: f64,
    /// Largest error magnitude over the interval (measured on a fine grid and at the extrema).
    pub max_error: f64,
    /// The error's extrema, where it equioscillates, in increasing x.
    pub extrema: Vec<f64>,
    /// The signed error at each extremum.
    pub extrema_errors: Vec<f64>,
    /// Exchange iterations used.
    pub iterations: usize,
}

impl Approximation {
    /// The polynomial at `x`.
    pub fn eval(&self, x: f64) -> f64 {
        horner(&self.coefficients, x - self.origin)
    }
}

/// `Σ c_k t^k`.
pub fn horner(coefficients: &[f64], t: f64) -> f64 {
    coefficients.iter().rev().fold(0.0, |acc, &c| acc * t + c)
}

/// Points on the dense grid the error's extrema are searched on.
const GRID: usize = 4096;
/// Exchange iterations before giving up.
const MAX_ITERATIONS: usize = 60;
/// The reference's errors agree with the maximum to this relative tolerance at convergence.
const TOLERANCE: f64 = 1e-11;

/// The best polynomial for `f` under `request`.
pub fn fit(f: &dyn Fn(f64) -> f64, request: &FitRequest) -> Result<Approximation, String> {
    let FitRequest {
        lo,
        hi,
        degree,
        error,
        origin,
        octave,
    } = *request;
    if !(1..=3).contains(&degree) {
        return Err(format!("degree {degree} is outside 1..=3"));
    }
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(format!(
            "the interval [{lo}, {hi}] must be finite and non-empty"
        ));
    }
    if !origin.is_finite() {
        return Err("the origin must be a finite number".into());
    }
    let weight = |x: f64| match error {
        ErrorKind::Absolute => 1.0,
        ErrorKind::Relative => 1.0 / f(x),
    };
    if error == ErrorKind::Relative {
        for i in 0..=GRID {
            let x = lo + (hi - lo) * i as f64 / GRID as f64;
            let y = f(x);
            if !(y.is_finite() && y != 0.0) {
                return Err(format!(
                    "relative error needs f(x) ≠ 0 on the interval; f({x}) = {y}"
                ));
            }
        }
    }
    if octave {
        return lawson(f, &weight, request);
    }
    let points = degree + 2;
    let mid = 0.5 * (lo + hi);
    let half = 0.5 * (hi - lo);
    let mut reference: Vec<f64> = (0..points)
        .map(|i| mid - half * (std::f64::consts::PI * i as f64 / (points - 1) as f64).cos())
        .collect();
    let scale = (0..=GRID)
        .map(|i| {
            (weight(lo + (hi - lo) * i as f64 / GRID as f64)
                * f(lo + (hi - lo) * i as f64 / GRID as f64))
            .abs()
        })
        .fold(0.0, f64::max);
    for iteration in 1..=MAX_ITERATIONS {
        let coefficients = level(f, &weight, &reference, request)?;
        let err = |x: f64| weight(x) * (horner(&coefficients, x - origin) - f(x));
        let exact = max_abs(&err, lo, hi, &reference) <= 1e-14 * scale.max(f64::MIN_POSITIVE);
        let extrema = if exact {
            reference.clone()
        } else {
            alternating_extrema(&err, lo, hi, points)?
        };
        let worst = extrema.iter().map(|&x| err(x).abs()).fold(0.0, f64::max);
        let least = extrema
            .iter()
            .map(|&x| err(x).abs())
            .fold(f64::INFINITY, f64::min);
        if exact || worst - least <= TOLERANCE * worst {
            let coefficients = level(f, &weight, &extrema, request)?;
            let err = |x: f64| weight(x) * (horner(&coefficients, x - origin) - f(x));
            return Ok(Approximation {
                max_error: max_abs(&err, lo, hi, &extrema),
                extrema_errors: extrema.iter().map(|&x| err(x)).collect(),
                coefficients,
                origin,
                extrema,
                iterations: iteration,
            });
        }
        reference = extrema;
    }
    Err(format!(
        "the exchange did not converge in {MAX_ITERATIONS} iterations on [{lo}, {hi}]"
    ))
}

/// Points of the discrete problem the octave-constrained fit solves.
const LAWSON_POINTS: usize = 1024;
/// Reweighting passes of Lawson's algorithm.
const LAWSON_ITERATIONS: usize = 300;

/// The octave-constrained fit. The constraint ties the error at both ends together, so the
/// problem is no longer one Remez's exchange solves; Lawson's algorithm (iteratively reweighted
/// least squares, which converges to the minimax solution of a discrete problem) does, on the
/// polynomials that meet the constraint.
fn lawson(
    f: &dyn Fn(f64) -> f64,
    weight: &dyn Fn(f64) -> f64,
    request: &FitRequest,
) -> Result<Approximation, String> {
    let FitRequest {
        lo,
        hi,
        degree,
        origin,
        ..
    } = *request;
    // p(lo) − r·p(hi) = Σ c_k g_k = 0; eliminate the coefficient with the largest |g_k|.
    let r = (lo - hi).exp2();
    let g: Vec<f64> = (0..=degree)
        .map(|k| (lo - origin).powi(k as i32) - r * (hi - origin).powi(k as i32))
        .collect();
    let pivot = (0..=degree)
        .max_by(|&a, &b| g[a].abs().total_cmp(&g[b].abs()))
        .expect("degree ≥ 1");
    let free: Vec<usize> = (0..=degree).filter(|&k| k != pivot).collect();
    let coefficients_of = |params: &[f64]| {
        let mut c = vec![0.0; degree + 1];
        for (&k, &p) in free.iter().zip(params) {
            c[k] = p;
        }
        c[pivot] = -free
            .iter()
            .zip(params)
            .map(|(&k, &p)| p * g[k])
            .sum::<f64>()
            / g[pivot];
        c
    };
    let basis = |k: usize, t: f64| t.powi(k as i32) - g[k] / g[pivot] * t.powi(pivot as i32);
    let xs: Vec<f64> = (0..LAWSON_POINTS)
        .map(|i| lo + (hi - lo) * i as f64 / (LAWSON_POINTS - 1) as f64)
        .collect();
    let m = free.len();
    // Rows w(x)·ψ_k(x) and targets w(x)·f(x) of the weighted least-squares problem.
    let rows: Vec<Vec<f64>> = xs
        .iter()
        .map(|&x| {
            free.iter()
                .map(|&k| weight(x) * basis(k, x - origin))
                .collect()
        })
        .collect();
    let targets: Vec<f64> = xs.iter().map(|&x| weight(x) * f(x)).collect();
    let mut u = vec![1.0 / LAWSON_POINTS as f64; LAWSON_POINTS];
    let mut params = vec![0.0; m];
    for _ in 0..LAWSON_ITERATIONS {
        let mut normal = vec![vec![0.0; m + 1]; m];
        for ((row, &target), &uj) in rows.iter().zip(&targets).zip(&u) {
            for a in 0..m {
                for b in 0..m {
                    normal[a][b] += uj * row[a] * row[b];
                }
                normal[a][m] += uj * row[a] * target;
            }
        }
        params = solve(normal).ok_or("the least-squares system is singular")?;
        let mut total = 0.0;
        for ((row, &target), uj) in rows.iter().zip(&targets).zip(u.iter_mut()) {
            let residual =
                (row.iter().zip(&params).map(|(a, b)| a * b).sum::<f64>() - target).abs();
            *uj *= residual;
            total += *uj;
        }
        if total == 0.0 {
            break;
        }
        u.iter_mut().for_each(|uj| *uj /= total);
    }
    // Polish: level the error on Lawson's extremal points (signs as found) and move them to the
    // error's local extrema, as the exchange does.
    let level_on = |points: &[(f64, f64)]| -> Option<Vec<f64>> {
        let mut matrix = vec![vec![0.0; m + 2]; m + 1];
        for (row, &(x, sign)) in points.iter().enumerate() {
            for (col, &k) in free.iter().enumerate() {
                matrix[row][col] = weight(x) * basis(k, x - origin);
            }
            matrix[row][m] = -sign;
            matrix[row][m + 1] = weight(x) * f(x);
        }
        solve(matrix).map(|s| s[..m].to_vec())
    };
    for _ in 0..20 {
        let c = coefficients_of(&params);
        let err = |x: f64| weight(x) * (horner(&c, x - origin) - f(x));
        let points = extremal_points(&err, lo, hi);
        if points.len() != m + 1 {
            break;
        }
        match level_on(&points) {
            Some(p) => params = p,
            None => break,
        }
    }
    let coefficients = coefficients_of(&params);
    let err = |x: f64| weight(x) * (horner(&coefficients, x - origin) - f(x));
    let max_error = max_abs(&err, lo, hi, &[]);
    let extrema: Vec<f64> = extremal_points(&err, lo, hi).iter().map(|p| p.0).collect();
    Ok(Approximation {
        extrema_errors: extrema.iter().map(|&x| err(x)).collect(),
        coefficients,
        origin,
        max_error,
        extrema,
        iterations: LAWSON_ITERATIONS,
    })
}

/// The best polynomial for 2^x under `request`.
pub fn fit_exp2(request: &FitRequest) -> Result<Approximation, String> {
    fit(&f64::exp2, request)
}

/// Solves for the polynomial whose weighted error is `±E` with alternating signs on the
/// reference.
fn level(
    f: &dyn Fn(f64) -> f64,
    weight: &dyn Fn(f64) -> f64,
    reference: &[f64],
    request: &FitRequest,
) -> Result<Vec<f64>, String> {
    let d = request.degree;
    let unknowns = d + 2;
    let mut matrix = vec![vec![0.0; unknowns + 1]; unknowns];
    for (i, (row, &x)) in matrix.iter_mut().zip(reference).enumerate() {
        let t = x - request.origin;
        for (k, cell) in row[..=d].iter_mut().enumerate() {
            *cell = t.powi(k as i32);
        }
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        row[d + 1] = -sign / weight(x);
        row[unknowns] = f(x);
    }
    let solution = solve(matrix).ok_or("the reference system is singular")?;
    Ok(solution[..=d].to_vec())
}

/// Gaussian elimination with partial pivoting on an augmented matrix.
fn solve(mut m: Vec<Vec<f64>>) -> Option<Vec<f64>> {
    let n = m.len();
    for col in 0..n {
        let pivot = (col..n).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[pivot][col].abs() < 1e-300 {
            return None;
        }
        m.swap(col, pivot);
        let (upper, lower) = m.split_at_mut(col + 1);
        let pivot_row = &upper[col];
        for row in lower.iter_mut() {
            let factor = row[col] / pivot_row[col];
            for (cell, &p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *cell -= factor * p;
            }
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let tail: f64 = (row + 1..n).map(|k| m[row][k] * x[k]).sum();
        x[row] = (m[row][n] - tail) / m[row][row];
    }
    Some(x)
}

/// The point of largest |err| in `[a, b]` near a grid extremum, by golden-section search.
fn refine(err: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    for _ in 0..80 {
        if err(c).abs() > err(d).abs() {
            b = d;
        } else {
            a = c;
        }
        c = b - g * (b - a);
        d = a + g * (b - a);
    }
    0.5 * (a + b)
}

/// `count` extrema of `err` with alternating signs, including the largest: one per run of
/// equal sign on a dense grid, refined, then trimmed at the ends.
fn alternating_extrema(
    err: &dyn Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    count: usize,
) -> Result<Vec<f64>, String> {
    let xs: Vec<f64> = (0..=GRID)
        .map(|i| lo + (hi - lo) * i as f64 / GRID as f64)
        .collect();
    let es: Vec<f64> = xs.iter().map(|&x| err(x)).collect();
    // (index of the run's largest |e|, its sign)
    let mut runs: Vec<(usize, bool)> = Vec::new();
    for (i, &e) in es.iter().enumerate() {
        let positive = e >= 0.0;
        match runs.last_mut() {
            Some((best, sign)) if *sign == positive => {
                if e.abs() > es[*best].abs() {
                    *best = i;
                }
            }
            _ => runs.push((i, positive)),
        }
    }
    let mut extrema: Vec<f64> = runs
        .iter()
        .map(|&(i, _)| {
            let a = xs[i.saturating_sub(1)];
            let b = xs[(i + 1).min(GRID)];
            let x = refine(err, a, b);
            // Keep the grid point if refinement found nothing larger (e.g. at an end).
            if err(x).abs() >= es[i].abs() {
                x
            } else {
                xs[i]
            }
        })
        .collect();
    if extrema.len() < count {
        return Err(format!(
            "the error has only {} alternations on [{lo}, {hi}]; {count} are needed",
            extrema.len()
        ));
    }
    while extrema.len() > count {
        let first = err(extrema[0]).abs();
        let last = err(*extrema.last().unwrap()).abs();
        if first < last {
            extrema.remove(0);
        } else {
            extrema.pop();
        }
    }
    Ok(extrema)
}

/// The local extrema of |err| within 0.1 % of its largest, refined, with their signs; both ends
/// count as one point (the octave constraint makes their errors equal).
fn extremal_points(err: &dyn Fn(f64) -> f64, lo: f64, hi: f64) -> Vec<(f64, f64)> {
    let xs: Vec<f64> = (0..=GRID)
        .map(|i| lo + (hi - lo) * i as f64 / GRID as f64)
        .collect();
    let es: Vec<f64> = xs.iter().map(|&x| err(x).abs()).collect();
    let top = es.iter().copied().fold(0.0, f64::max);
    let mut points = Vec::new();
    for i in 0..GRID {
        let left = if i == 0 { 0.0 } else { es[i - 1] };
        if es[i] >= left && es[i] >= es[i + 1] && es[i] >= top * 0.999 {
            let x = refine(err, xs[i.saturating_sub(1)], xs[i + 1]);
            let x = if err(x).abs() >= es[i] { x } else { xs[i] };
            points.push((x, err(x).signum()));
        }
    }
    if es[GRID] >= es[GRID - 1]
        && es[GRID] >= top * 0.999
        && points.first().is_none_or(|p| p.0 != lo)
    {
        points.push((hi, err(hi).signum()));
    }
    points
}

/// Largest |err| on a fine grid and at the given points.
fn max_abs(err: &dyn Fn(f64) -> f64, lo: f64, hi: f64, points: &[f64]) -> f64 {
    let fine = 16 * GRID;
    (0..=fine)
        .map(|i| lo + (hi - lo) * i as f64 / fine as f64)
        .chain(points.iter().copied())
        .map(|x| err(x).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::LN_2;

    fn assert_close(got: f64, want: f64, tol: f64, what: &str) {
        assert!(
            (got - want).abs() <= tol,
            "{what}: got {got:.15}, want {want:.15}"
        );
    }

    /// The error equioscillates: alternating signs, equal magnitudes, and no larger error.
    fn assert_equioscillates(fit: &Approximation, points: usize) {
        assert_eq!(fit.extrema.len(), points);
        let level = fit.extrema_errors[0].abs();
        for pair in fit.extrema_errors.windows(2) {
            assert!(
                pair[0] * pair[1] < 0.0,
                "signs alternate: {:?}",
                fit.extrema_errors
            );
        }
        for e in &fit.extrema_errors {
            assert_close(e.abs(), level, 1e-12 * level.max(1e-300) + 1e-15, "level");
        }
        assert!(
            fit.max_error <= level * (1.0 + 1e-9),
            "{} > {level}",
            fit.max_error
        );
    }

    #[test]
    fn best_line_for_exp2_on_minus_one_to_zero_absolute() {
        // The chord of 2^x on [−1, 0] is 1 + x/2; 2^x is convex, so the best line is the chord
        // lowered by half its largest gap, reached where the slope is 1/2: 2^x* = 1/(2 ln 2).
        let x_star = -(2.0 * LN_2).log2();
        let gap = 1.0 + x_star / 2.0 - 1.0 / (2.0 * LN_2);
        let want_error = gap / 2.0;
        let fit = fit_exp2(&FitRequest::new(-1.0, 0.0, 1, ErrorKind::Absolute)).unwrap();
        assert_close(want_error, 0.021_517_833, 1e-9, "closed form");
        assert_close(fit.max_error, want_error, 1e-12, "error");
        assert_close(fit.coefficients[1], 0.5, 1e-12, "slope");
        assert_close(fit.coefficients[0], 1.0 - want_error, 1e-12, "intercept");
        assert_close(fit.extrema[1], x_star, 1e-7, "interior extremum");
        assert_close(fit.extrema[0], -1.0, 1e-12, "left end");
        assert_close(fit.extrema[2], 0.0, 1e-12, "right end");
        assert_equioscillates(&fit, 3);
    }

    #[test]
    fn best_line_for_exp2_on_minus_one_to_zero_relative() {
        // With relative error the ends are −E and the best line is (1 − E)(1 + x/2); its ratio
        // to 2^x peaks where a = ln 2 (a x + b), x* = 1/ln 2 − 2, and levelling gives
        // E = (K − 1)/(K + 1) with K = 2^(2 − 1/ln 2) / (2 ln 2).
        let k = (2.0 - 1.0 / LN_2).exp2() / (2.0 * LN_2);
        let want = (k - 1.0) / (k + 1.0);
        let fit = fit_exp2(&FitRequest::new(-1.0, 0.0, 1, ErrorKind::Relative)).unwrap();
        assert_close(want, 0.029_822, 1e-6, "closed form");
        assert_close(fit.max_error, want, 1e-12, "error");
        assert_close(fit.coefficients[0], 1.0 - want, 1e-12, "intercept");
        assert_close(fit.coefficients[1], (1.0 - want) / 2.0, 1e-12, "slope");
        assert_close(fit.extrema[1], 1.0 / LN_2 - 2.0, 1e-7, "interior extremum");
        assert_equioscillates(&fit, 3);
    }

    #[test]
    fn quadratic_and_cubic_fits_equioscillate_and_shrink() {
        let mut last = f64::INFINITY;
        for degree in 1..=3 {
            for error in [ErrorKind::Absolute, ErrorKind::Relative] {
                let fit = fit_exp2(&FitRequest::new(-1.0, 0.0, degree, error)).unwrap();
                assert_equioscillates(&fit, degree + 2);
                if error == ErrorKind::Relative {
                    assert!(fit.max_error < last / 10.0, "degree {degree}");
                    last = fit.max_error;
                }
            }
        }
        // Degree 2 on [−1, 0], relative: the asymptotic estimate (ln 2)^3 / 192 = 0.1735 %.
        let q = fit_exp2(&FitRequest::new(-1.0, 0.0, 2, ErrorKind::Relative)).unwrap();
        assert!(
            (q.max_error - 0.001_735).abs() < 0.000_05,
            "{}",
            q.max_error
        );
    }

    #[test]
    fn exact_for_polynomials_and_independent_of_origin() {
        let cubic = |x: f64| 1.0 - 2.0 * x + 0.5 * x * x * x;
        let fit = fit(&cubic, &FitRequest::new(-2.0, 3.0, 3, ErrorKind::Absolute)).unwrap();
        assert!(fit.max_error < 1e-12);
        assert_close(fit.coefficients[3], 0.5, 1e-10, "c3");
        let about_zero = fit_exp2(&FitRequest::new(-4.0, -2.0, 2, ErrorKind::Relative)).unwrap();
        let mut shifted_request = FitRequest::new(-4.0, -2.0, 2, ErrorKind::Relative);
        shifted_request.origin = -3.0;
        let shifted = fit_exp2(&shifted_request).unwrap();
        assert_close(shifted.max_error, about_zero.max_error, 1e-12, "same error");
        for x in [-4.0, -3.3, -2.0] {
            assert_close(
                shifted.eval(x),
                about_zero.eval(x),
                1e-12,
                "same polynomial",
            );
        }
    }

    #[test]
    fn octave_constraint_joins_scaled_copies() {
        let mut request = FitRequest::new(-1.0, 0.0, 2, ErrorKind::Relative);
        request.octave = true;
        let fit = fit_exp2(&request).unwrap();
        assert_close(fit.eval(-1.0), fit.eval(0.0) / 2.0, 1e-14, "join");
        let free = fit_exp2(&FitRequest::new(-1.0, 0.0, 2, ErrorKind::Relative)).unwrap();
        assert!(fit.max_error > free.max_error && fit.max_error < 2.0 * free.max_error);
        // No nearby polynomial that also joins does better: move along the two free directions.
        let rel = |c: &[f64]| {
            (0..=20000)
                .map(|i| -1.0 + i as f64 / 20000.0)
                .map(|x| (horner(c, x) / x.exp2() - 1.0).abs())
                .fold(0.0, f64::max)
        };
        let best = rel(&fit.coefficients);
        assert_close(best, fit.max_error, 1e-9, "measured");
        for (d0, d2) in [
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 1.0),
            (0.0, -1.0),
            (1.0, 1.0),
            (-1.0, 1.0),
        ] {
            let h = 1e-5;
            // c1 follows from the join: c0 − c1 + c2 = c0/2.
            let c0 = fit.coefficients[0] + h * d0;
            let c2 = fit.coefficients[2] + h * d2;
            let moved = [c0, c0 / 2.0 + c2, c2];
            assert!(
                rel(&moved) >= best * (1.0 - 1e-6),
                "{d0} {d2}: {} < {best}",
                rel(&moved)
            );
        }
        // A line's best relative fit on an octave already joins (both ends are −E).
        let mut line = FitRequest::new(-1.0, 0.0, 1, ErrorKind::Relative);
        line.octave = true;
        let constrained = fit_exp2(&line).unwrap();
        let unconstrained = fit_exp2(&FitRequest::new(-1.0, 0.0, 1, ErrorKind::Relative)).unwrap();
        assert_close(
            constrained.max_error,
            unconstrained.max_error,
            1e-12,
            "line",
        );
    }

    #[test]
    fn refuses_bad_requests() {
        let bad = |lo, hi, degree| fit_exp2(&FitRequest::new(lo, hi, degree, ErrorKind::Relative));
        assert!(bad(-1.0, 0.0, 0).unwrap_err().contains("degree"));
        assert!(bad(-1.0, 0.0, 4).unwrap_err().contains("degree"));
        assert!(bad(0.0, -1.0, 1).unwrap_err().contains("interval"));
        assert!(bad(f64::NEG_INFINITY, 0.0, 1)
            .unwrap_err()
            .contains("interval"));
        let through_zero = fit(&|x| x, &FitRequest::new(-1.0, 1.0, 1, ErrorKind::Relative));
        assert!(through_zero.unwrap_err().contains("f(x) ≠ 0"));
    }
}
