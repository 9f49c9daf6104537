//! Bindings of the compiled frame step (`crate::vision`): `VisionObserver`, the state of the
//! `[sensor] engine = "rust"` camera observer of `uavtrack.sim.vision.CameraObserver`. The
//! arrays are converted here (numpy in, numpy out); the shapes are checked by the core.

use std::borrow::Cow;

use numpy::ndarray::{Array2, Array3};
use numpy::{
    Element, IntoPyArray, PyReadonlyArray, PyReadonlyArray2, PyReadonlyArray3, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{array2, params_from_dict, Arr2};
use super::error::value_error;
use crate::vision::{Chunk, FrameErrorArrays, FrameErrors, Observer, Shaped, VisionParams};
use crate::Error;

/// A numpy array of any shape as the core's shaped array (its entries in row-major order).
fn shaped<T: Element + Copy>(a: &PyReadonlyArrayDyn<'_, T>) -> Shaped<T> {
    Shaped {
        shape: a.shape().to_vec(),
        data: a.as_array().iter().copied().collect(),
    }
}

/// The row-major entries of an array: borrowed where it is C-contiguous, else copied.
fn flat<'a, D: numpy::ndarray::Dimension>(a: &'a PyReadonlyArray<'_, f64, D>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// The (N, m) of an (N, m, `last`) array, or an error naming it.
fn dims3(name: &str, shape: &[usize], last: usize) -> PyResult<(usize, usize)> {
    match *shape {
        [n, m, k] if k == last => Ok((n, m)),
        _ => Err(Error::ArrayShape {
            name: name.to_string(),
            shape: shape.to_vec(),
            expected: format!("(N, m, {last})"),
        }
        .into()),
    }
}

/// The camera and the tracker of N runs with their whole state kept across frames
/// (`crate::vision::Observer`).
#[pyclass(name = "VisionObserver", module = "uavtrack._core")]
struct PyVisionObserver {
    inner: Observer,
}

#[pymethods]
impl PyVisionObserver {
    /// The observer of the N runs of the pre-drawn errors, recording `n` samples.
    #[new]
    #[pyo3(signature = (params, n, cue_xy, cue_velocity, heading, *, detect, pixel, turn,
                        gimbal, position, false_count, false_pixel))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params: &Bound<'_, PyDict>,
        n: usize,
        cue_xy: PyReadonlyArray2<'_, f64>,
        cue_velocity: PyReadonlyArray2<'_, f64>,
        heading: numpy::PyReadonlyArray1<'_, f64>,
        detect: PyReadonlyArrayDyn<'_, f64>,
        pixel: PyReadonlyArrayDyn<'_, f64>,
        turn: PyReadonlyArrayDyn<'_, f64>,
        gimbal: PyReadonlyArrayDyn<'_, f64>,
        position: PyReadonlyArrayDyn<'_, f64>,
        false_count: PyReadonlyArrayDyn<'_, i64>,
        false_pixel: PyReadonlyArrayDyn<'_, f64>,
    ) -> PyResult<Self> {
        let p = params_from_dict!(
            params,
            "vision",
            VisionParams {
                half_width,
                half_height,
                fx,
                fy,
                pan_lo,
                pan_hi,
                tilt_lo,
                tilt_hi,
                slew_pan,
                slew_tilt,
                area,
                att_var,
                gim_var,
                pix_var,
                xy_var,
                h_var,
                min_down,
                pd_max,
                pd_half_px,
                pd_width_px,
                accel_psd,
                gate_threshold,
                confirm_hits,
                confirm_window,
                coast_s,
                max_trace,
                init_speed_var,
                cue_sd,
                cue_speed_sd,
                search_speed,
                search_radius,
                omega,
                frame_period,
                log_dt,
                every,
                latency_frames,
                altitude
            }
        );
        let errors = FrameErrors::new(FrameErrorArrays {
            detect: shaped(&detect),
            pixel: shaped(&pixel),
            turn: shaped(&turn),
            gimbal: shaped(&gimbal),
            position: shaped(&position),
            false_count: shaped(&false_count),
            false_pixel: shaped(&false_pixel),
        })?;
        let xy = super::convert::rows::<2>("cue_xy", &cue_xy)?;
        let vel = super::convert::rows::<2>("cue_velocity", &cue_velocity)?;
        let h = super::convert::vec1(&heading);
        Ok(PyVisionObserver {
            inner: Observer::new(p, errors, n, &xy, &vel, &h)?,
        })
    }

    /// Runs N.
    #[getter]
    fn runs(&self) -> usize {
        self.inner.runs()
    }

    /// The samples `i0`, `i0` + 1, … of one recorded chunk: `uav` (N, m, 4), the truth model's
    /// `attitude` (N, m, 3) and `altitude` (N, m) where it records them (both or neither), and
    /// the true targets `track` (N, n, 4) filled at least that far.
    #[pyo3(signature = (i0, uav, attitude, altitude, track))]
    fn frames(
        &mut self,
        py: Python<'_>,
        i0: usize,
        uav: PyReadonlyArray3<'_, f64>,
        attitude: Option<PyReadonlyArray3<'_, f64>>,
        altitude: Option<PyReadonlyArray2<'_, f64>>,
        track: PyReadonlyArray3<'_, f64>,
    ) -> PyResult<()> {
        let (_, m) = dims3("uav", uav.shape(), 4)?;
        let (_, track_len) = dims3("track", track.shape(), 4)?;
        let (u, tr) = (flat(&uav), flat(&track));
        let att = match (&attitude, &altitude) {
            (Some(a), Some(h)) => {
                dims3("attitude", a.shape(), 3)?;
                Some((flat(a), flat(h)))
            }
            (None, None) => None,
            _ => {
                return Err(value_error(
                    "attitude and altitude: give both (a truth model's recorded attitude) or \
                     neither"
                        .to_string(),
                ))
            }
        };
        let chunk = Chunk {
            i0,
            m,
            uav: &u,
            attitude: att.as_ref().map(|(a, h)| (&a[..], &h[..])),
            track: &tr,
            track_len,
        };
        let inner = &mut self.inner;
        py.detach(|| inner.frames(&chunk))?;
        Ok(())
    }

    /// The target states (N, 4) the controller sees at sample `i`.
    fn estimate<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Arr2<'py>> {
        Ok(array2(py, self.inner.estimate(i)?))
    }

    /// What was recorded at every sample: the dict of `CameraObserver.record` (copies).
    fn record<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = self.inner.records();
        let (nr, n) = (self.inner.runs(), r.n);
        let shape_err = |e: numpy::ndarray::ShapeError| value_error(format!("records: {e}"));
        let d = PyDict::new(py);
        d.set_item(
            "estimate",
            Array3::from_shape_vec((nr, n, 4), r.estimate.clone())
                .map_err(shape_err)?
                .into_pyarray(py),
        )?;
        macro_rules! plane {
            ($key:literal, $field:ident) => {
                d.set_item(
                    $key,
                    Array2::from_shape_vec((nr, n), r.$field.clone())
                        .map_err(shape_err)?
                        .into_pyarray(py),
                )?;
            };
        }
        plane!("estimate_sd", sd);
        plane!("nees", nees);
        plane!("track_status", status);
        plane!("detections", detections);
        plane!("false_detections", false_detections);
        plane!("pan", pan);
        plane!("tilt", tilt);
        plane!("in_fov", in_image);
        Ok(d)
    }
}

/// Registers the frame step's class.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyVisionObserver>()
}
