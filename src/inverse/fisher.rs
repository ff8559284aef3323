//! Fisher information and the Cramér–Rao bound for a parametric mean waveform.
//!
//! A measurement y ∈ ℝⁿ has mean μ(θ), θ ∈ ℝᵖ. For independent noise:
//!
//! - white Gaussian noise of standard deviation σ_n: F = JᵀJ / σ_n², with J = ∂μ/∂θ;
//! - Poisson counts (var yᵢ = μᵢ): F = Σᵢ ∇μᵢ ∇μᵢᵀ / μᵢ.
//!
//! Any unbiased estimator has covariance ≥ F⁻¹ ([`cramer_rao`]). The Jacobian is taken by
//! central differences ([`crate::numerics::optimise::central_jacobian`]) with step
//! hⱼ = ε^{1/3}·max(|θⱼ|, 1) unless steps are given (truncation error O(h²), rounding
//! O(ε/h)).
//!
//! # Hand-derived check (tested)
//!
//! μ(t) = A exp(−(t − t0)²/(2σ²)) sampled at spacing Δ ≪ σ, with t0 the only unknown:
//! ∂μ/∂t0 = A (t − t0)/σ² · exp(−(t − t0)²/(2σ²)), so
//! Σᵢ (∂μᵢ/∂t0)² ≈ (1/Δ) ∫ A² s²/σ⁴ e^{−s²/σ²} ds = (A²/Δ)(1/σ⁴)(√π σ³/2) = A²√π/(2σΔ),
//! and var(t̂0) ≥ σ_n² · 2σΔ/(A²√π). For Poisson counts,
//! Σᵢ (∂μᵢ/∂t0)²/μᵢ ≈ (A/(Δσ⁴)) ∫ s² e^{−s²/(2σ²)} ds = A√(2π)/(σΔ). Sums of such smooth,
//! rapidly decaying functions on a grid equal the integral/Δ up to terms of order
//! exp(−π²σ²/Δ²) (Poisson summation), so at Δ = σ/4 the approximation is exact to rounding.
//!
//! # Example
//! ```
//! use tprf::inverse::fisher::{cramer_rao, fisher_gaussian};
//! // Mean level θ0 observed in 100 samples with σ_n = 2: var ≥ σ_n²/n = 0.04.
//! let f = fisher_gaussian(&|th: &[f64]| vec![th[0]; 100], &[3.0], 2.0, None).unwrap();
//! let crb = cramer_rao(&f).unwrap();
//! assert!((crb[(0, 0)] - 0.04).abs() < 1e-9);
//! ```

use crate::inverse::{check_positive, InverseError};
use crate::numerics::optimise::central_jacobian;
use nalgebra::DMatrix;

/// A parametric mean waveform: θ ↦ μ(θ).
pub type MeanModel<'a> = &'a dyn Fn(&[f64]) -> Vec<f64>;

/// The Fisher information JᵀJ/σ_n² of a mean waveform in white Gaussian noise of standard
/// deviation `sigma_n` (> 0).
pub fn fisher_gaussian(
    model: MeanModel<'_>,
    theta: &[f64],
    sigma_n: f64,
    steps: Option<&[f64]>,
) -> Result<DMatrix<f64>, InverseError> {
    check_positive("sigma_n", sigma_n)?;
    let j = central_jacobian(model, theta, steps)?;
    Ok(j.transpose() * &j / (sigma_n * sigma_n))
}

/// The Fisher information Σᵢ ∇μᵢ∇μᵢᵀ/μᵢ of Poisson counts with mean μ(θ).
///
/// Samples with μᵢ = 0 and ∇μᵢ = 0 contribute nothing (their limit); μᵢ < 0, or μᵢ = 0 with
/// a nonzero gradient (infinite information), is an error.
///
/// # Example
/// ```
/// use tprf::inverse::fisher::{cramer_rao, fisher_poisson};
/// // n bins of mean λ each: var(λ̂) ≥ λ/n.
/// let f = fisher_poisson(&|th: &[f64]| vec![th[0]; 50], &[4.0], None).unwrap();
/// assert!((cramer_rao(&f).unwrap()[(0, 0)] - 4.0 / 50.0).abs() < 1e-9);
/// ```
pub fn fisher_poisson(
    model: MeanModel<'_>,
    theta: &[f64],
    steps: Option<&[f64]>,
) -> Result<DMatrix<f64>, InverseError> {
    let j = central_jacobian(model, theta, steps)?;
    let mu = model(theta);
    let p = theta.len();
    let mut f = DMatrix::zeros(p, p);
    for (i, &m) in mu.iter().enumerate() {
        let row = j.row(i);
        let zero_grad = row.iter().all(|&g| g == 0.0);
        if m < 0.0 || m.is_nan() || (m == 0.0 && !zero_grad) {
            return Err(InverseError::InvalidParameter {
                name: "model output",
                value: format!("μ[{i}] = {m}"),
                why: "Poisson means must be > 0 (or 0 with zero gradient)",
            });
        }
        if m == 0.0 {
            continue;
        }
        f += row.transpose() * row / m;
    }
    Ok(f)
}

/// The Cramér–Rao bound F⁻¹ (the covariance bound of unbiased estimators).
///
/// Errors with [`InverseError::Singular`] when F is not positive definite (some parameter
/// combination is not identifiable), and on a non-square or non-finite matrix.
pub fn cramer_rao(fisher: &DMatrix<f64>) -> Result<DMatrix<f64>, InverseError> {
    if fisher.is_empty() {
        return Err(InverseError::EmptyMeasurement { what: "fisher" });
    }
    if !fisher.is_square() {
        return Err(InverseError::InvalidParameter {
            name: "fisher",
            value: format!("{}×{}", fisher.nrows(), fisher.ncols()),
            why: "the Fisher information must be square",
        });
    }
    if fisher.iter().any(|x| !x.is_finite()) {
        return Err(InverseError::InvalidParameter {
            name: "fisher",
            value: "non-finite entry".into(),
            why: "every entry must be finite",
        });
    }
    // Scale to unit diagonal so that the definiteness test is relative.
    let d: Vec<f64> = (0..fisher.nrows()).map(|i| fisher[(i, i)]).collect();
    if d.iter().any(|&x| x <= 0.0) {
        return Err(InverseError::Singular {
            what: "Fisher information",
        });
    }
    let s = DMatrix::from_fn(fisher.nrows(), fisher.ncols(), |i, j| {
        fisher[(i, j)] / (d[i] * d[j]).sqrt()
    });
    let chol = s.cholesky().ok_or(InverseError::Singular {
        what: "Fisher information",
    })?;
    let l = chol.l();
    let min_pivot = (0..l.nrows())
        .map(|i| l[(i, i)])
        .fold(f64::INFINITY, f64::min);
    if min_pivot < 1e-7 {
        // Condition number of the scaled matrix beyond ~1e14: numerically singular.
        return Err(InverseError::Singular {
            what: "Fisher information",
        });
    }
    let inv = chol.inverse();
    Ok(DMatrix::from_fn(inv.nrows(), inv.ncols(), |i, j| {
        inv[(i, j)] / (d[i] * d[j]).sqrt()
    }))
}

/// The Cramér–Rao standard deviations √(F⁻¹)ⱼⱼ.
pub fn crb_std(fisher: &DMatrix<f64>) -> Result<Vec<f64>, InverseError> {
    let c = cramer_rao(fisher)?;
    Ok((0..c.nrows()).map(|i| c[(i, i)].sqrt()).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pulse(th: &[f64], b: f64) -> Vec<f64> {
        // θ = (t0) or (B, A, t0, σ); grid t_i = iΔ, Δ = 1/4, 160 samples on [0, 40).
        let (bg, a, t0, s) = if th.len() == 1 {
            (b, 2.0, th[0], 1.0)
        } else {
            (th[0], th[1], th[2], th[3])
        };
        (0..160)
            .map(|i| {
                let t = 0.25 * i as f64;
                bg + a * (-(t - t0).powi(2) / (2.0 * s * s)).exp()
            })
            .collect()
    }

    #[test]
    fn gaussian_pulse_timing_bound_matches_the_hand_derivation() {
        // A = 2, σ = 1, Δ = 1/4, σ_n = 0.1: var ≥ σ_n²·2σΔ/(A²√π).
        let want = 0.01 * 2.0 * 0.25 / (4.0 * std::f64::consts::PI.sqrt());
        let f1 = fisher_gaussian(&|th: &[f64]| pulse(th, 0.0), &[20.1], 0.1, None).unwrap();
        let v1 = cramer_rao(&f1).unwrap()[(0, 0)];
        assert!((v1 / want - 1.0).abs() < 1e-6, "{v1} vs {want}");
        // With background, amplitude and width unknown too, t0 decouples by parity: same bound.
        let f4 = fisher_gaussian(
            &|th: &[f64]| pulse(th, 0.0),
            &[0.3, 2.0, 20.1, 1.0],
            0.1,
            None,
        )
        .unwrap();
        let v4 = cramer_rao(&f4).unwrap()[(2, 2)];
        assert!((v4 / want - 1.0).abs() < 1e-5, "{v4} vs {want}");
        // Parity: t0 is uncorrelated with B, A and σ (odd against even derivatives).
        let c = cramer_rao(&f4).unwrap();
        for k in [0, 1, 3] {
            assert!(c[(2, k)].abs() < 1e-6 * (c[(2, 2)] * c[(k, k)]).sqrt());
        }
    }

    #[test]
    fn poisson_pulse_timing_bound_matches_the_hand_derivation() {
        // F = A√(2π)/(σΔ) with A = 2, σ = 1, Δ = 1/4.
        let want = 1.0 / (2.0 * (2.0 * std::f64::consts::PI).sqrt() / 0.25);
        let f = fisher_poisson(&|th: &[f64]| pulse(th, 0.0), &[20.1], None).unwrap();
        let v = cramer_rao(&f).unwrap()[(0, 0)];
        assert!((v / want - 1.0).abs() < 1e-6, "{v} vs {want}");
    }

    #[test]
    fn bad_inputs_are_reported() {
        let m = |th: &[f64]| vec![th[0] + th[1]; 10];
        assert_eq!(
            fisher_gaussian(&m, &[], 1.0, None),
            Err(InverseError::EmptyMeasurement { what: "theta" })
        );
        assert!(matches!(
            fisher_gaussian(&m, &[f64::NAN, 1.0], 1.0, None),
            Err(InverseError::InvalidParameter { name: "theta", .. })
        ));
        assert!(matches!(
            fisher_gaussian(&m, &[1.0, 1.0], 0.0, None),
            Err(InverseError::InvalidParameter {
                name: "sigma_n",
                ..
            })
        ));
        // Only θ0 + θ1 is identifiable.
        let f = fisher_gaussian(&m, &[1.0, 1.0], 1.0, None).unwrap();
        assert_eq!(
            cramer_rao(&f),
            Err(InverseError::Singular {
                what: "Fisher information"
            })
        );
        // μ = 0 with a nonzero gradient has infinite Poisson information.
        assert!(matches!(
            fisher_poisson(&|th: &[f64]| vec![th[0]], &[0.0], None),
            Err(InverseError::InvalidParameter {
                name: "model output",
                ..
            })
        ));
    }
}
