//! C ABI of the `uavtrack-policy` reader: a static library with the hand-kept header
//! `include/uavtrack_policy.h`, for autopilot code written in C or C++.
//!
//! * `no_std`, no allocation: the caller owns the file's bytes (flash or RAM) and a
//!   [`uavtrack_policy_t`] (a plain struct, about 0.5 KiB, on the stack or static). `open`
//!   parses and validates the header once and keeps the parsed reader inside that struct, so a
//!   lookup costs what [`PolicyFile::lookup`] costs (no re-parsing, no checksum).
//! * No panic crosses the boundary: the reader is panic-free, this crate denies indexing,
//!   `unwrap`, `expect` and `panic!`, and null pointers or an unopened struct give an error
//!   code. The `#[panic_handler]` that a `no_std` static library must define is therefore never
//!   reached; it loops (there is no unwinding without std).
//! * Error codes: 0 is success, 1 … 26 mirror [`Error`] (in its declaration order), 100 and up
//!   are the ABI's own (null pointer, not opened, no values, buffer too small).
//!
//! Safety contract (stated in the header): every pointer is either null (an error) or valid for
//! what the function reads or writes; the bytes given to `open` stay valid and unchanged while
//! the struct is used.

#![cfg_attr(not(test), no_std)]
#![allow(non_camel_case_types)]
#![deny(missing_docs)]
#![deny(
    clippy::indexing_slicing,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::unreachable,
    clippy::todo
)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::indexing_slicing))]

// The library uses only `core`. On a target whose panic strategy is abort (every bare-metal
// target: thumbv7em-none-eabihf, riscv32imac-unknown-none-elf, …) it is a pure no_std static
// library with the `#[panic_handler]` below. On a hosted target that unwinds (x86_64 Linux,
// where the workspace's test builds run), rustc refuses a no_std static library ("unwinding
// panics are not supported without std"; core is precompiled with panic = "unwind", and a
// per-package `panic = "abort"` profile is not allowed), so there std is linked for its panic
// runtime only.
#[cfg(all(not(test), panic = "unwind"))]
extern crate std;

use core::ffi::{c_char, c_int, CStr};
use core::mem::{align_of, size_of};
use uavtrack_policy::{Action, Error, PolicyFile, PolicyLibrary, MAX_COMMANDS};

/// 64-bit words of [`uavtrack_policy_t::reader`] (`UAVTRACK_POLICY_READER_WORDS`).
pub const READER_WORDS: usize = 64;
/// [`uavtrack_policy_t::state`] of an opened struct (private to the library).
pub const STATE_OPEN: u32 = 0x5541_5650; // "UAVP"
/// Bytes of the config digest (`UAVTRACK_POLICY_DIGEST_SIZE`).
pub const DIGEST_SIZE: usize = uavtrack_policy::format::DIGEST_SIZE;
/// The command code of a mixed state (`UAVTRACK_POLICY_MIXED`).
pub const MIXED: u8 = uavtrack_policy::MIXED_ACTION;

/// 64-bit words of [`uavtrack_library_t::reader`] (`UAVTRACK_LIBRARY_READER_WORDS`).
pub const LIBRARY_READER_WORDS: usize = 8;
/// [`uavtrack_library_t::state`] of an opened struct (private to the library).
pub const STATE_LIBRARY_OPEN: u32 = 0x5541_564C; // "UAVL"

const _: () = assert!(size_of::<PolicyLibrary<'static>>() <= 8 * LIBRARY_READER_WORDS);
const _: () = assert!(align_of::<PolicyLibrary<'static>>() <= align_of::<u64>());
const _: () = assert!(size_of::<PolicyFile<'static>>() <= 8 * READER_WORDS);
const _: () = assert!(align_of::<PolicyFile<'static>>() <= align_of::<u64>());

/// An opened policy over caller-owned bytes (`uavtrack_policy_t` in the header). The caller
/// allocates it (stack, static, anywhere); `uavtrack_policy_open` fills it. It holds no pointer
/// into itself, so it may be copied.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct uavtrack_policy_t {
    /// The file's first byte (as given to `open`).
    pub data: *const u8,
    /// The file's size (the header's file size; bytes past it are ignored).
    pub len: usize,
    /// [`STATE_OPEN`] once opened.
    pub state: u32,
    /// Zero.
    pub reserved: u32,
    /// The parsed reader (private to the library).
    pub reader: [u64; READER_WORDS],
}

/// An opened wind library over caller-owned bytes (`uavtrack_library_t` in the header), filled
/// by `uavtrack_library_open`; like [`uavtrack_policy_t`] it may be copied.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct uavtrack_library_t {
    /// The library's first byte (as given to `open`).
    pub data: *const u8,
    /// The library's size (the header's file size; bytes past it are ignored).
    pub len: usize,
    /// Private: [`STATE_LIBRARY_OPEN`] once opened.
    pub state: u32,
    /// Private: zero.
    pub reserved: u32,
    /// Private: the parsed header.
    pub reader: [u64; LIBRARY_READER_WORDS],
}

/// Error codes (`uavtrack_policy_error_t`).
mod code {
    pub const OK: i32 = 0;
    pub const NULL_POINTER: i32 = 100;
    pub const NOT_OPEN: i32 = 101;
    pub const NO_VALUES: i32 = 102;
    pub const BUFFER_TOO_SMALL: i32 = 103;
    pub const UNKNOWN: i32 = 199;
}

/// The C code of a reader error.
fn error_code(e: Error) -> i32 {
    match e {
        Error::Truncated => 1,
        Error::BadMagic => 2,
        Error::UnsupportedVersion => 3,
        Error::BadHeader => 4,
        Error::UnknownFlags => 5,
        Error::Checksum => 6,
        Error::BadAxis => 7,
        Error::BadDimensions => 8,
        Error::BadCommands => 9,
        Error::BadStageTable => 10,
        Error::OffsetOutOfRange => 11,
        Error::BadBlockIndex => 12,
        Error::BadCheckpoints => 13,
        Error::BadMixedTable => 14,
        Error::BadValues => 15,
        Error::Corrupt => 16,
        Error::MixedMissing => 17,
        Error::StageOutOfRange => 18,
        Error::IndexOutOfRange => 19,
        Error::NonFiniteState => 20,
        Error::BadFileSize => 21,
        Error::BadLengthCode => 22,
        Error::BadCheckpointSpacing => 23,
        Error::BadLibrary => 24,
        Error::LibraryMismatch => 25,
        Error::BadWindSpeed => 26,
        _ => code::UNKNOWN,
    }
}

/// The message of every code: the reader's [`Error::message`] for 1 … 26 (a test checks that
/// they agree), NUL-terminated.
fn message(code: i32) -> &'static CStr {
    match code {
        code::OK => c"success",
        1 => c"file truncated",
        2 => c"not a uavtrack policy file (bad magic)",
        3 => c"unsupported format version (this reader reads version 2)",
        4 => c"bad header size or reserved field",
        5 => c"unknown or inconsistent flags",
        6 => c"checksum mismatch",
        7 => c"bad grid axis",
        8 => c"grid dimensions out of the format's limits (n1 <= 4096, N < 2^32) or N disagrees with the axes",
        9 => c"bad command table",
        10 => c"bad stage table",
        11 => c"section offset or length outside the file",
        12 => c"bad block index",
        13 => c"bad checkpoint index",
        14 => c"bad mixed table",
        15 => c"bad values section",
        16 => c"corrupt body",
        17 => c"mixed state missing from the mixed table",
        18 => c"stage slot out of range",
        19 => c"state index out of range",
        20 => c"state coordinate is not finite",
        21 => c"header file size below the format's minimum (233 bytes)",
        22 => c"Exp-Golomb order k of the run lengths above 4",
        23 => c"checkpoint spacing R outside 1 ... floor(65535 / (9*n1 + 2)) (max 255)",
        24 => c"bad wind-library member or slice table",
        25 => c"wind-library slices disagree (axes, commands, flags or stages) or one is a game policy",
        26 => c"wind-speed estimate is negative or not finite",
        code::NULL_POINTER => c"null pointer",
        code::NOT_OPEN => c"policy or library not opened",
        code::NO_VALUES => c"the stage stores no values",
        code::BUFFER_TOO_SMALL => c"buffer smaller than the number of commands",
        code::UNKNOWN => c"unknown reader error",
        _ => c"unknown error code",
    }
}

fn result(r: Result<(), Error>) -> c_int {
    match r {
        Ok(()) => code::OK,
        Err(e) => error_code(e),
    }
}

/// The reader inside an opened struct.
///
/// # Safety
/// `p` is null or points to a readable `uavtrack_policy_t`; if its state says open, the bytes
/// it was opened over are still valid.
unsafe fn reader<'a>(p: *const uavtrack_policy_t) -> Result<&'a PolicyFile<'static>, c_int> {
    // SAFETY: the caller guarantees that a non-null `p` is readable.
    let p = unsafe { p.as_ref() }.ok_or(code::NULL_POINTER)?;
    if p.state != STATE_OPEN {
        return Err(code::NOT_OPEN);
    }
    // SAFETY: `open` wrote a `PolicyFile` at the start of `reader` (size and alignment are
    // checked at compile time above) before setting the state.
    Ok(unsafe { &*(p.reader.as_ptr() as *const PolicyFile<'static>) })
}

/// Writes `v` through `out` (an error code when null).
///
/// # Safety
/// `out` is null or valid for a write of `T`.
unsafe fn put<T>(out: *mut T, v: T) -> c_int {
    // SAFETY: the caller guarantees that a non-null `out` is writable.
    match unsafe { out.as_mut() } {
        Some(o) => {
            *o = v;
            code::OK
        }
        None => code::NULL_POINTER,
    }
}

/// ζ from `zeta[0..5]`.
///
/// # Safety
/// `zeta` is null or valid for reading 5 floats.
unsafe fn zeta_of(zeta: *const f32) -> Result<[f32; 5], c_int> {
    if zeta.is_null() {
        return Err(code::NULL_POINTER);
    }
    // SAFETY: non-null and valid for 5 floats by the caller's contract.
    let s = unsafe { core::slice::from_raw_parts(zeta, 5) };
    let mut z = [0f32; 5];
    z.copy_from_slice(s);
    Ok(z)
}

macro_rules! try_c {
    ($e:expr) => {
        match $e {
            Ok(v) => v,
            Err(c) => return c,
        }
    };
}

fn err(e: Error) -> c_int {
    error_code(e)
}

/// Opens `len` bytes at `data`: magic, version, sizes, every section offset and length, and the
/// CRC-32 (`PolicyFile::open`). On success fills `*out` and returns 0; on failure `*out` is
/// marked not open and the error code is returned.
///
/// # Safety
/// `data` is null or valid for reading `len` bytes, and stays valid and unchanged while `*out`
/// is used; `out` is null or valid for writing a `uavtrack_policy_t`.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_open(
    data: *const u8,
    len: usize,
    out: *mut uavtrack_policy_t,
) -> c_int {
    // SAFETY: the caller guarantees that a non-null `out` is writable.
    let Some(out) = (unsafe { out.as_mut() }) else {
        return code::NULL_POINTER;
    };
    out.state = 0;
    out.reserved = 0;
    out.data = data;
    out.len = 0;
    if data.is_null() {
        return code::NULL_POINTER;
    }
    // SAFETY: non-null, valid for `len` bytes and unchanged while used (the caller's contract);
    // the 'static lifetime is that contract.
    let bytes: &'static [u8] = unsafe { core::slice::from_raw_parts(data, len) };
    match PolicyFile::open(bytes) {
        Ok(f) => {
            out.len = f.file_size();
            // SAFETY: `reader` is large and aligned enough for a `PolicyFile` (compile-time
            // checks above); `PolicyFile` is `Copy`, so nothing is dropped or leaked.
            unsafe { core::ptr::write(out.reader.as_mut_ptr() as *mut PolicyFile<'static>, f) };
            out.state = STATE_OPEN;
            code::OK
        }
        Err(e) => err(e),
    }
}

/// Decodes every block of every stage once (`PolicyFile::validate`): segment lengths, padding,
/// symbols, mixed distributions. After it returns 0, no lookup of a finite ζ or of a flat index
/// below `n_states` at a slot below `n_stages` returns an error.
///
/// # Safety
/// `p` is null or points to a `uavtrack_policy_t` (opened or not).
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_validate(p: *const uavtrack_policy_t) -> c_int {
    // SAFETY: forwarded contract.
    let f = try_c!(unsafe { reader(p) });
    result(f.validate())
}

/// The command at ζ (m, m, rad, rad, m/s) of stage slot `slot`: `*command` is the command index
/// into C, or `UAVTRACK_POLICY_MIXED` (255) at a mixed state (then see
/// `uavtrack_policy_distribution`).
///
/// # Safety
/// `p` as for `validate`; `zeta` null or 5 readable floats; `command` null or writable.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_lookup(
    p: *const uavtrack_policy_t,
    slot: u32,
    zeta: *const f32,
    command: *mut u8,
) -> c_int {
    // SAFETY: forwarded contract.
    let f = try_c!(unsafe { reader(p) });
    // SAFETY: forwarded contract.
    let z = try_c!(unsafe { zeta_of(zeta) });
    if command.is_null() {
        return code::NULL_POINTER;
    }
    match f.lookup(slot as usize, z) {
        // SAFETY: forwarded contract.
        Ok(a) => unsafe { put(command, a.code()) },
        Err(e) => err(e),
    }
}

/// The flat state index of q(ζ) (eq. 19 in f32, as `lookup` quantizes).
///
/// # Safety
/// `p` as for `validate`; `zeta` null or 5 readable floats; `flat` null or writable.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_flat_index(
    p: *const uavtrack_policy_t,
    zeta: *const f32,
    flat: *mut u32,
) -> c_int {
    // SAFETY: forwarded contract.
    let f = try_c!(unsafe { reader(p) });
    // SAFETY: forwarded contract.
    let z = try_c!(unsafe { zeta_of(zeta) });
    match f.quantize(z).and_then(|i| f.flat_index(i)) {
        // SAFETY: forwarded contract.
        Ok(i) => unsafe { put(flat, i) },
        Err(e) => err(e),
    }
}

/// The command at flat state index `flat` (ζ1 fastest) of stage slot `slot`, as
/// `uavtrack_policy_lookup`.
///
/// # Safety
/// `p` as for `validate`; `command` null or writable.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_lookup_flat(
    p: *const uavtrack_policy_t,
    slot: u32,
    flat: u32,
    command: *mut u8,
) -> c_int {
    // SAFETY: forwarded contract.
    let f = try_c!(unsafe { reader(p) });
    if command.is_null() {
        return code::NULL_POINTER;
    }
    match f.lookup_flat(slot as usize, flat) {
        // SAFETY: forwarded contract.
        Ok(a) => unsafe { put(command, a.code()) },
        Err(e) => err(e),
    }
}

/// The action's distribution over C at flat index `flat`: `probs[i]` is the probability of
/// command i (one-hot at a pure state, units / 32768 at a mixed one), for i < n_commands;
/// `n` (the buffer's length) must be at least `uavtrack_policy_n_commands`, and entries past
/// it are set to 0. `*command` (if not null) receives the command code as from `lookup_flat`.
///
/// # Safety
/// `p` as for `validate`; `probs` null or valid for writing `n` floats; `command` null or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_distribution(
    p: *const uavtrack_policy_t,
    slot: u32,
    flat: u32,
    probs: *mut f32,
    n: usize,
    command: *mut u8,
) -> c_int {
    // SAFETY: forwarded contract.
    let f = try_c!(unsafe { reader(p) });
    if probs.is_null() {
        return code::NULL_POINTER;
    }
    if n < f.n_commands() {
        return code::BUFFER_TOO_SMALL;
    }
    let action: Action = match f.lookup_flat(slot as usize, flat) {
        Ok(a) => a,
        Err(e) => return err(e),
    };
    // SAFETY: non-null and valid for `n` floats (the caller's contract).
    let out = unsafe { core::slice::from_raw_parts_mut(probs, n) };
    let mut buf = [0f32; MAX_COMMANDS];
    let c = action.fill_distribution(&mut buf);
    out.fill(0.0);
    for (o, &b) in out.iter_mut().zip(buf.iter()) {
        *o = b;
    }
    if !command.is_null() {
        // SAFETY: non-null and writable (the caller's contract).
        unsafe { put(command, c) };
    }
    code::OK
}

/// The stored value V_k at flat index `flat` of stage slot `slot` (quantized to 16 bits:
/// error at most scale / 2). `UAVTRACK_POLICY_E_NO_VALUES` when the stage stores none.
///
/// # Safety
/// `p` as for `validate`; `value` null or writable.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_value(
    p: *const uavtrack_policy_t,
    slot: u32,
    flat: u32,
    value: *mut f32,
) -> c_int {
    // SAFETY: forwarded contract.
    let f = try_c!(unsafe { reader(p) });
    if value.is_null() {
        return code::NULL_POINTER;
    }
    match f.value(slot as usize, flat) {
        // SAFETY: forwarded contract.
        Ok(Some(v)) => unsafe { put(value, v) },
        Ok(None) => code::NO_VALUES,
        Err(e) => err(e),
    }
}

/// Roll command `index` of C in radians.
///
/// # Safety
/// `p` as for `validate`; `rad` null or writable.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_command_rad(
    p: *const uavtrack_policy_t,
    index: u32,
    rad: *mut f32,
) -> c_int {
    // SAFETY: forwarded contract.
    let f = try_c!(unsafe { reader(p) });
    match f.command_rad(index as usize) {
        // SAFETY: forwarded contract.
        Some(r) => unsafe { put(rad, r) },
        None => err(Error::IndexOutOfRange),
    }
}

/// The slot of stage number `number` (0: the receding-horizon controller's stage).
///
/// # Safety
/// `p` as for `validate`; `slot` null or writable.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_find_stage(
    p: *const uavtrack_policy_t,
    number: u32,
    slot: *mut u32,
) -> c_int {
    // SAFETY: forwarded contract.
    let f = try_c!(unsafe { reader(p) });
    match f.find_stage(number) {
        // SAFETY: forwarded contract.
        Some(s) => unsafe { put(slot, s as u32) },
        None => err(Error::StageOutOfRange),
    }
}

/// Copies the file's config digest (32 bytes: the SHA-256 of the configuration the policy was
/// solved from, all zeros when none was recorded) to `out[0..32]`.
///
/// # Safety
/// `p` as for `validate`; `out` null or valid for writing 32 bytes.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_config_digest(
    p: *const uavtrack_policy_t,
    out: *mut u8,
) -> c_int {
    // SAFETY: forwarded contract.
    let f = try_c!(unsafe { reader(p) });
    if out.is_null() {
        return code::NULL_POINTER;
    }
    let d = f.config_digest();
    // SAFETY: non-null and valid for DIGEST_SIZE bytes (the caller's contract).
    let o = unsafe { core::slice::from_raw_parts_mut(out, DIGEST_SIZE) };
    o.copy_from_slice(&d);
    code::OK
}

/// The format version the library reads (`UAVTRACK_POLICY_FORMAT_VERSION`).
#[no_mangle]
pub extern "C" fn uavtrack_policy_format_version() -> u32 {
    uavtrack_policy::VERSION as u32
}

/// States per stage (0 when `p` is null or not opened).
///
/// # Safety
/// `p` as for `validate`.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_n_states(p: *const uavtrack_policy_t) -> u32 {
    // SAFETY: forwarded contract.
    unsafe { reader(p) }.map_or(0, |f| f.n_states())
}

/// Stored stages (0 when `p` is null or not opened).
///
/// # Safety
/// `p` as for `validate`.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_n_stages(p: *const uavtrack_policy_t) -> u32 {
    // SAFETY: forwarded contract.
    unsafe { reader(p) }.map_or(0, |f| f.n_stages() as u32)
}

/// |C| (0 when `p` is null or not opened).
///
/// # Safety
/// `p` as for `validate`.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_policy_n_commands(p: *const uavtrack_policy_t) -> u32 {
    // SAFETY: forwarded contract.
    unsafe { reader(p) }.map_or(0, |f| f.n_commands() as u32)
}

/// A static, NUL-terminated description of an error code ("success" for 0).
#[no_mangle]
pub extern "C" fn uavtrack_policy_strerror(code: c_int) -> *const c_char {
    message(code).as_ptr()
}

/// `sizeof(uavtrack_policy_t)` as the library was built: a C program can check that its header
/// matches.
#[no_mangle]
pub extern "C" fn uavtrack_policy_struct_size() -> usize {
    size_of::<uavtrack_policy_t>()
}

// -- wind libraries (FORMAT.md, "Wind libraries") ----------------------------------------------

/// The reader inside an opened library struct.
///
/// # Safety
/// `p` is null or points to a readable `uavtrack_library_t`; if its state says open, the bytes
/// it was opened over are still valid.
unsafe fn library<'a>(p: *const uavtrack_library_t) -> Result<&'a PolicyLibrary<'static>, c_int> {
    // SAFETY: the caller guarantees that a non-null `p` is readable.
    let p = unsafe { p.as_ref() }.ok_or(code::NULL_POINTER)?;
    if p.state != STATE_LIBRARY_OPEN {
        return Err(code::NOT_OPEN);
    }
    // SAFETY: `uavtrack_library_open` wrote a `PolicyLibrary` at the start of `reader` (size
    // and alignment checked at compile time above) before setting the state.
    Ok(unsafe { &*(p.reader.as_ptr() as *const PolicyLibrary<'static>) })
}

/// Fills `*out` with the opened policy `f` (a slice of a library).
///
/// # Safety
/// `out` is null or valid for writing a `uavtrack_policy_t`.
unsafe fn put_policy(out: *mut uavtrack_policy_t, f: PolicyFile<'static>) -> c_int {
    // SAFETY: the caller guarantees that a non-null `out` is writable.
    let Some(out) = (unsafe { out.as_mut() }) else {
        return code::NULL_POINTER;
    };
    out.state = 0;
    out.reserved = 0;
    out.data = f.bytes().as_ptr();
    out.len = f.file_size();
    // SAFETY: `reader` is large and aligned enough for a `PolicyFile` (checked at compile
    // time); `PolicyFile` is `Copy`.
    unsafe { core::ptr::write(out.reader.as_mut_ptr() as *mut PolicyFile<'static>, f) };
    out.state = STATE_OPEN;
    code::OK
}

/// Opens the wind library of `len` bytes at `data` (`PolicyLibrary::open`): its header, CRC-32,
/// member and slice tables, and every slice as a policy file (its own checks and CRC-32).
///
/// # Safety
/// `data` is null or valid for reading `len` bytes, and stays valid and unchanged while `*out`
/// (or a slice taken from it) is used; `out` is null or valid for writing a
/// `uavtrack_library_t`.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_library_open(
    data: *const u8,
    len: usize,
    out: *mut uavtrack_library_t,
) -> c_int {
    // SAFETY: the caller guarantees that a non-null `out` is writable.
    let Some(out) = (unsafe { out.as_mut() }) else {
        return code::NULL_POINTER;
    };
    out.state = 0;
    out.reserved = 0;
    out.data = data;
    out.len = 0;
    if data.is_null() {
        return code::NULL_POINTER;
    }
    // SAFETY: non-null, valid for `len` bytes and unchanged while used (the caller's contract).
    let bytes: &'static [u8] = unsafe { core::slice::from_raw_parts(data, len) };
    match PolicyLibrary::open(bytes) {
        Ok(l) => {
            out.len = l.file_size();
            // SAFETY: `reader` is large and aligned enough (compile-time checks above);
            // `PolicyLibrary` is `Copy`.
            unsafe { core::ptr::write(out.reader.as_mut_ptr() as *mut PolicyLibrary<'static>, l) };
            out.state = STATE_LIBRARY_OPEN;
            code::OK
        }
        Err(e) => err(e),
    }
}

/// Decodes every body of every slice once (`PolicyLibrary::validate`); call it at boot.
///
/// # Safety
/// `lib` is null or points to a `uavtrack_library_t` (opened or not).
#[no_mangle]
pub unsafe extern "C" fn uavtrack_library_validate(lib: *const uavtrack_library_t) -> c_int {
    // SAFETY: forwarded contract.
    let l = try_c!(unsafe { library(lib) });
    result(l.validate())
}

/// Members (wind speeds) of the library (0 when `lib` is null or not opened).
///
/// # Safety
/// `lib` as for `uavtrack_library_validate`.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_library_n_members(lib: *const uavtrack_library_t) -> u32 {
    // SAFETY: forwarded contract.
    unsafe { library(lib) }.map_or(0, |l| l.n_members() as u32)
}

/// The wind speed (m/s) member `member` was planned for, and its number of wind directions
/// (points of ζ6). Either output pointer may be NULL.
///
/// # Safety
/// `lib` as for `uavtrack_library_validate`; `speed` and `directions` null or writable.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_library_member(
    lib: *const uavtrack_library_t,
    member: u32,
    speed: *mut f32,
    directions: *mut u32,
) -> c_int {
    // SAFETY: forwarded contract.
    let l = try_c!(unsafe { library(lib) });
    let Some(m) = l.member(member as usize) else {
        return err(Error::IndexOutOfRange);
    };
    if !speed.is_null() {
        // SAFETY: non-null and writable (the caller's contract).
        unsafe { *speed = m.speed };
    }
    if !directions.is_null() {
        // SAFETY: non-null and writable (the caller's contract).
        unsafe { *directions = m.directions.count };
    }
    code::OK
}

/// The member nearest the wind-speed estimate `wind_speed` (m/s; the lower on a tie) and its
/// ζ6 index for the wind direction `zeta6` (rad, relative to the target's heading; eq. 19 on
/// the member's periodic axis). Either output pointer may be NULL.
///
/// # Safety
/// `lib` as for `uavtrack_library_validate`; `member` and `direction` null or writable.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_library_select(
    lib: *const uavtrack_library_t,
    wind_speed: f32,
    zeta6: f32,
    member: *mut u32,
    direction: *mut u32,
) -> c_int {
    // SAFETY: forwarded contract.
    let l = try_c!(unsafe { library(lib) });
    let m = match l.select(wind_speed) {
        Ok(m) => m,
        Err(e) => return err(e),
    };
    let j = match l.direction_index(m, zeta6) {
        Ok(j) => j,
        Err(e) => return err(e),
    };
    if !member.is_null() {
        // SAFETY: non-null and writable (the caller's contract).
        unsafe { *member = m as u32 };
    }
    if !direction.is_null() {
        // SAFETY: non-null and writable (the caller's contract).
        unsafe { *direction = j };
    }
    code::OK
}

/// Fills `*out` with slice `direction` of member `member`, an opened policy for every
/// `uavtrack_policy_*` function (its bytes are the library's). It parses only the slice's
/// fixed tables again (open checked the rest, CRC-32 included): O(5 + |C|) reads. Keep it
/// while the member and direction stay the same.
///
/// # Safety
/// `lib` as for `uavtrack_library_validate`; `out` null or writable.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_library_slice(
    lib: *const uavtrack_library_t,
    member: u32,
    direction: u32,
    out: *mut uavtrack_policy_t,
) -> c_int {
    // SAFETY: forwarded contract.
    let l = try_c!(unsafe { library(lib) });
    if out.is_null() {
        return code::NULL_POINTER;
    }
    match l.slice(member as usize, direction) {
        // SAFETY: forwarded contract.
        Ok(f) => unsafe { put_policy(out, f) },
        Err(e) => err(e),
    }
}

/// The command at ζ = (x m, y m, heading rad, roll rad, target speed m/s, wind direction rad)
/// of stage slot `slot` under a wind estimate of speed `wind_speed` (m/s): the member nearest
/// the speed, its slice at ζ6, and that slice's lookup of ζ1 … ζ5 (`*command` as for
/// `uavtrack_policy_lookup`). `member` may be NULL; else it receives the member flown.
///
/// # Safety
/// `lib` as for `uavtrack_library_validate`; `zeta` null or 6 readable floats; `command` null
/// or writable; `member` null or writable.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_library_lookup(
    lib: *const uavtrack_library_t,
    slot: u32,
    wind_speed: f32,
    zeta: *const f32,
    command: *mut u8,
    member: *mut u32,
) -> c_int {
    // SAFETY: forwarded contract.
    let l = try_c!(unsafe { library(lib) });
    if zeta.is_null() || command.is_null() {
        return code::NULL_POINTER;
    }
    // SAFETY: non-null and valid for 6 floats by the caller's contract.
    let s = unsafe { core::slice::from_raw_parts(zeta, 6) };
    let mut z = [0f32; 6];
    z.copy_from_slice(s);
    let [z1, z2, z3, z4, z5, z6] = z;
    if z.iter().any(|x| !x.is_finite()) {
        return err(Error::NonFiniteState);
    }
    // One choice of member and slice, reported and looked up in (`PolicyLibrary::lookup`).
    let (m, _, f) = match l.select_slice(wind_speed, z6) {
        Ok(s) => s,
        Err(e) => return err(e),
    };
    match f.lookup(slot as usize, [z1, z2, z3, z4, z5]) {
        Ok(a) => {
            if !member.is_null() {
                // SAFETY: non-null and writable (the caller's contract).
                unsafe { *member = m as u32 };
            }
            // SAFETY: forwarded contract.
            unsafe { put(command, a.code()) }
        }
        Err(e) => err(e),
    }
}

/// Copies the library's digest (32 bytes; uavtrack writes the SHA-256 of its members' config
/// digests, all zeros when none was recorded) to `out[0..32]`.
///
/// # Safety
/// `lib` as for `uavtrack_library_validate`; `out` null or valid for writing 32 bytes.
#[no_mangle]
pub unsafe extern "C" fn uavtrack_library_config_digest(
    lib: *const uavtrack_library_t,
    out: *mut u8,
) -> c_int {
    // SAFETY: forwarded contract.
    let l = try_c!(unsafe { library(lib) });
    if out.is_null() {
        return code::NULL_POINTER;
    }
    // SAFETY: non-null and valid for DIGEST_SIZE bytes (the caller's contract).
    let o = unsafe { core::slice::from_raw_parts_mut(out, DIGEST_SIZE) };
    o.copy_from_slice(&l.config_digest());
    code::OK
}

/// The wind-library format version the library reads (`UAVTRACK_LIBRARY_FORMAT_VERSION`).
#[no_mangle]
pub extern "C" fn uavtrack_library_format_version() -> u32 {
    uavtrack_policy::LIBRARY_VERSION as u32
}

/// `sizeof(uavtrack_library_t)` as the library was built.
#[no_mangle]
pub extern "C" fn uavtrack_library_struct_size() -> usize {
    size_of::<uavtrack_library_t>()
}

#[cfg(all(not(test), not(panic = "unwind")))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // Unreachable: the reader and this crate are panic-free (no indexing, unwrap or panic!;
    // every read is checked). A no_std static library must still define a handler.
    loop {
        core::hint::spin_loop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_mirror_the_reader_errors() {
        for (i, e) in Error::ALL.iter().enumerate() {
            let c = error_code(*e);
            assert_eq!(c, i as i32 + 1);
            assert_eq!(message(c).to_str().unwrap(), e.message());
        }
    }

    #[test]
    fn header_matches_the_library() {
        let h = include_str!("../include/uavtrack_policy.h");
        for (i, e) in Error::ALL.iter().enumerate() {
            let name = e.name();
            let mut c_name = String::from("UAVTRACK_POLICY_E_");
            for (j, ch) in name.chars().enumerate() {
                if ch.is_uppercase() && j > 0 {
                    c_name.push('_');
                }
                c_name.push(ch.to_ascii_uppercase());
            }
            let line = format!("{c_name} = {},", i + 1);
            assert!(h.contains(&line), "header lacks `{line}`");
        }
        for (name, v) in [
            ("UAVTRACK_POLICY_E_NULL_POINTER", code::NULL_POINTER),
            ("UAVTRACK_POLICY_E_NOT_OPEN", code::NOT_OPEN),
            ("UAVTRACK_POLICY_E_NO_VALUES", code::NO_VALUES),
            ("UAVTRACK_POLICY_E_BUFFER_TOO_SMALL", code::BUFFER_TOO_SMALL),
            ("UAVTRACK_POLICY_E_UNKNOWN", code::UNKNOWN),
        ] {
            assert!(h.contains(&format!("{name} = {v},")), "header lacks {name}");
        }
        assert!(h.contains(&format!(
            "#define UAVTRACK_POLICY_READER_WORDS {READER_WORDS}"
        )));
        assert!(h.contains(&format!("#define UAVTRACK_POLICY_MIXED {MIXED}")));
        assert!(h.contains(&format!(
            "#define UAVTRACK_POLICY_DIGEST_SIZE {DIGEST_SIZE}"
        )));
        assert!(h.contains(&format!(
            "#define UAVTRACK_POLICY_FORMAT_VERSION {}",
            uavtrack_policy::VERSION
        )));
        assert!(h.contains(&format!(
            "#define UAVTRACK_LIBRARY_FORMAT_VERSION {}",
            uavtrack_policy::LIBRARY_VERSION
        )));
        assert!(h.contains(&format!(
            "#define UAVTRACK_LIBRARY_READER_WORDS {LIBRARY_READER_WORDS}"
        )));
        // Every exported function is declared in the header.
        let src = include_str!("lib.rs");
        for line in src.lines() {
            let line = line.trim_start();
            let Some(rest) = line
                .strip_prefix("pub unsafe extern \"C\" fn ")
                .or_else(|| line.strip_prefix("pub extern \"C\" fn "))
            else {
                continue;
            };
            let name = rest.split('(').next().unwrap();
            let declared = h.contains(&format!(" {name}(")) || h.contains(&format!("*{name}("));
            assert!(declared, "header lacks {name}");
        }
    }

    #[test]
    fn null_and_unopened_pointers_are_errors() {
        unsafe {
            let mut cmd = 0u8;
            assert_eq!(
                uavtrack_policy_lookup_flat(core::ptr::null(), 0, 0, &mut cmd),
                code::NULL_POINTER
            );
            let mut p = core::mem::zeroed::<uavtrack_policy_t>();
            assert_eq!(
                uavtrack_policy_lookup_flat(&p, 0, 0, &mut cmd),
                code::NOT_OPEN
            );
            assert_eq!(
                uavtrack_policy_open(core::ptr::null(), 10, &mut p),
                code::NULL_POINTER
            );
            let short = [0u8; 4];
            assert_eq!(uavtrack_policy_open(short.as_ptr(), 4, &mut p), 1);
            assert_eq!(uavtrack_policy_n_states(&p), 0);
            let bytes = include_bytes!("../../tests/fixtures/tiny.bin");
            assert_eq!(uavtrack_policy_open(bytes.as_ptr(), bytes.len(), &mut p), 0);
            assert_eq!(uavtrack_policy_n_states(&p), 36);
            assert_eq!(uavtrack_policy_validate(&p), 0);
            assert_eq!(
                uavtrack_policy_lookup_flat(&p, 0, 26, core::ptr::null_mut()),
                code::NULL_POINTER
            );
            assert_eq!(uavtrack_policy_lookup_flat(&p, 0, 26, &mut cmd), 0);
            assert_eq!(cmd, MIXED);
            let mut probs = [0f32; 2];
            assert_eq!(
                uavtrack_policy_distribution(&p, 0, 26, probs.as_mut_ptr(), 2, &mut cmd),
                code::BUFFER_TOO_SMALL
            );
            let mut probs = [9f32; 4];
            assert_eq!(
                uavtrack_policy_distribution(&p, 0, 26, probs.as_mut_ptr(), 4, &mut cmd),
                0
            );
            assert_eq!(probs[2], 22937.0 / 32768.0);
            assert_eq!(probs[3], 0.0);
            let mut v = 0f32;
            assert_eq!(uavtrack_policy_value(&p, 0, 26, &mut v), 0);
            assert!((v - 65.0).abs() < 0.1);
            assert_eq!(uavtrack_policy_lookup_flat(&p, 0, 36, &mut cmd), 19);
            assert_eq!(uavtrack_policy_lookup_flat(&p, 1, 0, &mut cmd), 18);
            let z = [-2.0f32, 0.0, core::f32::consts::PI, 0.0, 0.0];
            let mut flat = 0u32;
            assert_eq!(uavtrack_policy_flat_index(&p, z.as_ptr(), &mut flat), 0);
            assert_eq!(flat, 26);
            let nan = [f32::NAN, 0.0, 0.0, 0.0, 0.0];
            assert_eq!(uavtrack_policy_lookup(&p, 0, nan.as_ptr(), &mut cmd), 20);
            let s = CStr::from_ptr(uavtrack_policy_strerror(6));
            assert_eq!(s.to_str().unwrap(), "checksum mismatch");
            let mut d = [0xffu8; DIGEST_SIZE];
            assert_eq!(uavtrack_policy_config_digest(&p, d.as_mut_ptr()), 0);
            assert_eq!(d, core::array::from_fn(|i| i as u8));
            assert_eq!(
                uavtrack_policy_config_digest(&p, core::ptr::null_mut()),
                code::NULL_POINTER
            );
            assert_eq!(uavtrack_policy_format_version(), 2);
            assert_eq!(uavtrack_library_format_version(), 3);
            // FORMAT.md states the library struct's size on a 64-bit target.
            if size_of::<usize>() == 8 {
                assert_eq!(uavtrack_library_struct_size(), 88);
            }
            let mut lib = core::mem::zeroed::<uavtrack_library_t>();
            assert_eq!(uavtrack_library_n_members(&lib), 0);
            assert_eq!(uavtrack_library_validate(&lib), code::NOT_OPEN);
            assert_eq!(
                uavtrack_library_open(bytes.as_ptr(), bytes.len(), &mut lib),
                2 // a policy file is not a library: bad magic
            );
            let z6 = [0f32; 6];
            assert_eq!(
                uavtrack_library_lookup(&lib, 0, 1.0, z6.as_ptr(), &mut cmd, core::ptr::null_mut()),
                code::NOT_OPEN
            );
            let v1 = include_bytes!("../../tests/fixtures/v1/tiny.bin");
            assert_eq!(uavtrack_policy_open(v1.as_ptr(), v1.len(), &mut p), 3);
        }
    }
}
