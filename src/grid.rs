//! The discrete state space Z (Tables 3 and 6) and the quantization q of eq. (19).
//!
//! Z is a Cartesian product of five uniform axes (ζ1, ζ2, ζ3, ζ4, ζ5). Because the axes are
//! uniform, the ℓ1 arg-min of eq. (19) separates per axis into nearest-point rounding: positions
//! and speeds clamp to the axis ends, the heading axis is periodic. Rounding is half-up,
//! floor(u + 0.5) on grid units, in every code path.

use crate::{Error, Result};

/// One uniform axis: values start + k·step, k = 0..count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// First value.
    pub start: f64,
    /// Spacing (> 0, or any value when count = 1).
    pub step: f64,
    /// Number of points (≥ 1).
    pub count: usize,
    /// Whether the axis wraps (heading): then count·step is the period.
    pub periodic: bool,
}

impl Axis {
    /// A checked axis.
    pub fn new(name: &str, start: f64, step: f64, count: usize, periodic: bool) -> Result<Self> {
        if count == 0 {
            return Err(Error::invalid(
                name,
                "empty axis",
                "at least one grid point",
            ));
        }
        if !start.is_finite() || !step.is_finite() || (count > 1 && step <= 0.0) {
            return Err(Error::invalid(
                name,
                format!("start {start}, step {step}"),
                "finite values with step > 0",
            ));
        }
        if periodic && step <= 0.0 {
            return Err(Error::invalid(name, step, "a periodic axis with step > 0"));
        }
        Ok(Axis {
            start,
            step,
            count,
            periodic,
        })
    }

    /// The k-th value.
    pub fn value(&self, k: usize) -> f64 {
        self.start + k as f64 * self.step
    }

    /// Eq. (19) on this axis: the index of the nearest grid value (half-up on ties).
    pub fn quantize(&self, x: f64) -> usize {
        if self.count == 1 {
            return 0;
        }
        let u = ((x - self.start) / self.step + 0.5).floor();
        if self.periodic {
            u.rem_euclid(self.count as f64) as usize % self.count
        } else {
            u.clamp(0.0, (self.count - 1) as f64) as usize
        }
    }

    /// Whether `x` lies outside the axis by more than half a step (never, for a periodic axis).
    pub fn is_outside(&self, x: f64) -> bool {
        if self.periodic {
            return false;
        }
        let half = if self.count > 1 { 0.5 * self.step } else { 0.0 };
        x < self.start - half || x > self.value(self.count - 1) + half
    }
}

/// The grid Z over (ζ1, ζ2, ζ3, ζ4, ζ5); flat index with ζ1 fastest, so each (ζ3, ζ4, ζ5)
/// position slice is contiguous.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The five axes, in ζ order.
    pub axes: [Axis; 5],
}

impl Grid {
    /// Number of states N_s.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.count).product()
    }

    /// Whether the grid has no state (never, for checked axes).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat index of a multi-index.
    pub fn flat(&self, idx: [usize; 5]) -> usize {
        let mut f = 0;
        for d in (0..5).rev() {
            f = f * self.axes[d].count + idx[d];
        }
        f
    }

    /// Multi-index of a flat index.
    pub fn unflat(&self, mut f: usize) -> [usize; 5] {
        let mut idx = [0; 5];
        for (d, slot) in idx.iter_mut().enumerate() {
            *slot = f % self.axes[d].count;
            f /= self.axes[d].count;
        }
        idx
    }

    /// Eq. (19): q(ζ) as a multi-index.
    pub fn quantize(&self, zeta: &[f64; 5]) -> [usize; 5] {
        std::array::from_fn(|d| self.axes[d].quantize(zeta[d]))
    }

    /// Eq. (19) with a flag: q(ζ) and whether ζ lay outside the grid on a clamped axis.
    pub fn quantize_flagged(&self, zeta: &[f64; 5]) -> ([usize; 5], bool) {
        let outside = (0..5).any(|d| self.axes[d].is_outside(zeta[d]));
        (self.quantize(zeta), outside)
    }

    /// States per (ζ1, ζ2) position slice.
    pub fn slice_len(&self) -> usize {
        self.axes[0].count * self.axes[1].count
    }

    /// Number of (ζ3, ζ4, ζ5) slices.
    pub fn n_slices(&self) -> usize {
        self.axes[2..].iter().map(|a| a.count).product()
    }

    /// Flat index of the slice (i3, i4, i5): states s·slice_len … (s+1)·slice_len − 1.
    pub fn slice_of(&self, i3: usize, i4: usize, i5: usize) -> usize {
        (i5 * self.axes[3].count + i4) * self.axes[2].count + i3
    }

    /// (i3, i4, i5) of a flat slice index.
    pub fn unslice(&self, s: usize) -> (usize, usize, usize) {
        let (n3, n4) = (self.axes[2].count, self.axes[3].count);
        (s % n3, (s / n3) % n4, s / (n3 * n4))
    }

    /// The grid point of a multi-index.
    pub fn point(&self, idx: [usize; 5]) -> [f64; 5] {
        std::array::from_fn(|d| self.axes[d].value(idx[d]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantize_clamps_and_wraps() {
        let x = Axis::new("x", -252.0, 4.0, 127, false).unwrap();
        assert_eq!(x.quantize(-1000.0), 0);
        assert_eq!(x.quantize(1000.0), 126);
        assert_eq!(x.quantize(-250.0), 1); // tie rounds up
        let h = Axis::new("psi", 0.0, 15f64.to_radians(), 24, true).unwrap();
        assert_eq!(h.quantize(-1e-3), 0);
        assert_eq!(h.quantize(355f64.to_radians()), 0);
        assert_eq!(h.quantize(-20f64.to_radians()), 23);
        let g = Grid {
            axes: [x, x, h, Axis::new("phi", -1.0, 0.5, 5, false).unwrap(), x],
        };
        let f = g.flat([3, 4, 5, 2, 1]);
        assert_eq!(g.unflat(f), [3, 4, 5, 2, 1]);
    }
}
