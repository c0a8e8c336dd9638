//! A coil file's text.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(src) = std::str::from_utf8(data) {
        let _ = dronecoil::wpt::coil::Coil::from_source(Path::new("fuzz_coil.toml"), src);
    }
});
