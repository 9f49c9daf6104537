//! Bindings of the models (`crate::model`) and the grid's quantization: states and parameters
//! in, numpy arrays out.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{
    array1, array2, cost_params, field_columns, grid_of, matrix, rows, stochastic_target, vec1,
    Arr1, Arr2, AxisTuple,
};
use crate::model::{batch, target, uav};
use crate::model::{CostParams, RollLibrary, RollModel};
use crate::parallel::with_threads;

type Quantized<'py> = (Bound<'py, PyArray2<i64>>, Bound<'py, PyArray1<bool>>);

/// Eqs (9)–(10): ζ (N, 5) from UAV states (N, 4) [x, y, ψ_a, φ] and target states (N, 4)
/// [x, y, ψ_g, v].
#[pyfunction]
fn relative_state<'py>(
    py: Python<'py>,
    uav: PyReadonlyArray2<f64>,
    target: PyReadonlyArray2<f64>,
) -> PyResult<Arr2<'py>> {
    let (u, t) = (rows::<4>("uav", &uav)?, rows::<4>("target", &target)?);
    let out = py.detach(|| batch::relative_states(&u, &t))?;
    Ok(array2(py, out))
}

/// Eqs (28)–(29): apparent target heading and speed under wind (w1, w2) m/s.
#[pyfunction]
fn apparent_target<'py>(
    py: Python<'py>,
    psi: PyReadonlyArray1<f64>,
    v: PyReadonlyArray1<f64>,
    wind: (f64, f64),
) -> PyResult<(Arr1<'py>, Arr1<'py>)> {
    let (p, s) = (vec1(&psi), vec1(&v));
    let out = py.detach(|| batch::apparent_targets(&p, &s, [wind.0, wind.1]))?;
    let (a, b): (Vec<f64>, Vec<f64>) = out.into_iter().unzip();
    Ok((array1(py, a), array1(py, b)))
}

/// Line of sight: (azimuth rad, elevation rad, ρ m) for ζ (N, 5) at `altitude` m.
#[pyfunction]
fn line_of_sight<'py>(
    py: Python<'py>,
    zeta: PyReadonlyArray2<f64>,
    altitude: f64,
) -> PyResult<(Arr1<'py>, Arr1<'py>, Arr1<'py>)> {
    let z = rows::<5>("zeta", &zeta)?;
    let out = py.detach(|| batch::lines_of_sight(&z, altitude));
    let az = out.iter().map(|l| l.azimuth).collect();
    let el = out.iter().map(|l| l.elevation).collect();
    let rho = out.iter().map(|l| l.rho).collect();
    Ok((array1(py, az), array1(py, el), array1(py, rho)))
}

/// Eq. (11): (N, 4) columns g, g1, g2, g3 for ζ (N, 5), with the cost parameters `cost`.
#[pyfunction]
fn cost_terms<'py>(
    py: Python<'py>,
    zeta: PyReadonlyArray2<f64>,
    cost: &Bound<'_, PyDict>,
) -> PyResult<Arr2<'py>> {
    let z = rows::<5>("zeta", &zeta)?;
    let p = cost_params(cost)?;
    let out = py.detach(|| batch::costs(&z, &p));
    Ok(array2(py, out))
}

/// Eq. (12), first line: g1(ϑ) for an array of azimuths (rad).
#[pyfunction]
fn azimuth_penalty<'py>(
    py: Python<'py>,
    azimuth: PyReadonlyArray1<f64>,
    azimuth_lo: f64,
    azimuth_hi: f64,
    lambda1: f64,
) -> Arr1<'py> {
    let p = CostParams {
        azimuth_lo,
        azimuth_hi,
        lambda1,
        ..CostParams::paper()
    };
    array1(py, azimuth.as_array().iter().map(|&a| p.g1(a)).collect())
}

/// Eq. (1) zero-order-hold step: UAV states (N, 4) [x, y, ψ, φ] under commands (N,) rad.
#[pyfunction]
#[pyo3(signature = (states, commands, *, airspeed, gravity, roll_rate, period))]
fn uav_step<'py>(
    py: Python<'py>,
    states: PyReadonlyArray2<f64>,
    commands: PyReadonlyArray1<f64>,
    airspeed: f64,
    gravity: f64,
    roll_rate: f64,
    period: f64,
) -> PyResult<Arr2<'py>> {
    let (s, c) = (rows::<4>("states", &states)?, vec1(&commands));
    let p = uav::UavParams {
        airspeed,
        gravity,
        roll_rate,
    };
    let out = py.detach(|| batch::uav_steps(&s, &c, &p, period))?;
    Ok(array2(py, out))
}

/// Eq. (3): U(roll) = {r, r ± Δ} ∩ C (rad), increasing.
#[pyfunction]
fn uav_action_set(roll: f64, commands: Vec<f64>, delta: f64) -> Vec<f64> {
    uav::action_set(roll, &commands, delta)
}

/// Eq. (4) zero-order-hold step: target states (N, 4) [x, y, ψ, v] under (ω, a) (N,) each.
#[pyfunction]
#[pyo3(signature = (states, omega, accel, *, period, max_speed))]
fn target_step<'py>(
    py: Python<'py>,
    states: PyReadonlyArray2<f64>,
    omega: PyReadonlyArray1<f64>,
    accel: PyReadonlyArray1<f64>,
    period: f64,
    max_speed: f64,
) -> PyResult<Arr2<'py>> {
    let s = rows::<4>("states", &states)?;
    let (w, a) = (vec1(&omega), vec1(&accel));
    let out = py.detach(|| batch::target_steps(&s, &w, &a, period, max_speed))?;
    Ok(array2(py, out))
}

/// Eqs (5)–(7): D(v) as an (M, 2) array of (ω rad/s, a m/s²).
#[pyfunction]
#[pyo3(signature = (v, *, max_speed, max_accel, max_turn_rate))]
fn target_action_set<'py>(
    py: Python<'py>,
    v: f64,
    max_speed: f64,
    max_accel: f64,
    max_turn_rate: f64,
) -> Arr2<'py> {
    let p = target::GameTargetParams {
        max_speed,
        max_accel,
        max_turn_rate,
    };
    let pairs = p.action_set(v).into_iter().map(|(w, a)| [w, a]).collect();
    array2(py, pairs)
}

/// Section 3.3: the turn-rate standard deviation h(ν) (rad/s) at normalized speeds ν.
#[pyfunction]
fn turn_rate_std<'py>(
    py: Python<'py>,
    nu: PyReadonlyArray1<f64>,
    params: &Bound<'_, PyDict>,
) -> PyResult<Arr1<'py>> {
    let p = stochastic_target(params)?;
    Ok(array1(
        py,
        nu.as_array().iter().map(|&x| p.turn_rate_std(x)).collect(),
    ))
}

/// Section 3.3: one stochastic target transition per initial speed, from the seeded streams.
/// Returns a dict of (N,) arrays: dx, dy, dpsi, v_next, accel, turn_rate_raw, turn_rate.
#[pyfunction]
#[pyo3(signature = (speeds, params, *, period, seed, threads=None))]
fn sample_target<'py>(
    py: Python<'py>,
    speeds: PyReadonlyArray1<f64>,
    params: &Bound<'_, PyDict>,
    period: f64,
    seed: u64,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = stochastic_target(params)?;
    let v = vec1(&speeds);
    let out =
        py.detach(|| with_threads(threads, || batch::sample_targets(&v, &p, period, seed)))?;
    let d = PyDict::new(py);
    field_columns!(
        py,
        d,
        "",
        out,
        [dx, dy, dpsi, v_next, accel, turn_rate_raw, turn_rate]
    );
    Ok(d)
}

/// The roll-response library Φ(φ0, r) of the stochastic UAV model (Section 3.2 reconstruction).
#[pyclass(name = "RollLibrary", module = "uavtrack._core", frozen)]
pub(crate) struct PyRollLibrary {
    pub(crate) inner: RollLibrary,
}

#[pymethods]
impl PyRollLibrary {
    /// Generates the default library from the randomized second-order roll model.
    #[staticmethod]
    #[pyo3(signature = (commands, *, delta, period, natural_frequency, damping, dead_time,
                        noise_std, noise_tau, library_size, dt, seed))]
    #[allow(clippy::too_many_arguments)]
    fn generate(
        py: Python<'_>,
        commands: Vec<f64>,
        delta: f64,
        period: f64,
        natural_frequency: (f64, f64),
        damping: (f64, f64),
        dead_time: (f64, f64),
        noise_std: f64,
        noise_tau: f64,
        library_size: usize,
        dt: f64,
        seed: u64,
    ) -> PyResult<Self> {
        let model = RollModel {
            natural_frequency,
            damping,
            dead_time,
            noise_std,
            noise_tau,
            library_size,
            dt,
        };
        let inner = py.detach(|| RollLibrary::generate(&model, &commands, delta, period, seed))?;
        Ok(PyRollLibrary { inner })
    }

    /// Loads measured roll responses from a CSV file (columns trial, phi0_deg, r_deg, t_s,
    /// roll_deg), resampled every `dt` seconds over the hold.
    #[staticmethod]
    #[pyo3(signature = (path, commands, *, delta, period, dt))]
    fn from_csv(
        py: Python<'_>,
        path: std::path::PathBuf,
        commands: Vec<f64>,
        delta: f64,
        period: f64,
        dt: f64,
    ) -> PyResult<Self> {
        let inner = py.detach(|| RollLibrary::from_csv(&path, &commands, delta, period, dt))?;
        Ok(PyRollLibrary { inner })
    }

    /// The roll set C (rad).
    #[getter]
    fn commands(&self) -> Vec<f64> {
        self.inner.commands().to_vec()
    }

    /// Sampling step of the trajectories (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }

    /// Steps per trajectory (each has steps + 1 samples).
    #[getter]
    fn steps(&self) -> usize {
        self.inner.steps()
    }

    /// The trajectories of Φ(C[roll_index], C[command_index]) as an (L, steps + 1) array (rad).
    fn trajectories<'py>(
        &self,
        py: Python<'py>,
        roll_index: usize,
        command_index: usize,
    ) -> PyResult<Arr2<'py>> {
        let e = self.inner.entry(roll_index, command_index)?;
        let flat: Vec<f64> = e.iter().flatten().copied().collect();
        matrix(py, e.len(), self.inner.steps() + 1, flat)
    }

    /// `n` stochastic UAV transitions (Section 3.2) from roll C[roll_index] under command
    /// C[command_index], in the UAV's initial frame. Returns a dict of (n,) arrays: dx, dy, dpsi,
    /// roll_end, airspeed.
    #[pyo3(signature = (roll_index, command_index, n, *, airspeed_mean, airspeed_std, gravity,
                        seed, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        roll_index: usize,
        command_index: usize,
        n: usize,
        airspeed_mean: f64,
        airspeed_std: f64,
        gravity: f64,
        seed: u64,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let p = uav::StochasticUavParams {
            airspeed_mean,
            airspeed_std,
            gravity,
        };
        let lib = &self.inner;
        let out = py.detach(|| {
            with_threads(threads, || {
                batch::sample_uavs(lib, roll_index, command_index, n, &p, seed)
            })
        })??;
        let d = PyDict::new(py);
        field_columns!(py, d, "", out, [dx, dy, dpsi, roll_end, airspeed]);
        Ok(d)
    }
}

/// Eq. (19): grid multi-indices (N, 5) of ζ (N, 5), and which rows lay outside the grid.
#[pyfunction]
fn quantize<'py>(
    py: Python<'py>,
    zeta: PyReadonlyArray2<f64>,
    axes: Vec<AxisTuple>,
) -> PyResult<Quantized<'py>> {
    let z = rows::<5>("zeta", &zeta)?;
    let grid = grid_of(axes)?;
    let (idx, outside): (Vec<[i64; 5]>, Vec<bool>) = py.detach(|| {
        z.iter()
            .map(|row| {
                let (q, out) = grid.quantize_flagged(row);
                (q.map(|k| k as i64), out)
            })
            .unzip()
    });
    let n = idx.len();
    let flat: Vec<i64> = idx.into_iter().flatten().collect();
    Ok((matrix(py, n, 5, flat)?, outside.into_pyarray(py)))
}

/// Adds this module's functions and classes to `_core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(relative_state, m)?)?;
    m.add_function(wrap_pyfunction!(apparent_target, m)?)?;
    m.add_function(wrap_pyfunction!(line_of_sight, m)?)?;
    m.add_function(wrap_pyfunction!(cost_terms, m)?)?;
    m.add_function(wrap_pyfunction!(azimuth_penalty, m)?)?;
    m.add_function(wrap_pyfunction!(uav_step, m)?)?;
    m.add_function(wrap_pyfunction!(uav_action_set, m)?)?;
    m.add_function(wrap_pyfunction!(target_step, m)?)?;
    m.add_function(wrap_pyfunction!(target_action_set, m)?)?;
    m.add_function(wrap_pyfunction!(turn_rate_std, m)?)?;
    m.add_function(wrap_pyfunction!(sample_target, m)?)?;
    m.add_function(wrap_pyfunction!(quantize, m)?)?;
    m.add_class::<PyRollLibrary>()?;
    Ok(())
}
