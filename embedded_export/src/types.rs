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

    /// Eq. (19) on one axis in f32: k = ⌊(x − start)/step + 0.5⌋, clamped to 0..count or
    /// wrapped modulo count (FORMAT.md, "Quantization").
    #[inline]
    pub(crate) fn quantize(&self, x: f32) -> Result<u32, Error> {
        if !x.is_finite() {
            return Err(Error::NonFiniteState);
        }
        if self.count <= 1 {
            return Ok(0);
        }
        let u = (x - self.start) / self.step + 0.5;
        let k = floor_i64(u);
        let n = self.count as i64;
        Ok(if self.periodic {
            k.rem_euclid(n) as u32
        } else {
            k.clamp(0, n - 1) as u32
        })
    }
}

/// ⌊u⌋ without `f32::floor` (not in `core`): exact for |u| < 2^63, saturating beyond. Every f32
/// of magnitude ≥ 2^23 is an integer, so the truncation is exact there.
#[inline]
fn floor_i64(u: f32) -> i64 {
    let t = u as i64;
    if (t as f32) > u {
        t.saturating_sub(1)
    } else {
        t
    }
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
        assert_eq!(floor_i64(-0.5), -1);
        assert_eq!(floor_i64(-1.0), -1);
        assert_eq!(floor_i64(2.999), 2);
        assert_eq!(floor_i64(f32::NEG_INFINITY), i64::MIN);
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
