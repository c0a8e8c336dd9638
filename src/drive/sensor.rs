//! Sensors of a rotor and the noise streams every sensor draws from.
//!
//! **Streams.** Each stream is a ChaCha8 generator (rand_chacha: its output is fixed by the
//! algorithm, not by a crate version) seeded from the world seed, the owner's name and the
//! sensor's name ([`noise_stream`]). Adding a vehicle or a sensor therefore changes no other
//! stream: a vehicle flies the same noise whatever else is in the world.
//!
//! **Current sensor.** Truth plus white Gaussian noise plus a ripple at the rotor's rotation
//! frequency.

use super::motor::MotorState;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// The generator of every noise stream.
pub type NoiseRng = rand_chacha::ChaCha8Rng;

/// FNV-1a, 64 bit: a fixed, documented hash of a name (also the sweep's case fingerprint).
pub(crate) fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The stream of `sensor` on `owner` in a world seeded `world_seed`: a ChaCha8 key made of the
/// seed and the FNV-1a hashes of both names (little-endian, 8 bytes each, then zeros).
pub fn noise_stream(world_seed: u64, owner: &str, sensor: &str) -> NoiseRng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&world_seed.to_le_bytes());
    key[8..16].copy_from_slice(&fnv1a64(owner.as_bytes()).to_le_bytes());
    key[16..24].copy_from_slice(&fnv1a64(sensor.as_bytes()).to_le_bytes());
    NoiseRng::from_seed(key)
}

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

    #[test]
    fn streams_depend_on_seed_owner_and_sensor_only() {
        let draw = |seed, o, s| noise_stream(seed, o, s).random::<u64>();
        let a = draw(1, "quad1", "current/rotor1");
        assert_eq!(a, draw(1, "quad1", "current/rotor1"));
        assert_ne!(a, draw(2, "quad1", "current/rotor1"));
        assert_ne!(a, draw(1, "quad2", "current/rotor1"));
        assert_ne!(a, draw(1, "quad1", "current/rotor2"));
        // FNV-1a's published test vector: "a" → 0xaf63dc4c8601ec8c.
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
