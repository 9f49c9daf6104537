//! Bindings of the solvers (`crate::solve`): one backward stage per call (Python drives the
//! loop), the item samples of the stochastic solve, and batches of matrix games.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{
    array1, cost_params, field_columns, grid_of, matrix, params_from_dict, stochastic_target, Arr1,
    Arr2, AxisTuple,
};
use super::model::PyRollLibrary;
use crate::model::{target, uav, Wind};
use crate::parallel::with_threads;
use crate::solve::kernel::Successor;
use crate::solve::matrix_game::{self, MAX_COLS};
use crate::solve::{GameProblem, Sampling, SimdPath, StageOutput, StageSolver, StochasticProblem};

/// The rest of a game stage's equilibrium (`StageResult.tables`; M mixed states).
#[pyclass(name = "StageTables", module = "uavtrack._core", frozen)]
struct PyStageTables {
    /// (N,) u8: the target's slot in D(v) where its strategy is pure, MIXED where mixed.
    #[pyo3(get)]
    target_pure: Py<PyArray1<u8>>,
    /// (M,) u32: increasing flat indices of the mixed states.
    #[pyo3(get)]
    mixed_states: Py<PyArray1<u32>>,
    /// (M, |C|) f32: γ over C at each mixed state.
    #[pyo3(get)]
    uav_mixed: Py<PyArray2<f32>>,
    /// (M, MAX_TARGET_ACTIONS) f32: κ over the slots of D(v) at each mixed state.
    #[pyo3(get)]
    target_mixed: Py<PyArray2<f32>>,
}

/// One solved stage k, as both solvers' `stage` return it (`crate::solve::StageOutput`).
#[pyclass(name = "StageResult", module = "uavtrack._core", frozen)]
struct PyStageResult {
    /// (N,) f32: V_k.
    #[pyo3(get)]
    values: Py<PyArray1<f32>>,
    /// (N,) u8: the UAV's command index, MIXED where γ* is mixed.
    #[pyo3(get)]
    actions: Py<PyArray1<u8>>,
    /// The kernel path that ran.
    #[pyo3(get)]
    simd: String,
    /// μ*: state-samples looked up; γ*: 0.
    #[pyo3(get)]
    lookups: u64,
    /// μ*: (slice, command) items; γ*: states solved.
    #[pyo3(get)]
    items: u64,
    /// γ*: the largest value gap of the mixed games; μ*: 0.
    #[pyo3(get)]
    max_gap: f64,
    /// γ*: the rest of the equilibrium; μ*: None.
    #[pyo3(get)]
    tables: Option<Py<PyStageTables>>,
}

impl PyStageResult {
    fn new(py: Python<'_>, out: StageOutput) -> PyResult<Self> {
        let tables = match out.tables {
            None => None,
            Some(t) => {
                let m = t.mixed_states.len();
                let tables = PyStageTables {
                    target_pure: t.target_pure.into_pyarray(py).unbind(),
                    mixed_states: t.mixed_states.into_pyarray(py).unbind(),
                    uav_mixed: matrix(py, m, t.n_commands, t.uav_mixed)?.unbind(),
                    target_mixed: matrix(py, m, MAX_COLS, t.target_mixed)?.unbind(),
                };
                Some(Py::new(py, tables)?)
            }
        };
        Ok(PyStageResult {
            values: out.values.into_pyarray(py).unbind(),
            actions: out.actions.into_pyarray(py).unbind(),
            simd: out.simd.name().to_string(),
            lookups: out.lookups,
            items: out.items,
            max_gap: out.max_gap,
            tables,
        })
    }
}

/// `costs` of either solver: g at every grid point, with the GIL released.
fn solver_costs<'py, S: StageSolver>(
    py: Python<'py>,
    solver: &S,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray1<f32>>> {
    let g = py.detach(|| with_threads(threads, || solver.costs()))??;
    Ok(g.into_pyarray(py))
}

/// `stage` of either solver, with the GIL released.
fn solver_stage<S: StageSolver>(
    py: Python<'_>,
    solver: &S,
    stage: usize,
    costs: PyReadonlyArray1<f32>,
    v_next: PyReadonlyArray1<f32>,
    simd: &str,
    threads: Option<usize>,
) -> PyResult<PyStageResult> {
    let path = SimdPath::from_name(simd)?;
    let (g, v) = (costs.as_slice()?, v_next.as_slice()?);
    let out = py.detach(|| with_threads(threads, || solver.stage(stage, g, v, path)))??;
    PyStageResult::new(py, out)
}

/// The stochastic value iteration of eqs (25)–(27), one stage per call (Python drives the loop).
#[pyclass(name = "StochasticSolver", module = "uavtrack._core", frozen)]
struct PyStochasticSolver {
    inner: StochasticProblem,
}

#[pymethods]
impl PyStochasticSolver {
    /// A solver for grid `axes` (five (start, step, count, periodic) tuples in SI units), the cost
    /// parameters `cost`, the stochastic UAV `uav` and target `target` parameters, and `library`;
    /// `wind` = (W m/s, points of the wind-direction axis ζ6), (0, 1) without wind.
    #[new]
    #[pyo3(signature = (axes, *, cost, uav, target, library, roll_step, period, samples, seed, sampling = "mc", successor = "nearest", wind = (0.0, 1)))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        axes: Vec<AxisTuple>,
        cost: &Bound<'_, PyDict>,
        uav: &Bound<'_, PyDict>,
        target: &Bound<'_, PyDict>,
        library: &PyRollLibrary,
        roll_step: f64,
        period: f64,
        samples: usize,
        seed: u64,
        sampling: &str,
        successor: &str,
        wind: (f64, usize),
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
            sampling: Sampling::parse(sampling)?,
            successor: Successor::parse(successor)?,
            seed,
            wind: Wind::new(wind.0, wind.1)?,
        };
        inner.check()?;
        Ok(PyStochasticSolver { inner })
    }

    /// Number of states N_s (with the wind-direction axis ζ6, if any).
    #[getter]
    fn n_states(&self) -> usize {
        self.inner.n_states()
    }

    /// g at every grid point (f32, flat order with ζ1 fastest): V_K.
    fn costs<'py>(
        &self,
        py: Python<'py>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        solver_costs(py, &self.inner, threads)
    }

    /// Command indices of U(C[roll_index]) in tie-breaking order.
    fn actions(&self, roll_index: usize) -> PyResult<Vec<usize>> {
        Ok(self.inner.checked_actions(roll_index)?)
    }

    /// One stage k (`stage`) of eq. (27) from V_{k+1} (`v_next`) and g (`costs`), as a
    /// `StageResult` (values V_k, actions μ_k, simd, lookups, items; max_gap 0, tables None).
    #[pyo3(signature = (stage, costs, v_next, *, simd="auto", threads=None))]
    fn stage(
        &self,
        py: Python<'_>,
        stage: usize,
        costs: PyReadonlyArray1<f32>,
        v_next: PyReadonlyArray1<f32>,
        simd: &str,
        threads: Option<usize>,
    ) -> PyResult<PyStageResult> {
        solver_stage(py, &self.inner, stage, costs, v_next, simd, threads)
    }

    /// The ordered samples of one item (slice (i3, i4, i5) at wind direction i6), exactly as the
    /// stage uses them. Returns a dict of
    /// (n,) arrays: `next_slice` (u32; for a trilinear successor the slice of the heading point
    /// at or below ζ3'), `next_hi` (u32: the next heading's slice, trilinear; else
    /// `next_slice`), `f3` (f32: ζ3''s fraction of a heading step, trilinear; else 0),
    /// `warp` ((n, 6) i32: a11, a12, b1, a21, a22, b2 in
    /// fixed point), and the raw transitions behind each warp: `uav_dx`, `uav_dy`, `uav_dpsi`,
    /// `uav_roll_end`, `target_dx`, `target_dy`, `target_dpsi`, `target_v_next`.
    #[pyo3(signature = (stage, i3, i4, i5, command, i6 = 0))]
    #[allow(clippy::too_many_arguments)]
    fn item_samples<'py>(
        &self,
        py: Python<'py>,
        stage: usize,
        i3: usize,
        i4: usize,
        i5: usize,
        command: usize,
        i6: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.inner;
        let item = py.detach(|| p.item_detail(stage, [i3, i4, i5, i6], command))?;
        let d = PyDict::new(py);
        let next: Vec<u32> = item.samples.iter().map(|s| s.next_slice).collect();
        d.set_item("next_slice", next.into_pyarray(py))?;
        let hi: Vec<u32> = item.samples.iter().map(|s| s.next_hi).collect();
        d.set_item("next_hi", hi.into_pyarray(py))?;
        let f3: Vec<f32> = item.samples.iter().map(|s| s.f3).collect();
        d.set_item("f3", f3.into_pyarray(py))?;
        let warps: Vec<i32> = item
            .samples
            .iter()
            .flat_map(|s| {
                let w = s.warp;
                [w.a11, w.a12, w.b1, w.a21, w.a22, w.b2]
            })
            .collect();
        d.set_item("warp", matrix(py, item.samples.len(), 6, warps)?)?;
        field_columns!(py, d, "uav_", item.uav, [dx, dy, dpsi, roll_end]);
        field_columns!(py, d, "target_", item.target, [dx, dy, dpsi, v_next]);
        Ok(d)
    }
}

/// The game value iteration of eqs (15)–(23), one stage per call (Python drives the loop).
#[pyclass(name = "GameSolver", module = "uavtrack._core", frozen)]
struct PyGameSolver {
    inner: GameProblem,
}

#[pymethods]
impl PyGameSolver {
    /// A solver for grid `axes` (five (start, step, count, periodic) tuples in SI units), the cost
    /// `cost`, the UAV `uav` (airspeed, gravity, roll_rate) and the target `target` (max_speed,
    /// max_accel, max_turn_rate).
    #[new]
    #[pyo3(signature = (axes, *, cost, uav, target, roll_step, period))]
    fn new(
        axes: Vec<AxisTuple>,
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
        inner.check()?;
        Ok(PyGameSolver { inner })
    }

    /// g at every grid point (f32, flat order with ζ1 fastest): V_K.
    fn costs<'py>(
        &self,
        py: Python<'py>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        solver_costs(py, &self.inner, threads)
    }

    /// One stage of eq. (16) from V_{k+1} (`v_next`) and g (`costs`), as a `StageResult`:
    /// values V_k, actions (the UAV's command index, MIXED where mixed), simd, lookups (0),
    /// items (states solved), max_gap (the largest value gap of the mixed games) and tables.
    /// `stage` is accepted for the signature both solvers share; the game stage is
    /// deterministic and does not depend on it.
    #[pyo3(signature = (stage, costs, v_next, *, simd="auto", threads=None))]
    fn stage(
        &self,
        py: Python<'_>,
        stage: usize,
        costs: PyReadonlyArray1<f32>,
        v_next: PyReadonlyArray1<f32>,
        simd: &str,
        threads: Option<usize>,
    ) -> PyResult<PyStageResult> {
        solver_stage(py, &self.inner, stage, costs, v_next, simd, threads)
    }
}

/// Solves zero-sum matrix games exactly (minimizer on rows): `games` is (B, m, n) with m ≤ 3,
/// n ≤ 9. Returns (value (B,), lower_value (B,), row (B, m), col (B, n), pure (B,)).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn matrix_games<'py>(
    py: Python<'py>,
    games: PyReadonlyArray3<f64>,
) -> PyResult<(
    Arr1<'py>,
    Arr1<'py>,
    Arr2<'py>,
    Arr2<'py>,
    Bound<'py, PyArray1<bool>>,
)> {
    let a = games.as_array();
    let (b, m, n) = a.dim();
    let flat: Vec<f64> = a.iter().copied().collect();
    let out = py.detach(|| matrix_game::solve_batch(&flat, [b, m, n]))?;
    Ok((
        array1(py, out.value),
        array1(py, out.lower_value),
        matrix(py, b, m, out.row)?,
        matrix(py, b, n, out.col)?,
        out.pure.into_pyarray(py),
    ))
}

/// Names of the kernel paths this CPU supports, best first.
#[pyfunction]
fn simd_paths() -> Vec<&'static str> {
    SimdPath::available_names()
}

/// Adds this module's functions, classes and constants to `_core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyStochasticSolver>()?;
    m.add_class::<PyGameSolver>()?;
    m.add_class::<PyStageResult>()?;
    m.add_class::<PyStageTables>()?;
    m.add_function(wrap_pyfunction!(matrix_games, m)?)?;
    m.add_function(wrap_pyfunction!(simd_paths, m)?)?;
    m.add("SAMPLE_BLOCK", crate::solve::stochastic::SAMPLE_BLOCK)?;
    m.add("WARP_FRAC_BITS", crate::solve::kernel::FRAC_BITS)?;
    m.add("MIXED", crate::solve::MIXED)?;
    // |D(v)| ≤ 9: the columns of a game, the row length of `target_mixed`.
    m.add("MAX_TARGET_ACTIONS", MAX_COLS)?;
    m.add(
        "SIMD_PATHS",
        pyo3::types::PyTuple::new(m.py(), SimdPath::NAMES)?,
    )?;
    m.add(
        "SUCCESSORS",
        pyo3::types::PyTuple::new(m.py(), Successor::NAMES)?,
    )?;
    m.add(
        "SAMPLINGS",
        pyo3::types::PyTuple::new(m.py(), Sampling::NAMES)?,
    )?;
    Ok(())
}
