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
    flight: bool,
}

impl CsvWriter {
    /// Creates the file and writes the header for `rotors` rotors (and the link's columns when
    /// `link`).
    pub fn create(path: &Path, rotors: usize, link: bool, flight: bool) -> Result<Self> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let mut w = Self {
            out: BufWriter::with_capacity(1 << 16, file),
            path: path.to_path_buf(),
            link,
            flight,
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
        if flight {
            header.push_str(
                ",x_m,y_m,z_world_m,x_ref_m,y_ref_m,z_world_ref_m,roll_rad,roll_est_rad,yaw_rad,lap,in_ge,fb_estimate,p_draw_w,battery_current_a,discharged_ah,soc",
            );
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
            if self.flight {
                let f = s.flight.unwrap_or_default();
                write!(
                    o,
                    ",{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{},{},{},{:.6e},{:.6e},{:.9e},{:.6e}",
                    f.position_m[0],
                    f.position_m[1],
                    f.position_m[2],
                    f.position_ref_m[0],
                    f.position_ref_m[1],
                    f.position_ref_m[2],
                    f.rpy_rad[0],
                    f.roll_est_rad,
                    f.rpy_rad[2],
                    f.lap,
                    u8::from(f.in_ge),
                    u8::from(f.fb_estimate),
                    f.power_draw_w,
                    f.battery_current_a,
                    f.discharged_ah,
                    f.soc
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
            if s.estimator_on && s.flight.is_none_or(|f| f.in_ge) {
                // Free flyers are scored in ground effect, against the plane through the true
                // rotor heights.
                self.est
                    .add(s.z_est_m - s.flight.map_or(s.z_m, |f| f.z_plane_m));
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
            laps: Vec::new(),
            endurance_with_charging_min: None,
            endurance_without_charging_min: None,
            energy_positive_laps: None,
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
    /// Free flyers: one entry per lap flown.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub laps: Vec<LapMetrics>,
    /// Endurance extrapolated from the last lap until the discharge fraction, with charging, min
    /// (none when the laps gain more than they spend).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub endurance_with_charging_min: Option<f64>,
    /// The same without charging, min.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub endurance_without_charging_min: Option<f64>,
    /// Whether the laps gain more energy than they spend (endurance unbounded by the battery).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy_positive_laps: Option<bool>,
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

/// What the lap metrics need to know about the flight.
#[derive(Debug, Clone)]
pub struct LapConfig {
    /// `(start, end)` of each lap, s.
    pub lap_times_s: Vec<(f64, f64)>,
    /// Usable capacity `K·C_0`, Ah (none without a battery).
    pub usable_ah: Option<f64>,
    /// Target coil gap, m.
    pub target_gap_m: f64,
    /// Cruise threshold on the reference height, m.
    pub cruise_min_height_m: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct LapAcc {
    drawn: f64,
    received: f64,
    over_pads_s: f64,
    n_pad: u64,
    k_sum: f64,
    k_min: f64,
    eta_sum: f64,
    gap_sum: f64,
    gap_sq: f64,
    n_ge: u64,
    z_sq: f64,
    roll_sq: f64,
    pitch_sq: f64,
    n_cruise: u64,
    cruise_sq: f64,
    cruise_max: f64,
    c_start: Option<(f64, f64)>,
    c_end: (f64, f64),
}

/// One lap of a flight, as `metrics.json` reports it.
#[derive(Debug, Clone, Serialize)]
pub struct LapMetrics {
    /// Lap number (from 1).
    pub lap: u32,
    /// Whether the lap was flown to its end.
    pub completed: bool,
    /// Start and end, s.
    pub time_s: [f64; 2],
    /// Energy drawn from the battery, J.
    pub energy_drawn_j: f64,
    /// Energy received from the pads, J.
    pub energy_received_j: f64,
    /// Drawn − received, J.
    pub net_energy_j: f64,
    /// Time with a pad energised, s.
    pub time_over_pads_s: f64,
    /// Mean k over the pads.
    pub k_mean: Option<f64>,
    /// Smallest k over the pads.
    pub k_min: Option<f64>,
    /// Mean link efficiency over the pads.
    pub eta_mean: Option<f64>,
    /// Mean coil gap over the pads, m.
    pub gap_mean_m: Option<f64>,
    /// RMS of gap − target over the pads, m.
    pub gap_rmse_m: Option<f64>,
    /// RMSD of the current-based height in ground effect, m.
    pub z_est_rmsd_m: Option<f64>,
    /// RMSD of the current-based roll in ground effect, rad.
    pub roll_est_rmsd_rad: Option<f64>,
    /// RMSD of the current-based pitch in ground effect, rad.
    pub pitch_est_rmsd_rad: Option<f64>,
    /// RMS position error while cruising, m.
    pub cruise_track_rmse_m: Option<f64>,
    /// Largest position error while cruising, m.
    pub cruise_track_max_m: Option<f64>,
    /// Capacity discharged over the lap (net of charging), Ah.
    pub discharged_ah: f64,
    /// The same without charging, Ah.
    pub discharged_no_charge_ah: f64,
}

/// Per-lap accumulation for free flyers.
#[derive(Debug, Clone)]
pub struct LapAccumulator {
    cfg: LapConfig,
    laps: Vec<LapAcc>,
    last_t: f64,
}

impl LapAccumulator {
    /// For the laps of `cfg`.
    pub fn new(cfg: LapConfig) -> Self {
        let n = cfg.lap_times_s.len();
        Self {
            cfg,
            laps: vec![
                LapAcc {
                    k_min: f64::INFINITY,
                    ..Default::default()
                };
                n
            ],
            last_t: f64::NAN,
        }
    }

    /// Folds in one sample.
    pub fn add(&mut self, s: &Sample) {
        let dt = if self.last_t.is_finite() {
            s.t_s - self.last_t
        } else {
            0.0
        };
        self.last_t = s.t_s;
        let Some(f) = &s.flight else { return };
        let Some(k) = self
            .cfg
            .lap_times_s
            .iter()
            .position(|(a, b)| s.t_s >= *a && s.t_s < *b)
        else {
            return;
        };
        let l = &mut self.laps[k];
        if l.c_start.is_none() {
            l.c_start = Some((f.discharged_ah, f.discharged_no_charge_ah));
        }
        l.c_end = (f.discharged_ah, f.discharged_no_charge_ah);
        l.drawn += f.power_draw_w * dt;
        if let Some(link) = &s.link {
            l.received += link.power.load_w * dt;
            if link.energised > 0 {
                l.over_pads_s += dt;
                l.n_pad += 1;
                l.k_sum += link.k;
                l.k_min = l.k_min.min(link.k);
                l.eta_sum += link.power.efficiency;
                l.gap_sum += link.gap_m;
                let e = link.gap_m - self.cfg.target_gap_m;
                l.gap_sq += e * e;
            }
        }
        if s.estimator_on && f.in_ge {
            l.n_ge += 1;
            l.z_sq += (s.z_est_m - f.z_plane_m).powi(2);
            l.roll_sq += (f.roll_est_rad - f.rpy_rad[0]).powi(2);
            l.pitch_sq += (s.pitch_est_rad - f.rpy_rad[1]).powi(2);
        }
        if f.position_ref_m[2] >= self.cfg.cruise_min_height_m {
            let e: f64 = (0..3)
                .map(|i| (f.position_m[i] - f.position_ref_m[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            l.n_cruise += 1;
            l.cruise_sq += e * e;
            l.cruise_max = l.cruise_max.max(e);
        }
    }

    /// The laps flown so far, and the endurance extrapolated from the last one (with and
    /// without charging), min.
    pub fn finish(&self) -> (Vec<LapMetrics>, Option<f64>, Option<f64>) {
        let mut out = Vec::new();
        for (i, l) in self.laps.iter().enumerate() {
            let Some(c0) = l.c_start else { continue };
            let n = |c: u64| (c > 0).then_some(c as f64);
            let rms = |sq: f64, c: u64| n(c).map(|c| (sq / c).sqrt());
            out.push(LapMetrics {
                lap: i as u32 + 1,
                completed: self.last_t >= self.cfg.lap_times_s[i].1 - 1e-6,
                time_s: [self.cfg.lap_times_s[i].0, self.cfg.lap_times_s[i].1],
                energy_drawn_j: l.drawn,
                energy_received_j: l.received,
                net_energy_j: l.drawn - l.received,
                time_over_pads_s: l.over_pads_s,
                k_mean: n(l.n_pad).map(|c| l.k_sum / c),
                k_min: n(l.n_pad).map(|_| l.k_min),
                eta_mean: n(l.n_pad).map(|c| l.eta_sum / c),
                gap_mean_m: n(l.n_pad).map(|c| l.gap_sum / c),
                gap_rmse_m: rms(l.gap_sq, l.n_pad),
                z_est_rmsd_m: rms(l.z_sq, l.n_ge),
                roll_est_rmsd_rad: rms(l.roll_sq, l.n_ge),
                pitch_est_rmsd_rad: rms(l.pitch_sq, l.n_ge),
                cruise_track_rmse_m: rms(l.cruise_sq, l.n_cruise),
                cruise_track_max_m: n(l.n_cruise).map(|_| l.cruise_max),
                discharged_ah: l.c_end.0 - c0.0,
                discharged_no_charge_ah: l.c_end.1 - c0.1,
            });
        }
        let endurance = |net: bool| -> Option<f64> {
            let usable = self.cfg.usable_ah?;
            let last = out.iter().rev().find(|l| l.completed)?;
            let i = (last.lap - 1) as usize;
            let (c_end, d) = if net {
                (self.laps[i].c_end.0, last.discharged_ah)
            } else {
                (self.laps[i].c_end.1, last.discharged_no_charge_ah)
            };
            let t_lap = last.time_s[1] - last.time_s[0];
            if d <= 0.0 {
                return None;
            }
            Some((last.time_s[1] + (usable - c_end) / d * t_lap) / 60.0)
        };
        let (with, without) = (endurance(true), endurance(false));
        (out, with, without)
    }
}
