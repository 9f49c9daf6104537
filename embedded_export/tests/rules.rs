//! One test per rule that FORMAT.md (version 2) makes exact, on crafted files: the delta symbol
//! with Σ = 1, EG's z ≤ 24 inside a body, segment lengths and padding, mixed-table entries at
//! pure states and one-hot rows, shared sections, the axis rules that are *not* rules, where
//! the data area ends, the unfused o + h·q, and the trailer's digest. (The exact periodic floor
//! is tested in `types.rs`; the header errors in `corruption.rs`.)

mod common;

use common::*;
use uavtrack_policy::encode::{encode, EncodeInput, EncodeOptions, EncodeStage};
use uavtrack_policy::format::{self, axis, stage};
use uavtrack_policy::{Action, Axis, Error, PolicyFile};

/// tiny.bin's offsets (FORMAT.md's dump).
const TINY_BODY: usize = 0xd4;
const TINY_MIXED: usize = 0xdc;
const TINY_VALUES: usize = 0xf0;
const TINY_STAGE: usize = 0xa4;

fn open(v: &[u8]) -> PolicyFile<'_> {
    PolicyFile::open(v).unwrap()
}

fn plain_axis(count: u32) -> Axis {
    Axis {
        count,
        start: 0.0,
        step: 1.0,
        periodic: false,
    }
}

/// A one-command file (Σ = 1): 5 × 1 states, every row one run, body one byte `1` (v = 0).
fn sigma_one() -> Vec<u8> {
    let actions = [0u8; 5];
    let stages = [EncodeStage::pure(0, &actions)];
    encode(&EncodeInput {
        axes: [
            plain_axis(5),
            plain_axis(1),
            plain_axis(1),
            plain_axis(1),
            plain_axis(1),
        ],
        commands: &[0.0],
        stages: &stages,
        options: EncodeOptions {
            checkpoint_rows: Some(1),
            length_k: Some(0),
            ..EncodeOptions::default()
        },
    })
    .unwrap()
}

#[test]
fn a_delta_symbol_with_one_symbol_is_invalid() {
    let good = sigma_one();
    let f = open(&good);
    f.validate().unwrap();
    let body = get_u32(&good, format::COMMANDS_AT + 4 + stage::BODY) as usize;
    assert_eq!(good[body], 0b1, "W = 0, then EG v = 0");
    // EG `0 1 0` (v = 1): a run of one column, then a delta symbol, which Σ = 1 cannot have.
    let mut v = good.clone();
    v[body] = 0b010;
    fix_crc(&mut v);
    let f = open(&v);
    assert_eq!(f.lookup_flat(0, 0), Ok(Action::Command(0)));
    assert_eq!(f.lookup_flat(0, 1), Err(Error::Corrupt));
    assert_eq!(f.validate(), Err(Error::Corrupt));
}

#[test]
fn more_than_24_zero_bits_in_a_body_are_invalid() {
    // Block 1 of tiny.bin (4 bytes) zeroed: Field(2) = 0, then 30 zero bits of an EG code.
    let mut v = TINY.to_vec();
    v[TINY_BODY + 3..TINY_BODY + 7].fill(0);
    fix_crc(&mut v);
    let f = open(&v);
    assert_eq!(f.lookup_flat(0, 18), Err(Error::Corrupt));
    assert_eq!(f.validate(), Err(Error::Corrupt));
}

#[test]
fn segment_lengths_must_be_the_rows_bits_and_padding_zero() {
    // Block 0's segment 0 is 14 bits; 13 and 15 open (their sums are below the block's 24
    // bits) but disagree with the rows.
    for len in [13u8, 15] {
        let mut v = TINY.to_vec();
        v[0xd0] = len;
        fix_crc(&mut v);
        assert_eq!(
            open(&v).validate(),
            Err(Error::BadCheckpoints),
            "length {len}"
        );
    }
    // A padding bit of block 0 (bits 17–23) set: every lookup answers, validate refuses.
    let mut v = TINY.to_vec();
    v[TINY_BODY + 2] |= 0x80;
    fix_crc(&mut v);
    let f = open(&v);
    assert!((0..36).all(|s| f.lookup_flat(0, s).is_ok()));
    assert_eq!(f.validate(), Err(Error::Corrupt));
    // A whole byte of padding: the block index gives block 0 one byte more (and the body one
    // byte more, taken from the alignment padding after it).
    let mut v = TINY.to_vec();
    let bi = 0xc4;
    put_u32(&mut v, bi + 4, 4);
    put_u32(&mut v, bi + 8, 8);
    v.copy_within(TINY_BODY + 3..TINY_BODY + 7, TINY_BODY + 4);
    v[TINY_BODY + 3] = 0;
    fix_crc(&mut v);
    let f = open(&v);
    assert!((0..36).all(|s| f.lookup_flat(0, s).is_ok()));
    assert_eq!(f.validate(), Err(Error::Corrupt));
}

/// tiny.bin with a third mixed-table entry, at `extra` (a pure state), rows re-laid out.
fn tiny_with_mixed_entry(extra: u32) -> Vec<u8> {
    let mut entries = vec![(21u32, [16384u16, 8192, 8192]), (26, [3277, 6554, 22937])];
    entries.push((extra, [0, 32768, 0]));
    entries.sort_by_key(|e| e.0);
    let mut v = TINY[..TINY_MIXED].to_vec();
    for (s, _) in &entries {
        v.extend(s.to_le_bytes());
    }
    for (_, p) in &entries {
        p.iter().for_each(|u| v.extend(u.to_le_bytes()));
    }
    while !v.len().is_multiple_of(4) {
        v.push(0);
    }
    let values_at = v.len();
    v.extend_from_slice(&TINY[TINY_VALUES..TINY.len() - 4]);
    v.extend([0u8; 4]);
    let size = v.len() as u32;
    put_u32(&mut v, 16, size);
    put_u32(&mut v, TINY_STAGE + stage::N_MIXED, 3);
    put_u32(&mut v, TINY_STAGE + stage::VALUES, values_at as u32);
    fix_crc(&mut v);
    v
}

#[test]
fn mixed_entries_are_exactly_the_mixed_states_and_one_hot_rows_are_valid() {
    // An entry at state 20 (symbol 1), before the mixed states, and at 30 (symbol 0), after.
    for extra in [20, 30, 0, 35] {
        let v = tiny_with_mixed_entry(extra);
        let f = open(&v);
        assert!(
            (0..36).all(|s| f.lookup_flat(0, s).is_ok()),
            "entry {extra}"
        );
        assert_eq!(f.validate(), Err(Error::BadMixedTable), "entry {extra}");
    }
    // A mixed state without an entry.
    let mut v = TINY.to_vec();
    v[0xe0] = 27;
    fix_crc(&mut v);
    assert_eq!(open(&v).validate(), Err(Error::MixedMissing));
    // A one-hot row at a mixed state: valid, and returned as a distribution.
    let mut v = TINY.to_vec();
    for (i, u) in [32768u16, 0, 0].iter().enumerate() {
        put_u16(&mut v, TINY_MIXED + 8 + 2 * i, *u);
    }
    fix_crc(&mut v);
    let f = open(&v);
    f.validate().unwrap();
    match f.lookup_flat(0, 21).unwrap() {
        Action::Mixed(d) => assert_eq!(d.units(), &[32768, 0, 0]),
        a => panic!("one-hot row returned as {a:?}"),
    }
}

#[test]
fn stages_may_share_sections() {
    // game.bin's stage 1 pointed at stage 0's sections (M and offsets copied).
    let f = open(GAME);
    let rec = format::COMMANDS_AT + 4 * f.n_commands();
    let mut v = GAME.to_vec();
    for field in 1..7 {
        let x = get_u32(GAME, rec + 4 * field);
        put_u32(&mut v, rec + 32 + 4 * field, x);
    }
    fix_crc(&mut v);
    let g = open(&v);
    g.validate().unwrap();
    for s in 0..g.n_states() {
        assert_eq!(g.lookup_flat(1, s), f.lookup_flat(0, s));
        assert_eq!(g.value(1, s), f.value(0, s));
    }
}

#[test]
fn axes_need_not_be_the_papers() {
    // tiny.bin itself: ζ4 has one point (0) and C three commands.
    let f = open(TINY);
    assert_eq!(f.counts()[3], 1);
    assert_eq!(f.n_commands(), 3);
    // ζ1 periodic (period 6·4 = 24 m): 14 m wraps to column 0; ζ3 not periodic: 2π clamps to
    // index 1 instead of wrapping to 0.
    let mut v = TINY.to_vec();
    put_u32(&mut v, format::AXES_AT + axis::FLAGS, 1);
    put_u32(&mut v, format::AXES_AT + 2 * 24 + axis::FLAGS, 0);
    fix_crc(&mut v);
    let g = open(&v);
    g.validate().unwrap();
    assert_eq!(g.quantize([14.0, 0.0, 0.0, 0.0, 0.0]), Ok([0, 1, 0, 0, 0]));
    assert_eq!(f.quantize([14.0, 0.0, 0.0, 0.0, 0.0]), Ok([5, 1, 0, 0, 0]));
    let tau = std::f32::consts::TAU;
    assert_eq!(g.quantize([0.0, 0.0, tau, 0.0, 0.0]), Ok([3, 1, 1, 0, 0]));
    assert_eq!(f.quantize([0.0, 0.0, tau, 0.0, 0.0]), Ok([3, 1, 0, 0, 0]));
}

#[test]
fn sections_end_at_the_trailer() {
    // tiny.bin's values end exactly at T = F − 36 (0x140): allowed; 4 bytes later is not,
    // although those bytes are inside the file (the digest).
    let f = open(TINY);
    let len = 8 + 2 * f.n_states() as usize;
    assert_eq!(TINY_VALUES + len, TINY.len() - format::TRAILER_SIZE);
    let mut v = TINY.to_vec();
    put_u32(&mut v, TINY_STAGE + stage::VALUES, TINY_VALUES as u32 + 4);
    fix_crc(&mut v);
    assert_eq!(rejected(&v), Error::OffsetOutOfRange);
    // An empty section (the checkpoint index of a file with P = 1) may sit at T itself.
    let one = sigma_one();
    let t = one.len() - format::TRAILER_SIZE;
    let rec = format::COMMANDS_AT + 4;
    let mut v = one.clone();
    put_u32(&mut v, rec + stage::CHECKPOINTS, t as u32);
    fix_crc(&mut v);
    open(&v).validate().unwrap();
    put_u32(&mut v, rec + stage::CHECKPOINTS, t as u32 + 4);
    fix_crc(&mut v);
    assert_eq!(rejected(&v), Error::OffsetOutOfRange);
}

#[test]
fn values_are_computed_without_a_fused_multiply_add() {
    // Find an offset, scale and q where o + h·q (two roundings) differs from fma(h, q, o).
    let mut rng = Mix(5);
    let (o, h, q) = loop {
        let o = (rng.unit() * 200.0 - 100.0) as f32;
        let h = (rng.unit() * 0.01) as f32;
        let q = rng.below(65536) as u16;
        if o + h * q as f32 != h.mul_add(q as f32, o) {
            break (o, h, q);
        }
    };
    let mut v = TINY.to_vec();
    v[TINY_VALUES..TINY_VALUES + 4].copy_from_slice(&o.to_le_bytes());
    v[TINY_VALUES + 4..TINY_VALUES + 8].copy_from_slice(&h.to_le_bytes());
    put_u16(&mut v, TINY_VALUES + 8 + 2 * 7, q);
    fix_crc(&mut v);
    let got = open(&v).value(0, 7).unwrap().unwrap();
    assert_eq!(got.to_bits(), (o + h * q as f32).to_bits());
    assert_ne!(got.to_bits(), h.mul_add(q as f32, o).to_bits());
}

#[test]
fn the_trailer_holds_the_digest_under_the_crc() {
    let f = open(TINY);
    assert_eq!(f.config_digest(), core::array::from_fn(|i| i as u8));
    assert!(f.has_config_digest());
    // A changed digest byte without a new CRC is a checksum error: the CRC covers it.
    let mut v = TINY.to_vec();
    let t = v.len() - format::TRAILER_SIZE;
    v[t] ^= 1;
    assert_eq!(rejected(&v), Error::Checksum);
    fix_crc(&mut v);
    assert_eq!(open(&v).config_digest()[0], 1);
}
