//! [`PolicyLibrary`]: a wind library (FORMAT.md, "Wind libraries", version 3), the policies
//! planned at several wind speeds W in one file, read in place like a policy file.
//!
//! A library holds K **members**, one per wind speed (strictly increasing), and each member
//! holds one **slice** per point of its wind-direction axis ζ6 (the wind's direction relative
//! to the target's heading, periodic): slice j of a member is the member's policy at ζ6 index j,
//! a complete version-2 policy file over ζ1 … ζ5. ζ6 is the slowest axis of a member's grid, so
//! slice j is exactly the states `j·N … (j+1)·N − 1` of its six-axis table. A member planned
//! without wind (W = 0) has one direction.
//!
//! Choosing a slice is the onboard use of the autopilot's wind estimate: the member nearest the
//! estimate's speed ([`PolicyLibrary::select`]), then ζ6 quantized on that member's axis as
//! every axis is (eq. 19). Nothing in the reader allocates or interprets physics: the caller
//! computes ζ (the ground-frame relative state for a member planned in wind; the state of
//! eqs 28–29 for a windless member, which is what the member was planned on).

use crate::bytes::{at, f32_at, u16_at, u32_at};
use crate::file::open::{preamble, read_axis, section, trailer_digest};
use crate::format::{self, library as hdr, member, slice};
use crate::types::{Action, Axis, Quantizer};
use crate::{Error, PolicyFile};

/// An opened wind library: a validated view over the bytes (nothing is copied or allocated).
///
/// `open` checks the library's header, checksum, member and slice tables, and opens every slice
/// as a policy file (its own checks and CRC-32), requiring all slices to agree on ζ1 … ζ5, the
/// commands, the flags and the stage numbers, and none to be a game policy.
#[derive(Debug, Clone, Copy)]
pub struct PolicyLibrary<'a> {
    data: &'a [u8],
    n_members: u32,
    n_slices: u32,
    slices_at: usize,
    data_end: usize,
}

/// One member: its wind speed and its wind-direction axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Member {
    /// The wind speed W the member was planned for (m/s).
    pub speed: f32,
    /// The ζ6 axis (rad): the wind's direction relative to the target's heading, periodic.
    pub directions: Axis,
    /// The index of the member's first slice (its slice j is `first_slice + j`).
    pub first_slice: u32,
}

impl<'a> PolicyLibrary<'a> {
    /// Opens and validates a library (see the type). Bytes past the header's file size are
    /// ignored.
    pub fn open(bytes: &'a [u8]) -> Result<Self, Error> {
        Self::open_impl(bytes, true)
    }

    /// [`PolicyLibrary::open`] without the CRC-32 checks (the library's and its slices'), for a
    /// table whose integrity is ensured otherwise; every structural check still runs.
    pub fn open_without_checksum(bytes: &'a [u8]) -> Result<Self, Error> {
        Self::open_impl(bytes, false)
    }

    fn open_impl(bytes: &'a [u8], check_crc: bool) -> Result<Self, Error> {
        // 1. Magic, sizes, version, checksum.
        let (data, data_end) = preamble(
            bytes,
            &format::LIBRARY_MAGIC,
            format::LIBRARY_VERSION,
            format::LIBRARY_HEADER_SIZE,
            format::MIN_LIBRARY_SIZE,
            check_crc,
        )?;
        // 2. Flags (none defined) and reserved fields.
        if u32_at(data, hdr::FLAGS)? != 0 {
            return Err(Error::UnknownFlags);
        }
        if u32_at(data, hdr::RESERVED0)? != 0 || u32_at(data, hdr::RESERVED1)? != 0 {
            return Err(Error::BadHeader);
        }
        // 3. Counts and the tables' extent.
        let n_members = u16_at(data, hdr::N_MEMBERS)? as u32;
        let n_slices = u16_at(data, hdr::N_SLICES)? as u32;
        if n_members == 0 || n_members > format::MAX_MEMBERS || n_slices < n_members {
            return Err(Error::BadLibrary);
        }
        let slices_at = at(
            format::LIBRARY_HEADER_SIZE,
            n_members as usize,
            format::MEMBER_RECORD_SIZE,
        )?;
        let data_start = at(slices_at, n_slices as usize, format::SLICE_RECORD_SIZE)?;
        if data_start > data_end {
            return Err(Error::OffsetOutOfRange);
        }
        let lib = PolicyLibrary {
            data,
            n_members,
            n_slices,
            slices_at,
            data_end,
        };
        // 4. Members, in order: speed finite, >= 0 and increasing; the slice chain; the ζ6 axis
        // (an axis record, periodic); reserved fields.
        let mut next_slice = 0u32;
        let mut last_speed = None;
        for m in 0..n_members as usize {
            let b = at(format::LIBRARY_HEADER_SIZE, m, format::MEMBER_RECORD_SIZE)?;
            let w = f32_at(data, b + member::SPEED)?;
            if !w.is_finite() || w < 0.0 || last_speed.is_some_and(|p| w <= p) {
                return Err(Error::BadLibrary);
            }
            last_speed = Some(w);
            if u32_at(data, b + member::FIRST_SLICE)? != next_slice
                || u32_at(data, b + member::RESERVED0)? != 0
                || u32_at(data, b + member::RESERVED1)? != 0
            {
                return Err(Error::BadLibrary);
            }
            let (axis, _) = read_axis(data, b + member::DIRECTIONS)?;
            if !axis.periodic {
                return Err(Error::BadAxis);
            }
            next_slice = next_slice.saturating_add(axis.count);
        }
        if next_slice != n_slices {
            return Err(Error::BadLibrary);
        }
        // 5. Slices, in order: placement (4-aligned, in the data area), a policy file whose own
        // size is the slice's length, agreeing with slice 0.
        let mut first: Option<PolicyFile<'a>> = None;
        for s in 0..n_slices as usize {
            let f = lib.slice_file(s, data_start, check_crc, true)?;
            match &first {
                None => {
                    if f.has_mixed() {
                        return Err(Error::LibraryMismatch);
                    }
                    first = Some(f);
                }
                Some(f0) => {
                    if !agree(f0, &f) {
                        return Err(Error::LibraryMismatch);
                    }
                }
            }
        }
        Ok(lib)
    }

    /// Slice `s` (0 … n_slices − 1 over all members) as a policy file, placed within
    /// [data_start, T], 4-aligned, its own file size equal to its length.
    /// With `full`, every check of `open` (the CRC-32 too with `check_crc`); without, the slice
    /// was opened in full by the library's `open` and only its fixed tables are parsed again.
    fn slice_file(
        &self,
        s: usize,
        data_start: usize,
        check_crc: bool,
        full: bool,
    ) -> Result<PolicyFile<'a>, Error> {
        let r = at(self.slices_at, s, format::SLICE_RECORD_SIZE)?;
        let off = u32_at(self.data, r + slice::OFFSET)? as u64;
        let len = u32_at(self.data, r + slice::LENGTH)? as u64;
        let align = format::SECTION_ALIGN as u64;
        let (lo, hi) = section(off, len, data_start, self.data_end, align)?;
        let bytes = self.data.get(lo..hi).ok_or(Error::OffsetOutOfRange)?;
        let f = match (full, check_crc) {
            (true, true) => PolicyFile::open(bytes)?,
            (true, false) => PolicyFile::open_without_checksum(bytes)?,
            (false, _) => PolicyFile::reopen(bytes)?,
        };
        if f.file_size() != bytes.len() {
            return Err(Error::BadLibrary);
        }
        Ok(f)
    }

    // -- what the library holds -----------------------------------------------------------

    /// The format version (always [`crate::format::LIBRARY_VERSION`] for an opened library).
    pub fn version(&self) -> u16 {
        format::LIBRARY_VERSION
    }

    /// The library's bytes (exactly the header's file size).
    pub fn bytes(&self) -> &'a [u8] {
        self.data
    }

    /// The library's size in bytes.
    pub fn file_size(&self) -> usize {
        self.data.len()
    }

    /// Number of members (wind speeds).
    pub fn n_members(&self) -> usize {
        self.n_members as usize
    }

    /// Number of slices over all members.
    pub fn n_slices(&self) -> usize {
        self.n_slices as usize
    }

    /// Member `m` (0 … n_members − 1), or `None` past the end.
    pub fn member(&self, m: usize) -> Option<Member> {
        if m >= self.n_members as usize {
            return None;
        }
        let b = at(format::LIBRARY_HEADER_SIZE, m, format::MEMBER_RECORD_SIZE).ok()?;
        let speed = f32_at(self.data, b + member::SPEED).ok()?;
        let first_slice = u32_at(self.data, b + member::FIRST_SLICE).ok()?;
        let (directions, _) = read_axis(self.data, b + member::DIRECTIONS).ok()?;
        Some(Member {
            speed,
            directions,
            first_slice,
        })
    }

    /// The wind speed of member `m` (m/s), or `None` past the end. Reads the one field (the
    /// speed search of [`select`](Self::select) calls it per comparison).
    pub fn speed(&self, m: usize) -> Option<f32> {
        if m >= self.n_members as usize {
            return None;
        }
        let b = at(format::LIBRARY_HEADER_SIZE, m, format::MEMBER_RECORD_SIZE).ok()?;
        f32_at(self.data, b + member::SPEED).ok()
    }

    /// The library's digest (the trailer's 32 bytes; uavtrack writes the SHA-256 of the
    /// members' config digests in member order), all zeros when none was recorded.
    pub fn config_digest(&self) -> [u8; format::DIGEST_SIZE] {
        trailer_digest(self.data, self.data_end)
    }

    // -- choosing a slice -------------------------------------------------------------------

    /// The member for a wind-speed estimate (m/s): the nearest speed, the lower one on a tie
    /// (distances in f64 of the f32 inputs). A negative or non-finite estimate is
    /// [`Error::BadWindSpeed`]. At most ⌈log2 K⌉ + 1 comparisons.
    pub fn select(&self, wind_speed: f32) -> Result<usize, Error> {
        if !wind_speed.is_finite() || wind_speed < 0.0 {
            return Err(Error::BadWindSpeed);
        }
        let w = wind_speed as f64;
        let speed = |m: usize| -> Result<f64, Error> {
            self.speed(m).map(f64::from).ok_or(Error::BadLibrary)
        };
        // The first member whose speed is >= w (binary search over increasing speeds).
        let (mut lo, mut hi) = (0usize, self.n_members as usize);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if speed(mid)? < w {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        let k = self.n_members as usize;
        if lo == 0 {
            return Ok(0);
        }
        if lo >= k {
            return Ok(k - 1);
        }
        let (below, above) = (speed(lo - 1)?, speed(lo)?);
        Ok(if w - below <= above - w { lo - 1 } else { lo })
    }

    /// The ζ6 index of member `m` for the wind direction `zeta6` (rad, relative to the target's
    /// heading): eq. (19) on the member's periodic axis, in f32 as on every axis.
    pub fn direction_index(&self, m: usize, zeta6: f32) -> Result<u32, Error> {
        if m >= self.n_members as usize {
            return Err(Error::IndexOutOfRange);
        }
        let b = at(format::LIBRARY_HEADER_SIZE, m, format::MEMBER_RECORD_SIZE)?;
        let (_, q): (Axis, Quantizer) = read_axis(self.data, b + member::DIRECTIONS)?;
        q.quantize(zeta6)
    }

    /// Slice `j` of member `m` as a policy file. `open` checked every slice in full (its CRC-32
    /// and every stage, block and segment record) on these same bytes, so this parses only the
    /// slice's fixed tables again: O(5 + |C|) reads, whatever the grid.
    pub fn slice(&self, m: usize, j: u32) -> Result<PolicyFile<'a>, Error> {
        let mem = self.member(m).ok_or(Error::IndexOutOfRange)?;
        if j >= mem.directions.count {
            return Err(Error::IndexOutOfRange);
        }
        let data_start = at(
            self.slices_at,
            self.n_slices as usize,
            format::SLICE_RECORD_SIZE,
        )?;
        let s = mem
            .first_slice
            .checked_add(j)
            .ok_or(Error::IndexOutOfRange)?;
        self.slice_file(s as usize, data_start, false, false)
    }

    /// The member, ζ6 index and slice for a wind estimate: [`select`](Self::select) by speed,
    /// then [`direction_index`](Self::direction_index), then [`slice`](Self::slice).
    pub fn select_slice(
        &self,
        wind_speed: f32,
        zeta6: f32,
    ) -> Result<(usize, u32, PolicyFile<'a>), Error> {
        let m = self.select(wind_speed)?;
        let j = self.direction_index(m, zeta6)?;
        Ok((m, j, self.slice(m, j)?))
    }

    /// The action at stage slot `slot` for a wind estimate of speed `wind_speed` (m/s) and
    /// ζ = (ζ1 … ζ5, ζ6): the member nearest the speed, its slice at ζ6, and that slice's
    /// lookup of ζ1 … ζ5 (FORMAT.md, "Choosing a slice": the slice's fixed tables parsed
    /// again, then at most R rows of one block).
    pub fn lookup(&self, slot: usize, wind_speed: f32, zeta: [f32; 6]) -> Result<Action, Error> {
        let [z1, z2, z3, z4, z5, z6] = zeta;
        for z in zeta {
            if !z.is_finite() {
                return Err(Error::NonFiniteState);
            }
        }
        let (_, _, f) = self.select_slice(wind_speed, z6)?;
        f.lookup(slot, [z1, z2, z3, z4, z5])
    }

    /// Decodes every body of every slice once ([`PolicyFile::validate`] of each): after it
    /// succeeds, no lookup of a finite ζ and valid estimate at an in-range slot fails.
    pub fn validate(&self) -> Result<(), Error> {
        for m in 0..self.n_members as usize {
            let mem = self.member(m).ok_or(Error::BadLibrary)?;
            for j in 0..mem.directions.count {
                self.slice(m, j)?.validate()?;
            }
        }
        Ok(())
    }
}

/// Whether two slices agree on everything a library requires to be shared.
pub(crate) fn agree(a: &PolicyFile<'_>, b: &PolicyFile<'_>) -> bool {
    let same_axes = a.axes().iter().zip(b.axes().iter()).all(|(x, y)| {
        x.count == y.count
            && x.periodic == y.periodic
            && x.start.to_bits() == y.start.to_bits()
            && x.step.to_bits() == y.step.to_bits()
    });
    if !same_axes
        || a.flags() != b.flags()
        || a.n_commands() != b.n_commands()
        || a.n_stages() != b.n_stages()
        || b.has_mixed()
    {
        return false;
    }
    let same_commands = (0..a.n_commands())
        .all(|i| a.command_rad(i).map(f32::to_bits) == b.command_rad(i).map(f32::to_bits));
    let same_stages = (0..a.n_stages()).all(|s| {
        let (x, y) = (a.stage(s), b.stage(s));
        matches!((x, y), (Ok(x), Ok(y)) if x.number == y.number)
    });
    same_commands && same_stages
}
