//! [`PolicyFile::validate`]: one decode of every body, with the checks `open` leaves to it
//! (FORMAT.md, "What a reader validates": segment lengths, padding, every code, the mixed
//! table matching the mixed symbols exactly), in the order stated there.

use super::{PolicyFile, StageRec};
use crate::bits::BitReader;
use crate::bytes::{at, u16_at, u32_at};
use crate::decode::{segment_visit, RunSink};
use crate::Error;

/// The sink of [`PolicyFile::validate`]: the states of the mixed runs must be exactly the
/// stage's mixed table. Rows are visited in flat order, so one cursor walks the table: an entry
/// it steps over (a state whose symbol is a command) or leaves at the end is invalid.
struct MixedCheck<'f, 'a> {
    file: &'f PolicyFile<'a>,
    table: usize,
    n_mixed: usize,
    mixed_symbol: u32,
    cursor: usize,
    row_flat: u64,
}

impl RunSink for MixedCheck<'_, '_> {
    fn row(&mut self, first_flat: u64) {
        self.row_flat = first_flat;
    }

    fn run(&mut self, a: u32, e: u32, s: u32) -> Result<(), Error> {
        if s != self.mixed_symbol {
            return Ok(());
        }
        for col in a..e {
            let flat = self.row_flat + col as u64;
            if self.cursor >= self.n_mixed {
                return Err(Error::MixedMissing);
            }
            let m = u32_at(self.file.data, at(self.table, self.cursor, 4)?)? as u64;
            if m > flat {
                return Err(Error::MixedMissing);
            }
            if m < flat {
                // An entry at a state whose symbol is a command (FORMAT.md: invalid).
                return Err(Error::BadMixedTable);
            }
            self.cursor += 1;
        }
        Ok(())
    }
}

impl PolicyFile<'_> {
    /// Decodes every segment of every block of every stage once and checks what `open` does
    /// not: each segment's stored bit length equals the bits its rows take, the last segment
    /// leaves fewer than 8 bits of zero padding in its block, every symbol and run decodes,
    /// and the states whose symbol is "mixed" are exactly the stage's mixed-table entries
    /// ([`Error::MixedMissing`] for a mixed state without a row, [`Error::BadMixedTable`] for
    /// a row at a state whose symbol is a command).
    ///
    /// After `validate` returns `Ok`, no lookup ([`PolicyFile::lookup`] of a finite ζ,
    /// [`PolicyFile::lookup_flat`] of a flat index below [`PolicyFile::n_states`],
    /// [`PolicyFile::value`]) at a slot below [`PolicyFile::n_stages`] returns an error: a lookup
    /// reads a prefix of what validation read. Cost: one decode of the whole policy (about the
    /// time of N / n1 row decodes), no allocation.
    pub fn validate(&self) -> Result<(), Error> {
        for slot in 0..self.n_stages as usize {
            let st = self.stage_rec(slot)?;
            self.validate_body(&st)?;
        }
        Ok(())
    }

    fn validate_body(&self, st: &StageRec) -> Result<(), Error> {
        let [n1, n2, ..] = self.counts;
        let d = self.data;
        let code = self.code();
        let r = self.rows_per_checkpoint;
        let per_block = self.checkpoints_per_block.saturating_sub(1) as usize;
        let mut sink = MixedCheck {
            file: self,
            table: st.mixed,
            n_mixed: st.n_mixed as usize,
            mixed_symbol: self.n_commands,
            cursor: 0,
            row_flat: 0,
        };
        for block in 0..self.n_blocks as usize {
            let b0 = u32_at(d, at(st.block_index, block, 4)?)? as usize;
            let b1 = u32_at(d, at(st.block_index, block + 1, 4)?)? as usize;
            let bytes = d
                .get(st.body.saturating_add(b0)..st.body.saturating_add(b1))
                .ok_or(Error::Corrupt)?;
            let mut start = 0usize;
            for seg in 0..=per_block {
                let row0 = (seg as u32).saturating_mul(r);
                let rows = r.min(n2.saturating_sub(row0));
                if rows == 0 {
                    return Err(Error::BadCheckpoints);
                }
                let first_row = (block as u64) * n2 as u64 + row0 as u64;
                let mut rd = BitReader::new(bytes, start);
                segment_visit(&mut rd, &code, rows, first_row * n1 as u64, &mut sink)?;
                let end = rd.pos();
                let total = bytes.len().saturating_mul(8);
                if seg < per_block {
                    let i = at(block * per_block, seg, 1)?;
                    let len = u16_at(d, at(st.checkpoints, i, 2)?)? as usize;
                    if end != start + len {
                        return Err(Error::BadCheckpoints);
                    }
                    start = end;
                } else {
                    let pad = total.saturating_sub(end);
                    if end > total || pad >= 8 || rd.bits(pad as u32)? != 0 {
                        return Err(Error::Corrupt);
                    }
                }
            }
        }
        if sink.cursor != sink.n_mixed {
            // Entries past the last mixed state: states whose symbol is a command.
            return Err(Error::BadMixedTable);
        }
        Ok(())
    }
}

#[cfg(test)]
mod validate_tests {
    use super::PolicyFile;
    use crate::{crc32, Error};

    const FIXTURES: [&[u8]; 3] = [
        include_bytes!("../../tests/fixtures/tiny.bin"),
        include_bytes!("../../tests/fixtures/stochastic.bin"),
        include_bytes!("../../tests/fixtures/game.bin"),
    ];

    fn with_crc(mut b: Vec<u8>) -> Vec<u8> {
        let n = b.len() - 4;
        let c = crc32(&b[..n]);
        b[n..].copy_from_slice(&c.to_le_bytes());
        b
    }

    /// Whether every grid state of every stage answers.
    fn all_lookups_answer(f: &PolicyFile<'_>) -> bool {
        (0..f.n_stages()).all(|slot| {
            (0..f.n_states()).all(|s| f.lookup_flat(slot, s).is_ok() && f.value(slot, s).is_ok())
        })
    }

    #[test]
    fn committed_fixtures_validate() {
        for bytes in FIXTURES {
            let f = PolicyFile::open(bytes).unwrap();
            assert_eq!(f.validate(), Ok(()));
        }
    }

    /// Damaged files (bit flips after the stage table, CRC recomputed): each either fails
    /// `open`, fails `validate`, or answers every grid state of every stage.
    #[test]
    fn validated_files_never_fail_a_lookup() {
        let mut rejected_by_validate = 0;
        let mut lookups_failed = 0;
        for (which, bytes) in FIXTURES.iter().enumerate() {
            let f = PolicyFile::open(bytes).unwrap();
            let lo = 152 + 4 * f.n_commands() + 32 * f.n_stages();
            let hi = bytes.len() - 4;
            // tiny.bin: every bit; the larger ones: a spread of bits.
            let stride = if which == 0 {
                1
            } else {
                ((hi - lo) * 8 / 24).max(1)
            };
            for bit in (lo * 8..hi * 8).step_by(stride) {
                let mut b = bytes.to_vec();
                b[bit / 8] ^= 1 << (bit % 8);
                let b = with_crc(b);
                let Ok(f) = PolicyFile::open(&b) else {
                    continue;
                };
                let answers = all_lookups_answer(&f);
                if !answers {
                    lookups_failed += 1;
                }
                match f.validate() {
                    Ok(()) => assert!(
                        answers,
                        "fixture {which}, bit {bit}: validated, a lookup fails"
                    ),
                    Err(_) => rejected_by_validate += 1,
                }
            }
        }
        assert!(lookups_failed > 0, "no damaged file failed a lookup");
        assert!(rejected_by_validate >= lookups_failed);
    }

    #[test]
    fn validate_checks_mixed_states_and_padding() {
        // tiny.bin: state 26 is mixed; renaming its mixed-table entry 27 (still increasing)
        // opens but leaves state 26 without a distribution.
        let tiny = FIXTURES[0];
        let mut b = tiny.to_vec();
        b[0xe0] = 27;
        let b = with_crc(b);
        let f = PolicyFile::open(&b).unwrap();
        assert_eq!(f.lookup_flat(0, 26), Err(Error::MixedMissing));
        assert_eq!(f.validate(), Err(Error::MixedMissing));
        // A non-zero padding bit of block 0 (bits 17–23).
        let mut b = tiny.to_vec();
        b[0xd6] |= 0x80;
        let f_bytes = with_crc(b);
        let f = PolicyFile::open(&f_bytes).unwrap();
        assert!(all_lookups_answer(&f));
        assert_eq!(f.validate(), Err(Error::Corrupt));
        // A checkpoint length that disagrees with the rows (14 -> 13 bits).
        let mut b = tiny.to_vec();
        b[0xd0] = 13;
        let b = with_crc(b);
        if let Ok(f) = PolicyFile::open(&b) {
            assert!(f.validate().is_err());
        }
    }
}
