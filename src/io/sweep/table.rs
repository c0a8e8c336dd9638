//! `sweep.csv` and its manifest `sweep.json`: writing the rows of a sweep (or of one shard),
//! reading them back for `--resume` and for merging shards into the table of the whole sweep.
//!
//! `sweep.csv` has the column `run` (the run's number in the whole sweep, from 0), one column
//! per override key, `error`, then every scalar metric, sorted (per vehicle `<name>.<key>`);
//! rows are in run order. Metrics are written in Rust's shortest round-trip form, so reading
//! and writing a table again gives the same text. `sweep.json` says which sweep and which
//! shard a folder holds: the world, the number of runs in the whole sweep, the shard, and a
//! fingerprint of every case (FNV-1a of their overrides), so shards of different sweeps are
//! not merged.

use super::plan::{Case, Shard};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// The run's number in the whole sweep (from 0).
    pub run: usize,
    /// The overrides of the run.
    pub overrides: Vec<(String, String)>,
    /// Scalar metrics by name (NaN where a metric has no value).
    pub metrics: BTreeMap<String, f64>,
    /// The error that stopped or prevented the run.
    pub error: Option<String>,
}

/// Columns that measure the machine and its cache, not the simulation: they differ between
/// runs of the same world (and between shards: each process builds or loads its tables).
pub const TIMING_COLUMNS: [&str; 7] = [
    "wall_time_s",
    "steps_per_second",
    "vehicle_steps_per_second",
    "build_time_s",
    "coupling_tables_built",
    "coupling_tables_from_disk",
    "coupling_tables_from_memory",
];

/// `DIR/sweep.csv`.
pub fn csv_path(dir: &Path) -> PathBuf {
    dir.join("sweep.csv")
}

/// `DIR/sweep.json`.
pub(crate) fn manifest_path(dir: &Path) -> PathBuf {
    dir.join("sweep.json")
}

/// What a sweep folder holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The world file swept.
    pub world: PathBuf,
    /// Runs in the whole sweep.
    pub runs_total: usize,
    /// The shard this folder holds (`I/N`), or none for a whole or merged sweep.
    pub shard: Option<String>,
    /// FNV-1a (64 bit, hex) of every case's overrides in run order.
    pub cases_fnv1a: String,
}

impl Manifest {
    /// The manifest of `cases` of `world`, for `shard`.
    pub fn new(world: &Path, cases: &[Case], shard: Option<Shard>) -> Self {
        // Each case's `key=value\n` lines, then a record separator (0x1e).
        let mut bytes = Vec::new();
        for c in cases {
            for (k, v) in c {
                bytes.extend_from_slice(format!("{k}={v}\n").as_bytes());
            }
            bytes.push(0x1e);
        }
        let h = crate::util::hash::fnv1a64(&bytes);
        Self {
            world: world.to_path_buf(),
            runs_total: cases.len(),
            shard: shard.map(|s| s.to_string()),
            cases_fnv1a: format!("{h:016x}"),
        }
    }

    /// Writes `DIR/sweep.json`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let path = manifest_path(dir);
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::invalid(&path, "manifest", e.to_string()))?;
        std::fs::write(&path, text + "\n").map_err(|e| Error::io(&path, e))
    }

    /// Reads `DIR/sweep.json`.
    pub fn read(dir: &Path) -> Result<Self> {
        crate::io::read_json(&manifest_path(dir))
    }
}

/// Writes `rows` (sorted by run) to `path`, through a temporary file renamed into place, so a
/// reader never sees half a table.
pub fn write_csv(path: &Path, rows: &[SweepRow]) -> Result<()> {
    let mut rows: Vec<&SweepRow> = rows.iter().collect();
    rows.sort_by_key(|r| r.run);
    let mut keys: Vec<String> = Vec::new();
    let mut metrics: Vec<String> = Vec::new();
    for r in &rows {
        for (k, _) in &r.overrides {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
        for k in r.metrics.keys() {
            if !metrics.contains(k) {
                metrics.push(k.clone());
            }
        }
    }
    metrics.sort();
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let tmp = path.with_extension("csv.partial");
    let err = |e: csv::Error| Error::invalid(&tmp, "sweep.csv", e.to_string());
    let mut w = csv::Writer::from_path(&tmp).map_err(err)?;
    let mut header = vec!["run".to_string()];
    header.extend(keys.iter().cloned());
    header.push("error".into());
    header.extend(metrics.iter().cloned());
    w.write_record(&header).map_err(err)?;
    for r in rows {
        let mut cells = vec![r.run.to_string()];
        for k in &keys {
            let v = r.overrides.iter().find(|(kk, _)| kk == k);
            cells.push(v.map_or(String::new(), |(_, v)| v.clone()));
        }
        cells.push(r.error.clone().unwrap_or_default());
        for m in &metrics {
            cells.push(
                r.metrics
                    .get(m)
                    .filter(|v| v.is_finite())
                    .map_or(String::new(), |v| format!("{v}")),
            );
        }
        w.write_record(&cells).map_err(err)?;
    }
    w.flush().map_err(|e| Error::io(&tmp, e))?;
    drop(w);
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// Reads a `sweep.csv`: the columns between `run` and `error` are the overrides.
pub fn read_csv(path: &Path) -> Result<Vec<SweepRow>> {
    let bad = |line: u64, m: String| Error::Invalid {
        path: path.to_path_buf(),
        line: Some(line as usize),
        field: "sweep.csv".into(),
        message: m,
    };
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut r = csv::Reader::from_reader(file);
    let header = r.headers().map_err(|e| bad(1, e.to_string()))?.clone();
    let error_col = header
        .iter()
        .position(|h| h == "error")
        .filter(|_| header.get(0) == Some("run"))
        .ok_or_else(|| {
            bad(
                1,
                "expected the columns `run`, the overrides, `error`, …".into(),
            )
        })?;
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| bad(e.position().map_or(0, |p| p.line()), e.to_string()))?;
        let line = rec.position().map_or(0, |p| p.line());
        let run = rec[0]
            .parse()
            .map_err(|_| bad(line, format!("run `{}` is not a number", &rec[0])))?;
        let overrides = (1..error_col)
            .filter(|&i| !rec[i].is_empty())
            .map(|i| (header[i].to_string(), rec[i].to_string()))
            .collect();
        let error = Some(rec[error_col].to_string()).filter(|e| !e.is_empty());
        let mut metrics = BTreeMap::new();
        for i in error_col + 1..header.len() {
            let cell = rec.get(i).unwrap_or("");
            let v = if cell.is_empty() {
                f64::NAN
            } else {
                cell.parse().map_err(|_| {
                    bad(line, format!("`{}` = `{cell}` is not a number", &header[i]))
                })?
            };
            metrics.insert(header[i].to_string(), v);
        }
        rows.push(SweepRow {
            run,
            overrides,
            metrics,
            error,
        });
    }
    Ok(rows)
}

/// The outcome of merging shard folders.
#[derive(Debug, Clone, Default)]
pub struct MergeReport {
    /// Rows of the merged table, in run order.
    pub rows: Vec<SweepRow>,
    /// Runs of the sweep that no folder holds.
    pub missing: Vec<usize>,
    /// Runs held by more than one folder: (run, the folders).
    pub duplicates: Vec<(usize, Vec<PathBuf>)>,
    /// Runs in the whole sweep.
    pub runs_total: usize,
    /// The first folder's manifest (of the whole sweep once its shard is cleared).
    pub manifest: Option<Manifest>,
}

/// Joins the shard folders `dirs` (each with `sweep.csv` and `sweep.json`) into the rows of the
/// whole sweep. A folder of another sweep (a different world or cases) is an error; runs held
/// twice keep the first folder's row and are reported, and so are runs no folder holds.
pub fn merge(dirs: &[PathBuf]) -> Result<MergeReport> {
    let mut first: Option<(PathBuf, Manifest)> = None;
    let mut by_run: BTreeMap<usize, (SweepRow, Vec<PathBuf>)> = BTreeMap::new();
    for dir in dirs {
        let m = Manifest::read(dir)?;
        if let Some((d0, m0)) = &first {
            if m.cases_fnv1a != m0.cases_fnv1a || m.runs_total != m0.runs_total {
                return Err(Error::invalid(
                    manifest_path(dir),
                    "cases_fnv1a",
                    format!(
                        "{} holds another sweep than {} ({} runs of {} vs {} runs of {})",
                        dir.display(),
                        d0.display(),
                        m.runs_total,
                        m.world.display(),
                        m0.runs_total,
                        m0.world.display()
                    ),
                ));
            }
        } else {
            first = Some((dir.clone(), m.clone()));
        }
        for row in read_csv(&csv_path(dir))? {
            if row.run >= m.runs_total {
                return Err(Error::invalid(
                    csv_path(dir),
                    "run",
                    format!(
                        "run {} is beyond the sweep's {} runs",
                        row.run, m.runs_total
                    ),
                ));
            }
            by_run
                .entry(row.run)
                .and_modify(|(_, holders)| holders.push(dir.clone()))
                .or_insert((row, vec![dir.clone()]));
        }
    }
    let runs_total = first.as_ref().map_or(0, |(_, m)| m.runs_total);
    let mut report = MergeReport {
        runs_total,
        manifest: first.map(|(_, m)| m),
        missing: (0..runs_total)
            .filter(|r| !by_run.contains_key(r))
            .collect(),
        ..Default::default()
    };
    for (run, (row, holders)) in by_run {
        if holders.len() > 1 {
            report.duplicates.push((run, holders));
        }
        report.rows.push(row);
    }
    Ok(report)
}
