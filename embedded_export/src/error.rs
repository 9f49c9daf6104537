//! The one error type of the reader.

use core::fmt;

/// Everything that can go wrong when opening a file or looking something up. Fieldless, so it
/// is `Copy` and costs one byte; [`Error::message`] gives a short description and
/// [`Error::name`] the variant's name.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Error {
    /// The bytes are shorter than the fixed part of the format or than the header's file size.
    Truncated,
    /// The first 8 bytes are not [`crate::MAGIC`].
    BadMagic,
    /// The format version is not [`crate::VERSION`] (version 1 files included: re-export them).
    UnsupportedVersion,
    /// The header size field is not [`crate::HEADER_SIZE`], or a reserved field is not zero.
    BadHeader,
    /// A flag bit this version does not define is set, or the flags contradict the stages.
    UnknownFlags,
    /// The CRC-32 trailer does not match the file.
    Checksum,
    /// An axis count, start, step or periodic flag that is not accepted.
    BadAxis,
    /// Grid dimensions out of the format's limits (row length n1 > 4096, N > 2^32 − 1) or a
    /// header state count N that disagrees with the axes.
    BadDimensions,
    /// A command count outside 1..=15 or a command that is not finite.
    BadCommands,
    /// A stage count of zero or too large, stage numbers not increasing, or a reserved field.
    BadStageTable,
    /// A section offset or length that points outside the file or is misaligned.
    OffsetOutOfRange,
    /// A block index that does not start at zero, decreases, or runs past the body.
    BadBlockIndex,
    /// Checkpoint segment lengths that run past their block.
    BadCheckpoints,
    /// A mixed table that is not strictly increasing, names a state outside the grid, or has a
    /// distribution whose units do not sum to [`crate::PROB_ONE`].
    BadMixedTable,
    /// A values section with a non-finite or negative scale or a non-finite offset.
    BadValues,
    /// A body bit stream that cannot be decoded (a lookup found it; `open` does not decode
    /// bodies).
    Corrupt,
    /// A state whose body symbol says "mixed" but that the stage's mixed table lacks.
    MixedMissing,
    /// A stage slot that is not below [`crate::PolicyFile::n_stages`].
    StageOutOfRange,
    /// A grid index or flat index outside the grid.
    IndexOutOfRange,
    /// A state coordinate that is NaN or infinite.
    NonFiniteState,
    /// The header's file size F is below the smallest file the format allows
    /// ([`crate::format::MIN_FILE_SIZE`]).
    BadFileSize,
    /// An Exp-Golomb order k of the run lengths above [`crate::format::MAX_LENGTH_K`].
    BadLengthCode,
    /// A checkpoint spacing R of 0 or above [`crate::format::max_checkpoint_rows`]`(n1)`: it
    /// bounds the rows a lookup decodes.
    BadCheckpointSpacing,
    /// A wind library's member or slice table that is not accepted (FORMAT.md, "Wind
    /// libraries"): no member, speeds not finite, negative or not increasing, slice indices
    /// that do not follow the members, a slice whose own file size is not its length, or a
    /// reserved field.
    BadLibrary,
    /// The slices of a wind library disagree in their axes ζ1 … ζ5, commands, flags or stage
    /// numbers, or one is a game policy.
    LibraryMismatch,
    /// A wind-speed estimate that is negative or not finite.
    BadWindSpeed,
}

impl Error {
    /// Every variant, in declaration order (the C interface numbers them 1, 2, … in this
    /// order; a test checks that the list is complete).
    pub const ALL: [Error; 26] = [
        Error::Truncated,
        Error::BadMagic,
        Error::UnsupportedVersion,
        Error::BadHeader,
        Error::UnknownFlags,
        Error::Checksum,
        Error::BadAxis,
        Error::BadDimensions,
        Error::BadCommands,
        Error::BadStageTable,
        Error::OffsetOutOfRange,
        Error::BadBlockIndex,
        Error::BadCheckpoints,
        Error::BadMixedTable,
        Error::BadValues,
        Error::Corrupt,
        Error::MixedMissing,
        Error::StageOutOfRange,
        Error::IndexOutOfRange,
        Error::NonFiniteState,
        Error::BadFileSize,
        Error::BadLengthCode,
        Error::BadCheckpointSpacing,
        Error::BadLibrary,
        Error::LibraryMismatch,
        Error::BadWindSpeed,
    ];

    /// A short, static description.
    pub const fn message(self) -> &'static str {
        match self {
            Error::Truncated => "file truncated",
            Error::BadMagic => "not a uavtrack policy file (bad magic)",
            Error::UnsupportedVersion => "unsupported format version (this reader reads version 2)",
            Error::BadHeader => "bad header size or reserved field",
            Error::UnknownFlags => "unknown or inconsistent flags",
            Error::Checksum => "checksum mismatch",
            Error::BadAxis => "bad grid axis",
            Error::BadDimensions => {
                "grid dimensions out of the format's limits (n1 <= 4096, N < 2^32) or N disagrees \
                 with the axes"
            }
            Error::BadCommands => "bad command table",
            Error::BadStageTable => "bad stage table",
            Error::OffsetOutOfRange => "section offset or length outside the file",
            Error::BadBlockIndex => "bad block index",
            Error::BadCheckpoints => "bad checkpoint index",
            Error::BadMixedTable => "bad mixed table",
            Error::BadValues => "bad values section",
            Error::Corrupt => "corrupt body",
            Error::MixedMissing => "mixed state missing from the mixed table",
            Error::StageOutOfRange => "stage slot out of range",
            Error::IndexOutOfRange => "state index out of range",
            Error::NonFiniteState => "state coordinate is not finite",
            Error::BadFileSize => "header file size below the format's minimum (233 bytes)",
            Error::BadLengthCode => "Exp-Golomb order k of the run lengths above 4",
            Error::BadCheckpointSpacing => {
                "checkpoint spacing R outside 1 ... floor(65535 / (9*n1 + 2)) (max 255)"
            }
            Error::BadLibrary => "bad wind-library member or slice table",
            Error::LibraryMismatch => {
                "wind-library slices disagree (axes, commands, flags or stages) or one is a game \
                 policy"
            }
            Error::BadWindSpeed => "wind-speed estimate is negative or not finite",
        }
    }

    /// The variant's name, for example `"Checksum"` or `"Truncated"`: a stable identifier of
    /// the kind of error (bindings expose it, say as an exception attribute).
    pub const fn name(self) -> &'static str {
        match self {
            Error::Truncated => "Truncated",
            Error::BadMagic => "BadMagic",
            Error::UnsupportedVersion => "UnsupportedVersion",
            Error::BadHeader => "BadHeader",
            Error::UnknownFlags => "UnknownFlags",
            Error::Checksum => "Checksum",
            Error::BadAxis => "BadAxis",
            Error::BadDimensions => "BadDimensions",
            Error::BadCommands => "BadCommands",
            Error::BadStageTable => "BadStageTable",
            Error::OffsetOutOfRange => "OffsetOutOfRange",
            Error::BadBlockIndex => "BadBlockIndex",
            Error::BadCheckpoints => "BadCheckpoints",
            Error::BadMixedTable => "BadMixedTable",
            Error::BadValues => "BadValues",
            Error::Corrupt => "Corrupt",
            Error::MixedMissing => "MixedMissing",
            Error::StageOutOfRange => "StageOutOfRange",
            Error::IndexOutOfRange => "IndexOutOfRange",
            Error::NonFiniteState => "NonFiniteState",
            Error::BadFileSize => "BadFileSize",
            Error::BadLengthCode => "BadLengthCode",
            Error::BadCheckpointSpacing => "BadCheckpointSpacing",
            Error::BadLibrary => "BadLibrary",
            Error::LibraryMismatch => "LibraryMismatch",
            Error::BadWindSpeed => "BadWindSpeed",
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl core::error::Error for Error {}

#[cfg(test)]
mod tests {
    use super::Error;

    #[test]
    fn names_are_the_variant_names() {
        for (i, e) in Error::ALL.into_iter().enumerate() {
            // An exhaustive match: a new variant fails to compile here until ALL lists it.
            let position = match e {
                Error::Truncated => 0,
                Error::BadMagic => 1,
                Error::UnsupportedVersion => 2,
                Error::BadHeader => 3,
                Error::UnknownFlags => 4,
                Error::Checksum => 5,
                Error::BadAxis => 6,
                Error::BadDimensions => 7,
                Error::BadCommands => 8,
                Error::BadStageTable => 9,
                Error::OffsetOutOfRange => 10,
                Error::BadBlockIndex => 11,
                Error::BadCheckpoints => 12,
                Error::BadMixedTable => 13,
                Error::BadValues => 14,
                Error::Corrupt => 15,
                Error::MixedMissing => 16,
                Error::StageOutOfRange => 17,
                Error::IndexOutOfRange => 18,
                Error::NonFiniteState => 19,
                Error::BadFileSize => 20,
                Error::BadLengthCode => 21,
                Error::BadCheckpointSpacing => 22,
                Error::BadLibrary => 23,
                Error::LibraryMismatch => 24,
                Error::BadWindSpeed => 25,
            };
            assert_eq!(position, i, "{e:?} out of place in Error::ALL");
            assert_eq!(e.name(), format!("{e:?}"));
            assert!(!e.message().is_empty());
            // The C interface's strerror returns these as C strings: plain ASCII.
            assert!(e.message().is_ascii(), "{e:?}");
        }
    }
}
