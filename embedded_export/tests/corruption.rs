//! Damaged files are rejected with an error, never a panic: every truncation, every single-bit
//! flip, wrong magic and version, absurd dimensions, indices pointing outside the file.

mod common;

use common::*;
use uavtrack_policy::format::{self, header, stage};
use uavtrack_policy::{Error, PolicyFile};

#[test]
fn fixtures_open() {
    for (name, bytes) in FIXTURES {
        let f = PolicyFile::open(bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(f.file_size(), bytes.len());
        let all = f.n_states() as usize;
        let mut rng = Mix(1);
        assert!(exercise(&f, &mut rng, 64) > 0, "{name}");
        // Every state of the small fixtures decodes.
        if all <= 20_000 {
            for slot in 0..f.n_stages() {
                for s in 0..all as u32 {
                    f.lookup_flat(slot, s)
                        .unwrap_or_else(|e| panic!("{name} {slot} {s}: {e}"));
                }
            }
        }
    }
}

#[test]
fn every_truncation_is_rejected() {
    for (name, bytes) in FIXTURES {
        for len in 0..bytes.len() {
            let e = rejected(&bytes[..len]);
            assert!(
                matches!(e, Error::Truncated | Error::BadMagic),
                "{name} cut at {len}: {e:?}"
            );
        }
    }
}

#[test]
fn trailing_bytes_are_ignored() {
    let mut v = TINY.to_vec();
    v.extend_from_slice(&[0xFF; 64]);
    let f = PolicyFile::open(&v).unwrap();
    assert_eq!(f.file_size(), TINY.len());
}

/// Flips bit `bit` and checks the damage is caught (and a lookup-heavy walk over the file
/// opened without its checksum does not panic).
fn flip_is_caught(name: &str, bytes: &[u8], bit: usize, rng: &mut Mix) {
    let mut v = bytes.to_vec();
    v[bit / 8] ^= 1 << (bit % 8);
    let e = rejected(&v);
    let byte = bit / 8;
    let structural_first =
        byte < header::VERSION + 2 || (header::FILE_SIZE..header::FILE_SIZE + 4).contains(&byte);
    if !structural_first {
        assert!(
            e == Error::Checksum
                || (byte == header::HEADER_SIZE || byte == header::HEADER_SIZE + 1)
                    && e == Error::BadHeader,
            "{name} bit {bit}: {e:?}"
        );
    }
    if bit.is_multiple_of(8) {
        if let Ok(f) = PolicyFile::open_without_checksum(&v) {
            exercise(&f, rng, 4);
        }
    }
}

#[test]
fn every_single_bit_flip_is_rejected() {
    let mut rng = Mix(2);
    for bit in 0..TINY.len() * 8 {
        flip_is_caught("tiny", TINY, bit, &mut rng);
    }
    // The larger fixtures: every bit of the tables and the first bytes of each section, then a
    // spread of bits over the rest (each check runs the CRC over the whole file).
    for (name, bytes) in [("stochastic", STOCHASTIC), ("game", GAME)] {
        let dense = 512.min(bytes.len());
        for bit in 0..dense * 8 {
            flip_is_caught(name, bytes, bit, &mut rng);
        }
        let mut bit = dense * 8;
        while bit < bytes.len() * 8 {
            flip_is_caught(name, bytes, bit, &mut rng);
            bit += 61;
        }
    }
}

#[test]
fn wrong_magic_and_version() {
    let mut v = TINY.to_vec();
    v[0] = b'X';
    assert_eq!(rejected(&v), Error::BadMagic);
    let mut v = TINY.to_vec();
    v[7] ^= 0x20;
    assert_eq!(rejected(&v), Error::BadMagic);
    for version in [0u16, 1, 3, 0x0200, u16::MAX] {
        let mut v = TINY.to_vec();
        put_u16(&mut v, header::VERSION, version);
        fix_crc(&mut v);
        assert_eq!(rejected(&v), Error::UnsupportedVersion, "version {version}");
    }
    let mut v = TINY.to_vec();
    put_u16(&mut v, header::HEADER_SIZE, 64);
    fix_crc(&mut v);
    assert_eq!(rejected(&v), Error::BadHeader);
    assert_eq!(rejected(b""), Error::Truncated);
    assert_eq!(rejected(&format::MAGIC), Error::Truncated);
    // A real version-1 file (tiny.bin as version 1 wrote it): refused, with a message that
    // names the version this reader reads.
    let v1 = include_bytes!("fixtures/v1/tiny.bin");
    assert_eq!(rejected(v1), Error::UnsupportedVersion);
    assert!(Error::UnsupportedVersion
        .message()
        .contains(&format!("version {}", format::VERSION)));
}

/// The bound on the rows a lookup decodes: R ≤ ⌊65535 / (9·n1 + 2)⌋ (and ≥ 1), refused with
/// its own error; the files the encoder writes are within it.
#[test]
fn checkpoint_spacing_is_bounded_by_the_row_length() {
    for (name, bytes) in FIXTURES {
        let f = PolicyFile::open(bytes).unwrap();
        let n1 = f.counts()[0];
        let max = format::max_checkpoint_rows(n1);
        assert!(f.checkpoint_rows() <= max, "{name}");
        let mut bad = vec![0u32];
        if max < 255 {
            bad.push(max + 1);
            bad.push(255);
        }
        for r in bad {
            let mut v = bytes.to_vec();
            v[header::CHECKPOINT_ROWS] = r as u8;
            fix_crc(&mut v);
            assert_eq!(rejected(&v), Error::BadCheckpointSpacing, "{name}: R = {r}");
        }
    }
    // The stochastic fixture's n1 = 40 allows R ≤ 181; R = 182 is refused before anything
    // else is looked at.
    assert_eq!(format::max_checkpoint_rows(40), 181);
    assert_eq!(format::max_checkpoint_rows(4096), 1);
}

/// A header or record field set to `value` with the CRC fixed: rejected with `want`.
fn field(at: usize, width: usize, value: u64, want: &[Error]) {
    for (name, bytes) in FIXTURES {
        let mut v = bytes.to_vec();
        match width {
            1 => v[at] = value as u8,
            2 => put_u16(&mut v, at, value as u16),
            _ => put_u32(&mut v, at, value as u32),
        }
        if at != header::FILE_SIZE {
            fix_crc(&mut v);
        }
        let e = rejected(&v);
        assert!(
            want.contains(&e),
            "{name}: field at {at} = {value}: {e:?}, want {want:?}"
        );
    }
}

#[test]
fn absurd_dimensions() {
    let ax = |d: usize, f: usize| format::AXES_AT + d * format::AXIS_RECORD_SIZE + f;
    // Counts: zero, a row longer than the format allows, a product over u32, a product that
    // disagrees with the header.
    field(ax(0, format::axis::COUNT), 4, 0, &[Error::BadAxis]);
    field(ax(0, format::axis::COUNT), 4, 5000, &[Error::BadDimensions]);
    field(
        ax(2, format::axis::COUNT),
        4,
        u32::MAX as u64,
        &[Error::BadDimensions],
    );
    field(ax(4, format::axis::COUNT), 4, 7, &[Error::BadDimensions]);
    field(header::N_STATES, 4, 12345, &[Error::BadDimensions]);
    // Non-finite and non-positive steps, unknown axis flags.
    field(
        ax(0, format::axis::STEP) + 4,
        4,
        0x7FF8_0000,
        &[Error::BadAxis],
    );
    field(
        ax(1, format::axis::STEP) + 4,
        4,
        0x8000_0000,
        &[Error::BadAxis],
    );
    field(
        ax(0, format::axis::START) + 4,
        4,
        0x7FF0_0000,
        &[Error::BadAxis],
    );
    field(ax(0, format::axis::FLAGS), 4, 2, &[Error::BadAxis]);
    // Commands, checkpoint spacing, length code, stages, flags, reserved fields.
    field(header::N_COMMANDS, 1, 0, &[Error::BadCommands]);
    field(header::N_COMMANDS, 1, 16, &[Error::BadCommands]);
    field(format::COMMANDS_AT, 4, 0x7FC0_0000, &[Error::BadCommands]);
    field(
        header::CHECKPOINT_ROWS,
        1,
        0,
        &[Error::BadCheckpointSpacing],
    );
    field(header::LENGTH_K, 1, 5, &[Error::BadLengthCode]);
    field(header::LENGTH_K, 1, 255, &[Error::BadLengthCode]);
    field(header::N_STAGES, 2, 0, &[Error::BadStageTable]);
    field(
        header::N_STAGES,
        2,
        u16::MAX as u64,
        &[Error::OffsetOutOfRange],
    );
    field(header::FLAGS, 4, 0x8000_0000, &[Error::UnknownFlags]);
    field(header::RESERVED0, 1, 1, &[Error::BadHeader]);
    field(header::RESERVED1, 2, 1, &[Error::BadHeader]);
    field(header::FILE_SIZE, 4, 10, &[Error::BadFileSize]);
    field(
        header::FILE_SIZE,
        4,
        format::MIN_FILE_SIZE as u64 - 1,
        &[Error::BadFileSize],
    );
    field(header::FILE_SIZE, 4, u32::MAX as u64, &[Error::Truncated]);
}

fn stage_field(slot: usize, f: usize) -> usize {
    let pf = PolicyFile::open(TINY).unwrap();
    format::COMMANDS_AT
        + pf.n_commands() * format::COMMAND_SIZE
        + slot * format::STAGE_RECORD_SIZE
        + f
}

#[test]
fn indices_pointing_outside_the_file() {
    // Each fixture's stage 0 record, with offsets moved out of the file or misaligned.
    for (name, bytes) in FIXTURES {
        let pf = PolicyFile::open(bytes).unwrap();
        let rec = format::COMMANDS_AT + pf.n_commands() * format::COMMAND_SIZE;
        let size = bytes.len() as u32;
        let cases: [(usize, u32, &[Error]); 10] = [
            (stage::BLOCK_INDEX, size, &[Error::OffsetOutOfRange]),
            (stage::BLOCK_INDEX, u32::MAX - 3, &[Error::OffsetOutOfRange]),
            (
                stage::BLOCK_INDEX,
                get_u32(bytes, rec + stage::BLOCK_INDEX) + 2,
                &[Error::OffsetOutOfRange],
            ),
            (stage::BLOCK_INDEX, 0, &[Error::OffsetOutOfRange]),
            (stage::BODY, size - 2, &[Error::OffsetOutOfRange]),
            (stage::BODY, u32::MAX, &[Error::OffsetOutOfRange]),
            (stage::CHECKPOINTS, u32::MAX - 1, &[Error::OffsetOutOfRange]),
            (
                stage::VALUES,
                size - 8,
                &[Error::OffsetOutOfRange, Error::UnknownFlags],
            ),
            // M = 2^32 - 1: its table cannot be placed (FORMAT.md, open step 5.2, before the
            // mixed table's own checks in 5.5).
            (stage::N_MIXED, u32::MAX, &[Error::OffsetOutOfRange]),
            (stage::RESERVED, 1, &[Error::BadStageTable]),
        ];
        for (f, value, want) in cases {
            let mut v = bytes.to_vec();
            put_u32(&mut v, rec + f, value);
            fix_crc(&mut v);
            let e = rejected(&v);
            assert!(
                want.contains(&e),
                "{name}: stage field {f} = {value}: {e:?}"
            );
        }
        // A block index entry past the body, and one that goes backwards.
        let index = get_u32(bytes, rec + stage::BLOCK_INDEX) as usize;
        let mut v = bytes.to_vec();
        put_u32(&mut v, index + 4, size);
        fix_crc(&mut v);
        assert!(
            matches!(rejected(&v), Error::BadBlockIndex | Error::OffsetOutOfRange),
            "{name}"
        );
        let mut v = bytes.to_vec();
        put_u32(&mut v, index, 1);
        fix_crc(&mut v);
        assert_eq!(rejected(&v), Error::BadBlockIndex, "{name}");
    }
    // The tiny file's checkpoint segment longer than its block, and a mixed table out of order.
    let pf = PolicyFile::open(TINY).unwrap();
    let _ = pf;
    let cp = get_u32(TINY, stage_field(0, stage::CHECKPOINTS)) as usize;
    let mut v = TINY.to_vec();
    put_u16(&mut v, cp, 1000);
    fix_crc(&mut v);
    assert_eq!(rejected(&v), Error::BadCheckpoints);
    let mixed = get_u32(TINY, stage_field(0, stage::MIXED)) as usize;
    let mut v = TINY.to_vec();
    put_u32(&mut v, mixed, 30);
    fix_crc(&mut v);
    assert_eq!(rejected(&v), Error::BadMixedTable);
    let mut v = TINY.to_vec();
    put_u16(&mut v, mixed + 8, 1);
    fix_crc(&mut v);
    assert_eq!(rejected(&v), Error::BadMixedTable);
    let values = get_u32(TINY, stage_field(0, stage::VALUES)) as usize;
    let mut v = TINY.to_vec();
    put_u32(&mut v, values + 4, 0xFF80_0000);
    fix_crc(&mut v);
    assert_eq!(rejected(&v), Error::BadValues);
}

#[test]
fn damaged_bodies_give_errors_at_lookup() {
    // Bodies are not decoded by `open`: garbage there (with the CRC fixed) opens, and lookups
    // report `Corrupt` (or decode something) but never panic.
    let mut rng = Mix(3);
    for (name, bytes) in FIXTURES {
        let pf = PolicyFile::open(bytes).unwrap();
        let rec = format::COMMANDS_AT + pf.n_commands() * format::COMMAND_SIZE;
        let body = get_u32(bytes, rec + stage::BODY) as usize;
        let index = get_u32(bytes, rec + stage::BLOCK_INDEX) as usize;
        let body_len = get_u32(
            bytes,
            index + 4 * (pf.counts()[2..].iter().product::<u32>() as usize),
        ) as usize;
        let mut corrupt = 0;
        for fill in [0x00u8, 0xFF, 0x55, 0xAA] {
            let mut v = bytes.to_vec();
            v[body..body + body_len].fill(fill);
            fix_crc(&mut v);
            let f = PolicyFile::open(&v).unwrap_or_else(|e| panic!("{name}: {e}"));
            for s in 0..pf.n_states().min(3000) {
                if f.lookup_flat(0, s) == Err(Error::Corrupt) {
                    corrupt += 1;
                }
            }
            exercise(&f, &mut rng, 32);
        }
        assert!(corrupt > 0, "{name}");
    }
}
