//! A model: its URDF, a line `#--- sidecar ---`, then its sidecar TOML.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (urdf, sidecar) = text.split_once("#--- sidecar ---").unwrap_or((text, ""));
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/fuzz.urdf");
    let _ = dronecoil::config::model::Model::from_sources(&path, urdf, sidecar);
});
