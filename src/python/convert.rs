//! Conversions between Python values and the core's types: numpy arrays in and out, parameter
//! dicts into parameter structs, axis tuples into the grid.

use numpy::ndarray::{Array1, Array2};
use numpy::{Element, IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::error::value_error;
use crate::grid::{Axis, Grid};
use crate::model::{CostParams, StochasticTargetParams};
use crate::Error;

pub(crate) type Arr1<'py> = Bound<'py, PyArray1<f64>>;
pub(crate) type Arr2<'py> = Bound<'py, PyArray2<f64>>;

/// A grid axis as Python passes it: (start, step, count, periodic), SI units.
pub(crate) type AxisTuple = (f64, f64, usize, bool);

/// Rows of an (N, K) float array as fixed-size arrays, or a ValueError naming the argument.
pub(crate) fn rows<const K: usize>(
    name: &str,
    a: &PyReadonlyArray2<f64>,
) -> PyResult<Vec<[f64; K]>> {
    let v = a.as_array();
    if v.ncols() != K {
        return Err(Error::ArrayShape {
            name: name.to_string(),
            shape: v.shape().to_vec(),
            expected: format!("(N, {K})"),
        }
        .into());
    }
    Ok(v.rows()
        .into_iter()
        .map(|r| std::array::from_fn(|k| r[k]))
        .collect())
}

/// A 1-D float array's entries.
pub(crate) fn vec1(a: &numpy::PyReadonlyArray1<f64>) -> Vec<f64> {
    a.as_array().iter().copied().collect()
}

/// An (N, K) float array of rows.
pub(crate) fn array2<'py, const K: usize>(py: Python<'py>, rows: Vec<[f64; K]>) -> Arr2<'py> {
    let n = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    Array2::from_shape_vec((n, K), flat)
        .expect("rows have K columns")
        .into_pyarray(py)
}

/// A 1-D float array.
pub(crate) fn array1<'py>(py: Python<'py>, v: Vec<f64>) -> Arr1<'py> {
    Array1::from_vec(v).into_pyarray(py)
}

/// A (rows, cols) array of the row-major entries `data` (rows · cols of them).
pub(crate) fn matrix<'py, T: Element>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    data: Vec<T>,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let len = data.len();
    Array2::from_shape_vec((rows, cols), data)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| value_error(format!("{len} entries for a ({rows}, {cols}) array: {e}")))
}

/// Sets `dict[prefix + field]` to the 1-D float array of `field` over the records `rows`, for
/// each named field.
macro_rules! field_columns {
    ($py:expr, $dict:expr, $prefix:literal, $rows:expr, [$($field:ident),+ $(,)?]) => {
        $(
            $dict.set_item(
                concat!($prefix, stringify!($field)),
                $crate::python::convert::array1($py, $rows.iter().map(|s| s.$field).collect()),
            )?;
        )+
    };
}
pub(crate) use field_columns;

/// Builds a parameter struct of `f64` fields from a dict whose keys are exactly the field names
/// (see [`dict_params`] for the errors).
macro_rules! params_from_dict {
    ($d:expr, $what:literal, $($ty:ident)::+ { $($field:ident),+ $(,)? }) => {{
        let [$($field),+] =
            $crate::python::convert::dict_params($d, $what, [$(stringify!($field)),+])?;
        $($ty)::+ { $($field),+ }
    }};
}
pub(crate) use params_from_dict;

/// The numbers `names` of the `what` parameters in `d`, in that order. A missing key, a key not
/// in `names` or a value that is not a real number is a ValueError naming the key and listing
/// the accepted ones.
pub(crate) fn dict_params<const N: usize>(
    d: &Bound<'_, PyDict>,
    what: &str,
    names: [&str; N],
) -> PyResult<[f64; N]> {
    let accepted = || names.join(", ");
    for key in d.keys() {
        let k: String = key.str()?.extract()?;
        if !names.contains(&k.as_str()) {
            return Err(value_error(format!(
                "unknown {what} parameter '{k}'; expected: {}",
                accepted()
            )));
        }
    }
    let mut out = [0.0; N];
    for (slot, k) in out.iter_mut().zip(names) {
        let v = d.get_item(k)?.ok_or_else(|| {
            value_error(format!(
                "missing {what} parameter '{k}'; expected: {}",
                accepted()
            ))
        })?;
        *slot = v.extract().map_err(|_| {
            let shown = v.repr().map(|r| r.to_string()).unwrap_or_default();
            value_error(format!(
                "{what} parameter '{k}' = {shown}: expected a real number"
            ))
        })?;
    }
    Ok(out)
}

/// The grid Z of five (start, step, count, periodic) axes.
pub(crate) fn grid_of(axes: Vec<AxisTuple>) -> PyResult<Grid> {
    if axes.len() != 5 {
        return Err(value_error(format!(
            "axes: {} axes; expected 5 (zeta1..zeta5)",
            axes.len()
        )));
    }
    let names = ["zeta1", "zeta2", "zeta3", "zeta4", "zeta5"];
    let mut checked = Vec::with_capacity(5);
    for (name, &(start, step, count, periodic)) in names.iter().zip(&axes) {
        checked.push(Axis::new(name, start, step, count, periodic)?);
    }
    Ok(Grid {
        axes: checked.try_into().expect("five axes"),
    })
}

/// The cost parameters of eqs (11)–(12).
pub(crate) fn cost_params(cost: &Bound<'_, PyDict>) -> PyResult<CostParams> {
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

/// The stochastic target's parameters (Section 3.3).
pub(crate) fn stochastic_target(kw: &Bound<'_, PyDict>) -> PyResult<StochasticTargetParams> {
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
