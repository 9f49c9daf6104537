//! Seeding: every random stream is keyed by (seed, stream id, indices), never shared between
//! threads, so results do not depend on the thread count or on the order of work.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The generator used for all sampling (ChaCha8: fast, value-stable across platforms).
pub type StreamRng = ChaCha8Rng;

/// SplitMix64 finalizer: a bijective 64-bit mix.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A 64-bit stream key derived from the user's seed and a path of indices.
pub fn stream_key(seed: u64, path: &[u64]) -> u64 {
    let mut h = mix(seed ^ 0x9e37_79b9_7f4a_7c15);
    for &p in path {
        h = mix(h.wrapping_add(0x9e37_79b9_7f4a_7c15) ^ mix(p));
    }
    h
}

/// The random stream for (seed, path).
pub fn rng_for(seed: u64, path: &[u64]) -> StreamRng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&stream_key(seed, path).to_le_bytes());
    key[8..16].copy_from_slice(&seed.to_le_bytes());
    key[16..24].copy_from_slice(&(path.len() as u64).to_le_bytes());
    StreamRng::from_seed(key)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_differ_and_repeat() {
        let a: u64 = rng_for(1, &[2, 3]).random();
        let b: u64 = rng_for(1, &[3, 2]).random();
        let c: u64 = rng_for(1, &[2, 3]).random();
        assert_ne!(a, b);
        assert_eq!(a, c);
    }
}
