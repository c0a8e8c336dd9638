//! Helpers shared by the integration tests.
#![allow(dead_code)]

use dronecoil::config::model::Model;
use dronecoil::config::world::World;
use std::path::{Path, PathBuf};

/// The crate's root folder.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Loads a world from `worlds/` with overrides, and its model.
pub fn load(world: &str, overrides: &[(&str, &str)]) -> (World, Model) {
    let ov: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let w = World::load_with_overrides(&root().join("worlds").join(world), &ov).expect("world");
    let m = Model::load(&w.model_path()).expect("model");
    (w, m)
}

/// Path of a file under the crate root.
pub fn path(rel: &str) -> PathBuf {
    root().join(rel)
}

/// Copies `models/` into `dir` so a test can break a file without touching the real one.
pub fn copy_models(dir: &Path) {
    let src = root().join("models");
    let dst = dir.join("models");
    std::fs::create_dir_all(&dst).unwrap();
    for e in std::fs::read_dir(src).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), dst.join(e.file_name())).unwrap();
        }
    }
}
