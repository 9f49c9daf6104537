//! The encoder of wind libraries (FORMAT.md, "Wind libraries"): [`encode_library`] puts the
//! slices of each member (version-2 policy files that [`super::encode`] wrote, one per point of
//! the member's wind-direction axis) behind a member and a slice table, and seals them with a
//! digest and a CRC-32. It checks its input with the reader's own rules and opens its output
//! with [`crate::PolicyLibrary::open`] before returning it.

use alloc::vec::Vec;

use super::EncodeError;
use crate::format::{self as pf, library as hdr, member, slice};
use crate::{Axis, PolicyFile, PolicyLibrary};

/// One member of a wind library.
#[derive(Debug, Clone, Copy)]
pub struct LibraryMember<'a> {
    /// The wind speed W the member was planned for (m/s): finite, >= 0, strictly increasing
    /// over the members.
    pub speed: f32,
    /// The ζ6 axis (rad): the wind's direction relative to the target's heading; periodic
    /// (one point, for a member planned without wind).
    pub directions: Axis,
    /// One policy file per point of `directions`, in order: slice j holds the member's states
    /// whose ζ6 index is j (ζ6 is the slowest axis).
    pub slices: &'a [&'a [u8]],
}

fn put_u16(out: &mut [u8], at: usize, v: u16) {
    if let Some(d) = out.get_mut(at..at + 2) {
        d.copy_from_slice(&v.to_le_bytes());
    }
}

fn put_u32(out: &mut [u8], at: usize, v: u32) {
    if let Some(d) = out.get_mut(at..at + 4) {
        d.copy_from_slice(&v.to_le_bytes());
    }
}

fn put_f64(out: &mut [u8], at: usize, v: f64) {
    if let Some(d) = out.get_mut(at..at + 8) {
        d.copy_from_slice(&v.to_le_bytes());
    }
}

/// The bytes of a wind library of `members`, with `digest` in its trailer (uavtrack writes the
/// SHA-256 of the members' config digests in member order; all zeros: none recorded).
pub fn encode_library(
    members: &[LibraryMember<'_>],
    digest: [u8; pf::DIGEST_SIZE],
) -> Result<Vec<u8>, EncodeError> {
    let n_slices: usize = members.iter().map(|m| m.slices.len()).sum();
    if members.is_empty() || members.len() > pf::MAX_MEMBERS as usize || n_slices > 65_535 {
        return Err(EncodeError::LibraryMembers {
            count: members.len(),
            slices: n_slices,
        });
    }
    // The members' own rules, then every slice against the first (the reader's checks, so
    // that the message names the member and direction).
    let mut first: Option<PolicyFile<'_>> = None;
    let mut last_speed: Option<f32> = None;
    for (mi, m) in members.iter().enumerate() {
        if !m.speed.is_finite() || m.speed < 0.0 || last_speed.is_some_and(|p| m.speed <= p) {
            return Err(EncodeError::LibrarySpeed {
                member: mi,
                speed: m.speed,
            });
        }
        last_speed = Some(m.speed);
        let d = m.directions;
        let (s32, h32) = (d.start as f32, d.step as f32);
        if d.count == 0
            || !d.periodic
            || !s32.is_finite()
            || !h32.is_finite()
            || h32 <= 0.0
            || d.count as usize != m.slices.len()
        {
            return Err(EncodeError::LibraryDirections {
                member: mi,
                count: d.count,
                step: d.step,
                periodic: d.periodic,
                slices: m.slices.len(),
            });
        }
        for (j, bytes) in m.slices.iter().enumerate() {
            let bad = |error| EncodeError::LibrarySlice {
                member: mi,
                direction: j,
                error,
            };
            let f = PolicyFile::open(bytes).map_err(bad)?;
            if f.file_size() != bytes.len() {
                return Err(bad(crate::Error::BadLibrary));
            }
            if f.has_mixed() {
                return Err(bad(crate::Error::LibraryMismatch));
            }
            match &first {
                None => first = Some(f),
                Some(f0) => {
                    if !crate::library::agree(f0, &f) {
                        return Err(bad(crate::Error::LibraryMismatch));
                    }
                }
            }
        }
    }

    // Layout: header, member table, slice table, the slices (4-aligned), the trailer.
    let slices_at = pf::LIBRARY_HEADER_SIZE + members.len() * pf::MEMBER_RECORD_SIZE;
    let mut at = slices_at + n_slices * pf::SLICE_RECORD_SIZE;
    let mut places = Vec::with_capacity(n_slices);
    for m in members {
        for s in m.slices {
            at = pf::align(at);
            places.push((at, s.len()));
            at += s.len();
        }
    }
    let trailer = pf::align(at);
    let size = trailer + pf::TRAILER_SIZE;
    if size > u32::MAX as usize {
        return Err(EncodeError::FileTooLarge { bytes: size });
    }
    let mut out = alloc::vec![0u8; size];
    if let Some(d) = out.get_mut(..pf::LIBRARY_MAGIC.len()) {
        d.copy_from_slice(&pf::LIBRARY_MAGIC);
    }
    put_u16(&mut out, hdr::VERSION, pf::LIBRARY_VERSION);
    put_u16(&mut out, hdr::HEADER_SIZE, pf::LIBRARY_HEADER_SIZE as u16);
    put_u32(&mut out, hdr::FILE_SIZE, size as u32);
    put_u16(&mut out, hdr::N_MEMBERS, members.len() as u16);
    put_u16(&mut out, hdr::N_SLICES, n_slices as u16);
    let mut first_slice = 0u32;
    for (mi, m) in members.iter().enumerate() {
        let b = pf::LIBRARY_HEADER_SIZE + mi * pf::MEMBER_RECORD_SIZE;
        if let Some(d) = out.get_mut(b + member::SPEED..b + member::SPEED + 4) {
            d.copy_from_slice(&m.speed.to_le_bytes());
        }
        put_u32(&mut out, b + member::FIRST_SLICE, first_slice);
        let a = b + member::DIRECTIONS;
        put_u32(&mut out, a + pf::axis::COUNT, m.directions.count);
        put_u32(&mut out, a + pf::axis::FLAGS, pf::AXIS_PERIODIC);
        put_f64(&mut out, a + pf::axis::START, m.directions.start);
        put_f64(&mut out, a + pf::axis::STEP, m.directions.step);
        first_slice += m.directions.count;
    }
    let all = members.iter().flat_map(|m| m.slices.iter());
    for (s, (bytes, &(off, len))) in all.zip(places.iter()).enumerate() {
        let r = slices_at + s * pf::SLICE_RECORD_SIZE;
        put_u32(&mut out, r + slice::OFFSET, off as u32);
        put_u32(&mut out, r + slice::LENGTH, len as u32);
        if let Some(d) = out.get_mut(off..off + len) {
            d.copy_from_slice(bytes);
        }
    }
    if let Some(d) = out.get_mut(trailer..trailer + pf::DIGEST_SIZE) {
        d.copy_from_slice(&digest);
    }
    let crc_at = size - pf::CHECKSUM_SIZE;
    let crc = out.get(..crc_at).map(crate::crc32).unwrap_or(0);
    put_u32(&mut out, crc_at, crc);
    // The reader's verdict on the result (every check above is one of its own).
    PolicyLibrary::open(&out).map_err(|error| EncodeError::LibraryInvalid { error })?;
    Ok(out)
}
