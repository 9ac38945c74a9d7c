//! Error statistics of an approximation against its exact function.

use serde::Serialize;

/// Exact values at or above this are the highlight (the paper's zone where cos^n falls from 1
/// to 0.75 and accuracy matters most).
pub const HIGHLIGHT: f64 = 0.75;

/// Exact values at or above this are visibly lit (1/16: below it the paper asks only for
/// monotonic fall-off).
pub const VISIBLE: f64 = 1.0 / 16.0;

/// The worst case of one error measure and the row it happened at.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Worst {
    /// The error.
    pub error: f64,
    /// Index of the stimulus row.
    pub row: usize,
    /// Exact value there.
    pub exact: f64,
    /// Approximation there.
    pub approx: f64,
}

impl Worst {
    #[inline(always)]
    fn offer(&mut self, error: f64, row: usize, exact: f64, approx: f64) {
        if error > self.error {
            *self = Worst {
                error,
                row,
                exact,
                approx,
            };
        }
    }
}

/// Relative and absolute errors over a set of results.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Results measured.
    pub count: usize,
    /// Results whose exact value is in the highlight (≥ 0.75).
    pub highlight_count: usize,
    /// Largest relative error where the exact value is ≥ 0.75.
    pub max_rel_highlight: Worst,
    /// Largest relative error where the exact value is ≥ 1/16.
    pub max_rel_visible: Worst,
    /// Largest absolute error anywhere.
    pub max_abs: Worst,
    /// Mean absolute error.
    pub mean_abs: f64,
}

impl ErrorStats {
    /// Adds one result.
    #[inline(always)]
    pub fn add(&mut self, row: usize, exact: f64, approx: f64) {
        let abs = (approx - exact).abs();
        self.count += 1;
        // Below 2^63 a count converts from `i64` as from `usize`, in one instruction.
        self.mean_abs += (abs - self.mean_abs) / (self.count as i64) as f64;
        self.max_abs.offer(abs, row, exact, approx);
        // The highlight is inside the visible zone: one division for both.
        if exact >= VISIBLE {
            let rel = abs / exact;
            self.max_rel_visible.offer(rel, row, exact, approx);
            if exact >= HIGHLIGHT {
                self.highlight_count += 1;
                self.max_rel_highlight.offer(rel, row, exact, approx);
            }
        }
    }

    /// Below 2^this, an exact value measured against an approximation of 0 is negligible:
    /// [`ErrorStats::add`] would change only the count and the mean, and the mean exactly as
    /// an error of 0 does. The limit is 2^-55 of the mean (the mean's half unit in its last
    /// place, where the mean is a power of 2, is 2^-54 of it), and no more than [`VISIBLE`].
    /// A finite mean is no more than the largest error (to within rounding, far less than
    /// 2^55), so no worst case changes either. For a mean of 0 or below the normal range,
    /// only 0 is below 2^this; for one not finite, nothing is.
    #[inline(always)]
    pub fn negligible_log2(&self) -> i64 {
        // The biased exponent (and, for a NaN, perhaps the sign above it).
        let biased = (self.mean_abs.to_bits() >> 52) as i64;
        if biased >= 0x7ff {
            return -1080;
        }
        (biased - 1023 - 55).min(-4)
    }

    /// Adds a result whose approximation is 0 and whose exact value is negligible
    /// ([`ErrorStats::negligible_log2`]): the same figures as [`ErrorStats::add`] of it.
    #[inline(always)]
    pub fn add_negligible(&mut self) {
        self.count += 1;
        self.mean_abs += (0.0 - self.mean_abs) / (self.count as i64) as f64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zones_and_worst_rows() {
        let mut s = ErrorStats::default();
        s.add(0, 1.0, 0.97); // highlight, rel 3 %
        s.add(1, 0.5, 0.49); // visible, rel 2 %
        s.add(2, 0.01, 0.05); // dark, abs 0.04
        assert_eq!(s.count, 3);
        assert_eq!(s.highlight_count, 1);
        assert!((s.max_rel_highlight.error - 0.03).abs() < 1e-12);
        assert_eq!(s.max_rel_visible.row, 0);
        assert_eq!(s.max_abs.row, 2);
        assert!((s.mean_abs - (0.03 + 0.01 + 0.04) / 3.0).abs() < 1e-12);
    }

    /// Statistics after results of errors `errors` (against an approximation of 0).
    fn after(errors: &[f64]) -> ErrorStats {
        let mut s = ErrorStats::default();
        for (row, &e) in errors.iter().enumerate() {
            s.add(row, e, 0.0);
        }
        s
    }

    /// The largest value below 2^`log2` (0 where that is below every positive value).
    fn just_below(log2: i64) -> f64 {
        let p = 2f64.powi(log2 as i32);
        if p > 0.0 {
            f64::from_bits(p.to_bits() - 1)
        } else {
            0.0
        }
    }

    #[test]
    fn a_negligible_result_adds_as_any_result_does() {
        let tiny = f64::MIN_POSITIVE / 8.0;
        let mut states = vec![
            ErrorStats::default(),
            after(&[0.0, 0.0]),
            after(&[tiny]),
            after(&[tiny, 1e-300]),
            after(&[0.25]),
            after(&[0.5, 0.5, 0.5, 0.5]),
            after(&[1e-3, 0.7, 2e-5]),
            after(&[0.03125, 1.0 / 1024.0]),
        ];
        // Means just at and off powers of 2, from many counts.
        let mut rng = crate::stimulus::SplitMix64::new(7);
        for _ in 0..300 {
            let n = 1 + (rng.next_u64() % 40) as usize;
            let scale = 2f64.powi(-((rng.next_u64() % 60) as i32));
            let errors: Vec<f64> = (0..n).map(|_| rng.next_f64() * scale).collect();
            states.push(after(&errors));
        }
        for s in states {
            let limit = s.negligible_log2();
            // Values up to the largest below 2^limit, and a few below that.
            for exact in [0.0, just_below(limit), just_below(limit - 3), tiny] {
                if exact >= 2f64.powi(limit as i32) && exact > 0.0 {
                    continue;
                }
                let (mut added, mut negligible) = (s, s);
                added.add(99, exact, 0.0);
                negligible.add_negligible();
                assert_eq!(added.count, negligible.count);
                assert_eq!(
                    added.mean_abs.to_bits(),
                    negligible.mean_abs.to_bits(),
                    "{s:?} + {exact:e}"
                );
                assert_eq!(added, negligible, "{s:?} + {exact:e}");
            }
        }
    }

    #[test]
    fn the_limit_follows_the_mean() {
        // A mean of 0.375 (⌊log2⌋ −2) less 55 octaves.
        assert_eq!(after(&[0.5, 0.25]).negligible_log2(), -57);
        assert_eq!(after(&[1e-9]).negligible_log2(), -30 - 55);
        // Never above the visible zone's start.
        assert_eq!(after(&[2f64.powi(60)]).negligible_log2(), -4);
        // With no error yet, only 0 is negligible; with an error not finite, nothing is.
        assert_eq!(
            2f64.powi(ErrorStats::default().negligible_log2() as i32),
            0.0
        );
        assert_eq!(after(&[0.5, f64::NAN]).negligible_log2(), -1080);
        assert_eq!(after(&[f64::INFINITY]).negligible_log2(), -1080);
    }
}

/// Values named by input port, in port order: a JSON object (`{"cos": 0.5, "n": 3.0}`) in
/// reports, `cos=0.5 n=3` in text.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NamedValues(pub Vec<(String, f64)>);

impl NamedValues {
    /// Pairs `names` with `values`, in order.
    pub fn new(names: &[String], values: &[f64]) -> NamedValues {
        NamedValues(names.iter().cloned().zip(values.iter().copied()).collect())
    }
}

impl Serialize for NamedValues {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, value) in &self.0 {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

impl std::fmt::Display for NamedValues {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, (name, value)) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(" ")?;
            }
            write!(f, "{name}={value}")?;
        }
        Ok(())
    }
}
