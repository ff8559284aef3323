//! The measurement-file parser on arbitrary text: never a panic; a measurement that parses
//! can be written as JSON, CSV and .npy, and its JSON reads back as the same measurement.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tprf::sensor::{output, OutputFormat};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(m) = tprf::io::parse_measurement(text) else {
        return;
    };
    for format in [OutputFormat::Json, OutputFormat::Csv, OutputFormat::Npy] {
        let mut bytes = Vec::new();
        output::write_to(&m, format, &mut bytes).expect("a checked measurement writes");
        if format == OutputFormat::Json {
            let text = String::from_utf8(bytes).expect("JSON is UTF-8");
            let back = tprf::io::parse_measurement(&text).expect("our own output reads back");
            assert_eq!(back, m);
        }
    }
});
