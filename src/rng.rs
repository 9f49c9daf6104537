//! Seeding: every random stream is keyed by (seed, stream id, indices), never shared between
//! threads, so results do not depend on the thread count or on the order of work.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The generator used for all sampling (ChaCha8: fast, value-stable across platforms).
pub type StreamRng = ChaCha8Rng;

/// SplitMix64 finalizer: a bijective 64-bit mix.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A 64-bit stream key derived from the user's seed and a path of indices.
pub fn stream_key(seed: u64, path: &[u64]) -> u64 {
    let mut h = mix(seed ^ 0x9e37_79b9_7f4a_7c15);
    for &p in path {
        h = mix(h.wrapping_add(0x9e37_79b9_7f4a_7c15) ^ mix(p));
    }
    h
}

/// The random stream for (seed, path).
pub fn rng_for(seed: u64, path: &[u64]) -> StreamRng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&stream_key(seed, path).to_le_bytes());
    key[8..16].copy_from_slice(&seed.to_le_bytes());
    key[16..24].copy_from_slice(&(path.len() as u64).to_le_bytes());
    StreamRng::from_seed(key)
}

/// Φ⁻¹(p), the standard normal quantile, by Wichura's algorithm AS 241 (PPND16, Appl. Statist.
/// 37, 1988; relative accuracy about 1e-16). ±∞ at p = 0 and 1, NaN outside [0, 1].
#[allow(clippy::excessive_precision)]
pub fn inverse_normal(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        let num = ((((((2.509_080_928_730_122_672_7e3 * r + 3.343_057_558_358_812_810_5e4) * r
            + 6.726_577_092_700_870_085_3e4)
            * r
            + 4.592_195_393_154_987_145_7e4)
            * r
            + 1.373_169_376_550_946_112_5e4)
            * r
            + 1.971_590_950_306_551_442_7e3)
            * r
            + 1.331_416_678_917_843_774_5e2)
            * r
            + 3.387_132_872_796_366_608_0e0;
        let den = ((((((5.226_495_278_852_854_561_0e3 * r + 2.872_908_573_572_194_267_4e4) * r
            + 3.930_789_580_009_271_061_0e4)
            * r
            + 2.121_379_430_158_659_586_7e4)
            * r
            + 5.394_196_021_424_751_107_7e3)
            * r
            + 6.871_870_074_920_579_083_0e2)
            * r
            + 4.231_333_070_160_091_125_2e1)
            * r
            + 1.0;
        return q * num / den;
    }
    let mut r = if q <= 0.0 { p } else { 1.0 - p };
    r = (-r.ln()).sqrt();
    let x = if r <= 5.0 {
        r -= 1.6;
        let num = ((((((7.745_450_142_783_414_076_40e-4 * r + 2.272_384_498_926_918_458_33e-2)
            * r
            + 2.417_807_251_774_506_117_70e-1)
            * r
            + 1.270_458_252_452_368_382_58e0)
            * r
            + 3.647_848_324_763_204_605_04e0)
            * r
            + 5.769_497_221_460_691_405_50e0)
            * r
            + 4.630_337_846_156_545_295_90e0)
            * r
            + 1.423_437_110_749_683_577_34e0;
        let den = ((((((1.050_750_071_644_416_843_24e-9 * r + 5.475_938_084_995_344_946_00e-4)
            * r
            + 1.519_866_656_361_645_719_66e-2)
            * r
            + 1.481_039_764_274_800_745_90e-1)
            * r
            + 6.897_673_349_851_000_045_50e-1)
            * r
            + 1.676_384_830_183_803_849_40e0)
            * r
            + 2.053_191_626_637_758_821_87e0)
            * r
            + 1.0;
        num / den
    } else {
        r -= 5.0;
        let num = ((((((2.010_334_399_292_288_132_65e-7 * r + 2.711_555_568_743_487_578_15e-5)
            * r
            + 1.242_660_947_388_078_438_60e-3)
            * r
            + 2.653_218_952_657_612_309_30e-2)
            * r
            + 2.965_605_718_285_048_912_30e-1)
            * r
            + 1.784_826_539_917_291_335_80e0)
            * r
            + 5.463_784_911_164_114_369_90e0)
            * r
            + 6.657_904_643_501_103_777_20e0;
        let den =
            ((((((2.044_263_103_389_939_785_64e-15 * r + 1.421_511_758_316_445_888_70e-7) * r
                + 1.846_318_317_510_054_681_80e-5)
                * r
                + 7.868_691_311_456_132_591_00e-4)
                * r
                + 1.487_536_129_085_061_485_25e-2)
                * r
                + 1.369_298_809_227_358_053_10e-1)
                * r
                + 5.998_322_065_558_879_376_90e-1)
                * r
                + 1.0;
        num / den
    };
    if q < 0.0 {
        -x
    } else {
        x
    }
}

/// Φ(z), the standard normal CDF (via the complementary error function).
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_differ_and_repeat() {
        let a: u64 = rng_for(1, &[2, 3]).random();
        let b: u64 = rng_for(1, &[3, 2]).random();
        let c: u64 = rng_for(1, &[2, 3]).random();
        assert_ne!(a, b);
        assert_eq!(a, c);
    }

    #[test]
    fn inverse_normal_inverts_the_cdf() {
        for &p in &[
            1e-300,
            1e-20,
            1e-9,
            0.001,
            0.02,
            0.075,
            0.3,
            0.5,
            0.7,
            0.925,
            0.99,
            1.0 - 1e-12,
        ] {
            let z = inverse_normal(p);
            let back = normal_cdf(z);
            assert!(
                ((back - p) / p.min(1.0 - p)).abs() < 1e-12,
                "p {p}: z {z} back {back}"
            );
        }
        assert_eq!(inverse_normal(0.5), 0.0);
        assert!((inverse_normal(0.975) - 1.959_963_984_540_054).abs() < 1e-14);
        assert_eq!(inverse_normal(0.0), f64::NEG_INFINITY);
        assert!(inverse_normal(1.5).is_nan());
    }
}
