//! FNV-1a, 64 bits: the content hash of cache keys and file checksums (not for security).
//! Stable across builds and platforms, unlike std's hasher, so a key one build writes is the
//! key the next one reads. The build script includes this file too, to hash the kernels it
//! compiles.

/// The hash of no bytes.
pub const START: u64 = 0xcbf2_9ce4_8422_2325;

/// The hash of what `hash` covered followed by `bytes`.
pub fn extend(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The hash of `bytes`.
pub fn hash(bytes: &[u8]) -> u64 {
    extend(START, bytes)
}

#[cfg(test)]
mod tests {
    #[test]
    fn known_answers() {
        // The published FNV-1a 64 test vectors.
        assert_eq!(super::hash(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(super::hash(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(super::hash(b"foobar"), 0x8594_4171_f739_67e8);
        assert_eq!(
            super::extend(super::hash(b"foo"), b"bar"),
            super::hash(b"foobar")
        );
    }
}
