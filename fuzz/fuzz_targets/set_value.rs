//! `--set` overrides, one `KEY=VALUE` per line, applied to the shipped `quad_hover_pad` world.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use std::sync::OnceLock;

fn world() -> &'static (std::path::PathBuf, String) {
    static W: OnceLock<(std::path::PathBuf, String)> = OnceLock::new();
    W.get_or_init(|| {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../worlds/quad_hover_pad.toml");
        let src = std::fs::read_to_string(&p).expect("the shipped world");
        (p, src)
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let overrides: Vec<(String, String)> = text
        .lines()
        .filter_map(|l| l.split_once('='))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let (path, src) = world();
    let _ = dronecoil::World::from_source_with_overrides(path, src.clone(), &overrides);
});
