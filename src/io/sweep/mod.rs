//! Parameter sweeps: numbered cases of dotted-path overrides of a world ([`plan`]), run in
//! parallel on rayon, one row of `sweep.csv` per run (its overrides and every scalar metric).
//! Every case's world is built before the first run: a case that cannot be (a bad key, a value
//! its world refuses) fails the sweep before any work; a run that fails once started (a pack
//! that gives out, a diverging state) is a row with its error, never a lost sweep ([`table`]).
//!
//! **At scale.** A sweep can be split into shards ([`Shard`]: `--shard I/N`, or the shard a
//! Slurm array job or a Kubernetes Indexed Job assigns) that run as separate processes on
//! separate machines — the split depends only on the run numbers — and merged afterwards
//! ([`table::merge`]). `sweep.csv` is rewritten (atomically) every few seconds while the sweep
//! runs and at its end, so a killed sweep keeps its finished runs; `--resume` runs only the
//! cases that the folder's `sweep.csv` does not hold. A sweep asked to stop (the CLI's SIGINT
//! or SIGTERM) starts no new run, stops the running ones (they are not rows: a resume reruns
//! them) and writes what finished.

pub mod plan;
pub mod table;

pub use plan::{Case, Group, Range, Sampling, SetSpec, Shard, cases, parse_group, parse_set};
pub(crate) use table::manifest_path;
pub use table::{
    Manifest, MergeReport, SweepRow, TIMING_COLUMNS, csv_path, merge, read_csv, write_csv,
};

use crate::config::world::World;
use crate::error::{Error, Result};
use crate::io::progress::Progress;
use crate::io::run::{RunOptions, run};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often a running sweep rewrites its `sweep.csv`.
const CHECKPOINT: Duration = Duration::from_secs(5);

/// Flattens metrics JSON into scalar columns: numbers as they are, booleans as 0/1, arrays of
/// numbers as `name_w{k}` (one per steady window); per vehicle these become `<name>.<key>`.
fn scalars(v: &serde_json::Value) -> BTreeMap<String, f64> {
    let mut out = BTreeMap::new();
    if let serde_json::Value::Object(map) = v {
        for (k, x) in map {
            if k == "error" {
                continue;
            }
            match x {
                serde_json::Value::Number(n) => {
                    out.insert(k.clone(), n.as_f64().unwrap_or(f64::NAN));
                }
                serde_json::Value::Bool(b) => {
                    out.insert(k.clone(), f64::from(u8::from(*b)));
                }
                serde_json::Value::Null => {
                    out.insert(k.clone(), f64::NAN);
                }
                serde_json::Value::Array(items)
                    if !matches!(
                        k.as_str(),
                        "steady_windows_s" | "laps" | "vehicles" | "collisions"
                    ) =>
                {
                    for (i, it) in items.iter().enumerate() {
                        out.insert(format!("{k}_w{i}"), it.as_f64().unwrap_or(f64::NAN));
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// Runs one case; `None` when it was stopped (not a row: a resume runs it again).
fn one(world: &Path, run_no: usize, case: &Case, stop: &Arc<AtomicBool>) -> Option<SweepRow> {
    let opts = RunOptions {
        stop: Some(stop.clone()),
        ..RunOptions::default()
    };
    let result = (|| -> Result<(BTreeMap<String, f64>, Option<Error>)> {
        let w = World::load_with_overrides(world, case)?;
        let out = run(&w, &opts)?;
        let json = |r: serde_json::Result<serde_json::Value>| {
            r.map_err(|e| Error::invalid(world, "metrics", e.to_string()))
        };
        let mut cols = scalars(&json(serde_json::to_value(&out.metrics))?);
        for (name, m) in &out.vehicles {
            for (k, v) in scalars(&json(serde_json::to_value(m))?) {
                cols.insert(format!("{name}.{k}"), v);
            }
        }
        Ok((cols, out.error))
    })();
    let (metrics, error) = match result {
        Ok((_, Some(Error::Interrupted { .. }))) => return None,
        Ok((m, e)) => (m, e.map(|e| e.to_string())),
        Err(e) => (BTreeMap::new(), Some(e.to_string())),
    };
    Some(SweepRow {
        run: run_no,
        overrides: case.clone(),
        metrics,
        error,
    })
}

/// How a sweep runs and where it writes.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// Parallel runs (0: every core).
    pub jobs: usize,
    /// Show a progress bar.
    pub progress: bool,
    /// Run only this shard's cases.
    pub shard: Option<Shard>,
    /// Keep the rows already in `out_dir`'s `sweep.csv` and run only the others.
    pub resume: bool,
    /// Folder of `sweep.csv` and `sweep.json`.
    pub out_dir: PathBuf,
    /// Raised to stop the sweep (the running cases stop at their next step).
    pub stop: Option<Arc<AtomicBool>>,
}

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// Every row in the folder's `sweep.csv` (kept ones and new ones), in run order.
    pub rows: Vec<SweepRow>,
    /// Runs of this sweep (or shard).
    pub planned: usize,
    /// Runs kept from an earlier `sweep.csv` (`--resume`).
    pub resumed: usize,
    /// Runs not done because the sweep was stopped.
    pub stopped: usize,
}

/// Runs the cases of `cases` (the whole sweep, numbered from 0) that belong to `opts.shard`,
/// writing `sweep.csv` and `sweep.json` into `opts.out_dir`.
pub fn run_sweep(world: &Path, cases: &[Case], opts: &SweepOptions) -> Result<SweepOutcome> {
    // Validate the base world once, so a typo in the file is one error, not N rows.
    World::load(world)?;
    let mine: Vec<usize> = (0..cases.len())
        .filter(|r| opts.shard.is_none_or(|s| s.contains(*r)))
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs)
        .build()
        .map_err(|e| Error::invalid(world, "jobs", e.to_string()))?;
    pool.install(|| resolve_all(world, cases, &mine))?;
    let dir = &opts.out_dir;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let manifest = Manifest::new(world, cases, opts.shard);
    let kept = if opts.resume {
        resumable_rows(dir, &manifest, cases)?
    } else {
        Vec::new()
    };
    manifest.write(dir)?;
    let done: std::collections::BTreeSet<usize> = kept.iter().map(|k| k.run).collect();
    let todo: Vec<usize> = mine.iter().copied().filter(|r| !done.contains(r)).collect();
    let resumed = kept.len();
    let bar = Progress::new(
        opts.progress,
        todo.len() as u64,
        "{bar:40} {pos}/{len} runs {per_sec} eta {eta}",
    );
    let stop = opts.stop.clone().unwrap_or_default();
    let path = csv_path(dir);
    let rows = Mutex::new((kept, Instant::now()));
    let write_error: Mutex<Option<Error>> = Mutex::new(None);
    pool.install(|| {
        todo.par_iter().with_max_len(1).for_each(|&r| {
            if stop.load(Ordering::Relaxed) {
                return;
            }
            let Some(row) = one(world, r, &cases[r], &stop) else {
                return;
            };
            bar.inc(1);
            if let Ok(mut g) = rows.lock() {
                g.0.push(row);
                if g.1.elapsed() >= CHECKPOINT {
                    if let Err(e) = write_csv(&path, &g.0) {
                        write_error.lock().map(|mut w| *w = Some(e)).ok();
                    }
                    g.1 = Instant::now();
                }
            }
        });
    });
    bar.finish_and_clear();
    let (mut rows, _) = rows.into_inner().unwrap_or_else(|p| p.into_inner());
    rows.sort_by_key(|r| r.run);
    write_csv(&path, &rows)?;
    if let Some(e) = write_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let stopped = mine
        .iter()
        .filter(|r| rows.binary_search_by_key(*r, |row| row.run).is_err())
        .count();
    Ok(SweepOutcome {
        planned: mine.len(),
        resumed,
        stopped,
        rows,
    })
}

/// Builds the world of every case in `todo` (in parallel) before any runs, so that a bad key
/// or a value its world refuses fails the sweep at once, listing the first few cases.
fn resolve_all(world: &Path, cases: &[Case], todo: &[usize]) -> Result<()> {
    const LISTED: usize = 5;
    let failures: Vec<(usize, String)> = todo
        .par_iter()
        .filter_map(|&r| {
            World::load_with_overrides(world, &cases[r])
                .err()
                .map(|e| (r, e.to_string()))
        })
        .collect();
    if failures.is_empty() {
        return Ok(());
    }
    let mut listing: Vec<String> = failures
        .iter()
        .take(LISTED)
        .map(|(r, e)| {
            let set: Vec<String> = cases[*r].iter().map(|(k, v)| format!("{k}={v}")).collect();
            format!("  run {r} [{}]: {e}", set.join(" "))
        })
        .collect();
    if failures.len() > LISTED {
        listing.push(format!("  … and {} more", failures.len() - LISTED));
    }
    Err(Error::SweepCases {
        failed: failures.len(),
        total: todo.len(),
        listing: listing.join("\n"),
    })
}

/// The rows of `dir/sweep.csv` that this sweep can keep: its runs, with its overrides. A table
/// of another sweep is an error (resume into another folder).
fn resumable_rows(dir: &Path, manifest: &Manifest, cases: &[Case]) -> Result<Vec<SweepRow>> {
    let path = csv_path(dir);
    if !path.exists() {
        return Ok(Vec::new());
    }
    if let Ok(old) = Manifest::read(dir)
        && old.cases_fnv1a != manifest.cases_fnv1a
    {
        return Err(Error::invalid(
            manifest_path(dir),
            "cases_fnv1a",
            format!(
                "{} holds another sweep ({} runs of {}): --resume needs the same world and --set values",
                dir.display(),
                old.runs_total,
                old.world.display()
            ),
        ));
    }
    let rows = read_csv(&path)?;
    for r in &rows {
        let same = cases.get(r.run).is_some_and(|c| {
            c.iter()
                .all(|(k, v)| r.overrides.iter().any(|(k2, v2)| k2 == k && v2 == v))
        });
        if !same {
            return Err(Error::invalid(
                &path,
                "run",
                format!(
                    "run {} holds other overrides than this sweep's run {}: resume into another folder",
                    r.run, r.run
                ),
            ));
        }
    }
    Ok(rows)
}
