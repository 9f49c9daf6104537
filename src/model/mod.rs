//! The paper's models (Sections 2.1, 2.2, 3.2, 3.3) as pure functions: no grid, no Python.
//!
//! Units: metres, seconds, radians, m/s throughout unless a name says otherwise.

pub mod batch;
pub mod geometry;
pub mod roll;
pub mod target;
pub mod uav;
pub mod wind;

pub use geometry::{CostParams, LineOfSight};
pub use roll::{RollLibrary, RollModel};
pub use target::{GameTargetParams, StochasticTargetParams, TargetSample};
pub use uav::{StochasticUavParams, UavParams, UavSample};
pub use wind::Wind;

/// Wraps an angle to [0, 2π) (rad).
pub fn wrap_two_pi(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let w = a.rem_euclid(t);
    // rem_euclid can return exactly TAU for tiny negative inputs after rounding.
    if w >= t {
        0.0
    } else {
        w
    }
}

/// Wraps an angle to [−π, π) (rad).
pub fn wrap_pi(a: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let w = wrap_two_pi(a + pi) - pi;
    if w >= pi {
        -pi
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn wraps_cover_their_ranges() {
        assert_eq!(wrap_two_pi(-0.5 * PI), 1.5 * PI);
        assert!((wrap_two_pi(5.0 * PI) - PI).abs() < 1e-12);
        assert_eq!(wrap_pi(PI), -PI);
        assert!((wrap_pi(1.5 * PI) + 0.5 * PI).abs() < 1e-12);
        assert!(wrap_pi(-PI) == -PI);
        for k in -50..50 {
            let a = k as f64 * 0.37;
            let w = wrap_two_pi(a);
            assert!((0.0..2.0 * PI).contains(&w));
            let p = wrap_pi(a);
            assert!((-PI..PI).contains(&p));
        }
    }
}
