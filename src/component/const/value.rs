//! The value of a `Const`: a real number, or a coefficient of a minimax fit computed when the
//! pipeline is loaded, so that a pipeline can say where its coefficients come from instead of
//! carrying them as literals:
//!
//! ```ron
//! Const(name: "c1", format: "u1.17", value: Fit(function: Exp2, lo: 0.0, hi: 1.0, degree: 3,
//!       error: Relative, coefficient: 1)),
//! ```
//!
//! gives `c_1` of the cubic `Σ c_k (x − origin)^k` that best approximates 2^x on [0, 1] in
//! relative error (see [`crate::reference::minimax`]). The real value is then rounded into the
//! constant's format like any literal.

use crate::reference::minimax::{fit, ErrorKind, FitRequest};
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};
use std::fmt;
use std::sync::{Mutex, OnceLock};

/// A function a fit can approximate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
pub enum FitFunction {
    /// 2^x.
    Exp2,
}

impl FitFunction {
    fn eval(self, x: f64) -> f64 {
        match self {
            FitFunction::Exp2 => x.exp2(),
        }
    }
}

/// `Fit(function, lo, hi, degree, error, origin, octave, coefficient)`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MinimaxSpec {
    /// The function approximated.
    pub function: FitFunction,
    /// Left end of the interval.
    pub lo: f64,
    /// Right end of the interval.
    pub hi: f64,
    /// Polynomial degree, 1..=3.
    pub degree: usize,
    /// `Relative` or `Absolute`.
    pub error: ErrorKind,
    /// Expansion point (default 0): the polynomial is `Σ c_k (x − origin)^k`.
    #[serde(default)]
    pub origin: f64,
    /// Constrain `p(lo) = p(hi)·2^(lo − hi)`, so that copies scaled by powers of two join.
    #[serde(default)]
    pub octave: bool,
    /// Which coefficient, `k` of `(x − origin)^k`.
    pub coefficient: usize,
}

impl MinimaxSpec {
    /// The coefficient's real value, or why it has none.
    pub fn value(&self) -> Result<f64, String> {
        if self.coefficient > self.degree {
            return Err(format!(
                "coefficient {} does not exist in a polynomial of degree {}",
                self.coefficient, self.degree
            ));
        }
        let request = FitRequest {
            lo: self.lo,
            hi: self.hi,
            degree: self.degree,
            error: self.error,
            origin: self.origin,
            octave: self.octave,
        };
        let coefficients = self.fitted(request)?;
        Ok(coefficients[self.coefficient])
    }

    /// The fit's coefficients, computed once per process: a pipeline usually takes every
    /// coefficient of one fit, and each asks for the same fit.
    fn fitted(&self, request: FitRequest) -> Result<Vec<f64>, String> {
        type Cache = Mutex<Vec<(FitFunction, FitRequest, Result<Vec<f64>, String>)>>;
        static CACHE: OnceLock<Cache> = OnceLock::new();
        let cache = CACHE.get_or_init(Default::default);
        let same = |f: &FitFunction, r: &FitRequest| *f == self.function && *r == request;
        if let Some((_, _, known)) = cache
            .lock()
            .expect("fit cache")
            .iter()
            .find(|(f, r, _)| same(f, r))
        {
            return known.clone();
        }
        let function = self.function;
        let result = fit(&|x| function.eval(x), &request).map(|r| r.coefficients);
        cache
            .lock()
            .expect("fit cache")
            .push((function, request, result.clone()));
        result
    }
}

/// A constant's value as written.
#[derive(Clone, Debug, PartialEq)]
pub enum ConstValue {
    /// A real number.
    Real(f64),
    /// A coefficient of a fit.
    Fit(MinimaxSpec),
}

impl ConstValue {
    /// The real value.
    pub fn resolve(&self) -> Result<f64, String> {
        match self {
            ConstValue::Real(v) => Ok(*v),
            ConstValue::Fit(spec) => spec.value(),
        }
    }
}

impl From<f64> for ConstValue {
    fn from(v: f64) -> ConstValue {
        ConstValue::Real(v)
    }
}

impl fmt::Display for ConstValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConstValue::Real(v) => write!(f, "{v}"),
            ConstValue::Fit(s) => write!(
                f,
                "coefficient {} of the degree-{} {:?} fit of {:?} on [{}, {}]",
                s.coefficient, s.degree, s.error, s.function, s.lo, s.hi
            ),
        }
    }
}

impl<'de> Deserialize<'de> for ConstValue {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ValueVisitor;
        impl<'de> Visitor<'de> for ValueVisitor {
            type Value = ConstValue;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(
                    f,
                    "a number or Fit(function: Exp2, lo: …, hi: …, degree: …, error: …, coefficient: …)"
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ConstValue, E> {
                Ok(ConstValue::Real(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ConstValue, E> {
                Ok(ConstValue::Real(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ConstValue, E> {
                Ok(ConstValue::Real(v as f64))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<ConstValue, A::Error> {
                MinimaxSpec::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(ConstValue::Fit)
            }
        }
        deserializer.deserialize_any(ValueVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize)]
    struct Holder {
        value: ConstValue,
    }

    fn parse(text: &str) -> Result<ConstValue, String> {
        ron::from_str::<Holder>(text)
            .map(|h| h.value)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn numbers_and_fits() {
        assert_eq!(parse("(value: -0.5)").unwrap(), ConstValue::Real(-0.5));
        assert_eq!(parse("(value: 3)").unwrap(), ConstValue::Real(3.0));
        assert_eq!(parse("(value: -3)").unwrap(), ConstValue::Real(-3.0));
        let fit = parse(
            "(value: Fit(function: Exp2, lo: -1.0, hi: 0.0, degree: 1, error: Absolute, coefficient: 1))",
        )
        .unwrap();
        // The best line for 2^x on [−1, 0] in absolute error has slope 1/2 exactly.
        assert!((fit.resolve().unwrap() - 0.5).abs() < 1e-12);
        let intercept = parse(
            "(value: Fit(function: Exp2, lo: -1.0, hi: 0.0, degree: 1, error: Absolute, coefficient: 0))",
        )
        .unwrap();
        assert!((intercept.resolve().unwrap() - 0.978_482_166_986).abs() < 1e-11);
    }

    #[test]
    fn bad_fits_say_why() {
        let unknown = parse("(value: Fit(function: Exp2, lo: -1.0, hi: 0.0, degree: 1, error: Absolute, coefficient: 1, colour: 2))");
        assert!(unknown.unwrap_err().contains("colour"));
        let missing = parse(
            "(value: Fit(function: Exp2, lo: -1.0, hi: 0.0, error: Absolute, coefficient: 1))",
        );
        assert!(missing.unwrap_err().contains("degree"));
        let k = parse("(value: Fit(function: Exp2, lo: -1.0, hi: 0.0, degree: 1, error: Absolute, coefficient: 2))");
        assert!(k.unwrap().resolve().unwrap_err().contains("does not exist"));
        let interval = parse("(value: Fit(function: Exp2, lo: 0.0, hi: -1.0, degree: 1, error: Absolute, coefficient: 0))");
        assert!(interval
            .unwrap()
            .resolve()
            .unwrap_err()
            .contains("interval"));
        assert!(parse("(value: \"half\")").is_err());
    }
}
