//! Opening a file: the checks of FORMAT.md's "What a reader validates", steps 1–5, in the
//! order stated there (the first failing check names the error).

use super::{PolicyFile, StageRec};
use crate::bytes::{at, f32_at, f64_at, u16_at, u32_at, u8_at};
use crate::crc::crc32;
use crate::format::{self, axis, header, stage};
use crate::types::{Axis, Quantizer};
use crate::Error;

/// The byte range [off, off + len) if it lies within [lo, hi] and off is a multiple of
/// `align`.
pub(crate) fn section(
    off: u64,
    len: u64,
    lo: usize,
    hi: usize,
    align: u64,
) -> Result<(usize, usize), Error> {
    let end = off.checked_add(len).ok_or(Error::OffsetOutOfRange)?;
    if off < lo as u64 || end > hi as u64 || (align > 1 && !off.is_multiple_of(align)) {
        return Err(Error::OffsetOutOfRange);
    }
    Ok((off as usize, end as usize))
}

/// Step 1 of "What a reader validates", shared by policy files and wind libraries (their
/// headers agree on the offsets of the magic, version, header size and file size): the magic
/// [`Error::BadMagic`], the version [`Error::UnsupportedVersion`], the header size
/// [`Error::BadHeader`], the file size [`Error::BadFileSize`] / [`Error::Truncated`] and the
/// CRC-32 [`Error::Checksum`], in this order. Returns the file's bytes and T, the start of the
/// trailer (digest, CRC-32): sections end at or before it.
pub(crate) fn preamble<'a>(
    bytes: &'a [u8],
    magic: &[u8; 8],
    version: u16,
    header_size: usize,
    min_size: usize,
    check_crc: bool,
) -> Result<(&'a [u8], usize), Error> {
    let got = bytes.get(..magic.len()).ok_or(Error::Truncated)?;
    if got != magic {
        return Err(Error::BadMagic);
    }
    if bytes.len() < header_size {
        return Err(Error::Truncated);
    }
    if u16_at(bytes, header::VERSION)? != version {
        return Err(Error::UnsupportedVersion);
    }
    if u16_at(bytes, header::HEADER_SIZE)? as usize != header_size {
        return Err(Error::BadHeader);
    }
    let file_size = u32_at(bytes, header::FILE_SIZE)? as usize;
    if file_size < min_size {
        return Err(Error::BadFileSize);
    }
    let data = bytes.get(..file_size).ok_or(Error::Truncated)?;
    let crc_at = file_size - format::CHECKSUM_SIZE;
    if check_crc {
        let covered = data.get(..crc_at).ok_or(Error::Truncated)?;
        if crc32(covered) != u32_at(data, crc_at)? {
            return Err(Error::Checksum);
        }
    }
    Ok((data, file_size - format::TRAILER_SIZE))
}

/// The 32-byte digest of the trailer at `at` (T), zeros if out of range (never, once opened).
pub(crate) fn trailer_digest(data: &[u8], at: usize) -> [u8; format::DIGEST_SIZE] {
    let mut out = [0u8; format::DIGEST_SIZE];
    if let Some(src) = data.get(at..at.saturating_add(format::DIGEST_SIZE)) {
        out.copy_from_slice(src);
    }
    out
}

/// One axis record at `base` (FORMAT.md, "Axis table"): count ≥ 1, no unknown flag, start and
/// step finite in f32, step > 0 in f32 when count > 1 or periodic [`Error::BadAxis`]. The
/// library's wind-direction axis uses the same record and rules.
pub(crate) fn read_axis(data: &[u8], base: usize) -> Result<(Axis, Quantizer), Error> {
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
    let q = Quantizer {
        count,
        start: s32,
        step: h32,
        periodic,
    };
    Ok((a, q))
}

impl<'a> PolicyFile<'a> {
    /// Opens and validates a file (see the type's documentation). Bytes past the header's file
    /// size are ignored (a flash region may be larger than the file).
    pub fn open(bytes: &'a [u8]) -> Result<Self, Error> {
        Self::open_impl(bytes, true, true)
    }

    /// [`PolicyFile::open`] without the CRC-32 check, for a table whose integrity is ensured
    /// otherwise (the structural validation still runs, and lookups stay bounds-checked and
    /// panic-free whatever the bytes).
    pub fn open_without_checksum(bytes: &'a [u8]) -> Result<Self, Error> {
        Self::open_impl(bytes, false, true)
    }

    /// A file whose every check of `open` (its CRC-32 included) already passed on these very
    /// bytes: a wind library's slice, which `PolicyLibrary::open` opened in full. Parses the
    /// fixed tables again (O(1) in the grid) and skips the per-stage, per-block checks
    /// (FORMAT.md, "What a reader validates", step 5); lookups stay bounds-checked whatever
    /// the bytes, as for every file.
    pub(crate) fn reopen(bytes: &'a [u8]) -> Result<Self, Error> {
        Self::open_impl(bytes, false, false)
    }

    fn open_impl(bytes: &'a [u8], check_crc: bool, check_stages: bool) -> Result<Self, Error> {
        let (data, data_end) = preamble(
            bytes,
            &format::MAGIC,
            format::VERSION,
            format::HEADER_SIZE,
            format::MIN_FILE_SIZE,
            check_crc,
        )?;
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
            let (a, q) = read_axis(data, at(format::AXES_AT, d, format::AXIS_RECORD_SIZE)?)?;
            if let (Some(slot), Some(qs), Some(c)) =
                (axes.get_mut(d), quant.get_mut(d), counts.get_mut(d))
            {
                *slot = a;
                *qs = q;
                *c = a.count;
            }
            n_states = n_states.saturating_mul(a.count as u64);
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
        if !check_stages {
            return Ok(f);
        }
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
}
