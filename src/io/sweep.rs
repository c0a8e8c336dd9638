//! Parameter sweeps: the cartesian product of dotted-path overrides of a world, run in
//! parallel on rayon, one row of `sweep.csv` per run (its overrides and every scalar metric).
//! A run that fails is a row with its error, never a lost sweep.
//!
//! An override group is `KEY=V1,V2,...`; keys joined by `:` are varied together
//! (`estimator.ca_scale:estimator.cb_scale=1:1,1.05:0.95`). Values are TOML (`0.95`, `"estimate"`,
//! `[1, 2]`); commas inside brackets, braces or quotes do not split values.

use crate::config::world::World;
use crate::error::{Error, Result};
use crate::io::run::{RunOptions, run};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One group of overrides varied together.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// The dotted keys.
    pub keys: Vec<String>,
    /// One entry per value; each holds one value per key.
    pub values: Vec<Vec<String>>,
}

/// Splits `s` on `sep` outside brackets, braces and quotes.
fn split_top(s: &str, sep: char) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut quote = false;
    let mut cur = String::new();
    for c in s.chars() {
        match c {
            '"' => quote = !quote,
            '[' | '{' if !quote => depth += 1,
            ']' | '}' if !quote => depth -= 1,
            _ => {}
        }
        if c == sep && depth == 0 && !quote {
            out.push(std::mem::take(&mut cur).trim().to_string());
        } else {
            cur.push(c);
        }
    }
    out.push(cur.trim().to_string());
    out
}

/// Parses `KEY=V1,V2` or `K1:K2=A1:B1,A2:B2`.
pub fn parse_group(s: &str) -> std::result::Result<Group, String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected KEY=V1,V2,..."))?;
    let keys: Vec<String> = k.split(':').map(|x| x.trim().to_string()).collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(format!("`{s}`: empty key"));
    }
    let mut values = Vec::new();
    for item in split_top(v, ',') {
        let parts = if keys.len() == 1 {
            vec![item]
        } else {
            split_top(&item, ':')
        };
        if parts.len() != keys.len() || parts.iter().any(|p| p.is_empty()) {
            return Err(format!(
                "`{s}`: `{}` needs {} values separated by `:`",
                parts.join(":"),
                keys.len()
            ));
        }
        values.push(parts);
    }
    Ok(Group { keys, values })
}

/// The cartesian product of the groups: one list of `(key, value)` per run.
pub fn cases(groups: &[Group]) -> Vec<Vec<(String, String)>> {
    let mut out: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for g in groups {
        let mut next = Vec::with_capacity(out.len() * g.values.len());
        for base in &out {
            for vals in &g.values {
                let mut c = base.clone();
                c.extend(g.keys.iter().cloned().zip(vals.iter().cloned()));
                next.push(c);
            }
        }
        out = next;
    }
    out
}

/// One run of a sweep.
#[derive(Debug, Clone)]
pub struct SweepRow {
    /// The overrides of the run.
    pub overrides: Vec<(String, String)>,
    /// Scalar metrics by name (NaN where a metric has no value).
    pub metrics: BTreeMap<String, f64>,
    /// The error that stopped or prevented the run.
    pub error: Option<String>,
}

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

fn one(world: &Path, overrides: &[(String, String)]) -> SweepRow {
    let result = (|| -> Result<(BTreeMap<String, f64>, Option<String>)> {
        let w = World::load_with_overrides(world, overrides)?;
        let out = run(&w, &RunOptions::default())?;
        let json = |r: serde_json::Result<serde_json::Value>| {
            r.map_err(|e| Error::invalid(world, "metrics", e.to_string()))
        };
        let mut cols = scalars(&json(serde_json::to_value(&out.metrics))?);
        for (name, m) in &out.vehicles {
            for (k, v) in scalars(&json(serde_json::to_value(m))?) {
                cols.insert(format!("{name}.{k}"), v);
            }
        }
        Ok((cols, out.error.map(|e| e.to_string())))
    })();
    match result {
        Ok((metrics, error)) => SweepRow {
            overrides: overrides.to_vec(),
            metrics,
            error,
        },
        Err(e) => SweepRow {
            overrides: overrides.to_vec(),
            metrics: BTreeMap::new(),
            error: Some(e.to_string()),
        },
    }
}

/// Runs every case of `groups` on `world` with `jobs` threads (0: all cores).
pub fn run_sweep(
    world: &Path,
    groups: &[Group],
    jobs: usize,
    progress: bool,
) -> Result<Vec<SweepRow>> {
    // Validate the base world once, so a typo in the file is one error, not N rows.
    World::load(world)?;
    let all = cases(groups);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Error::invalid(world, "jobs", e.to_string()))?;
    let bar = if progress {
        indicatif::ProgressBar::new(all.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let rows = pool.install(|| {
        all.par_iter()
            .map(|c| {
                let r = one(world, c);
                bar.inc(1);
                r
            })
            .collect::<Vec<_>>()
    });
    bar.finish_and_clear();
    Ok(rows)
}

/// Writes `sweep.csv`: `run`, one column per override key, `error`, then every metric.
pub fn write_csv(path: &Path, rows: &[SweepRow]) -> Result<()> {
    let mut keys: Vec<String> = Vec::new();
    let mut metrics: Vec<String> = Vec::new();
    for r in rows {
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
    let io = |e| Error::io(path, e);
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    let mut header = vec!["run".to_string()];
    header.extend(keys.iter().cloned());
    header.push("error".into());
    header.extend(metrics.iter().cloned());
    writeln!(f, "{}", header.join(",")).map_err(io)?;
    for (i, r) in rows.iter().enumerate() {
        let mut cells = vec![i.to_string()];
        for k in &keys {
            let v = r
                .overrides
                .iter()
                .find(|(kk, _)| kk == k)
                .map_or("", |(_, v)| v.as_str());
            cells.push(csv_cell(v));
        }
        cells.push(csv_cell(r.error.as_deref().unwrap_or("")));
        for m in &metrics {
            cells.push(r.metrics.get(m).map_or(String::new(), |v| {
                if v.is_finite() {
                    format!("{v}")
                } else {
                    String::new()
                }
            }));
        }
        writeln!(f, "{}", cells.join(",")).map_err(io)?;
    }
    f.flush().map_err(io)
}

fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Where `dronecoil sweep --out DIR` writes.
pub fn csv_path(dir: &Path) -> PathBuf {
    dir.join("sweep.csv")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_parse_and_multiply() {
        let a = parse_group("estimator.ca_scale=0.95,1.05").unwrap();
        let b = parse_group("x:y=1:2,3:4,5:6").unwrap();
        let c = parse_group("reference.z=[{ t_s = 0.0, value = 0.3 }],[]").unwrap();
        assert_eq!(c.values.len(), 2);
        let all = cases(&[a, b]);
        assert_eq!(all.len(), 6);
        assert_eq!(
            all[5],
            vec![
                ("estimator.ca_scale".into(), "1.05".into()),
                ("x".into(), "5".into()),
                ("y".into(), "6".into())
            ]
        );
        assert!(parse_group("x:y=1,2").is_err());
        assert!(parse_group("novalue").is_err());
    }
}
