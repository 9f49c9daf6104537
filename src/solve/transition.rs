//! What both solvers share: the grid's admissibility for the slice kernel, g on the grid, and
//! the rigid motion that one (UAV transition, target transition) pair applies to a whole
//! (ζ1, ζ2) slice (eqs 9–10 with the quantization q of eq. 19).

use crate::error::try_grow;
use crate::grid::{Axis, Grid};
use crate::model::wind::next_wind_direction;
use crate::model::CostParams;
use crate::parallel::map_indices;
use crate::solve::kernel::{Warp, FRAC_BITS, MAX_AXIS_POINTS, MAX_STEP_RATIO};
use crate::{Error, Result};

/// Checks that a grid suits the slice kernel: only ζ3 periodic, position axes within the
/// fixed-point warp's limits, fewer than 2³² slices.
pub fn check_grid(grid: &Grid) -> Result<()> {
    let ax = &grid.axes;
    if !ax[2].periodic || ax[0].periodic || ax[1].periodic || ax[3].periodic || ax[4].periodic {
        return Err(Error::invalid(
            "grid",
            "periodic flags",
            "only the heading axis ζ3 periodic",
        ));
    }
    let (a0, a1) = (&ax[0], &ax[1]);
    if a0.count > MAX_AXIS_POINTS || a1.count > MAX_AXIS_POINTS {
        return Err(Error::invalid(
            "grid",
            format!("{} × {} positions", a0.count, a1.count),
            &format!("at most {MAX_AXIS_POINTS} points per position axis"),
        ));
    }
    let ratio = a1.step / a0.step;
    if a0.count > 1 && a1.count > 1 && !(1.0 / MAX_STEP_RATIO..=MAX_STEP_RATIO).contains(&ratio) {
        return Err(Error::invalid(
            "grid",
            format!("position steps {} and {}", a0.step, a1.step),
            &format!("steps within a factor {MAX_STEP_RATIO} of each other"),
        ));
    }
    if grid.n_slices() > u32::MAX as usize || grid.len() > u32::MAX as usize {
        return Err(Error::invalid("grid", grid.len(), "fewer than 2^32 states"));
    }
    Ok(())
}

/// g(ζ) at every grid point, as f32: V_K of eq. (25) and the stage cost of eqs (15) and (27).
///
/// Eqs (11)–(12) do not involve the target's speed ζ5 (the slowest axis of the flat order), so
/// g is computed on the first ζ5 block and repeated over the others: the same values, |ζ5|
/// times less work.
pub fn grid_costs(grid: &Grid, cost: &CostParams) -> Result<Vec<f32>> {
    let block = grid.len() / grid.axes[4].count;
    let first = map_indices(block, |f| cost.cost(&grid.point(grid.unflat(f))) as f32);
    let mut all = Vec::new();
    try_grow(&mut all, grid.len(), "g at every grid point")?;
    for _ in 0..grid.axes[4].count {
        all.extend_from_slice(&first);
    }
    Ok(all)
}

/// One hold's motion of each agent in its own frame at the start of the hold: displacement
/// forward and to the left (m), heading change (rad), and the agent's end value (roll φ' rad
/// for the UAV, speed v' m/s for the target).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Forward displacement (m).
    pub dx: f64,
    /// Leftward displacement (m).
    pub dy: f64,
    /// Heading change (rad).
    pub dpsi: f64,
    /// End roll (UAV, rad) or end speed (target, m/s).
    pub end: f64,
}

/// The wind's part of one hold for the slices at one wind direction ζ6 (issue 27,
/// `model::wind`): the drift w·T in the target's frame (m), ζ6 itself (rad) and its axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindHold {
    /// W·T·(cos ζ6, sin ζ6) (m).
    pub drift: [f64; 2],
    /// The wind's direction relative to the target's heading, ζ6 (rad).
    pub zeta6: f64,
    /// The ζ6 axis (periodic).
    pub axis: Axis,
}

/// The successor slice and the fixed-point warp of slice (ζ3 index `i3`) under the UAV motion
/// `u` and the target motion `t`: ζ'₁₂ = R(−Δψ_g)(ζ₁₂ + R(ζ3)·d_a − d_g), ζ3' = ζ3 + Δψ_a − Δψ_g,
/// ζ4' = φ', ζ5' = v', quantized by q.
pub fn rigid_successor(grid: &Grid, i3: usize, u: &Motion, t: &Motion) -> (usize, Warp) {
    let (next, warp) = rigid_successors(grid, i3, u, t, None, false);
    (next.slice, warp)
}

/// The slices one sample's successor reads (flat (ζ3, ζ4, ζ5[, ζ6]) slice indices).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NextSlices {
    /// The slice of q(ζ'); with `heading`, the slice of the heading point at or below ζ3'.
    pub slice: usize,
    /// With `heading`, the slice of the next heading point above (mod n3); else `slice`.
    pub hi: usize,
    /// With `heading`, ζ3''s fraction of a step past `slice`'s heading (14 bits); else 0.
    pub f3: f32,
}

/// ζ3' on the periodic heading axis as the point at or below it, the next point (mod n3) and
/// the fraction of a step between them, rounded to 2⁻¹⁴ (the kernel's weight resolution), so
/// that ζ3' = value(lo) + f3·step within 2⁻¹⁵ of a step (trilinear successors).
pub fn heading_between(axis: &Axis, x: f64) -> (usize, usize, f32) {
    const ONE: i64 = 1 << FRAC_BITS;
    if axis.count == 1 {
        return (0, 0, 0.0);
    }
    let u = (((x - axis.start) / axis.step) * ONE as f64 + 0.5).floor() as i64;
    let n = axis.count as i64;
    let lo = u.div_euclid(ONE).rem_euclid(n) as usize;
    let frac = u.rem_euclid(ONE);
    (lo, (lo + 1) % axis.count, frac as f32 / ONE as f32)
}

/// [`rigid_successor`], optionally in a steady wind and optionally with the two heading slices
/// of a trilinear read (`heading`: [`heading_between`] instead of q on ζ3').
///
/// In wind the UAV's ground displacement is its air displacement plus the drift w·T
/// (`model::wind`), so ζ'₁₂ = R(−Δψ_g)(ζ₁₂ + R(ζ3)·d_a + w·T − d_g), and the wind's direction
/// turns with the target's frame, ζ6' = ζ6 − Δψ_g. The slice index then counts (ζ3, ζ4, ζ5, ζ6)
/// slices, ζ6 slowest: i6'·n_slices + the (ζ3', ζ4', ζ5') slice.
pub fn rigid_successors(
    grid: &Grid,
    i3: usize,
    u: &Motion,
    t: &Motion,
    wind: Option<&WindHold>,
    heading: bool,
) -> (NextSlices, Warp) {
    let ax = &grid.axes;
    let zeta3 = ax[2].value(i3);
    let (s3, c3) = zeta3.sin_cos();
    let (x01, h1, x02, h2) = (ax[0].start, ax[0].step, ax[1].start, ax[1].step);
    // c = R(ζ3)·d_a − d_g (m), in the target's frame at the start of the hold; in wind, plus
    // the drift (added only then, so a windless problem computes what it always has).
    let mut c1 = c3 * u.dx - s3 * u.dy - t.dx;
    let mut c2 = s3 * u.dx + c3 * u.dy - t.dy;
    if let Some(WindHold {
        drift: [w1, w2], ..
    }) = wind
    {
        c1 += w1;
        c2 += w2;
    }
    let (st, ct) = t.dpsi.sin_cos();
    let warp = Warp::from_affine(
        [[ct, st * h2 / h1], [-st * h1 / h2, ct]],
        [
            (ct * (x01 + c1) + st * (x02 + c2) - x01) / h1,
            (-st * (x01 + c1) + ct * (x02 + c2) - x02) / h2,
        ],
    );
    let zeta3_next = zeta3 + u.dpsi - t.dpsi;
    let (i4, i5) = (ax[3].quantize(u.end), ax[4].quantize(t.end));
    let base = match wind {
        None => 0,
        Some(w) => w.axis.quantize(next_wind_direction(w.zeta6, t.dpsi)) * grid.n_slices(),
    };
    let next = if heading {
        let (lo, hi, f3) = heading_between(&ax[2], zeta3_next);
        NextSlices {
            slice: base + grid.slice_of(lo, i4, i5),
            hi: base + grid.slice_of(hi, i4, i5),
            f3,
        }
    } else {
        let slice = base + grid.slice_of(ax[2].quantize(zeta3_next), i4, i5);
        NextSlices {
            slice,
            hi: slice,
            f3: 0.0,
        }
    };
    (next, warp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_between_wraps_and_weighs_on_the_periodic_axis() {
        let h = Axis::new("psi", 0.0, 15f64.to_radians(), 24, true).unwrap();
        let step = h.step;
        assert_eq!(h.quantize(0.0), 0);
        assert_eq!(heading_between(&h, 0.0), (0, 1, 0.0));
        assert_eq!(heading_between(&h, 2.25 * step), (2, 3, 0.25));
        // Above the last point: between point 23 and point 0 (the wrap).
        assert_eq!(heading_between(&h, 23.5 * step), (23, 0, 0.5));
        // Below the first: the same pair, from the other side.
        assert_eq!(heading_between(&h, -0.25 * step), (23, 0, 0.75));
        assert_eq!(heading_between(&h, -24.25 * step), (23, 0, 0.75));
        // The weight is rounded to 2⁻¹⁴ of a step and stays below 1.
        for k in 0..2000 {
            let x = -7.0 + k as f64 * 0.007_3;
            let (lo, hi, f3) = heading_between(&h, x);
            assert!((0.0..1.0).contains(&f3) && hi == (lo + 1) % 24);
            let back = (lo as f64 + f3 as f64) * step;
            let d = (x - back).rem_euclid(2.0 * std::f64::consts::PI);
            let d = d.min(2.0 * std::f64::consts::PI - d);
            assert!(d <= step / (1 << 15) as f64 + 1e-12, "{x}: {lo} {f3}");
        }
        let one = Axis::new("psi", 0.0, 1.0, 1, true).unwrap();
        assert_eq!(heading_between(&one, 3.0), (0, 0, 0.0));
    }

    #[test]
    fn costs_repeated_over_speed_are_the_costs_at_every_point() {
        let pos = Axis::new("x", -100.0, 25.0, 9, false).unwrap();
        let grid = Grid {
            axes: [
                pos,
                pos,
                Axis::new("psi", 0.0, 0.5, 13, true).unwrap(),
                Axis::new("phi", -0.5, 0.25, 5, false).unwrap(),
                Axis::new("v", 0.0, 2.0, 4, false).unwrap(),
            ],
        };
        let cost = CostParams::paper();
        let g = grid_costs(&grid, &cost).unwrap();
        assert_eq!(g.len(), grid.len());
        for (f, &v) in g.iter().enumerate() {
            assert_eq!(
                v,
                cost.cost(&grid.point(grid.unflat(f))) as f32,
                "state {f}"
            );
        }
    }
}
