//! Radical sums as text: `Display` writes the canonical form, `FromStr` reads any sum of
//! rational multiples of square roots of rationals.

use super::{RadicalSum, TimeError};
use crate::scalar::{format_exact, parse_exact, Exact};
use num_traits::One;

/// Written as `"3/2+1/4*sqrt(5)-sqrt(7)"`: the rational part first, then `c*sqrt(b)` with
/// `b` increasing (`sqrt(b)` for `c = 1`, `-sqrt(b)` for `c = −1`); `"0"` for zero.
impl std::fmt::Display for RadicalSum {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.terms.is_empty() {
            return write!(f, "0");
        }
        for (i, t) in self.terms.iter().enumerate() {
            let text = if t.radicand.is_one() {
                format_exact(&t.coeff)
            } else if t.coeff.is_one() {
                format!("sqrt({})", t.radicand)
            } else if t.coeff == -Exact::one() {
                format!("-sqrt({})", t.radicand)
            } else {
                format!("{}*sqrt({})", format_exact(&t.coeff), t.radicand)
            };
            if i > 0 && !text.starts_with('-') {
                write!(f, "+")?;
            }
            write!(f, "{text}")?;
        }
        Ok(())
    }
}

/// Reads the form written by `Display`, and more generally any sum of terms `r`,
/// `r*sqrt(s)`, `sqrt(s)` with rationals `r`, `s ≥ 0` (integers, `p/q`, decimals); spaces are
/// ignored. The result is canonical, so `"sqrt(8)"` reads as `2*sqrt(2)`.
impl std::str::FromStr for RadicalSum {
    type Err = TimeError;
    fn from_str(text: &str) -> Result<Self, TimeError> {
        let err = |why: &str| TimeError::Parse {
            text: text.to_string(),
            why: why.to_string(),
        };
        let s: String = text.chars().filter(|c| !c.is_whitespace()).collect();
        if s.is_empty() {
            return Err(err("empty"));
        }
        // Split at top-level signs that are not exponent signs.
        let chars: Vec<char> = s.chars().collect();
        let mut pieces: Vec<String> = Vec::new();
        let mut cur = String::new();
        let mut depth = 0i32;
        for (i, &c) in chars.iter().enumerate() {
            match c {
                '(' => depth += 1,
                ')' => {
                    depth -= 1;
                    if depth < 0 {
                        return Err(err("unbalanced parentheses"));
                    }
                }
                '+' | '-' if depth == 0 && i > 0 => {
                    let prev = chars[i - 1];
                    if !matches!(prev, 'e' | 'E' | '*' | '(' | '+' | '-') {
                        pieces.push(std::mem::take(&mut cur));
                    }
                }
                _ => {}
            }
            cur.push(c);
        }
        if depth != 0 {
            return Err(err("unbalanced parentheses"));
        }
        pieces.push(cur);
        let mut acc = RadicalSum::zero();
        for p in pieces {
            let (neg, body) = match p.strip_prefix('-') {
                Some(b) => (true, b),
                None => (false, p.strip_prefix('+').unwrap_or(&p)),
            };
            if body.is_empty() {
                return Err(err("empty term"));
            }
            if body.starts_with(['+', '-']) {
                return Err(err("two signs in a row"));
            }
            let (coeff_text, sqrt_arg) = if let Some(inner) = body.strip_prefix("sqrt(") {
                ("1", Some(inner))
            } else if let Some(i) = body.find("*sqrt(") {
                (&body[..i], Some(&body[i + 6..]))
            } else {
                (body, None)
            };
            let mut coeff = parse_exact(coeff_text)
                .map_err(|e| err(&format!("bad coefficient \"{coeff_text}\": {}", e.why)))?;
            if neg {
                coeff = -coeff;
            }
            let term = match sqrt_arg {
                None => RadicalSum::from_rational(coeff),
                Some(inner) => {
                    let arg = inner.strip_suffix(')').ok_or_else(|| {
                        err("sqrt( without a closing parenthesis at the end of the term")
                    })?;
                    let r = parse_exact(arg)
                        .map_err(|e| err(&format!("bad radicand \"{arg}\": {}", e.why)))?;
                    RadicalSum::scaled_sqrt(&coeff, &r).map_err(|e| err(&e.to_string()))?
                }
            };
            acc = &acc + &term;
        }
        Ok(acc)
    }
}
