//! [`PolicyFile`]: validation at open, then allocation-free lookups.

use crate::bits::BitReader;
use crate::bytes::{at, f32_at, f64_at, u16_at, u32_at, u8_at};
use crate::crc::crc32;
use crate::format::{self, axis, header, stage};
use crate::types::{Action, Axis, Distribution, Quantizer, StageInfo};
use crate::Error;

/// "No column": decode a whole row.
const WHOLE_ROW: u32 = u32::MAX;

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

/// The decoding parameters of a file.
#[derive(Debug, Clone, Copy)]
struct Code {
    n1: u32,
    n_symbols: u32,
    symbol_bits: u32,
    tb_t: u32,
    tb_u: u32,
    k: u32,
}

/// The runs of one decoded row, kept while it can serve as the reference of the next row.
#[derive(Debug, Clone, Copy)]
struct Runs {
    n: usize,
    overflow: bool,
    ends: [u16; format::MAX_REF_RUNS],
    syms: [u8; format::MAX_REF_RUNS],
}

impl Runs {
    const EMPTY: Runs = Runs {
        n: 0,
        overflow: false,
        ends: [0; format::MAX_REF_RUNS],
        syms: [0; format::MAX_REF_RUNS],
    };

    #[inline]
    fn clear(&mut self) {
        self.n = 0;
        self.overflow = false;
    }

    #[inline]
    fn push(&mut self, end: u32, sym: u32) {
        match (self.ends.get_mut(self.n), self.syms.get_mut(self.n)) {
            (Some(e), Some(s)) => {
                *e = end as u16;
                *s = sym as u8;
                self.n += 1;
            }
            _ => self.overflow = true,
        }
    }

    #[inline]
    fn end(&self, i: usize) -> Result<u32, Error> {
        self.ends.get(i).map(|&e| e as u32).ok_or(Error::Corrupt)
    }

    #[inline]
    fn sym(&self, i: usize) -> Result<u32, Error> {
        self.syms.get(i).map(|&s| s as u32).ok_or(Error::Corrupt)
    }

    /// The symbol at column `col` of a row held completely.
    #[inline]
    fn symbol_at(&self, col: u32) -> Result<u32, Error> {
        let ends = self.ends.get(..self.n).ok_or(Error::Corrupt)?;
        for (i, &e) in ends.iter().enumerate() {
            if col < e as u32 {
                return self.sym(i);
            }
        }
        Err(Error::Corrupt)
    }
}

/// Receives every run that a row decoder decodes: columns [a, e) hold symbol s. Lookups pass
/// [`NoSink`] (compiled away); [`PolicyFile::validate`] checks the mixed runs.
trait RunSink {
    fn run(&mut self, a: u32, e: u32, s: u32) -> Result<(), Error>;
}

/// The sink of lookups: ignores the runs.
struct NoSink;

impl RunSink for NoSink {
    #[inline(always)]
    fn run(&mut self, _a: u32, _e: u32, _s: u32) -> Result<(), Error> {
        Ok(())
    }
}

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

/// The byte range [off, off + len) if it lies within [lo, hi] and off is a multiple of
/// `align`.
fn section(off: u64, len: u64, lo: usize, hi: usize, align: u64) -> Result<(usize, usize), Error> {
    let end = off.checked_add(len).ok_or(Error::OffsetOutOfRange)?;
    if off < lo as u64 || end > hi as u64 || (align > 1 && !off.is_multiple_of(align)) {
        return Err(Error::OffsetOutOfRange);
    }
    Ok((off as usize, end as usize))
}

impl<'a> PolicyFile<'a> {
    /// Opens and validates a file (see the type's documentation). Bytes past the header's file
    /// size are ignored (a flash region may be larger than the file).
    pub fn open(bytes: &'a [u8]) -> Result<Self, Error> {
        Self::open_impl(bytes, true)
    }

    /// [`PolicyFile::open`] without the CRC-32 check, for a table whose integrity is ensured
    /// otherwise (the structural validation still runs, and lookups stay bounds-checked and
    /// panic-free whatever the bytes).
    pub fn open_without_checksum(bytes: &'a [u8]) -> Result<Self, Error> {
        Self::open_impl(bytes, false)
    }

    fn open_impl(bytes: &'a [u8], check_crc: bool) -> Result<Self, Error> {
        let magic = bytes.get(..format::MAGIC.len()).ok_or(Error::Truncated)?;
        if magic != format::MAGIC {
            return Err(Error::BadMagic);
        }
        if bytes.len() < format::HEADER_SIZE {
            return Err(Error::Truncated);
        }
        if u16_at(bytes, header::VERSION)? != format::VERSION {
            return Err(Error::UnsupportedVersion);
        }
        if u16_at(bytes, header::HEADER_SIZE)? as usize != format::HEADER_SIZE {
            return Err(Error::BadHeader);
        }
        let file_size = u32_at(bytes, header::FILE_SIZE)? as usize;
        if file_size < format::MIN_FILE_SIZE {
            return Err(Error::BadFileSize);
        }
        let data = bytes.get(..file_size).ok_or(Error::Truncated)?;
        let crc_at = file_size - format::CHECKSUM_SIZE;
        // Sections end at or before the trailer (config digest, CRC-32).
        let data_end = file_size - format::TRAILER_SIZE;
        if check_crc {
            let covered = data.get(..crc_at).ok_or(Error::Truncated)?;
            if crc32(covered) != u32_at(data, crc_at)? {
                return Err(Error::Checksum);
            }
        }
        let flags = u32_at(data, header::FLAGS)?;
        if flags & !format::KNOWN_FLAGS != 0 {
            return Err(Error::UnknownFlags);
        }
        if u8_at(data, header::RESERVED0)? != 0 || u16_at(data, header::RESERVED1)? != 0 {
            return Err(Error::BadHeader);
        }

        // Axes.
        let mut axes = [Axis {
            count: 1,
            start: 0.0,
            step: 1.0,
            periodic: false,
        }; 5];
        let mut quant = [Quantizer::EMPTY; 5];
        let mut counts = [1u32; 5];
        let mut n_states: u64 = 1;
        for d in 0..format::N_AXES {
            let base = at(format::AXES_AT, d, format::AXIS_RECORD_SIZE)?;
            let count = u32_at(data, base + axis::COUNT)?;
            let aflags = u32_at(data, base + axis::FLAGS)?;
            let start = f64_at(data, base + axis::START)?;
            let step = f64_at(data, base + axis::STEP)?;
            let periodic = aflags & format::AXIS_PERIODIC != 0;
            let (s32, h32) = (start as f32, step as f32);
            let needs_step = count > 1 || periodic;
            if count == 0
                || aflags & !format::AXIS_PERIODIC != 0
                || !s32.is_finite()
                || !h32.is_finite()
                || (needs_step && h32 <= 0.0)
            {
                return Err(Error::BadAxis);
            }
            let a = Axis {
                count,
                start,
                step,
                periodic,
            };
            if let (Some(slot), Some(q), Some(c)) =
                (axes.get_mut(d), quant.get_mut(d), counts.get_mut(d))
            {
                *slot = a;
                *q = Quantizer {
                    count,
                    start: s32,
                    step: h32,
                    periodic,
                };
                *c = count;
            }
            n_states = n_states.saturating_mul(count as u64);
        }
        let [n1, n2, ..] = counts;
        if n1 > format::MAX_ROW_LEN
            || n_states > u32::MAX as u64
            || n_states != u32_at(data, header::N_STATES)? as u64
        {
            return Err(Error::BadDimensions);
        }
        let n_states = n_states as u32;
        let rows_per_checkpoint = u8_at(data, header::CHECKPOINT_ROWS)? as u32;
        if rows_per_checkpoint == 0 || rows_per_checkpoint > format::max_checkpoint_rows(n1) {
            return Err(Error::BadCheckpointSpacing);
        }
        let length_k = u8_at(data, header::LENGTH_K)? as u32;
        if length_k > format::MAX_LENGTH_K {
            return Err(Error::BadLengthCode);
        }

        // Commands.
        let n_commands = u8_at(data, header::N_COMMANDS)? as u32;
        if n_commands == 0 || n_commands as usize > format::MAX_COMMANDS {
            return Err(Error::BadCommands);
        }
        for i in 0..n_commands as usize {
            if !f32_at(data, at(format::COMMANDS_AT, i, format::COMMAND_SIZE)?)?.is_finite() {
                return Err(Error::BadCommands);
            }
        }
        let n_symbols = n_commands + u32::from(flags & format::FLAG_MIXED != 0);

        // Stage table.
        let n_stages = u16_at(data, header::N_STAGES)? as u32;
        if n_stages == 0 {
            return Err(Error::BadStageTable);
        }
        let stages_at = at(
            format::COMMANDS_AT,
            n_commands as usize,
            format::COMMAND_SIZE,
        )?;
        let data_start = at(stages_at, n_stages as usize, format::STAGE_RECORD_SIZE)?;
        if data_start > data_end {
            return Err(Error::OffsetOutOfRange);
        }
        let n_blocks = n_states / (n1 * n2);
        let f = PolicyFile {
            data,
            flags,
            axes,
            quant,
            counts,
            n_states,
            n_commands,
            n_symbols,
            rows_per_checkpoint,
            length_k,
            n_stages,
            checkpoints_per_block: format::checkpoints_per_block(n2, rows_per_checkpoint),
            n_blocks,
            stages_at,
            data_start,
            data_end,
        };
        // Per stage, in slot order: every check of one stage before the next (FORMAT.md, "What a
        // reader validates", step 5).
        let mut any_values = false;
        let mut last_number = None;
        for slot in 0..n_stages as usize {
            let st = f.validate_stage(slot, last_number)?;
            last_number = Some(st.number);
            any_values |= st.values != 0;
        }
        if any_values != (flags & format::FLAG_VALUES != 0) {
            return Err(Error::UnknownFlags);
        }
        Ok(f)
    }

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

    /// Step 5 of FORMAT.md's "What a reader validates" for one stage, in its order: (a) the
    /// record, (b) the placement of every section, (c) the block index, (d) the checkpoint
    /// index, (e) the mixed table, (f) the values header. `previous` is the stage number of the
    /// slot before (None for slot 0).
    fn validate_stage(&self, slot: usize, previous: Option<u32>) -> Result<StageRec, Error> {
        let st = self.stage_rec(slot)?;
        let d = self.data;
        let b = at(self.stages_at, slot, format::STAGE_RECORD_SIZE)?;

        // (a) The record: reserved field zero, stage numbers strictly increasing.
        if u32_at(d, b + stage::RESERVED)? != 0 || previous.is_some_and(|p| st.number <= p) {
            return Err(Error::BadStageTable);
        }

        // (b) Placement, in this order: block index, body (its length is the block index's
        // last entry), checkpoint index, mixed table (when M > 0), values (when stored).
        let (lo, hi) = (self.data_start, self.data_end);
        let align = format::SECTION_ALIGN as u64;
        let nb = self.n_blocks as u64;
        let nc = self.n_commands as u64;
        section(st.block_index as u64, 4 * (nb + 1), lo, hi, align)?;
        let body_len = u32_at(d, at(st.block_index, self.n_blocks as usize, 4)?)? as u64;
        section(st.body as u64, body_len, lo, hi, 1)?;
        let per_block = self.checkpoints_per_block.saturating_sub(1) as u64;
        section(st.checkpoints as u64, 2 * per_block * nb, lo, hi, align)?;
        let m = st.n_mixed as u64;
        if m > 0 {
            section(st.mixed as u64, 4 * m + 2 * nc * m, lo, hi, align)?;
        }
        if st.values != 0 {
            let len = format::VALUES_HEADER_SIZE as u64 + 2 * self.n_states as u64;
            section(st.values as u64, len, lo, hi, align)?;
        }

        // (c) Block index: entry 0 is 0, entries strictly increase.
        let mut prev = u32_at(d, st.block_index)?;
        if prev != 0 {
            return Err(Error::BadBlockIndex);
        }
        for blk in 1..=self.n_blocks as usize {
            let next = u32_at(d, at(st.block_index, blk, 4)?)?;
            if next <= prev {
                return Err(Error::BadBlockIndex);
            }
            prev = next;
        }

        // (d) Checkpoint index, block by block: each length >= 1 (in order), then their sum
        // below the block's bits.
        let mut prev = 0u32;
        for blk in 0..self.n_blocks as usize {
            let next = u32_at(d, at(st.block_index, blk + 1, 4)?)?;
            let bits = (next.saturating_sub(prev)) as u64 * 8;
            let mut sum = 0u64;
            for j in 0..per_block as usize {
                let i = at(blk * per_block as usize, j, 1)?;
                let len = u16_at(d, at(st.checkpoints, i, 2)?)?;
                if len == 0 {
                    return Err(Error::BadCheckpoints);
                }
                sum += len as u64;
            }
            if sum >= bits {
                return Err(Error::BadCheckpoints);
            }
            prev = next;
        }

        // (e) Mixed table: offset 0 when M = 0; else the MIXED flag, M <= N, then entry by
        // entry the flat index (< N, strictly increasing) and its row's sum.
        if m == 0 {
            if st.mixed != 0 {
                return Err(Error::BadMixedTable);
            }
        } else {
            if self.flags & format::FLAG_MIXED == 0 || m > self.n_states as u64 {
                return Err(Error::BadMixedTable);
            }
            let probs = at(st.mixed, st.n_mixed as usize, 4)?;
            let mut last = 0u32;
            for i in 0..st.n_mixed as usize {
                let s = u32_at(d, at(st.mixed, i, 4)?)?;
                if s >= self.n_states || (i > 0 && s <= last) {
                    return Err(Error::BadMixedTable);
                }
                last = s;
                let row = at(probs, i, 2 * self.n_commands as usize)?;
                let mut sum = 0u32;
                for c in 0..self.n_commands as usize {
                    sum += u16_at(d, at(row, c, 2)?)? as u32;
                }
                if sum != format::PROB_ONE {
                    return Err(Error::BadMixedTable);
                }
            }
        }

        // (f) Values header: finite offset, finite scale >= 0.
        if st.values != 0 {
            let offset = f32_at(d, st.values)?;
            let scale = f32_at(d, st.values + 4)?;
            if !offset.is_finite() || !scale.is_finite() || scale < 0.0 {
                return Err(Error::BadValues);
            }
        }
        Ok(st)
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
        let mut out = [0u8; format::DIGEST_SIZE];
        let at = self.data_end;
        if let Some(src) = self.data.get(at..at.saturating_add(format::DIGEST_SIZE)) {
            out.copy_from_slice(src);
        }
        out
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

    // -- validation of the bodies ----------------------------------------------------------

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

/// The symbol at (row `rows` after the checkpoint, column `col`) of the segment that starts at
/// the reader's position. Decodes rows 0..=rows of the segment.
fn segment_symbol(rd: &mut BitReader<'_>, code: &Code, rows: u32, col: u32) -> Result<u32, Error> {
    let mut bufs = [Runs::EMPTY; 2];
    // bufs[cur] holds the newest coded row; bufs[1 - cur] its reference.
    let mut cur = 0usize;
    let mut last_pos = rd.pos();
    let mut last_predicted = false;
    {
        let [a, _] = &mut bufs;
        let c = if rows == 0 { col } else { WHOLE_ROW };
        if let Some(s) = literal_row(rd, code, a, c, &mut NoSink)? {
            return Ok(s);
        }
    }
    for r in 1..=rows {
        let target = r == rows;
        let c = if target { col } else { WHOLE_ROW };
        if rd.bit()? {
            // REPEAT: the row equals the newest coded row.
            if !target {
                continue;
            }
            let [a, b] = &mut bufs;
            let (newest, reference) = if cur == 0 { (a, &*b) } else { (b, &*a) };
            if !newest.overflow {
                return newest.symbol_at(col);
            }
            // Too many runs to have been kept: decode that row again.
            rd.seek(last_pos);
            let s = if last_predicted {
                predicted_row(rd, code, reference, newest, col, &mut NoSink)?
            } else {
                literal_row(rd, code, newest, col, &mut NoSink)?
            };
            return s.ok_or(Error::Corrupt);
        }
        let predicted = rd.bit()?;
        let pos = rd.pos();
        let [a, b] = &mut bufs;
        let (reference, out) = if cur == 0 { (&*a, b) } else { (&*b, a) };
        let s = if predicted {
            predicted_row(rd, code, reference, out, c, &mut NoSink)?
        } else {
            literal_row(rd, code, out, c, &mut NoSink)?
        };
        if target {
            return s.ok_or(Error::Corrupt);
        }
        cur = 1 - cur;
        last_pos = pos;
        last_predicted = predicted;
    }
    Err(Error::Corrupt)
}

/// Decodes rows 0..`rows` of the segment that starts at the reader's position, whole, giving
/// every run to `sink` (row r of the segment starts at flat index `first_flat` + r·n1); leaves
/// the reader after the segment's last row. The same decoding as [`segment_symbol`], which
/// reads a prefix of what this reads.
fn segment_visit(
    rd: &mut BitReader<'_>,
    code: &Code,
    rows: u32,
    first_flat: u64,
    sink: &mut MixedCheck<'_, '_>,
) -> Result<(), Error> {
    let mut bufs = [Runs::EMPTY; 2];
    let mut cur = 0usize;
    let mut last_pos = rd.pos();
    let mut last_predicted = false;
    sink.row_flat = first_flat;
    {
        let [a, _] = &mut bufs;
        literal_row(rd, code, a, WHOLE_ROW, sink)?;
    }
    for r in 1..rows {
        sink.row_flat = first_flat + r as u64 * code.n1 as u64;
        if rd.bit()? {
            // REPEAT: the newest coded row again, at this row's states.
            let [a, b] = &mut bufs;
            let (newest, reference) = if cur == 0 { (a, &*b) } else { (b, &*a) };
            if !newest.overflow {
                let mut start = 0u32;
                for i in 0..newest.n {
                    let e = newest.end(i)?;
                    sink.run(start, e, newest.sym(i)?)?;
                    start = e;
                }
            } else {
                let pos = rd.pos();
                rd.seek(last_pos);
                if last_predicted {
                    predicted_row(rd, code, reference, newest, WHOLE_ROW, sink)?;
                } else {
                    literal_row(rd, code, newest, WHOLE_ROW, sink)?;
                }
                rd.seek(pos);
            }
            continue;
        }
        let predicted = rd.bit()?;
        let pos = rd.pos();
        let [a, b] = &mut bufs;
        let (reference, out) = if cur == 0 { (&*a, b) } else { (&*b, a) };
        if predicted {
            predicted_row(rd, code, reference, out, WHOLE_ROW, sink)?;
        } else {
            literal_row(rd, code, out, WHOLE_ROW, sink)?;
        }
        cur = 1 - cur;
        last_pos = pos;
        last_predicted = predicted;
    }
    Ok(())
}

/// A LITERAL row: the first symbol as a W-bit field, then per run its length (Exp-Golomb,
/// 0 = to the end of the row) and, unless the row ends, the next symbol's delta code.
/// Returns the symbol at `col` (None when `col` is [`WHOLE_ROW`]); records the runs in `out`.
#[inline]
fn literal_row<S: RunSink>(
    rd: &mut BitReader<'_>,
    code: &Code,
    out: &mut Runs,
    col: u32,
    sink: &mut S,
) -> Result<Option<u32>, Error> {
    out.clear();
    let mut s = rd.bits(code.symbol_bits)?;
    if s >= code.n_symbols {
        return Err(Error::Corrupt);
    }
    let mut a = 0u32;
    for _ in 0..code.n1 {
        let n = rd.exp_golomb(code.k)?;
        let e = if n == 0 {
            code.n1
        } else {
            let e = a + n;
            if e >= code.n1 {
                return Err(Error::Corrupt);
            }
            e
        };
        sink.run(a, e, s)?;
        if col < e {
            return Ok(Some(s));
        }
        out.push(e, s);
        if e == code.n1 {
            return Ok(None);
        }
        s = next_symbol(rd, code, s)?;
        a = e;
    }
    Err(Error::Corrupt)
}

/// The delta code of the symbol after a run of `s`.
#[inline]
fn next_symbol(rd: &mut BitReader<'_>, code: &Code, s: u32) -> Result<u32, Error> {
    if code.n_symbols < 2 {
        return Err(Error::Corrupt);
    }
    let j = rd.truncated_binary(code.tb_t, code.tb_u)?;
    Ok(format::delta_symbol(s, j, code.n_symbols))
}

/// A PREDICTED row (FORMAT.md, "Predicted rows"): run ends relative to the reference row's
/// run ends, symbols relative to the reference row's symbols.
#[inline]
fn predicted_row<S: RunSink>(
    rd: &mut BitReader<'_>,
    code: &Code,
    reference: &Runs,
    out: &mut Runs,
    col: u32,
    sink: &mut S,
) -> Result<Option<u32>, Error> {
    out.clear();
    if reference.overflow || reference.n == 0 {
        return Err(Error::Corrupt);
    }
    let m = reference.n;
    let r0 = reference.sym(0)?;
    let mut s = if rd.bit()? {
        r0
    } else {
        next_symbol(rd, code, r0)?
    };
    let mut i = 0usize;
    let mut a = 0u32;
    for _ in 0..code.n1 {
        let b = reference.end(i)?;
        let (matched, e) = match rd.delta()? {
            Some(delta) => {
                let e = b as i64 + delta as i64;
                if e <= a as i64 || e > code.n1 as i64 {
                    return Err(Error::Corrupt);
                }
                (true, e as u32)
            }
            None => {
                let n = rd.exp_golomb(code.k)?;
                if n == 0 {
                    (false, code.n1)
                } else {
                    let e = a + n;
                    if e >= code.n1 {
                        return Err(Error::Corrupt);
                    }
                    (false, e)
                }
            }
        };
        sink.run(a, e, s)?;
        if col < e {
            return Ok(Some(s));
        }
        out.push(e, s);
        if e == code.n1 {
            return Ok(None);
        }
        if matched && i + 1 < m {
            i += 1;
        }
        while i + 1 < m && reference.end(i)? <= e {
            i += 1;
        }
        let p = reference.sym(i)?;
        s = if p != s && rd.bit()? {
            p
        } else {
            next_symbol(rd, code, s)?
        };
        a = e;
    }
    Err(Error::Corrupt)
}

#[cfg(test)]
mod validate_tests {
    use super::PolicyFile;
    use crate::{crc32, Error};

    const FIXTURES: [&[u8]; 3] = [
        include_bytes!("../tests/fixtures/tiny.bin"),
        include_bytes!("../tests/fixtures/stochastic.bin"),
        include_bytes!("../tests/fixtures/game.bin"),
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
