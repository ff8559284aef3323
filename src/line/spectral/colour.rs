//! Colour of a spectrum: CIE 1931 2° colour matching functions → XYZ → sRGB.
//!
//! **Data.** [`CIE_1931_2DEG_10NM`] is the CIE 1931 2° standard observer x̄(λ), ȳ(λ), z̄(λ)
//! at 380, 390, …, 780 nm, and [`D65_10NM`] the relative spectral power of CIE standard
//! illuminant D65 on the same grid (normalised to 100 at 560 nm). Both are the public CIE
//! tables (CIE 15:2004, Tables T.1 and T.4; ISO 11664-1/-2), here sampled every 10 nm from the
//! 1 nm / 5 nm tables as distributed by the Colour & Vision Research Laboratory (cvrl.org,
//! `ciexyz31_1.csv`) and the CIE. Between grid points the functions are interpolated
//! linearly; outside 380–780 nm they are 0.
//!
//! **Conversion.** A spectrum sampled at wavelengths λₖ (in nm, distinct) with powers Pₖ has
//! X = Σ Pₖ x̄(λₖ) Δλₖ (Y, Z alike), where Δλₖ is the sample's share of the wavelength axis
//! (half the distance between its neighbours; the full spacing at the two ends, so a uniform
//! grid gives the usual constant-Δλ CIE sum). Linear sRGB is the IEC 61966-2-1 matrix applied
//! to XYZ (D65 white), and display values use the sRGB transfer curve.
//!
//! For a spectral render, each wavelength's train is the response to a unit of energy
//! emitted at that wavelength; [`colour_weights`] scales the samples by an illuminant (the
//! emitter's spectrum) and normalises so that the illuminant itself, fully transmitted, has
//! Y = 1. So a non-absorbing, non-dispersive path under D65 renders white, (1, 1, 1).
//!
//! # Example
//! ```
//! use tprf::line::spectral::colour::{xyz_to_linear_srgb, spectrum_to_xyz, D65_10NM};
//! // D65 itself, on its own grid: white, (1, 1, 1) within the 10 nm sampling (< 1 %).
//! let d65: Vec<(f64, f64)> = (0..41).map(|k| (380.0 + 10.0 * k as f64, D65_10NM[k])).collect();
//! let xyz = spectrum_to_xyz(&d65).unwrap();
//! let rgb = xyz_to_linear_srgb([xyz[0] / xyz[1], 1.0, xyz[2] / xyz[1]]);
//! assert!(rgb.iter().all(|c| (c - 1.0).abs() < 0.01), "{rgb:?}");
//! ```

use super::SpectralError;

/// The first wavelength of the tables (nm).
pub const TABLE_START_NM: f64 = 380.0;
/// The spacing of the tables (nm).
pub const TABLE_STEP_NM: f64 = 10.0;

/// CIE 1931 2° standard observer (x̄, ȳ, z̄) at 380, 390, …, 780 nm (CIE 15:2004 Table T.1,
/// sampled every 10 nm).
#[rustfmt::skip]
pub const CIE_1931_2DEG_10NM: [[f64; 3]; 41] = [
    [0.001368, 0.000039, 0.006450], [0.004243, 0.000120, 0.020050], [0.014310, 0.000396, 0.067850],
    [0.043510, 0.001210, 0.207400], [0.134380, 0.004000, 0.645600], [0.283900, 0.011600, 1.385600],
    [0.348280, 0.023000, 1.747060], [0.336200, 0.038000, 1.772110], [0.290800, 0.060000, 1.669200],
    [0.195360, 0.090980, 1.287640], [0.095640, 0.139020, 0.812950], [0.032010, 0.208020, 0.465180],
    [0.004900, 0.323000, 0.272000], [0.009300, 0.503000, 0.158200], [0.063270, 0.710000, 0.078250],
    [0.165500, 0.862000, 0.042160], [0.290400, 0.954000, 0.020300], [0.433450, 0.994950, 0.008750],
    [0.594500, 0.995000, 0.003900], [0.762100, 0.952000, 0.002100], [0.916300, 0.870000, 0.001650],
    [1.026300, 0.757000, 0.001100], [1.062200, 0.631000, 0.000800], [1.002600, 0.503000, 0.000340],
    [0.854450, 0.381000, 0.000190], [0.642400, 0.265000, 0.000050], [0.447900, 0.175000, 0.000020],
    [0.283500, 0.107000, 0.000000], [0.164900, 0.061000, 0.000000], [0.087400, 0.032000, 0.000000],
    [0.046770, 0.017000, 0.000000], [0.022700, 0.008210, 0.000000], [0.011359, 0.004102, 0.000000],
    [0.005790, 0.002091, 0.000000], [0.002899, 0.001047, 0.000000], [0.001440, 0.000520, 0.000000],
    [0.000690, 0.000249, 0.000000], [0.000332, 0.000120, 0.000000], [0.000166, 0.000060, 0.000000],
    [0.000083, 0.000030, 0.000000], [0.000042, 0.000015, 0.000000],
];

/// CIE standard illuminant D65, relative spectral power at 380, 390, …, 780 nm (CIE 15:2004
/// Table T.1 / ISO 11664-2, sampled every 10 nm; 100 at 560 nm).
#[rustfmt::skip]
pub const D65_10NM: [f64; 41] = [
    49.9755, 54.6482, 82.7549, 91.4860, 93.4318, 86.6823, 104.865, 117.008, 117.812, 114.861,
    115.923, 108.811, 109.354, 107.802, 104.790, 107.689, 104.405, 104.046, 100.000, 96.3342,
    95.7880, 88.6856, 90.0062, 89.5991, 87.6987, 83.2886, 83.6992, 80.0268, 80.2146, 82.2778,
    78.2842, 69.7213, 71.6091, 74.3490, 61.6040, 69.8856, 75.0870, 63.5927, 46.4182, 66.8054,
    63.3828,
];

/// XYZ (D65) → linear sRGB, the matrix of IEC 61966-2-1.
pub const XYZ_TO_SRGB: [[f64; 3]; 3] = [
    [3.2406, -1.5372, -0.4986],
    [-0.9689, 1.8758, 0.0415],
    [0.0557, -0.2040, 1.0570],
];

/// Linear interpolation in a 10 nm table; 0 outside it.
fn interpolate<const N: usize, T: Copy>(
    table: &[T; N],
    nm: f64,
    lerp: impl Fn(T, T, f64) -> T,
    zero: T,
) -> T {
    if !nm.is_finite() {
        return zero;
    }
    let x = (nm - TABLE_START_NM) / TABLE_STEP_NM;
    if x < 0.0 || x > (N - 1) as f64 {
        return zero;
    }
    let k = (x.floor() as usize).min(N - 2);
    lerp(table[k], table[k + 1], x - k as f64)
}

/// The CIE 1931 2° colour matching functions (x̄, ȳ, z̄) at `nm` (linear between the 10 nm
/// points; 0 outside 380–780 nm).
///
/// # Example
/// ```
/// use tprf::line::spectral::colour::cmf;
/// assert_eq!(cmf(555.0)[1], (0.995 + 0.99495) / 2.0);
/// assert_eq!(cmf(300.0), [0.0; 3]);
/// ```
pub fn cmf(nm: f64) -> [f64; 3] {
    interpolate(
        &CIE_1931_2DEG_10NM,
        nm,
        |a, b, t| std::array::from_fn(|i| a[i] + t * (b[i] - a[i])),
        [0.0; 3],
    )
}

/// The relative spectral power of D65 at `nm` (linear between the 10 nm points; 0 outside
/// 380–780 nm).
pub fn d65(nm: f64) -> f64 {
    interpolate(&D65_10NM, nm, |a, b, t| a + t * (b - a), 0.0)
}

/// The spectrum of the light the emitters send out, for colour rendering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Illuminant {
    /// The same energy at every wavelength (CIE illuminant E).
    EqualEnergy,
    /// CIE standard illuminant D65 (daylight; sRGB's white).
    #[default]
    D65,
}

impl Illuminant {
    /// Its relative power at `nm`.
    pub fn power(self, nm: f64) -> f64 {
        match self {
            Illuminant::EqualEnergy => 1.0,
            Illuminant::D65 => d65(nm),
        }
    }
}

impl std::str::FromStr for Illuminant {
    type Err = SpectralError;
    fn from_str(s: &str) -> Result<Self, SpectralError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "d65" => Ok(Illuminant::D65),
            "e" | "equal" | "equal-energy" => Ok(Illuminant::EqualEnergy),
            _ => Err(SpectralError::Parse(format!(
                "illuminant {s:?}: expected \"d65\" or \"equal\""
            ))),
        }
    }
}

/// Each sample's share Δλ of the wavelength axis (see the module docs), for distinct
/// wavelengths in any order.
fn widths(nm: &[f64]) -> Result<Vec<f64>, SpectralError> {
    if nm.is_empty() {
        return Err(SpectralError::NoWavelengths);
    }
    if let Some((k, w)) = nm
        .iter()
        .enumerate()
        .find(|(_, w)| !(w.is_finite() && **w > 0.0))
    {
        return Err(SpectralError::NonPositiveWavelength {
            field: format!("wavelengths[{k}]"),
            value: w.to_string(),
        });
    }
    let mut order: Vec<usize> = (0..nm.len()).collect();
    order.sort_by(|&a, &b| nm[a].total_cmp(&nm[b]));
    for pair in order.windows(2) {
        if nm[pair[0]] == nm[pair[1]] {
            return Err(SpectralError::Parse(format!(
                "wavelengths[{}] = {} nm repeats wavelengths[{}]; colour needs distinct wavelengths",
                pair[1], nm[pair[1]], pair[0]
            )));
        }
    }
    let n = nm.len();
    let mut out = vec![1.0; n];
    if n == 1 {
        return Ok(out);
    }
    for (i, &k) in order.iter().enumerate() {
        let w = |j: usize| nm[order[j]];
        out[k] = if i == 0 {
            w(1) - w(0)
        } else if i == n - 1 {
            w(n - 1) - w(n - 2)
        } else {
            (w(i + 1) - w(i - 1)) / 2.0
        };
    }
    Ok(out)
}

/// The CIE XYZ of a spectrum given as (wavelength in nm, power) samples at distinct
/// wavelengths: X = Σ Pₖ x̄(λₖ) Δλₖ, and Y, Z alike.
pub fn spectrum_to_xyz(samples: &[(f64, f64)]) -> Result<[f64; 3], SpectralError> {
    let nm: Vec<f64> = samples.iter().map(|s| s.0).collect();
    let dl = widths(&nm)?;
    let mut xyz = [0.0; 3];
    for ((l, p), d) in samples.iter().zip(dl) {
        let c = cmf(*l);
        for i in 0..3 {
            xyz[i] += p * c[i] * d;
        }
    }
    Ok(xyz)
}

/// Per wavelength, the XYZ of a unit of energy emitted at it under `illuminant`, normalised
/// so that the illuminant itself (every sample 1) has Y = 1: a spectrum of per-wavelength
/// energies eₖ (relative to the emitted energy) then has XYZ = Σ eₖ·weightsₖ.
///
/// Errors: no wavelengths, a wavelength ≤ 0 or repeated, or no visible wavelength (the
/// illuminant's Y would be 0).
pub fn colour_weights(
    wavelengths_nm: &[f64],
    illuminant: Illuminant,
) -> Result<Vec<[f64; 3]>, SpectralError> {
    let dl = widths(wavelengths_nm)?;
    let raw: Vec<[f64; 3]> = wavelengths_nm
        .iter()
        .zip(dl)
        .map(|(&l, d)| {
            let c = cmf(l);
            let s = illuminant.power(l) * d;
            [c[0] * s, c[1] * s, c[2] * s]
        })
        .collect();
    let white: f64 = raw.iter().map(|c| c[1]).sum();
    if white <= 0.0 {
        return Err(SpectralError::Parse(format!(
            "no visible wavelength among {} (the colour matching functions cover 380–780 nm)",
            wavelengths_nm.len()
        )));
    }
    Ok(raw
        .into_iter()
        .map(|c| [c[0] / white, c[1] / white, c[2] / white])
        .collect())
}

/// Linear sRGB of an XYZ colour (IEC 61966-2-1 matrix; not clipped).
pub fn xyz_to_linear_srgb(xyz: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| (0..3).map(|j| XYZ_TO_SRGB[i][j] * xyz[j]).sum())
}

/// The sRGB transfer curve of a linear value, clipped to [0, 1].
pub fn srgb_encode(linear: f64) -> f64 {
    let c = if linear.is_nan() {
        0.0
    } else {
        linear.clamp(0.0, 1.0)
    };
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// An 8-bit sRGB display colour of an XYZ colour scaled by `exposure` (the Y that maps to the
/// white level): linear sRGB, negative channels (out of gamut) clipped to 0, channels above 1
/// clipped to 1, then the transfer curve.
pub fn xyz_to_srgb8(xyz: [f64; 3], exposure: f64) -> [u8; 3] {
    let scale = if exposure > 0.0 && exposure.is_finite() {
        1.0 / exposure
    } else {
        0.0
    };
    let rgb = xyz_to_linear_srgb([xyz[0] * scale, xyz[1] * scale, xyz[2] * scale]);
    rgb.map(|c| (srgb_encode(c) * 255.0).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrix_maps_the_d65_white_point_to_white() {
        // The D65 white point XYZ = (0.9505, 1, 1.0890) (IEC 61966-2-1) is sRGB (1, 1, 1):
        // e.g. R = 3.2406·0.9505 − 1.5372 − 0.4986·1.0890 = 1.000015.
        let rgb = xyz_to_linear_srgb([0.9505, 1.0, 1.0890]);
        for c in rgb {
            assert!((c - 1.0).abs() < 2e-4, "{rgb:?}");
        }
    }

    #[test]
    fn d65_through_the_tables_is_white_and_700_nm_is_red() {
        let nm: Vec<f64> = (0..41).map(|k| 380.0 + 10.0 * k as f64).collect();
        let w = colour_weights(&nm, Illuminant::D65).unwrap();
        let mut xyz = [0.0; 3];
        for c in &w {
            for i in 0..3 {
                xyz[i] += c[i];
            }
        }
        assert!((xyz[1] - 1.0).abs() < 1e-12);
        // D65's chromaticity is (0.3127, 0.3290) (CIE 15); the 10 nm sum is within 1e-3.
        let s = xyz[0] + xyz[1] + xyz[2];
        assert!((xyz[0] / s - 0.3127).abs() < 1e-3, "x = {}", xyz[0] / s);
        assert!((xyz[1] / s - 0.3290).abs() < 1e-3, "y = {}", xyz[1] / s);
        let rgb = xyz_to_linear_srgb(xyz);
        for c in rgb {
            assert!((c - 1.0).abs() < 0.01, "{rgb:?}");
        }
        assert_eq!(xyz_to_srgb8(xyz, 1.0), [255, 255, 255]);
        // Monochromatic 700 nm: XYZ ∝ (0.011359, 0.004102, 0), so by hand
        // R = 3.2406·0.011359 − 1.5372·0.004102 = 0.030505, G = −0.9689·0.011359 +
        // 1.8758·0.004102 = −0.003311, B = 0.0557·0.011359 − 0.2040·0.004102 = −0.000204.
        let rgb = xyz_to_linear_srgb(cmf(700.0));
        assert!((rgb[0] - 0.030505).abs() < 1e-6, "{rgb:?}");
        assert!((rgb[1] + 0.003311).abs() < 1e-6, "{rgb:?}");
        assert!((rgb[2] + 0.000204).abs() < 1e-6, "{rgb:?}");
        let px = xyz_to_srgb8(cmf(700.0), cmf(700.0)[1]);
        assert!(px[0] == 255 && px[1] == 0 && px[2] == 0, "{px:?}");
        // 530 nm is green-dominant, 450 nm blue-dominant.
        let g = xyz_to_linear_srgb(cmf(530.0));
        assert!(g[1] > g[0] && g[1] > g[2], "{g:?}");
        let b = xyz_to_linear_srgb(cmf(450.0));
        assert!(b[2] > b[0] && b[2] > b[1], "{b:?}");
    }

    #[test]
    fn bad_wavelength_lists_are_errors() {
        assert!(colour_weights(&[], Illuminant::D65).is_err());
        assert!(colour_weights(&[500.0, 500.0], Illuminant::D65).is_err());
        assert!(colour_weights(&[-1.0], Illuminant::D65).is_err());
        assert!(colour_weights(&[1000.0, 1100.0], Illuminant::D65).is_err());
        // Uneven spacing: interior samples get half their neighbours' distance.
        assert_eq!(
            widths(&[400.0, 420.0, 410.0]).unwrap(),
            vec![10.0, 10.0, 10.0]
        );
        assert_eq!(
            widths(&[400.0, 410.0, 440.0]).unwrap(),
            vec![10.0, 20.0, 30.0]
        );
    }
}
