//! A poor man's fuzzer on stable Rust (the real one is `fuzz/`, for cargo-fuzz): thousands of
//! pseudo-random and mutated byte strings through `open`, `open_without_checksum` and lookups.
//! Nothing may panic (a debug build also traps arithmetic overflow), and every loop must end.

mod common;

use common::*;
use uavtrack_policy::format::{self, header, stage};
use uavtrack_policy::PolicyFile;

fn try_all(bytes: &[u8], rng: &mut Mix) -> bool {
    let mut opened = false;
    if let Ok(f) = PolicyFile::open(bytes) {
        exercise(&f, rng, 8);
        opened = true;
    }
    if let Ok(f) = PolicyFile::open_without_checksum(bytes) {
        exercise(&f, rng, 8);
        opened = true;
    }
    opened
}

#[test]
fn random_byte_strings() {
    let mut rng = Mix(10);
    for i in 0..3000 {
        let len = rng.below(600) as usize;
        let mut v: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        // Most of them get a valid prefix so they reach the later checks.
        if i % 4 != 0 && v.len() >= format::HEADER_SIZE {
            v[..8].copy_from_slice(&format::MAGIC);
            put_u16(&mut v, header::VERSION, format::VERSION);
            put_u16(&mut v, header::HEADER_SIZE, format::HEADER_SIZE as u16);
            if i % 2 == 0 {
                let size = v.len() as u32;
                put_u32(&mut v, header::FILE_SIZE, size);
                fix_crc(&mut v);
            }
        }
        try_all(&v, &mut rng);
    }
}

/// One random mutation of a valid file.
fn mutate(base: &[u8], rng: &mut Mix) -> Vec<u8> {
    let mut v = base.to_vec();
    let rounds = 1 + rng.below(4);
    for _ in 0..rounds {
        let n = v.len();
        match rng.below(9) {
            // A random byte.
            0 => {
                let i = rng.below(n as u64) as usize;
                v[i] = rng.next() as u8;
            }
            // A bit flip.
            1 => {
                let i = rng.below(n as u64 * 8) as usize;
                v[i / 8] ^= 1 << (i % 8);
            }
            // An interesting u32 over a header, axis, command or stage field.
            2 => {
                let tables = format::COMMANDS_AT + 15 * 4 + 2 * format::STAGE_RECORD_SIZE;
                let at = (rng.below(tables.min(n - 4) as u64 / 2) * 2) as usize;
                let x = [
                    0u32,
                    1,
                    2,
                    3,
                    4,
                    7,
                    8,
                    15,
                    16,
                    255,
                    256,
                    65535,
                    65536,
                    n as u32,
                    n as u32 - 4,
                    u32::MAX,
                    u32::MAX - 3,
                ];
                put_u32(&mut v, at, x[rng.below(x.len() as u64) as usize]);
            }
            // A stage record offset nudged.
            3 => {
                let nc = v[header::N_COMMANDS].min(15) as usize;
                let rec = format::COMMANDS_AT + 4 * nc;
                let f = [
                    stage::BLOCK_INDEX,
                    stage::CHECKPOINTS,
                    stage::BODY,
                    stage::MIXED,
                    stage::VALUES,
                    stage::N_MIXED,
                ];
                let at = rec + f[rng.below(f.len() as u64) as usize];
                if at + 4 <= n {
                    let old = get_u32(&v, at);
                    let d = rng.below(64) as u32;
                    put_u32(
                        &mut v,
                        at,
                        if rng.below(2) == 0 {
                            old.wrapping_add(d)
                        } else {
                            old.wrapping_sub(d)
                        },
                    );
                }
            }
            // A run of random bytes inside the data.
            4 => {
                let i = rng.below(n as u64) as usize;
                let len = (rng.below(32) as usize).min(n - i);
                for b in &mut v[i..i + len] {
                    *b = rng.next() as u8;
                }
            }
            // A run of zeros or ones.
            5 => {
                let i = rng.below(n as u64) as usize;
                let len = (rng.below(64) as usize).min(n - i);
                let fill = if rng.below(2) == 0 { 0 } else { 0xFF };
                v[i..i + len].fill(fill);
            }
            // Bytes removed or inserted (file size fixed up half the time).
            6 => {
                let i = rng.below(n as u64) as usize;
                if rng.below(2) == 0 {
                    let len = (rng.below(16) as usize).min(v.len() - i);
                    v.drain(i..i + len);
                } else {
                    let len = rng.below(16) as usize;
                    for _ in 0..len {
                        v.insert(i.min(v.len()), rng.next() as u8);
                    }
                }
                if rng.below(2) == 0 && v.len() >= 20 {
                    let size = v.len() as u32;
                    put_u32(&mut v, header::FILE_SIZE, size);
                }
            }
            // Counts of the axes and the header changed together (stays self-consistent).
            7 => {
                let d = rng.below(5) as usize;
                let at = format::AXES_AT + d * format::AXIS_RECORD_SIZE;
                let c = 1 + rng.below(200) as u32;
                put_u32(&mut v, at, c);
                let mut total = 1u64;
                for k in 0..5 {
                    total = total
                        .saturating_mul(
                            get_u32(&v, format::AXES_AT + k * format::AXIS_RECORD_SIZE) as u64,
                        );
                }
                put_u32(&mut v, header::N_STATES, total as u32);
            }
            // A checkpoint spacing or length code changed (body no longer matches).
            _ => {
                let at = if rng.below(2) == 0 {
                    header::CHECKPOINT_ROWS
                } else {
                    header::LENGTH_K
                };
                v[at] = rng.below(8) as u8;
            }
        }
        if v.len() < 32 {
            break;
        }
    }
    // Most mutants get a valid checksum, so that they reach the structural checks.
    if rng.below(8) != 0 {
        fix_crc(&mut v);
    }
    v
}

#[test]
fn mutated_fixtures() {
    let mut rng = Mix(11);
    let mut opened = 0;
    // UAVTRACK_FUZZ_ROUNDS=1000000 for a longer run (for instance with
    // RUSTFLAGS="-C opt-level=2 -C overflow-checks=on" in a separate target directory).
    let rounds = std::env::var("UAVTRACK_FUZZ_ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4000usize);
    for i in 0..rounds {
        let (_, base) = FIXTURES[i % FIXTURES.len()];
        let v = mutate(base, &mut rng);
        if try_all(&v, &mut rng) {
            opened += 1;
        }
    }
    // A good share of the mutants is structurally valid, so the lookups were exercised.
    assert!(
        opened > rounds / 10,
        "only {opened} of {rounds} mutants opened"
    );
    println!("{opened} of {rounds} mutants opened");
}

#[test]
fn body_bytes_randomized_with_valid_structure() {
    // Random bodies under valid tables: every lookup decodes garbage bit streams.
    let mut rng = Mix(12);
    for (name, base) in FIXTURES {
        let f = PolicyFile::open(base).unwrap();
        let rec = format::COMMANDS_AT + 4 * f.n_commands();
        let body = get_u32(base, rec + stage::BODY) as usize;
        let index = get_u32(base, rec + stage::BLOCK_INDEX) as usize;
        let blocks = (f.n_states() / (f.counts()[0] * f.counts()[1])) as usize;
        let len = get_u32(base, index + 4 * blocks) as usize;
        for _ in 0..40 {
            let mut v = base.to_vec();
            for b in &mut v[body..body + len] {
                *b = rng.next() as u8;
            }
            fix_crc(&mut v);
            let g = PolicyFile::open(&v).unwrap_or_else(|e| panic!("{name}: {e}"));
            exercise(&g, &mut rng, 64);
        }
    }
}
