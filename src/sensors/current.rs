//! A rotor's current sensor: truth plus white Gaussian noise plus a ripple at the rotor's
//! rotation frequency.

use crate::drive::motor::MotorState;
use crate::util::rng::NoiseRng;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// The current sensor: truth + white noise + ripple at the rotation frequency.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentSensor {
    /// Standard deviation of the white noise, A.
    #[serde(default)]
    pub noise_std_a: f64,
    /// Amplitude of the ripple at the rotor's rotation frequency, A.
    #[serde(default)]
    pub ripple_a: f64,
}

impl CurrentSensor {
    /// One measurement of `state`'s current.
    pub fn measure(&self, state: &MotorState, rng: &mut NoiseRng) -> f64 {
        let mut i = state.current_a;
        if self.noise_std_a > 0.0 {
            let n: f64 = StandardNormal.sample(rng);
            i += self.noise_std_a * n;
        }
        if self.ripple_a > 0.0 {
            i += self.ripple_a * state.angle_rad.sin();
        }
        // Keep the RNG stream independent of whether noise is on (same draws either way).
        if self.noise_std_a == 0.0 {
            let _: u32 = rng.random();
        }
        i
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::rng::noise_stream;

    #[test]
    fn sensor_noise_has_the_configured_spread() {
        let mut rng = noise_stream(7, "quad", "current/rotor1");
        let s = CurrentSensor {
            noise_std_a: 0.2,
            ripple_a: 0.0,
        };
        let st = MotorState {
            current_a: 10.0,
            ..Default::default()
        };
        let n = 20000;
        let xs: Vec<f64> = (0..n).map(|_| s.measure(&st, &mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!((mean - 10.0).abs() < 0.01);
        assert!((var.sqrt() - 0.2).abs() < 0.005);
    }
}
