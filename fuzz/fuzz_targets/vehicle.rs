//! A vehicle file's text (paper 001's sizing), then its sizing report.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(src) = std::str::from_utf8(data) {
        let path = Path::new("fuzz_vehicle.toml");
        if let Ok(v) = dronecoil::power::vehicle_file::SizingVehicle::from_source(path, src) {
            let _ = dronecoil::power::sizing::report(&v);
        }
    }
});
