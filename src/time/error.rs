//! Errors of the exact and certified time types.

use crate::numerics::interval::IntervalError;

/// Why a radical sum or a certified time could not be built, or a question about one could
/// not be answered.
///
/// # Example
/// ```
/// use tprf::time::{RadicalSum, TimeError};
/// let e = RadicalSum::sqrt(&tprf::parse_exact("-2").unwrap()).unwrap_err();
/// assert!(matches!(e, TimeError::NegativeRadicand { .. }));
/// assert!(e.to_string().contains("-2"));
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimeError {
    /// The square root of a negative number.
    #[error("square root of the negative number {value}")]
    NegativeRadicand {
        /// The radicand, as exact text (or an enclosure for certified values).
        value: String,
    },
    /// A refractive index (or any scale factor of a length) below zero.
    #[error("{field} = {value} is negative; a refractive index must be ≥ 0")]
    NegativeIndex {
        /// The name of the argument.
        field: &'static str,
        /// Its value.
        value: String,
    },
    /// Division by zero.
    #[error("division by zero ({what})")]
    DivisionByZero {
        /// What was divided.
        what: String,
    },
    /// A radical sum would exceed the term cap.
    #[error("a radical sum with {terms} terms exceeds the cap of {limit} terms")]
    TooManyTerms {
        /// How many terms the result would have (or the number of term pairs of a product).
        terms: usize,
        /// The cap.
        limit: usize,
    },
    /// A sign or order could not be decided within the precision cap.
    #[error("could not decide {what} within the precision cap of {bits} bits (the enclosure still contains the other value)")]
    Undecided {
        /// What was being decided.
        what: &'static str,
        /// The highest precision tried.
        bits: u64,
    },
    /// An expression nests deeper than the depth cap.
    #[error("expression depth {depth} exceeds the cap of {limit}")]
    TooDeep {
        /// The depth the expression would have.
        depth: u32,
        /// The cap.
        limit: u32,
    },
    /// A polynomial that is zero, or constant, where a root is asked for.
    #[error("polynomial {poly} has no roots (it is constant)")]
    ConstantPolynomial {
        /// The polynomial's coefficients, lowest degree first.
        poly: String,
    },
    /// A polynomial above the degree cap.
    #[error("polynomial of degree {degree} exceeds the degree cap of {limit}")]
    DegreeTooHigh {
        /// The degree given.
        degree: usize,
        /// The cap.
        limit: usize,
    },
    /// An interval that does not isolate exactly one root.
    #[error("[{lo}, {hi}] contains {roots} distinct real roots of {poly}, not exactly one")]
    NotIsolating {
        /// The polynomial, lowest degree first.
        poly: String,
        /// The interval's lower end.
        lo: String,
        /// The interval's upper end.
        hi: String,
        /// The number of distinct roots in the closed interval.
        roots: usize,
    },
    /// An interval whose lower end exceeds its upper end.
    #[error("empty interval: lo = {lo} > hi = {hi}")]
    EmptyInterval {
        /// The lower end given.
        lo: String,
        /// The upper end given.
        hi: String,
    },
    /// Text that is not a radical sum or a time report.
    #[error(
        "\"{text}\" is not a radical sum ({why}); write terms such as \"3/2+1/4*sqrt(5)-sqrt(7)\""
    )]
    Parse {
        /// The text given.
        text: String,
        /// What is wrong with it.
        why: String,
    },
    /// A serialised report that does not describe a valid time.
    #[error("invalid certified time report: {why}")]
    Report {
        /// What is wrong.
        why: String,
    },
    /// An interval operation failed (an internal enclosure contains a pole).
    #[error(transparent)]
    Interval(#[from] IntervalError),
}
