//! PyO3 bindings: numpy in and out, core errors into Python exceptions, heavy work with the GIL
//! released. No logic lives here: each function checks array shapes, calls the core, and
//! converts the result.

use crate::grid::{Axis, Grid};
use crate::model::{batch, roll, target, uav};
use crate::model::{CostParams, RollLibrary, RollModel, StochasticTargetParams};
use crate::parallel::with_threads;
use crate::solve::matrix_game::{self, MAX_COLS, MAX_ROWS};
use crate::solve::{GameProblem, SimdPath, StochasticProblem};
use crate::Error;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

type Arr1<'py> = Bound<'py, PyArray1<f64>>;
type Arr2<'py> = Bound<'py, PyArray2<f64>>;
type StageResult<'py> = (
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<u8>>,
    Bound<'py, PyDict>,
);
type DecodedPy<'py> = (Bound<'py, PyArray1<u8>>, Bound<'py, PyArray2<f32>>);
type Quantized<'py> = (Bound<'py, PyArray2<i64>>, Bound<'py, PyArray1<bool>>);

fn to_py(e: Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Rows of an (N, K) float array as fixed-size arrays, or a ValueError naming the argument.
fn rows<const K: usize>(name: &str, a: &PyReadonlyArray2<f64>) -> PyResult<Vec<[f64; K]>> {
    let v = a.as_array();
    if v.ncols() != K {
        return Err(PyValueError::new_err(format!(
            "{name}: shape {:?}; expected (N, {K})",
            v.shape()
        )));
    }
    Ok(v.rows()
        .into_iter()
        .map(|r| std::array::from_fn(|k| r[k]))
        .collect())
}

fn vec1(a: &PyReadonlyArray1<f64>) -> Vec<f64> {
    a.as_array().iter().copied().collect()
}

fn array2<'py, const K: usize>(py: Python<'py>, rows: Vec<[f64; K]>) -> Arr2<'py> {
    let n = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    Array2::from_shape_vec((n, K), flat)
        .expect("rows have K columns")
        .into_pyarray(py)
}

fn array1<'py>(py: Python<'py>, v: Vec<f64>) -> Arr1<'py> {
    Array1::from_vec(v).into_pyarray(py)
}

/// Sets `dict[prefix + field]` to the 1-D float array of `field` over the records `rows`, for
/// each named field.
macro_rules! field_columns {
    ($py:expr, $dict:expr, $prefix:literal, $rows:expr, [$($field:ident),+ $(,)?]) => {
        $(
            $dict.set_item(
                concat!($prefix, stringify!($field)),
                array1($py, $rows.iter().map(|s| s.$field).collect()),
            )?;
        )+
    };
}

/// Eqs (9)–(10): ζ (N, 5) from UAV states (N, 4) [x, y, ψ_a, φ] and target states (N, 4)
/// [x, y, ψ_g, v].
#[pyfunction]
fn relative_state<'py>(
    py: Python<'py>,
    uav: PyReadonlyArray2<f64>,
    target: PyReadonlyArray2<f64>,
) -> PyResult<Arr2<'py>> {
    let (u, t) = (rows::<4>("uav", &uav)?, rows::<4>("target", &target)?);
    let out = py
        .detach(|| batch::relative_states(&u, &t))
        .map_err(to_py)?;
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
    let out = py
        .detach(|| batch::apparent_targets(&p, &s, [wind.0, wind.1]))
        .map_err(to_py)?;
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
    let out = py
        .detach(|| batch::uav_steps(&s, &c, &p, period))
        .map_err(to_py)?;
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
    let out = py
        .detach(|| batch::target_steps(&s, &w, &a, period, max_speed))
        .map_err(to_py)?;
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

/// Builds a parameter struct of `f64` fields from a dict whose keys are exactly the field names
/// (see [`dict_params`] for the errors).
macro_rules! params_from_dict {
    ($d:expr, $what:literal, $($ty:ident)::+ { $($field:ident),+ $(,)? }) => {{
        let [$($field),+] = dict_params($d, $what, [$(stringify!($field)),+])?;
        $($ty)::+ { $($field),+ }
    }};
}

fn stochastic_target(kw: &Bound<'_, PyDict>) -> PyResult<StochasticTargetParams> {
    Ok(params_from_dict!(
        kw,
        "target",
        StochasticTargetParams {
            accel_std,
            max_speed,
            sigma_bar,
            sigma_f,
            nu1,
            nu2,
            min_turn_radius
        }
    ))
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
    let out = py
        .detach(|| with_threads(threads, || batch::sample_targets(&v, &p, period, seed)))
        .map_err(to_py)?;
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
struct PyRollLibrary {
    inner: RollLibrary,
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
        let inner = py
            .detach(|| RollLibrary::generate(&model, &commands, delta, period, seed))
            .map_err(to_py)?;
        Ok(PyRollLibrary { inner })
    }

    /// Loads measured roll responses from a CSV file (columns trial, phi0_deg, r_deg, t_s,
    /// roll_deg), resampled every `dt` seconds over the hold.
    #[staticmethod]
    #[pyo3(signature = (path, commands, *, delta, period, dt))]
    fn from_csv(
        path: std::path::PathBuf,
        commands: Vec<f64>,
        delta: f64,
        period: f64,
        dt: f64,
    ) -> PyResult<Self> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(&path)
            .map_err(|e| PyOSError::new_err(format!("{label}: cannot read roll responses: {e}")))?;
        let series = roll::parse_roll_csv(&text, &label).map_err(to_py)?;
        let inner =
            RollLibrary::from_series(&commands, delta, period, dt, &series).map_err(|e| {
                to_py(Error::File {
                    path: label.clone(),
                    message: e.to_string(),
                })
            })?;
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
        let e = self.inner.entry(roll_index, command_index).map_err(to_py)?;
        let m = self.inner.steps() + 1;
        let flat: Vec<f64> = e.iter().flatten().copied().collect();
        Ok(Array2::from_shape_vec((e.len(), m), flat)
            .expect("library trajectories share one length")
            .into_pyarray(py))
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
        let out = py
            .detach(|| {
                with_threads(threads, || {
                    batch::sample_uavs(lib, roll_index, command_index, n, &p, seed)
                })
            })
            .map_err(to_py)?
            .map_err(to_py)?;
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
    axes: Vec<(f64, f64, usize, bool)>,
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
    Ok((
        Array2::from_shape_vec((n, 5), flat)
            .expect("five columns")
            .into_pyarray(py),
        Array1::from_vec(outside).into_pyarray(py),
    ))
}

/// The numbers `names` of the `what` parameters in `d`, in that order. A missing key, a key not
/// in `names` or a value that is not a real number is a ValueError naming the key and listing
/// the accepted ones.
fn dict_params<const N: usize>(
    d: &Bound<'_, PyDict>,
    what: &str,
    names: [&str; N],
) -> PyResult<[f64; N]> {
    let accepted = || names.join(", ");
    for key in d.keys() {
        let k: String = key.str()?.extract()?;
        if !names.contains(&k.as_str()) {
            return Err(PyValueError::new_err(format!(
                "unknown {what} parameter '{k}'; expected: {}",
                accepted()
            )));
        }
    }
    let mut out = [0.0; N];
    for (slot, k) in out.iter_mut().zip(names) {
        let v = d.get_item(k)?.ok_or_else(|| {
            PyValueError::new_err(format!(
                "missing {what} parameter '{k}'; expected: {}",
                accepted()
            ))
        })?;
        *slot = v.extract().map_err(|_| {
            let shown = v.repr().map(|r| r.to_string()).unwrap_or_default();
            PyValueError::new_err(format!(
                "{what} parameter '{k}' = {shown}: expected a real number"
            ))
        })?;
    }
    Ok(out)
}

fn grid_of(axes: Vec<(f64, f64, usize, bool)>) -> PyResult<Grid> {
    if axes.len() != 5 {
        return Err(PyValueError::new_err(format!(
            "axes: {} axes; expected 5 (zeta1..zeta5)",
            axes.len()
        )));
    }
    let names = ["zeta1", "zeta2", "zeta3", "zeta4", "zeta5"];
    let mut checked = Vec::with_capacity(5);
    for (name, &(start, step, count, periodic)) in names.iter().zip(&axes) {
        checked.push(Axis::new(name, start, step, count, periodic).map_err(to_py)?);
    }
    Ok(Grid {
        axes: checked.try_into().expect("five axes"),
    })
}

/// The stochastic value iteration of eqs (25)–(27), one stage per call (Python drives the loop).
#[pyclass(name = "StochasticSolver", module = "uavtrack._core", frozen)]
struct PyStochasticSolver {
    inner: StochasticProblem,
}

#[pymethods]
impl PyStochasticSolver {
    /// A solver for grid `axes` (five (start, step, count, periodic) tuples in SI units), the cost
    /// parameters `cost`, the stochastic UAV `uav` and target `target` parameters, and `library`.
    #[new]
    #[pyo3(signature = (axes, *, cost, uav, target, library, roll_step, period, samples, seed))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        axes: Vec<(f64, f64, usize, bool)>,
        cost: &Bound<'_, PyDict>,
        uav: &Bound<'_, PyDict>,
        target: &Bound<'_, PyDict>,
        library: &PyRollLibrary,
        roll_step: f64,
        period: f64,
        samples: usize,
        seed: u64,
    ) -> PyResult<Self> {
        let inner = StochasticProblem {
            grid: grid_of(axes)?,
            cost: cost_params(cost)?,
            uav: params_from_dict!(
                uav,
                "uav",
                uav::StochasticUavParams {
                    airspeed_mean,
                    airspeed_std,
                    gravity
                }
            ),
            target: stochastic_target(target)?,
            library: library.inner.clone(),
            roll_step,
            period,
            samples,
            seed,
        };
        inner.check().map_err(to_py)?;
        Ok(PyStochasticSolver { inner })
    }

    /// Number of states N_s.
    #[getter]
    fn n_states(&self) -> usize {
        self.inner.grid.len()
    }

    /// g at every grid point (f32, flat order with ζ1 fastest): V_K.
    fn costs<'py>(
        &self,
        py: Python<'py>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let p = &self.inner;
        let g = py
            .detach(|| with_threads(threads, || p.costs()))
            .map_err(to_py)?;
        Ok(Array1::from_vec(g).into_pyarray(py))
    }

    /// Command indices of U(C[roll_index]) in tie-breaking order.
    fn actions(&self, roll_index: usize) -> PyResult<Vec<usize>> {
        if roll_index >= self.inner.grid.axes[3].count {
            return Err(PyValueError::new_err(format!(
                "roll_index = {roll_index}: expected an index below {}",
                self.inner.grid.axes[3].count
            )));
        }
        Ok(self.inner.actions(roll_index))
    }

    /// One stage: (V_k f32, μ_k command indices u8, stats) from V_{k+1} and g.
    #[pyo3(signature = (stage, costs, v_next, *, simd="auto", threads=None))]
    fn stage<'py>(
        &self,
        py: Python<'py>,
        stage: usize,
        costs: PyReadonlyArray1<f32>,
        v_next: PyReadonlyArray1<f32>,
        simd: &str,
        threads: Option<usize>,
    ) -> PyResult<StageResult<'py>> {
        let path = SimdPath::from_name(simd).map_err(to_py)?;
        let (g, v) = (costs.as_slice()?, v_next.as_slice()?);
        let n = self.inner.grid.len();
        let mut v_out = vec![0.0f32; n];
        let mut mu = vec![0u8; n];
        let p = &self.inner;
        let stats = py
            .detach(|| {
                with_threads(threads, || {
                    p.solve_stage(stage, g, v, &mut v_out, &mut mu, path)
                })
            })
            .map_err(to_py)?
            .map_err(to_py)?;
        let d = PyDict::new(py);
        d.set_item("lookups", stats.lookups)?;
        d.set_item("items", stats.items)?;
        d.set_item("simd", path.name())?;
        Ok((
            Array1::from_vec(v_out).into_pyarray(py),
            Array1::from_vec(mu).into_pyarray(py),
            d,
        ))
    }

    /// The ordered samples of one item, exactly as the stage uses them. Returns a dict of
    /// (n,) arrays: `next_slice` (u32), `warp` ((n, 6) i32: a11, a12, b1, a21, a22, b2 in
    /// fixed point), and the raw transitions behind each warp: `uav_dx`, `uav_dy`, `uav_dpsi`,
    /// `uav_roll_end`, `target_dx`, `target_dy`, `target_dpsi`, `target_v_next`.
    fn item_samples<'py>(
        &self,
        py: Python<'py>,
        stage: usize,
        i3: usize,
        i4: usize,
        i5: usize,
        command: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let ax = &self.inner.grid.axes;
        if i3 >= ax[2].count || i4 >= ax[3].count || i5 >= ax[4].count {
            return Err(PyValueError::new_err(format!(
                "slice ({i3}, {i4}, {i5}): expected indices below ({}, {}, {})",
                ax[2].count, ax[3].count, ax[4].count
            )));
        }
        if !self.inner.actions(i4).contains(&command) {
            return Err(PyValueError::new_err(format!(
                "command = {command}: expected one of U = {:?}",
                self.inner.actions(i4)
            )));
        }
        let p = &self.inner;
        let (pools, samples) = py
            .detach(|| {
                p.pools(stage).map(|pools| {
                    let s = p.item_samples(&pools, stage, [i3, i4, i5], command);
                    (pools, s)
                })
            })
            .map_err(to_py)?;
        let n = self.inner.library.commands().len();
        let uav = &pools.uav[i4 * n + command];
        let tgt = &pools.target[i5];
        let d = PyDict::new(py);
        let next: Vec<u32> = samples.iter().map(|s| s.next_slice).collect();
        d.set_item("next_slice", Array1::from_vec(next).into_pyarray(py))?;
        let flat: Vec<i32> = samples
            .iter()
            .flat_map(|s| {
                let w = s.warp;
                [w.a11, w.a12, w.b1, w.a21, w.a22, w.b2]
            })
            .collect();
        let warps = Array2::from_shape_vec((samples.len(), 6), flat).expect("six columns");
        d.set_item("warp", warps.into_pyarray(py))?;
        let uavs: Vec<&uav::UavSample> = samples.iter().map(|s| &uav[s.uav as usize]).collect();
        let tgts: Vec<&target::TargetSample> =
            samples.iter().map(|s| &tgt[s.target as usize]).collect();
        field_columns!(py, d, "uav_", uavs, [dx, dy, dpsi, roll_end]);
        field_columns!(py, d, "target_", tgts, [dx, dy, dpsi, v_next]);
        Ok(d)
    }
}

/// The game value iteration of eqs (15)–(23), one stage per call (Python drives the loop).
#[pyclass(name = "GameSolver", module = "uavtrack._core", frozen)]
struct PyGameSolver {
    inner: GameProblem,
}

fn cost_params(cost: &Bound<'_, PyDict>) -> PyResult<CostParams> {
    Ok(params_from_dict!(
        cost,
        "cost",
        CostParams {
            azimuth_lo,
            azimuth_hi,
            lambda1,
            lambda2,
            lambda3,
            elevation_ref,
            altitude
        }
    ))
}

#[pymethods]
impl PyGameSolver {
    /// A solver for grid `axes` (five (start, step, count, periodic) tuples in SI units), the cost
    /// `cost`, the UAV `uav` (airspeed, gravity, roll_rate) and the target `target` (max_speed,
    /// max_accel, max_turn_rate).
    #[new]
    #[pyo3(signature = (axes, *, cost, uav, target, roll_step, period))]
    fn new(
        axes: Vec<(f64, f64, usize, bool)>,
        cost: &Bound<'_, PyDict>,
        uav: &Bound<'_, PyDict>,
        target: &Bound<'_, PyDict>,
        roll_step: f64,
        period: f64,
    ) -> PyResult<Self> {
        let inner = GameProblem {
            grid: grid_of(axes)?,
            cost: cost_params(cost)?,
            uav: params_from_dict!(
                uav,
                "uav",
                uav::UavParams {
                    airspeed,
                    gravity,
                    roll_rate
                }
            ),
            target: params_from_dict!(
                target,
                "target",
                target::GameTargetParams {
                    max_speed,
                    max_accel,
                    max_turn_rate
                }
            ),
            roll_step,
            period,
        };
        inner.check().map_err(to_py)?;
        Ok(PyGameSolver { inner })
    }

    /// g at every grid point (f32, flat order with ζ1 fastest): V_K.
    fn costs<'py>(
        &self,
        py: Python<'py>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let p = &self.inner;
        let g = py
            .detach(|| with_threads(threads, || p.costs()))
            .map_err(to_py)?;
        Ok(Array1::from_vec(g).into_pyarray(py))
    }

    /// One stage. Returns a dict: values (f32), uav_pure and target_pure (u8; 255 = mixed),
    /// mixed_states (u32), uav_mixed ((M, |C|) f32 over C), target_mixed ((M, 9) f32 over the
    /// slots of D(v)), max_gap (float).
    #[pyo3(signature = (costs, v_next, *, simd="auto", threads=None))]
    fn stage<'py>(
        &self,
        py: Python<'py>,
        costs: PyReadonlyArray1<f32>,
        v_next: PyReadonlyArray1<f32>,
        simd: &str,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let path = SimdPath::from_name(simd).map_err(to_py)?;
        let (g, v) = (costs.as_slice()?, v_next.as_slice()?);
        let p = &self.inner;
        let st = py
            .detach(|| with_threads(threads, || p.solve_stage(g, v, path)))
            .map_err(to_py)?
            .map_err(to_py)?;
        let nc = self.inner.grid.axes[3].count;
        let m = st.mixed_states.len();
        let d = PyDict::new(py);
        d.set_item("values", Array1::from_vec(st.values).into_pyarray(py))?;
        d.set_item("uav_pure", Array1::from_vec(st.uav_pure).into_pyarray(py))?;
        d.set_item(
            "target_pure",
            Array1::from_vec(st.target_pure).into_pyarray(py),
        )?;
        d.set_item(
            "mixed_states",
            Array1::from_vec(st.mixed_states).into_pyarray(py),
        )?;
        let um = Array2::from_shape_vec((m, nc), st.uav_mixed).expect("|C| per mixed state");
        d.set_item("uav_mixed", um.into_pyarray(py))?;
        let tm = Array2::from_shape_vec((m, MAX_COLS), st.target_mixed).expect("9 per state");
        d.set_item("target_mixed", tm.into_pyarray(py))?;
        d.set_item("max_gap", st.max_gap)?;
        d.set_item("simd", path.name())?;
        Ok(d)
    }
}

/// Solves zero-sum matrix games exactly (minimizer on rows): `games` is (B, m, n) with m ≤ 3,
/// n ≤ 9. Returns (value (B,), lower_value (B,), row (B, m), col (B, n), pure (B,)).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn matrix_games<'py>(
    py: Python<'py>,
    games: numpy::PyReadonlyArray3<f64>,
) -> PyResult<(
    Arr1<'py>,
    Arr1<'py>,
    Arr2<'py>,
    Arr2<'py>,
    Bound<'py, PyArray1<bool>>,
)> {
    let a = games.as_array();
    let (b, m, n) = a.dim();
    if !(1..=MAX_ROWS).contains(&m) || !(1..=MAX_COLS).contains(&n) {
        return Err(PyValueError::new_err(format!(
            "games: shape {:?}; expected (B, m, n) with 1 <= m <= {MAX_ROWS}, 1 <= n <= {MAX_COLS}",
            a.shape()
        )));
    }
    if a.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(
            "games: NaN or infinity; expected finite payoffs",
        ));
    }
    let flat: Vec<f64> = a.iter().copied().collect();
    let sols = py.detach(|| {
        crate::parallel::map_indices(b, |k| {
            matrix_game::solve(&flat[k * m * n..(k + 1) * m * n], m, n)
        })
    });
    let value = sols.iter().map(|s| s.value).collect();
    let lower = sols.iter().map(|s| s.lower_value).collect();
    let rows: Vec<f64> = sols.iter().flat_map(|s| s.row[..m].to_vec()).collect();
    let cols: Vec<f64> = sols.iter().flat_map(|s| s.col[..n].to_vec()).collect();
    let pure: Vec<bool> = sols.iter().map(|s| s.pure).collect();
    Ok((
        array1(py, value),
        array1(py, lower),
        Array2::from_shape_vec((b, m), rows)
            .expect("m per game")
            .into_pyarray(py),
        Array2::from_shape_vec((b, n), cols)
            .expect("n per game")
            .into_pyarray(py),
        Array1::from_vec(pure).into_pyarray(py),
    ))
}

fn policy_error(e: uavtrack_policy::Error) -> PyErr {
    PyValueError::new_err(format!("policy binary: {}", e.message()))
}

/// Encodes policy tables into the embedded binary format (embedded_export/FORMAT.md).
/// `stages` is a list of dicts: stage (int), actions (u8 (N,)), mixed_states (u32 (M,)),
/// mixed_probs (f32 (M, |C|)), values (f32 (N,) or None). Returns (bytes, size report dict).
#[pyfunction]
#[pyo3(signature = (axes, commands, stages, *, checkpoint_rows=None, length_k=None))]
fn encode_policy<'py>(
    py: Python<'py>,
    axes: Vec<(f64, f64, usize, bool)>,
    commands: Vec<f64>,
    stages: Vec<Bound<'py, PyDict>>,
    checkpoint_rows: Option<u32>,
    length_k: Option<u32>,
) -> PyResult<(Bound<'py, pyo3::types::PyBytes>, Bound<'py, PyDict>)> {
    let grid = grid_of(axes)?;
    struct Owned {
        stage: u32,
        actions: Vec<u8>,
        mixed_states: Vec<u32>,
        mixed_probs: Vec<f32>,
        values: Option<Vec<f32>>,
    }
    let mut owned = Vec::with_capacity(stages.len());
    for d in &stages {
        let item = |k: &str| -> PyResult<Bound<'py, PyAny>> {
            d.get_item(k)?
                .ok_or_else(|| PyValueError::new_err(format!("stages: missing key '{k}'")))
        };
        let actions: PyReadonlyArray1<u8> = item("actions")?.extract()?;
        let mixed: PyReadonlyArray1<u32> = item("mixed_states")?.extract()?;
        let probs: PyReadonlyArray2<f32> = item("mixed_probs")?.extract()?;
        let values = match d.get_item("values")? {
            Some(v) if !v.is_none() => {
                let a: PyReadonlyArray1<f32> = v.extract()?;
                Some(a.as_array().iter().copied().collect())
            }
            _ => None,
        };
        owned.push(Owned {
            stage: item("stage")?.extract()?,
            actions: actions.as_array().iter().copied().collect(),
            mixed_states: mixed.as_array().iter().copied().collect(),
            mixed_probs: probs.as_array().iter().copied().collect(),
            values,
        });
    }
    let (bytes, report) = py
        .detach(|| {
            let st: Vec<crate::export::ExportStage<'_>> = owned
                .iter()
                .map(|o| crate::export::ExportStage {
                    stage: o.stage,
                    actions: &o.actions,
                    mixed_states: &o.mixed_states,
                    mixed_probs: &o.mixed_probs,
                    values: o.values.as_deref(),
                })
                .collect();
            crate::export::encode_with_report(&crate::export::ExportInput {
                axes: grid.axes,
                commands: &commands,
                stages: &st,
                options: crate::export::ExportOptions {
                    checkpoint_rows,
                    length_k,
                },
            })
        })
        .map_err(to_py)?;
    let r = PyDict::new(py);
    r.set_item("bytes", report.bytes)?;
    r.set_item("n_states", report.n_states)?;
    r.set_item("n_stages", report.n_stages)?;
    r.set_item("bits_per_state", report.bits_per_state)?;
    r.set_item("ratio", report.ratio)?;
    r.set_item("checkpoint_rows", report.checkpoint_rows)?;
    r.set_item("length_k", report.length_k)?;
    Ok((pyo3::types::PyBytes::new(py, &bytes), r))
}

/// A policy binary opened (and validated: magic, version, sizes, checksum) with the no_std
/// reader crate `uavtrack-policy`, for lookups from Python.
#[pyclass(name = "PolicyBinary", module = "uavtrack._core", frozen)]
struct PyPolicyBinary {
    data: Vec<u8>,
}

impl PyPolicyBinary {
    fn file(&self) -> PyResult<uavtrack_policy::PolicyFile<'_>> {
        // Validated with the checksum in `new`; the bytes are immutable since.
        uavtrack_policy::PolicyFile::open_without_checksum(&self.data).map_err(policy_error)
    }
}

#[pymethods]
impl PyPolicyBinary {
    /// Opens and validates `data` (the file's bytes).
    #[new]
    fn new(data: Vec<u8>) -> PyResult<Self> {
        uavtrack_policy::PolicyFile::open(&data).map_err(policy_error)?;
        Ok(PyPolicyBinary { data })
    }

    /// Number of states per stage.
    #[getter]
    fn n_states(&self) -> PyResult<u32> {
        Ok(self.file()?.n_states())
    }

    /// The stored stage numbers, in file order (slot order).
    #[getter]
    fn stages(&self) -> PyResult<Vec<u32>> {
        let f = self.file()?;
        (0..f.n_stages())
            .map(|k| f.stage(k).map(|s| s.number).map_err(policy_error))
            .collect()
    }

    /// The roll set C (rad, as stored: f32).
    #[getter]
    fn commands(&self) -> PyResult<Vec<f32>> {
        let f = self.file()?;
        Ok((0..f.n_commands())
            .filter_map(|i| f.command_rad(i))
            .collect())
    }

    /// Whether the file holds mixed strategies (a game policy).
    #[getter]
    fn has_mixed(&self) -> PyResult<bool> {
        Ok(self.file()?.has_mixed())
    }

    /// Decodes the actions of flat states `flat` at stage slot `slot`: (command index (N,) u8,
    /// 255 where mixed; distributions (N, |C|) f32, one-hot where pure).
    #[pyo3(signature = (flat, slot=0))]
    fn lookup_flat<'py>(
        &self,
        py: Python<'py>,
        flat: PyReadonlyArray1<u32>,
        slot: usize,
    ) -> PyResult<DecodedPy<'py>> {
        let idx: Vec<u32> = flat.as_array().iter().copied().collect();
        let f = self.file()?;
        let out = py.detach(|| decode_actions(&f, slot, idx.iter().map(|&i| (i, None))));
        actions_to_py(py, out.map_err(policy_error)?, f.n_commands())
    }

    /// Quantizes ζ (N, 5) as the reader does (f32) and decodes the actions at stage slot `slot`.
    #[pyo3(signature = (zeta, slot=0))]
    fn lookup<'py>(
        &self,
        py: Python<'py>,
        zeta: PyReadonlyArray2<f64>,
        slot: usize,
    ) -> PyResult<DecodedPy<'py>> {
        let z = rows::<5>("zeta", &zeta)?;
        let f = self.file()?;
        let out = py
            .detach(|| decode_actions(&f, slot, z.iter().map(|r| (0, Some(r.map(|x| x as f32))))));
        actions_to_py(py, out.map_err(policy_error)?, f.n_commands())
    }

    /// The decoded values V_k at flat states (NaN where the stage stores none).
    #[pyo3(signature = (flat, slot=0))]
    fn values<'py>(
        &self,
        py: Python<'py>,
        flat: PyReadonlyArray1<u32>,
        slot: usize,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let f = self.file()?;
        let out: Result<Vec<f32>, _> = flat
            .as_array()
            .iter()
            .map(|&i| f.value(slot, i).map(|v| v.unwrap_or(f32::NAN)))
            .collect();
        Ok(Array1::from_vec(out.map_err(policy_error)?).into_pyarray(py))
    }
}

type Decoded = Vec<(u8, [f32; 15])>;

fn decode_actions(
    f: &uavtrack_policy::PolicyFile<'_>,
    slot: usize,
    items: impl Iterator<Item = (u32, Option<[f32; 5]>)>,
) -> Result<Decoded, uavtrack_policy::Error> {
    items
        .map(|(flat, zeta)| {
            let a = match zeta {
                Some(z) => f.lookup(slot, z)?,
                None => f.lookup_flat(slot, flat)?,
            };
            let mut probs = [0.0f32; 15];
            Ok(match a {
                uavtrack_policy::Action::Command(c) => {
                    if let Some(p) = probs.get_mut(c as usize) {
                        *p = 1.0;
                    }
                    (c, probs)
                }
                uavtrack_policy::Action::Mixed(d) => {
                    for (i, p) in probs.iter_mut().enumerate().take(d.len()) {
                        *p = d.probability(i).unwrap_or(0.0);
                    }
                    (u8::MAX, probs)
                }
            })
        })
        .collect()
}

fn actions_to_py<'py>(py: Python<'py>, out: Decoded, nc: usize) -> PyResult<DecodedPy<'py>> {
    let n = out.len();
    let cmds: Vec<u8> = out.iter().map(|o| o.0).collect();
    let probs: Vec<f32> = out.iter().flat_map(|o| o.1[..nc].to_vec()).collect();
    Ok((
        Array1::from_vec(cmds).into_pyarray(py),
        Array2::from_shape_vec((n, nc), probs)
            .expect("|C| per state")
            .into_pyarray(py),
    ))
}

/// Names of the kernel paths this CPU supports, best first.
#[pyfunction]
fn simd_paths() -> Vec<&'static str> {
    SimdPath::available_names()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", crate::VERSION)?;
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
    m.add_class::<PyStochasticSolver>()?;
    m.add_function(wrap_pyfunction!(simd_paths, m)?)?;
    m.add_class::<PyGameSolver>()?;
    m.add_function(wrap_pyfunction!(matrix_games, m)?)?;
    m.add_function(wrap_pyfunction!(encode_policy, m)?)?;
    m.add_class::<PyPolicyBinary>()?;
    m.add("SAMPLE_BLOCK", crate::solve::stochastic::SAMPLE_BLOCK)?;
    m.add("WARP_FRAC_BITS", crate::solve::kernel::FRAC_BITS)?;
    Ok(())
}
