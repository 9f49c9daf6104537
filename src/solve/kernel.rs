//! The hot loop of the stochastic solve: for one Monte Carlo sample, warp every position of a
//! (ζ1, ζ2) slice by the sample's rigid motion, round to the nearest grid point (eq. 19, with the
//! edges clamped), gather V_{k+1} there and accumulate (DESIGN.md: "why the stochastic solve can
//! be fast").
//!
//! The warp is applied in fixed point, [`FRAC_BITS`] fractional bits of a grid step, so every
//! path computes exactly the same indices whatever its lane count or operation order:
//!
//! ```text
//! u1 = a11·j1 + a12·j2 + b1,   t1 = clamp(u1 >> FRAC_BITS, 0, n1 − 1)     (exact i32)
//! u2 = a21·j1 + a22·j2 + b2,   t2 = clamp(u2 >> FRAC_BITS, 0, n2 − 1)
//! acc[j2·stride + j1] += src[t2·n1 + t1]                                    (f32)
//! ```
//!
//! `>>` is an arithmetic shift (floor), and the ½ of round-half-up is folded into b1 and b2, so
//! t = floor(u + ½) as DESIGN.md asks. The quantization of the warp to 2⁻¹⁴ of a grid step moves a
//! source point by at most (n1 + n2)·2⁻¹⁵ steps (0.016 steps on a 127-point axis): far below the
//! grid's own rounding. Each accumulator lane adds one value per sample, in sample order, in every
//! path, so the sums are bit-identical too. Rows are padded to `stride` (a multiple of 16) lanes;
//! padding lanes read clamped, valid indices and are ignored.
//!
//! Paths: `scalar` (portable); `avx2` (indices 8 lanes at a time, then scalar loads: on the
//! AMD cores this was tuned on, `vgatherdps` is slower than plain loads); `avx512` (indices and
//! gathers 16 lanes at a time).
//!
//! **Multilinear successors** (`[solver] successor = "multilinear"`, [`accumulate_bilinear`]):
//! instead of the nearest grid point, V_{k+1} is interpolated bilinearly in (ζ1, ζ2) at the
//! warped point, from the same fixed-point warp without the ½ of rounding:
//!
//! ```text
//! u1 = clamp(a11·j1 + a12·j2 + b1 − ½, 0, (n1 − 1)·2¹⁴),  t1 = u1 >> 14,  f1 = (u1 mod 2¹⁴)·2⁻¹⁴
//! u2 = clamp(a21·j1 + a22·j2 + b2 − ½, 0, (n2 − 1)·2¹⁴),  t2 = u2 >> 14,  f2 = (u2 mod 2¹⁴)·2⁻¹⁴
//! t1⁺ = min(t1 + 1, n1 − 1),  t2⁺ = min(t2 + 1, n2 − 1)
//! a = V[t2, t1] + f1·(V[t2, t1⁺] − V[t2, t1]),  b = V[t2⁺, t1] + f1·(V[t2⁺, t1⁺] − V[t2⁺, t1])
//! acc[j2·stride + j1] += a + f2·(b − a)                                      (f32, no FMA)
//! ```
//!
//! The weights are exact f32 (14-bit fractions), every operation is one rounded f32 operation
//! in this order in every path (no fused multiply-add), so the paths agree bit for bit. A warped
//! point beyond an edge is clamped onto it, so it reads the edge's values, as q does.
//!
//! **Trilinear successors** (`successor = "trilinear"`, [`accumulate_trilinear`]): the relative
//! heading ζ3' of a sample is common to the whole slice, so interpolating along the periodic ζ3
//! axis too costs one weight per sample and a second source slice. With ζ3' between the heading
//! points h and h + 1 (mod n3) at the 14-bit fraction f3 (`transition::heading_between`), and
//! a, b the bilinear values above read from the slices of h and of h + 1 at the same warped
//! point (the position warp does not depend on ζ3'):
//!
//! ```text
//! acc[j2·stride + j1] += a + f3·(b − a)                                      (f32, no FMA)
//! ```

use crate::{Error, Result};

/// Fractional bits of the fixed-point warp.
pub const FRAC_BITS: u32 = 14;
/// Largest axis length the fixed-point warp supports without overflow.
pub const MAX_AXIS_POINTS: usize = 2048;
/// Largest ratio between the two position steps the fixed-point warp supports.
pub const MAX_STEP_RATIO: f64 = 8.0;
const ONE: f64 = (1u32 << FRAC_BITS) as f64;
const B_LIMIT: f64 = (1u32 << 29) as f64;

/// One sample's rigid motion in fixed-point grid units: the source point of lane (j1, j2) is
/// ((a11·j1 + a12·j2 + b1)·2⁻¹⁴ − ½, (a21·j1 + a22·j2 + b2)·2⁻¹⁴ − ½).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Warp {
    /// ∂u1/∂j1.
    pub a11: i32,
    /// ∂u1/∂j2.
    pub a12: i32,
    /// u1 at the origin, plus ½.
    pub b1: i32,
    /// ∂u2/∂j1.
    pub a21: i32,
    /// ∂u2/∂j2.
    pub a22: i32,
    /// u2 at the origin, plus ½.
    pub b2: i32,
}

impl Warp {
    /// The fixed-point form of the affine map (j1, j2) ↦ (a11·j1 + a12·j2 + b1,
    /// a21·j1 + a22·j2 + b2) in grid units (b without the ½, which is added here).
    ///
    /// Slopes must be at most [`MAX_STEP_RATIO`] in magnitude (a rotation scaled by the step
    /// ratio). Offsets are saturated at ±2¹⁵ steps, where every lane clamps to the same edge
    /// either way, so the result is unchanged.
    pub fn from_affine(a: [[f64; 2]; 2], b: [f64; 2]) -> Self {
        let slope = |x: f64| (x.clamp(-MAX_STEP_RATIO, MAX_STEP_RATIO) * ONE).round() as i32;
        let offset = |x: f64| ((x + 0.5) * ONE).round().clamp(-B_LIMIT, B_LIMIT) as i32;
        Warp {
            a11: slope(a[0][0]),
            a12: slope(a[0][1]),
            b1: offset(b[0]),
            a21: slope(a[1][0]),
            a22: slope(a[1][1]),
            b2: offset(b[1]),
        }
    }
}

/// Shape of a position slice: n1 × n2 values, accumulators padded to `stride` per row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliceShape {
    /// Points along ζ1 (the fast axis).
    pub n1: usize,
    /// Points along ζ2.
    pub n2: usize,
    /// Accumulator row length: n1 rounded up to a multiple of 16.
    pub stride: usize,
}

impl SliceShape {
    /// The shape of an n1 × n2 slice.
    pub fn new(n1: usize, n2: usize) -> Self {
        SliceShape {
            n1,
            n2,
            stride: n1.div_ceil(16) * 16,
        }
    }
}

/// The instruction set the kernel runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimdPath {
    /// Portable scalar code: the reference for the others.
    Scalar,
    /// 8 lanes with AVX2 gathers.
    Avx2,
    /// 16 lanes with AVX-512F gathers.
    Avx512,
}

impl SimdPath {
    /// Names accepted by [`SimdPath::from_name`] (also the `UAVTRACK_SIMD` variable).
    pub const NAMES: [&'static str; 4] = ["auto", "avx512", "avx2", "scalar"];

    /// The best path this CPU supports.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return SimdPath::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return SimdPath::Avx2;
            }
        }
        SimdPath::Scalar
    }

    /// Whether this CPU can run `self`.
    pub fn is_available(self) -> bool {
        match self {
            SimdPath::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// A path by name ("auto" detects); refuses a path this CPU lacks.
    pub fn from_name(name: &str) -> Result<Self> {
        let path = match name.trim().to_ascii_lowercase().as_str() {
            "auto" | "" => return Ok(Self::detect()),
            "avx512" => SimdPath::Avx512,
            "avx2" => SimdPath::Avx2,
            "scalar" => SimdPath::Scalar,
            other => {
                return Err(Error::invalid(
                    "simd",
                    format!("'{other}'"),
                    &format!("one of {}", Self::NAMES.join(", ")),
                ))
            }
        };
        if !path.is_available() {
            return Err(Error::invalid(
                "simd",
                format!("'{name}'"),
                &format!(
                    "a path this CPU supports (here: {})",
                    Self::available_names().join(", ")
                ),
            ));
        }
        Ok(path)
    }

    /// The names of the paths this CPU supports, best first.
    pub fn available_names() -> Vec<&'static str> {
        [SimdPath::Avx512, SimdPath::Avx2, SimdPath::Scalar]
            .into_iter()
            .filter(|p| p.is_available())
            .map(SimdPath::name)
            .collect()
    }

    /// The path's name.
    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Scalar => "scalar",
            SimdPath::Avx2 => "avx2",
            SimdPath::Avx512 => "avx512",
        }
    }
}

/// How V_{k+1} is read at a sampled successor ζ' (`[solver] successor`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Successor {
    /// The nearest grid point q(ζ') of eq. (19): the paper's successor.
    #[default]
    Nearest,
    /// Bilinear interpolation of V_{k+1} in (ζ1, ζ2) at ζ' (heading, roll and speed stay
    /// nearest: roll lives on its command set C).
    Multilinear,
    /// Trilinear interpolation of V_{k+1} in (ζ1, ζ2, ζ3) at ζ', the heading ζ3 periodic (roll
    /// and speed stay nearest).
    Trilinear,
}

impl Successor {
    /// Every successor, in the order of [`Successor::NAMES`].
    pub const ALL: [Successor; 3] = [
        Successor::Nearest,
        Successor::Multilinear,
        Successor::Trilinear,
    ];
    /// The accepted names of `[solver] successor`.
    pub const NAMES: [&'static str; 3] = ["nearest", "multilinear", "trilinear"];

    /// Whether V_{k+1} is interpolated along the heading ζ3 (each sample reads two slices).
    pub fn interpolates_heading(self) -> bool {
        self == Successor::Trilinear
    }

    /// The successor's name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The successor called `name`.
    pub fn parse(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| {
                Error::invalid(
                    "successor",
                    format!("{name:?}"),
                    &format!("expected one of {}", Self::NAMES.join(", ")),
                )
            })
    }
}

/// The slices one sample reads: `lo` (the nearest, or the lower heading's), and for a trilinear
/// successor `hi` (the next heading's) with its weight `f3` (a 14-bit fraction; `hi` unread and
/// `f3` zero otherwise).
#[derive(Debug, Clone, Copy)]
pub struct Sources<'a> {
    /// The slice of q(ζ') (nearest, multilinear) or of the heading point below ζ3' (trilinear).
    pub lo: &'a [f32],
    /// The slice of the heading point above ζ3' (trilinear only).
    pub hi: &'a [f32],
    /// ζ3''s fraction of a heading step past `lo`'s point (trilinear only).
    pub f3: f32,
}

/// [`accumulate`], [`accumulate_bilinear`] or [`accumulate_trilinear`], by `successor`.
pub fn accumulate_with(
    successor: Successor,
    path: SimdPath,
    w: &Warp,
    src: Sources<'_>,
    acc: &mut [f32],
    shape: SliceShape,
    rows: std::ops::Range<usize>,
) {
    match successor {
        Successor::Nearest => accumulate(path, w, src.lo, acc, shape, rows),
        Successor::Multilinear => accumulate_bilinear(path, w, src.lo, acc, shape, rows),
        Successor::Trilinear => {
            accumulate_trilinear(path, w, [src.lo, src.hi], src.f3, acc, shape, rows)
        }
    }
}

/// Accumulates one sample's warped gather of `src` (an n1 × n2 slice) into rows `rows` of `acc`
/// (rows of `shape.stride` lanes).
///
/// Panics if `src` or `acc` is too short for `shape` and `rows` (a caller bug, never user input).
pub fn accumulate(
    path: SimdPath,
    w: &Warp,
    src: &[f32],
    acc: &mut [f32],
    shape: SliceShape,
    rows: std::ops::Range<usize>,
) {
    check_bounds(src, acc, shape, &rows);
    match path {
        // SAFETY: a SimdPath other than Scalar is only used where `is_available` holds (callers
        // obtain it from `detect` or `from_name`), and the asserts above bound every access.
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx2 if path.is_available() => unsafe {
            x86::accumulate_avx2(w, src, acc, shape, rows)
        },
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx512 if path.is_available() => unsafe {
            x86::accumulate_avx512(w, src, acc, shape, rows)
        },
        _ => accumulate_scalar(w, src, acc, shape, rows),
    }
}

/// The bounds every path relies on: `src` holds the slice, `acc` the rows, rows are padded to a
/// multiple of 16 lanes within [`MAX_AXIS_POINTS`]. Panics otherwise (a caller bug, never user
/// input).
fn check_bounds(src: &[f32], acc: &[f32], shape: SliceShape, rows: &std::ops::Range<usize>) {
    assert!(src.len() >= shape.n1 * shape.n2, "source slice too short");
    assert!(rows.end <= shape.n2 && acc.len() >= rows.end * shape.stride);
    assert!(shape.stride.is_multiple_of(16) && shape.stride >= shape.n1);
    assert!(shape.stride <= MAX_AXIS_POINTS && shape.n2 <= MAX_AXIS_POINTS);
}

fn accumulate_scalar(
    w: &Warp,
    src: &[f32],
    acc: &mut [f32],
    shape: SliceShape,
    rows: std::ops::Range<usize>,
) {
    let (n1m, n2m) = ((shape.n1 - 1) as i32, (shape.n2 - 1) as i32);
    for j2 in rows {
        let r1 = w.a12 * j2 as i32 + w.b1;
        let r2 = w.a22 * j2 as i32 + w.b2;
        let row = &mut acc[j2 * shape.stride..(j2 + 1) * shape.stride];
        for (j1, slot) in row.iter_mut().enumerate() {
            let t1 = ((w.a11 * j1 as i32 + r1) >> FRAC_BITS).clamp(0, n1m);
            let t2 = ((w.a21 * j1 as i32 + r2) >> FRAC_BITS).clamp(0, n2m);
            *slot += src[(t2 * shape.n1 as i32 + t1) as usize];
        }
    }
}

/// Half a grid step in the warp's fixed point (the ½ that `Warp::from_affine` folds into b).
const HALF: i32 = 1 << (FRAC_BITS - 1);
/// The fractional bits of a fixed-point coordinate.
const FRAC_MASK: i32 = (1 << FRAC_BITS) - 1;
/// 2⁻¹⁴: a fraction's weight per unit (exact in f32).
const WEIGHT_UNIT: f32 = 1.0 / (1u32 << FRAC_BITS) as f32;

/// Accumulates one sample's bilinear interpolation of `src` (an n1 × n2 slice) at the warped
/// points of rows `rows` into `acc` (module documentation: "Multilinear successors").
///
/// Panics if `src` or `acc` is too short for `shape` and `rows` (a caller bug, never user input).
pub fn accumulate_bilinear(
    path: SimdPath,
    w: &Warp,
    src: &[f32],
    acc: &mut [f32],
    shape: SliceShape,
    rows: std::ops::Range<usize>,
) {
    check_bounds(src, acc, shape, &rows);
    interpolate::<false>(path, w, [src, src], 0.0, acc, shape, rows);
}

/// Accumulates one sample's trilinear interpolation at the warped points of rows `rows` into
/// `acc`: the bilinear values of `src[0]` (the heading point below ζ3') and `src[1]` (the one
/// above), mixed by the heading fraction `f3` (module documentation: "Trilinear successors").
///
/// Panics if a source or `acc` is too short for `shape` and `rows`, or `f3` is not in [0, 1)
/// (a caller bug, never user input).
pub fn accumulate_trilinear(
    path: SimdPath,
    w: &Warp,
    src: [&[f32]; 2],
    f3: f32,
    acc: &mut [f32],
    shape: SliceShape,
    rows: std::ops::Range<usize>,
) {
    check_bounds(src[0], acc, shape, &rows);
    check_bounds(src[1], acc, shape, &rows);
    assert!(
        (0.0..1.0).contains(&f3),
        "heading weight {f3} outside [0, 1)"
    );
    interpolate::<true>(path, w, src, f3, acc, shape, rows);
}

/// The bilinear (`TRI` false: `src[0]` only) or trilinear interpolation, by path; the bounds are
/// checked by the callers.
fn interpolate<const TRI: bool>(
    path: SimdPath,
    w: &Warp,
    src: [&[f32]; 2],
    f3: f32,
    acc: &mut [f32],
    shape: SliceShape,
    rows: std::ops::Range<usize>,
) {
    match path {
        // SAFETY: as in `accumulate`: the path is available and the callers' asserts bound
        // every access.
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx2 if path.is_available() => unsafe {
            x86::bilinear_avx2::<TRI>(w, src, f3, acc, shape, rows)
        },
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx512 if path.is_available() => unsafe {
            x86::bilinear_avx512::<TRI>(w, src, f3, acc, shape, rows)
        },
        _ => bilinear_scalar::<TRI>(w, src, f3, acc, shape, rows),
    }
}

/// The interpolated value from the four corners and the weights: the one formula of every path.
#[inline(always)]
fn bilinear(v00: f32, v01: f32, v10: f32, v11: f32, f1: f32, f2: f32) -> f32 {
    let a = v00 + f1 * (v01 - v00);
    let b = v10 + f1 * (v11 - v10);
    a + f2 * (b - a)
}

/// The heading mix of two bilinear values: the one formula of every path.
#[inline(always)]
fn heading_mix(a: f32, b: f32, f3: f32) -> f32 {
    a + f3 * (b - a)
}

fn bilinear_scalar<const TRI: bool>(
    w: &Warp,
    [src, src2]: [&[f32]; 2],
    f3: f32,
    acc: &mut [f32],
    shape: SliceShape,
    rows: std::ops::Range<usize>,
) {
    let (n1m, n2m) = ((shape.n1 - 1) as i32, (shape.n2 - 1) as i32);
    let (u1max, u2max) = (n1m << FRAC_BITS, n2m << FRAC_BITS);
    let n1 = shape.n1 as i32;
    for j2 in rows {
        let r1 = w.a12 * j2 as i32 + w.b1 - HALF;
        let r2 = w.a22 * j2 as i32 + w.b2 - HALF;
        let row = &mut acc[j2 * shape.stride..(j2 + 1) * shape.stride];
        for (j1, slot) in row.iter_mut().enumerate() {
            let u1 = (w.a11 * j1 as i32 + r1).clamp(0, u1max);
            let u2 = (w.a21 * j1 as i32 + r2).clamp(0, u2max);
            let (t1, t2) = (u1 >> FRAC_BITS, u2 >> FRAC_BITS);
            let f1 = (u1 & FRAC_MASK) as f32 * WEIGHT_UNIT;
            let f2 = (u2 & FRAC_MASK) as f32 * WEIGHT_UNIT;
            let i00 = (t2 * n1 + t1) as usize;
            let d1 = usize::from(t1 < n1m);
            let d2 = if t2 < n2m { shape.n1 } else { 0 };
            let corners =
                |s: &[f32]| bilinear(s[i00], s[i00 + d1], s[i00 + d2], s[i00 + d2 + d1], f1, f2);
            let a = corners(src);
            *slot += if TRI {
                heading_mix(a, corners(src2), f3)
            } else {
                a
            };
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{SliceShape, Warp, FRAC_BITS};
    use std::arch::x86_64::*;

    const SHIFT: i32 = FRAC_BITS as i32;

    /// Source indices of one row, 8 lanes at a time, written to `out[..shape.stride]`.
    #[target_feature(enable = "avx2")]
    unsafe fn row_indices_avx2(w: &Warp, shape: SliceShape, j2: usize, out: *mut i32) {
        let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let zero = _mm256_setzero_si256();
        let n1 = _mm256_set1_epi32(shape.n1 as i32);
        let n1m = _mm256_set1_epi32(shape.n1 as i32 - 1);
        let n2m = _mm256_set1_epi32(shape.n2 as i32 - 1);
        let j2 = j2 as i32;
        let mut u1 = _mm256_add_epi32(
            _mm256_set1_epi32(w.a12 * j2 + w.b1),
            _mm256_mullo_epi32(lane, _mm256_set1_epi32(w.a11)),
        );
        let mut u2 = _mm256_add_epi32(
            _mm256_set1_epi32(w.a22 * j2 + w.b2),
            _mm256_mullo_epi32(lane, _mm256_set1_epi32(w.a21)),
        );
        let (d1, d2) = (_mm256_set1_epi32(8 * w.a11), _mm256_set1_epi32(8 * w.a21));
        let mut c = 0;
        while c < shape.stride {
            let t1 = _mm256_min_epi32(_mm256_max_epi32(_mm256_srai_epi32::<SHIFT>(u1), zero), n1m);
            let t2 = _mm256_min_epi32(_mm256_max_epi32(_mm256_srai_epi32::<SHIFT>(u2), zero), n2m);
            let i = _mm256_add_epi32(_mm256_mullo_epi32(t2, n1), t1);
            _mm256_storeu_si256(out.add(c) as *mut __m256i, i);
            u1 = _mm256_add_epi32(u1, d1);
            u2 = _mm256_add_epi32(u2, d2);
            c += 8;
        }
    }

    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn accumulate_avx2(
        w: &Warp,
        src: &[f32],
        acc: &mut [f32],
        shape: SliceShape,
        rows: std::ops::Range<usize>,
    ) {
        // Every entry read below is written first by `row_indices_avx2`; leaving the buffer
        // uninitialized saves clearing 8 KiB per call.
        let mut buf = std::mem::MaybeUninit::<[i32; super::MAX_AXIS_POINTS]>::uninit();
        let idx = buf.as_mut_ptr() as *mut i32;
        let base = src.as_ptr();
        for j2 in rows {
            row_indices_avx2(w, shape, j2, idx);
            let out = acc.as_mut_ptr().add(j2 * shape.stride);
            for k in 0..shape.stride {
                // Indices are clamped into the slice by `row_indices_avx2`.
                *out.add(k) += *base.add(*idx.add(k) as usize);
            }
        }
    }

    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn accumulate_avx512(
        w: &Warp,
        src: &[f32],
        acc: &mut [f32],
        shape: SliceShape,
        rows: std::ops::Range<usize>,
    ) {
        let lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        let zero = _mm512_setzero_si512();
        let n1 = _mm512_set1_epi32(shape.n1 as i32);
        let n1m = _mm512_set1_epi32(shape.n1 as i32 - 1);
        let n2m = _mm512_set1_epi32(shape.n2 as i32 - 1);
        let (d1, d2) = (_mm512_set1_epi32(16 * w.a11), _mm512_set1_epi32(16 * w.a21));
        let base = src.as_ptr();
        for j2 in rows {
            let j2i = j2 as i32;
            let mut u1 = _mm512_add_epi32(
                _mm512_set1_epi32(w.a12 * j2i + w.b1),
                _mm512_mullo_epi32(lane, _mm512_set1_epi32(w.a11)),
            );
            let mut u2 = _mm512_add_epi32(
                _mm512_set1_epi32(w.a22 * j2i + w.b2),
                _mm512_mullo_epi32(lane, _mm512_set1_epi32(w.a21)),
            );
            let out = acc.as_mut_ptr().add(j2 * shape.stride);
            let mut c = 0;
            while c < shape.stride {
                let t1 = _mm512_min_epi32(
                    _mm512_max_epi32(_mm512_srai_epi32::<FRAC_BITS>(u1), zero),
                    n1m,
                );
                let t2 = _mm512_min_epi32(
                    _mm512_max_epi32(_mm512_srai_epi32::<FRAC_BITS>(u2), zero),
                    n2m,
                );
                let i = _mm512_add_epi32(_mm512_mullo_epi32(t2, n1), t1);
                let g = _mm512_i32gather_ps::<4>(i, base);
                let p = out.add(c);
                _mm512_storeu_ps(p, _mm512_add_ps(_mm512_loadu_ps(p), g));
                u1 = _mm512_add_epi32(u1, d1);
                u2 = _mm512_add_epi32(u2, d2);
                c += 16;
            }
        }
    }

    /// Corner index, steps to the ζ1 and ζ2 neighbours, and the weights of one row, 8 lanes at
    /// a time (the bilinear form of `row_indices_avx2`).
    #[target_feature(enable = "avx2")]
    unsafe fn row_corners_avx2(w: &Warp, shape: SliceShape, j2: usize, out: CornerPtrs) {
        let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let zero = _mm256_setzero_si256();
        let one = _mm256_set1_epi32(1);
        let n1 = _mm256_set1_epi32(shape.n1 as i32);
        let n1m = _mm256_set1_epi32(shape.n1 as i32 - 1);
        let n2m = _mm256_set1_epi32(shape.n2 as i32 - 1);
        let u1max = _mm256_set1_epi32((shape.n1 as i32 - 1) << SHIFT);
        let u2max = _mm256_set1_epi32((shape.n2 as i32 - 1) << SHIFT);
        let mask = _mm256_set1_epi32(super::FRAC_MASK);
        let unit = _mm256_set1_ps(super::WEIGHT_UNIT);
        let j2 = j2 as i32;
        let mut u1 = _mm256_add_epi32(
            _mm256_set1_epi32(w.a12 * j2 + w.b1 - super::HALF),
            _mm256_mullo_epi32(lane, _mm256_set1_epi32(w.a11)),
        );
        let mut u2 = _mm256_add_epi32(
            _mm256_set1_epi32(w.a22 * j2 + w.b2 - super::HALF),
            _mm256_mullo_epi32(lane, _mm256_set1_epi32(w.a21)),
        );
        let (d1, d2) = (_mm256_set1_epi32(8 * w.a11), _mm256_set1_epi32(8 * w.a21));
        let mut c = 0;
        while c < shape.stride {
            let c1 = _mm256_min_epi32(_mm256_max_epi32(u1, zero), u1max);
            let c2 = _mm256_min_epi32(_mm256_max_epi32(u2, zero), u2max);
            let t1 = _mm256_srai_epi32::<SHIFT>(c1);
            let t2 = _mm256_srai_epi32::<SHIFT>(c2);
            let i = _mm256_add_epi32(_mm256_mullo_epi32(t2, n1), t1);
            // 1 where t < n − 1 (cmpgt gives −1), times the step.
            let s1 = _mm256_and_si256(_mm256_cmpgt_epi32(n1m, t1), one);
            let s2 = _mm256_and_si256(_mm256_cmpgt_epi32(n2m, t2), n1);
            let f1 = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(c1, mask)), unit);
            let f2 = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(c2, mask)), unit);
            _mm256_storeu_si256(out.idx.add(c) as *mut __m256i, i);
            _mm256_storeu_si256(out.step1.add(c) as *mut __m256i, s1);
            _mm256_storeu_si256(out.step2.add(c) as *mut __m256i, s2);
            _mm256_storeu_ps(out.f1.add(c), f1);
            _mm256_storeu_ps(out.f2.add(c), f2);
            u1 = _mm256_add_epi32(u1, d1);
            u2 = _mm256_add_epi32(u2, d2);
            c += 8;
        }
    }

    /// One row's corners and weights (`row_corners_avx2`), MAX_AXIS_POINTS entries each.
    #[derive(Clone, Copy)]
    struct CornerPtrs {
        idx: *mut i32,
        step1: *mut i32,
        step2: *mut i32,
        f1: *mut f32,
        f2: *mut f32,
    }

    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn bilinear_avx2<const TRI: bool>(
        w: &Warp,
        src: [&[f32]; 2],
        f3: f32,
        acc: &mut [f32],
        shape: SliceShape,
        rows: std::ops::Range<usize>,
    ) {
        // Every entry read below is written first by `row_corners_avx2` (through raw pointers:
        // no reference to the uninitialized buffers is made).
        const N: usize = super::MAX_AXIS_POINTS;
        let mut ints = std::mem::MaybeUninit::<[i32; 3 * N]>::uninit();
        let mut floats = std::mem::MaybeUninit::<[f32; 2 * N]>::uninit();
        let (pi, pf) = (
            ints.as_mut_ptr() as *mut i32,
            floats.as_mut_ptr() as *mut f32,
        );
        let k = CornerPtrs {
            idx: pi,
            step1: pi.add(N),
            step2: pi.add(2 * N),
            f1: pf,
            f2: pf.add(N),
        };
        let (base, base2) = (src[0].as_ptr(), src[1].as_ptr());
        for j2 in rows {
            row_corners_avx2(w, shape, j2, k);
            let out = acc.as_mut_ptr().add(j2 * shape.stride);
            for c in 0..shape.stride {
                // Corners are clamped into the slice by `row_corners_avx2`.
                let i = *k.idx.add(c) as usize;
                let s1 = *k.step1.add(c) as usize;
                let s2 = *k.step2.add(c) as usize;
                let (f1, f2) = (*k.f1.add(c), *k.f2.add(c));
                let corners = |b: *const f32| {
                    super::bilinear(
                        *b.add(i),
                        *b.add(i + s1),
                        *b.add(i + s2),
                        *b.add(i + s2 + s1),
                        f1,
                        f2,
                    )
                };
                let a = corners(base);
                *out.add(c) += if TRI {
                    super::heading_mix(a, corners(base2), f3)
                } else {
                    a
                };
            }
        }
    }

    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn bilinear_avx512<const TRI: bool>(
        w: &Warp,
        src: [&[f32]; 2],
        f3: f32,
        acc: &mut [f32],
        shape: SliceShape,
        rows: std::ops::Range<usize>,
    ) {
        let lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        let zero = _mm512_setzero_si512();
        let one = _mm512_set1_epi32(1);
        let n1 = _mm512_set1_epi32(shape.n1 as i32);
        let n1m = _mm512_set1_epi32(shape.n1 as i32 - 1);
        let n2m = _mm512_set1_epi32(shape.n2 as i32 - 1);
        let u1max = _mm512_set1_epi32((shape.n1 as i32 - 1) << FRAC_BITS);
        let u2max = _mm512_set1_epi32((shape.n2 as i32 - 1) << FRAC_BITS);
        let mask = _mm512_set1_epi32(super::FRAC_MASK);
        let unit = _mm512_set1_ps(super::WEIGHT_UNIT);
        let (d1, d2) = (_mm512_set1_epi32(16 * w.a11), _mm512_set1_epi32(16 * w.a21));
        let (base, base2) = (src[0].as_ptr(), src[1].as_ptr());
        let w3 = _mm512_set1_ps(f3);
        for j2 in rows {
            let j2i = j2 as i32;
            let mut u1 = _mm512_add_epi32(
                _mm512_set1_epi32(w.a12 * j2i + w.b1 - super::HALF),
                _mm512_mullo_epi32(lane, _mm512_set1_epi32(w.a11)),
            );
            let mut u2 = _mm512_add_epi32(
                _mm512_set1_epi32(w.a22 * j2i + w.b2 - super::HALF),
                _mm512_mullo_epi32(lane, _mm512_set1_epi32(w.a21)),
            );
            let out = acc.as_mut_ptr().add(j2 * shape.stride);
            let mut c = 0;
            while c < shape.stride {
                let c1 = _mm512_min_epi32(_mm512_max_epi32(u1, zero), u1max);
                let c2 = _mm512_min_epi32(_mm512_max_epi32(u2, zero), u2max);
                let t1 = _mm512_srai_epi32::<FRAC_BITS>(c1);
                let t2 = _mm512_srai_epi32::<FRAC_BITS>(c2);
                let i00 = _mm512_add_epi32(_mm512_mullo_epi32(t2, n1), t1);
                let s1 = _mm512_maskz_mov_epi32(_mm512_cmplt_epi32_mask(t1, n1m), one);
                let s2 = _mm512_maskz_mov_epi32(_mm512_cmplt_epi32_mask(t2, n2m), n1);
                let i01 = _mm512_add_epi32(i00, s1);
                let i10 = _mm512_add_epi32(i00, s2);
                let i11 = _mm512_add_epi32(i10, s1);
                let f1 = _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_and_si512(c1, mask)), unit);
                let f2 = _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_and_si512(c2, mask)), unit);
                // The formula of `super::bilinear`, one rounded operation at a time.
                let corners = |b: *const f32| {
                    let v00 = _mm512_i32gather_ps::<4>(i00, b);
                    let v01 = _mm512_i32gather_ps::<4>(i01, b);
                    let v10 = _mm512_i32gather_ps::<4>(i10, b);
                    let v11 = _mm512_i32gather_ps::<4>(i11, b);
                    let a = _mm512_add_ps(v00, _mm512_mul_ps(f1, _mm512_sub_ps(v01, v00)));
                    let b = _mm512_add_ps(v10, _mm512_mul_ps(f1, _mm512_sub_ps(v11, v10)));
                    _mm512_add_ps(a, _mm512_mul_ps(f2, _mm512_sub_ps(b, a)))
                };
                let a = corners(base);
                // And `super::heading_mix`.
                let v = if TRI {
                    let b = corners(base2);
                    _mm512_add_ps(a, _mm512_mul_ps(w3, _mm512_sub_ps(b, a)))
                } else {
                    a
                };
                let p = out.add(c);
                _mm512_storeu_ps(p, _mm512_add_ps(_mm512_loadu_ps(p), v));
                u1 = _mm512_add_epi32(u1, d1);
                u2 = _mm512_add_epi32(u2, d2);
                c += 16;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn every_available_path_matches_scalar_exactly() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for (n1, n2) in [(127, 127), (5, 3), (17, 17), (1, 4)] {
            let shape = SliceShape::new(n1, n2);
            let src: Vec<f32> = (0..n1 * n2).map(|_| rng.random::<f32>() * 300.0).collect();
            assert!(n1 <= MAX_AXIS_POINTS);
            for _ in 0..50 {
                let th: f64 = rng.random_range(-3.2..3.2);
                let (s, c) = th.sin_cos();
                let off = [n1 as f64, n2 as f64].map(|n| rng.random_range(-0.5 * n..1.5 * n));
                let w = Warp::from_affine([[c, s], [-s, c]], off);
                assert_paths_agree("nearest", shape, |path, acc| {
                    accumulate(path, &w, &src, acc, shape, 0..shape.n2)
                });
            }
        }
    }

    #[test]
    fn small_rotations_and_stretches_match_scalar_exactly() {
        // Near-axis-aligned warps with unequal steps put many lanes on shared rows, exact row
        // boundaries and the clamped edges; narrow slices put the row ends inside one vector.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for (n1, n2) in [(127, 127), (32, 9), (45, 61), (33, 2)] {
            let shape = SliceShape::new(n1, n2);
            let src: Vec<f32> = (0..n1 * n2).map(|_| rng.random::<f32>()).collect();
            for trial in 0..400 {
                // Angle scale 0, 1, 2 crossed with the four stretches below.
                let th: f64 = rng.random_range(-0.12..0.12) * ((trial / 4) % 3) as f64;
                let (s, c) = th.sin_cos();
                let k: f64 = [1.0, 0.5, 2.0, 1.25][trial % 4];
                let off = [n1 as f64, n2 as f64].map(|n| rng.random_range(-0.3 * n..0.3 * n));
                let w = Warp::from_affine([[c * k, s], [-s * k, c]], off);
                assert_paths_agree("nearest", shape, |path, acc| {
                    accumulate(path, &w, &src, acc, shape, 0..shape.n2)
                });
            }
        }
    }

    #[test]
    fn identity_warp_copies_the_slice() {
        let shape = SliceShape::new(7, 3);
        let src: Vec<f32> = (0..21).map(|i| i as f32).collect();
        let w = Warp::from_affine([[1.0, 0.0], [0.0, 1.0]], [0.0, 0.0]);
        let mut acc = vec![0.0; shape.stride * 3];
        accumulate(SimdPath::detect(), &w, &src, &mut acc, shape, 0..3);
        for j2 in 0..3 {
            for j1 in 0..7 {
                assert_eq!(acc[j2 * shape.stride + j1], (j2 * 7 + j1) as f32);
            }
        }
    }

    /// Every available path accumulates, bit for bit, what the scalar path does with `run`
    /// (one kernel call over the whole slice); `what` names it in the message.
    fn assert_paths_agree(what: &str, shape: SliceShape, run: impl Fn(SimdPath, &mut [f32])) {
        let mut want = vec![0.0f32; shape.stride * shape.n2];
        run(SimdPath::Scalar, &mut want);
        for path in [SimdPath::Avx2, SimdPath::Avx512] {
            if path.is_available() {
                let mut got = vec![0.0f32; shape.stride * shape.n2];
                run(path, &mut got);
                let same = got
                    .iter()
                    .zip(&want)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "{path:?} {what} differs from scalar ({shape:?})");
            }
        }
    }

    /// The warped point of lane (j1, j2) in grid units, as the interpolating kernels' fixed
    /// point has it, or None where it lies beyond the slice (where they clamp).
    fn warped_inside(w: &Warp, shape: SliceShape, j1: usize, j2: usize) -> Option<(f64, f64)> {
        let u1 = w.a11 * j1 as i32 + w.a12 * j2 as i32 + w.b1 - HALF;
        let u2 = w.a21 * j1 as i32 + w.a22 * j2 as i32 + w.b2 - HALF;
        let max1 = ((shape.n1 - 1) as i32) << FRAC_BITS;
        let max2 = ((shape.n2 - 1) as i32) << FRAC_BITS;
        ((0..=max1).contains(&u1) && (0..=max2).contains(&u2))
            .then(|| (u1 as f64 / ONE, u2 as f64 / ONE))
    }

    #[test]
    fn bilinear_paths_match_scalar_exactly() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for (n1, n2) in [(127, 127), (5, 3), (17, 17), (1, 4), (4, 1), (33, 2)] {
            let shape = SliceShape::new(n1, n2);
            let src: Vec<f32> = (0..n1 * n2).map(|_| rng.random::<f32>() * 300.0).collect();
            for trial in 0..200 {
                let th: f64 = rng.random_range(-3.2..3.2) * if trial % 2 == 0 { 1.0 } else { 0.03 };
                let (s, c) = th.sin_cos();
                let k: f64 = [1.0, 0.5, 2.0, 1.25][trial % 4];
                let off = [n1 as f64, n2 as f64].map(|n| rng.random_range(-0.5 * n..1.5 * n));
                let w = Warp::from_affine([[c * k, s], [-s * k, c]], off);
                assert_paths_agree("bilinear", shape, |path, acc| {
                    accumulate_bilinear(path, &w, &src, acc, shape, 0..n2)
                });
            }
        }
    }

    #[test]
    fn bilinear_is_exact_on_affine_values() {
        // V = 3 + 2·t1 − 5·t2 (grid units): its interpolation at any warped point inside the
        // slice is V at that point, exactly (small integers and 14-bit weights: no rounding).
        let (n1, n2) = (40, 30);
        let shape = SliceShape::new(n1, n2);
        let v = |x: f64, y: f64| 3.0 + 2.0 * x - 5.0 * y;
        let src: Vec<f32> = (0..n1 * n2)
            .map(|i| v((i % n1) as f64, (i / n1) as f64) as f32)
            .collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut inside = 0;
        for _ in 0..100 {
            let th: f64 = rng.random_range(-0.6..0.6);
            let (s, c) = th.sin_cos();
            let off = [rng.random_range(-8.0..8.0), rng.random_range(-8.0..8.0)];
            let w = Warp::from_affine([[c, s], [-s, c]], off);
            for path in [SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512] {
                if !path.is_available() {
                    continue;
                }
                let mut acc = vec![0.0f32; shape.stride * n2];
                accumulate_bilinear(path, &w, &src, &mut acc, shape, 0..n2);
                for j2 in 0..n2 {
                    for j1 in 0..n1 {
                        if let Some((x, y)) = warped_inside(&w, shape, j1, j2) {
                            assert_eq!(acc[j2 * shape.stride + j1] as f64, v(x, y), "{path:?}");
                            inside += 1;
                        }
                    }
                }
            }
        }
        assert!(inside > 50_000, "{inside}");
    }

    #[test]
    fn bilinear_clamps_onto_the_edges_like_q() {
        // Points beyond the slice read its edge: a shift of 100 steps in +ζ1 reads column n1 − 1
        // everywhere, as the nearest successor does; beyond a corner both read the corner.
        let (n1, n2) = (9, 7);
        let shape = SliceShape::new(n1, n2);
        let src: Vec<f32> = (0..n1 * n2).map(|i| (i * i % 17) as f32).collect();
        for (b, path) in [
            ([100.0, 0.0], SimdPath::Scalar),
            ([100.0, -50.0], SimdPath::detect()),
        ] {
            let w = Warp::from_affine([[1.0, 0.0], [0.0, 1.0]], b);
            let mut near = vec![0.0f32; shape.stride * n2];
            let mut lin = vec![0.0f32; shape.stride * n2];
            accumulate(path, &w, &src, &mut near, shape, 0..n2);
            accumulate_bilinear(path, &w, &src, &mut lin, shape, 0..n2);
            for j2 in 0..n2 {
                for j1 in 0..n1 {
                    let k = j2 * shape.stride + j1;
                    assert_eq!(lin[k], near[k], "({j1}, {j2}) with b = {b:?}");
                }
            }
        }
        // Halfway between two columns on the edge row: their mean.
        let w = Warp::from_affine([[1.0, 0.0], [0.0, 1.0]], [0.5, -50.0]);
        let mut lin = vec![0.0f32; shape.stride * n2];
        accumulate_bilinear(SimdPath::Scalar, &w, &src, &mut lin, shape, 0..n2);
        assert_eq!(lin[3], 0.5 * (src[3] + src[4]));
    }

    #[test]
    fn trilinear_paths_match_scalar_exactly() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for (n1, n2) in [(127, 127), (5, 3), (17, 17), (1, 4), (4, 1), (33, 2)] {
            let shape = SliceShape::new(n1, n2);
            let lo: Vec<f32> = (0..n1 * n2).map(|_| rng.random::<f32>() * 300.0).collect();
            let hi: Vec<f32> = (0..n1 * n2).map(|_| rng.random::<f32>() * 300.0).collect();
            for trial in 0..100 {
                let th: f64 = rng.random_range(-3.2..3.2) * if trial % 2 == 0 { 1.0 } else { 0.03 };
                let (s, c) = th.sin_cos();
                let off = [n1 as f64, n2 as f64].map(|n| rng.random_range(-0.5 * n..1.5 * n));
                let w = Warp::from_affine([[c, s], [-s, c]], off);
                let f3 = rng.random_range(0..1u32 << FRAC_BITS) as f32 * WEIGHT_UNIT;
                assert_paths_agree("trilinear", shape, |path, acc| {
                    accumulate_trilinear(path, &w, [&lo, &hi], f3, acc, shape, 0..n2)
                });
            }
        }
    }

    #[test]
    fn trilinear_is_exact_on_trilinear_values_and_bilinear_at_a_heading_point() {
        // V = 3 + 2·t1 − 5·t2 + 4·t3 (grid units, t3 = 0 on the lower heading's slice and 1 on
        // the upper's): the trilinear read at any warped point inside the slice and any heading
        // fraction is V there, exactly.
        let (n1, n2) = (40, 30);
        let shape = SliceShape::new(n1, n2);
        let v = |x: f64, y: f64, h: f64| 3.0 + 2.0 * x - 5.0 * y + 4.0 * h;
        let slice = |h: f64| -> Vec<f32> {
            (0..n1 * n2)
                .map(|i| v((i % n1) as f64, (i / n1) as f64, h) as f32)
                .collect()
        };
        let (lo, hi) = (slice(0.0), slice(1.0));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let mut inside = 0;
        for trial in 0..60 {
            let th: f64 = rng.random_range(-0.6..0.6);
            let (s, c) = th.sin_cos();
            let off = [rng.random_range(-8.0..8.0), rng.random_range(-8.0..8.0)];
            let w = Warp::from_affine([[c, s], [-s, c]], off);
            let k3 = if trial == 0 {
                0
            } else {
                rng.random_range(0..1u32 << FRAC_BITS)
            };
            let f3 = k3 as f32 * WEIGHT_UNIT;
            for path in [SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512] {
                if !path.is_available() {
                    continue;
                }
                let mut acc = vec![0.0f32; shape.stride * n2];
                accumulate_trilinear(path, &w, [&lo, &hi], f3, &mut acc, shape, 0..n2);
                if k3 == 0 {
                    // At a heading point the read is the bilinear read of its slice, bit for bit.
                    let mut bi = vec![0.0f32; shape.stride * n2];
                    accumulate_bilinear(path, &w, &lo, &mut bi, shape, 0..n2);
                    assert!(acc.iter().zip(&bi).all(|(a, b)| a.to_bits() == b.to_bits()));
                }
                for j2 in 0..n2 {
                    for j1 in 0..n1 {
                        if let Some((x, y)) = warped_inside(&w, shape, j1, j2) {
                            let want = v(x, y, f3 as f64);
                            assert_eq!(acc[j2 * shape.stride + j1] as f64, want, "{path:?}");
                            inside += 1;
                        }
                    }
                }
            }
        }
        assert!(inside > 30_000, "{inside}");
    }

    #[test]
    fn successor_names_parse_and_bad_ones_are_refused() {
        assert_eq!(Successor::parse("nearest").unwrap(), Successor::Nearest);
        assert_eq!(
            Successor::parse("multilinear").unwrap(),
            Successor::Multilinear
        );
        assert_eq!(Successor::parse("trilinear").unwrap(), Successor::Trilinear);
        let e = Successor::parse("cubic").unwrap_err().to_string();
        assert!(
            e.contains("successor") && e.contains("nearest, multilinear, trilinear"),
            "{e}"
        );
    }
}
