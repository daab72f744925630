//! The CSV time-series reader (`identify`'s input): any bytes either parse or give an
//! `InputError`; what parses writes back to CSV that reads back to the same series, and the
//! sample-time check never panics.
#![no_main]

use libfuzzer_sys::fuzz_target;
use xytable::io::timeseries::TimeSeries;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(ts) = TimeSeries::parse(text) else {
        return;
    };
    let _ = ts.uniform_dt();
    for name in &ts.names {
        assert!(ts.column(name).is_ok());
    }
    // Every value is finite (the reader refuses the rest), so the shortest round-trip
    // representation reads back exactly — unless a name needs CSV quoting, which to_csv
    // does not do (simulate writes plain names only).
    let plain = ts
        .names
        .iter()
        .all(|n| n.trim() == n && !n.is_empty() && !n.contains([',', '"', '\n', '\r', '\u{feff}']));
    if plain {
        let back = TimeSeries::parse(&ts.to_csv()).expect("what to_csv writes reads back");
        assert_eq!(back, ts);
    }
});
