//! Scalars: the exact rational [`Exact`] and `f64`, behind one trait.
//!
//! Every weight and time in tprf is a [`Scalar`]. The exact scalar is an arbitrary-precision
//! rational ([`num_rational::BigRational`]), so arithmetic never overflows; `f64` is the fast
//! path, tested against the exact one.
//!
//! Rationals are written and read as text: integers (`"3"`), fractions (`"3/8"`) and decimals
//! (`"0.375"`, `"-1.5e-3"`), all parsed exactly by [`parse_exact`].

use num_bigint::BigInt;
use num_integer::Integer;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive, Zero};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// The exact scalar: an arbitrary-precision rational number.
pub type Exact = BigRational;

/// A number type that weights and times can be made of.
///
/// Implemented for [`Exact`] (arbitrary-precision rationals) and `f64`.
///
/// # Example
/// ```
/// use tprf::{Exact, Scalar};
/// let half = Exact::from_exact(&tprf::parse_exact("1/2").unwrap());
/// assert_eq!(half.to_f64(), 0.5);
/// assert!(Exact::EXACT && !f64::EXACT);
/// assert_eq!(f64::from_exact(&half), 0.5);
/// ```
pub trait Scalar:
    Clone
    + Debug
    + PartialEq
    + PartialOrd
    + Send
    + Sync
    + 'static
    + Zero
    + One
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + for<'a> AddAssign<&'a Self>
    + for<'a> SubAssign<&'a Self>
    + for<'a> MulAssign<&'a Self>
{
    /// Whether arithmetic in this scalar is exact.
    const EXACT: bool;
    /// A short name of the mode: `"exact"` or `"f64"`.
    const MODE: &'static str;
    /// Converts from an exact rational (rounding to nearest for `f64`).
    fn from_exact(x: &Exact) -> Self;
    /// The nearest `f64`.
    fn to_f64(&self) -> f64;
    /// The exact value of this number, or `None` if it is not finite.
    fn to_exact(&self) -> Option<Exact>;
    /// Converts a small integer.
    fn from_i64(v: i64) -> Self;
    /// Converts an `f64`: exactly (its binary value) for [`Exact`], where a non-finite value
    /// becomes zero. Used only on float paths.
    fn from_f64(v: f64) -> Self;
    /// Whether the number is strictly below zero.
    fn is_negative_value(&self) -> bool {
        *self < Self::zero()
    }
}

impl Scalar for Exact {
    const EXACT: bool = true;
    const MODE: &'static str = "exact";
    fn from_exact(x: &Exact) -> Self {
        x.clone()
    }
    fn to_f64(&self) -> f64 {
        exact_to_f64(self)
    }
    fn to_exact(&self) -> Option<Exact> {
        Some(self.clone())
    }
    fn from_i64(v: i64) -> Self {
        Exact::from_integer(BigInt::from(v))
    }
    fn from_f64(v: f64) -> Self {
        Exact::from_float(v).unwrap_or_else(Exact::zero)
    }
}

impl Scalar for f64 {
    const EXACT: bool = false;
    const MODE: &'static str = "f64";
    fn from_exact(x: &Exact) -> Self {
        exact_to_f64(x)
    }
    fn to_f64(&self) -> f64 {
        *self
    }
    fn to_exact(&self) -> Option<Exact> {
        Exact::from_float(*self)
    }
    fn from_i64(v: i64) -> Self {
        v as f64
    }
    fn from_f64(v: f64) -> Self {
        v
    }
}

/// The `f64` nearest to an exact rational (correctly rounded: to nearest, ties to even),
/// also when numerator and denominator are too large for `f64` on their own, and for
/// subnormal results. Beyond the `f64` range it is ±infinity, below half the smallest
/// subnormal ±0.
///
/// This is num-rational's conversion, which divides exactly in integers with two guard bits
/// and the remainder as sticky bit (tested against neighbouring `f64`s in exact arithmetic).
///
/// # Example
/// ```
/// let x = tprf::parse_exact("1/3").unwrap();
/// assert_eq!(tprf::scalar::exact_to_f64(&x), 1.0 / 3.0);
/// // 2^-1075 · 3 lies halfway between the subnormals 2^-1074 and 2^-1073: to the even one.
/// let tie = tprf::parse_exact("3").unwrap() / num_traits::pow(tprf::parse_exact("2").unwrap(), 1075);
/// assert_eq!(tprf::scalar::exact_to_f64(&tie), f64::from_bits(2)); // 2^-1073
/// ```
pub fn exact_to_f64(x: &Exact) -> f64 {
    // `None` only for NaN, which a rational with a non-zero denominator never is.
    ToPrimitive::to_f64(x).unwrap_or(f64::NAN)
}

/// Why a piece of text is not a rational number.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("\"{}\" is not a rational number ({why}); write an integer, \"p/q\" or a decimal such as \"0.25\"", shorten(text))]
pub struct ParseRationalError {
    /// The text that was given.
    pub text: String,
    /// What is wrong with it.
    pub why: &'static str,
}

/// Text for a message: as it is when short, else its start and end around the number of
/// characters left out, so a 10,000-digit number is not echoed whole.
///
/// # Example
/// ```
/// let long = "7".repeat(10_000);
/// let s = tprf::scalar::shorten(&long);
/// assert!(s.len() < 80 && s.contains("9968 more characters"), "{s}");
/// assert_eq!(tprf::scalar::shorten(&s), s);
/// assert_eq!(tprf::scalar::shorten("3/8"), "3/8");
/// ```
pub fn shorten(text: &str) -> String {
    const HEAD: usize = 20;
    const TAIL: usize = 12;
    let n = text.chars().count();
    // Up to 64 characters as they are; a shortened text is shorter than that, so shortening
    // twice changes nothing.
    if n <= 64 {
        return text.to_string();
    }
    let head: String = text.chars().take(HEAD).collect();
    let tail: String = text.chars().skip(n - TAIL).collect();
    format!("{head}…({} more characters)…{tail}", n - HEAD - TAIL)
}

/// Parses an exact rational from an integer (`"-3"`), a fraction (`"3/8"`) or a decimal
/// (`"0.375"`, `"1.5e-3"`).
///
/// # Example
/// ```
/// use tprf::parse_exact;
/// assert_eq!(parse_exact("3/8").unwrap(), parse_exact("0.375").unwrap());
/// assert_eq!(parse_exact("1.5e-3").unwrap(), parse_exact("3/2000").unwrap());
/// assert!(parse_exact("1/0").is_err());
/// assert!(parse_exact("abc").is_err());
/// ```
pub fn parse_exact(text: &str) -> Result<Exact, ParseRationalError> {
    let err = |why| ParseRationalError {
        text: text.to_string(),
        why,
    };
    let s = text.trim();
    if s.is_empty() {
        return Err(err("empty"));
    }
    if let Some((p, q)) = s.split_once('/') {
        let p = parse_decimal(p.trim()).ok_or_else(|| err("bad numerator"))?;
        let q = parse_decimal(q.trim()).ok_or_else(|| err("bad denominator"))?;
        if q.is_zero() {
            return Err(err("zero denominator"));
        }
        return Ok(p / q);
    }
    parse_decimal(s).ok_or_else(|| err("not a number"))
}

/// Parses `[-+]digits[.digits][e[-+]digits]` exactly.
fn parse_decimal(s: &str) -> Option<Exact> {
    let (mantissa, exponent) = match s.find(['e', 'E']) {
        Some(i) => (&s[..i], s[i + 1..].parse::<i32>().ok()?),
        None => (s, 0),
    };
    let (negative, digits) = match mantissa.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, mantissa.strip_prefix('+').unwrap_or(mantissa)),
    };
    let (int_part, frac_part) = digits.split_once('.').unwrap_or((digits, ""));
    if int_part.is_empty() && frac_part.is_empty() {
        return None;
    }
    if !int_part.bytes().all(|b| b.is_ascii_digit())
        || !frac_part.bytes().all(|b| b.is_ascii_digit())
    {
        return None;
    }
    if exponent.unsigned_abs() > 10_000 {
        return None;
    }
    let all_digits = format!("{int_part}{frac_part}");
    let n: BigInt = all_digits.parse().ok()?;
    let scale = exponent - frac_part.len() as i32;
    let ten = BigInt::from(10);
    let mut value = Exact::from_integer(n);
    if scale >= 0 {
        value *= Exact::from_integer(num_traits::pow(ten, scale as usize));
    } else {
        value /= Exact::from_integer(num_traits::pow(ten, (-scale) as usize));
    }
    Some(if negative { -value } else { value })
}

/// Formats an exact rational as `"p/q"`, or `"p"` when it is an integer.
///
/// # Example
/// ```
/// let x = tprf::parse_exact("0.375").unwrap();
/// assert_eq!(tprf::format_exact(&x), "3/8");
/// ```
pub fn format_exact(x: &Exact) -> String {
    if x.is_integer() {
        x.numer().to_string()
    } else {
        format!("{}/{}", x.numer(), x.denom())
    }
}

/// An exact rational from a numerator and a denominator.
///
/// # Panics
/// **Panics if `denominator` is zero.**
///
/// # Example
/// ```
/// assert_eq!(tprf::scalar::ratio(6, 8), tprf::parse_exact("3/4").unwrap());
/// ```
pub fn ratio(numerator: i64, denominator: i64) -> Exact {
    Exact::new(BigInt::from(numerator), BigInt::from(denominator))
}

/// The rational gcd of a set of rationals: the largest q > 0 with every x an integer multiple
/// of q (zeros are ignored; the gcd of no non-zero values is 1).
///
/// # Example
/// ```
/// use tprf::scalar::{rational_gcd, ratio};
/// assert_eq!(rational_gcd(&[ratio(3, 4), ratio(1, 2)]), ratio(1, 4));
/// assert_eq!(rational_gcd(&[ratio(0, 1)]), ratio(1, 1));
/// ```
pub fn rational_gcd<'a>(values: impl IntoIterator<Item = &'a Exact>) -> Exact {
    let mut num = BigInt::zero();
    let mut den = BigInt::one();
    for v in values {
        if v.is_zero() {
            continue;
        }
        num = num.gcd(v.numer());
        den = den.lcm(v.denom());
    }
    if num.is_zero() {
        Exact::one()
    } else {
        Exact::new(num, den)
    }
}

/// Whether `x` lies in the closed interval [0, 1].
pub(crate) fn in_unit_interval(x: &Exact) -> bool {
    !x.is_negative() && *x <= Exact::one()
}

/// Serde support for [`Exact`] fields: written as `"p/q"` strings, read from JSON integers,
/// `"p/q"` strings, decimal strings or JSON numbers.
///
/// A JSON number is read from its text, exactly as written: `0.1` is 1/10,
/// `0.12345678901234567` keeps all its digits, `18446744073709551616` (2⁶⁴) and `1e-400`
/// are exact (serde_json's `arbitrary_precision` keeps the text). Through a deserializer
/// that only offers an `f64`, the shortest decimal that round-trips it is used instead.
///
/// # Example
/// ```
/// #[derive(serde::Deserialize)]
/// struct W { #[serde(with = "tprf::scalar::serde_exact")] x: tprf::Exact }
/// for (json, exact) in [("2e-400", "1/5"), ("18446744073709551616", "18446744073709551616"),
///                       ("0.12345678901234567", "12345678901234567/100000000000000000")] {
///     let w: W = serde_json::from_str(&format!("{{\"x\": {json}}}")).unwrap();
///     if json == "2e-400" {
///         assert_eq!(w.x, tprf::parse_exact("2e-400").unwrap());
///     } else {
///         assert_eq!(tprf::format_exact(&w.x), exact);
///     }
/// }
/// ```
pub mod serde_exact {
    use super::{format_exact, parse_exact, Exact};
    use serde::de::{self, Visitor};
    use serde::{Deserializer, Serializer};
    use std::fmt;

    /// Writes an exact rational as a `"p/q"` string.
    pub fn serialize<Ser: Serializer>(x: &Exact, serializer: Ser) -> Result<Ser::Ok, Ser::Error> {
        serializer.serialize_str(&format_exact(x))
    }

    struct ExactVisitor;

    impl<'de> Visitor<'de> for ExactVisitor {
        type Value = Exact;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a rational number: an integer, a \"p/q\" string or a decimal")
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<Exact, E> {
            Ok(Exact::from_integer(v.into()))
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<Exact, E> {
            Ok(Exact::from_integer(v.into()))
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<Exact, E> {
            if !v.is_finite() {
                return Err(E::custom(format!("{v} is not a finite number")));
            }
            parse_exact(&format!("{v}")).map_err(E::custom)
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Exact, E> {
            parse_exact(v).map_err(E::custom)
        }
        fn visit_map<A: de::MapAccess<'de>>(self, mut map: A) -> Result<Exact, A::Error> {
            // serde_json (with `arbitrary_precision`) hands a JSON number over as a one-entry
            // map from this token to the number's text: read the text itself, exactly.
            match map.next_key::<String>()?.as_deref() {
                Some(NUMBER_TOKEN) => {
                    let text: String = map.next_value()?;
                    parse_exact(&text).map_err(de::Error::custom)
                }
                _ => Err(de::Error::invalid_type(de::Unexpected::Map, &self)),
            }
        }
    }

    /// The key under which serde_json's `arbitrary_precision` passes a number's text.
    pub(crate) const NUMBER_TOKEN: &str = "$serde_json::private::Number";

    /// Reads an exact rational from an integer, a string or a JSON number.
    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Exact, D::Error> {
        deserializer.deserialize_any(ExactVisitor)
    }

    /// The same for `Option<Exact>` fields (absent or `null` is `None`).
    pub mod option {
        use super::{Exact, ExactVisitor};
        use serde::{Deserializer, Serializer};

        /// Writes `Some(x)` as a `"p/q"` string and `None` as `null`.
        pub fn serialize<Ser: Serializer>(
            x: &Option<Exact>,
            serializer: Ser,
        ) -> Result<Ser::Ok, Ser::Error> {
            match x {
                Some(x) => super::serialize(x, serializer),
                None => serializer.serialize_none(),
            }
        }

        struct OptionVisitor;
        impl<'de> serde::de::Visitor<'de> for OptionVisitor {
            type Value = Option<Exact>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a rational number or null")
            }
            fn visit_none<E: serde::de::Error>(self) -> Result<Self::Value, E> {
                Ok(None)
            }
            fn visit_unit<E: serde::de::Error>(self) -> Result<Self::Value, E> {
                Ok(None)
            }
            fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
                d.deserialize_any(ExactVisitor).map(Some)
            }
        }

        /// Reads an optional exact rational.
        pub fn deserialize<'de, D: Deserializer<'de>>(
            deserializer: D,
        ) -> Result<Option<Exact>, D::Error> {
            deserializer.deserialize_option(OptionVisitor)
        }
    }
}

/// Serde support for `f64` fields that may sit inside a buffered object (an internally
/// tagged or untagged enum, a flattened struct): with `serde_json`'s `arbitrary_precision`
/// such a number reaches the field as a one-entry map holding its text, which the derived
/// `f64` impl rejects. This reads the plain forms and that map alike (the text parsed as
/// the nearest `f64`).
///
/// # Example
/// ```
/// #[derive(serde::Deserialize)]
/// #[serde(tag = "kind")]
/// enum E { A { #[serde(with = "tprf::scalar::serde_f64")] x: f64 } }
/// let E::A { x } = tprf::io::json::from_str::<E>(r#"{"kind": "A", "x": 0.1}"#).unwrap();
/// assert_eq!(x, 0.1);
/// ```
pub mod serde_f64 {
    use serde::de::{self, Visitor};
    use serde::{Deserializer, Serializer};
    use std::fmt;

    /// Writes the `f64` as a JSON number.
    pub fn serialize<Ser: Serializer>(x: &f64, serializer: Ser) -> Result<Ser::Ok, Ser::Error> {
        serializer.serialize_f64(*x)
    }

    struct F64Visitor;

    impl<'de> Visitor<'de> for F64Visitor {
        type Value = f64;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a number")
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
            Ok(v)
        }
        fn visit_map<A: de::MapAccess<'de>>(self, mut map: A) -> Result<f64, A::Error> {
            match map.next_key::<String>()?.as_deref() {
                Some(super::serde_exact::NUMBER_TOKEN) => {
                    let text: String = map.next_value()?;
                    let v: f64 = text.parse().map_err(|_| {
                        de::Error::custom(format!("{} is not a number", super::shorten(&text)))
                    })?;
                    if v.is_finite() {
                        Ok(v)
                    } else {
                        Err(de::Error::custom(format!(
                            "{} is out of the range of an f64",
                            super::shorten(&text)
                        )))
                    }
                }
                _ => Err(de::Error::invalid_type(de::Unexpected::Map, &self)),
            }
        }
    }

    /// Reads an `f64` from a JSON number, also when it was buffered.
    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
        deserializer.deserialize_any(F64Visitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_forms_are_exact() {
        // 0.1 is 1/10 exactly, not the binary float near it.
        assert_eq!(parse_exact("0.1").unwrap(), ratio(1, 10));
        assert_eq!(parse_exact("-2.50").unwrap(), ratio(-5, 2));
        assert_eq!(parse_exact("+7").unwrap(), ratio(7, 1));
        assert_eq!(parse_exact("2e3").unwrap(), ratio(2000, 1));
        assert_eq!(parse_exact(".5").unwrap(), ratio(1, 2));
        assert_eq!(parse_exact("1/-2").unwrap(), ratio(-1, 2));
        for bad in ["", "1/", "/2", "1.2.3", "e5", "1e", "--1", "nan", "inf"] {
            assert!(parse_exact(bad).is_err(), "{bad:?} should not parse");
        }
    }

    #[test]
    fn exact_to_f64_handles_huge_parts() {
        // (3·2^200) / (2^201) = 3/2, far outside f64's integer range in both parts.
        let big = BigInt::from(1) << 200usize;
        let x = Exact::new(BigInt::from(3) * &big, big.clone() * BigInt::from(2));
        assert_eq!(exact_to_f64(&x), 1.5);
        // 1/3 with a huge common power of two that does not reduce away: (2^200+1)/(3·2^200+3).
        let y = Exact::new(&big + 1, (&big + 1) * 3);
        assert_eq!(exact_to_f64(&y), 1.0 / 3.0);
        let z = Exact::new(BigInt::from(1), big);
        assert_eq!(exact_to_f64(&z), 2f64.powi(-200));
    }

    #[test]
    fn format_round_trips() {
        for s in ["3/8", "-5", "0", "123456789012345678901234567891/7"] {
            assert_eq!(format_exact(&parse_exact(s).unwrap()), s);
        }
    }
}
