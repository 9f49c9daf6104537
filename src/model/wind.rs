//! A steady wind in the planning model (issue 27): the wind triangle over one hold.
//!
//! The UAV flies in the air mass: its heading and roll dynamics (eq. 1, Section 3.2) are those
//! of the air-relative motion, and its ground velocity is its air velocity plus the wind w
//! (m/s, the direction the wind blows *to*, as in eqs 28–29). The target moves over the ground
//! (Section 3.3), unchanged. With w constant over a hold of T seconds, the UAV's ground
//! displacement is its air displacement plus w·T exactly:
//!
//! ```text
//! p_a(T) − p_a(0) = ∫₀ᵀ (s·(cos ψ_a, sin ψ_a) + w) dt = d_air + w·T
//! ```
//!
//! The wind's direction enters the state as ζ6 = ψ_w − ψ_g wrapped to [0, 2π): the direction
//! the wind blows to, relative to the target's heading, i.e. in the frame ζ1, ζ2 live in. In
//! that frame the drift is W·T·(cos ζ6, sin ζ6), the same for every position of a (ζ1, ζ2)
//! slice, so it is one more constant of eq. (9)'s rigid motion; and as the target turns by
//! Δψ_g the frame turns with it, so ζ6' = ζ6 − Δψ_g.

use crate::grid::Axis;
use crate::{Error, Result};
use std::f64::consts::TAU;

/// A steady wind of speed `speed` (m/s) whose direction relative to the target's frame (ζ6)
/// lives on a periodic axis of `directions` points, 0, 2π/n, …
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wind {
    /// Wind speed W (m/s, ≥ 0).
    pub speed: f64,
    /// Points of the ζ6 axis (≥ 1; 1 for a windless problem).
    pub directions: usize,
}

impl Wind {
    /// No wind: W = 0 and a one-point ζ6 axis, the paper's problem.
    pub const NONE: Wind = Wind {
        speed: 0.0,
        directions: 1,
    };

    /// A checked wind.
    pub fn new(speed: f64, directions: usize) -> Result<Self> {
        if !speed.is_finite() || speed < 0.0 {
            return Err(Error::invalid(
                "wind.speed",
                speed,
                "a finite wind speed >= 0 m/s",
            ));
        }
        if directions == 0 {
            return Err(Error::invalid(
                "wind.directions",
                directions,
                "at least 1 point on the wind-direction axis ζ6",
            ));
        }
        Ok(Wind { speed, directions })
    }

    /// Whether there is no wind to drift with (W = 0).
    pub fn is_calm(&self) -> bool {
        self.speed == 0.0
    }

    /// The ζ6 axis (rad, periodic): `directions` points from 0 with step 2π/`directions`.
    pub fn axis(&self) -> Axis {
        Axis {
            start: 0.0,
            step: TAU / self.directions as f64,
            count: self.directions,
            periodic: true,
        }
    }

    /// The drift w·T of one hold of `period` s in the target's frame at ζ6 = `zeta6` (rad):
    /// W·T·(cos ζ6, sin ζ6) (m). Exact for a steady wind (module docs).
    pub fn drift(&self, zeta6: f64, period: f64) -> [f64; 2] {
        let (s, c) = zeta6.sin_cos();
        let d = self.speed * period;
        [d * c, d * s]
    }
}

/// ζ6 of eq. (9)'s frame from the wind's ground direction ψ_w (rad, the direction it blows
/// to) and the target's heading ψ_g (rad): ψ_w − ψ_g wrapped to [0, 2π).
pub fn relative_wind_direction(psi_w: f64, psi_g: f64) -> f64 {
    super::wrap_two_pi(psi_w - psi_g)
}

/// ζ6 after a hold in which the target turned by `dpsi_g` (rad): ζ6 − Δψ_g (not wrapped).
pub fn next_wind_direction(zeta6: f64, dpsi_g: f64) -> f64 {
    zeta6 - dpsi_g
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drift_is_the_wind_times_the_hold() {
        let w = Wind::new(6.0, 12).unwrap();
        let d = w.drift(0.5 * std::f64::consts::PI, 2.0);
        assert!(d[0].abs() < 1e-12 && (d[1] - 12.0).abs() < 1e-12);
        assert_eq!(Wind::NONE.drift(1.0, 2.0), [0.0, 0.0]);
        let ax = w.axis();
        assert_eq!(ax.quantize(TAU - 1e-9), 0);
        assert_eq!(ax.quantize(next_wind_direction(0.0, 0.5)), 11);
    }

    #[test]
    fn bad_winds_are_refused_by_name() {
        for (s, n) in [(-1.0, 4), (f64::NAN, 4), (2.0, 0)] {
            let e = Wind::new(s, n).unwrap_err().to_string();
            assert!(e.contains("wind."), "{e}");
        }
    }
}
