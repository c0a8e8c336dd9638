//! What a sweep runs: override groups (`KEY=V1,V2,…`, keys joined by `:` varied together),
//! ranges (`KEY=A..B`) drawn by Latin hypercube, their cartesian product as numbered cases, and
//! the deterministic share of those cases that one shard of a batch job runs.
//!
//! Values are TOML (`0.95`, `"estimate"`, `[1, 2]`); commas inside brackets, braces or quotes do
//! not split values.
//!
//! **Latin hypercube.** `--samples N` draws N points over all the ranges at once: each range is
//! cut into N equal strata, every stratum holds exactly one point, and the strata are paired
//! across ranges by independent random permutations; within its stratum a point is uniform.
//! A range whose two ends are integers draws integers (`A..B` inclusive). The draws come from a
//! ChaCha8 stream keyed by `--sample-seed` (see `crate::sensors::noise_stream`); the
//! permutation (Fisher–Yates) and the uniform variates are written out here, so the draws are
//! fixed by the seed and these lines, not by a crate's version. The N points form one group of
//! the product, at the place of the first range among the `--set`s.

use crate::sensors::noise_stream;
use rand::RngCore;

/// One case of a sweep: its overrides, in `--set` order.
pub type Case = Vec<(String, String)>;

/// One group of overrides varied together.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// The dotted keys.
    pub keys: Vec<String>,
    /// One entry per value; each holds one value per key.
    pub values: Vec<Vec<String>>,
}

/// A range to sample: `KEY=A..B`.
#[derive(Debug, Clone, PartialEq)]
pub struct Range {
    /// The dotted key.
    pub key: String,
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Both ends are integers: draw integers in `lo..=hi`.
    pub integer: bool,
}

/// One `--set` of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub enum SetSpec {
    /// Listed values.
    List(Group),
    /// A range for the Latin hypercube.
    Range(Range),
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
    match parse_set(s)? {
        SetSpec::List(g) => Ok(g),
        SetSpec::Range(_) => Err(format!("`{s}`: a range is not a list of values")),
    }
}

/// Parses one `--set` of a sweep: listed values or a range `KEY=A..B`.
pub fn parse_set(s: &str) -> std::result::Result<SetSpec, String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected KEY=V1,V2,... or KEY=A..B"))?;
    let keys: Vec<String> = k.split(':').map(|x| x.trim().to_string()).collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(format!("`{s}`: empty key"));
    }
    if let Some((a, b)) = v.split_once("..") {
        if keys.len() != 1 {
            return Err(format!("`{s}`: a range takes one key"));
        }
        let num = |x: &str| {
            x.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`{s}`: `{}` is not a finite number", x.trim()))
        };
        let (lo, hi) = (num(a)?, num(b)?);
        if lo >= hi {
            return Err(format!(
                "`{s}`: the range's lower end must be below its upper"
            ));
        }
        let is_int = |x: &str| x.trim().parse::<i64>().is_ok();
        return Ok(SetSpec::Range(Range {
            key: keys[0].clone(),
            lo,
            hi,
            integer: is_int(a) && is_int(b),
        }));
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
    Ok(SetSpec::List(Group { keys, values }))
}

/// The cartesian product of the groups: one list of `(key, value)` per run.
pub fn cases(groups: &[Group]) -> Vec<Case> {
    let mut out: Vec<Case> = vec![Vec::new()];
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

/// Latin-hypercube sampling of ranges: how many points, and the seed of their stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    /// Points drawn.
    pub samples: usize,
    /// Seed of the draws.
    pub seed: u64,
}

/// The numbered cases of `sets`: ranges become one group of `sampling.samples` Latin-hypercube
/// points at the place of the first range; then the cartesian product.
pub fn plan(
    sets: &[SetSpec],
    sampling: Option<Sampling>,
) -> std::result::Result<Vec<Case>, String> {
    let ranges: Vec<&Range> = sets
        .iter()
        .filter_map(|s| match s {
            SetSpec::Range(r) => Some(r),
            SetSpec::List(_) => None,
        })
        .collect();
    // A key given twice would be set by the last, under the label of the first.
    let mut seen = std::collections::BTreeSet::new();
    for key in sets.iter().flat_map(|s| match s {
        SetSpec::List(g) => g.keys.clone(),
        SetSpec::Range(r) => vec![r.key.clone()],
    }) {
        if !seen.insert(key.clone()) {
            return Err(format!(
                "`{key}` is given twice: a sweep varies each key in one --set"
            ));
        }
    }
    let mut groups = Vec::new();
    let mut placed = false;
    for s in sets {
        match s {
            SetSpec::List(g) => groups.push(g.clone()),
            SetSpec::Range(_) if placed => {}
            SetSpec::Range(_) => {
                let Some(sm) = sampling else {
                    return Err("a range `KEY=A..B` needs --samples N".into());
                };
                if sm.samples == 0 {
                    return Err("--samples must be at least 1".into());
                }
                groups.push(latin_hypercube(&ranges, sm));
                placed = true;
            }
        }
    }
    if sampling.is_some() && !placed {
        return Err("--samples needs at least one range `KEY=A..B`".into());
    }
    Ok(cases(&groups))
}

/// A uniform variate in [0, 1) from the top 53 bits of a draw.
fn unit(rng: &mut impl RngCore) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniform index in `0..n` (multiply-shift; the bias is below 2⁻⁶⁴·n).
fn below(rng: &mut impl RngCore, n: usize) -> usize {
    ((u128::from(rng.next_u64()) * n as u128) >> 64) as usize
}

/// `sm.samples` points over `ranges`, one per stratum of each range.
pub(crate) fn latin_hypercube(ranges: &[&Range], sm: Sampling) -> Group {
    let n = sm.samples;
    let mut rng = noise_stream(sm.seed, "sweep", "latin-hypercube");
    let mut values = vec![Vec::with_capacity(ranges.len()); n];
    for r in ranges {
        // Fisher–Yates: stratum of each point for this range.
        let mut strata: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = below(&mut rng, i + 1);
            strata.swap(i, j);
        }
        for (point, stratum) in values.iter_mut().zip(strata) {
            let u = (stratum as f64 + unit(&mut rng)) / n as f64;
            let v = if r.integer {
                let span = r.hi - r.lo + 1.0;
                format!("{}", (r.lo + (u * span).floor()).min(r.hi) as i64)
            } else {
                format!("{}", r.lo + u * (r.hi - r.lo))
            };
            point.push(v);
        }
    }
    Group {
        keys: ranges.iter().map(|r| r.key.clone()).collect(),
        values,
    }
}

/// One shard of a sweep split `count` ways: runs `run` with `run % count == index − 1`
/// (round-robin, so neighbouring — similar — runs spread over the shards).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// From 1.
    pub index: usize,
    /// Shards in all.
    pub count: usize,
}

impl Shard {
    /// Parses `I/N`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let bad = || format!("--shard `{s}`: expected I/N with 1 ≤ I ≤ N");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        Self::new(index, count).ok_or_else(bad)
    }

    /// Shard `index` (from 1) of `count`.
    pub fn new(index: usize, count: usize) -> Option<Self> {
        (count >= 1 && (1..=count).contains(&index)).then_some(Self { index, count })
    }

    /// The shard a batch scheduler assigned, from the environment: a Slurm array job
    /// (`SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT`, `SLURM_ARRAY_TASK_MIN`) or a
    /// Kubernetes Indexed Job (0-based `JOB_COMPLETION_INDEX`, with the count in
    /// `DRONECOIL_SHARD_COUNT`: set it to the Job's `completions`). Returns the shard and where it
    /// came from; `Err` when the variables are set but inconsistent.
    pub fn from_env(
        var: impl Fn(&str) -> Option<String>,
    ) -> std::result::Result<Option<(Self, String)>, String> {
        let num = |k: &str| -> std::result::Result<Option<usize>, String> {
            match var(k) {
                None => Ok(None),
                Some(v) => v
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| format!("{k}=`{v}` is not a whole number")),
            }
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let count = num("SLURM_ARRAY_TASK_COUNT")?
                .ok_or("SLURM_ARRAY_TASK_ID is set without SLURM_ARRAY_TASK_COUNT")?;
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let index = id
                .checked_sub(min)
                .map(|i| i + 1)
                .ok_or("SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN")?;
            let shard = Self::new(index, count).ok_or(format!(
                "Slurm task {id} (min {min}) is outside an array of {count} (use --array=0-{} or 1-{count}, step 1)",
                count.saturating_sub(1)
            ))?;
            return Ok(Some((
                shard,
                format!("Slurm array task {id} of {count} (min {min})"),
            )));
        }
        if let Some(k) = num("JOB_COMPLETION_INDEX")? {
            let count = num("DRONECOIL_SHARD_COUNT")?.ok_or(
                "JOB_COMPLETION_INDEX is set without DRONECOIL_SHARD_COUNT (the Job's completions)",
            )?;
            let shard = Self::new(k + 1, count).ok_or(format!(
                "JOB_COMPLETION_INDEX {k} is outside {count} completions"
            ))?;
            return Ok(Some((
                shard,
                format!("Kubernetes completion index {k} of {count}"),
            )));
        }
        Ok(None)
    }

    /// Whether run `run` (from 0) is this shard's.
    pub fn contains(&self, run: usize) -> bool {
        run % self.count == self.index - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_given_twice_is_refused() {
        let sets = [
            parse_set("vehicle.bench.sensor.noise_std_a=0,0.5").unwrap(),
            parse_set("duration_s=15").unwrap(),
            parse_set("vehicle.bench.sensor.noise_std_a=0").unwrap(),
        ];
        let e = plan(&sets, None).unwrap_err();
        assert!(
            e.contains("`vehicle.bench.sensor.noise_std_a` is given twice"),
            "{e}"
        );
        assert_eq!(plan(&sets[..2], None).map(|c| c.len()), Ok(2));
    }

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

    fn range(s: &str) -> Range {
        match parse_set(s).unwrap() {
            SetSpec::Range(r) => r,
            SetSpec::List(_) => panic!("{s} is a range"),
        }
    }

    #[test]
    fn latin_hypercube_fills_every_stratum_once_and_repeats_by_seed() {
        let a = range("seed_scale=0.5..2.5");
        let b = range("vehicle.quad.control.position_pole_rad_s=1.0..5.0");
        let sm = Sampling {
            samples: 16,
            seed: 42,
        };
        let g = latin_hypercube(&[&a, &b], sm);
        assert_eq!(g.values.len(), 16);
        for (d, r) in [&a, &b].iter().enumerate() {
            let mut seen = [0u32; 16];
            for p in &g.values {
                let x: f64 = p[d].parse().unwrap();
                assert!(x >= r.lo && x < r.hi, "{x} outside {}..{}", r.lo, r.hi);
                let stratum = ((x - r.lo) / (r.hi - r.lo) * 16.0).floor() as usize;
                seen[stratum] += 1;
            }
            assert_eq!(seen, [1; 16], "range {d}: one point per stratum");
        }
        assert_eq!(latin_hypercube(&[&a, &b], sm), g, "same seed, same draws");
        let other = latin_hypercube(
            &[&a, &b],
            Sampling {
                samples: 16,
                seed: 43,
            },
        );
        assert_ne!(other, g, "another seed, other draws");
    }

    #[test]
    fn integer_ranges_draw_integers_and_ranges_mix_with_lists() {
        let sets = [
            parse_set("vehicle.quad.count=1,2").unwrap(),
            parse_set("seed=1..100").unwrap(),
        ];
        let all = plan(
            &sets,
            Some(Sampling {
                samples: 5,
                seed: 1,
            }),
        )
        .unwrap();
        assert_eq!(all.len(), 10);
        for c in &all {
            let s: i64 = c[1].1.parse().expect("an integer");
            assert!((1..=100).contains(&s));
        }
        assert!(plan(&sets, None).is_err(), "a range needs --samples");
        assert!(parse_set("x=2..1").is_err());
        assert!(parse_set("x=a..1").is_err());
    }

    #[test]
    fn shards_split_the_runs_round_robin_and_read_batch_schedulers() {
        let s = Shard::parse("2/3").unwrap();
        let mine: Vec<usize> = (0..12).filter(|r| s.contains(*r)).collect();
        assert_eq!(mine, [1, 4, 7, 10]);
        assert!(Shard::parse("0/3").is_err() && Shard::parse("4/3").is_err());
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        const SLURM: [(&str, &str); 3] = [
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "3"),
        ];
        let (sh, _) = Shard::from_env(env(&SLURM)).unwrap().unwrap();
        assert_eq!(sh, Shard { index: 3, count: 4 });
        const K8S: [(&str, &str); 2] = [
            ("JOB_COMPLETION_INDEX", "0"),
            ("DRONECOIL_SHARD_COUNT", "8"),
        ];
        let (sh, _) = Shard::from_env(env(&K8S)).unwrap().unwrap();
        assert_eq!(sh, Shard { index: 1, count: 8 });
        assert!(Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "0")])).is_err());
        assert_eq!(Shard::from_env(env(&[])).unwrap(), None);
    }
}
