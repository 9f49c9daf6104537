//! Bounds-checked little-endian reads: every read goes through `get`, so no byte string can
//! make them panic.

use crate::Error;

#[inline]
fn array<const N: usize>(b: &[u8], at: usize) -> Result<[u8; N], Error> {
    match b.get(at..).and_then(|s| s.first_chunk::<N>()) {
        Some(a) => Ok(*a),
        None => Err(Error::Truncated),
    }
}

#[inline]
pub(crate) fn u8_at(b: &[u8], at: usize) -> Result<u8, Error> {
    b.get(at).copied().ok_or(Error::Truncated)
}

#[inline]
pub(crate) fn u16_at(b: &[u8], at: usize) -> Result<u16, Error> {
    array::<2>(b, at).map(u16::from_le_bytes)
}

#[inline]
pub(crate) fn u32_at(b: &[u8], at: usize) -> Result<u32, Error> {
    array::<4>(b, at).map(u32::from_le_bytes)
}

#[inline]
pub(crate) fn f32_at(b: &[u8], at: usize) -> Result<f32, Error> {
    array::<4>(b, at).map(f32::from_le_bytes)
}

#[inline]
pub(crate) fn f64_at(b: &[u8], at: usize) -> Result<f64, Error> {
    array::<8>(b, at).map(f64::from_le_bytes)
}

/// `base + i·size` with overflow reported as an out-of-range offset.
#[inline]
pub(crate) fn at(base: usize, i: usize, size: usize) -> Result<usize, Error> {
    i.checked_mul(size)
        .and_then(|x| x.checked_add(base))
        .ok_or(Error::OffsetOutOfRange)
}
