//! A fixed, documented hash of names and bytes (the noise streams' keys, the sweep's case
//! fingerprints, the pose tables' cache keys and checksums).

/// FNV-1a, 64 bit, of `bytes`.
pub(crate) fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    #[test]
    fn fnv1a64_matches_the_published_test_vector() {
        // FNV-1a's published test vectors: "" → 0xcbf29ce484222325, "a" → 0xaf63dc4c8601ec8c.
        assert_eq!(super::fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(super::fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
