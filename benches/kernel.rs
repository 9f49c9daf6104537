//! Throughput of the gather kernel on a paper-size slice (127 × 127), every available path, in
//! one run: `cargo bench --bench kernel`. Prints sample-lookups per second and the ratio to the
//! scalar path; on an AVX-512 CPU also the gather ceiling: the same gathers, accumulation and
//! memory traffic with the per-lane index arithmetic taken out (each sample's source indices of
//! one row, computed beforehand and shifted by whole rows), which bounds what any faster index
//! computation could gain. The same for the bilinear (multilinear-successor) kernel of every
//! path (`*-ml`), whose ceiling is a quarter of the gather ceiling: four gathers per lane; and
//! the trilinear (heading-interpolated) one (`*-tl`), two slices per sample: an eighth.

use rand::{Rng, SeedableRng};
use std::time::Instant;
use uavtrack::solve::kernel::{
    accumulate, accumulate_bilinear, accumulate_trilinear, SimdPath, SliceShape, Warp,
};

/// One contender: adds every sample's warped slice into the accumulators once.
type Sweep<'a> = Box<dyn FnMut(&mut [f32]) + 'a>;

fn main() {
    let shape = SliceShape::new(127, 127);
    let p = shape.n1 * shape.n2;
    let slices = 64;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let v: Vec<f32> = (0..p * slices)
        .map(|_| rng.random::<f32>() * 100.0)
        .collect();
    // Small rotations and shifts, as the paper's samples produce; next slices in sorted order.
    let mut samples: Vec<(usize, Warp)> = (0..1000)
        .map(|_| {
            let th: f64 = rng.random_range(-0.6..0.6);
            let (s, c) = th.sin_cos();
            // A rotation about the slice's centre plus a shift of up to 12 steps.
            let (m, d) = (
                63.0,
                [rng.random_range(-12.0..12.0), rng.random_range(-12.0..12.0)],
            );
            let b = [m - c * m - s * m + d[0], m + s * m - c * m + d[1]];
            let w = Warp::from_affine([[c, s], [-s, c]], b);
            (rng.random_range(0..slices), w)
        })
        .collect();
    samples.sort_by_key(|s| s.0);
    let mut acc = vec![0.0f32; shape.stride * shape.n2];
    // Each contender sweeps all samples over the whole slice once per call.
    let mut contenders: Vec<(&str, Sweep)> = Vec::new();
    for path in [SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512] {
        if !path.is_available() {
            println!("{:>7}: not available on this CPU", path.name());
            continue;
        }
        let (v, samples) = (&v, &samples);
        contenders.push((
            path.name(),
            Box::new(move |acc: &mut [f32]| {
                for (ns, w) in samples {
                    for r0 in (0..shape.n2).step_by(8) {
                        let rows = r0..(r0 + 8).min(shape.n2);
                        accumulate(path, w, &v[ns * p..(ns + 1) * p], acc, shape, rows);
                    }
                }
            }),
        ));
        let name: &str = match path {
            SimdPath::Scalar => "scalar-ml",
            SimdPath::Avx2 => "avx2-ml",
            SimdPath::Avx512 => "avx512-ml",
        };
        contenders.push((
            name,
            Box::new(move |acc: &mut [f32]| {
                for (ns, w) in samples {
                    for r0 in (0..shape.n2).step_by(8) {
                        let rows = r0..(r0 + 8).min(shape.n2);
                        let src = &v[ns * p..(ns + 1) * p];
                        accumulate_bilinear(path, w, src, acc, shape, rows);
                    }
                }
            }),
        ));
        let name: &str = match path {
            SimdPath::Scalar => "scalar-tl",
            SimdPath::Avx2 => "avx2-tl",
            SimdPath::Avx512 => "avx512-tl",
        };
        contenders.push((
            name,
            Box::new(move |acc: &mut [f32]| {
                for (k, (ns, w)) in samples.iter().enumerate() {
                    // The next heading's slice: the neighbour in the flat order (wrapping).
                    let hi = (ns + 1) % slices;
                    let f3 = (k % 16_384) as f32 / 16_384.0;
                    for r0 in (0..shape.n2).step_by(8) {
                        let rows = r0..(r0 + 8).min(shape.n2);
                        let src = [&v[ns * p..(ns + 1) * p], &v[hi * p..(hi + 1) * p]];
                        accumulate_trilinear(path, w, src, f3, acc, shape, rows);
                    }
                }
            }),
        ));
    }
    #[cfg(target_arch = "x86_64")]
    if SimdPath::Avx512.is_available() {
        // Each sample's source indices of the centre row, so that shifts by whole rows reach
        // every row; clamped into the slice as the kernel's are.
        let probe: Vec<f32> = (0..p).map(|i| i as f32).collect();
        let mid = ceiling::centre(shape);
        let rows: Vec<Vec<i32>> = samples
            .iter()
            .map(|(_, w)| {
                let mut a = vec![0.0f32; shape.stride * shape.n2];
                accumulate(SimdPath::Scalar, w, &probe, &mut a, shape, mid..mid + 1);
                a[mid * shape.stride..(mid + 1) * shape.stride]
                    .iter()
                    .map(|&x| x as i32 - (mid * shape.n1) as i32)
                    .collect()
            })
            .collect();
        let (v, samples) = (&v, &samples);
        contenders.push((
            "ceiling",
            Box::new(move |acc: &mut [f32]| {
                for ((ns, _), row) in samples.iter().zip(&rows) {
                    for r0 in (0..shape.n2).step_by(8) {
                        // SAFETY: AVX-512F is available (checked above); indices are clamped
                        // into the slice, and `acc` holds n2 rows of `shape.stride` lanes.
                        unsafe {
                            ceiling::gather_rows(&v[ns * p..(ns + 1) * p], row, acc, shape, r0)
                        };
                    }
                }
            }),
        ));
    }
    // Interleaved rounds, best round per contender: this machine's speed drifts between runs.
    let mut best = vec![0.0f64; contenders.len()];
    for _ in 0..5 {
        for ((name, run), best) in contenders.iter_mut().zip(&mut best) {
            let reps = if name.starts_with("scalar") { 1 } else { 4 };
            let t = Instant::now();
            for _ in 0..reps {
                run(&mut acc);
            }
            *best = best.max((reps * samples.len() * p) as f64 / t.elapsed().as_secs_f64());
        }
    }
    let base = best[0];
    for ((name, _), rate) in contenders.iter().zip(&best) {
        let note = if *name == "ceiling" {
            " (avx512 gathers of precomputed indices)"
        } else {
            ""
        };
        println!(
            "{name:>9}: {rate:.3e} lookups/s on one thread ({:.2}x scalar){note}",
            rate / base
        );
    }
    if let (Some(k), Some(c)) = (
        contenders.iter().position(|c| c.0 == "avx512"),
        contenders.iter().position(|c| c.0 == "ceiling"),
    ) {
        println!(
            " avx512 kernel at {:.0} % of the gather ceiling",
            100.0 * best[k] / best[c]
        );
    }
    if let (Some(k), Some(c)) = (
        contenders.iter().position(|c| c.0 == "avx512-ml"),
        contenders.iter().position(|c| c.0 == "ceiling"),
    ) {
        println!(
            " avx512-ml kernel at {:.0} % of its ceiling (a quarter of the gather ceiling: four \
             gathers per lane)",
            400.0 * best[k] / best[c]
        );
    }
    if let (Some(k), Some(c)) = (
        contenders.iter().position(|c| c.0 == "avx512-tl"),
        contenders.iter().position(|c| c.0 == "ceiling"),
    ) {
        println!(
            " avx512-tl kernel at {:.0} % of its ceiling (an eighth of the gather ceiling: eight \
             gathers per lane)",
            800.0 * best[k] / best[c]
        );
    }
    std::hint::black_box(&acc);
}

#[cfg(target_arch = "x86_64")]
mod ceiling {
    use std::arch::x86_64::*;
    use uavtrack::solve::kernel::SliceShape;

    /// The centre row of a slice, whose indices `gather_rows` shifts.
    pub fn centre(shape: SliceShape) -> usize {
        shape.n2 / 2
    }

    /// Rows r0..r0+8 (at most n2) of `acc` += src[clamp(row[c] + (r − centre)·n1)]: per 16
    /// lanes one gather, one accumulator load, add and store, as in the kernel, and three
    /// integer operations for the index where the kernel has ten.
    #[target_feature(enable = "avx512f")]
    pub unsafe fn gather_rows(
        src: &[f32],
        row: &[i32],
        acc: &mut [f32],
        shape: SliceShape,
        r0: usize,
    ) {
        let (n1, mid) = (shape.n1 as i32, centre(shape) as i32);
        let last = _mm512_set1_epi32((shape.n1 * shape.n2) as i32 - 1);
        for r in r0..(r0 + 8).min(shape.n2) {
            let shift = _mm512_set1_epi32((r as i32 - mid) * n1);
            let out = acc.as_mut_ptr().add(r * shape.stride);
            let mut c = 0;
            while c < shape.stride {
                let i =
                    _mm512_add_epi32(_mm512_loadu_si512(row.as_ptr().add(c) as *const _), shift);
                let i = _mm512_max_epi32(_mm512_min_epi32(i, last), _mm512_setzero_si512());
                let g = _mm512_i32gather_ps::<4>(i, src.as_ptr());
                let q = out.add(c);
                _mm512_storeu_ps(q, _mm512_add_ps(_mm512_loadu_ps(q), g));
                c += 16;
            }
        }
    }
}
