//! Satellite positioning with RTK corrections: the body origin's position with white noise, at
//! its navigation rate and after its latency; an outage (a fault) stops the readings.
//!
//! Defaults are u-blox ZED-F9P's datasheet (UBX-17051259): RTK horizontal accuracy 0.01 m + 1 ppm
//! CEP (σ = CEP/1.1774 = 8.5 mm per horizontal axis at a short baseline), an RTK navigation rate
//! of up to 20 Hz (10 Hz here). The vertical error (15 mm, 1σ) and the 50 ms latency are this
//! project's assumptions (the datasheet gives neither).

use super::delay::{Delay, SampleClock};
use crate::util::rng::{NoiseRng, noise_stream};
use rand_distr::{Distribution, StandardNormal};
use serde::Deserialize;

/// `[vehicle.sensors.gnss]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GnssSpec {
    /// Navigation rate, Hz.
    #[serde(default = "d_rate")]
    pub rate_hz: f64,
    /// Horizontal white noise, 1σ per axis, m.
    #[serde(default = "d_h")]
    pub horizontal_noise_m: f64,
    /// Vertical white noise, 1σ, m.
    #[serde(default = "d_v")]
    pub vertical_noise_m: f64,
    /// Latency, s.
    #[serde(default = "d_latency")]
    pub latency_s: f64,
}

fn d_rate() -> f64 {
    10.0
}
fn d_h() -> f64 {
    0.01 / 1.1774
}
fn d_v() -> f64 {
    0.015
}
fn d_latency() -> f64 {
    0.05
}

impl Default for GnssSpec {
    fn default() -> Self {
        Self {
            rate_hz: d_rate(),
            horizontal_noise_m: d_h(),
            vertical_noise_m: d_v(),
            latency_s: d_latency(),
        }
    }
}

/// The receiver of one vehicle.
#[derive(Debug, Clone)]
pub(crate) struct Gnss {
    pub(crate) spec: GnssSpec,
    rng: NoiseRng,
    clock: SampleClock,
    delay: Delay<[f64; 3]>,
    /// Whether a fault has stopped the fixes.
    pub(crate) outage: bool,
}

impl Gnss {
    pub(crate) fn new(spec: GnssSpec, seed: u64, owner: &str) -> Self {
        let clock = SampleClock::new(spec.rate_hz);
        let period_s = clock.period_s();
        Self {
            spec,
            rng: noise_stream(seed, owner, "gnss"),
            clock,
            delay: Delay::new(spec.latency_s, period_s, [0.0; 3]),
            outage: false,
        }
    }

    /// Fixes the position `p_m` at `t_s` when a fix is due, and returns the fix whose latency has
    /// passed, if any (none during an outage): `(time measured, position)`.
    pub(crate) fn sample(&mut self, t_s: f64, p_m: [f64; 3]) -> Option<(f64, [f64; 3])> {
        if self.clock.tick(t_s) {
            let s = self.spec;
            let mut n = [0.0; 3];
            for x in &mut n {
                *x = StandardNormal.sample(&mut self.rng);
            }
            let fix = [
                p_m[0] + s.horizontal_noise_m * n[0],
                p_m[1] + s.horizontal_noise_m * n[1],
                p_m[2] + s.vertical_noise_m * n[2],
            ];
            self.delay.push(t_s, fix);
        }
        let out = self.delay.pop_ready(t_s);
        if self.outage { None } else { out }
    }
}
