//! Throughput of the gather kernel on a paper-size slice (127 × 127), every available path, in
//! one run: `cargo bench --bench kernel`. Prints sample-lookups per second and the ratio to the
//! scalar path.

use rand::{Rng, SeedableRng};
use std::time::Instant;
use uavtrack::solve::kernel::{accumulate, SimdPath, SliceShape, Warp};

fn main() {
    let shape = SliceShape::new(127, 127);
    let p = 127 * 127;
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
    let mut acc = vec![0.0f32; shape.stride * 127];
    let mut scalar_rate = None;
    for path in [SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512] {
        if !path.is_available() {
            println!("{:>7}: not available on this CPU", path.name());
            continue;
        }
        let reps = if path == SimdPath::Scalar { 2 } else { 10 };
        let t = Instant::now();
        for _ in 0..reps {
            for (ns, w) in &samples {
                for r0 in (0..127).step_by(8) {
                    let rows = r0..(r0 + 8).min(127);
                    accumulate(path, w, &v[ns * p..(ns + 1) * p], &mut acc, shape, rows);
                }
            }
        }
        let rate = (reps * samples.len() * p) as f64 / t.elapsed().as_secs_f64();
        let base = *scalar_rate.get_or_insert(rate);
        println!(
            "{:>7}: {:.3e} lookups/s on one thread ({:.2}x scalar)",
            path.name(),
            rate,
            rate / base
        );
    }
    std::hint::black_box(&acc);
}
