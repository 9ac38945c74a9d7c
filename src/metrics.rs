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
