//! The errors of the encoder.

use alloc::vec::Vec;
use core::fmt;

use super::{max_axis_count, AXIS_NAMES};
use crate::format::{MAX_COMMANDS, MAX_LENGTH_K, MAX_SEGMENT_BITS, MAX_STAGES};
use crate::MIXED_ACTION;

/// Why [`super::encode`] refused its input. Each variant names the offending argument, holds
/// the value, and its message says what is accepted (the messages reach users verbatim).
/// Indices `axis` and `stage` are positions in [`super::EncodeInput::axes`] and
/// [`super::EncodeInput::stages`].
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq)]
pub enum EncodeError {
    /// An axis with no points, or more than [`max_axis_count`] (a u64 so that any count a
    /// caller holds can be reported).
    AxisCount {
        /// The axis (0 … 4).
        axis: usize,
        /// Its count.
        count: u64,
    },
    /// An axis start or step that is not finite once rounded to f32.
    AxisNotFinite {
        /// The axis (0 … 4).
        axis: usize,
        /// Its start.
        start: f64,
        /// Its step.
        step: f64,
    },
    /// A step that is not > 0 in f32 on an axis with more than one point or a periodic one.
    AxisStep {
        /// The axis (0 … 4).
        axis: usize,
        /// Its step.
        step: f64,
    },
    /// More states than u32 flat indices address.
    TooManyStates {
        /// The product of the axis counts so far.
        at_least: u64,
    },
    /// No roll command, or more than [`MAX_COMMANDS`].
    CommandCount {
        /// The number of commands given.
        count: usize,
    },
    /// A command that is not finite once rounded to f32.
    CommandNotFinite {
        /// Its position in C.
        index: usize,
        /// The command (rad).
        value: f64,
    },
    /// No stage, or more than [`MAX_STAGES`].
    StageCount {
        /// The number of stages given.
        count: usize,
    },
    /// A stage number not above the previous stage's.
    StageOrder {
        /// The stage.
        stage: usize,
        /// Its stage number.
        number: u32,
        /// The previous stage's number.
        previous: u32,
    },
    /// An action table whose length is not the number of states.
    ActionsLength {
        /// The stage.
        stage: usize,
        /// Its length.
        len: usize,
        /// The number of states.
        n_states: usize,
    },
    /// An action that is neither a command index nor [`MIXED_ACTION`].
    BadAction {
        /// The stage.
        stage: usize,
        /// The state (flat index).
        state: usize,
        /// Its action.
        action: u8,
        /// |C|.
        n_commands: usize,
    },
    /// Mixed states that do not strictly increase.
    MixedOrder {
        /// The stage.
        stage: usize,
        /// The position in the stage's mixed states.
        index: usize,
        /// The state there.
        state: u32,
    },
    /// A mixed state whose action is not [`MIXED_ACTION`] (or one listed out of order).
    MixedNotMixed {
        /// The stage.
        stage: usize,
        /// The position in the stage's mixed states.
        index: usize,
        /// The state there.
        state: u32,
    },
    /// A state whose action is [`MIXED_ACTION`] that the mixed states lack.
    MixedMissing {
        /// The stage.
        stage: usize,
        /// The number of mixed states given.
        n_mixed: usize,
        /// The first state missing.
        state: usize,
    },
    /// Mixed probabilities that are not (M, |C|).
    MixedProbsLength {
        /// The stage.
        stage: usize,
        /// The number of probabilities given.
        len: usize,
        /// M.
        n_mixed: usize,
        /// |C|.
        n_commands: usize,
    },
    /// A row of mixed probabilities that is not a distribution over C.
    BadDistribution {
        /// The stage.
        stage: usize,
        /// The row (position in the stage's mixed states).
        index: usize,
        /// The row's entries.
        row: Vec<f32>,
    },
    /// A values table whose length is not the number of states.
    ValuesLength {
        /// The stage.
        stage: usize,
        /// Its length.
        len: usize,
        /// The number of states.
        n_states: usize,
    },
    /// A value that is not finite.
    ValueNotFinite {
        /// The stage.
        stage: usize,
        /// The state (flat index).
        state: usize,
        /// The value.
        value: f32,
    },
    /// A checkpoint spacing outside 1..=`max` for this row length.
    CheckpointRows {
        /// The spacing asked for.
        value: u32,
        /// The largest the row length allows
        /// ([`crate::format::max_checkpoint_rows`]).
        max: u32,
        /// The row length n1.
        row_len: u32,
    },
    /// An Exp-Golomb parameter above [`MAX_LENGTH_K`].
    LengthK {
        /// The parameter asked for.
        value: u32,
    },
    /// A file that would exceed 4 GiB (the format's offsets are u32).
    FileTooLarge {
        /// Its size in bytes.
        bytes: usize,
    },
    /// A wind library of no member, more than [`crate::format::MAX_MEMBERS`], or more than
    /// 65535 slices in all.
    LibraryMembers {
        /// The number of members given.
        count: usize,
        /// The number of slices given over all members.
        slices: usize,
    },
    /// A member speed that is not finite, negative, or not above the previous member's.
    LibrarySpeed {
        /// The member (position in the input).
        member: usize,
        /// Its speed (m/s).
        speed: f32,
    },
    /// A member whose wind-direction axis is not a valid periodic axis, or whose slice count
    /// is not the axis' count.
    LibraryDirections {
        /// The member.
        member: usize,
        /// The axis' count.
        count: u32,
        /// Its step (rad).
        step: f64,
        /// Whether it is periodic.
        periodic: bool,
        /// The slices given.
        slices: usize,
    },
    /// The library the encoder assembled does not open with the reader (an encoder bug: every
    /// input rule was checked before).
    LibraryInvalid {
        /// What the reader says.
        error: crate::Error,
    },
    /// A slice that is not a policy file the reader opens, or that disagrees with the first
    /// slice (axes ζ1 … ζ5, commands, flags, stage numbers) or is a game policy.
    LibrarySlice {
        /// The member.
        member: usize,
        /// The slice's direction index.
        direction: usize,
        /// What the reader says.
        error: crate::Error,
    },
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use EncodeError as E;
        let axis = |a: usize| AXIS_NAMES.get(a).copied().unwrap_or("?");
        match self {
            E::AxisCount { axis: a, count } => write!(
                f,
                "axes[{a}] ({}).count = {count}: 1..={}",
                axis(*a),
                max_axis_count(*a)
            ),
            E::AxisNotFinite {
                axis: a,
                start,
                step,
            } => write!(
                f,
                "axes[{a}] ({}) = start {start}, step {step}: finite values within the f32 range",
                axis(*a)
            ),
            E::AxisStep { axis: a, step } => write!(
                f,
                "axes[{a}] ({}).step = {step}: > 0 (and not below the f32 range) when count > 1 \
                 or the axis is periodic",
                axis(*a)
            ),
            E::TooManyStates { at_least } => write!(
                f,
                "axes = at least {at_least} states: at most 2^32 - 1 states (flat indices are \
                 u32)"
            ),
            E::CommandCount { count } => write!(
                f,
                "commands = {count} commands: 1..={MAX_COMMANDS} roll commands"
            ),
            E::CommandNotFinite { index, value } => {
                write!(f, "commands[{index}] = {value}: a finite angle in rad")
            }
            E::StageCount { count } => {
                write!(f, "stages = {count} stages: 1..={MAX_STAGES} stages")
            }
            E::StageOrder {
                stage,
                number,
                previous,
            } => write!(
                f,
                "stages[{stage}].stage = {number}: stage numbers strictly increasing (after \
                 {previous})"
            ),
            E::ActionsLength {
                stage,
                len,
                n_states,
            } => write!(
                f,
                "stages[{stage}].actions = {len} entries: one per state ({n_states})"
            ),
            E::BadAction {
                stage,
                state,
                action,
                n_commands,
            } => write!(
                f,
                "stages[{stage}].actions[{state}] = {action}: a command index 0..{n_commands} or \
                 {MIXED_ACTION} (mixed)"
            ),
            E::MixedOrder {
                stage,
                index,
                state,
            } => write!(
                f,
                "stages[{stage}].mixed_states[{index}] = {state}: strictly increasing flat indices"
            ),
            E::MixedNotMixed {
                stage,
                index,
                state,
            } => write!(
                f,
                "stages[{stage}].mixed_states[{index}] = {state}: exactly the states whose action \
                 is {MIXED_ACTION} (mixed), in increasing order"
            ),
            E::MixedMissing {
                stage,
                n_mixed,
                state,
            } => write!(
                f,
                "stages[{stage}].mixed_states = {n_mixed} states, without state {state}: every \
                 state whose action is {MIXED_ACTION} (mixed)"
            ),
            E::MixedProbsLength {
                stage,
                len,
                n_mixed,
                n_commands,
            } => write!(
                f,
                "stages[{stage}].mixed_probs = {len} entries: (M, |C|) = ({n_mixed}, \
                 {n_commands}) probabilities"
            ),
            E::BadDistribution { stage, index, row } => write!(
                f,
                "stages[{stage}].mixed_probs[{index}] = {row:?}: a distribution over C: entries \
                 >= 0 summing to 1 (within 1e-3)"
            ),
            E::ValuesLength {
                stage,
                len,
                n_states,
            } => write!(
                f,
                "stages[{stage}].values = {len} entries: one per state ({n_states})"
            ),
            E::ValueNotFinite {
                stage,
                state,
                value,
            } => write!(
                f,
                "stages[{stage}].values[{state}] = {value}: finite values"
            ),
            E::CheckpointRows {
                value,
                max,
                row_len,
            } => write!(
                f,
                "options.checkpoint_rows = {value}: 1..={max} for rows of {row_len} states (a \
                 segment of R rows must fit in {MAX_SEGMENT_BITS} bits)"
            ),
            E::LengthK { value } => {
                write!(f, "options.length_k = {value}: 0..={MAX_LENGTH_K}")
            }
            E::FileTooLarge { bytes } => write!(
                f,
                "policy = {bytes} bytes: the format's offsets are u32, so a file is at most 4 \
                 GiB: < 4 GiB"
            ),
            E::LibraryMembers { count, slices } => write!(
                f,
                "members = {count} members with {slices} slices: 1..={} members and at most \
                 65535 slices",
                crate::format::MAX_MEMBERS
            ),
            E::LibrarySpeed { member, speed } => write!(
                f,
                "members[{member}].speed = {speed} m/s: finite, >= 0 and above the previous \
                 member's (strictly increasing)"
            ),
            E::LibraryDirections {
                member,
                count,
                step,
                periodic,
                slices,
            } => write!(
                f,
                "members[{member}].directions = {count} points of step {step} rad (periodic: \
                 {periodic}) with {slices} slices: a periodic axis of >= 1 points, step > 0, and \
                 one slice per point"
            ),
            E::LibraryInvalid { error } => write!(
                f,
                "the assembled library: {error}: a library the reader opens (an encoder bug; \
                 please report it)"
            ),
            E::LibrarySlice {
                member,
                direction,
                error,
            } => write!(
                f,
                "members[{member}].slices[{direction}]: {error}: a version-2 policy file of a \
                 stochastic policy whose axes, commands, flags and stages equal the first slice's"
            ),
        }
    }
}

impl core::error::Error for EncodeError {}
