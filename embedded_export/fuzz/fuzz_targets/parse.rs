//! Any byte string through `open` (which checks the CRC first) and `open_without_checksum`
//! (which lets the fuzzer reach the structural checks and the body decoder), then lookups over
//! a spread of states, stages and coordinates. Nothing may panic or hang, and a file that passes
//! `validate` fails no lookup of an in-range state at an in-range slot, nor of a finite ζ
//! (FORMAT.md: validate once, then never fail).
#![no_main]

use libfuzzer_sys::fuzz_target;
use uavtrack_policy::{Action, PolicyFile};

fn exercise(f: &PolicyFile<'_>, data: &[u8]) {
    let n = f.n_states();
    let valid = f.validate().is_ok();
    let mut seed = data.len() as u32;
    for slot in 0..=f.n_stages().min(4) {
        let _ = f.stage(slot);
        for j in 0..32u32 {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let flat = match j {
                0 => 0,
                1 => n.saturating_sub(1),
                2 => n,
                _ => seed % n.max(1),
            };
            let answer = f.lookup_flat(slot, flat);
            if let Ok(Action::Mixed(d)) = answer {
                let _ = d.pick(seed as u16);
            }
            let value = f.value(slot, flat);
            let x = (seed as i32) as f32 * 1e-6;
            let at = f.lookup(slot, [x, -x, x * 3.0, x, x * 0.1]);
            if valid && slot < f.n_stages() {
                assert!(at.is_ok(), "validated, lookup(ζ) failed: {at:?}");
                if flat < n {
                    assert!(answer.is_ok() && value.is_ok(), "validated, lookup failed");
                }
            }
        }
    }
    let _ = f.lookup(0, [f32::NAN, 0.0, 0.0, 0.0, 0.0]);
    let huge = f.lookup(0, [f32::MAX, -f32::MAX, f32::MAX, 0.0, f32::MIN_POSITIVE]);
    assert!(!valid || huge.is_ok(), "validated, lookup of a huge finite ζ failed");
    let _ = f.find_stage(u32::MAX);
    for i in 0..16 {
        let _ = f.command_rad(i);
    }
}

fuzz_target!(|data: &[u8]| {
    if let Ok(f) = PolicyFile::open(data) {
        exercise(&f, data);
    }
    if let Ok(f) = PolicyFile::open_without_checksum(data) {
        exercise(&f, data);
    }
});
