//! Numerics shared by every stage: one implementation of each method.
//!
//! - [`quadrature`]: globally adaptive Gauss–Kronrod (G7/K15) quadrature with a priority
//!   queue of panels, breakpoints, 1/√ end-point singularities removed exactly by
//!   substitution, a stated error estimate and a stop reason.
//! - [`optimise`]: Levenberg–Marquardt least squares (analytic or central-difference
//!   Jacobian, optional box bounds), the bounded Nelder–Mead simplex, and the
//!   central-difference Jacobian itself.
//! - [`special`]: the modified Bessel function I1 (plain, scaled, over x) and ln Φ; erf and
//!   erfc re-exported from `libm`.
//! - [`interval`]: interval arithmetic with outward rounding, for certified times: `f64`
//!   intervals as a fast filter, and dyadic (big-mantissa) intervals rounded outwards to a
//!   requested precision.
//!
//! Everything here except [`interval`] is `f64`, and all of it is independent of the
//! transport model: the stages (sensor, inverse, time) call it, it calls none of them. Bad
//! input is a [`NumericsError`] (or, for intervals, an `IntervalError`) naming the field and
//! value, never a panic.

pub mod interval;
pub mod optimise;
pub mod quadrature;
pub mod special;

/// Why a numerical method could not run or did not deliver what was asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NumericsError {
    /// An input that must not be empty is empty.
    #[error("`{what}` is empty")]
    Empty {
        /// Which input.
        what: &'static str,
    },
    /// A parameter has a value outside its domain.
    #[error("invalid `{name}` = {value}: {why}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// What is required of it.
        why: &'static str,
    },
    /// Two inputs that must have the same length do not.
    #[error("{what} has {got} entries, but {expected} are needed")]
    LengthMismatch {
        /// What has the wrong length.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length needed.
        expected: usize,
    },
    /// The function being integrated or minimised returned a non-finite value.
    #[error("the {what} is not finite at {at}: {value}")]
    NonFinite {
        /// Which function (`"integrand"`, `"model"`, …).
        what: &'static str,
        /// Where, as text.
        at: String,
        /// The value it returned.
        value: f64,
    },
    /// A method stopped before meeting its tolerance (see its stop reason).
    #[error("{what} did not meet its tolerance: {why}")]
    NotConverged {
        /// Which method.
        what: &'static str,
        /// What it reached, and why it stopped.
        why: String,
    },
}

/// Checks that `value` is finite.
pub(crate) fn check_finite(name: &'static str, value: f64) -> Result<f64, NumericsError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(NumericsError::InvalidParameter {
            name,
            value: value.to_string(),
            why: "it must be a finite number",
        })
    }
}

/// Checks that `value` is finite and > 0.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<f64, NumericsError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(NumericsError::InvalidParameter {
            name,
            value: value.to_string(),
            why: "it must be finite and > 0",
        })
    }
}

/// Checks that `value` is finite and ≥ 0.
pub(crate) fn check_nonnegative(name: &'static str, value: f64) -> Result<f64, NumericsError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(NumericsError::InvalidParameter {
            name,
            value: value.to_string(),
            why: "it must be finite and ≥ 0",
        })
    }
}

/// A running sum with Neumaier's compensation: adding and removing terms (the panels of the
/// quadrature's queue) keeps the rounding error at about one ulp of the largest partial sum,
/// instead of growing with the number of updates.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CompensatedSum {
    sum: f64,
    compensation: f64,
}

impl CompensatedSum {
    pub(crate) fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.compensation += (self.sum - t) + x;
        } else {
            self.compensation += (x - t) + self.sum;
        }
        self.sum = t;
    }

    pub(crate) fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compensated_sum_survives_cancellation() {
        // 1 + 1e−16·10 − 1: a plain sum loses every 1e−16 (each is below half an ulp of 1);
        // the compensated one keeps them: 1e−15 up to rounding of the terms themselves.
        let mut s = CompensatedSum::default();
        s.add(1.0);
        for _ in 0..10 {
            s.add(1e-16);
        }
        s.add(-1.0);
        assert!((s.value() - 1e-15).abs() < 1e-30, "{}", s.value());
        // The plain sequential sum, for contrast, loses them all (1e−16 < ulp(1)/2).
        let mut plain = 1.0f64;
        for _ in 0..10 {
            plain += 1e-16;
        }
        assert_eq!(plain - 1.0, 0.0);
    }
}
