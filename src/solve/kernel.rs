//! The hot loop of the stochastic solve: for one Monte Carlo sample, warp every position of a
//! (ζ1, ζ2) slice by the sample's rigid motion, round to the nearest grid point (eq. 19, with the
//! edges clamped), gather V_{k+1} there and accumulate (see ../shared DESIGN: "why the
//! stochastic solve can be fast").
//!
//! All paths compute, lane by lane and in this order, in f32:
//!
//! ```text
//! r1 = a12·j2 + b1,  r2 = a22·j2 + b2                 (per row j2)
//! t1 = min(max(floor(a11·j1 + r1), 0), n1 − 1)
//! t2 = min(max(floor(a21·j1 + r2), 0), n2 − 1)
//! acc[j2·stride + j1] += src[(t2·n1 + t1) as usize]
//! ```
//!
//! with separate multiplies and adds (never fused), so the scalar, AVX2 and AVX-512 paths give
//! bit-identical sums. The ½ of round-half-up is folded into b1 and b2. Rows are padded to
//! `stride` (a multiple of 16) lanes; padding lanes read clamped, valid indices and are ignored.

use crate::{Error, Result};

/// One sample's rigid motion in grid units: the source point of lane (j1, j2) is
/// (a11·j1 + a12·j2 + b1 − ½, a21·j1 + a22·j2 + b2 − ½).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Warp {
    /// ∂u1/∂j1.
    pub a11: f32,
    /// ∂u1/∂j2.
    pub a12: f32,
    /// u1 at the origin, plus ½.
    pub b1: f32,
    /// ∂u2/∂j1.
    pub a21: f32,
    /// ∂u2/∂j2.
    pub a22: f32,
    /// u2 at the origin, plus ½.
    pub b2: f32,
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
                    "one of auto, avx512, avx2, scalar",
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
    assert!(src.len() >= shape.n1 * shape.n2, "source slice too short");
    assert!(rows.end <= shape.n2 && acc.len() >= rows.end * shape.stride);
    assert!(shape.stride.is_multiple_of(16) && shape.stride >= shape.n1);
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

fn accumulate_scalar(
    w: &Warp,
    src: &[f32],
    acc: &mut [f32],
    shape: SliceShape,
    rows: std::ops::Range<usize>,
) {
    let (n1f, n1m, n2m) = (
        shape.n1 as f32,
        (shape.n1 - 1) as f32,
        (shape.n2 - 1) as f32,
    );
    for j2 in rows {
        let j2f = j2 as f32;
        let r1 = w.a12 * j2f + w.b1;
        let r2 = w.a22 * j2f + w.b2;
        let row = &mut acc[j2 * shape.stride..(j2 + 1) * shape.stride];
        for (j1, slot) in row.iter_mut().enumerate() {
            let j = j1 as f32;
            let t1 = (w.a11 * j + r1).floor().max(0.0).min(n1m);
            let t2 = (w.a21 * j + r2).floor().max(0.0).min(n2m);
            *slot += src[(t2 * n1f + t1) as usize];
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{SliceShape, Warp};
    use std::arch::x86_64::*;

    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn accumulate_avx2(
        w: &Warp,
        src: &[f32],
        acc: &mut [f32],
        shape: SliceShape,
        rows: std::ops::Range<usize>,
    ) {
        let lane = _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0);
        let (a11, a21) = (_mm256_set1_ps(w.a11), _mm256_set1_ps(w.a21));
        let zero = _mm256_setzero_ps();
        let n1f = _mm256_set1_ps(shape.n1 as f32);
        let n1m = _mm256_set1_ps((shape.n1 - 1) as f32);
        let n2m = _mm256_set1_ps((shape.n2 - 1) as f32);
        let base = src.as_ptr();
        for j2 in rows {
            let j2f = j2 as f32;
            let r1 = _mm256_set1_ps(w.a12 * j2f + w.b1);
            let r2 = _mm256_set1_ps(w.a22 * j2f + w.b2);
            let out = acc.as_mut_ptr().add(j2 * shape.stride);
            let mut c = 0;
            while c < shape.stride {
                let j = _mm256_add_ps(_mm256_set1_ps(c as f32), lane);
                let u1 = _mm256_add_ps(_mm256_mul_ps(a11, j), r1);
                let u2 = _mm256_add_ps(_mm256_mul_ps(a21, j), r2);
                let t1 = _mm256_min_ps(_mm256_max_ps(_mm256_floor_ps(u1), zero), n1m);
                let t2 = _mm256_min_ps(_mm256_max_ps(_mm256_floor_ps(u2), zero), n2m);
                let idx = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(t2, n1f), t1));
                let g = _mm256_i32gather_ps::<4>(base, idx);
                let p = out.add(c);
                _mm256_storeu_ps(p, _mm256_add_ps(_mm256_loadu_ps(p), g));
                c += 8;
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
        let lane = _mm512_setr_ps(
            0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0, 15.0,
        );
        let (a11, a21) = (_mm512_set1_ps(w.a11), _mm512_set1_ps(w.a21));
        let zero = _mm512_setzero_ps();
        let n1f = _mm512_set1_ps(shape.n1 as f32);
        let n1m = _mm512_set1_ps((shape.n1 - 1) as f32);
        let n2m = _mm512_set1_ps((shape.n2 - 1) as f32);
        let base = src.as_ptr();
        const FLOOR: i32 = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC;
        for j2 in rows {
            let j2f = j2 as f32;
            let r1 = _mm512_set1_ps(w.a12 * j2f + w.b1);
            let r2 = _mm512_set1_ps(w.a22 * j2f + w.b2);
            let out = acc.as_mut_ptr().add(j2 * shape.stride);
            let mut c = 0;
            while c < shape.stride {
                let j = _mm512_add_ps(_mm512_set1_ps(c as f32), lane);
                let u1 = _mm512_add_ps(_mm512_mul_ps(a11, j), r1);
                let u2 = _mm512_add_ps(_mm512_mul_ps(a21, j), r2);
                let t1 = _mm512_min_ps(_mm512_max_ps(_mm512_roundscale_ps::<FLOOR>(u1), zero), n1m);
                let t2 = _mm512_min_ps(_mm512_max_ps(_mm512_roundscale_ps::<FLOOR>(u2), zero), n2m);
                let idx = _mm512_cvttps_epi32(_mm512_add_ps(_mm512_mul_ps(t2, n1f), t1));
                let g = _mm512_i32gather_ps::<4>(idx, base);
                let p = out.add(c);
                _mm512_storeu_ps(p, _mm512_add_ps(_mm512_loadu_ps(p), g));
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
            for _ in 0..50 {
                let th: f32 = rng.random_range(-3.2..3.2);
                let (s, c) = th.sin_cos();
                let w = Warp {
                    a11: c,
                    a12: s,
                    b1: rng.random_range(-20.0..20.0),
                    a21: -s,
                    a22: c,
                    b2: rng.random_range(-20.0..20.0),
                };
                let mut want = vec![0.0f32; shape.stride * n2];
                accumulate(SimdPath::Scalar, &w, &src, &mut want, shape, 0..n2);
                for path in [SimdPath::Avx2, SimdPath::Avx512] {
                    if !path.is_available() {
                        continue;
                    }
                    let mut got = vec![0.0f32; shape.stride * n2];
                    accumulate(path, &w, &src, &mut got, shape, 0..n2);
                    assert_eq!(got, want, "{path:?} differs from scalar");
                }
            }
        }
    }

    #[test]
    fn identity_warp_copies_the_slice() {
        let shape = SliceShape::new(7, 3);
        let src: Vec<f32> = (0..21).map(|i| i as f32).collect();
        let w = Warp {
            a11: 1.0,
            a22: 1.0,
            b1: 0.5,
            b2: 0.5,
            ..Warp::default()
        };
        let mut acc = vec![0.0; shape.stride * 3];
        accumulate(SimdPath::detect(), &w, &src, &mut acc, shape, 0..3);
        for j2 in 0..3 {
            for j1 in 0..7 {
                assert_eq!(acc[j2 * shape.stride + j1], (j2 * 7 + j1) as f32);
            }
        }
    }
}
