//! Wind libraries (FORMAT.md, "Wind libraries"): the encoder's output opens, selects the member
//! nearest the wind estimate and the ζ6 slice as eq. (19) does, looks up what each slice holds,
//! validates, and refuses every damaged or inconsistent library with the error FORMAT.md names.

mod common;

use common::{fix_crc, put_u16, put_u32, Mix};
use std::f64::consts::TAU;
use uavtrack_policy::encode::{
    encode, encode_library, EncodeError, EncodeInput, EncodeOptions, EncodeStage, LibraryMember,
};
use uavtrack_policy::{Action, Axis, Error, PolicyFile, PolicyLibrary};

const COUNTS: [u32; 5] = [9, 7, 4, 3, 2];

fn axes() -> [Axis; 5] {
    let ax = |count: u32, start: f64, step: f64, periodic: bool| Axis {
        count,
        start,
        step,
        periodic,
    };
    [
        ax(COUNTS[0], -16.0, 4.0, false),
        ax(COUNTS[1], -12.0, 4.0, false),
        ax(COUNTS[2], 0.0, TAU / 4.0, true),
        ax(COUNTS[3], -0.25, 0.25, false),
        ax(COUNTS[4], 0.0, 5.0, false),
    ]
}

const COMMANDS: [f64; 3] = [-0.25, 0.0, 0.25];

fn n_states() -> usize {
    COUNTS.iter().map(|&c| c as usize).product()
}

/// A random-looking but structured table (runs of one command), different per `seed`.
fn table(seed: u64) -> Vec<u8> {
    let mut rng = Mix(seed);
    let mut out = Vec::with_capacity(n_states());
    let mut a = 0u8;
    while out.len() < n_states() {
        let run = 1 + rng.below(12) as usize;
        for _ in 0..run.min(n_states() - out.len()) {
            out.push(a);
        }
        a = (a + 1 + rng.below(2) as u8) % 3;
    }
    out
}

fn slice_file(seed: u64, digest: u8) -> Vec<u8> {
    let actions = table(seed);
    let values: Vec<f32> = (0..n_states())
        .map(|i| (i as f32) * 0.5 + seed as f32)
        .collect();
    let stages = [
        EncodeStage {
            values: Some(&values),
            ..EncodeStage::pure(0, &actions)
        },
        EncodeStage::pure(3, &actions),
    ];
    encode(&EncodeInput {
        axes: axes(),
        commands: &COMMANDS,
        stages: &stages,
        options: EncodeOptions {
            config_digest: [digest; 32],
            ..EncodeOptions::default()
        },
    })
    .unwrap()
}

fn directions(count: u32) -> Axis {
    Axis {
        count,
        start: 0.0,
        step: TAU / count as f64,
        periodic: true,
    }
}

/// Speeds 0, 3, 6 m/s; 1, 4 and 4 directions; slice (m, j) from seed 10·m + j.
fn library() -> (Vec<u8>, Vec<Vec<Vec<u8>>>) {
    let dirs = [1u32, 4, 4];
    let slices: Vec<Vec<Vec<u8>>> = (0..3)
        .map(|m| {
            (0..dirs[m])
                .map(|j| slice_file(10 * m as u64 + j as u64, m as u8 + 1))
                .collect()
        })
        .collect();
    let refs: Vec<Vec<&[u8]>> = slices
        .iter()
        .map(|m| m.iter().map(|s| s.as_slice()).collect())
        .collect();
    let members: Vec<LibraryMember<'_>> = (0..3)
        .map(|m| LibraryMember {
            speed: [0.0, 3.0, 6.0][m],
            directions: directions(dirs[m]),
            slices: &refs[m],
        })
        .collect();
    let bytes = encode_library(&members, [7u8; 32]).unwrap();
    (bytes, slices)
}

#[test]
fn a_library_opens_validates_and_describes_itself() {
    let (bytes, _) = library();
    let lib = PolicyLibrary::open(&bytes).unwrap();
    lib.validate().unwrap();
    assert_eq!(lib.version(), 3);
    assert_eq!(lib.n_members(), 3);
    assert_eq!(lib.n_slices(), 9);
    assert_eq!(lib.file_size(), bytes.len());
    assert_eq!(lib.config_digest(), [7u8; 32]);
    let speeds: Vec<f32> = (0..3).map(|m| lib.speed(m).unwrap()).collect();
    assert_eq!(speeds, [0.0, 3.0, 6.0]);
    assert_eq!(lib.member(1).unwrap().directions, directions(4));
    assert_eq!(lib.member(2).unwrap().first_slice, 5);
    assert!(lib.member(3).is_none());
    // Bytes past the file are ignored, as for a policy file.
    let mut longer = bytes.clone();
    longer.extend_from_slice(&[0xAB; 40]);
    assert_eq!(
        PolicyLibrary::open(&longer).unwrap().file_size(),
        bytes.len()
    );
}

#[test]
fn select_picks_the_nearest_speed_the_lower_on_a_tie() {
    let (bytes, _) = library();
    let lib = PolicyLibrary::open(&bytes).unwrap();
    let want = [
        (0.0, 0),
        (1.4, 0),
        (1.5, 0),
        (1.6, 1),
        (3.0, 1),
        (4.5, 1),
        (4.6, 2),
        (6.0, 2),
        (40.0, 2),
    ];
    for (w, m) in want {
        assert_eq!(lib.select(w).unwrap(), m, "wind {w}");
    }
    for w in [-0.1, f32::NAN, f32::INFINITY] {
        assert_eq!(lib.select(w), Err(Error::BadWindSpeed));
    }
}

#[test]
fn direction_index_is_eq19_on_the_periodic_axis() {
    let (bytes, _) = library();
    let lib = PolicyLibrary::open(&bytes).unwrap();
    let q = TAU as f32 / 4.0;
    // Nearest point, half up, wrapping.
    for (z, j) in [
        (0.0, 0),
        (0.49 * q, 0),
        (0.51 * q, 1),
        (1.0 * q, 1),
        (3.6 * q, 0),
        (-0.6 * q, 3),
        (9.0 * q, 1),
    ] {
        assert_eq!(lib.direction_index(1, z).unwrap(), j, "zeta6 {z}");
    }
    // The windless member has one direction: every ζ6 is its slice 0.
    assert_eq!(lib.direction_index(0, 2.0).unwrap(), 0);
    assert_eq!(lib.direction_index(0, f32::NAN), Err(Error::NonFiniteState));
    assert_eq!(lib.direction_index(3, 0.0), Err(Error::IndexOutOfRange));
    assert_eq!(lib.slice(1, 4).err(), Some(Error::IndexOutOfRange));
}

#[test]
fn lookups_in_wind_answer_what_each_slice_holds() {
    let (bytes, slices) = library();
    let lib = PolicyLibrary::open(&bytes).unwrap();
    let mut rng = Mix(5);
    let q = TAU / 4.0;
    for _ in 0..400 {
        let w = (rng.unit() * 9.0) as f32;
        let z6 = ((rng.unit() * 3.0 - 1.0) * TAU) as f32;
        let z: [f32; 5] = [
            (rng.unit() * 48.0 - 24.0) as f32,
            (rng.unit() * 36.0 - 18.0) as f32,
            (rng.unit() * 2.0 * TAU - TAU) as f32,
            (rng.unit() * 0.8 - 0.4) as f32,
            (rng.unit() * 12.0) as f32,
        ];
        let m = lib.select(w).unwrap();
        // The slice by an independent rule: the nearest speed, then round(ζ6 / step) mod n.
        let want_m = [0.0f64, 3.0, 6.0]
            .iter()
            .enumerate()
            .min_by(|a, b| {
                ((w as f64) - a.1)
                    .abs()
                    .partial_cmp(&((w as f64) - b.1).abs())
                    .unwrap()
            })
            .unwrap()
            .0;
        assert_eq!(m, want_m);
        let n6 = slices[m].len() as f64;
        let j = if n6 == 1.0 {
            0
        } else {
            ((z6 as f64 / q + 0.5).floor().rem_euclid(n6)) as usize
        };
        let own = PolicyFile::open(&slices[m][j]).unwrap();
        for slot in 0..2 {
            let got = lib
                .lookup(slot, w, [z[0], z[1], z[2], z[3], z[4], z6])
                .unwrap();
            assert_eq!(got, own.lookup(slot, z).unwrap());
            assert!(matches!(got, Action::Command(_)));
        }
        let (gm, gj, f) = lib.select_slice(w, z6).unwrap();
        assert_eq!((gm, gj as usize), (m, j));
        assert_eq!(f.bytes(), slices[m][j].as_slice());
        assert_eq!(f.config_digest(), [m as u8 + 1; 32]);
        let flat = f.flat_index(f.quantize(z).unwrap()).unwrap();
        assert_eq!(f.value(0, flat).unwrap(), own.value(0, flat).unwrap());
    }
    assert_eq!(
        lib.lookup(0, 1.0, [0.0, 0.0, 0.0, 0.0, 0.0, f32::NAN]),
        Err(Error::NonFiniteState)
    );
    assert_eq!(
        lib.lookup(2, 1.0, [0.0; 6]).err(),
        Some(Error::StageOutOfRange)
    );
}

/// Offsets of the library layout for surgery.
const MEMBERS_AT: usize = 32;
const MEMBER: usize = 40;

#[test]
fn damaged_libraries_are_refused_with_the_named_error() {
    let (good, _) = library();
    let slices_at = MEMBERS_AT + 3 * MEMBER;
    let case = |edit: &dyn Fn(&mut Vec<u8>), want: Error| {
        let mut b = good.clone();
        edit(&mut b);
        fix_crc(&mut b);
        assert_eq!(PolicyLibrary::open(&b).err(), Some(want));
    };
    case(&|b| b[0] = 0, Error::BadMagic);
    case(&|b| put_u16(b, 8, 2), Error::UnsupportedVersion);
    case(&|b| put_u16(b, 10, 40), Error::BadHeader);
    case(&|b| put_u32(b, 12, 1), Error::UnknownFlags);
    case(&|b| put_u32(b, 24, 1), Error::BadHeader);
    case(&|b| put_u16(b, 20, 0), Error::BadLibrary);
    case(&|b| put_u16(b, 22, 2), Error::BadLibrary);
    // Speeds: not increasing, negative, NaN.
    case(
        &|b| b[MEMBERS_AT + MEMBER..MEMBERS_AT + MEMBER + 4].copy_from_slice(&0f32.to_le_bytes()),
        Error::BadLibrary,
    );
    case(
        &|b| b[MEMBERS_AT..MEMBERS_AT + 4].copy_from_slice(&(-1f32).to_le_bytes()),
        Error::BadLibrary,
    );
    case(
        &|b| b[MEMBERS_AT..MEMBERS_AT + 4].copy_from_slice(&f32::NAN.to_le_bytes()),
        Error::BadLibrary,
    );
    // The slice chain, the direction axis (not periodic; count that breaks the chain).
    case(
        &|b| put_u32(b, MEMBERS_AT + MEMBER + 4, 2),
        Error::BadLibrary,
    );
    case(&|b| put_u32(b, MEMBERS_AT + MEMBER + 12, 0), Error::BadAxis);
    case(
        &|b| put_u32(b, MEMBERS_AT + MEMBER + 8, 5),
        Error::BadLibrary,
    );
    case(
        &|b| put_u32(b, MEMBERS_AT + MEMBER + 32, 1),
        Error::BadLibrary,
    );
    // Slice records: misaligned, past the data area, a length that is not the slice's size.
    case(
        &|b| {
            let v = common::get_u32(b, slices_at) + 1;
            put_u32(b, slices_at, v)
        },
        Error::OffsetOutOfRange,
    );
    case(
        &|b| put_u32(b, slices_at + 4, u32::MAX / 2),
        Error::OffsetOutOfRange,
    );
    case(
        &|b| {
            let v = common::get_u32(b, slices_at + 4) - 4;
            put_u32(b, slices_at + 4, v)
        },
        Error::Truncated,
    );
    // A slice's own damage surfaces as its own error (its CRC first).
    let s1 = common::get_u32(&good, slices_at + 8) as usize;
    case(&|b| b[s1 + 200] ^= 1, Error::Checksum);
    // Slices that disagree: another slice's command table.
    case(
        &|b| {
            let cmd = s1 + 152;
            b[cmd..cmd + 4].copy_from_slice(&0.5f32.to_le_bytes());
            fix_crc(&mut b[s1..]);
        },
        Error::LibraryMismatch,
    );
    // Every single-bit flip of the library is caught (the CRC-32 covers every byte).
    let mut rng = Mix(11);
    for _ in 0..300 {
        let mut b = good.clone();
        let i = rng.below(b.len() as u64) as usize;
        b[i] ^= 1 << rng.below(8);
        assert!(PolicyLibrary::open(&b).is_err(), "flip at {i}");
    }
    // Truncation.
    for n in [0, 7, 31, good.len() - 1] {
        assert!(PolicyLibrary::open(&good[..n]).is_err());
    }
    // A policy file is not a library, and a library is not a policy file.
    assert_eq!(
        PolicyLibrary::open(common::STOCHASTIC).err(),
        Some(Error::BadMagic)
    );
    assert_eq!(PolicyFile::open(&good).err(), Some(Error::BadMagic));
}

#[test]
fn the_encoder_refuses_inconsistent_members_naming_them() {
    let a = slice_file(1, 1);
    let other_axes = {
        let actions = table(2);
        let mut ax = axes();
        ax[0].step = 5.0;
        encode(&EncodeInput {
            axes: ax,
            commands: &COMMANDS,
            stages: &[
                EncodeStage::pure(0, &actions),
                EncodeStage::pure(3, &actions),
            ],
            options: EncodeOptions::default(),
        })
        .unwrap()
    };
    let m = |speed: f32, n: u32, slices: &'static [&'static [u8]]| LibraryMember {
        speed,
        directions: directions(n),
        slices,
    };
    let leak =
        |v: Vec<&'static [u8]>| -> &'static [&'static [u8]] { Box::leak(v.into_boxed_slice()) };
    let a_static: &'static [u8] = Box::leak(a.clone().into_boxed_slice());
    let o_static: &'static [u8] = Box::leak(other_axes.into_boxed_slice());
    let msg = |r: Result<Vec<u8>, EncodeError>| r.unwrap_err().to_string();
    assert!(msg(encode_library(&[], [0; 32])).starts_with("members = 0 members"));
    let s1 = leak(vec![a_static]);
    assert!(
        msg(encode_library(&[m(3.0, 1, s1), m(3.0, 1, s1)], [0; 32]))
            .starts_with("members[1].speed = 3 m/s")
    );
    assert!(msg(encode_library(&[m(-1.0, 1, s1)], [0; 32])).starts_with("members[0].speed = -1"));
    assert!(msg(encode_library(&[m(0.0, 2, s1)], [0; 32]))
        .starts_with("members[0].directions = 2 points"));
    let mut not_periodic = m(0.0, 1, s1);
    not_periodic.directions.periodic = false;
    assert!(msg(encode_library(&[not_periodic], [0; 32])).contains("periodic: false"));
    let mixed_axes = leak(vec![a_static, o_static]);
    let e = msg(encode_library(&[m(2.0, 2, mixed_axes)], [0; 32]));
    assert!(
        e.starts_with("members[0].slices[1]: wind-library slices disagree"),
        "{e}"
    );
    let broken = leak(vec![&a_static[..a_static.len() - 1]]);
    let e = msg(encode_library(&[m(0.0, 1, broken)], [0; 32]));
    assert!(e.starts_with("members[0].slices[0]: file truncated"), "{e}");
    let game: &'static [u8] = common::GAME;
    let e = msg(encode_library(&[m(0.0, 1, leak(vec![game]))], [0; 32]));
    assert!(e.contains("slices disagree") || e.contains("game"), "{e}");
}

#[test]
fn mutated_libraries_never_panic_and_lookups_stay_checked() {
    // Byte surgery under a recomputed CRC reaches every structural check; whatever opens must
    // answer lookups or return errors, never panic.
    let (good, _) = library();
    let mut rng = Mix(2027);
    let mut opened = 0;
    for _ in 0..3000 {
        let mut b = good.clone();
        for _ in 0..1 + rng.below(4) {
            let i = rng.below(b.len() as u64) as usize;
            b[i] = rng.below(256) as u8;
        }
        // The library's CRC is recomputed, so its structural checks and the slices' own checks
        // (their CRCs first) are what refuse the damage.
        fix_crc(&mut b);
        if let Ok(lib) = PolicyLibrary::open(&b) {
            opened += 1;
            let _ = lib.validate();
            for _ in 0..8 {
                let w = (rng.unit() * 12.0 - 1.0) as f32;
                let z = [
                    (rng.unit() * 60.0 - 30.0) as f32,
                    (rng.unit() * 60.0 - 30.0) as f32,
                    (rng.unit() * 20.0 - 10.0) as f32,
                    (rng.unit() - 0.5) as f32,
                    (rng.unit() * 20.0 - 5.0) as f32,
                    (rng.unit() * 20.0 - 10.0) as f32,
                ];
                let _ = lib.lookup(rng.below(3) as usize, w, z);
                let _ = lib.select_slice(w, z[5]);
                let _ = lib.member(rng.below(5) as usize);
            }
        }
    }
    // A damaged slice fails its own CRC; damage to the padding between slices or to the digest
    // leaves the library openable, so some cases open and exercise the lookups.
    assert!(opened > 0);
}
