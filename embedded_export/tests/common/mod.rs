//! Shared by the integration tests: the committed fixtures, a small PRNG, byte surgery.
#![allow(dead_code)]

use uavtrack_policy::{crc32, Action, Error, PolicyFile, CHECKSUM_SIZE};

/// FORMAT.md's worked example (6 × 3 × 2 × 1 × 1 states, mixed states, values, R = 2).
pub const TINY: &[u8] = include_bytes!("../fixtures/tiny.bin");
/// A stochastic policy μ (40 × 37 × 6 × 5 × 3 states, one stage, no values).
pub const STOCHASTIC: &[u8] = include_bytes!("../fixtures/stochastic.bin");
/// A game policy γ (13 × 11 × 4 × 5 × 2 states, stages 0 and 1, mixed states, values, R = 4).
pub const GAME: &[u8] = include_bytes!("../fixtures/game.bin");

/// All three fixtures with their names.
pub const FIXTURES: [(&str, &[u8]); 3] =
    [("tiny", TINY), ("stochastic", STOCHASTIC), ("game", GAME)];

/// SplitMix64.
pub struct Mix(pub u64);

impl Mix {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    pub fn below(&mut self, n: u64) -> u64 {
        if n == 0 {
            0
        } else {
            self.next() % n
        }
    }

    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Rewrites the CRC-32 trailer (at the header's file size) so that a mutation gets past the
/// checksum and reaches the structural checks.
pub fn fix_crc(bytes: &mut [u8]) {
    let size = bytes
        .get(16..20)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
        .unwrap_or(0);
    if size >= CHECKSUM_SIZE && size <= bytes.len() {
        let crc = crc32(&bytes[..size - CHECKSUM_SIZE]);
        bytes[size - CHECKSUM_SIZE..size].copy_from_slice(&crc.to_le_bytes());
    }
}

pub fn put_u16(b: &mut [u8], at: usize, v: u16) {
    b[at..at + 2].copy_from_slice(&v.to_le_bytes());
}

pub fn put_u32(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

pub fn get_u32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Exercises every read of an opened file: a sample of states by flat index, multi-index and
/// continuous coordinates (including absurd ones), values, stage records, commands. Must never
/// panic; returns how many lookups succeeded.
pub fn exercise(f: &PolicyFile<'_>, rng: &mut Mix, lookups: usize) -> usize {
    let mut ok = 0;
    let n = f.n_states();
    let _ = (
        f.axes(),
        f.counts(),
        f.flags(),
        f.has_mixed(),
        f.file_size(),
    );
    let _ = (
        f.checkpoint_rows(),
        f.length_k(),
        f.bytes().len(),
        f.version(),
    );
    for i in 0..=f.n_commands() {
        let _ = f.command_rad(i);
    }
    for slot in 0..=f.n_stages() {
        if let Ok(info) = f.stage(slot) {
            let _ = f.find_stage(info.number);
        }
        for j in 0..lookups {
            let flat = match j {
                0 => 0,
                1 => n.saturating_sub(1),
                2 => n,
                3 => u32::MAX,
                _ => rng.below(n as u64 + 1) as u32,
            };
            if let Ok(action) = f.lookup_flat(slot, flat) {
                ok += 1;
                if let Action::Mixed(d) = action {
                    let _ = (d.units(), d.most_likely(), d.pick(rng.next() as u16));
                    let _ = d.probability(rng.below(16) as usize);
                }
            }
            let _ = f.value(slot, flat);
            if let Ok(idx) = f.multi_index(flat) {
                let _ = f.lookup_index(slot, idx);
            }
            let mut idx = [0u32; 5];
            for (d, slot_idx) in idx.iter_mut().enumerate() {
                *slot_idx = rng.below(f.counts()[d] as u64 + 2) as u32;
            }
            let _ = f.lookup_index(slot, idx);
            let zeta = [0usize; 5].map(|_| match rng.below(8) {
                0 => f32::NAN,
                1 => f32::INFINITY,
                2 => f32::MAX,
                3 => -f32::MAX,
                _ => ((rng.unit() - 0.5) * 1000.0) as f32,
            });
            let _ = f.lookup(slot, zeta);
            let _ = f.value_at(slot, zeta);
        }
    }
    ok
}

/// `open` must reject `bytes`; returns the error.
pub fn rejected(bytes: &[u8]) -> Error {
    match PolicyFile::open(bytes) {
        Ok(_) => panic!("accepted a damaged file of {} bytes", bytes.len()),
        Err(e) => e,
    }
}
