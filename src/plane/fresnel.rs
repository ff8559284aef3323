//! Oblique Fresnel for unpolarised light, Snell's law and total internal reflection
//! (REFERENCE §8).
//!
//! For light going from index n₁ into n₂ at incidence angle θi,
//! cos θt = √(1 − (n₁/n₂)² sin² θi), and
//!
//! - rs = (n₁ cos θi − n₂ cos θt)/(n₁ cos θi + n₂ cos θt),
//! - rp = (n₂ cos θi − n₁ cos θt)/(n₂ cos θi + n₁ cos θt),
//! - R = (rs² + rp²)/2, T = 1 − R (a lossless boundary).
//!
//! When (n₁/n₂) sin θi > 1 the light is totally reflected: R = 1.

use super::geometry::exact_sqrt;
use crate::scalar::Exact;
use num_traits::{One, Signed, Zero};

/// cos θt by Snell's law, or `None` for total internal reflection.
///
/// # Example
/// ```
/// use tprf::plane::fresnel::cos_transmitted;
/// // From glass (1.5) into air at 45°: (1.5)² · 1/2 = 1.125 > 1, totally reflected.
/// assert_eq!(cos_transmitted(1.5, 1.0, 0.5f64.sqrt()), None);
/// assert!((cos_transmitted(1.0, 1.5, 1.0).unwrap() - 1.0).abs() < 1e-15);
/// ```
pub fn cos_transmitted(n1: f64, n2: f64, cos_i: f64) -> Option<f64> {
    let eta = n1 / n2;
    let s2 = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if s2 > 1.0 {
        None
    } else {
        Some((1.0 - s2).sqrt())
    }
}

/// The unpolarised reflectance R for light from n₁ into n₂ with |cos θi| = `cos_i` (1 under
/// total internal reflection).
///
/// # Example
/// ```
/// use tprf::plane::fresnel::reflectance;
/// // Air to glass: 4 % at normal incidence, ≈ 5.02 % at 45° (REFERENCE §8).
/// assert!((reflectance(1.0, 1.5, 1.0) - 0.04).abs() < 1e-15);
/// assert!((reflectance(1.0, 1.5, 0.5f64.sqrt()) - 0.0502).abs() < 1e-4);
/// ```
pub fn reflectance(n1: f64, n2: f64, cos_i: f64) -> f64 {
    let Some(ct) = cos_transmitted(n1, n2, cos_i) else {
        return 1.0;
    };
    let ci = cos_i;
    let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let rp = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
    if !(rs.is_finite() && rp.is_finite()) {
        // Grazing from both sides (ci = ct = 0): everything is reflected.
        return 1.0;
    }
    ((rs * rs + rp * rp) / 2.0).min(1.0)
}

/// The exact reflectance when cos θi and cos θt are both rational (normal incidence, or a
/// Pythagorean geometry), else `None`. `cos_i2` is cos² θi.
///
/// # Example
/// ```
/// use tprf::{parse_exact as q, plane::fresnel::reflectance_exact};
/// // Normal incidence from air into n = 3/2: ((1 − 3/2)/(1 + 3/2))² = 1/25.
/// assert_eq!(reflectance_exact(&q("1").unwrap(), &q("3/2").unwrap(), &q("1").unwrap()), Some(q("1/25").unwrap()));
/// assert_eq!(reflectance_exact(&q("1").unwrap(), &q("3/2").unwrap(), &q("1/2").unwrap()), None);
/// // From glass at 45° (cos² = 1/2): total internal reflection, exactly 1.
/// assert_eq!(reflectance_exact(&q("3/2").unwrap(), &q("1").unwrap(), &q("1/2").unwrap()), Some(q("1").unwrap()));
/// ```
pub fn reflectance_exact(n1: &Exact, n2: &Exact, cos_i2: &Exact) -> Option<Exact> {
    let eta = n1 / n2;
    let s2 = &eta * &eta * (Exact::one() - cos_i2);
    if s2 > Exact::one() {
        return Some(Exact::one());
    }
    let ci = exact_sqrt(cos_i2)?;
    let ct = exact_sqrt(&(Exact::one() - s2))?;
    let (a, b) = (n1 * &ci, n2 * &ct);
    let (c, d) = (n2 * &ci, n1 * &ct);
    if (&a + &b).is_zero() || (&c + &d).is_zero() {
        return Some(Exact::one());
    }
    let rs = (&a - &b) / (&a + &b);
    let rp = (&c - &d) / (&c + &d);
    let r = (&rs * &rs + &rp * &rp) / Exact::from_integer(2.into());
    Some(if r.is_negative() { Exact::zero() } else { r })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textbook_values() {
        // REFERENCE §8 check values for glass n = 1.5 from air.
        let brewster = 1.5f64.atan();
        assert!((brewster.to_degrees() - 56.31).abs() < 0.01);
        let ci = brewster.cos();
        let ct = cos_transmitted(1.0, 1.5, ci).unwrap();
        let rp = (1.5 * ci - ct) / (1.5 * ci + ct);
        assert!(rp.abs() < 1e-15);
        assert!((reflectance(1.0, 1.5, ci) - 0.0740).abs() < 1e-4);
        // The critical angle from inside: asin(1/1.5) ≈ 41.81°.
        let crit = (1.0f64 / 1.5).asin();
        assert!((crit.to_degrees() - 41.81).abs() < 0.01);
        assert!(reflectance(1.5, 1.0, (crit - 1e-6).cos()) < 1.0);
        assert_eq!(reflectance(1.5, 1.0, (crit + 1e-6).cos()), 1.0);
        // Reciprocity: R is the same from both sides at conjugate angles.
        let ci = 0.8f64;
        let ct = cos_transmitted(1.0, 1.5, ci).unwrap();
        assert!((reflectance(1.0, 1.5, ci) - reflectance(1.5, 1.0, ct)).abs() < 1e-15);
    }
}
