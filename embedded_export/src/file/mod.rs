//! [`PolicyFile`]: an opened policy file, its fields and allocation-free lookups. Opening
//! (the header and stage-table checks of FORMAT.md's "What a reader validates") is in
//! [`open`](self::open), the decoding of the bodies' rows in [`crate::decode`] (the mirror of
//! the encoder's `encode/codec.rs`), and the one-time decode of every body in
//! [`validate`](self::validate).

pub(crate) mod open;
mod validate;

use crate::bits::BitReader;
use crate::bytes::{at, f32_at, u16_at, u32_at};
use crate::decode::{segment_symbol, Code};
use crate::format::{self, stage};
use crate::types::{Action, Axis, Distribution, Quantizer, StageInfo};
use crate::Error;

/// An opened policy file: a validated view over the bytes (nothing is copied or allocated).
///
/// `open` checks the magic, version, sizes, the checksum, every axis and command, and every
/// section offset and length of every stage against the file; lookups then decode at most R
/// rows (the checkpoint spacing) of one block and stay bounds-checked.
#[derive(Debug, Clone, Copy)]
pub struct PolicyFile<'a> {
    data: &'a [u8],
    flags: u32,
    axes: [Axis; 5],
    quant: [Quantizer; 5],
    counts: [u32; 5],
    n_states: u32,
    n_commands: u32,
    n_symbols: u32,
    rows_per_checkpoint: u32,
    length_k: u32,
    n_stages: u32,
    checkpoints_per_block: u32,
    n_blocks: u32,
    stages_at: usize,
    data_start: usize,
    data_end: usize,
}

/// A stage record as stored.
#[derive(Debug, Clone, Copy)]
struct StageRec {
    number: u32,
    n_mixed: u32,
    block_index: usize,
    checkpoints: usize,
    body: usize,
    mixed: usize,
    values: usize,
}

impl<'a> PolicyFile<'a> {
    fn stage_rec(&self, slot: usize) -> Result<StageRec, Error> {
        if slot >= self.n_stages as usize {
            return Err(Error::StageOutOfRange);
        }
        let b = at(self.stages_at, slot, format::STAGE_RECORD_SIZE)?;
        let d = self.data;
        Ok(StageRec {
            number: u32_at(d, b + stage::NUMBER)?,
            n_mixed: u32_at(d, b + stage::N_MIXED)?,
            block_index: u32_at(d, b + stage::BLOCK_INDEX)? as usize,
            checkpoints: u32_at(d, b + stage::CHECKPOINTS)? as usize,
            body: u32_at(d, b + stage::BODY)? as usize,
            mixed: u32_at(d, b + stage::MIXED)? as usize,
            values: u32_at(d, b + stage::VALUES)? as usize,
        })
    }

    // -- what the file holds -------------------------------------------------------------

    /// The format version (always [`crate::VERSION`] for an opened file).
    pub fn version(&self) -> u16 {
        format::VERSION
    }

    /// The header flags ([`crate::FLAG_MIXED`], [`crate::FLAG_VALUES`]).
    pub fn flags(&self) -> u32 {
        self.flags
    }

    /// Whether lookups can return [`Action::Mixed`] (a game policy with mixed states).
    pub fn has_mixed(&self) -> bool {
        self.flags & format::FLAG_MIXED != 0
    }

    /// The file's bytes (exactly the header's file size).
    pub fn bytes(&self) -> &'a [u8] {
        self.data
    }

    /// The file size in bytes.
    pub fn file_size(&self) -> usize {
        self.data.len()
    }

    /// The config digest of the trailer: the SHA-256 of the canonical JSON of the configuration
    /// the policy was solved from (`uavtrack.Config.digest()`, the npz's `config_digest`), or
    /// all zeros when the writer recorded none. Covered by the CRC-32 like every other byte.
    pub fn config_digest(&self) -> [u8; format::DIGEST_SIZE] {
        open::trailer_digest(self.data, self.data_end)
    }

    /// Whether the writer recorded a config digest (not all zeros).
    pub fn has_config_digest(&self) -> bool {
        self.config_digest() != [0u8; format::DIGEST_SIZE]
    }

    /// The five grid axes (ζ1 … ζ5).
    pub fn axes(&self) -> [Axis; 5] {
        self.axes
    }

    /// The axis counts (n1 … n5).
    pub fn counts(&self) -> [u32; 5] {
        self.counts
    }

    /// Number of states per stage.
    pub fn n_states(&self) -> u32 {
        self.n_states
    }

    /// |C|.
    pub fn n_commands(&self) -> usize {
        self.n_commands as usize
    }

    /// Roll command `i` of C in radians, or `None` past |C|.
    pub fn command_rad(&self, i: usize) -> Option<f32> {
        if i >= self.n_commands as usize {
            return None;
        }
        at(format::COMMANDS_AT, i, format::COMMAND_SIZE)
            .and_then(|o| f32_at(self.data, o))
            .ok()
    }

    /// Number of stored stages (stage slots 0..n_stages).
    pub fn n_stages(&self) -> usize {
        self.n_stages as usize
    }

    /// What the stage table says about stage slot `slot`.
    pub fn stage(&self, slot: usize) -> Result<StageInfo, Error> {
        let st = self.stage_rec(slot)?;
        let (value_offset, value_scale) = if st.values != 0 {
            (
                f32_at(self.data, st.values)?,
                f32_at(self.data, st.values + 4)?,
            )
        } else {
            (0.0, 0.0)
        };
        Ok(StageInfo {
            number: st.number,
            n_mixed: st.n_mixed,
            has_values: st.values != 0,
            value_offset,
            value_scale,
        })
    }

    /// The slot of stage number `number`, if stored.
    pub fn find_stage(&self, number: u32) -> Option<usize> {
        (0..self.n_stages as usize).find(|&s| self.stage_rec(s).is_ok_and(|r| r.number == number))
    }

    /// The checkpoint spacing R: a lookup decodes at most R rows.
    pub fn checkpoint_rows(&self) -> u32 {
        self.rows_per_checkpoint
    }

    /// The Exp-Golomb parameter k of the run lengths.
    pub fn length_k(&self) -> u32 {
        self.length_k
    }

    // -- indices ---------------------------------------------------------------------------

    /// Eq. (19) in f32: the grid multi-index of ζ = (m, m, rad, rad, m/s). Positions, roll and
    /// speed clamp to the grid, the heading wraps; NaN or infinite coordinates are an error.
    pub fn quantize(&self, zeta: [f32; 5]) -> Result<[u32; 5], Error> {
        let mut idx = [0u32; 5];
        for ((slot, q), x) in idx.iter_mut().zip(self.quant.iter()).zip(zeta) {
            *slot = q.quantize(x)?;
        }
        Ok(idx)
    }

    /// The flat index (ζ1 fastest) of a multi-index.
    pub fn flat_index(&self, idx: [u32; 5]) -> Result<u32, Error> {
        let mut flat = 0u32;
        for (&i, &n) in idx.iter().zip(self.counts.iter()).rev() {
            if i >= n {
                return Err(Error::IndexOutOfRange);
            }
            flat = flat * n + i;
        }
        Ok(flat)
    }

    /// The multi-index of a flat index.
    pub fn multi_index(&self, flat: u32) -> Result<[u32; 5], Error> {
        if flat >= self.n_states {
            return Err(Error::IndexOutOfRange);
        }
        let mut idx = [0u32; 5];
        let mut f = flat;
        for (slot, &n) in idx.iter_mut().zip(self.counts.iter()) {
            *slot = f % n;
            f /= n;
        }
        Ok(idx)
    }

    // -- lookups ---------------------------------------------------------------------------

    /// The action of stage slot `slot` at q(ζ).
    pub fn lookup(&self, slot: usize, zeta: [f32; 5]) -> Result<Action, Error> {
        let idx = self.quantize(zeta)?;
        self.lookup_index(slot, idx)
    }

    /// The action of stage slot `slot` at a grid multi-index.
    pub fn lookup_index(&self, slot: usize, idx: [u32; 5]) -> Result<Action, Error> {
        let flat = self.flat_index(idx)?;
        self.lookup_flat(slot, flat)
    }

    /// The action of stage slot `slot` at a flat state index.
    pub fn lookup_flat(&self, slot: usize, flat: u32) -> Result<Action, Error> {
        if flat >= self.n_states {
            return Err(Error::IndexOutOfRange);
        }
        let st = self.stage_rec(slot)?;
        let sym = self.symbol(&st, flat)?;
        if sym < self.n_commands {
            Ok(Action::Command(sym as u8))
        } else {
            self.mixed(&st, flat).map(Action::Mixed)
        }
    }

    /// The quantized value V_k of stage slot `slot` at a flat index, `None` if the stage stores
    /// no values. Error at most scale/2 (plus the f32 rounding of offset + scale·q).
    pub fn value(&self, slot: usize, flat: u32) -> Result<Option<f32>, Error> {
        if flat >= self.n_states {
            return Err(Error::IndexOutOfRange);
        }
        let st = self.stage_rec(slot)?;
        if st.values == 0 {
            return Ok(None);
        }
        let offset = f32_at(self.data, st.values)?;
        let scale = f32_at(self.data, st.values + 4)?;
        let q = u16_at(
            self.data,
            at(st.values + format::VALUES_HEADER_SIZE, flat as usize, 2)?,
        )?;
        Ok(Some(offset + scale * q as f32))
    }

    /// [`PolicyFile::value`] at q(ζ).
    pub fn value_at(&self, slot: usize, zeta: [f32; 5]) -> Result<Option<f32>, Error> {
        let flat = self.flat_index(self.quantize(zeta)?)?;
        self.value(slot, flat)
    }

    fn mixed(&self, st: &StageRec, flat: u32) -> Result<Distribution, Error> {
        let d = self.data;
        let (mut lo, mut hi) = (0usize, st.n_mixed as usize);
        // Binary search: at most 33 rounds.
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            let s = u32_at(d, at(st.mixed, mid, 4)?)?;
            if s == flat {
                let probs = at(st.mixed, st.n_mixed as usize, 4)?;
                let row = at(probs, mid, 2 * self.n_commands as usize)?;
                let mut units = [0u16; format::MAX_COMMANDS];
                for (c, u) in units.iter_mut().take(self.n_commands as usize).enumerate() {
                    *u = u16_at(d, at(row, c, 2)?)?;
                }
                return Ok(Distribution::new(self.n_commands as u8, units));
            }
            if s < flat {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        Err(Error::MixedMissing)
    }

    /// The decoding parameters of the bodies.
    fn code(&self) -> Code {
        let [n1, ..] = self.counts;
        let (tb_t, tb_u) = format::truncated_binary(self.n_symbols.saturating_sub(1));
        Code {
            n1,
            n_symbols: self.n_symbols,
            symbol_bits: format::symbol_bits(self.n_symbols),
            tb_t,
            tb_u,
            k: self.length_k,
        }
    }
    /// The body symbol of a state: decodes at most R rows of its block.
    fn symbol(&self, st: &StageRec, flat: u32) -> Result<u32, Error> {
        let [n1, n2, ..] = self.counts;
        let col = flat % n1;
        let rest = flat / n1;
        let row = rest % n2;
        let block = (rest / n2) as usize;
        let d = self.data;
        let b0 = u32_at(d, at(st.block_index, block, 4)?)? as usize;
        let b1 = u32_at(d, at(st.block_index, block + 1, 4)?)? as usize;
        let bytes = d
            .get(st.body.saturating_add(b0)..st.body.saturating_add(b1))
            .ok_or(Error::Corrupt)?;
        let r = self.rows_per_checkpoint;
        let seg = (row / r) as usize;
        let per_block = self.checkpoints_per_block.saturating_sub(1) as usize;
        let mut start = 0usize;
        for j in 0..seg {
            let i = at(block * per_block, j, 1)?;
            start += u16_at(d, at(st.checkpoints, i, 2)?)? as usize;
        }
        let code = self.code();
        segment_symbol(
            &mut BitReader::new(bytes, start),
            &code,
            row - (seg as u32) * r,
            col,
        )
    }
}
