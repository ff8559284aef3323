//! The command-line spec parsers on arbitrary text: bins (`START,WIDTH,COUNT`), envelopes
//! (`gaussian:SIGMA`), noise (`shot:scale=K`) and exact numbers. Never a panic; what parses
//! prints and parses back to itself, and the kernels built from parsed envelopes give
//! finite values.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tprf::sensor::{Bins, Envelope, Kernel, Noise};

fuzz_target!(|data: &[u8]| {
    let Some((&selector, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    match selector % 4 {
        0 => {
            if let Ok(b) = text.parse::<Bins>() {
                assert!(b.count() >= 1 && b.count() as u64 <= tprf::sensor::MAX_BINS);
            }
        }
        1 => {
            // Two envelopes separated by `|`: pulse and response.
            let (a, b) = text.split_once('|').unwrap_or((text, "dirac"));
            if let (Ok(p), Ok(r)) = (a.parse::<Envelope>(), b.parse::<Envelope>()) {
                assert_eq!(p.to_string().parse::<Envelope>().expect("round trip"), p);
                if let Ok(k) = Kernel::new(&[p, r]) {
                    let (lo, hi) = k.support();
                    for t in [lo, 0.0, 0.5 * (lo + hi), hi, 1.0] {
                        let c = k.cdf(t);
                        assert!(
                            c.is_finite() && (-1e-9..=1.0 + 1e-9).contains(&c),
                            "cdf({t}) = {c}"
                        );
                        if let Some(d) = k.density(t) {
                            assert!(d.is_finite() && d >= 0.0, "density({t}) = {d}");
                        }
                    }
                }
            }
        }
        2 => {
            let _ = text.parse::<Noise>();
        }
        _ => {
            if let Ok(x) = tprf::parse_exact(text) {
                let back = tprf::parse_exact(&tprf::format_exact(&x)).expect("round trip");
                assert_eq!(back, x);
            }
        }
    }
});
