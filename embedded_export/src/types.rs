//! The values lookups return: grid axes, actions, mixed distributions, stage descriptions.

use crate::format::{MAX_COMMANDS, PROB_ONE};
use crate::Error;

/// One uniform grid axis as stored in the file: values `start + k·step`, k = 0..count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// Number of grid points (≥ 1).
    pub count: u32,
    /// First value (m, rad or m/s).
    pub start: f64,
    /// Spacing (> 0 when count > 1 or the axis is periodic).
    pub step: f64,
    /// Whether the axis wraps (the relative heading ζ3): count·step is the period.
    pub periodic: bool,
}

impl Axis {
    /// The k-th grid value.
    pub fn value(&self, k: u32) -> f64 {
        self.start + k as f64 * self.step
    }
}

/// The f32 form of an axis that the quantizer uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Quantizer {
    pub(crate) count: u32,
    pub(crate) start: f32,
    pub(crate) step: f32,
    pub(crate) periodic: bool,
}

impl Quantizer {
    pub(crate) const EMPTY: Quantizer = Quantizer {
        count: 1,
        start: 0.0,
        step: 1.0,
        periodic: false,
    };

    /// Eq. (19) on one axis in f32 (FORMAT.md, "Quantization"): y = (x − start)/step + 0.5,
    /// i = ⌊y⌋ exactly; a clamped axis gives min(max(i, 0), n − 1), a periodic one i mod n
    /// (Euclidean). An infinite y (the division overflowed) gives 0 or n − 1 on a clamped
    /// axis and 0 on a periodic one.
    #[inline]
    pub(crate) fn quantize(&self, x: f32) -> Result<u32, Error> {
        if !x.is_finite() {
            return Err(Error::NonFiniteState);
        }
        if self.count <= 1 {
            return Ok(0);
        }
        let y = (x - self.start) / self.step + 0.5;
        let n = self.count;
        if self.periodic {
            return Ok(floor_mod(y, n));
        }
        // Clamp before the floor: the comparisons are exact in f64 (every f32 and u32 is an
        // f64), and below n − 1 the truncation of a non-negative y is its floor.
        let y = y as f64;
        Ok(if y.is_nan() || y < 1.0 {
            0
        } else if y >= (n - 1) as f64 {
            n - 1
        } else {
            y as u32
        })
    }
}

/// ⌊y⌋ mod n (Euclidean, in 0..n) of an f32 y, exactly for every finite y; 0 for an infinite
/// or NaN y. Below 2^23 in magnitude the floor is an i64; above, y is the integer
/// m · 2^e (m the 24-bit significand, e ≥ 0), whose residue is (m mod n)·(2^e mod n) mod n.
fn floor_mod(y: f32, n: u32) -> u32 {
    if !y.is_finite() || n == 0 {
        return 0;
    }
    let n64 = n as u64;
    if y.abs() < 8_388_608.0 {
        let t = y as i64; // exact: |y| < 2^23
        let k = if (t as f32) > y { t - 1 } else { t };
        return k.rem_euclid(n as i64) as u32;
    }
    let bits = y.to_bits();
    let exp = (bits >> 23) & 0xff; // 150 ..= 254 here (|y| ≥ 2^23, finite)
    let m = ((bits & 0x7f_ffff) | 0x80_0000) as u64;
    let mut p = 1u64 % n64;
    for _ in 0..exp.saturating_sub(150) {
        p = (p * 2) % n64;
    }
    let r = (m % n64) * p % n64;
    let r = if y < 0.0 { (n64 - r) % n64 } else { r };
    r as u32
}

/// A mixed strategy over the command set C: integer units of 2^-15 that sum to exactly 32768.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Distribution {
    len: u8,
    units: [u16; MAX_COMMANDS],
}

impl Distribution {
    pub(crate) fn new(len: u8, units: [u16; MAX_COMMANDS]) -> Self {
        Distribution { len, units }
    }

    /// |C|.
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// Whether there are no entries (never, for a distribution read from a valid file).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The units of each command (sum [`PROB_ONE`]).
    pub fn units(&self) -> &[u16] {
        self.units.get(..self.len as usize).unwrap_or(&[])
    }

    /// The probability of command `i` (units / 32768), or `None` past |C|.
    pub fn probability(&self, i: usize) -> Option<f32> {
        self.units().get(i).map(|&u| u as f32 / PROB_ONE as f32)
    }

    /// The command with the largest probability (the first of equals).
    pub fn most_likely(&self) -> u8 {
        let mut best = 0u8;
        let mut best_units = 0u16;
        for (i, &u) in self.units().iter().enumerate() {
            if u > best_units {
                best = i as u8;
                best_units = u;
            }
        }
        best
    }

    /// Draws a command from 15 uniform random bits `r` (only r mod 32768 is used): the smallest
    /// i whose cumulative units exceed r. Exact: command i is drawn for units(i) of the 32768
    /// values of r.
    pub fn pick(&self, r: u16) -> u8 {
        let r = (r as u32) % PROB_ONE;
        let mut acc = 0u32;
        let mut last = 0u8;
        for (i, &u) in self.units().iter().enumerate() {
            if u > 0 {
                last = i as u8;
            }
            acc += u as u32;
            if r < acc {
                return i as u8;
            }
        }
        last
    }
}

/// The code of a mixed state where actions are written as one byte per state: the value of
/// [`Action::code`] for [`Action::Mixed`], and what the encoder's action tables hold at mixed
/// states (`encode::EncodeStage::actions`, feature `alloc`). Command indices are below
/// [`MAX_COMMANDS`], so the two never meet.
pub const MIXED_ACTION: u8 = u8::MAX;

/// The UAV's action at a state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Action {
    /// A deterministic command: an index into the command set C
    /// ([`crate::PolicyFile::command_rad`]).
    Command(u8),
    /// A mixed strategy over C (game policies γ* only).
    Mixed(Distribution),
}

impl Action {
    /// The command index of a pure action.
    pub fn command(&self) -> Option<u8> {
        match self {
            Action::Command(c) => Some(*c),
            Action::Mixed(_) => None,
        }
    }

    /// The distribution of a mixed action.
    pub fn distribution(&self) -> Option<&Distribution> {
        match self {
            Action::Command(_) => None,
            Action::Mixed(d) => Some(d),
        }
    }

    /// The action as one byte: the command index, or [`MIXED_ACTION`] for a mixed strategy.
    pub const fn code(&self) -> u8 {
        match self {
            Action::Command(c) => *c,
            Action::Mixed(_) => MIXED_ACTION,
        }
    }

    /// Writes the action's distribution over C into `out` (entry i: the probability of command
    /// i; 1 at the command of a pure action, units / 32768 for a mixed one, 0 elsewhere) and
    /// returns [`Action::code`]. Entries past `out`'s length are dropped, so an `out` of
    /// [`MAX_COMMANDS`] entries holds every distribution; no allocation.
    pub fn fill_distribution(&self, out: &mut [f32]) -> u8 {
        out.fill(0.0);
        match self {
            Action::Command(c) => {
                if let Some(p) = out.get_mut(*c as usize) {
                    *p = 1.0;
                }
            }
            Action::Mixed(d) => {
                for (p, &u) in out.iter_mut().zip(d.units()) {
                    *p = u as f32 / PROB_ONE as f32;
                }
            }
        }
        self.code()
    }
}

/// What the stage table says about one stored stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageInfo {
    /// The stage number k (0 is the receding-horizon controller's stage).
    pub number: u32,
    /// Number of mixed states M.
    pub n_mixed: u32,
    /// Whether the stage stores quantized values V_k.
    pub has_values: bool,
    /// The values' offset (0 when absent): v ≈ offset + scale · q.
    pub value_offset: f32,
    /// The values' scale (0 when absent); the quantization error is at most scale / 2.
    pub value_scale: f32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantizer_matches_the_definition() {
        let q = Quantizer {
            count: 127,
            start: -252.0,
            step: 4.0,
            periodic: false,
        };
        assert_eq!(q.quantize(-1000.0), Ok(0));
        assert_eq!(q.quantize(1000.0), Ok(126));
        assert_eq!(q.quantize(-250.0), Ok(1));
        assert_eq!(q.quantize(-250.01), Ok(0));
        assert_eq!(q.quantize(f32::MAX), Ok(126));
        assert_eq!(q.quantize(f32::MIN), Ok(0));
        assert_eq!(q.quantize(f32::NAN), Err(Error::NonFiniteState));
        let h = Quantizer {
            count: 24,
            start: 0.0,
            step: (15f64.to_radians()) as f32,
            periodic: true,
        };
        assert_eq!(h.quantize(-1e-3), Ok(0));
        assert_eq!(h.quantize(355f32.to_radians()), Ok(0));
        assert_eq!(h.quantize(-20f32.to_radians()), Ok(23));
        assert!(h.quantize(f32::MAX).is_ok());
        assert!(h.quantize(f32::MIN).is_ok());
        assert_eq!(floor_mod(-0.5, 24), 23);
        assert_eq!(floor_mod(-1.0, 24), 23);
        assert_eq!(floor_mod(2.999, 24), 2);
        assert_eq!(floor_mod(f32::NEG_INFINITY, 24), 0);
        assert_eq!(floor_mod(f32::INFINITY, 24), 0);
    }

    /// The exact ⌊y⌋ mod n, through u128 (every f32 of magnitude ≥ 2^23 is an integer below
    /// 2^128, and its f64 → u128 conversion is exact).
    fn exact_floor_mod(y: f32, n: u32) -> u32 {
        let n = n as u128;
        let y = y as f64;
        let fl = y.floor();
        let r = if fl >= 0.0 {
            (fl as u128) % n
        } else {
            (n - ((-fl) as u128) % n) % n
        };
        r as u32
    }

    #[test]
    fn periodic_floor_is_exact_for_every_finite_value() {
        // The quick policy's heading axis (12 points of 30°): saturating ⌊u⌋ to i64 gave
        // i3 = 7 at ζ3 = 1e19; the exact floor gives 8 (FORMAT.md's example).
        let h = Quantizer {
            count: 12,
            start: 0.0,
            step: (30f64.to_radians()) as f32,
            periodic: true,
        };
        let y = (1e19f32 - 0.0) / h.step + 0.5;
        assert_eq!(y, 19_098_591_741_259_808_768.0);
        assert_eq!(h.quantize(1e19), Ok(8));
        assert_eq!(exact_floor_mod(y, 12), 8);
        assert_eq!(i64::MAX.rem_euclid(12), 7);
        let mut x = 1u32;
        for n in [1u32, 2, 3, 7, 24, 127, 65_536, 1_000_003, u32::MAX] {
            let mut bits = 0x3f80_0000u32; // 1.0
            while bits < 0x7f80_0000 {
                for y in [f32::from_bits(bits), -f32::from_bits(bits)] {
                    assert_eq!(floor_mod(y, n), exact_floor_mod(y, n), "y {y:e}, n {n}");
                }
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                bits += 1 + (x & 0x3_ffff);
            }
            assert_eq!(floor_mod(f32::MAX, n), exact_floor_mod(f32::MAX, n));
            assert_eq!(floor_mod(f32::MIN, n), exact_floor_mod(f32::MIN, n));
        }
        // An overflowing division: a clamped axis saturates, a periodic axis gives 0.
        let tiny = Quantizer {
            count: 10,
            start: 0.0,
            step: 1e-30,
            periodic: false,
        };
        assert_eq!(tiny.quantize(1e10), Ok(9));
        assert_eq!(tiny.quantize(-1e10), Ok(0));
        let tiny = Quantizer {
            periodic: true,
            ..tiny
        };
        assert_eq!(tiny.quantize(1e10), Ok(0));
        assert_eq!(tiny.quantize(-1e10), Ok(0));
    }

    #[test]
    fn distribution_pick() {
        let mut u = [0u16; MAX_COMMANDS];
        u[1] = 8192;
        u[3] = 24576;
        let d = Distribution::new(5, u);
        assert_eq!(d.pick(0), 1);
        assert_eq!(d.pick(8191), 1);
        assert_eq!(d.pick(8192), 3);
        assert_eq!(d.pick(32767), 3);
        assert_eq!(d.pick(u16::MAX), 3);
        assert_eq!(d.most_likely(), 3);
        assert_eq!(d.probability(1), Some(0.25));
        assert_eq!(d.probability(5), None);
    }

    #[test]
    fn action_codes_and_distributions() {
        let mut u = [0u16; MAX_COMMANDS];
        u[0] = 8192;
        u[2] = 24576;
        let mixed = Action::Mixed(Distribution::new(3, u));
        let mut out = [7.0f32; MAX_COMMANDS];
        assert_eq!(mixed.fill_distribution(&mut out), MIXED_ACTION);
        assert_eq!(out[..4], [0.25, 0.0, 0.75, 0.0]);
        assert!(out[3..].iter().all(|&p| p == 0.0));
        assert_eq!(Action::Command(4).fill_distribution(&mut out), 4);
        assert_eq!(out[..6], [0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        let mut short = [5.0f32; 2];
        assert_eq!(Action::Command(4).fill_distribution(&mut short), 4);
        assert_eq!(short, [0.0, 0.0]);
        assert_eq!(mixed.fill_distribution(&mut short), MIXED_ACTION);
        assert_eq!(short, [0.25, 0.0]);
        assert_eq!(Action::Command(2).code(), 2);
    }
}
