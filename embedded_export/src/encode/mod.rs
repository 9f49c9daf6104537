//! The encoder of the format (feature `alloc`): [`encode`] turns a solved policy (the grid Z,
//! the roll set C and one table per stored stage) into the bytes that [`crate::PolicyFile`]
//! opens in place (specification: `FORMAT.md`). It takes every constant of the format from
//! [`crate::format`], so the encoder and the reader cannot drift apart.
//!
//! Lossless for the actions: every state decodes to exactly its command index (or, for a game
//! policy, to "mixed"). Mixed distributions are stored in units of 2^-15 (largest-remainder
//! rounding, sum exactly 2^15, error < 2^-15 per entry); values V_k as u16 with an f32 offset
//! and scale (error ≤ scale/2).
//!
//! The encoder runs on the host, with `alloc` (its output and working buffers), never on the
//! flight computer. It keeps the reader's lints (no indexing, `unwrap`, `expect` or `panic!`);
//! its one `assert!` states the segment bound that the validation of R guarantees.

mod codec;
mod error;
mod library;

#[cfg(test)]
mod tests;

use alloc::vec::Vec;
use core::fmt;

use crate::format as pf;
use crate::{Axis, MIXED_ACTION};

pub use codec::{quantize_distribution, quantize_values, RowModes, Sections};
pub use error::EncodeError;
pub use library::{encode_library, LibraryMember};

/// One stored stage of a policy.
#[derive(Debug, Clone, Copy)]
pub struct EncodeStage<'a> {
    /// The stage number k (0: the receding-horizon controller's stage). Strictly increasing
    /// over the stages of one file.
    pub stage: u32,
    /// Per state (flat order, ζ1 fastest): a command index into C, or [`MIXED_ACTION`] (255)
    /// where a game policy's equilibrium is mixed.
    pub actions: &'a [u8],
    /// Increasing flat indices of the mixed states: exactly the states whose action is
    /// [`MIXED_ACTION`].
    pub mixed_states: &'a [u32],
    /// (M, |C|) row-major: the UAV's distribution over C at each mixed state (non-negative,
    /// each row summing to 1 within 10^-3; rows are renormalized before rounding).
    pub mixed_probs: &'a [f32],
    /// Per state V_k (finite), or `None` to store no values for this stage.
    pub values: Option<&'a [f32]>,
}

impl<'a> EncodeStage<'a> {
    /// Stage `stage` of a pure policy: one command index per state, no mixed states, no values.
    pub fn pure(stage: u32, actions: &'a [u8]) -> Self {
        EncodeStage {
            stage,
            actions,
            mixed_states: &[],
            mixed_probs: &[],
            values: None,
        }
    }
}

/// Options of [`encode`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EncodeOptions {
    /// Checkpoint spacing R in rows (a lookup decodes at most R rows). Default: 16, or the
    /// largest the row length allows ([`crate::format::max_checkpoint_rows`], which readers
    /// enforce), whichever is smaller.
    pub checkpoint_rows: Option<u32>,
    /// Exp-Golomb parameter k (0..=4) of the run lengths. Default: the one giving the
    /// smallest file.
    pub length_k: Option<u32>,
    /// The config digest stored in the trailer: the SHA-256 of the canonical JSON of the
    /// configuration the policy was solved from (`uavtrack.Config.digest()`). Default: all
    /// zeros, "not recorded".
    pub config_digest: [u8; pf::DIGEST_SIZE],
}

/// Default checkpoint spacing R.
pub const DEFAULT_CHECKPOINT_ROWS: u32 = 16;

/// What [`encode`] turns into a file.
#[derive(Debug, Clone)]
pub struct EncodeInput<'a> {
    /// The grid axes ζ1 … ζ5 (SI units; ζ3 periodic, ζ4 the roll set C).
    pub axes: [Axis; 5],
    /// The roll command set C, rad (1 to 15 commands).
    pub commands: &'a [f64],
    /// The stored stages (at least one).
    pub stages: &'a [EncodeStage<'a>],
    /// Coding options.
    pub options: EncodeOptions,
}

/// Sizes of an encoded file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SizeReport {
    /// File size in bytes.
    pub bytes: usize,
    /// States per stage.
    pub n_states: usize,
    /// Stored stages.
    pub n_stages: usize,
    /// bytes·8 / (states · stages).
    pub bits_per_state: f64,
    /// (states · stages) / bytes: the ratio to one byte per state per stage.
    pub ratio: f64,
    /// Bytes by section.
    pub sections: Sections,
    /// Rows by coding mode.
    pub rows: RowModes,
    /// Checkpoint spacing R used.
    pub checkpoint_rows: u32,
    /// Exp-Golomb parameter k used.
    pub length_k: u32,
}

impl fmt::Display for SizeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.sections;
        let (factor, versus) = if self.ratio >= 1.0 {
            (self.ratio, "smaller")
        } else {
            (1.0 / self.ratio, "larger")
        };
        writeln!(
            f,
            "{} bytes for {} stage(s) of {} states: {:.4} bits/state, {factor:.1}x {versus} than \
             one byte per state",
            self.bytes, self.n_stages, self.n_states, self.bits_per_state
        )?;
        writeln!(
            f,
            "  tables {} | block index {} | checkpoints {} | body {} | mixed {} | values {} | \
             padding+crc {}",
            s.tables,
            s.block_index,
            s.checkpoints,
            s.body,
            s.mixed,
            s.values,
            s.padding_and_checksum
        )?;
        write!(
            f,
            "  rows: {} repeat, {} predicted, {} literal; R = {}, k = {}",
            self.rows.repeat,
            self.rows.predicted,
            self.rows.literal,
            self.checkpoint_rows,
            self.length_k
        )
    }
}

/// Encodes a policy into the embedded format. Deterministic: the same input gives the same
/// bytes.
pub fn encode(input: &EncodeInput<'_>) -> Result<Vec<u8>, EncodeError> {
    encode_with_report(input).map(|(bytes, _)| bytes)
}

/// [`encode`] and the sizes of the result.
pub fn encode_with_report(input: &EncodeInput<'_>) -> Result<(Vec<u8>, SizeReport), EncodeError> {
    let codec_input = validate(input)?;
    let enc = codec::encode(&codec_input)?;
    let n_states = codec_input
        .counts
        .iter()
        .map(|&c| c as usize)
        .product::<usize>();
    let n_stages = input.stages.len();
    let cells = (n_states * n_stages) as f64;
    let report = SizeReport {
        bytes: enc.bytes.len(),
        n_states,
        n_stages,
        bits_per_state: enc.bytes.len() as f64 * 8.0 / cells,
        ratio: cells / enc.bytes.len() as f64,
        sections: enc.sections,
        rows: enc.rows,
        checkpoint_rows: enc.checkpoint_rows,
        length_k: enc.length_k,
    };
    Ok((enc.bytes, report))
}

/// The names of the axes in messages.
pub(crate) const AXIS_NAMES: [&str; 5] = ["zeta1", "zeta2", "zeta3", "zeta4", "zeta5"];

/// The largest count the format allows on axis `axis` (0 … 4): [`pf::MAX_ROW_LEN`] for ζ1,
/// `u32::MAX` for the others (their product is bounded separately).
pub const fn max_axis_count(axis: usize) -> u32 {
    if axis == 0 {
        pf::MAX_ROW_LEN
    } else {
        u32::MAX
    }
}

fn validate<'a>(input: &EncodeInput<'a>) -> Result<codec::CodecInput<'a>, EncodeError> {
    let mut n_states: u64 = 1;
    for (d, a) in input.axes.iter().enumerate() {
        if a.count == 0 || a.count > max_axis_count(d) {
            return Err(EncodeError::AxisCount {
                axis: d,
                count: a.count as u64,
            });
        }
        let (s, h) = (a.start as f32, a.step as f32);
        if !s.is_finite() || !h.is_finite() {
            return Err(EncodeError::AxisNotFinite {
                axis: d,
                start: a.start,
                step: a.step,
            });
        }
        if (a.count > 1 || a.periodic) && h <= 0.0 {
            return Err(EncodeError::AxisStep {
                axis: d,
                step: a.step,
            });
        }
        n_states *= a.count as u64;
        if n_states > u32::MAX as u64 {
            return Err(EncodeError::TooManyStates { at_least: n_states });
        }
    }
    let counts = input.axes.map(|a| a.count);
    let n = n_states as usize;

    let nc = input.commands.len();
    if nc == 0 || nc > pf::MAX_COMMANDS {
        return Err(EncodeError::CommandCount { count: nc });
    }
    let mut commands = Vec::with_capacity(nc);
    for (i, &c) in input.commands.iter().enumerate() {
        if !(c as f32).is_finite() {
            return Err(EncodeError::CommandNotFinite { index: i, value: c });
        }
        commands.push(c as f32);
    }

    let ns = input.stages.len();
    if ns == 0 || ns > pf::MAX_STAGES as usize {
        return Err(EncodeError::StageCount { count: ns });
    }
    let mut stages = Vec::with_capacity(ns);
    let mut previous: Option<u32> = None;
    for (si, st) in input.stages.iter().enumerate() {
        if let Some(prev) = previous.filter(|&p| st.stage <= p) {
            return Err(EncodeError::StageOrder {
                stage: si,
                number: st.stage,
                previous: prev,
            });
        }
        previous = Some(st.stage);
        validate_stage(si, st, n, nc)?;
        stages.push(codec::CodecStage {
            number: st.stage,
            actions: st.actions,
            mixed_states: st.mixed_states,
            mixed_probs: st.mixed_probs,
            values: st.values,
        });
    }

    let [n1, ..] = counts;
    let r_max = pf::max_checkpoint_rows(n1);
    let checkpoint_rows = match input.options.checkpoint_rows {
        None => DEFAULT_CHECKPOINT_ROWS.min(r_max),
        Some(r) if (1..=r_max).contains(&r) => r,
        Some(r) => {
            return Err(EncodeError::CheckpointRows {
                value: r,
                max: r_max,
                row_len: n1,
            })
        }
    };
    if let Some(k) = input.options.length_k {
        if k > pf::MAX_LENGTH_K {
            return Err(EncodeError::LengthK { value: k });
        }
    }
    Ok(codec::CodecInput {
        axes: input.axes,
        counts,
        commands,
        stages,
        checkpoint_rows,
        length_k: input.options.length_k,
        config_digest: input.options.config_digest,
    })
}

fn validate_stage(si: usize, st: &EncodeStage<'_>, n: usize, nc: usize) -> Result<(), EncodeError> {
    if st.actions.len() != n {
        return Err(EncodeError::ActionsLength {
            stage: si,
            len: st.actions.len(),
            n_states: n,
        });
    }
    if let Some((i, &a)) = st
        .actions
        .iter()
        .enumerate()
        .find(|&(_, &a)| a as usize >= nc && a != MIXED_ACTION)
    {
        return Err(EncodeError::BadAction {
            stage: si,
            state: i,
            action: a,
            n_commands: nc,
        });
    }
    let m = st.mixed_states.len();
    let mut expected = st
        .actions
        .iter()
        .enumerate()
        .filter(|(_, &a)| a == MIXED_ACTION);
    let mut previous: Option<u32> = None;
    for (j, &s) in st.mixed_states.iter().enumerate() {
        if previous.is_some_and(|p| s <= p) {
            return Err(EncodeError::MixedOrder {
                stage: si,
                index: j,
                state: s,
            });
        }
        previous = Some(s);
        match expected.next() {
            Some((i, _)) if i == s as usize => {}
            _ => {
                return Err(EncodeError::MixedNotMixed {
                    stage: si,
                    index: j,
                    state: s,
                })
            }
        }
    }
    if let Some((i, _)) = expected.next() {
        return Err(EncodeError::MixedMissing {
            stage: si,
            n_mixed: m,
            state: i,
        });
    }
    if st.mixed_probs.len() != m * nc {
        return Err(EncodeError::MixedProbsLength {
            stage: si,
            len: st.mixed_probs.len(),
            n_mixed: m,
            n_commands: nc,
        });
    }
    for (j, row) in st.mixed_probs.chunks_exact(nc).enumerate() {
        let sum: f64 = row.iter().map(|&p| p as f64).sum();
        if row.iter().any(|&p| !p.is_finite() || p < -1e-6) || (sum - 1.0).abs() > 1e-3 {
            return Err(EncodeError::BadDistribution {
                stage: si,
                index: j,
                row: row.to_vec(),
            });
        }
    }
    if let Some(v) = st.values {
        if v.len() != n {
            return Err(EncodeError::ValuesLength {
                stage: si,
                len: v.len(),
                n_states: n,
            });
        }
        if let Some((i, &x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(EncodeError::ValueNotFinite {
                stage: si,
                state: i,
                value: x,
            });
        }
    }
    Ok(())
}
