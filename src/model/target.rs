//! The ground target (Sections 2.1 and 3.3): a planar unicycle that turns and accelerates.
//!
//! Eq. (4): ẋ = v cos ψ, ẏ = v sin ψ, ψ̇ = ω, v̇ = a, with (ω, a) held over each T-second hold.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;

/// Parameters of the evasive (game) target, Table 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GameTargetParams {
    /// Maximum speed v̄ (m/s); below the UAV's airspeed.
    pub max_speed: f64,
    /// Maximum acceleration ā (m/s²); W = {0, āT, 2āT, …, v̄}.
    pub max_accel: f64,
    /// Maximum turn rate ω̄ (rad/s).
    pub max_turn_rate: f64,
}

impl GameTargetParams {
    /// Eqs (5)–(7): the target's action set D(v) = D_ω(v) × D_a(v) as (ω rad/s, a m/s²) pairs,
    /// 2 pairs at v ∈ {0, v̄} and 9 in between. `v` is matched to 0 and v̄ within 1e-9 m/s.
    pub fn action_set(&self, v: f64) -> Vec<(f64, f64)> {
        let (ab, wb) = (self.max_accel, self.max_turn_rate);
        let stopped = v.abs() <= 1e-9;
        let flat_out = (v - self.max_speed).abs() <= 1e-9;
        // Eq. (5)
        let accels: &[f64] = if stopped {
            &[0.0, ab]
        } else if flat_out {
            &[-ab, 0.0]
        } else {
            &[-ab, 0.0, ab]
        };
        // Eq. (6)
        let turns: &[f64] = if stopped || flat_out {
            &[0.0]
        } else {
            &[-wb, 0.0, wb]
        };
        turns
            .iter()
            .flat_map(|&w| accels.iter().map(move |&a| (w, a)))
            .collect()
    }
}

/// ∫₀^τ (v0 + a t)·(cos, sin)(ψ0 + ω t) dt (m): the displacement along one piece with constant
/// turn rate and acceleration, in closed form (Gauss–Legendre for |ωτ| < 0.01, where the closed
/// form loses digits to cancellation and the quadrature is exact to rounding).
fn piece_displacement(psi0: f64, omega: f64, v0: f64, a: f64, tau: f64) -> (f64, f64) {
    if tau <= 0.0 {
        return (0.0, 0.0);
    }
    if (omega * tau).abs() < 1e-2 {
        const X: [f64; 4] = [
            0.183_434_642_495_649_8,
            0.525_532_409_916_329,
            0.796_666_477_413_626_7,
            0.960_289_856_497_536_3,
        ];
        const W: [f64; 4] = [
            0.362_683_783_378_362,
            0.313_706_645_877_887_3,
            0.222_381_034_453_374_5,
            0.101_228_536_290_376_3,
        ];
        let (mut x, mut y) = (0.0, 0.0);
        for k in 0..4 {
            for sgn in [-1.0, 1.0] {
                let t = 0.5 * tau * (1.0 + sgn * X[k]);
                let sp = v0 + a * t;
                let (s, c) = (psi0 + omega * t).sin_cos();
                x += W[k] * sp * c;
                y += W[k] * sp * s;
            }
        }
        return (0.5 * tau * x, 0.5 * tau * y);
    }
    // ∫(v0 + a t) e^{i(ψ0+ωt)} dt = e^{iψ0}[((v0+aτ)e^{iωτ} − v0)/(iω) + a(e^{iωτ} − 1)/ω²]
    let (s1, c1) = (psi0 + omega * tau).sin_cos();
    let (s0, c0) = psi0.sin_cos();
    let v1 = v0 + a * tau;
    // (A e^{iθ})/(iω) = A(sin θ − i cos θ)/ω
    let x = (v1 * s1 - v0 * s0) / omega + a * (c1 - c0) / (omega * omega);
    let y = (-v1 * c1 + v0 * c0) / omega + a * (s1 - s0) / (omega * omega);
    (x, y)
}

/// Zero-order-hold step of eq. (4) over `period` seconds with (ω, a) held: state
/// (x m, y m, ψ rad, v m/s) → the state after the hold (ψ not wrapped). The speed saturates at 0
/// and at `max_speed` (the vehicle then holds that speed), and the integration is exact.
pub fn step(state: [f64; 4], omega: f64, a: f64, period: f64, max_speed: f64) -> [f64; 4] {
    let [x, y, psi, v] = state;
    let v_end = v + a * period;
    // Time at which the speed reaches a bound, if it does within the hold.
    let t_sat = if a < 0.0 && v_end < 0.0 {
        (-v / a).clamp(0.0, period)
    } else if a > 0.0 && v_end > max_speed {
        ((max_speed - v) / a).clamp(0.0, period)
    } else {
        period
    };
    let (dx1, dy1) = piece_displacement(psi, omega, v, a, t_sat);
    let v_sat = (v + a * t_sat).clamp(0.0, max_speed.max(v));
    let (dx2, dy2) = piece_displacement(psi + omega * t_sat, omega, v_sat, 0.0, period - t_sat);
    [x + dx1 + dx2, y + dy1 + dy2, psi + omega * period, v_sat]
}

/// Parameters of the stochastic target (Section 3.3, Table 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StochasticTargetParams {
    /// Acceleration standard deviation σ_a (m/s²).
    pub accel_std: f64,
    /// Maximum speed v̄ (m/s): the speed is kept in [0, v̄] and normalizes h(v/v̄).
    pub max_speed: f64,
    /// Peak turn-rate standard deviation σ̄ (rad/s).
    pub sigma_bar: f64,
    /// Final turn-rate standard deviation σ_f (rad/s).
    pub sigma_f: f64,
    /// Start of the window's flat top ν1 (dimensionless, 0 < ν1 < ν2).
    pub nu1: f64,
    /// End of the window's flat top ν2 (dimensionless, ν2 < 1).
    pub nu2: f64,
    /// Minimum turn radius ϱ (m).
    pub min_turn_radius: f64,
}

impl StochasticTargetParams {
    /// Section 3.3: the asymmetric cosine-tapered window h(ν) (rad/s), the turn-rate standard
    /// deviation at normalized speed ν = v/v̄: 0 at ν = 0, σ̄ on [ν1, ν2), σ_f from ν = 1 on.
    pub fn turn_rate_std(&self, nu: f64) -> f64 {
        let (sb, sf, n1, n2) = (self.sigma_bar, self.sigma_f, self.nu1, self.nu2);
        if nu <= 0.0 {
            0.0
        } else if nu < n1 {
            0.5 * sb * (1.0 + (PI * (nu - n1) / n1).cos())
        } else if nu < n2 {
            sb
        } else if nu < 1.0 {
            0.5 * (sb - sf) * (1.0 + (PI * (nu - n2) / (1.0 - n2)).cos()) + sf
        } else {
            sf
        }
    }
}

/// One sampled target transition over a hold, in the target's frame at the start of the hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetSample {
    /// Displacement along the initial heading (m).
    pub dx: f64,
    /// Displacement to the initial left (m).
    pub dy: f64,
    /// Heading change ωT (rad).
    pub dpsi: f64,
    /// Speed at the end of the hold v' (m/s).
    pub v_next: f64,
    /// Acceleration drawn a_i ~ N(0, σ_a²) (m/s²).
    pub accel: f64,
    /// Turn rate drawn before saturation ω̃_i ~ N(0, h²(v/v̄)) (rad/s).
    pub turn_rate_raw: f64,
    /// Turn rate used ω_i, saturated to ±min(v'/ϱ, v/ϱ) (rad/s).
    pub turn_rate: f64,
}

/// Section 3.3: draws one transition of the stochastic target from speed `v` (m/s).
pub fn sample_transition<R: Rng + ?Sized>(
    v: f64,
    p: &StochasticTargetParams,
    period: f64,
    rng: &mut R,
) -> TargetSample {
    let z_a: f64 = StandardNormal.sample(rng);
    let z_w: f64 = StandardNormal.sample(rng);
    transition_from_normals(v, p, period, [z_a, z_w])
}

/// Section 3.3 for given standard normals `z` = (z_a, z_w): a = σ_a·z_a (m/s²) and
/// ω̃ = h(v/v̄)·z_w (rad/s), v' = clamp(v + aT, 0, v̄), ω = clamp(ω̃, ±min(v', v)/ϱ), flown
/// exactly by [`step`].
pub fn transition_from_normals(
    v: f64,
    p: &StochasticTargetParams,
    period: f64,
    z: [f64; 2],
) -> TargetSample {
    let accel = p.accel_std * z[0];
    let turn_rate_raw = p.turn_rate_std(v / p.max_speed) * z[1];
    let v_next = (v + accel * period).clamp(0.0, p.max_speed);
    let bound = v_next.min(v) / p.min_turn_radius;
    let turn_rate = turn_rate_raw.clamp(-bound, bound);
    let s = step([0.0, 0.0, 0.0, v], turn_rate, accel, period, p.max_speed);
    TargetSample {
        dx: s[0],
        dy: s[1],
        dpsi: s[2],
        v_next: s[3],
        accel,
        turn_rate_raw,
        turn_rate,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_set_sizes() {
        let p = GameTargetParams {
            max_speed: 14.0,
            max_accel: 1.0,
            max_turn_rate: PI / 12.0,
        };
        assert_eq!(p.action_set(0.0).len(), 2);
        assert_eq!(p.action_set(6.0).len(), 9);
        assert_eq!(p.action_set(14.0).len(), 2);
        // W is invariant: v + aT stays in {0, 2, …, 14}.
        for k in 0..8 {
            let v = 2.0 * k as f64;
            for (_, a) in p.action_set(v) {
                let vn = v + 2.0 * a;
                assert!((0.0..=14.0).contains(&vn) && (vn / 2.0).fract() == 0.0);
            }
        }
    }

    #[test]
    fn closed_form_matches_quadrature() {
        for &(w, a) in &[(0.3, 0.5), (-1.7, -0.2), (0.004, 1.0), (2.5, 0.0)] {
            let exact = piece_displacement(0.4, w, 6.0, a, 2.0);
            // Composite midpoint rule, fine enough for 1e-6.
            let n = 200_000;
            let h = 2.0 / n as f64;
            let (mut x, mut y) = (0.0, 0.0);
            for i in 0..n {
                let t = (i as f64 + 0.5) * h;
                x += (6.0 + a * t) * (0.4 + w * t).cos() * h;
                y += (6.0 + a * t) * (0.4 + w * t).sin() * h;
            }
            assert!((exact.0 - x).abs() < 1e-6 && (exact.1 - y).abs() < 1e-6);
        }
    }

    #[test]
    fn speed_saturates() {
        let s = step([0.0, 0.0, 0.0, 1.0], 0.0, -1.0, 2.0, 18.0);
        assert_eq!(s[3], 0.0);
        assert!((s[0] - 0.5).abs() < 1e-12); // stops after 1 s, 0.5 m
    }
}
