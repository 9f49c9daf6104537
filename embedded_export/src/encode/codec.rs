//! The encoder proper, over already validated input ([`super::validate`]). Every format
//! constant comes from [`crate::format`].

use alloc::vec;
use alloc::vec::Vec;

use super::EncodeError;
use crate::format::{self as fmt, axis, header, stage};
use crate::{Axis, MIXED_ACTION};

/// Validated input of [`encode`].
pub(crate) struct CodecInput<'a> {
    /// The axes ζ1 … ζ5.
    pub axes: [Axis; 5],
    /// Axis counts n1 … n5.
    pub counts: [u32; 5],
    /// The roll commands C, rad.
    pub commands: Vec<f32>,
    /// The stages, stage numbers increasing.
    pub stages: Vec<CodecStage<'a>>,
    /// Checkpoint spacing R.
    pub checkpoint_rows: u32,
    /// Exp-Golomb parameter k; `None`: the one giving the smallest file.
    pub length_k: Option<u32>,
    /// The config digest of the trailer (zeros: not recorded).
    pub config_digest: [u8; fmt::DIGEST_SIZE],
}

/// One validated stage.
pub(crate) struct CodecStage<'a> {
    /// Stage number.
    pub number: u32,
    /// Per state: a command index, or [`MIXED_ACTION`].
    pub actions: &'a [u8],
    /// Increasing flat indices of the mixed states.
    pub mixed_states: &'a [u32],
    /// (M, |C|) probabilities, row-major, non-negative with positive row sums.
    pub mixed_probs: &'a [f32],
    /// Per state values, finite.
    pub values: Option<&'a [f32]>,
}

/// Byte counts of the parts of a file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Sections {
    /// Header, axis, command and stage tables.
    pub tables: usize,
    /// Block indices (all stages).
    pub block_index: usize,
    /// Checkpoint indices.
    pub checkpoints: usize,
    /// Bodies.
    pub body: usize,
    /// Mixed tables.
    pub mixed: usize,
    /// Values sections.
    pub values: usize,
    /// Alignment padding and the checksum.
    pub padding_and_checksum: usize,
}

/// Row counts by mode (all stages).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RowModes {
    /// Rows that repeat the previous row.
    pub repeat: u64,
    /// Rows predicted from the previous row.
    pub predicted: u64,
    /// Rows coded literally (checkpoint rows included).
    pub literal: u64,
}

/// The output of [`encode`].
pub(crate) struct Encoded {
    /// The file.
    pub bytes: Vec<u8>,
    /// Where its bytes went.
    pub sections: Sections,
    /// Rows by mode.
    pub rows: RowModes,
    /// The Exp-Golomb parameter used.
    pub length_k: u32,
    /// The checkpoint spacing used.
    pub checkpoint_rows: u32,
}

// -- bit sinks -------------------------------------------------------------------------------

/// Where codes go: a bit writer, or a cost counter for every k at once.
trait Sink {
    /// An n-bit field (n ≤ 32), least significant bit first.
    fn bits(&mut self, value: u32, n: u32);
    /// The Exp-Golomb code of `n` (the sink knows k).
    fn exp_golomb(&mut self, n: u32);
}

/// LSB-first bit writer.
struct BitWriter {
    out: Vec<u8>,
    acc: u64,
    nacc: u32,
    k: u32,
    bits: usize,
}

impl BitWriter {
    fn new(k: u32) -> Self {
        BitWriter {
            out: Vec::new(),
            acc: 0,
            nacc: 0,
            k,
            bits: 0,
        }
    }

    /// Pads to a byte and returns the bytes.
    fn finish(mut self) -> Vec<u8> {
        if self.nacc > 0 {
            self.out.push(self.acc as u8);
        }
        self.out
    }
}

impl Sink for BitWriter {
    fn bits(&mut self, value: u32, n: u32) {
        debug_assert!(n <= 32 && (n == 32 || value >> n == 0));
        self.acc |= (value as u64) << self.nacc;
        self.nacc += n;
        self.bits += n as usize;
        while self.nacc >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.nacc -= 8;
        }
    }

    fn exp_golomb(&mut self, n: u32) {
        let k = self.k;
        let w = n as u64 + (1u64 << k);
        let nb = 63 - w.leading_zeros();
        let z = nb - k;
        self.bits(0, z);
        self.bits(1, 1);
        self.bits((w - (1u64 << nb)) as u32, nb);
    }
}

const N_K: usize = fmt::MAX_LENGTH_K as usize + 1;

/// Bit costs for every k at once.
#[derive(Clone, Copy, Default)]
struct Cost {
    fixed: u64,
    eg: [u64; N_K],
}

impl Cost {
    fn at(&self, k: u32) -> u64 {
        // k ≤ MAX_LENGTH_K < N_K.
        self.fixed + self.eg.get(k as usize).copied().unwrap_or(0)
    }
}

impl Sink for Cost {
    fn bits(&mut self, _value: u32, n: u32) {
        self.fixed += n as u64;
    }

    fn exp_golomb(&mut self, n: u32) {
        for (k, c) in self.eg.iter_mut().enumerate() {
            *c += fmt::exp_golomb_bits(n, k as u32) as u64;
        }
    }
}

// -- row codes -------------------------------------------------------------------------------

/// Symbol-level parameters.
struct Alphabet {
    n1: u32,
    symbol_bits: u32,
    tb_t: u32,
    tb_u: u32,
    /// delta_index[prev][s]: the alternative j with delta_symbol(prev, j) = s.
    delta_index: [[u8; fmt::MAX_SYMBOLS as usize]; fmt::MAX_SYMBOLS as usize],
}

impl Alphabet {
    fn new(n1: u32, n_symbols: u32) -> Self {
        let (tb_t, tb_u) = fmt::truncated_binary(n_symbols.saturating_sub(1));
        let mut delta_index = [[0u8; fmt::MAX_SYMBOLS as usize]; fmt::MAX_SYMBOLS as usize];
        for prev in 0..n_symbols {
            for j in 0..n_symbols.saturating_sub(1) {
                let s = fmt::delta_symbol(prev, j, n_symbols);
                // prev and s are below n_symbols ≤ MAX_SYMBOLS.
                if let Some(slot) = delta_index
                    .get_mut(prev as usize)
                    .and_then(|r| r.get_mut(s as usize))
                {
                    *slot = j as u8;
                }
            }
        }
        Alphabet {
            n1,
            symbol_bits: fmt::symbol_bits(n_symbols),
            tb_t,
            tb_u,
            delta_index,
        }
    }

    /// The delta code of `s` after `prev` (they differ).
    fn put_delta_symbol(&self, sink: &mut impl Sink, prev: u8, s: u8) {
        debug_assert_ne!(prev, s);
        let j = self
            .delta_index
            .get(prev as usize)
            .and_then(|r| r.get(s as usize))
            .map_or(0, |&j| j as u32);
        if j < self.tb_u {
            sink.bits(j, self.tb_t);
        } else {
            let d = j - self.tb_u;
            sink.bits(self.tb_u + d / 2, self.tb_t);
            sink.bits(d % 2, 1);
        }
    }
}

/// One row as runs: `ends[i]` is the exclusive end of run i, `syms[i]` its symbol.
#[derive(Clone, Copy)]
struct Row<'r> {
    ends: &'r [u32],
    syms: &'r [u8],
}

impl Row<'_> {
    fn same(&self, other: &Row<'_>) -> bool {
        self.ends == other.ends && self.syms == other.syms
    }
}

/// A LITERAL row (without its mode bits).
fn literal_row(sink: &mut impl Sink, abc: &Alphabet, row: Row<'_>) {
    // A row has at least one run, and one symbol per run.
    let mut syms = row.syms.iter().copied();
    let Some(mut s) = syms.next() else { return };
    sink.bits(s as u32, abc.symbol_bits);
    let mut a = 0;
    for &e in row.ends {
        if e == abc.n1 {
            sink.exp_golomb(0);
            return;
        }
        sink.exp_golomb(e - a);
        let Some(next) = syms.next() else { return };
        abc.put_delta_symbol(sink, s, next);
        s = next;
        a = e;
    }
}

/// A PREDICTED row (without its mode bits) from the reference row `r`.
fn predicted_row(sink: &mut impl Sink, abc: &Alphabet, row: Row<'_>, r: Row<'_>) {
    let m = r.ends.len();
    // Both rows have at least one run; `i` (the reference run) stays below m.
    let mut syms = row.syms.iter().copied();
    let (Some(mut s), Some(&r0)) = (syms.next(), r.syms.first()) else {
        return;
    };
    if s == r0 {
        sink.bits(1, 1);
    } else {
        sink.bits(0, 1);
        abc.put_delta_symbol(sink, r0, s);
    }
    let mut i = 0usize;
    let mut a = 0u32;
    for &e in row.ends {
        let Some(&ref_end) = r.ends.get(i) else {
            return;
        };
        let delta = e as i64 - ref_end as i64;
        let matched = delta.unsigned_abs() <= fmt::MAX_DELTA as u64;
        if matched {
            let z = delta.unsigned_abs() as u32;
            if z == 0 {
                sink.bits(1, 1);
            } else {
                sink.bits(1 << z, z + 1);
                sink.bits(u32::from(delta < 0), 1);
            }
        } else {
            sink.bits(0, fmt::MAX_DELTA + 1);
            sink.exp_golomb(if e == abc.n1 { 0 } else { e - a });
        }
        if e == abc.n1 {
            return;
        }
        if matched && i + 1 < m {
            i += 1;
        }
        while i + 1 < m && r.ends.get(i).is_some_and(|&re| re <= e) {
            i += 1;
        }
        let (Some(&p), Some(next)) = (r.syms.get(i), syms.next()) else {
            return;
        };
        if p != s {
            if next == p {
                sink.bits(1, 1);
                s = next;
                a = e;
                continue;
            }
            sink.bits(0, 1);
        }
        abc.put_delta_symbol(sink, s, next);
        s = next;
        a = e;
    }
}

/// How a row is coded.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    Repeat,
    Predicted,
    Literal,
}

/// The runs of every row of one block.
#[derive(Default)]
struct BlockRuns {
    ends: Vec<u32>,
    syms: Vec<u8>,
    /// Row r's runs are `row_at[r]..row_at[r + 1]`.
    row_at: Vec<usize>,
}

impl BlockRuns {
    fn fill(&mut self, actions: &[u8], n1: usize, n_commands: u8) {
        self.ends.clear();
        self.syms.clear();
        self.row_at.clear();
        let sym = |a: u8| if a == MIXED_ACTION { n_commands } else { a };
        for row in actions.chunks_exact(n1) {
            self.row_at.push(self.ends.len());
            // Rows are n1 ≥ 1 states long.
            let mut cur = row.first().map_or(0, |&a| sym(a));
            for (i, &a) in row.iter().enumerate().skip(1) {
                let s = sym(a);
                if s != cur {
                    self.ends.push(i as u32);
                    self.syms.push(cur);
                    cur = s;
                }
            }
            self.ends.push(n1 as u32);
            self.syms.push(cur);
        }
        self.row_at.push(self.ends.len());
    }

    fn rows(&self) -> usize {
        self.row_at.len().saturating_sub(1)
    }

    /// Row `r` (< [`BlockRuns::rows`]; empty past the last row).
    fn row(&self, r: usize) -> Row<'_> {
        let runs = match (self.row_at.get(r), self.row_at.get(r + 1)) {
            (Some(&a), Some(&b)) => a..b,
            _ => 0..0,
        };
        Row {
            ends: self.ends.get(runs.clone()).unwrap_or(&[]),
            syms: self.syms.get(runs).unwrap_or(&[]),
        }
    }
}

/// The mode of row `r` and, for a coded row, both costs (mode bits included).
fn row_costs(
    abc: &Alphabet,
    runs: &BlockRuns,
    r: usize,
    checkpoint_rows: usize,
) -> (Option<Mode>, Cost, Option<Cost>) {
    let row = runs.row(r);
    let mut lit = Cost::default();
    if r.is_multiple_of(checkpoint_rows) {
        literal_row(&mut lit, abc, row);
        return (Some(Mode::Literal), lit, None);
    }
    let prev = runs.row(r - 1);
    if row.same(&prev) {
        return (Some(Mode::Repeat), lit, None);
    }
    lit.fixed += 2;
    literal_row(&mut lit, abc, row);
    if prev.ends.len() > fmt::MAX_REF_RUNS {
        return (Some(Mode::Literal), lit, None);
    }
    let mut pred = Cost::default();
    pred.fixed += 2;
    predicted_row(&mut pred, abc, row, prev);
    (None, lit, Some(pred))
}

/// Per k, the bits of a block's body with the best mode per row.
fn block_cost(abc: &Alphabet, runs: &BlockRuns, checkpoint_rows: usize, total: &mut [u64; N_K]) {
    for r in 0..runs.rows() {
        match row_costs(abc, runs, r, checkpoint_rows) {
            (Some(Mode::Repeat), _, _) => total.iter_mut().for_each(|t| *t += 1),
            (_, lit, None) => {
                for (k, t) in total.iter_mut().enumerate() {
                    *t += lit.at(k as u32);
                }
            }
            (_, lit, Some(pred)) => {
                for (k, t) in total.iter_mut().enumerate() {
                    *t += lit.at(k as u32).min(pred.at(k as u32));
                }
            }
        }
    }
}

/// Codes one block: its bytes and its checkpoint segment lengths (all but the last).
fn block_bytes(
    abc: &Alphabet,
    runs: &BlockRuns,
    checkpoint_rows: usize,
    k: u32,
    segments: &mut Vec<u16>,
    modes: &mut RowModes,
) -> Vec<u8> {
    let mut w = BitWriter::new(k);
    let mut seg_start = 0usize;
    for r in 0..runs.rows() {
        if r.is_multiple_of(checkpoint_rows) && r > 0 {
            let len = w.bits - seg_start;
            assert!(len <= fmt::MAX_SEGMENT_BITS as usize, "segment bound");
            segments.push(len as u16);
            seg_start = w.bits;
        }
        let row = runs.row(r);
        let mode = match row_costs(abc, runs, r, checkpoint_rows) {
            (Some(m), _, _) => m,
            (None, lit, Some(pred)) if pred.at(k) < lit.at(k) => Mode::Predicted,
            _ => Mode::Literal,
        };
        let checkpoint = r.is_multiple_of(checkpoint_rows);
        match mode {
            Mode::Repeat => {
                modes.repeat += 1;
                w.bits(fmt::MODE_REPEAT, 1);
            }
            Mode::Predicted => {
                modes.predicted += 1;
                w.bits(fmt::MODE_PREDICTED, 2);
                predicted_row(&mut w, abc, row, runs.row(r - 1));
            }
            Mode::Literal => {
                modes.literal += 1;
                if !checkpoint {
                    w.bits(fmt::MODE_LITERAL, 2);
                }
                literal_row(&mut w, abc, row);
            }
        }
    }
    w.finish()
}

// -- quantization ----------------------------------------------------------------------------

/// Largest-remainder rounding of a distribution to units of 2^-15 summing to exactly 2^15:
/// each unit count is within one unit of p_c / Σp · 2^15 (error < 2^-15 per entry).
pub fn quantize_distribution(p: &[f32]) -> Vec<u16> {
    let one = fmt::PROB_ONE as f64;
    let sum: f64 = p.iter().map(|&x| x.max(0.0) as f64).sum();
    // Per entry ⌊x⌋ and the fractional part of x = p / Σp · 2^15. x ≥ 0 (NaN only for a row of
    // zeros), so the cast truncates to ⌊x⌋ (`core` has no `f64::floor`).
    let mut q: Vec<u32> = Vec::with_capacity(p.len());
    let mut order: Vec<(usize, f64)> = Vec::with_capacity(p.len());
    for (i, &x) in p.iter().enumerate() {
        let exact = x.max(0.0) as f64 / sum * one;
        let floor = exact as u32;
        q.push(floor);
        order.push((i, exact - floor as f64));
    }
    let rest = fmt::PROB_ONE.saturating_sub(q.iter().sum::<u32>());
    // Largest fractional part first, lower index first among equals: deterministic.
    order.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    // The missing units go one each in that order, round after round.
    let n = order.len() as u32;
    if let (Some(rounds), Some(left)) = (rest.checked_div(n), rest.checked_rem(n)) {
        for (rank, &(i, _)) in order.iter().enumerate() {
            if let Some(u) = q.get_mut(i) {
                *u += rounds + u32::from((rank as u32) < left);
            }
        }
    }
    q.into_iter().map(|x| x as u16).collect()
}

/// Offset, scale and 16-bit codes of a values table: v ≈ offset + scale·q, |error| ≤ scale/2
/// (before the f32 rounding of the reconstruction).
pub fn quantize_values(v: &[f32]) -> (f32, f32, Vec<u16>) {
    let lo = v.iter().fold(f64::INFINITY, |m, &x| m.min(x as f64));
    let hi = v.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x as f64));
    if v.is_empty() {
        return (0.0, 0.0, Vec::new());
    }
    let qmax = fmt::VALUE_Q_MAX as f64;
    let mut offset = lo as f32;
    if offset as f64 > lo {
        offset = offset.next_down();
    }
    let mut scale = 0f32;
    if hi > offset as f64 {
        scale = ((hi - offset as f64) / qmax) as f32;
        while (offset as f64) + (scale as f64) * qmax < hi {
            scale = scale.next_up();
        }
    }
    let q = v
        .iter()
        .map(|&x| {
            if scale == 0.0 {
                0
            } else {
                value_code((x as f64 - offset as f64) / scale as f64, qmax)
            }
        })
        .collect();
    (offset, scale, q)
}

/// `u.round().clamp(0.0, qmax) as u16` (rounding half away from zero) with `core` only, which
/// has no `f64::round`: for |u| < 2^52 the truncation t and u − t are exact; larger magnitudes,
/// infinities and NaN are integral or clamp the same way.
fn value_code(u: f64, qmax: f64) -> u16 {
    let rounded = if u.abs() < 4_503_599_627_370_496.0 {
        let t = u as i64 as f64;
        let d = u - t;
        if d >= 0.5 {
            t + 1.0
        } else if d <= -0.5 {
            t - 1.0
        } else {
            t
        }
    } else {
        u
    };
    rounded.clamp(0.0, qmax) as u16
}

// -- the file --------------------------------------------------------------------------------

/// Writes `bytes` at offset `at` of the tables at the start of the file (every offset written
/// lies within them: the header, axis, command and stage tables are allocated first).
fn put(b: &mut [u8], at: usize, bytes: &[u8]) {
    let dst = b.get_mut(at..at + bytes.len());
    debug_assert!(dst.is_some(), "table offset {at} outside the tables");
    if let Some(dst) = dst {
        dst.copy_from_slice(bytes);
    }
}

fn put_u16(b: &mut [u8], at: usize, v: u16) {
    put(b, at, &v.to_le_bytes());
}

fn put_u32(b: &mut [u8], at: usize, v: u32) {
    put(b, at, &v.to_le_bytes());
}

fn put_f64(b: &mut [u8], at: usize, v: f64) {
    put(b, at, &v.to_le_bytes());
}

fn pad(out: &mut Vec<u8>) {
    out.resize(fmt::align(out.len()), 0);
}

/// An offset or size as stored: [`encode`] checks at the end that the whole file fits in u32,
/// and every offset is smaller than the file.
fn offset32(x: usize) -> u32 {
    x as u32
}

/// Encodes validated input. The output depends on nothing but the input. Fails only when the
/// file would exceed 4 GiB (the offsets are u32).
pub(crate) fn encode(input: &CodecInput<'_>) -> Result<Encoded, EncodeError> {
    let [n1, n2, ..] = input.counts;
    let n_states: usize = input.counts.iter().map(|&c| c as usize).product();
    let slice = (n1 * n2) as usize;
    let n_blocks = n_states / slice;
    let n_commands = input.commands.len() as u8;
    let has_mixed = input
        .stages
        .iter()
        .any(|s| s.actions.contains(&MIXED_ACTION));
    let n_symbols = n_commands as u32 + u32::from(has_mixed);
    let abc = Alphabet::new(n1, n_symbols);
    let r = input.checkpoint_rows as usize;
    let mut runs = BlockRuns::default();

    // Pass 1: the Exp-Golomb parameter with the smallest bodies (smaller k on ties).
    let k = input.length_k.unwrap_or_else(|| {
        let mut total = [0u64; N_K];
        for st in &input.stages {
            for blk in st.actions.chunks_exact(slice) {
                runs.fill(blk, n1 as usize, n_commands);
                block_cost(&abc, &runs, r, &mut total);
            }
        }
        total
            .iter()
            .enumerate()
            .min_by_key(|&(k, &bits)| (bits, k))
            .map_or(0, |(k, _)| k as u32)
    });

    let n_stages = input.stages.len();
    let stages_at = fmt::COMMANDS_AT + fmt::COMMAND_SIZE * n_commands as usize;
    let tables = stages_at + fmt::STAGE_RECORD_SIZE * n_stages;
    let mut out = vec![0u8; tables];
    let mut sections = Sections {
        tables,
        ..Sections::default()
    };
    let mut modes = RowModes::default();
    let mut any_values = false;
    let per_block = fmt::checkpoints_per_block(n2, input.checkpoint_rows) as usize - 1;
    for (si, st) in input.stages.iter().enumerate() {
        // Pass 2: the bodies.
        let mut index = Vec::with_capacity(n_blocks + 1);
        let mut segments = Vec::with_capacity(n_blocks * per_block);
        let mut body = Vec::new();
        index.push(0u32);
        for blk in st.actions.chunks_exact(slice) {
            runs.fill(blk, n1 as usize, n_commands);
            let before = segments.len();
            body.extend(block_bytes(&abc, &runs, r, k, &mut segments, &mut modes));
            debug_assert_eq!(segments.len() - before, per_block);
            index.push(body.len() as u32);
        }
        let rec = stages_at + fmt::STAGE_RECORD_SIZE * si;
        let (mut mixed_at, mut values_at) = (0, 0);

        pad(&mut out);
        let index_at = offset32(out.len());
        index.iter().for_each(|v| out.extend(v.to_le_bytes()));
        sections.block_index += 4 * index.len();
        pad(&mut out);
        let checkpoints_at = offset32(out.len());
        segments.iter().for_each(|v| out.extend(v.to_le_bytes()));
        sections.checkpoints += 2 * segments.len();
        let body_at = offset32(out.len());
        out.extend_from_slice(&body);
        sections.body += body.len();

        if !st.mixed_states.is_empty() {
            pad(&mut out);
            mixed_at = offset32(out.len());
            let start = out.len();
            st.mixed_states
                .iter()
                .for_each(|v| out.extend(v.to_le_bytes()));
            for p in st.mixed_probs.chunks_exact(n_commands as usize) {
                quantize_distribution(p)
                    .iter()
                    .for_each(|v| out.extend(v.to_le_bytes()));
            }
            sections.mixed += out.len() - start;
        }
        if let Some(v) = st.values {
            any_values = true;
            pad(&mut out);
            values_at = offset32(out.len());
            let start = out.len();
            let (offset, scale, q) = quantize_values(v);
            out.extend(offset.to_le_bytes());
            out.extend(scale.to_le_bytes());
            q.iter().for_each(|x| out.extend(x.to_le_bytes()));
            sections.values += out.len() - start;
        }
        put_u32(&mut out, rec + stage::NUMBER, st.number);
        put_u32(&mut out, rec + stage::N_MIXED, st.mixed_states.len() as u32);
        put_u32(&mut out, rec + stage::BLOCK_INDEX, index_at);
        put_u32(&mut out, rec + stage::CHECKPOINTS, checkpoints_at);
        put_u32(&mut out, rec + stage::BODY, body_at);
        put_u32(&mut out, rec + stage::MIXED, mixed_at);
        put_u32(&mut out, rec + stage::VALUES, values_at);
        put_u32(&mut out, rec + stage::RESERVED, 0);
    }
    pad(&mut out);
    // The trailer: the config digest, then (below) the CRC-32.
    out.extend_from_slice(&input.config_digest);
    let file_size = out.len() + fmt::CHECKSUM_SIZE;
    if file_size > u32::MAX as usize {
        return Err(EncodeError::FileTooLarge { bytes: file_size });
    }

    // Header, axes, commands.
    put(&mut out, header::MAGIC, &fmt::MAGIC);
    put_u16(&mut out, header::VERSION, fmt::VERSION);
    put_u16(&mut out, header::HEADER_SIZE, fmt::HEADER_SIZE as u16);
    let flags =
        if has_mixed { fmt::FLAG_MIXED } else { 0 } | if any_values { fmt::FLAG_VALUES } else { 0 };
    put_u32(&mut out, header::FLAGS, flags);
    put_u32(&mut out, header::FILE_SIZE, offset32(file_size));
    put_u32(&mut out, header::N_STATES, n_states as u32);
    put(&mut out, header::N_COMMANDS, &[n_commands]);
    put(
        &mut out,
        header::CHECKPOINT_ROWS,
        &[input.checkpoint_rows as u8],
    );
    put(&mut out, header::LENGTH_K, &[k as u8]);
    put_u16(&mut out, header::N_STAGES, n_stages as u16);
    for (d, a) in input.axes.iter().enumerate() {
        let base = fmt::AXES_AT + fmt::AXIS_RECORD_SIZE * d;
        put_u32(&mut out, base + axis::COUNT, a.count);
        let f = if a.periodic { fmt::AXIS_PERIODIC } else { 0 };
        put_u32(&mut out, base + axis::FLAGS, f);
        put_f64(&mut out, base + axis::START, a.start);
        put_f64(&mut out, base + axis::STEP, a.step);
    }
    for (i, c) in input.commands.iter().enumerate() {
        let at = fmt::COMMANDS_AT + fmt::COMMAND_SIZE * i;
        put(&mut out, at, &c.to_le_bytes());
    }
    let crc = crate::crc32(&out);
    out.extend(crc.to_le_bytes());
    sections.padding_and_checksum = out.len()
        - sections.tables
        - sections.block_index
        - sections.checkpoints
        - sections.body
        - sections.mixed
        - sections.values;
    Ok(Encoded {
        bytes: out,
        sections,
        rows: modes,
        length_k: k,
        checkpoint_rows: input.checkpoint_rows,
    })
}
