//! The compact embedded policy format: the encoder.
//!
//! [`encode`] turns a solved policy (the grid Z, the roll set C and one table per stored stage)
//! into the byte format that the dependency-free, `no_std` reader crate `uavtrack-policy`
//! (`embedded_export/`, specification in `embedded_export/FORMAT.md`) opens in place. Every
//! constant of the format is taken from that crate, so the two cannot drift apart.
//!
//! Lossless for the actions: every state decodes to exactly its command index (or, for a game
//! policy, to "mixed"). Mixed distributions are stored in units of 2^-15 (largest-remainder
//! rounding, sum exactly 2^15, error < 2^-15 per entry); values V_k as u16 with an f32 offset
//! and scale (error ≤ scale/2).

mod codec;

#[cfg(test)]
mod tests;

use std::fmt;

use uavtrack_policy::format as pf;

use crate::grid::Axis;
use crate::solve::game::MIXED;
use crate::{Error, Result};

pub use codec::{RowModes, Sections};

// The encoder core cannot name `crate::` (the reader's benchmark includes it), so it has its
// own copy of the "mixed" action; this keeps the two equal.
const _: () = assert!(codec::MIXED_ACTION == MIXED);

/// One stored stage of a policy.
#[derive(Debug, Clone, Copy)]
pub struct ExportStage<'a> {
    /// The stage number k (0: the receding-horizon controller's stage). Strictly increasing
    /// over the stages of one file.
    pub stage: u32,
    /// Per state (flat order, ζ1 fastest): a command index into C, or [`MIXED`] (255) where a
    /// game policy's equilibrium is mixed.
    pub actions: &'a [u8],
    /// Increasing flat indices of the mixed states: exactly the states whose action is
    /// [`MIXED`].
    pub mixed_states: &'a [u32],
    /// (M, |C|) row-major: the UAV's distribution over C at each mixed state (non-negative,
    /// each row summing to 1 within 10^-3; rows are renormalized before rounding).
    pub mixed_probs: &'a [f32],
    /// Per state V_k (finite), or `None` to store no values for this stage.
    pub values: Option<&'a [f32]>,
}

/// Options of [`encode`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ExportOptions {
    /// Checkpoint spacing R in rows (a lookup decodes at most R rows). Default: 16, or the
    /// largest the row length allows (`uavtrack_policy::format::max_checkpoint_rows`).
    pub checkpoint_rows: Option<u32>,
    /// Exp-Golomb parameter k (0..=4) of the run lengths. Default: the one giving the
    /// smallest file.
    pub length_k: Option<u32>,
}

/// Default checkpoint spacing R.
pub const DEFAULT_CHECKPOINT_ROWS: u32 = 16;

/// What [`encode`] turns into a file.
#[derive(Debug, Clone)]
pub struct ExportInput<'a> {
    /// The grid axes ζ1 … ζ5 (as in [`crate::grid::Grid`]).
    pub axes: [Axis; 5],
    /// The roll command set C, rad (1 to 15 commands).
    pub commands: &'a [f64],
    /// The stored stages (at least one).
    pub stages: &'a [ExportStage<'a>],
    /// Coding options.
    pub options: ExportOptions,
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
pub fn encode(input: &ExportInput<'_>) -> Result<Vec<u8>> {
    encode_with_report(input).map(|(bytes, _)| bytes)
}

/// [`encode`] and the sizes of the result.
pub fn encode_with_report(input: &ExportInput<'_>) -> Result<(Vec<u8>, SizeReport)> {
    let codec_input = validate(input)?;
    let enc = codec::encode(&codec_input).map_err(|e| Error::invalid("policy", e, "< 4 GiB"))?;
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

const AXIS_NAMES: [&str; 5] = ["zeta1", "zeta2", "zeta3", "zeta4", "zeta5"];

fn validate<'a>(input: &ExportInput<'a>) -> Result<codec::CodecInput<'a>> {
    let mut counts = [0u32; 5];
    let mut n_states: u64 = 1;
    for (d, a) in input.axes.iter().enumerate() {
        let name = format!("axes[{d}] ({})", AXIS_NAMES[d]);
        let max = if d == 0 {
            pf::MAX_ROW_LEN as usize
        } else {
            u32::MAX as usize
        };
        if a.count == 0 || a.count > max {
            return Err(Error::invalid(
                &format!("{name}.count"),
                a.count,
                &format!("1..={max}"),
            ));
        }
        let (s, h) = (a.start as f32, a.step as f32);
        if !s.is_finite() || !h.is_finite() {
            return Err(Error::invalid(
                &name,
                format!("start {}, step {}", a.start, a.step),
                "finite values within the f32 range",
            ));
        }
        if (a.count > 1 || a.periodic) && h <= 0.0 {
            return Err(Error::invalid(
                &format!("{name}.step"),
                a.step,
                "> 0 (and not below the f32 range) when count > 1 or the axis is periodic",
            ));
        }
        counts[d] = a.count as u32;
        n_states *= a.count as u64;
        if n_states > u32::MAX as u64 {
            return Err(Error::invalid(
                "axes",
                format!("at least {n_states} states"),
                "at most 2^32 - 1 states (flat indices are u32)",
            ));
        }
    }
    let n = n_states as usize;

    let nc = input.commands.len();
    if nc == 0 || nc > pf::MAX_COMMANDS {
        return Err(Error::invalid(
            "commands",
            format!("{nc} commands"),
            &format!("1..={} roll commands", pf::MAX_COMMANDS),
        ));
    }
    let mut commands = Vec::with_capacity(nc);
    for (i, &c) in input.commands.iter().enumerate() {
        if !(c as f32).is_finite() {
            return Err(Error::invalid(
                &format!("commands[{i}]"),
                c,
                "a finite angle in rad",
            ));
        }
        commands.push(c as f32);
    }

    let ns = input.stages.len();
    if ns == 0 || ns > pf::MAX_STAGES as usize {
        return Err(Error::invalid(
            "stages",
            format!("{ns} stages"),
            &format!("1..={} stages", pf::MAX_STAGES),
        ));
    }
    let mut stages = Vec::with_capacity(ns);
    for (si, st) in input.stages.iter().enumerate() {
        if si > 0 && st.stage <= input.stages[si - 1].stage {
            return Err(Error::invalid(
                &format!("stages[{si}].stage"),
                st.stage,
                &format!(
                    "stage numbers strictly increasing (after {})",
                    input.stages[si - 1].stage
                ),
            ));
        }
        validate_stage(si, st, n, nc)?;
        stages.push(codec::CodecStage {
            number: st.stage,
            actions: st.actions,
            mixed_states: st.mixed_states,
            mixed_probs: st.mixed_probs,
            values: st.values,
        });
    }

    let r_max = pf::max_checkpoint_rows(counts[0]);
    let checkpoint_rows = match input.options.checkpoint_rows {
        None => DEFAULT_CHECKPOINT_ROWS.min(r_max),
        Some(r) if (1..=r_max).contains(&r) => r,
        Some(r) => {
            return Err(Error::invalid(
                "options.checkpoint_rows",
                r,
                &format!(
                    "1..={r_max} for rows of {} states (a segment of R rows must fit in {} bits)",
                    counts[0],
                    pf::MAX_SEGMENT_BITS
                ),
            ))
        }
    };
    if let Some(k) = input.options.length_k {
        if k > pf::MAX_LENGTH_K {
            return Err(Error::invalid(
                "options.length_k",
                k,
                &format!("0..={}", pf::MAX_LENGTH_K),
            ));
        }
    }
    Ok(codec::CodecInput {
        counts,
        starts: input.axes.map(|a| a.start),
        steps: input.axes.map(|a| a.step),
        periodic: input.axes.map(|a| a.periodic),
        commands,
        stages,
        checkpoint_rows,
        length_k: input.options.length_k,
    })
}

fn validate_stage(si: usize, st: &ExportStage<'_>, n: usize, nc: usize) -> Result<()> {
    let name = |field: &str| format!("stages[{si}].{field}");
    if st.actions.len() != n {
        return Err(Error::invalid(
            &name("actions"),
            format!("{} entries", st.actions.len()),
            &format!("one per state ({n})"),
        ));
    }
    if let Some(i) = st
        .actions
        .iter()
        .position(|&a| a as usize >= nc && a != MIXED)
    {
        return Err(Error::invalid(
            &format!("stages[{si}].actions[{i}]"),
            st.actions[i],
            &format!("a command index 0..{nc} or {MIXED} (mixed)"),
        ));
    }
    let m = st.mixed_states.len();
    let mut expected = st.actions.iter().enumerate().filter(|(_, &a)| a == MIXED);
    for (j, &s) in st.mixed_states.iter().enumerate() {
        if j > 0 && s <= st.mixed_states[j - 1] {
            return Err(Error::invalid(
                &format!("stages[{si}].mixed_states[{j}]"),
                s,
                "strictly increasing flat indices",
            ));
        }
        match expected.next() {
            Some((i, _)) if i == s as usize => {}
            _ => {
                return Err(Error::invalid(
                    &format!("stages[{si}].mixed_states[{j}]"),
                    s,
                    "exactly the states whose action is 255 (mixed), in increasing order",
                ))
            }
        }
    }
    if let Some((i, _)) = expected.next() {
        return Err(Error::invalid(
            &name("mixed_states"),
            format!("{m} states, without state {i}"),
            "every state whose action is 255 (mixed)",
        ));
    }
    if st.mixed_probs.len() != m * nc {
        return Err(Error::invalid(
            &name("mixed_probs"),
            format!("{} entries", st.mixed_probs.len()),
            &format!("(M, |C|) = ({m}, {nc}) probabilities"),
        ));
    }
    for (j, row) in st.mixed_probs.chunks_exact(nc).enumerate() {
        let sum: f64 = row.iter().map(|&p| p as f64).sum();
        if row.iter().any(|&p| !p.is_finite() || p < -1e-6) || (sum - 1.0).abs() > 1e-3 {
            return Err(Error::invalid(
                &format!("stages[{si}].mixed_probs[{j}]"),
                format!("{row:?}"),
                "a distribution over C: entries >= 0 summing to 1 (within 1e-3)",
            ));
        }
    }
    if let Some(v) = st.values {
        if v.len() != n {
            return Err(Error::invalid(
                &name("values"),
                format!("{} entries", v.len()),
                &format!("one per state ({n})"),
            ));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::invalid(
                &format!("stages[{si}].values[{i}]"),
                v[i],
                "finite values",
            ));
        }
    }
    Ok(())
}
