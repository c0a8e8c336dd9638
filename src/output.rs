//! What a run writes: `timeseries.csv` (through a buffered writer, one row per output step,
//! formatted without allocating) and `metrics.json` (accumulated every step over the steady
//! windows), plus the short summary table printed on stdout.

use crate::error::{Error, Result};
use crate::sim::Sample;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes `timeseries.csv`.
pub struct CsvWriter {
    out: BufWriter<File>,
    path: PathBuf,
    link: bool,
}

impl CsvWriter {
    /// Creates the file and writes the header for `rotors` rotors (and the link's columns when
    /// `link`).
    pub fn create(path: &Path, rotors: usize, link: bool) -> Result<Self> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let mut w = Self {
            out: BufWriter::with_capacity(1 << 16, file),
            path: path.to_path_buf(),
            link,
        };
        let mut header = String::from(
            "t_s,z_m,z_ref_m,pitch_rad,pitch_ref_rad,z_est_m,pitch_est_rad,z_obs_m,pitch_obs_rad",
        );
        for i in 1..=rotors {
            for c in [
                "height_m",
                "omega_rad_s",
                "omega_ref_rad_s",
                "thrust_n",
                "thrust_ref_n",
                "ge_factor",
                "current_a",
                "current_meas_a",
                "thrust_req_n",
                "current_ratio",
                "height_est_m",
                "est_saturated",
            ] {
                header.push_str(&format!(",rotor{i}_{c}"));
            }
        }
        if link {
            header.push_str(",k,mutual_h,gap_m,eta,p_received_w,p_input_w,pads_energised");
        }
        header.push('\n');
        w.out
            .write_all(header.as_bytes())
            .map_err(|e| Error::io(path, e))?;
        Ok(w)
    }

    /// Appends one row.
    pub fn row(&mut self, s: &Sample) -> Result<()> {
        let o = &mut self.out;
        let r = (|| -> std::io::Result<()> {
            write!(
                o,
                "{:.6},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
                s.t_s,
                s.z_m,
                s.z_ref_m,
                s.pitch_rad,
                s.pitch_ref_rad,
                s.z_est_m,
                s.pitch_est_rad,
                s.z_obs_m,
                s.pitch_obs_rad
            )?;
            for r in &s.rotors {
                write!(
                    o,
                    ",{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{}",
                    r.height_m,
                    r.omega_rad_s,
                    r.omega_ref_rad_s,
                    r.thrust_n,
                    r.thrust_ref_n,
                    r.ge_factor,
                    r.current_a,
                    r.current_meas_a,
                    r.thrust_req_n,
                    r.current_ratio,
                    r.height_est_m,
                    u8::from(r.est_saturated)
                )?;
            }
            if self.link {
                let l = s.link.unwrap_or_default();
                write!(
                    o,
                    ",{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{}",
                    l.k,
                    l.mutual_h,
                    l.gap_m,
                    l.power.efficiency,
                    l.power.load_w,
                    l.power.input_w,
                    l.energised
                )?;
            }
            o.write_all(b"\n")
        })();
        r.map_err(|e| Error::io(&self.path, e))
    }

    /// Flushes the buffer.
    pub fn flush(&mut self) -> Result<()> {
        self.out.flush().map_err(|e| Error::io(&self.path, e))
    }
}

/// Running sums over the steady windows.
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    windows: Vec<[f64; 2]>,
    n: u64,
    z_sq: f64,
    z_max: f64,
    pitch_sq: f64,
    pitch_max: f64,
    // per rotor, per window: (sum of current, count)
    current: Vec<Vec<(f64, u64)>>,
    z_final_m: f64,
    nonfinite: bool,
    est: ErrStats,
    est_pitch: ErrStats,
    est_saturated: u64,
    link: LinkStats,
}

/// Link statistics over the steady windows, and energy over the whole run.
#[derive(Debug, Clone, Copy)]
struct LinkStats {
    on: bool,
    n: u64,
    k_min: f64,
    k_max: f64,
    k_sum: f64,
    eta_min: f64,
    eta_max: f64,
    energy_steady_j: f64,
    energy_total_j: f64,
    last_t: f64,
    exact: u64,
}

impl Default for LinkStats {
    fn default() -> Self {
        Self {
            on: false,
            n: 0,
            k_min: f64::INFINITY,
            k_max: f64::NEG_INFINITY,
            k_sum: 0.0,
            eta_min: f64::INFINITY,
            eta_max: f64::NEG_INFINITY,
            energy_steady_j: 0.0,
            energy_total_j: 0.0,
            last_t: f64::NAN,
            exact: 0,
        }
    }
}

/// Signed-error statistics: mean, max |e|, RMS.
#[derive(Debug, Clone, Copy, Default)]
struct ErrStats {
    n: u64,
    sum: f64,
    sq: f64,
    max: f64,
}

impl ErrStats {
    fn add(&mut self, e: f64) {
        self.n += 1;
        self.sum += e;
        self.sq += e * e;
        self.max = self.max.max(e.abs());
    }
    fn mean(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum / self.n as f64)
    }
    fn rms(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.sq / self.n as f64).sqrt())
    }
    fn max_abs(&self) -> Option<f64> {
        (self.n > 0).then_some(self.max)
    }
}

impl MetricsAccumulator {
    /// For `rotors` rotors and the given windows.
    pub fn new(windows: &[[f64; 2]], rotors: usize) -> Self {
        Self {
            windows: windows.to_vec(),
            n: 0,
            z_sq: 0.0,
            z_max: 0.0,
            pitch_sq: 0.0,
            pitch_max: 0.0,
            current: vec![vec![(0.0, 0); windows.len()]; rotors],
            z_final_m: f64::NAN,
            nonfinite: false,
            est: ErrStats::default(),
            est_pitch: ErrStats::default(),
            est_saturated: 0,
            link: LinkStats::default(),
        }
    }

    /// Folds in one sample.
    pub fn add(&mut self, s: &Sample) {
        self.z_final_m = s.z_m;
        if !s.z_m.is_finite() || !s.pitch_rad.is_finite() {
            self.nonfinite = true;
        }
        let mut inside = false;
        let dt = if self.link.last_t.is_finite() {
            s.t_s - self.link.last_t
        } else {
            0.0
        };
        self.link.last_t = s.t_s;
        if let Some(l) = &s.link {
            self.link.on = true;
            self.link.energy_total_j += l.power.load_w * dt;
        }
        for (k, w) in self.windows.iter().enumerate() {
            if s.t_s >= w[0] && s.t_s <= w[1] {
                inside = true;
                for (i, r) in s.rotors.iter().enumerate() {
                    let c = &mut self.current[i][k];
                    c.0 += r.current_a;
                    c.1 += 1;
                }
            }
        }
        if inside {
            let ez = s.z_m - s.z_ref_m;
            let ep = s.pitch_rad - s.pitch_ref_rad;
            self.n += 1;
            self.z_sq += ez * ez;
            self.pitch_sq += ep * ep;
            self.z_max = self.z_max.max(ez.abs());
            self.pitch_max = self.pitch_max.max(ep.abs());
            if let Some(l) = &s.link {
                let st = &mut self.link;
                st.n += 1;
                st.k_min = st.k_min.min(l.k);
                st.k_max = st.k_max.max(l.k);
                st.k_sum += l.k;
                st.eta_min = st.eta_min.min(l.power.efficiency);
                st.eta_max = st.eta_max.max(l.power.efficiency);
                st.energy_steady_j += l.power.load_w * dt;
                st.exact += u64::from(l.exact);
            }
            if s.estimator_on {
                self.est.add(s.z_est_m - s.z_m);
                self.est_pitch.add(s.pitch_est_rad - s.pitch_rad);
                if s.rotors.iter().any(|r| r.est_saturated) {
                    self.est_saturated += 1;
                }
            }
        }
    }

    /// The metrics so far.
    pub fn finish(&self, info: RunInfo) -> Metrics {
        let rms = |sq: f64| {
            if self.n > 0 {
                (sq / self.n as f64).sqrt()
            } else {
                f64::NAN
            }
        };
        let mut per_rotor = BTreeMap::new();
        for (i, ws) in self.current.iter().enumerate() {
            let means: Vec<Option<f64>> = ws
                .iter()
                .map(|(s, n)| (*n > 0).then(|| s / *n as f64))
                .collect();
            per_rotor.insert(format!("rotor{}_current_mean_a", i + 1), means);
        }
        let sps = if info.wall_time_s > 0.0 {
            info.steps as f64 / info.wall_time_s
        } else {
            0.0
        };
        Metrics {
            completed: info.error.is_none(),
            error: info.error,
            steps: info.steps,
            dt_s: info.dt_s,
            sim_time_s: info.sim_time_s,
            wall_time_s: info.wall_time_s,
            steps_per_second: sps,
            z_final_m: finite_or_none(self.z_final_m),
            z_track_rmse_m: finite_or_none(rms(self.z_sq)),
            z_track_max_abs_err_m: (self.n > 0).then_some(self.z_max),
            pitch_track_rmse_rad: finite_or_none(rms(self.pitch_sq)),
            pitch_track_max_abs_err_rad: (self.n > 0).then_some(self.pitch_max),
            steady_windows_s: self.windows.clone(),
            steady_samples: self.n,
            nonfinite_seen: self.nonfinite,
            z_est_mean_err_m: self.est.mean(),
            z_est_max_abs_err_m: self.est.max_abs(),
            z_est_rmsd_m: self.est.rms(),
            pitch_est_mean_err_rad: self.est_pitch.mean(),
            pitch_est_max_abs_err_rad: self.est_pitch.max_abs(),
            pitch_est_rmsd_rad: self.est_pitch.rms(),
            est_saturated_fraction: (self.est.n > 0)
                .then(|| self.est_saturated as f64 / self.est.n as f64),
            k_min: (self.link.n > 0).then_some(self.link.k_min),
            k_max: (self.link.n > 0).then_some(self.link.k_max),
            k_mean: (self.link.n > 0).then(|| self.link.k_sum / self.link.n as f64),
            eta_min: (self.link.n > 0).then_some(self.link.eta_min),
            eta_max: (self.link.n > 0).then_some(self.link.eta_max),
            energy_received_j: self.link.on.then_some(self.link.energy_steady_j),
            energy_received_total_j: self.link.on.then_some(self.link.energy_total_j),
            link_exact_fraction: (self.link.n > 0)
                .then(|| self.link.exact as f64 / self.link.n as f64),
            rotor_current_means: per_rotor,
        }
    }
}

fn finite_or_none(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// Facts about the run that are not accumulated from samples.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall-clock time, s.
    pub wall_time_s: f64,
    /// The error that stopped the run, if any.
    pub error: Option<String>,
}

/// The contents of `metrics.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    /// Whether the run reached its duration.
    pub completed: bool,
    /// What stopped it early.
    pub error: Option<String>,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall-clock time of the loop, s.
    pub wall_time_s: f64,
    /// Steps per wall-clock second (with the outputs on).
    pub steps_per_second: f64,
    /// Final altitude, m.
    pub z_final_m: Option<f64>,
    /// RMS of z − z_ref over the steady windows, m.
    pub z_track_rmse_m: Option<f64>,
    /// Largest |z − z_ref| over the steady windows, m.
    pub z_track_max_abs_err_m: Option<f64>,
    /// RMS of pitch − pitch_ref over the steady windows, rad.
    pub pitch_track_rmse_rad: Option<f64>,
    /// Largest |pitch − pitch_ref| over the steady windows, rad.
    pub pitch_track_max_abs_err_rad: Option<f64>,
    /// The windows.
    pub steady_windows_s: Vec<[f64; 2]>,
    /// Samples inside the windows.
    pub steady_samples: u64,
    /// Whether a non-finite z or pitch was ever seen.
    pub nonfinite_seen: bool,
    /// Mean of z_est − z over the steady windows (signed), m.
    pub z_est_mean_err_m: Option<f64>,
    /// Largest |z_est − z| over the steady windows, m.
    pub z_est_max_abs_err_m: Option<f64>,
    /// RMS of z_est − z over the steady windows, m.
    pub z_est_rmsd_m: Option<f64>,
    /// Mean of pitch_est − pitch (signed), rad.
    pub pitch_est_mean_err_rad: Option<f64>,
    /// Largest |pitch_est − pitch|, rad.
    pub pitch_est_max_abs_err_rad: Option<f64>,
    /// RMS of pitch_est − pitch, rad.
    pub pitch_est_rmsd_rad: Option<f64>,
    /// Fraction of steady samples with a saturated rotor estimate.
    pub est_saturated_fraction: Option<f64>,
    /// Smallest coupling coefficient over the steady windows.
    pub k_min: Option<f64>,
    /// Largest coupling coefficient over the steady windows.
    pub k_max: Option<f64>,
    /// Mean coupling coefficient over the steady windows.
    pub k_mean: Option<f64>,
    /// Lowest link efficiency over the steady windows.
    pub eta_min: Option<f64>,
    /// Highest link efficiency over the steady windows.
    pub eta_max: Option<f64>,
    /// Energy into the receiver's load over the steady windows, J.
    pub energy_received_j: Option<f64>,
    /// Energy into the receiver's load over the whole run, J.
    pub energy_received_total_j: Option<f64>,
    /// Fraction of steady samples whose pose was outside the table (exact integral used).
    pub link_exact_fraction: Option<f64>,
    /// `rotor{i}_current_mean_a`: the mean true current in each steady window, A.
    #[serde(flatten)]
    pub rotor_current_means: BTreeMap<String, Vec<Option<f64>>>,
}

impl Metrics {
    /// Writes `metrics.json`.
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::invalid(path, "metrics", e.to_string()))?;
        std::fs::write(path, text + "\n").map_err(|e| Error::io(path, e))
    }

    /// The summary table printed after a run.
    pub fn summary(&self) -> String {
        let f = |v: Option<f64>, scale: f64, unit: &str| {
            v.map_or("—".to_string(), |x| format!("{:.3} {unit}", x * scale))
        };
        let mut s = String::new();
        s.push_str(&format!(
            "  steps            {:>12}   ({:.0} steps/s, {:.2} s wall)\n",
            self.steps, self.steps_per_second, self.wall_time_s
        ));
        s.push_str(&format!("  sim time         {:>12.3} s\n", self.sim_time_s));
        s.push_str(&format!(
            "  z final          {:>14}\n",
            f(self.z_final_m, 1e3, "mm")
        ));
        s.push_str(&format!(
            "  z track RMSE     {:>14}\n",
            f(self.z_track_rmse_m, 1e3, "mm")
        ));
        s.push_str(&format!(
            "  z track max      {:>14}\n",
            f(self.z_track_max_abs_err_m, 1e3, "mm")
        ));
        s.push_str(&format!(
            "  pitch RMSE       {:>14}\n",
            f(self.pitch_track_rmse_rad, 1e3, "mrad")
        ));
        s.push_str(&format!(
            "  pitch max        {:>14}\n",
            f(self.pitch_track_max_abs_err_rad, 1e3, "mrad")
        ));
        if self.z_est_rmsd_m.is_some() {
            s.push_str(&format!(
                "  z est err        {:>14}   (mean {}, max {})\n",
                f(self.z_est_rmsd_m, 1e3, "mm rms"),
                f(self.z_est_mean_err_m, 1e3, "mm"),
                f(self.z_est_max_abs_err_m, 1e3, "mm")
            ));
            s.push_str(&format!(
                "  pitch est err    {:>14}   (mean {}, max {})\n",
                f(self.pitch_est_rmsd_rad, 1e3, "mrad rms"),
                f(self.pitch_est_mean_err_rad, 1e3, "mrad"),
                f(self.pitch_est_max_abs_err_rad, 1e3, "mrad")
            ));
        }
        if let (Some(kmin), Some(kmax)) = (self.k_min, self.k_max) {
            s.push_str(&format!(
                "  coupling k       {:>14}   ({kmin:.4} – {kmax:.4})\n",
                format!("{:.4} mean", self.k_mean.unwrap_or(f64::NAN))
            ));
            s.push_str(&format!(
                "  efficiency       {:>14}\n",
                format!(
                    "{:.2} – {:.2} %",
                    100.0 * self.eta_min.unwrap_or(f64::NAN),
                    100.0 * self.eta_max.unwrap_or(f64::NAN)
                )
            ));
        }
        if let Some(e) = self.energy_received_total_j {
            s.push_str(&format!("  energy received  {:>12.1} J\n", e));
        }
        for (k, v) in &self.rotor_current_means {
            let vals: Vec<String> = v
                .iter()
                .map(|x| x.map_or("—".into(), |a| format!("{a:.3}")))
                .collect();
            s.push_str(&format!("  {k:<24} [{}] A\n", vals.join(", ")));
        }
        if let Some(e) = &self.error {
            s.push_str(&format!("  STOPPED: {e}\n"));
        }
        s
    }
}
