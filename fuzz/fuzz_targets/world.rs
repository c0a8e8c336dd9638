//! A world file's text, read as `worlds/fuzz.toml` (its models resolve to the shipped ones).
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(src) = std::str::from_utf8(data) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../worlds/fuzz.toml");
        if let Ok(w) = dronecoil::World::from_source(&path, src) {
            let _ = w.warnings();
        }
    }
});
