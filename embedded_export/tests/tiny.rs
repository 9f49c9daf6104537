//! The worked example of FORMAT.md: the committed `tiny.bin` decodes to the table printed
//! there, and the hex dump in FORMAT.md is exactly the file.

mod common;

use common::TINY;
use uavtrack_policy::{Action, Error, PolicyFile, FLAG_MIXED, FLAG_VALUES, PROB_ONE};

const M: u8 = u8::MAX;

#[rustfmt::skip]
const TABLE: [u8; 36] = [
    0, 0, 0, 1, 1, 2,
    0, 0, 0, 1, 1, 2,
    2, 2, 2, 2, 2, 2,
    1, 1, 1, M, 2, 2,
    1, 1, M, 2, 2, 2,
    0, 0, 0, 0, 0, 0,
];

#[test]
fn decodes_to_the_documented_table() {
    let f = PolicyFile::open(TINY).unwrap();
    assert_eq!(f.counts(), [6, 3, 2, 1, 1]);
    assert_eq!(f.flags(), FLAG_MIXED | FLAG_VALUES);
    assert_eq!((f.checkpoint_rows(), f.length_k(), f.n_stages()), (2, 0, 1));
    assert!(f.axes()[2].periodic && !f.axes()[0].periodic);
    assert_eq!(f.axes()[0].value(5), 10.0);
    let deg = |i: usize| f.command_rad(i).map(|r| (r as f64).to_degrees().round());
    assert_eq!(
        (deg(0), deg(1), deg(2), deg(3)),
        (Some(-15.0), Some(0.0), Some(15.0), None)
    );
    for (s, &want) in TABLE.iter().enumerate() {
        let got = f.lookup_flat(0, s as u32).unwrap();
        match got {
            Action::Command(c) => assert_eq!(c, want, "state {s}"),
            Action::Mixed(d) => {
                assert_eq!(want, M, "state {s}");
                let units = d.units();
                assert_eq!(units.iter().map(|&u| u as u32).sum::<u32>(), PROB_ONE);
                let expect: &[u16] = if s == 21 {
                    &[16384, 8192, 8192]
                } else {
                    &[3277, 6554, 22937]
                };
                assert_eq!(units, expect);
            }
        }
        let v = f.value(0, s as u32).unwrap().unwrap();
        let scale = f.stage(0).unwrap().value_scale;
        assert!(
            (v - 2.5 * s as f32).abs() <= scale / 2.0 + 1e-5,
            "value {s}: {v}"
        );
    }
    // The closing example of FORMAT.md.
    let zeta = [-2.0, 0.0, std::f32::consts::PI, 0.0, 0.0];
    assert_eq!(f.quantize(zeta).unwrap(), [2, 1, 1, 0, 0]);
    assert!(matches!(f.lookup(0, zeta).unwrap(), Action::Mixed(_)));
    assert!((f.value_at(0, zeta).unwrap().unwrap() - 65.0).abs() < 1e-3);
    // Out of range.
    assert_eq!(f.lookup_flat(0, 36), Err(Error::IndexOutOfRange));
    assert_eq!(f.lookup_flat(1, 0), Err(Error::StageOutOfRange));
    assert_eq!(
        f.lookup_index(0, [6, 0, 0, 0, 0]),
        Err(Error::IndexOutOfRange)
    );
    assert_eq!(f.stage(1), Err(Error::StageOutOfRange));
    assert_eq!(f.find_stage(0), Some(0));
}

#[test]
fn format_md_dump_is_the_file() {
    let doc = include_str!("../FORMAT.md");
    let start = doc
        .find("<!-- tiny.bin dump begins -->")
        .expect("dump start marker");
    let end = doc
        .find("<!-- tiny.bin dump ends -->")
        .expect("dump end marker");
    let mut bytes = Vec::new();
    for line in doc[start..end].lines() {
        let Some((off, rest)) = line.split_once(": ") else {
            continue;
        };
        let Ok(off) = usize::from_str_radix(off, 16) else {
            continue;
        };
        assert_eq!(
            off,
            bytes.len(),
            "FORMAT.md dump: offset {off:04x} out of sequence"
        );
        let hex = rest.split(" | ").next().unwrap();
        for pair in hex.split_whitespace() {
            bytes.push(u8::from_str_radix(pair, 16).expect("hex byte"));
        }
    }
    assert_eq!(
        bytes, TINY,
        "FORMAT.md's dump differs from tests/fixtures/tiny.bin"
    );
}
