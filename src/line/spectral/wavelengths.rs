//! Wavelength lists: numbers in nm, named lines and bands.

use super::{check_wavelength, SpectralError};
use crate::scalar::{parse_exact, Exact};

/// Named spectral lines (Fraunhofer designations, nm) for wavelength lists: `F` 486.13 (H),
/// `d` 587.56 (He), `C` 656.27 (H), `e` 546.07 (Hg), `g` 435.83 (Hg).
pub const NAMED_LINES: [(&str, &str); 5] = [
    ("F", "486.13"),
    ("d", "587.56"),
    ("C", "656.27"),
    ("e", "546.07"),
    ("g", "435.83"),
];

/// Parses a wavelength list: comma-separated exact numbers in nm and named lines
/// ([`NAMED_LINES`]), or a band `START:END:COUNT` (COUNT evenly spaced wavelengths from START
/// to END inclusive), e.g. `visible` = `400:700:31`.
///
/// # Example
/// ```
/// use tprf::line::spectral::parse_wavelengths;
/// use tprf::parse_exact as q;
/// assert_eq!(parse_wavelengths("450,F").unwrap(), vec![q("450")?, q("486.13")?]);
/// assert_eq!(parse_wavelengths("400:700:4").unwrap(), vec![q("400")?, q("500")?, q("600")?, q("700")?]);
/// assert!(parse_wavelengths("-5").is_err());
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn parse_wavelengths(text: &str) -> Result<Vec<Exact>, SpectralError> {
    let text = if text == "visible" {
        "400:700:31"
    } else {
        text
    };
    let number = |s: &str| -> Result<Exact, SpectralError> {
        let s = s.trim();
        let s = NAMED_LINES
            .iter()
            .find(|(name, _)| *name == s)
            .map_or(s, |(_, v)| *v);
        parse_exact(s).map_err(|e| SpectralError::Parse(format!("{s:?}: {e}")))
    };
    let list = if let [start, end, count] = text.split(':').collect::<Vec<_>>()[..] {
        let (a, b) = (number(start)?, number(end)?);
        let c: usize = count
            .trim()
            .parse()
            .map_err(|_| SpectralError::Parse(format!("count {count:?} is not a whole number")))?;
        if !(1..=100_000).contains(&c) || (c == 1 && a != b) || b < a {
            return Err(SpectralError::Parse(format!(
                "band {text:?}: need START ≤ END and 2 ≤ COUNT ≤ 100000 (or COUNT = 1 with START = END)"
            )));
        }
        (0..c)
            .map(|i| {
                if c == 1 {
                    a.clone()
                } else {
                    a.clone()
                        + (b.clone() - a.clone())
                            * Exact::new((i as i64).into(), ((c - 1) as i64).into())
                }
            })
            .collect()
    } else {
        text.split(',').map(number).collect::<Result<Vec<_>, _>>()?
    };
    for (k, w) in list.iter().enumerate() {
        check_wavelength(&format!("wavelengths[{k}]"), w)?;
    }
    if list.is_empty() {
        return Err(SpectralError::NoWavelengths);
    }
    Ok(list)
}
