//! FORMAT.md's order of checks ("What a reader validates"), tested on files with two defects:
//! each defect alone gives its own error, and together the file gets the error of the one the
//! spec checks first. `open`'s step 5 (per stage: record, placement, block index, checkpoint
//! index, mixed table, values) on game.bin (two stages, mixed tables, values, R = 4), and
//! `validate`'s order (blocks, then segments, then rows, in order) on tiny.bin.

mod common;

use common::*;
use uavtrack_policy::format::{self, stage};
use uavtrack_policy::{Error, PolicyFile};

/// One defect: a byte edit of a fixture.
type Defect = fn(&mut [u8]);

/// Offset of game.bin's stage record `slot`.
fn rec(slot: usize) -> usize {
    let nc = GAME[24] as usize;
    format::COMMANDS_AT + 4 * nc + 32 * slot
}

fn field(slot: usize, f: usize) -> usize {
    rec(slot) + f
}

// -- defects of game.bin, one per check of open's step 5 ----------------------------------

/// 5.1: slot 1's stage number not above slot 0's.
fn stage_number(v: &mut [u8]) {
    put_u32(v, field(1, stage::NUMBER), 0);
}

/// 5.1: slot 0's reserved field set.
fn stage_reserved(v: &mut [u8]) {
    put_u32(v, field(0, stage::RESERVED), 7);
}

/// 5.2: slot 0's values section misaligned.
fn values_misplaced(v: &mut [u8]) {
    let at = get_u32(v, field(0, stage::VALUES));
    put_u32(v, field(0, stage::VALUES), at + 2);
}

/// 5.2: slot 0's mixed table past the data area.
fn mixed_misplaced(v: &mut [u8]) {
    put_u32(v, field(0, stage::MIXED), 0x7fff_fff0);
}

/// 5.2: slot 1's mixed table past the data area.
fn mixed_misplaced_slot1(v: &mut [u8]) {
    put_u32(v, field(1, stage::MIXED), 0x7fff_fff0);
}

/// 5.3: slot 0's block index entry 0 not 0 (the body's length, entry B, unchanged).
fn block_index_start(v: &mut [u8]) {
    let bi = get_u32(v, field(0, stage::BLOCK_INDEX)) as usize;
    put_u32(v, bi, 1);
}

/// 5.4: slot 0's first checkpoint length 0.
fn checkpoint_zero(v: &mut [u8]) {
    let ck = get_u32(v, field(0, stage::CHECKPOINTS)) as usize;
    put_u16(v, ck, 0);
}

/// 5.5: slot 0's first mixed row no longer sums to 32768.
fn mixed_row_sum(v: &mut [u8]) {
    let m = get_u32(v, field(0, stage::N_MIXED)) as usize;
    let at = get_u32(v, field(0, stage::MIXED)) as usize;
    let row = at + 4 * m;
    let u = u16::from_le_bytes([v[row], v[row + 1]]);
    put_u16(v, row, u ^ 1);
}

/// 5.6: slot 0's value scale negative.
fn values_scale(v: &mut [u8]) {
    let at = get_u32(v, field(0, stage::VALUES)) as usize;
    v[at + 4..at + 8].copy_from_slice(&(-1.0f32).to_le_bytes());
}

/// 5.6 on slot 0: its value offset not finite.
fn values_offset_slot0(v: &mut [u8]) {
    let at = get_u32(v, field(0, stage::VALUES)) as usize;
    v[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
}

fn open_err(base: &[u8], defects: &[Defect]) -> Result<(), Error> {
    let mut v = base.to_vec();
    for d in defects {
        d(&mut v);
    }
    fix_crc(&mut v);
    PolicyFile::open(&v).map(|_| ())
}

/// Each defect alone gives its own error; both together give `first`'s.
fn check_pair(base: &[u8], first: (Defect, Error), second: (Defect, Error)) {
    assert_eq!(open_err(base, &[first.0]), Err(first.1), "first alone");
    assert_eq!(open_err(base, &[second.0]), Err(second.1), "second alone");
    assert_ne!(first.1, second.1, "the pair must tell the orders apart");
    assert_eq!(
        open_err(base, &[first.0, second.0]),
        Err(first.1),
        "{:?} is checked before {:?}",
        first.1,
        second.1
    );
}

#[test]
fn the_fixture_has_what_the_defects_need() {
    let f = PolicyFile::open(GAME).unwrap();
    assert_eq!(f.n_stages(), 2);
    let s0 = f.stage(0).unwrap();
    assert!(s0.n_mixed > 0 && s0.has_values);
    assert!(f.stage(1).unwrap().n_mixed > 0);
    assert!(
        f.checkpoint_rows() < f.counts()[1],
        "P > 1: checkpoint lengths exist"
    );
}

#[test]
fn open_checks_a_stage_record_before_its_sections() {
    use Error::*;
    check_pair(
        GAME,
        (stage_number, BadStageTable),
        (mixed_misplaced_slot1, OffsetOutOfRange),
    );
    check_pair(
        GAME,
        (stage_reserved, BadStageTable),
        (values_misplaced, OffsetOutOfRange),
    );
    check_pair(
        GAME,
        (stage_reserved, BadStageTable),
        (block_index_start, BadBlockIndex),
    );
}

#[test]
fn open_places_every_section_before_reading_any() {
    use Error::*;
    check_pair(
        GAME,
        (values_misplaced, OffsetOutOfRange),
        (block_index_start, BadBlockIndex),
    );
    check_pair(
        GAME,
        (mixed_misplaced, OffsetOutOfRange),
        (checkpoint_zero, BadCheckpoints),
    );
}

#[test]
fn open_checks_block_index_checkpoints_mixed_values_in_that_order() {
    use Error::*;
    check_pair(
        GAME,
        (block_index_start, BadBlockIndex),
        (checkpoint_zero, BadCheckpoints),
    );
    check_pair(
        GAME,
        (checkpoint_zero, BadCheckpoints),
        (mixed_row_sum, BadMixedTable),
    );
    check_pair(
        GAME,
        (mixed_row_sum, BadMixedTable),
        (values_scale, BadValues),
    );
    check_pair(
        GAME,
        (block_index_start, BadBlockIndex),
        (values_scale, BadValues),
    );
}

#[test]
fn open_finishes_a_stage_before_the_next() {
    use Error::*;
    // Slot 0's last check (values) comes before slot 1's first (its record).
    check_pair(
        GAME,
        (values_offset_slot0, BadValues),
        (stage_number, BadStageTable),
    );
    check_pair(
        GAME,
        (values_offset_slot0, BadValues),
        (mixed_misplaced_slot1, OffsetOutOfRange),
    );
    check_pair(
        GAME,
        (checkpoint_zero, BadCheckpoints),
        (mixed_misplaced_slot1, OffsetOutOfRange),
    );
}

// -- validate's order, on tiny.bin (two blocks of 3 rows; R = 2: segments of 2 + 1 rows) ----

/// Block 0, segment 0's stored length 13 instead of 14 bits.
fn tiny_checkpoint_block0(v: &mut [u8]) {
    v[0xd0] = 13;
}

/// Block 1, segment 0's stored length one bit short.
fn tiny_checkpoint_block1(v: &mut [u8]) {
    v[0xd2] -= 1;
}

/// A padding bit of block 0 set.
fn tiny_padding_block0(v: &mut [u8]) {
    v[0xd4 + 2] |= 0x80;
}

/// The mixed-table entry of state 26 (block 1) renamed 27: state 26 has no row.
fn tiny_mixed_block1(v: &mut [u8]) {
    v[0xe0] = 27;
}

fn validate_err(defects: &[Defect]) -> Result<(), Error> {
    let mut v = TINY.to_vec();
    for d in defects {
        d(&mut v);
    }
    fix_crc(&mut v);
    PolicyFile::open(&v)
        .expect("the defects are validate's, not open's")
        .validate()
}

fn check_validate_pair(first: (Defect, Error), second: (Defect, Error)) {
    assert_eq!(validate_err(&[first.0]), Err(first.1), "first alone");
    assert_eq!(validate_err(&[second.0]), Err(second.1), "second alone");
    assert_ne!(first.1, second.1, "the pair must tell the orders apart");
    assert_eq!(validate_err(&[first.0, second.0]), Err(first.1));
}

#[test]
fn validate_goes_block_by_block_and_segment_by_segment() {
    use Error::*;
    // A segment length is compared right after its segment, before the block's padding.
    check_validate_pair(
        (tiny_checkpoint_block0, BadCheckpoints),
        (tiny_padding_block0, Corrupt),
    );
    // Block 0's padding before block 1's segment length and mixed states.
    check_validate_pair(
        (tiny_padding_block0, Corrupt),
        (tiny_checkpoint_block1, BadCheckpoints),
    );
    check_validate_pair(
        (tiny_padding_block0, Corrupt),
        (tiny_mixed_block1, MixedMissing),
    );
}
