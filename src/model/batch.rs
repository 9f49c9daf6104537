//! Batched forms of the model functions: independent per element, parallel, order-preserving.
//! These are what the Python bindings call (with the GIL released).

use super::geometry::{self, CostParams, LineOfSight};
use super::roll::RollLibrary;
use super::target::{self, StochasticTargetParams, TargetSample};
use super::uav::{self, StochasticUavParams, UavParams, UavSample};
use crate::parallel::map_indices;
use crate::rng::rng_for;
use crate::{Error, Result};

/// Stream id of target samples drawn through [`sample_targets`].
pub const STREAM_TARGET: u64 = 0x5441_5247; // "TARG"
/// Stream id of UAV samples drawn through [`sample_uavs`].
pub const STREAM_UAV: u64 = 0x5541_5600; // "UAV"

fn same_len(what: &str, a: usize, b: usize) -> Result<()> {
    if a == b {
        Ok(())
    } else {
        Err(Error::Shape(format!("{what}: {a} rows against {b}")))
    }
}

/// Eqs (9)–(10) for each (UAV, target) pair.
pub fn relative_states(uav: &[[f64; 4]], tgt: &[[f64; 4]]) -> Result<Vec<[f64; 5]>> {
    same_len("uav and target states", uav.len(), tgt.len())?;
    Ok(map_indices(uav.len(), |i| {
        geometry::relative_state(uav[i], tgt[i])
    }))
}

/// Eqs (28)–(29) for each (ψ_g, v) pair with one wind vector (m/s).
pub fn apparent_targets(psi: &[f64], v: &[f64], wind: [f64; 2]) -> Result<Vec<(f64, f64)>> {
    same_len("psi and v", psi.len(), v.len())?;
    Ok(map_indices(psi.len(), |i| {
        geometry::apparent_target(psi[i], v[i], wind)
    }))
}

/// Line of sight for each state ζ at `altitude` (m).
pub fn lines_of_sight(zeta: &[[f64; 5]], altitude: f64) -> Vec<LineOfSight> {
    map_indices(zeta.len(), |i| geometry::line_of_sight(&zeta[i], altitude))
}

/// Eq. (11) for each ζ: (g, g1, g2, g3).
pub fn costs(zeta: &[[f64; 5]], p: &CostParams) -> Vec<[f64; 4]> {
    map_indices(zeta.len(), |i| {
        let [a, b, c] = p.terms(&zeta[i]);
        [a + b + c, a, b, c]
    })
}

/// Eq. (1) zero-order-hold step for each (state, command) pair.
pub fn uav_steps(
    states: &[[f64; 4]],
    commands: &[f64],
    p: &UavParams,
    period: f64,
) -> Result<Vec<[f64; 4]>> {
    same_len("states and roll commands", states.len(), commands.len())?;
    Ok(map_indices(states.len(), |i| {
        uav::step(states[i], commands[i], p, period)
    }))
}

/// Eq. (4) zero-order-hold step for each (state, ω, a) triple.
pub fn target_steps(
    states: &[[f64; 4]],
    omega: &[f64],
    accel: &[f64],
    period: f64,
    max_speed: f64,
) -> Result<Vec<[f64; 4]>> {
    same_len("states and turn rates", states.len(), omega.len())?;
    same_len("states and accelerations", states.len(), accel.len())?;
    Ok(map_indices(states.len(), |i| {
        target::step(states[i], omega[i], accel[i], period, max_speed)
    }))
}

/// Section 3.3 samples, one per initial speed in `speeds`; sample i uses the stream
/// (seed, [`STREAM_TARGET`], i).
pub fn sample_targets(
    speeds: &[f64],
    p: &StochasticTargetParams,
    period: f64,
    seed: u64,
) -> Vec<TargetSample> {
    map_indices(speeds.len(), |i| {
        let mut rng = rng_for(seed, &[STREAM_TARGET, i as u64]);
        target::sample_transition(speeds[i], p, period, &mut rng)
    })
}

/// `n` Section 3.2 samples from roll C[roll_index] under command C[command_index]; sample i uses
/// the stream (seed, [`STREAM_UAV`], roll_index, command_index, i).
pub fn sample_uavs(
    library: &RollLibrary,
    roll_index: usize,
    command_index: usize,
    n: usize,
    p: &StochasticUavParams,
    seed: u64,
) -> Result<Vec<UavSample>> {
    library.entry(roll_index, command_index)?;
    map_indices(n, |i| {
        let path = [
            STREAM_UAV,
            roll_index as u64,
            command_index as u64,
            i as u64,
        ];
        uav::sample_transition(
            library,
            roll_index,
            command_index,
            p,
            &mut rng_for(seed, &path),
        )
    })
    .into_iter()
    .collect()
}
