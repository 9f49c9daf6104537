//! The UAV (Sections 2.1 and 3.2): a planar unicycle at constant airspeed with roll dynamics.
//!
//! Eq. (1): ẋ = s cos ψ, ẏ = s sin ψ, ψ̇ = −(α_g/s)·tan φ, φ̇ = −α_φ(φ − r).
//! A negative roll (left wing down) turns the UAV left, i.e. counter-clockwise.

use super::roll::RollLibrary;
use crate::rng::{inverse_normal, normal_cdf};
use crate::{Error, Result};
use rand::Rng;
use rand_distr::{Distribution, Normal};

/// Parameters of the deterministic (game) UAV model, Table 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavParams {
    /// Airspeed s (m/s), equal to the ground speed in zero wind.
    pub airspeed: f64,
    /// Gravitational acceleration α_g (m/s²).
    pub gravity: f64,
    /// Inverse roll time constant α_φ (1/s).
    pub roll_rate: f64,
}

/// Sub-steps of the classical Runge–Kutta integration of eq. (1) over one hold period; with
/// T = 2 s this is a 7.8 ms step, far below what changes the result at grid resolution (the
/// local error is O(h⁵) on a smooth right-hand side; the tests compare with an adaptive solver).
pub const RK4_STEPS: usize = 256;

/// Eq. (1), fourth line, solved exactly: φ(t) = r + (φ0 − r)·e^{−α_φ t} (rad).
pub fn roll_first_order(phi0: f64, r: f64, roll_rate: f64, t: f64) -> f64 {
    r + (phi0 - r) * (-roll_rate * t).exp()
}

/// Zero-order-hold step of eq. (1) over `period` seconds with the roll command `r` held:
/// state (x m, y m, ψ rad, φ rad) → the state after the hold (ψ not wrapped).
///
/// The roll is exact; position and heading use classical RK4 with [`RK4_STEPS`] sub-steps.
pub fn step(state: [f64; 4], r: f64, p: &UavParams, period: f64) -> [f64; 4] {
    let [mut x, mut y, mut psi, phi0] = state;
    let k = p.gravity / p.airspeed;
    let h = period / RK4_STEPS as f64;
    let rate = |t: f64| -k * roll_first_order(phi0, r, p.roll_rate, t).tan();
    for i in 0..RK4_STEPS {
        let t = i as f64 * h;
        // ψ̇ depends on t only, so the RK4 stages for ψ are Simpson's rule on the sub-step.
        let (r0, rm, r1) = (rate(t), rate(t + 0.5 * h), rate(t + h));
        let psi_m1 = psi + 0.5 * h * r0;
        let psi_m2 = psi + 0.5 * h * rm;
        let psi_e = psi + h * rm;
        let s = p.airspeed;
        let (k1x, k1y) = (s * psi.cos(), s * psi.sin());
        let (k2x, k2y) = (s * psi_m1.cos(), s * psi_m1.sin());
        let (k3x, k3y) = (s * psi_m2.cos(), s * psi_m2.sin());
        let (k4x, k4y) = (s * psi_e.cos(), s * psi_e.sin());
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        y += h / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
        psi += h / 6.0 * (r0 + 4.0 * rm + r1);
    }
    [x, y, psi, roll_first_order(phi0, r, p.roll_rate, period)]
}

/// The UAV's roll-command action set U(r) = {r, r ± Δ} ∩ C (eq. 3), in increasing order.
///
/// `roll` is matched to C within 1e-9 rad; `commands` is C sorted increasingly.
pub fn action_set(roll: f64, commands: &[f64], delta: f64) -> Vec<f64> {
    let tol = 1e-9 + 1e-9 * delta.abs();
    commands
        .iter()
        .copied()
        .filter(|c| (c - roll).abs() <= delta + tol)
        .collect()
}

/// Parameters of the stochastic UAV model (Table 5 and the Section 3.2 reconstruction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StochasticUavParams {
    /// Nominal airspeed s̄ (m/s).
    pub airspeed_mean: f64,
    /// Airspeed standard deviation σ_s (m/s).
    pub airspeed_std: f64,
    /// Gravitational acceleration α_g (m/s²).
    pub gravity: f64,
}

/// One sampled UAV transition over a hold, expressed in the UAV's frame at the start of the hold
/// (x forward, y to the left, counter-clockwise heading), as eq. (9)'s rigid motion needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavSample {
    /// Forward displacement (m).
    pub dx: f64,
    /// Leftward displacement (m).
    pub dy: f64,
    /// Heading change ψ(T) − ψ0 (rad, not wrapped).
    pub dpsi: f64,
    /// Roll at the end of the hold φ_i(T) (rad).
    pub roll_end: f64,
    /// The airspeed drawn for this sample (m/s).
    pub airspeed: f64,
}

/// Integrates heading and position along a sampled roll trajectory (Section 3.2 reconstruction):
/// ψ(t) = −∫₀ᵗ (α_g/s)·tan φ(τ) dτ by the trapezoid rule on the trajectory's step, and the
/// position ∫ s (cos ψ, sin ψ) dt exactly for a heading linear within each step (an arc).
pub fn fly_roll_trajectory(roll: &[f64], dt: f64, airspeed: f64, gravity: f64) -> (f64, f64, f64) {
    let k = gravity / airspeed;
    let (mut x, mut y, mut psi) = (0.0, 0.0, 0.0);
    let mut rate0 = -k * roll[0].tan();
    for &phi in &roll[1..] {
        let rate1 = -k * phi.tan();
        let dpsi = 0.5 * dt * (rate0 + rate1);
        // Arc of constant curvature: chord = s·dt·sinc(dψ/2) along the mean heading.
        let half = 0.5 * dpsi;
        let sinc = if half.abs() < 1e-6 {
            1.0 - half * half / 6.0
        } else {
            half.sin() / half
        };
        let mid = psi + half;
        x += airspeed * dt * sinc * mid.cos();
        y += airspeed * dt * sinc * mid.sin();
        psi += dpsi;
        rate0 = rate1;
    }
    (x, y, psi)
}

/// Draws one stochastic UAV transition (Section 3.2 reconstruction): an airspeed
/// s_i ~ N(s̄, σ_s²) held over the hold, one roll trajectory drawn uniformly from the library
/// entry Φ(φ0, r), and the heading and position flown along it.
///
/// `roll_index` and `command_index` index the library's roll set C.
pub fn sample_transition<R: Rng + ?Sized>(
    library: &RollLibrary,
    roll_index: usize,
    command_index: usize,
    p: &StochasticUavParams,
    rng: &mut R,
) -> Result<UavSample> {
    let entry = library.entry(roll_index, command_index)?;
    let airspeed_dist = Normal::new(p.airspeed_mean, p.airspeed_std)
        .map_err(|_| Error::invalid("airspeed_std", p.airspeed_std, "a finite number >= 0"))?;
    let pick = rng.random_range(0..entry.len());
    // An airspeed draw below a tenth of the mean would be a stall, not a sample: redraw.
    let mut airspeed = airspeed_dist.sample(rng);
    while airspeed < AIRSPEED_FLOOR * p.airspeed_mean {
        airspeed = airspeed_dist.sample(rng);
    }
    Ok(fly_sample(library, &entry[pick], airspeed, p.gravity))
}

/// Airspeed draws below this fraction of s̄ are redrawn (a stall, not a sample).
pub const AIRSPEED_FLOOR: f64 = 0.1;

/// The same transition as [`sample_transition`] from a point `u` ∈ (0, 1)² (the inverse-CDF
/// form the stratified and quasi-random samplers use): trajectory ⌊u₀·L⌋ of the entry's L, and
/// the airspeed s̄ + σ_s·Φ⁻¹(u′) with u′ = Φ(z₀) + u₁(1 − Φ(z₀)), z₀ = (s̄/10 − s̄)/σ_s, i.e.
/// N(s̄, σ_s²) truncated below s̄/10 exactly as the redraw truncates it.
pub fn transition_from_unit(
    library: &RollLibrary,
    roll_index: usize,
    command_index: usize,
    p: &StochasticUavParams,
    u: [f64; 2],
) -> Result<UavSample> {
    let entry = library.entry(roll_index, command_index)?;
    let pick = ((u[0] * entry.len() as f64) as usize).min(entry.len() - 1);
    let airspeed = if p.airspeed_std > 0.0 {
        let z0 = (AIRSPEED_FLOOR - 1.0) * p.airspeed_mean / p.airspeed_std;
        let lo = normal_cdf(z0);
        let z = inverse_normal(lo + u[1] * (1.0 - lo));
        (p.airspeed_mean + p.airspeed_std * z).max(AIRSPEED_FLOOR * p.airspeed_mean)
    } else {
        p.airspeed_mean
    };
    Ok(fly_sample(library, &entry[pick], airspeed, p.gravity))
}

/// The transition flown along `roll` (one library trajectory) at `airspeed` (m/s).
fn fly_sample(library: &RollLibrary, roll: &[f64], airspeed: f64, gravity: f64) -> UavSample {
    let (dx, dy, dpsi) = fly_roll_trajectory(roll, library.dt(), airspeed, gravity);
    UavSample {
        dx,
        dy,
        dpsi,
        roll_end: *roll.last().expect("library trajectories are non-empty"),
        airspeed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> UavParams {
        UavParams {
            airspeed: 18.0,
            gravity: 9.81,
            roll_rate: 2.0,
        }
    }

    #[test]
    fn negative_roll_turns_left() {
        let s = step([0.0, 0.0, 0.0, -0.5], -0.5, &paper(), 2.0);
        assert!(s[2] > 0.0, "heading should increase (counter-clockwise)");
        assert!(s[1] > 0.0, "the UAV should move to its left");
    }

    #[test]
    fn steady_bank_is_a_circle() {
        // Constant roll φ: turn rate α_g tanφ / s, radius s² / (α_g tanφ).
        let phi: f64 = -0.4;
        let p = paper();
        let s = step([0.0, 0.0, 0.0, phi], phi, &p, 2.0);
        let w = -p.gravity * phi.tan() / p.airspeed;
        let rad = p.airspeed / w;
        assert!((s[2] - 2.0 * w).abs() < 1e-12);
        assert!((s[0] - rad * (2.0 * w).sin()).abs() < 1e-9);
        assert!((s[1] - rad * (1.0 - (2.0 * w).cos())).abs() < 1e-9);
    }

    #[test]
    fn action_sets() {
        let c: Vec<f64> = [-30.0f64, -15.0, 0.0, 15.0, 30.0]
            .iter()
            .map(|d| d.to_radians())
            .collect();
        let d = 15f64.to_radians();
        assert_eq!(action_set(c[0], &c, d).len(), 2);
        assert_eq!(action_set(c[2], &c, d).len(), 3);
        assert_eq!(action_set(c[4], &c, d), vec![c[3], c[4]]);
    }
}
