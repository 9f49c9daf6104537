//! The constants of the format (FORMAT.md) and the few pure helpers that the encoder
//! (the module `encode`, feature `alloc`) shares with the reader, so that the two cannot drift
//! apart.
//!
//! Every multi-byte integer and float in a file is little-endian. Offsets named `*_OFFSET` or
//! `*_AT` are byte offsets; the field offsets of the fixed records are in the submodules
//! [`header`], [`axis`] and [`stage`].

/// The first 8 bytes of every file: `89 55 41 56 50 4F 4C 1A` ("\x89UAVPOL\x1A").
pub const MAGIC: [u8; 8] = *b"\x89UAVPOL\x1a";
/// The format version this crate reads and the encoder writes (FORMAT.md, "Stability
/// promise"). Version 1 (no config digest, R unbounded by n1) is refused.
pub const VERSION: u16 = 2;

/// Size of the fixed header at offset 0.
pub const HEADER_SIZE: usize = 32;
/// Number of grid axes (ζ1 … ζ5).
pub const N_AXES: usize = 5;
/// Size of one axis record.
pub const AXIS_RECORD_SIZE: usize = 24;
/// Offset of the axis table (five records).
pub const AXES_AT: usize = HEADER_SIZE;
/// Offset of the command table (|C| little-endian f32, radians).
pub const COMMANDS_AT: usize = AXES_AT + N_AXES * AXIS_RECORD_SIZE;
/// Size of one command entry.
pub const COMMAND_SIZE: usize = 4;
/// Size of one stage record. The stage table follows the command table.
pub const STAGE_RECORD_SIZE: usize = 32;
/// Size of the CRC-32 (the last bytes of the file).
pub const CHECKSUM_SIZE: usize = 4;
/// Size of the config digest that precedes the CRC-32: the SHA-256 of the canonical JSON of
/// the configuration the policy was solved from (all zero: not recorded).
pub const DIGEST_SIZE: usize = 32;
/// Size of the trailer: the config digest, then the CRC-32. Sections end at or before
/// F − TRAILER_SIZE.
pub const TRAILER_SIZE: usize = DIGEST_SIZE + CHECKSUM_SIZE;
/// Every section (block index, checkpoint index, mixed table, values) starts at a multiple of
/// this; bodies are byte-aligned. Padding bytes are zero.
pub const SECTION_ALIGN: usize = 4;
/// Size of the values-section header (f32 offset, f32 scale).
pub const VALUES_HEADER_SIZE: usize = 8;
/// The smallest possible file: header, axes, one command, one stage record, a block index of
/// two entries, a one-byte body and the trailer (digest and checksum).
pub const MIN_FILE_SIZE: usize =
    COMMANDS_AT + COMMAND_SIZE + STAGE_RECORD_SIZE + 8 + 1 + TRAILER_SIZE;

/// Header flag: symbol |C| of the bodies means "mixed" (a game policy γ*), and the stages may
/// have mixed tables.
pub const FLAG_MIXED: u32 = 1 << 0;
/// Header flag: at least one stage has a values section.
pub const FLAG_VALUES: u32 = 1 << 1;
/// Every header flag version 1 defines; a file with another bit set is refused.
pub const KNOWN_FLAGS: u32 = FLAG_MIXED | FLAG_VALUES;
/// Axis flag: the axis is periodic (count · step is the period).
pub const AXIS_PERIODIC: u32 = 1 << 0;

/// Largest roll-command set |C|.
pub const MAX_COMMANDS: usize = 15;
/// Largest symbol alphabet: |C| pure commands plus the mixed symbol.
pub const MAX_SYMBOLS: u32 = 16;
/// Largest ζ1 count (row length n1).
pub const MAX_ROW_LEN: u32 = 4096;
/// Largest checkpoint spacing R (rows) whatever n1; the bound that applies is
/// [`max_checkpoint_rows`]`(n1)`.
pub const MAX_CHECKPOINT_ROWS: u32 = 255;
/// Largest Exp-Golomb parameter k of the run-length code.
pub const MAX_LENGTH_K: u32 = 4;
/// A segment (the rows between two checkpoints) is at most this many bits: its length is
/// stored as a u16.
pub const MAX_SEGMENT_BITS: u32 = 65_535;
/// Largest number of runs a row may have to serve as the reference of a PREDICTED row.
pub const MAX_REF_RUNS: usize = 32;
/// Largest |δ| of the PREDICTED-row boundary code before the escape.
pub const MAX_DELTA: u32 = 3;
/// Largest number of stages in a file.
pub const MAX_STAGES: u32 = 65_535;

/// Mixed probabilities are integers in units of 2^-PROB_BITS.
pub const PROB_BITS: u32 = 15;
/// The units of one mixed distribution sum to exactly this (2^15).
pub const PROB_ONE: u32 = 1 << PROB_BITS;
/// Largest quantized value: v ≈ offset + scale · q with q in 0..=VALUE_Q_MAX.
pub const VALUE_Q_MAX: u32 = 65_535;

/// Row modes (FORMAT.md, "Rows"): the bits that start a row that is not a checkpoint row.
/// `1`: the row repeats the previous row.
pub const MODE_REPEAT: u32 = 0b1;
/// `0` then `1` (read order): the row is predicted from the previous row.
pub const MODE_PREDICTED: u32 = 0b10;
/// `0` then `0`: the row is coded literally (as a checkpoint row is).
pub const MODE_LITERAL: u32 = 0b00;

/// Field offsets inside the header.
pub mod header {
    /// `[u8; 8]` [`super::MAGIC`].
    pub const MAGIC: usize = 0;
    /// u16 format version.
    pub const VERSION: usize = 8;
    /// u16 header size ([`super::HEADER_SIZE`]).
    pub const HEADER_SIZE: usize = 10;
    /// u32 flags ([`super::FLAG_MIXED`], [`super::FLAG_VALUES`]).
    pub const FLAGS: usize = 12;
    /// u32 size of the file in bytes, checksum included.
    pub const FILE_SIZE: usize = 16;
    /// u32 number of states per stage (product of the axis counts).
    pub const N_STATES: usize = 20;
    /// u8 |C|.
    pub const N_COMMANDS: usize = 24;
    /// u8 checkpoint spacing R.
    pub const CHECKPOINT_ROWS: usize = 25;
    /// u8 Exp-Golomb parameter k.
    pub const LENGTH_K: usize = 26;
    /// u8, zero.
    pub const RESERVED0: usize = 27;
    /// u16 number of stages.
    pub const N_STAGES: usize = 28;
    /// u16, zero.
    pub const RESERVED1: usize = 30;
}

/// Field offsets inside an axis record.
pub mod axis {
    /// u32 number of grid points.
    pub const COUNT: usize = 0;
    /// u32 axis flags ([`super::AXIS_PERIODIC`]).
    pub const FLAGS: usize = 4;
    /// f64 first grid value.
    pub const START: usize = 8;
    /// f64 spacing.
    pub const STEP: usize = 16;
}

/// Field offsets inside a stage record.
pub mod stage {
    /// u32 stage number k (strictly increasing over the table).
    pub const NUMBER: usize = 0;
    /// u32 number M of mixed states.
    pub const N_MIXED: usize = 4;
    /// u32 offset of the block index.
    pub const BLOCK_INDEX: usize = 8;
    /// u32 offset of the checkpoint index.
    pub const CHECKPOINTS: usize = 12;
    /// u32 offset of the body.
    pub const BODY: usize = 16;
    /// u32 offset of the mixed table (0 when M = 0).
    pub const MIXED: usize = 20;
    /// u32 offset of the values section (0 when absent).
    pub const VALUES: usize = 24;
    /// u32, zero.
    pub const RESERVED: usize = 28;
}

/// Number of bits needed to write `x` (0 for 0).
pub const fn bit_width(x: u32) -> u32 {
    u32::BITS - x.leading_zeros()
}

/// Width W of the fixed-width first symbol of a LITERAL row: `bit_width(n_symbols - 1)`.
pub const fn symbol_bits(n_symbols: u32) -> u32 {
    bit_width(n_symbols.saturating_sub(1))
}

/// The symbol after a change of symbol: alternative `j` (0 ≤ j < n_symbols − 1) of the
/// truncated-binary delta code, from `prev`. j = 0, 1, 2, 3, … mean +1, −1, +2, −2, …
/// (modulo `n_symbols`). Never equal to `prev`.
pub const fn delta_symbol(prev: u32, j: u32, n_symbols: u32) -> u32 {
    if n_symbols == 0 {
        return 0;
    }
    let mag = (j >> 1) + 1;
    let step = if j & 1 == 0 {
        mag % n_symbols
    } else {
        (n_symbols - mag % n_symbols) % n_symbols
    };
    (prev % n_symbols + step) % n_symbols
}

/// Parameters (t, u) of the truncated binary code over `m` ≥ 1 alternatives: t = ⌊log2 m⌋,
/// u = 2^(t+1) − m. Alternative j < u is a t-bit field; j ≥ u is the t-bit field
/// u + ⌊(j − u)/2⌋ followed by the bit (j − u) mod 2.
pub const fn truncated_binary(m: u32) -> (u32, u32) {
    if m <= 1 {
        return (0, 1);
    }
    let t = bit_width(m) - 1;
    (t, (1 << (t + 1)) - m)
}

/// Bits of the Exp-Golomb code of order `k` for `n` (FORMAT.md, "Codes").
pub const fn exp_golomb_bits(n: u32, k: u32) -> u32 {
    let w = n as u64 + (1u64 << k);
    let nb = 63 - w.leading_zeros();
    2 * (nb - k) + 1 + k
}

/// Largest checkpoint spacing R of a file with rows of `n1` symbols (readers refuse a larger
/// R; the encoder never writes one): R ≤ ⌊65535 / (9·n1 + 2)⌋, at most 255. A segment of R
/// rows is then at most R · (9·n1 + 2) ≤ [`MAX_SEGMENT_BITS`] bits whatever the table, and a
/// lookup decodes at most R rows of at most n1 runs: R · n1 ≤ [`MAX_LOOKUP_RUNS`].
pub const fn max_checkpoint_rows(n1: u32) -> u32 {
    let per_row = 9 * n1 as u64 + 2;
    let r = MAX_SEGMENT_BITS as u64 / per_row;
    if r > MAX_CHECKPOINT_ROWS as u64 {
        MAX_CHECKPOINT_ROWS
    } else {
        r as u32
    }
}

/// The most runs one lookup decodes: max over n1 of [`max_checkpoint_rows`]`(n1)` · n1 (n1 = 2427,
/// R = 3). A test checks it.
pub const MAX_LOOKUP_RUNS: u32 = 7281;

/// Number of checkpoints (segments) of a block of `n2` rows with spacing `r`: ⌈n2 / r⌉.
pub const fn checkpoints_per_block(n2: u32, r: u32) -> u32 {
    if r == 0 {
        return 0;
    }
    n2.div_ceil(r)
}

/// Rounds `x` up to a multiple of [`SECTION_ALIGN`].
pub const fn align(x: usize) -> usize {
    x.div_ceil(SECTION_ALIGN) * SECTION_ALIGN
}

// -- wind libraries (FORMAT.md, "Wind libraries", version 3) ------------------------------------

/// The first 8 bytes of a wind library: `89 55 41 56 4C 49 42 1A` ("\x89UAVLIB\x1A").
pub const LIBRARY_MAGIC: [u8; 8] = *b"\x89UAVLIB\x1a";
/// The format version of wind libraries. Their slices are policy files of [`VERSION`].
pub const LIBRARY_VERSION: u16 = 3;
/// Size of a library's fixed header.
pub const LIBRARY_HEADER_SIZE: usize = 32;
/// Size of one member record (the member table follows the header).
pub const MEMBER_RECORD_SIZE: usize = 40;
/// Size of one slice record (the slice table follows the member table).
pub const SLICE_RECORD_SIZE: usize = 8;
/// Largest number of members (wind speeds) of a library.
pub const MAX_MEMBERS: u32 = 255;
/// The smallest possible library: header, one member, one slice record, the smallest policy
/// file and the trailer.
pub const MIN_LIBRARY_SIZE: usize = LIBRARY_HEADER_SIZE
    + MEMBER_RECORD_SIZE
    + SLICE_RECORD_SIZE
    + align(MIN_FILE_SIZE)
    + TRAILER_SIZE;

/// Field offsets inside a library's header.
pub mod library {
    /// `[u8; 8]` [`super::LIBRARY_MAGIC`].
    pub const MAGIC: usize = 0;
    /// u16 format version ([`super::LIBRARY_VERSION`]).
    pub const VERSION: usize = 8;
    /// u16 header size ([`super::LIBRARY_HEADER_SIZE`]).
    pub const HEADER_SIZE: usize = 10;
    /// u32 flags (none defined: zero).
    pub const FLAGS: usize = 12;
    /// u32 size of the library in bytes, checksum included.
    pub const FILE_SIZE: usize = 16;
    /// u16 number of members K.
    pub const N_MEMBERS: usize = 20;
    /// u16 number of slices (the sum of the members' direction counts).
    pub const N_SLICES: usize = 22;
    /// u32, zero.
    pub const RESERVED0: usize = 24;
    /// u32, zero.
    pub const RESERVED1: usize = 28;
}

/// Field offsets inside a member record.
pub mod member {
    /// f32 wind speed W the member was planned for (m/s).
    pub const SPEED: usize = 0;
    /// u32 index of the member's first slice in the slice table.
    pub const FIRST_SLICE: usize = 4;
    /// 24 bytes: the ζ6 (wind direction) axis, an axis record ([`super::axis`]), periodic.
    pub const DIRECTIONS: usize = 8;
    /// u32, zero.
    pub const RESERVED0: usize = 32;
    /// u32, zero.
    pub const RESERVED1: usize = 36;
}

/// Field offsets inside a slice record.
pub mod slice {
    /// u32 offset of the slice (a policy file) in the library.
    pub const OFFSET: usize = 0;
    /// u32 length of the slice in bytes (its own file size).
    pub const LENGTH: usize = 4;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delta_symbol_is_a_bijection_onto_the_other_symbols() {
        for n in 2..=MAX_SYMBOLS {
            for prev in 0..n {
                let mut seen = [false; MAX_SYMBOLS as usize];
                for j in 0..n - 1 {
                    let s = delta_symbol(prev, j, n);
                    assert!(s < n && s != prev);
                    assert!(!seen[s as usize]);
                    seen[s as usize] = true;
                }
            }
        }
        assert_eq!(delta_symbol(2, 0, 5), 3);
        assert_eq!(delta_symbol(2, 1, 5), 1);
        assert_eq!(delta_symbol(0, 1, 5), 4);
        assert_eq!(delta_symbol(4, 2, 6), 0);
    }

    #[test]
    fn code_sizes() {
        assert_eq!(truncated_binary(1), (0, 1));
        assert_eq!(truncated_binary(4), (2, 4));
        assert_eq!(truncated_binary(5), (2, 3));
        assert_eq!(exp_golomb_bits(0, 0), 1);
        assert_eq!(exp_golomb_bits(1, 0), 3);
        assert_eq!(exp_golomb_bits(0, 2), 3);
        assert_eq!(exp_golomb_bits(4, 2), 5);
        assert_eq!(symbol_bits(1), 0);
        assert_eq!(symbol_bits(5), 3);
        assert_eq!(symbol_bits(16), 4);
        assert_eq!(max_checkpoint_rows(127), 57);
        assert_eq!(max_checkpoint_rows(MAX_ROW_LEN), 1);
        assert_eq!(checkpoints_per_block(127, 16), 8);
        assert_eq!(MIN_FILE_SIZE, 233);
        assert_eq!(MIN_LIBRARY_SIZE, 352);
        let most = (1..=MAX_ROW_LEN)
            .map(|n1| max_checkpoint_rows(n1) * n1)
            .max();
        assert_eq!(most, Some(MAX_LOOKUP_RUNS));
        assert_eq!(max_checkpoint_rows(2427) * 2427, MAX_LOOKUP_RUNS);
        assert_eq!(max_checkpoint_rows(1), 255);
    }
}
