//! Validate once, then never fail (FORMAT.md, "What a reader validates"): over a generated
//! corpus of damaged files, every file either is refused by `open`, fails `validate`, or
//! answers every grid state of every stage (by flat index, multi-index and grid-point ζ, plus
//! values and absurd finite ζ) without an error.
//!
//! The corpus: the committed fixtures and encoder-written files of other shapes (Σ = 1 and 2,
//! rows of more than 32 runs, R = 1 and the largest R, every κ), each damaged by truncation
//! (with and without the file size and CRC made consistent), single and multiple bit flips and
//! random bytes with the CRC recomputed, and crafted fields: header fields, axis records, stage
//! records (offsets at and around the data area's ends, shared sections), block-index entries,
//! segment lengths, mixed tables and values headers set to boundary values. The test prints
//! the corpus size and how the files fared, and insists that each way of failing occurs.

mod common;

use common::*;
use uavtrack_policy::encode::{encode, EncodeInput, EncodeOptions, EncodeStage};
use uavtrack_policy::format::{self, axis, header, stage};
use uavtrack_policy::{Axis, PolicyFile, MIXED_ACTION};

#[derive(Default, Debug)]
struct Tally {
    files: usize,
    refused_by_open: usize,
    refused_by_validate: usize,
    /// Refused by validate although every lookup answers (padding, lengths, mixed entries).
    refused_but_answering: usize,
    /// Opened, and some lookup failed (all of these must fail validate).
    lookups_failed: usize,
    validated: usize,
    /// Validated and answering, but with other answers than the undamaged file.
    validated_but_different: usize,
}

/// Every lookup a flight program may make answers; false at the first error.
fn answers_everything(f: &PolicyFile<'_>, rng: &mut Mix) -> bool {
    let axes = f.axes();
    for slot in 0..f.n_stages() {
        for flat in 0..f.n_states() {
            if f.lookup_flat(slot, flat).is_err() || f.value(slot, flat).is_err() {
                return false;
            }
        }
        // A sample of multi-indices, grid points and absurd but finite coordinates.
        for j in 0..64u32 {
            let flat = rng.below(f.n_states() as u64) as u32;
            let Ok(idx) = f.multi_index(flat) else {
                return false;
            };
            if f.lookup_index(slot, idx).is_err() {
                return false;
            }
            let zeta: [f32; 5] = std::array::from_fn(|d| match (j + d as u32) % 8 {
                0 => f32::MAX,
                1 => -f32::MAX,
                2 => 1e19,
                3 => f32::MIN_POSITIVE,
                _ => axes[d].value(idx[d]) as f32,
            });
            if f.lookup(slot, zeta).is_err() || f.value_at(slot, zeta).is_err() {
                return false;
            }
        }
    }
    true
}

/// The answers of every state of every slot (None where a lookup fails).
fn answers(f: &PolicyFile<'_>) -> Vec<Option<(u8, Option<u32>)>> {
    let mut out = Vec::new();
    for slot in 0..f.n_stages() {
        for flat in 0..f.n_states() {
            let a = f.lookup_flat(slot, flat).ok().map(|a| a.code());
            let v = f.value(slot, flat).ok().flatten().map(f32::to_bits);
            out.push(a.map(|a| (a, v)));
        }
    }
    out
}

fn check(bytes: &[u8], reference: &[Option<(u8, Option<u32>)>], t: &mut Tally, rng: &mut Mix) {
    t.files += 1;
    let f = match PolicyFile::open(bytes) {
        Ok(f) => f,
        Err(_) => {
            t.refused_by_open += 1;
            return;
        }
    };
    // Nothing panics, whatever the bytes.
    exercise(&f, rng, 4);
    let answering = answers_everything(&f, rng);
    if !answering {
        t.lookups_failed += 1;
    }
    match f.validate() {
        Ok(()) => {
            assert!(
                answering,
                "a damaged file of {} bytes passed validate, then a lookup failed",
                bytes.len()
            );
            t.validated += 1;
            if answers(&f) != reference {
                t.validated_but_different += 1;
            }
        }
        Err(_) => {
            t.refused_by_validate += 1;
            if answering {
                t.refused_but_answering += 1;
            }
        }
    }
}

fn axis_of(count: u32, start: f64, step: f64, periodic: bool) -> Axis {
    Axis {
        count,
        start,
        step,
        periodic,
    }
}

/// (n1, n2, n3, |C|, mixed, R, κ, noise) of a generated file.
type Shape = (u32, u32, u32, usize, bool, Option<u32>, Option<u32>, f64);

/// Files of other shapes than the fixtures, written by the encoder.
fn generated() -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut rng = Mix(77);
    // (n1, n2, n3, |C|, mixed, R, κ, noise)
    let shapes: [Shape; 7] = [
        (5, 4, 2, 1, false, Some(2), Some(0), 0.0), // Σ = 1: every row one run
        (9, 7, 2, 2, false, Some(3), Some(1), 0.3), // Σ = 2: TB(1) reads nothing
        (70, 5, 2, 3, false, Some(2), Some(0), 0.9), // rows of more than 32 runs
        (6, 9, 3, 3, true, Some(1), Some(2), 0.2),  // R = 1: every row a checkpoint
        (3, 40, 2, 4, true, None, Some(4), 0.2),    // default R, κ = 4
        (12, 10, 2, 5, true, Some(10), Some(3), 0.1), // one segment per block (P = 1)
        (2, 300, 1, 2, false, Some(255), None, 0.05), // the largest R the row allows
    ];
    for (n1, n2, n3, nc, mixed, r, k, noise) in shapes {
        let n = (n1 * n2 * n3) as usize;
        let mut actions = Vec::with_capacity(n);
        for i in 0..n {
            let col = i as u32 % n1;
            let base = ((col * nc as u32) / n1.max(1)) as u8;
            let a = if rng.unit() < noise {
                rng.below(nc as u64) as u8
            } else {
                base
            };
            actions.push(a);
        }
        let mut mixed_states = Vec::new();
        let mut probs = Vec::new();
        if mixed {
            for (i, a) in actions.iter_mut().enumerate() {
                if i % 7 == 3 {
                    *a = MIXED_ACTION;
                    mixed_states.push(i as u32);
                    let mut p = vec![0f32; nc];
                    p[i % nc] = 0.75;
                    p[(i + 1) % nc] += 0.25;
                    probs.extend(p);
                }
            }
        }
        let values: Vec<f32> = (0..n).map(|i| (i as f32 * 0.37).sin() * 50.0).collect();
        let stages = [EncodeStage {
            stage: 0,
            actions: &actions,
            mixed_states: &mixed_states,
            mixed_probs: &probs,
            values: Some(&values),
        }];
        let commands: Vec<f64> = (0..nc).map(|c| c as f64 * 0.1 - 0.2).collect();
        let input = EncodeInput {
            axes: [
                axis_of(n1, -10.0, 2.0, false),
                axis_of(n2, -5.0, 1.5, false),
                axis_of(n3, 0.0, std::f64::consts::TAU / n3 as f64, true),
                axis_of(1, 0.0, 1.0, false),
                axis_of(1, 0.0, 1.0, false),
            ],
            commands: &commands,
            stages: &stages,
            options: EncodeOptions {
                checkpoint_rows: r,
                length_k: k,
                config_digest: [nc as u8; 32],
            },
        };
        let bytes = encode(&input).unwrap();
        let f = PolicyFile::open(&bytes).unwrap();
        f.validate().unwrap();
        out.push((format!("{n1}x{n2}x{n3} |C|={nc} R={r:?} k={k:?}"), bytes));
    }
    out
}

/// Byte offsets of every u32 field of the stage records, the block index and the mixed-table
/// indices of slot 0, and of every u16 segment length (with their widths).
fn crafted_fields(f: &PolicyFile<'_>) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let stages_at = format::COMMANDS_AT + 4 * f.n_commands();
    for slot in 0..f.n_stages() {
        for field in 0..8 {
            out.push((stages_at + 32 * slot + 4 * field, 4));
        }
    }
    let bytes = f.bytes();
    let rec = stages_at;
    let bi = get_u32(bytes, rec + stage::BLOCK_INDEX) as usize;
    let cp = get_u32(bytes, rec + stage::CHECKPOINTS) as usize;
    let mx = get_u32(bytes, rec + stage::MIXED) as usize;
    let [n1, n2, ..] = f.counts();
    let blocks = (f.n_states() / (n1 * n2)) as usize;
    for b in 0..=blocks.min(12) {
        out.push((bi + 4 * b, 4));
    }
    let per = (n2.div_ceil(f.checkpoint_rows()) - 1) as usize;
    for j in 0..(per * blocks).min(12) {
        out.push((cp + 2 * j, 2));
    }
    if mx != 0 {
        let m = f.stage(0).unwrap().n_mixed as usize;
        for i in 0..m.min(6) {
            out.push((mx + 4 * i, 4));
        }
        let probs = mx + 4 * m;
        for i in 0..(m * f.n_commands()).min(6) {
            out.push((probs + 2 * i, 2));
        }
    }
    out
}

#[test]
fn validated_files_answer_every_state() {
    let mut bases: Vec<(String, Vec<u8>)> = FIXTURES
        .iter()
        .map(|(n, b)| (n.to_string(), b.to_vec()))
        .collect();
    bases.extend(generated());
    let mut rng = Mix(16);
    let mut t = Tally::default();
    for (name, base) in &bases {
        let f = PolicyFile::open(base).unwrap();
        let reference = answers(&f);
        let len = base.len();
        let small = f.n_states() as usize * f.n_stages() <= 6000;
        let d = format::COMMANDS_AT + 4 * f.n_commands() + 32 * f.n_stages();
        let run = |v: &[u8], t: &mut Tally, rng: &mut Mix| check(v, &reference, t, rng);

        // Truncations: as given, and with F and the CRC made to agree with the cut.
        let cuts: Vec<usize> = if small && len < 800 {
            (0..len).collect()
        } else {
            (0..200).map(|_| rng.below(len as u64) as usize).collect()
        };
        for &cut in &cuts {
            run(&base[..cut], &mut t, &mut rng);
            if cut >= format::MIN_FILE_SIZE {
                let mut v = base[..cut].to_vec();
                put_u32(&mut v, header::FILE_SIZE, cut as u32);
                fix_crc(&mut v);
                run(&v, &mut t, &mut rng);
            }
        }

        // Bit flips, CRC recomputed: every bit of the small files, a sample of the others;
        // then bursts of 2 to 4 flips and random bytes.
        let flips: Vec<usize> = if small && len < 800 {
            (0..(len - 4) * 8).collect()
        } else {
            (0..500)
                .map(|_| rng.below(((len - 4) * 8) as u64) as usize)
                .collect()
        };
        for &bit in &flips {
            let mut v = base.clone();
            v[bit / 8] ^= 1 << (bit % 8);
            fix_crc(&mut v);
            run(&v, &mut t, &mut rng);
        }
        for _ in 0..200 {
            let mut v = base.clone();
            for _ in 0..2 + rng.below(3) {
                let at = d + rng.below((len - 4 - d) as u64) as usize;
                if rng.below(2) == 0 {
                    v[at] ^= 1 << rng.below(8);
                } else {
                    v[at] = rng.next() as u8;
                }
            }
            fix_crc(&mut v);
            run(&v, &mut t, &mut rng);
        }

        // Crafted header and axis fields.
        let b = |v: u64| v;
        let header_fields: [(usize, usize, &[u64]); 9] = [
            (header::FLAGS, 4, &[0, 1, 2, 3, 4, u32::MAX as u64]),
            (
                header::FILE_SIZE,
                4,
                &[0, 232, 233, len as u64 - 1, len as u64 + 1],
            ),
            (
                header::N_STATES,
                4,
                &[0, 1, f.n_states() as u64 + 1, u32::MAX as u64],
            ),
            (header::N_COMMANDS, 1, &[0, 1, 2, 14, 15, 16, 255]),
            (header::CHECKPOINT_ROWS, 1, &[0, 1, 2, 3, 57, 254, 255]),
            (header::LENGTH_K, 1, &[0, 1, 2, 3, 4, 5, 255]),
            (header::N_STAGES, 2, &[0, 1, 2, 3, u16::MAX as u64]),
            (header::RESERVED0, 1, &[1]),
            (header::RESERVED1, 2, &[1]),
        ];
        for (at, width, values) in header_fields {
            for &value in values {
                let mut v = base.clone();
                match width {
                    1 => v[at] = value as u8,
                    2 => put_u16(&mut v, at, value as u16),
                    _ => put_u32(&mut v, at, value as u32),
                }
                fix_crc(&mut v);
                run(&v, &mut t, &mut rng);
            }
        }
        for d_axis in 0..5 {
            let rec = format::AXES_AT + d_axis * format::AXIS_RECORD_SIZE;
            for count in [0u32, 1, 2, 4096, 4097, u32::MAX] {
                let mut v = base.clone();
                put_u32(&mut v, rec + axis::COUNT, count);
                fix_crc(&mut v);
                run(&v, &mut t, &mut rng);
            }
            for flags in [0u32, 1, 2] {
                let mut v = base.clone();
                put_u32(&mut v, rec + axis::FLAGS, flags);
                fix_crc(&mut v);
                run(&v, &mut t, &mut rng);
            }
            for x in [0.0f64, -1.0, 1e-300, 1e300, f64::NAN, f64::INFINITY, 1e-40] {
                for field in [axis::START, axis::STEP] {
                    let mut v = base.clone();
                    v[rec + field..rec + field + 8].copy_from_slice(&x.to_le_bytes());
                    fix_crc(&mut v);
                    run(&v, &mut t, &mut rng);
                }
            }
        }

        // Crafted stage records, block index, segment lengths and mixed tables.
        let hi = len - format::TRAILER_SIZE;
        for (at, width) in crafted_fields(&f) {
            let orig = if width == 4 {
                get_u32(base, at) as u64
            } else {
                u16::from_le_bytes([base[at], base[at + 1]]) as u64
            };
            let mut values = vec![
                0,
                1,
                b(d as u64),
                b(hi as u64),
                b(hi as u64 - 1),
                b(hi as u64 + 1),
                len as u64,
                u32::MAX as u64,
                u16::MAX as u64,
                orig.wrapping_add(1),
                orig.wrapping_sub(1),
                orig.wrapping_add(4),
                orig.wrapping_sub(4),
            ];
            values.push(rng.below(len as u64));
            for value in values {
                let mut v = base.clone();
                if width == 4 {
                    put_u32(&mut v, at, value as u32);
                } else {
                    put_u16(&mut v, at, value as u16);
                }
                fix_crc(&mut v);
                run(&v, &mut t, &mut rng);
            }
        }
        // A stage sharing another's sections (allowed: FORMAT.md, "Layout").
        if f.n_stages() > 1 {
            let rec = format::COMMANDS_AT + 4 * f.n_commands();
            let mut v = base.clone();
            let (r0, r1) = (rec, rec + 32);
            for field in 1..7 {
                let x = get_u32(base, r0 + 4 * field);
                put_u32(&mut v, r1 + 4 * field, x);
            }
            fix_crc(&mut v);
            let g = PolicyFile::open(&v).unwrap();
            g.validate().unwrap();
            for s in 0..g.n_states() {
                assert_eq!(g.lookup_flat(1, s), g.lookup_flat(0, s), "{name}: shared");
            }
            run(&v, &mut t, &mut rng);
        }
        // Values headers: non-finite and negative offsets and scales.
        for slot in 0..f.n_stages() {
            let rec = format::COMMANDS_AT + 4 * f.n_commands() + 32 * slot;
            let at = get_u32(base, rec + stage::VALUES) as usize;
            if at == 0 {
                continue;
            }
            for (off, x) in [(0, f32::NAN), (0, f32::INFINITY), (4, -1.0), (4, f32::MAX)] {
                let mut v = base.clone();
                v[at + off..at + off + 4].copy_from_slice(&x.to_le_bytes());
                fix_crc(&mut v);
                run(&v, &mut t, &mut rng);
            }
        }
    }
    eprintln!("validate-then-never-fail corpus: {t:?}");
    assert!(t.files >= 20_000, "corpus too small: {t:?}");
    // Each way a damaged file can fare occurs, so the property is exercised, not vacuous.
    assert!(t.lookups_failed >= 100, "{t:?}");
    assert!(t.refused_by_validate >= t.lookups_failed, "{t:?}");
    assert!(t.refused_but_answering > 0, "{t:?}");
    assert!(t.validated_but_different > 0, "{t:?}");
    assert!(t.refused_by_open > 0 && t.validated > 0, "{t:?}");
}
