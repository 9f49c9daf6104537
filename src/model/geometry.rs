//! Viewing geometry (Section 2.2): relative state (eqs 9–10), the wind transform (eqs 28–29),
//! the line of sight in the rolled body frame, and the cost g (eqs 11–12).
//!
//! Frames (PAPER_NOTES.md): inertial (x, y) with headings counter-clockwise from +x; the UAV body
//! frame is x forward, y right, z down, zero pitch, constant altitude h above the target.

use super::{wrap_pi, wrap_two_pi};
use nalgebra::{Rotation2, Rotation3, Vector2, Vector3};

/// Eqs (9)–(10): ζ from the UAV state (x_a, y_a, ψ_a, φ) and the target state (x_g, y_g, ψ_g, v).
///
/// ζ1 = UAV ahead of the target along its heading (m), ζ2 = UAV to the target's left (m),
/// ζ3 = ψ_a − ψ_g wrapped to [0, 2π) (rad), ζ4 = φ (rad), ζ5 = v (m/s).
pub fn relative_state(uav: [f64; 4], target: [f64; 4]) -> [f64; 5] {
    let [xa, ya, psi_a, phi] = uav;
    let [xg, yg, psi_g, v] = target;
    let rel = Rotation2::new(-psi_g) * Vector2::new(xa - xg, ya - yg);
    [rel.x, rel.y, wrap_two_pi(psi_a - psi_g), phi, v]
}

/// Eqs (28)–(29): the target's apparent heading ψ̂_g (rad) and speed v̂ (m/s) in a steady wind
/// `wind` = (w1, w2) (m/s, the direction the wind blows *to*). With zero wind it is the identity.
pub fn apparent_target(psi_g: f64, v: f64, wind: [f64; 2]) -> (f64, f64) {
    if wind == [0.0, 0.0] {
        return (psi_g, v);
    }
    let vx = v * psi_g.cos() - wind[0];
    let vy = v * psi_g.sin() - wind[1];
    (vy.atan2(vx), vx.hypot(vy))
}

/// Line of sight from the UAV to the target, in the UAV's rolled body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineOfSight {
    /// Azimuth ϑ = atan2(y_b, x_b) in [−π, π) (rad); negative when the target is on the left.
    pub azimuth: f64,
    /// Elevation φ_el = atan2(z_b, hypot(x_b, y_b)) (rad), measured down from the body (x, y) plane.
    pub elevation: f64,
    /// Planar distance ρ = hypot(ζ1, ζ2) (m).
    pub rho: f64,
}

/// Relative size of the body-plane component below which the target counts as straight down.
pub const NADIR_TOLERANCE: f64 = 1e-12;

/// Line of sight for state ζ at altitude `altitude` (m) above the target (PAPER_NOTES.md frames).
///
/// With d = p_g − p_a = −(ζ1, ζ2) in the target frame and the UAV heading ζ3 in that frame:
/// forward = d·(cos ζ3, sin ζ3), right = d·(sin ζ3, −cos ζ3), down = h, then a roll by φ = ζ4
/// about the forward axis.
pub fn line_of_sight(zeta: &[f64; 5], altitude: f64) -> LineOfSight {
    let d = Vector2::new(-zeta[0], -zeta[1]);
    let (s3, c3) = zeta[2].sin_cos();
    let forward = d.dot(&Vector2::new(c3, s3));
    let right = d.dot(&Vector2::new(s3, -c3));
    // Level (forward, right, down) → rolled body axes: a passive rotation by φ about x.
    let body = Rotation3::from_axis_angle(&Vector3::x_axis(), -zeta[3])
        * Vector3::new(forward, right, altitude);
    // Directly below the UAV's body z axis the azimuth is undefined (any pan sees the target);
    // we take −π/2, straight left, rather than whatever the signs of two zeros give.
    let planar = body.x.hypot(body.y);
    let azimuth = if planar <= NADIR_TOLERANCE * altitude.abs().max(1.0) {
        -std::f64::consts::FRAC_PI_2
    } else {
        wrap_pi(body.y.atan2(body.x))
    };
    LineOfSight {
        azimuth,
        elevation: body.z.atan2(body.x.hypot(body.y)),
        rho: zeta[0].hypot(zeta[1]),
    }
}

/// Parameters of the viewing-geometry cost (Table 1, eqs 11–12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostParams {
    /// ϑ̲: lower end of the zero-cost azimuth band (rad).
    pub azimuth_lo: f64,
    /// ϑ̄: upper end of the zero-cost azimuth band (rad).
    pub azimuth_hi: f64,
    /// λ1 (1/rad).
    pub lambda1: f64,
    /// λ2 (1/rad).
    pub lambda2: f64,
    /// λ3 (1/m).
    pub lambda3: f64,
    /// The preferred elevation (rad); the paper's π/4.
    pub elevation_ref: f64,
    /// UAV altitude above the target h (m).
    pub altitude: f64,
}

impl CostParams {
    /// Table 1 with h = 170 m.
    pub fn paper() -> Self {
        use std::f64::consts::PI;
        CostParams {
            azimuth_lo: -PI / 2.0,
            azimuth_hi: -PI / 6.0,
            lambda1: 16.0 / PI,
            lambda2: 20.0 / PI,
            lambda3: 3.0 / 200.0,
            elevation_ref: PI / 4.0,
            altitude: 170.0,
        }
    }

    /// Eq. (12), first line: azimuth penalty g1(ϑ) = (λ1·max{ϑ̲ − ϑ, 0, ϑ − ϑ̄})².
    pub fn g1(&self, azimuth: f64) -> f64 {
        let excess = (self.azimuth_lo - azimuth)
            .max(0.0)
            .max(azimuth - self.azimuth_hi);
        (self.lambda1 * excess).powi(2)
    }

    /// Eq. (12), second line: elevation penalty g2(φ_el) = λ2²(φ_el − π/4)².
    pub fn g2(&self, elevation: f64) -> f64 {
        (self.lambda2 * (elevation - self.elevation_ref)).powi(2)
    }

    /// Eq. (12), third line: distance penalty g3(ρ) = (λ3 ρ)².
    pub fn g3(&self, rho: f64) -> f64 {
        (self.lambda3 * rho).powi(2)
    }

    /// Eq. (11): g(ζ) = g1(ϑ) + g2(φ_el) + g3(ρ), returned with its three terms.
    pub fn terms(&self, zeta: &[f64; 5]) -> [f64; 3] {
        let los = line_of_sight(zeta, self.altitude);
        [
            self.g1(los.azimuth),
            self.g2(los.elevation),
            self.g3(los.rho),
        ]
    }

    /// Eq. (11): g(ζ).
    pub fn cost(&self, zeta: &[f64; 5]) -> f64 {
        self.terms(zeta).iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn paper_elevation_example() {
        // Target directly left of the UAV, φ = −30°, h = 170 m ⇒ φ_el = 45° at ρ = 45.55 m.
        let rho = 170.0 / (75.0f64.to_radians()).tan();
        assert!((rho - 45.55).abs() < 5e-3);
        // UAV heading along the target's heading (ζ3 = 0) and to its right (ζ2 < 0).
        let los = line_of_sight(&[0.0, -rho, 0.0, -PI / 6.0, 0.0], 170.0);
        assert!((los.elevation - PI / 4.0).abs() < 1e-12);
        assert!((los.azimuth + PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn azimuth_penalty_matches_figure_3() {
        let c = CostParams::paper();
        for deg in [-90.0f64, -60.0, -30.0] {
            assert_eq!(c.g1(deg.to_radians()), 0.0);
        }
        assert!((c.g1((-135.0f64).to_radians()) - 16.0).abs() < 1e-12);
    }

    #[test]
    fn zero_wind_is_identity() {
        assert_eq!(apparent_target(1.2, 7.0, [0.0, 0.0]), (1.2, 7.0));
        let (psi, v) = apparent_target(0.0, 5.0, [-3.0, 0.0]);
        assert!(psi.abs() < 1e-15 && (v - 8.0).abs() < 1e-12);
    }

    #[test]
    fn relative_state_frame() {
        // Target at origin heading +y; UAV 10 m ahead of it (at +y), heading −x.
        let z = relative_state([0.0, 10.0, PI, 0.1], [0.0, 0.0, PI / 2.0, 5.0]);
        assert!((z[0] - 10.0).abs() < 1e-12 && z[1].abs() < 1e-12);
        assert!((z[2] - PI / 2.0).abs() < 1e-12);
        assert_eq!((z[3], z[4]), (0.1, 5.0));
    }
}
