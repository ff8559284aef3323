//! Special functions written here: the modified Bessel function I1 (and its exponentially
//! scaled form) for the 1D rod model, and ln Φ (the log of the standard normal CDF) for the
//! sensor's exponentially modified Gaussian.
//!
//! erf and erfc are not written here: they come from `libm` (musl's implementation, < 1 ulp),
//! re-exported as [`erf`] and [`erfc`] so that every stage takes them from one place.
//!
//! # Method and accuracy
//!
//! - I1 sums its power series I1(x)/x = ½ Σ_k (x/2)^{2k}/(k!(k+1)!) for |x| <
//!   [`I1_SERIES_LIMIT`] (all terms positive, a few ulps), and the asymptotic expansion
//!   e^{−x} I1(x) ≈ (2πx)^{−1/2} Σ_k (−1)^k Π_{j=1..k}(4 − (2j − 1)²)/(k!(8x)^k) above it,
//!   summed until the terms stop decreasing (the smallest term there is ~e^{−2x} ≈ 4·10⁻¹⁸
//!   relative). Relative accuracy ~10⁻¹⁵ everywhere (tested against Abramowitz & Stegun's
//!   table 9.8, an independent 30-digit evaluation, and exact rational series).
//! - ln Φ(z) uses ln1p(−erfc(z/√2)/2) above 0, ln(erfc(−z/√2)/2) down to −30, and the
//!   asymptotic series Φ(z) = φ(z)/|z|·(1 − 1/z² + 3/z⁴ − 15/z⁶ + 105/z⁸ − …) below.
//!
//! # Example
//! ```
//! use tprf::numerics::special::{bessel_i1, bessel_i1_scaled, ln_normal_cdf};
//! // A&S table 9.8: e^{−1} I1(1) = 0.2079104154.
//! assert!((bessel_i1_scaled(1.0) - 0.2079104154).abs() < 1e-10);
//! assert!((bessel_i1(1.0) - 1f64.exp() * bessel_i1_scaled(1.0)).abs() < 1e-15);
//! // Φ(0) = 1/2.
//! assert!((ln_normal_cdf(0.0) - 0.5f64.ln()).abs() < 1e-16);
//! ```

use std::f64::consts::{PI, SQRT_2};

pub use libm::{erf, erfc};

/// Below this |x| the Bessel functions are summed from their power series, above it from the
/// asymptotic expansion (whose smallest term there is ~e^{−2x} ≈ 4·10⁻¹⁸ relative). Callers
/// that combine I1 with an exponential of their own (the rod's e^{−(μa+μb)t}) use it to pick
/// the unscaled form [`bessel_i1_over_x`] below it and [`bessel_i1_scaled`] above.
pub const I1_SERIES_LIMIT: f64 = 20.0;

/// I1(x)/x from the power series ½ Σ_k (x/2)^{2k}/(k!(k+1)!). All terms are positive, so the
/// relative rounding error is a few ulps.
fn i1_over_x_series(x: f64) -> f64 {
    let q = 0.25 * x * x;
    let mut term = 0.5;
    let mut sum = 0.5;
    let mut k = 0.0;
    loop {
        k += 1.0;
        term *= q / (k * (k + 1.0));
        sum += term;
        if term < 1e-17 * sum {
            return sum;
        }
    }
}

/// e^{−x} I1(x) for x ≥ [`I1_SERIES_LIMIT`] from the asymptotic expansion, summed until the
/// terms stop decreasing.
fn i1_scaled_asymptotic(x: f64) -> f64 {
    let mut term = 1.0f64;
    let mut sum = 1.0f64;
    let mut k = 0.0f64;
    loop {
        k += 1.0;
        let next = -term * (4.0 - (2.0 * k - 1.0).powi(2)) / (k * 8.0 * x);
        // (−1)^k is folded into the sign of (4 − (2k−1)²) for k ≥ 2 and the leading minus.
        if next.abs() >= term.abs() || next.abs() < 1e-18 * sum.abs() {
            if next.abs() < term.abs() {
                sum += next;
            }
            break;
        }
        sum += next;
        term = next;
    }
    sum / (2.0 * PI * x).sqrt()
}

/// The modified Bessel function of the first kind of order one, I1(x) (odd in x).
///
/// Relative accuracy ~10⁻¹⁵. Overflows to infinity for |x| ≳ 713; use [`bessel_i1_scaled`]
/// there. NaN for NaN, ±∞ for ±∞.
///
/// # Example
/// ```
/// use tprf::numerics::special::bessel_i1;
/// // I1(1) = Σ (1/2)^{2k+1}/(k!(k+1)!) = 0.565159103992485…
/// assert!((bessel_i1(1.0) - 0.565159103992485).abs() < 1e-15);
/// assert_eq!(bessel_i1(-1.0), -bessel_i1(1.0));
/// ```
pub fn bessel_i1(x: f64) -> f64 {
    let ax = x.abs();
    if !x.is_finite() {
        return x;
    }
    if ax < I1_SERIES_LIMIT {
        x * i1_over_x_series(x)
    } else {
        let v = i1_scaled_asymptotic(ax) * ax.exp();
        if x < 0.0 {
            -v
        } else {
            v
        }
    }
}

/// The exponentially scaled Bessel function e^{−|x|} I1(x), finite for every finite x; its
/// limit 0 at ±∞, NaN for NaN.
///
/// # Example
/// ```
/// use tprf::numerics::special::bessel_i1_scaled;
/// // For large x, e^{−x} I1(x) ≈ (2πx)^{−1/2} (1 − 3/(8x)).
/// let x = 1.0e6;
/// let approx = (1.0 - 3.0 / (8.0 * x)) / (2.0 * std::f64::consts::PI * x).sqrt();
/// assert!((bessel_i1_scaled(x) / approx - 1.0).abs() < 1e-12);
/// ```
pub fn bessel_i1_scaled(x: f64) -> f64 {
    let ax = x.abs();
    if x.is_nan() {
        return x;
    }
    if ax.is_infinite() {
        return 0.0;
    }
    if ax < I1_SERIES_LIMIT {
        x * i1_over_x_series(x) * (-ax).exp()
    } else {
        let v = i1_scaled_asymptotic(ax);
        if x < 0.0 {
            -v
        } else {
            v
        }
    }
}

/// I1(x)/x, even in x, with its limit ½ at x = 0. Overflows like I1 for |x| ≳ 713; +∞ at
/// ±∞, NaN for NaN.
///
/// # Example
/// ```
/// use tprf::numerics::special::{bessel_i1, bessel_i1_over_x};
/// assert_eq!(bessel_i1_over_x(0.0), 0.5);
/// assert!((bessel_i1_over_x(3.0) - bessel_i1(3.0) / 3.0).abs() < 1e-15);
/// ```
pub fn bessel_i1_over_x(x: f64) -> f64 {
    let ax = x.abs();
    if !x.is_finite() {
        return ax;
    }
    if ax < I1_SERIES_LIMIT {
        i1_over_x_series(ax)
    } else {
        i1_scaled_asymptotic(ax) * ax.exp() / ax
    }
}

/// ln Φ(z), the logarithm of the standard normal CDF, accurate in both tails (see the module
/// docs): no underflow for very negative z, and no cancellation for large positive z.
///
/// # Example
/// ```
/// use tprf::numerics::special::{erfc, ln_normal_cdf};
/// let z: f64 = -3.0;
/// let direct = (0.5 * erfc(-z / std::f64::consts::SQRT_2)).ln();
/// assert!((ln_normal_cdf(z) - direct).abs() < 1e-14);
/// // Φ(−40) ≈ 3.6·10⁻³⁵⁰ underflows f64, its logarithm does not.
/// assert!((ln_normal_cdf(-40.0) + 804.608).abs() < 1e-3);
/// ```
pub fn ln_normal_cdf(z: f64) -> f64 {
    if z > 0.0 {
        (-0.5 * erfc(z / SQRT_2)).ln_1p()
    } else if z > -30.0 {
        (0.5 * erfc(-z / SQRT_2)).ln()
    } else {
        // Asymptotic series Φ(z) = φ(z)/|z| · (1 − 1/z² + 3/z⁴ − 15/z⁶ + 105/z⁸ − …).
        let r = 1.0 / (z * z);
        let series = 1.0 - r * (1.0 - 3.0 * r * (1.0 - 5.0 * r * (1.0 - 7.0 * r)));
        -0.5 * z * z - (-z).ln() - 0.5 * (2.0 * PI).ln() + series.ln()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaled_i1_matches_abramowitz_stegun_table_9_8() {
        // Abramowitz & Stegun, Handbook of Mathematical Functions, table 9.8 (p. 416–417),
        // column e^{−x} I1(x), printed to 10 significant digits.
        for (x, table) in [
            (1.0, 0.2079104154),
            (2.0, 0.2152692892),
            (5.0, 0.1639722669),
            (10.0, 0.1212626814),
        ] {
            let got = bessel_i1_scaled(x);
            assert!(
                (got - table).abs() < 6e-11,
                "e^-x I1({x}) = {got}, A&S {table}"
            );
        }
    }

    #[test]
    #[allow(clippy::excessive_precision)] // the reference digits as mpmath printed them
    fn i1_matches_an_independent_30_digit_evaluation() {
        // mpmath 1.3.0 at 30 digits: besseli(1, x) and exp(-x)*besseli(1, x), an independent
        // arbitrary-precision implementation; both sides of the series/asymptotic switch.
        for (x, i1, scaled) in [
            (
                0.5,
                0.257894305390896316362479659523,
                0.156420803184871697142645527404,
            ),
            (
                2.0,
                1.590636854637329063382254425,
                0.215269289248937659158505143255,
            ),
            (
                10.0,
                2670.98830370125465434103196677,
                0.12126268138445551871895497033,
            ),
            (
                20.0,
                42454973.3851277701814099066586,
                0.0875062221832886653563300683152,
            ),
            (
                50.0,
                290307859010355679675.143325543,
                0.0559931238928953996438787075574,
            ),
        ] {
            assert!((bessel_i1(x) / i1 - 1.0).abs() < 2e-15, "I1({x})");
            assert!(
                (bessel_i1_scaled(x) / scaled - 1.0).abs() < 2e-15,
                "e^-x I1({x})"
            );
            assert!(
                (bessel_i1_over_x(x) * x / i1 - 1.0).abs() < 2e-15,
                "I1({x})/{x}"
            );
            assert_eq!(bessel_i1(-x), -bessel_i1(x));
            assert_eq!(bessel_i1_scaled(-x), -bessel_i1_scaled(x));
        }
        // Small x: I1(x)/x = 1/2 + x²/16 + x⁴/384 + …, so at x = 1e−4 it is 0.5 + 6.25e−10
        // up to 3e−19, below the ulp of 0.5 (1.1e−16).
        assert!((bessel_i1_over_x(1e-4) - (0.5 + 6.25e-10)).abs() <= 1.2e-16);
        // Non-finite arguments return at once (the series would never stop on a NaN).
        assert!(bessel_i1(f64::NAN).is_nan() && bessel_i1_scaled(f64::NAN).is_nan());
        assert!(bessel_i1_over_x(f64::NAN).is_nan());
        assert_eq!(bessel_i1(f64::NEG_INFINITY), f64::NEG_INFINITY);
        assert_eq!(bessel_i1_scaled(f64::INFINITY), 0.0);
        assert_eq!(bessel_i1_over_x(f64::NEG_INFINITY), f64::INFINITY);
    }

    #[test]
    fn ln_normal_cdf_matches_direct_and_asymptotic_regimes() {
        // Where erfc is accurate, ln Φ(z) = ln(erfc(−z/√2)/2) directly.
        for z in [-29.0, -10.0, -1.0, -0.1] {
            let direct = (0.5 * erfc(-z / SQRT_2)).ln();
            assert!((ln_normal_cdf(z) - direct).abs() < 1e-12 * direct.abs());
        }
        // Upper tail: ln(1 − p) = −p − p²/2 − p³/3 − … with p = Φ(−5) = 2.87e-7.
        let p = 0.5 * erfc(5.0 / SQRT_2);
        let series = -p - p * p / 2.0 - p * p * p / 3.0;
        assert!((ln_normal_cdf(5.0) - series).abs() < 1e-12 * p);
        // Continuity across the switch to the asymptotic series at z = −30.
        let below = ln_normal_cdf(-30.000001);
        let above = ln_normal_cdf(-29.999999);
        assert!((below - above).abs() < 1e-4, "{below} {above}");
        // mpmath 1.3.0 at 30 digits: log(ncdf(-40)) = -804.608442013754...
        assert!((ln_normal_cdf(-40.0) + 804.608442013754).abs() < 1e-9);
    }
}
