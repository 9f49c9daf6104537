//! How the stochastic solve draws its N_p samples per pool (`[solver] sampling`).
//!
//! Every pool sample is a point u ∈ (0, 1)^d mapped through inverse CDFs onto the model's
//! random inputs: for a UAV sample (Section 3.2) u₀ picks the roll trajectory of the library
//! entry (⌊u₀·L⌋ of L) and u₁ the airspeed (s̄ + σ_s·Φ⁻¹(u₁), truncated at s̄/10 as the plain
//! sampler's redraw is); for a target sample (Section 3.3) u₂ and u₃ give the standard normals
//! of the acceleration and of the turn rate. Schemes differ only in how the points are placed:
//!
//! - [`Sampling::Mc`]: independent draws, the sampler of the paper (each sample from its own
//!   stream; the pools are bit-identical to those of earlier versions).
//! - [`Sampling::Lhs`]: Latin hypercube. In each pool and each dimension the N_p points take the
//!   N_p strata [k/N_p, (k+1)/N_p) once each, in an order given by a permutation drawn from the
//!   pool's stream, with a uniform jitter inside the stratum from the point's own stream. Items
//!   pair UAV and target samples by a random permutation π (one per slice, common to its
//!   commands), so each item's points are a Latin hypercube over all four dimensions. Each
//!   point is still uniform on (0, 1)^d, so every estimate stays unbiased; the stratification
//!   removes the additive part of the integrand's variance.
//! - [`Sampling::Sobol`]: randomized quasi-Monte Carlo. Point i of every pool is point i of the
//!   4-dimensional Sobol' sequence (Joe–Kuo direction numbers, Gray-code order), UAV pools using
//!   dimensions 0–1 and target pools dimensions 2–3, each dimension Owen-scrambled with a seed
//!   from the pool's stream (the hash-based nested uniform scramble of Burley 2020). Items pair
//!   UAV sample i with target sample i, so each item's N_p points are the first N_p points of a
//!   scrambled 4-D Sobol' sequence; each point is uniform on (0, 1)^4, so estimates stay unbiased.
//! - [`Sampling::Lattice`]: a rank-1 Korobov lattice of exactly N_p points in four dimensions
//!   ([`korobov_generator`]), split between the pools as Sobol' is and paired by index, shifted
//!   by a uniform random vector per pool (so each point is uniform on (0, 1)^4) and
//!   baker-transformed ([`lattice_point`]).
//!
//! The variance-reduced schemes give the UAV pools of every command of one roll the same points
//! (common random numbers across the commands compared in one minimum). All schemes are seeded
//! by (seed, stage, pool) only, so the results do not depend on the thread count, and they need
//! no memory beyond the pools and one permutation per pool.

use crate::parallel::map_indices;
use crate::rng::StreamRng;
use crate::{Error, Result};
use rand::{Rng, RngCore};

/// The sampling schemes of the stochastic solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sampling {
    /// Independent Monte Carlo draws.
    #[default]
    Mc,
    /// Latin hypercube (stratified) draws.
    Lhs,
    /// Owen-scrambled Sobol' points.
    Sobol,
    /// A randomly shifted rank-1 (Korobov) lattice of N_p points, baker-transformed.
    Lattice,
}

impl Sampling {
    /// Every scheme, in the order of [`Sampling::NAMES`].
    pub const ALL: [Sampling; 4] = [
        Sampling::Mc,
        Sampling::Lhs,
        Sampling::Sobol,
        Sampling::Lattice,
    ];
    /// The accepted names of `[solver] sampling`.
    pub const NAMES: [&'static str; 4] = ["mc", "lhs", "sobol", "lattice"];

    /// The scheme's name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The scheme called `name`.
    pub fn parse(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| {
                Error::invalid(
                    "sampling",
                    format!("{name:?}"),
                    &format!("expected one of {}", Self::NAMES.join(", ")),
                )
            })
    }

    /// Whether an item pairs UAV sample i with target sample i (the point set is joint) rather
    /// than through its random permutation π.
    pub fn pairs_by_index(self) -> bool {
        matches!(self, Sampling::Sobol | Sampling::Lattice)
    }
}

/// A uniform draw on the open interval (0, 1): 53 random bits, offset by half a unit.
pub fn open_unit<R: RngCore + ?Sized>(rng: &mut R) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// A uniformly random permutation of 0..n (Fisher–Yates, from the last position down).
pub fn permutation(rng: &mut StreamRng, n: usize) -> Vec<u32> {
    let mut p: Vec<u32> = (0..n as u32).collect();
    for i in (1..n).rev() {
        p.swap(i, rng.random_range(0..=i));
    }
    p
}

/// Per dimension, a uniformly random permutation of the strata 0..n.
pub fn strata(rng: &mut StreamRng, n: usize, dims: usize) -> Vec<Vec<u32>> {
    (0..dims).map(|_| permutation(rng, n)).collect()
}

/// Point (stratum + jitter)/n of a Latin hypercube, in (0, 1) for a jitter in (0, 1).
pub fn stratified(stratum: u32, jitter: f64, n: usize) -> f64 {
    ((stratum as f64 + jitter) / n as f64).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0)
}

/// Dimensions of the Sobol' point set (UAV: 0–1, target: 2–3).
pub const SOBOL_DIMS: usize = 4;

/// Direction numbers v_{d,k} = m_{d,k}·2^{32−k} (k = 1…32) of the first four Sobol' dimensions:
/// dimension 0 is van der Corput's; dimensions 1–3 use the primitive polynomials and initial
/// m of Joe & Kuo (new-joe-kuo-6.21201, rows d = 2, 3, 4: s = 1, 2, 3; a = 0, 1, 1;
/// m = (1), (1, 3), (1, 3, 1)), extended by the recurrence
/// m_k = 2a₁m_{k−1} ⊕ 4a₂m_{k−2} ⊕ … ⊕ 2^s m_{k−s} ⊕ m_{k−s}.
const fn sobol_directions() -> [[u32; 32]; SOBOL_DIMS] {
    let params: [(usize, u32, [u32; 3]); 3] =
        [(1, 0, [1, 0, 0]), (2, 1, [1, 3, 0]), (3, 1, [1, 3, 1])];
    let mut v = [[0u32; 32]; SOBOL_DIMS];
    let mut k = 0;
    while k < 32 {
        v[0][k] = 1 << (31 - k);
        k += 1;
    }
    let mut d = 0;
    while d < 3 {
        let (s, a, m0) = params[d];
        let mut m = [0u64; 33];
        let mut k = 1;
        while k <= 32 {
            m[k] = if k <= s {
                m0[k - 1] as u64
            } else {
                let mut x = m[k - s] ^ (m[k - s] << s);
                let mut j = 1;
                while j < s {
                    if (a >> (s - 1 - j)) & 1 == 1 {
                        x ^= m[k - j] << j;
                    }
                    j += 1;
                }
                x
            };
            v[d + 1][k - 1] = (m[k] << (32 - k)) as u32;
            k += 1;
        }
        d += 1;
    }
    v
}

const SOBOL_V: [[u32; 32]; SOBOL_DIMS] = sobol_directions();

/// Coordinate `dim` of point `index` of the unscrambled Sobol' sequence in Gray-code order, as a
/// 32-bit fraction.
pub fn sobol_bits(index: u32, dim: usize) -> u32 {
    let mut g = index ^ (index >> 1);
    let mut x = 0u32;
    let mut k = 0;
    while g != 0 {
        if g & 1 == 1 {
            x ^= SOBOL_V[dim][k];
        }
        g >>= 1;
        k += 1;
    }
    x
}

/// Owen's nested uniform scramble of a 32-bit fraction, by the hash-based permutation of
/// Laine & Karras on the bit-reversed value (Burley 2020, "Practical Hash-based Owen
/// Scrambling", with his constants): each bit is flipped by a function of the seed and of the
/// bits above it only, so a (t, m, s)-net stays one.
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    let mut v = x.reverse_bits();
    v = v.wrapping_add(seed);
    v ^= v.wrapping_mul(0x6c50_b47c);
    v ^= v.wrapping_mul(0xb82f_1e52);
    v ^= v.wrapping_mul(0xc7af_e638);
    v ^= v.wrapping_mul(0x8d22_f6e6);
    v.reverse_bits()
}

/// A scrambled 32-bit fraction as a point of (0, 1) (the centre of its 2⁻³² cell).
pub fn bits_to_unit(x: u32) -> f64 {
    (x as f64 + 0.5) * (1.0 / 4_294_967_296.0)
}

/// Candidates tried by [`korobov_generator`] (all of them below this N).
const KOROBOV_CANDIDATES: u64 = 2048;

/// The Korobov generator a of an n-point rank-1 lattice in [`SOBOL_DIMS`] dimensions, z =
/// (1, a, a², a³) mod n, minimizing the worst-case error P₂ = −1 + (1/n) Σ_k Π_j (1 +
/// 2π²B₂({k z_j / n})) (B₂(x) = x² − x + 1/6, unit weights) over a ∈ [1, n) coprime to n
/// (at most [`KOROBOV_CANDIDATES`] of them, evenly spread); the smallest a wins ties.
pub fn korobov_generator(n: u64) -> [u64; SOBOL_DIMS] {
    if n < 4 {
        return [1; SOBOL_DIMS];
    }
    let gcd = |mut a: u64, mut b: u64| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let step = (n / KOROBOV_CANDIDATES).max(1);
    let z_of = |a: u64| {
        let mut z = [1u64; SOBOL_DIMS];
        for j in 1..SOBOL_DIMS {
            z[j] = ((z[j - 1] as u128 * a as u128) % n as u128) as u64;
        }
        z
    };
    let b2 = |x: f64| x * x - x + 1.0 / 6.0;
    let two_pi2 = 2.0 * std::f64::consts::PI * std::f64::consts::PI;
    let candidates: Vec<u64> = (1..n)
        .step_by(step as usize)
        .filter(|&a| gcd(a, n) == 1)
        .collect();
    let p2 = map_indices(candidates.len(), |c| {
        let z = z_of(candidates[c]);
        let sum: f64 = (0..n)
            .map(|k| {
                z.iter()
                    .map(|&zj| {
                        let x = ((k as u128 * zj as u128) % n as u128) as f64 / n as f64;
                        1.0 + two_pi2 * b2(x)
                    })
                    .product::<f64>()
            })
            .sum();
        sum / n as f64 - 1.0
    });
    let mut best = 0;
    for (c, &v) in p2.iter().enumerate() {
        if v < p2[best] {
            best = c;
        }
    }
    z_of(candidates[best])
}

/// Coordinate j of point k of the lattice with generator `z`, shifted by `shift` modulo 1 and
/// baker-transformed (x ↦ 1 − |2x − 1|, which keeps it uniform): a point of (0, 1).
pub fn lattice_point(k: u64, z: u64, n: u64, shift: f64) -> f64 {
    let x = ((k as u128 * z as u128) % n as u128) as f64 / n as f64 + shift;
    let x = x - x.floor();
    (1.0 - (2.0 * x - 1.0).abs()).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::rng_for;

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for s in Sampling::ALL {
            assert_eq!(Sampling::parse(s.name()).unwrap(), s);
        }
        let e = Sampling::parse("qmc").unwrap_err().to_string();
        assert!(e.contains("sampling") && e.contains("\"qmc\"") && e.contains("mc, lhs, sobol"));
    }

    #[test]
    fn sobol_matches_joe_kuo_points() {
        // scipy.stats.qmc.Sobol(d=4, scramble=False, bits=32), points 0–7, 37, 99, 513, 999.
        let want: [(u32, [u32; 4]); 7] = [
            (1, [2147483648, 2147483648, 2147483648, 2147483648]),
            (2, [3221225472, 1073741824, 1073741824, 1073741824]),
            (4, [1610612736, 1610612736, 2684354560, 3758096384]),
            (37, [3959422976, 2751463424, 2483027968, 3959422976]),
            (99, [1241513984, 3791650816, 2785017856, 2583691264]),
            (513, [2160066560, 3225419776, 1950351360, 2109734912]),
            (999, [675282944, 3904897024, 348127232, 4248829952]),
        ];
        for (i, x) in want {
            for (d, &want) in x.iter().enumerate() {
                assert_eq!(sobol_bits(i, d), want, "point {i} dim {d}");
            }
        }
    }

    #[test]
    fn scrambled_sobol_keeps_the_net_property() {
        // The first 2^m points of each dimension hit every interval [k/2^m, (k+1)/2^m) once.
        for d in 0..SOBOL_DIMS {
            let m = 7;
            let mut hit = vec![false; 1 << m];
            for i in 0..(1u32 << m) {
                let x = owen_scramble(sobol_bits(i, d), 0x1234_5678 + d as u32);
                let k = (x >> (32 - m)) as usize;
                assert!(!hit[k]);
                hit[k] = true;
            }
        }
    }

    #[test]
    fn latin_hypercube_takes_every_stratum_once() {
        let n = 37;
        let mut rng = rng_for(3, &[1]);
        let st = strata(&mut rng, n, 2);
        for p in &st {
            let mut seen = vec![false; n];
            for (i, &k) in p.iter().enumerate() {
                let u = stratified(k, open_unit(&mut rng_for(3, &[2, i as u64])), n);
                assert!(u > k as f64 / n as f64 && u < (k + 1) as f64 / n as f64);
                assert!(!seen[k as usize]);
                seen[k as usize] = true;
            }
        }
    }
}
