//! The barometric altimeter: the body's height (world z) plus a slowly drifting offset and white
//! noise, at its conversion rate and after its conversion time.
//!
//! Defaults are TE Connectivity MS5611-01BA03's datasheet: at OSR 4096 the pressure resolution
//! is 0.012 mbar RMS (1.2 Pa: 0.10 m of air at ρg = 12.0 Pa/m) and a conversion takes 9.04 ms
//! (a 100 Hz rate, 10 ms latency). Drift — temperature and weather, which the datasheet bounds
//! only over a year — is a random walk of 5 mm/√s (≈ 0.3 m an hour), this project's assumption.

use super::delay::{Delay, SampleClock};
use crate::util::rng::{NoiseRng, noise_stream};
use rand_distr::{Distribution, StandardNormal};
use serde::Deserialize;

/// `[vehicle.sensors.baro]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaroSpec {
    /// Sample rate, Hz.
    #[serde(default = "d_rate")]
    pub rate_hz: f64,
    /// White noise of the altitude, 1σ, m.
    #[serde(default = "d_noise")]
    pub noise_m: f64,
    /// Drift of the offset, m/√s.
    #[serde(default = "d_drift")]
    pub drift_m_rt_s: f64,
    /// Offset at the start, m.
    #[serde(default)]
    pub offset_m: f64,
    /// Latency, s.
    #[serde(default = "d_latency")]
    pub latency_s: f64,
}

fn d_rate() -> f64 {
    100.0
}
fn d_noise() -> f64 {
    1.2 / (1.225 * 9.80665)
}
fn d_drift() -> f64 {
    0.005
}
fn d_latency() -> f64 {
    0.01
}

impl Default for BaroSpec {
    fn default() -> Self {
        Self {
            rate_hz: d_rate(),
            noise_m: d_noise(),
            drift_m_rt_s: d_drift(),
            offset_m: 0.0,
            latency_s: d_latency(),
        }
    }
}

/// The barometer of one vehicle.
#[derive(Debug, Clone)]
pub(crate) struct Baro {
    pub(crate) spec: BaroSpec,
    rng: NoiseRng,
    pub(crate) offset_m: f64,
    clock: SampleClock,
    delay: Delay<f64>,
}

impl Baro {
    pub(crate) fn new(spec: BaroSpec, seed: u64, owner: &str) -> Self {
        let clock = SampleClock::new(spec.rate_hz);
        let period_s = clock.period_s();
        Self {
            spec,
            rng: noise_stream(seed, owner, "baro"),
            offset_m: spec.offset_m,
            clock,
            delay: Delay::new(spec.latency_s, period_s, 0.0),
        }
    }

    /// Measures the height `z_m` at `t_s` when a conversion is due, and returns the reading
    /// whose latency has passed, if any: `(time measured, altitude)`.
    pub(crate) fn sample(&mut self, t_s: f64, z_m: f64) -> Option<(f64, f64)> {
        if self.clock.tick(t_s) {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            let w: f64 = StandardNormal.sample(&mut self.rng);
            self.offset_m += self.spec.drift_m_rt_s * self.clock.period_s().sqrt() * w;
            self.delay
                .push(t_s, z_m + self.offset_m + self.spec.noise_m * n);
        }
        self.delay.pop_ready(t_s)
    }
}
