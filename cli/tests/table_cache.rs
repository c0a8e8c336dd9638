//! The pose table, built once: a second run of a coil world reads it from the disk cache,
//! editing a coil's windings rebuilds it (its resistance does not), a corrupt file is rebuilt,
//! a sweep builds it at most once, and `DRONECOIL_CACHE_DIR=off` writes nothing.

#[path = "../../tests/common.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// A copy of the models and of the hover-pad world (2 s) under `dir`.
fn world_in(dir: &Path) -> PathBuf {
    common::copy_models(dir);
    let w = dir.join("worlds");
    std::fs::create_dir_all(&w).unwrap();
    let p = w.join("pad.toml");
    std::fs::copy(common::root().join("worlds/quad_hover_pad.toml"), &p).unwrap();
    p
}

/// Runs `world` with the cache in `cache`; returns (built, from disk, from memory).
fn run(world: &Path, cache: &Path, out: &Path) -> (u64, u64, u64) {
    let o = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
        .args(["run", world.to_str().unwrap(), "--duration", "0.2", "--out"])
        .arg(out)
        .env("DRONECOIL_CACHE_DIR", cache)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let n = |k: &str| m[k].as_u64().unwrap_or_else(|| panic!("{k} in {m}"));
    (
        n("coupling_tables_built"),
        n("coupling_tables_from_disk"),
        n("coupling_tables_from_memory"),
    )
}

fn cache_files(cache: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(cache)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn a_second_run_reads_the_table_and_editing_the_windings_rebuilds_it() {
    let tmp = tempfile::tempdir().unwrap();
    let world = world_in(tmp.path());
    let cache = tmp.path().join("cache");
    let out = tmp.path().join("out");
    assert_eq!(run(&world, &cache, &out), (1, 0, 0));
    let files = cache_files(&cache);
    assert_eq!(files.len(), 1, "{files:?}");
    assert_eq!(run(&world, &cache, &out), (0, 1, 0));

    // The receiver's resistance is not in the table: still read from the cache.
    let rx = tmp.path().join("models/coils/paper_rx.toml");
    let text = std::fs::read_to_string(&rx).unwrap();
    std::fs::write(
        &rx,
        text.replace("resistance_ohm = 0.0325", "resistance_ohm = 0.04"),
    )
    .unwrap();
    assert_eq!(run(&world, &cache, &out), (0, 1, 0));
    // Its windings are: a new table, beside the first.
    std::fs::write(&rx, text.replace("turns_radial = 10", "turns_radial = 9")).unwrap();
    assert_eq!(run(&world, &cache, &out), (1, 0, 0));
    assert_eq!(cache_files(&cache).len(), 2);
    assert_eq!(run(&world, &cache, &out), (0, 1, 0));

    // A truncated file and a flipped byte are detected, rebuilt and rewritten.
    for f in cache_files(&cache) {
        let b = std::fs::read(&f).unwrap();
        std::fs::write(&f, &b[..b.len() / 2]).unwrap();
    }
    assert_eq!(run(&world, &cache, &out), (1, 0, 0));
    for f in cache_files(&cache) {
        let mut b = std::fs::read(&f).unwrap();
        let mid = b.len() / 2;
        b[mid] ^= 0x10;
        std::fs::write(&f, b).unwrap();
    }
    assert_eq!(run(&world, &cache, &out), (1, 0, 0));
    assert_eq!(run(&world, &cache, &out), (0, 1, 0));

    // `dronecoil cache` lists the tables, `--clear` removes them.
    let cli = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
            .args(args)
            .env("DRONECOIL_CACHE_DIR", &cache)
            .output()
            .unwrap();
        assert!(o.status.success());
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    assert!(cli(&["cache"]).contains("2 pose tables"));
    cli(&["cache", "--clear"]);
    assert!(cache_files(&cache).is_empty());
    assert_eq!(run(&world, &cache, &out), (1, 0, 0));
}

#[test]
fn a_sweep_builds_the_table_at_most_once_and_off_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let world = world_in(tmp.path());
    let cache = tmp.path().join("cache");
    let out = tmp.path().join("sweep");
    let o = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
        .args(["sweep", world.to_str().unwrap(), "--jobs", "2", "--out"])
        .arg(&out)
        .args(["--set", "duration_s=0.1,0.2,0.3,0.4"])
        .env("DRONECOIL_CACHE_DIR", &cache)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = dronecoil::io::sweep::read_csv(&out.join("sweep.csv")).unwrap();
    assert_eq!(rows.len(), 4);
    let sum = |k: &str| rows.iter().map(|r| r.metrics[k]).sum::<f64>();
    assert_eq!(sum("coupling_tables_built"), 1.0);
    assert_eq!(sum("coupling_tables_from_memory"), 3.0);
    assert_eq!(cache_files(&cache).len(), 1);

    let off = tmp.path().join("off");
    let o = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
        .args(["run", world.to_str().unwrap(), "--duration", "0.1", "--out"])
        .arg(&off)
        .env("DRONECOIL_CACHE_DIR", "off")
        .env("HOME", tmp.path().join("home"))
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(!tmp.path().join("home").exists());
}
