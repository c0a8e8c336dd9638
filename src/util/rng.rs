//! The noise streams every random draw of a run comes from.
//!
//! Each stream is a ChaCha8 generator (rand_chacha: its output is fixed by the algorithm, not by
//! a crate version) seeded from the world seed, the owner's name and the stream's name
//! ([`noise_stream`]). Adding a vehicle or a sensor therefore changes no other stream: a vehicle
//! flies the same noise whatever else is in the world.

use super::hash::fnv1a64;
use rand::SeedableRng;

/// The generator of every noise stream.
pub(crate) type NoiseRng = rand_chacha::ChaCha8Rng;

/// The stream of `sensor` on `owner` in a world seeded `world_seed`: a ChaCha8 key made of the
/// seed and the FNV-1a hashes of both names (little-endian, 8 bytes each, then zeros).
pub(crate) fn noise_stream(world_seed: u64, owner: &str, sensor: &str) -> NoiseRng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&world_seed.to_le_bytes());
    key[8..16].copy_from_slice(&fnv1a64(owner.as_bytes()).to_le_bytes());
    key[16..24].copy_from_slice(&fnv1a64(sensor.as_bytes()).to_le_bytes());
    NoiseRng::from_seed(key)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_depend_on_seed_owner_and_sensor_only() {
        let draw = |seed, o, s| noise_stream(seed, o, s).random::<u64>();
        let a = draw(1, "quad1", "current/rotor1");
        assert_eq!(a, draw(1, "quad1", "current/rotor1"));
        assert_ne!(a, draw(2, "quad1", "current/rotor1"));
        assert_ne!(a, draw(1, "quad2", "current/rotor1"));
        assert_ne!(a, draw(1, "quad1", "current/rotor2"));
    }
}
