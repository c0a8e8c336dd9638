//! What both vehicle kinds' metrics accumulate: error statistics over steady windows, the
//! link's coupling and energy, and the link's summary line.

use serde::Serialize;

/// A summary figure: `v × scale` with three decimals in `unit` (a figure under 0.001 in
/// scientific notation, so a small error is not printed as a zero), "—" when there is none.
pub(crate) fn shown(v: Option<f64>, scale: f64, unit: &str) -> String {
    v.map_or("—".to_string(), |x| {
        let y = x * scale;
        if y != 0.0 && y.abs() < 5e-4 {
            format!("{y:.1e} {unit}")
        } else {
            format!("{y:.3} {unit}")
        }
    })
}

/// The summary's line for a run none of whose samples fell in its steady windows (`windows`
/// non-empty): why its steady figures show "—". Empty otherwise.
pub(crate) fn empty_windows_note(windows: &[[f64; 2]], steady_samples: u64) -> String {
    if windows.is_empty() || steady_samples > 0 {
        return String::new();
    }
    let spans: Vec<String> = windows.iter().map(|[a, b]| format!("{a}–{b} s")).collect();
    format!(
        "  (—: no sample fell in the steady windows {}: the run ended before them)\n",
        spans.join(", ")
    )
}

/// Signed-error statistics: mean, max |e|, RMS.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ErrStats {
    n: u64,
    sum: f64,
    sq: f64,
    max: f64,
}

impl ErrStats {
    pub(crate) fn add(&mut self, e: f64) {
        self.n += 1;
        self.sum += e;
        self.sq += e * e;
        self.max = self.max.max(e.abs());
    }
    pub(crate) fn n(&self) -> u64 {
        self.n
    }
    pub(crate) fn mean(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum / self.n as f64)
    }
    pub(crate) fn rms(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.sq / self.n as f64).sqrt())
    }
    pub(crate) fn max_abs(&self) -> Option<f64> {
        (self.n > 0).then_some(self.max)
    }
}

/// Link statistics over the steady windows, and energy over the whole run.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinkStats {
    pub(crate) on: bool,
    n: u64,
    n_on: u64,
    energy_input_j: f64,
    k_min: f64,
    k_max: f64,
    k_sum: f64,
    eta_min: f64,
    eta_max: f64,
    energy_steady_j: f64,
    pub(crate) energy_total_j: f64,
    exact: u64,
}

impl Default for LinkStats {
    fn default() -> Self {
        Self {
            on: false,
            n: 0,
            n_on: 0,
            energy_input_j: 0.0,
            k_min: f64::INFINITY,
            k_max: f64::NEG_INFINITY,
            k_sum: 0.0,
            eta_min: f64::INFINITY,
            eta_max: f64::NEG_INFINITY,
            energy_steady_j: 0.0,
            energy_total_j: 0.0,
            exact: 0,
        }
    }
}

/// The link's keys of a vehicle's metrics.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct LinkMetrics {
    /// Smallest |k| over the steady windows' energised samples.
    pub k_min: Option<f64>,
    /// Largest |k| over the steady windows' energised samples.
    pub k_max: Option<f64>,
    /// Mean |k| over the steady windows' energised samples.
    pub k_mean: Option<f64>,
    /// Lowest efficiency (source or DC bus → load or battery) over the energised samples.
    pub eta_min: Option<f64>,
    /// Highest efficiency over the energised samples.
    pub eta_max: Option<f64>,
    /// Fraction of the steady samples with a pad energised.
    pub energised_fraction: Option<f64>,
    /// Energy the sources (the pads' DC bus) gave over the whole run, J.
    pub energy_input_total_j: f64,
    /// `energy_received_total_j / energy_input_total_j`: the chain from the source (the DC bus)
    /// to the load (the battery).
    pub chain_efficiency: Option<f64>,
    /// Energy into the receiver's load over the steady windows, J.
    pub energy_received_j: f64,
    /// Energy into the receiver's load over the whole run, J.
    pub energy_received_total_j: f64,
    /// Fraction of steady samples whose pose was outside the table (exact integral used).
    pub link_exact_fraction: Option<f64>,
}

impl LinkStats {
    /// Adds the energy of one interval.
    pub(crate) fn add_energy(&mut self, l: &crate::wpt::link::LinkSample, dt: f64, steady: bool) {
        self.on = true;
        self.energy_total_j += l.power.load_w * dt;
        self.energy_input_j += l.power.input_w * dt;
        if steady {
            self.energy_steady_j += l.power.load_w * dt;
        }
    }

    /// Adds a steady sample.
    pub(crate) fn add_steady(&mut self, l: &crate::wpt::link::LinkSample) {
        self.n += 1;
        self.exact += u64::from(l.exact);
        if l.energised == 0 {
            return;
        }
        self.n_on += 1;
        let k = l.k.abs();
        self.k_min = self.k_min.min(k);
        self.k_max = self.k_max.max(k);
        self.k_sum += k;
        self.eta_min = self.eta_min.min(l.power.efficiency);
        self.eta_max = self.eta_max.max(l.power.efficiency);
    }

    pub(crate) fn metrics(&self) -> Option<LinkMetrics> {
        let (n, on) = (self.n, self.n_on);
        self.on.then(|| LinkMetrics {
            k_min: (on > 0).then_some(self.k_min),
            k_max: (on > 0).then_some(self.k_max),
            k_mean: (on > 0).then(|| self.k_sum / on as f64),
            eta_min: (on > 0).then_some(self.eta_min),
            eta_max: (on > 0).then_some(self.eta_max),
            energised_fraction: (n > 0).then(|| on as f64 / n as f64),
            energy_input_total_j: self.energy_input_j,
            chain_efficiency: (self.energy_input_j > 0.0)
                .then(|| self.energy_total_j / self.energy_input_j),
            energy_received_j: self.energy_steady_j,
            energy_received_total_j: self.energy_total_j,
            link_exact_fraction: (n > 0).then(|| self.exact as f64 / n as f64),
        })
    }
}

/// Whether `t_s` is inside one of `windows`.
pub(crate) fn inside(windows: &[[f64; 2]], t_s: f64) -> bool {
    windows.iter().any(|w| t_s >= w[0] && t_s <= w[1])
}

pub(crate) fn link_summary(l: &LinkMetrics) -> String {
    let mut s = String::new();
    if let (Some(kmin), Some(kmax)) = (l.k_min, l.k_max) {
        s.push_str(&format!(
            "  coupling k       {:>14}   ({kmin:.4} – {kmax:.4})\n",
            format!("{:.4} mean", l.k_mean.unwrap_or(f64::NAN))
        ));
        s.push_str(&format!(
            "  efficiency       {:>14}\n",
            format!(
                "{:.2} – {:.2} %",
                100.0 * l.eta_min.unwrap_or(f64::NAN),
                100.0 * l.eta_max.unwrap_or(f64::NAN)
            )
        ));
    }
    s.push_str(&format!(
        "  energy received  {:>12.1} J\n",
        l.energy_received_total_j
    ));
    s
}
