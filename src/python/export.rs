//! Bindings of the compact policy binary (`crate::export`, over the `uavtrack-policy` crate):
//! encoding solved tables, and lookups in an opened binary.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use uavtrack_policy::encode::EncodeOptions;

use super::convert::{grid_of, matrix, rows, AxisTuple};
use super::error::value_error;
use crate::export::{self, Decoded, EncodeStage};

type DecodedPy<'py> = (Bound<'py, PyArray1<u8>>, Bound<'py, PyArray2<f32>>);
/// (member (N,) u32, direction (N,) u32) of a wind library's choice.
type PicksPy<'py> = (Bound<'py, PyArray1<u32>>, Bound<'py, PyArray1<u32>>);

/// Decoded actions as (command index (N,) u8, MIXED where mixed; distributions (N, |C|) f32).
fn decoded_to_py(py: Python<'_>, d: Decoded) -> PyResult<DecodedPy<'_>> {
    let n = d.actions.len();
    Ok((
        d.actions.into_pyarray(py),
        matrix(py, n, d.n_commands, d.probabilities)?,
    ))
}

/// One stage's tables, owned (the encoder borrows them).
struct OwnedStage {
    stage: u32,
    actions: Vec<u8>,
    mixed_states: Vec<u32>,
    mixed_probs: Vec<f32>,
    values: Option<Vec<f32>>,
}

impl OwnedStage {
    fn from_dict<'py>(d: &Bound<'py, PyDict>) -> PyResult<Self> {
        let item = |k: &str| -> PyResult<Bound<'py, PyAny>> {
            d.get_item(k)?
                .ok_or_else(|| value_error(format!("stages: missing key '{k}'")))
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
        Ok(OwnedStage {
            stage: item("stage")?.extract()?,
            actions: actions.as_array().iter().copied().collect(),
            mixed_states: mixed.as_array().iter().copied().collect(),
            mixed_probs: probs.as_array().iter().copied().collect(),
            values,
        })
    }

    fn borrow(&self) -> EncodeStage<'_> {
        EncodeStage {
            stage: self.stage,
            actions: &self.actions,
            mixed_states: &self.mixed_states,
            mixed_probs: &self.mixed_probs,
            values: self.values.as_deref(),
        }
    }
}

/// The 32 bytes of a config digest given as 64 hex digits (`Config.digest()`).
fn digest_bytes(hex: &str) -> PyResult<[u8; 32]> {
    let bad = || {
        value_error(format!(
            "config_digest = {hex:?}: expected 64 hexadecimal digits (a SHA-256, as \
             Config.digest() gives)"
        ))
    };
    if hex.len() != 64 || !hex.is_ascii() {
        return Err(bad());
    }
    let mut out = [0u8; 32];
    for (o, pair) in out.iter_mut().zip(hex.as_bytes().chunks_exact(2)) {
        let s = std::str::from_utf8(pair).map_err(|_| bad())?;
        *o = u8::from_str_radix(s, 16).map_err(|_| bad())?;
    }
    Ok(out)
}

/// Encodes policy tables into the embedded binary format (embedded_export/FORMAT.md).
/// `stages` is a list of dicts: stage (int), actions (u8 (N,)), mixed_states (u32 (M,)),
/// mixed_probs (f32 (M, |C|)), values (f32 (N,) or None). `config_digest` (64 hex digits) is
/// stored in the trailer (None: all zeros, "not recorded"). Returns (bytes, size report dict).
#[pyfunction]
#[pyo3(signature = (axes, commands, stages, *, checkpoint_rows=None, length_k=None,
                    config_digest=None))]
#[allow(clippy::too_many_arguments)]
fn encode_policy<'py>(
    py: Python<'py>,
    axes: Vec<AxisTuple>,
    commands: Vec<f64>,
    stages: Vec<Bound<'py, PyDict>>,
    checkpoint_rows: Option<u32>,
    length_k: Option<u32>,
    config_digest: Option<String>,
) -> PyResult<(Bound<'py, PyBytes>, Bound<'py, PyDict>)> {
    let config_digest = match config_digest {
        Some(h) => digest_bytes(&h)?,
        None => [0u8; 32],
    };
    let grid = grid_of(axes)?;
    let owned = stages
        .iter()
        .map(OwnedStage::from_dict)
        .collect::<PyResult<Vec<_>>>()?;
    let options = EncodeOptions {
        checkpoint_rows,
        length_k,
        config_digest,
    };
    let (bytes, report) = py.detach(|| {
        let st: Vec<EncodeStage<'_>> = owned.iter().map(OwnedStage::borrow).collect();
        export::encode(&grid, &commands, &st, options)
    })?;
    let r = PyDict::new(py);
    r.set_item("bytes", report.bytes)?;
    r.set_item("n_states", report.n_states)?;
    r.set_item("n_stages", report.n_stages)?;
    r.set_item("bits_per_state", report.bits_per_state)?;
    r.set_item("ratio", report.ratio)?;
    r.set_item("checkpoint_rows", report.checkpoint_rows)?;
    r.set_item("length_k", report.length_k)?;
    Ok((PyBytes::new(py, &bytes), r))
}

/// A policy binary opened (and validated: magic, version, sizes, checksum) with the no_std
/// reader crate `uavtrack-policy`, for lookups from Python. A binary the reader refuses raises
/// `uavtrack.exceptions.PolicyFormatError`.
#[pyclass(name = "PolicyBinary", module = "uavtrack._core", frozen)]
struct PyPolicyBinary {
    inner: export::PolicyBinary,
}

#[pymethods]
impl PyPolicyBinary {
    /// Opens and validates `data` (the file's bytes).
    #[new]
    fn new(data: Vec<u8>) -> PyResult<Self> {
        Ok(PyPolicyBinary {
            inner: export::PolicyBinary::open(data)?,
        })
    }

    /// Number of states per stage.
    #[getter]
    fn n_states(&self) -> u32 {
        self.inner.file().n_states()
    }

    /// The stored stage numbers, in file order (slot order).
    #[getter]
    fn stages(&self) -> PyResult<Vec<u32>> {
        Ok(self.inner.stage_numbers()?)
    }

    /// The roll set C (rad, as stored: f32).
    #[getter]
    fn commands(&self) -> Vec<f32> {
        self.inner.commands()
    }

    /// The five axes as stored: (start, step, count, periodic) per axis, start and step as the
    /// file's f64 (the order of `Config.axes_si()`).
    #[getter]
    fn axes(&self) -> Vec<AxisTuple> {
        self.inner
            .file()
            .axes()
            .iter()
            .map(|a| (a.start, a.step, a.count as usize, a.periodic))
            .collect()
    }

    /// The header flags: bit 0 MIXED, bit 1 VALUES (FORMAT.md, "Header").
    #[getter]
    fn flags(&self) -> u32 {
        self.inner.file().flags()
    }

    /// The checkpoint spacing R (rows).
    #[getter]
    fn checkpoint_rows(&self) -> u32 {
        self.inner.file().checkpoint_rows()
    }

    /// The Exp-Golomb order κ of the run lengths.
    #[getter]
    fn length_k(&self) -> u32 {
        self.inner.file().length_k()
    }

    /// The stage records in slot order, as dicts: number, n_mixed, has_values, value_offset,
    /// value_scale (f32 as stored; 0 when the stage stores no values).
    #[getter]
    fn stage_info<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .header()?
            .stages
            .iter()
            .map(|st| {
                let d = PyDict::new(py);
                d.set_item("number", st.number)?;
                d.set_item("n_mixed", st.n_mixed)?;
                d.set_item("has_values", st.has_values)?;
                d.set_item("value_offset", st.value_offset)?;
                d.set_item("value_scale", st.value_scale)?;
                Ok(d)
            })
            .collect()
    }

    /// The config digest in the trailer as 64 hex digits (`Config.digest()` of the
    /// configuration the policy was solved from), or None when the writer recorded none.
    #[getter]
    fn config_digest(&self) -> Option<String> {
        let f = self.inner.file();
        f.has_config_digest().then(|| hex(&f.config_digest()))
    }

    /// The format version of the file (the reader opens only `uavtrack_policy::VERSION`).
    #[getter]
    fn format_version(&self) -> u16 {
        self.inner.file().version()
    }

    /// Decodes every body once (`PolicyFile::validate`): raises PolicyFormatError if any
    /// lookup of this file could fail; after it returns, none can.
    fn validate(&self, py: Python<'_>) -> PyResult<()> {
        let b = &self.inner;
        py.detach(|| b.validate())?;
        Ok(())
    }

    /// Whether the file holds mixed strategies (a game policy).
    #[getter]
    fn has_mixed(&self) -> bool {
        self.inner.file().has_mixed()
    }

    /// Decodes the actions of flat states `flat` at stage slot `slot`: (command index (N,) u8,
    /// MIXED where mixed; distributions (N, |C|) f32, one-hot where pure).
    #[pyo3(signature = (flat, slot=0))]
    fn lookup_flat<'py>(
        &self,
        py: Python<'py>,
        flat: PyReadonlyArray1<u32>,
        slot: usize,
    ) -> PyResult<DecodedPy<'py>> {
        let idx: Vec<u32> = flat.as_array().iter().copied().collect();
        let b = &self.inner;
        decoded_to_py(py, py.detach(|| b.lookup_flat(slot, &idx))?)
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
        let b = &self.inner;
        decoded_to_py(py, py.detach(|| b.lookup(slot, &z))?)
    }

    /// The flat indices of the grid states nearest ζ (N, 5), quantized as the reader does
    /// (f32; FORMAT.md, "Quantization").
    fn flat_index<'py>(
        &self,
        py: Python<'py>,
        zeta: PyReadonlyArray2<f64>,
    ) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let z = rows::<5>("zeta", &zeta)?;
        let b = &self.inner;
        Ok(py.detach(|| b.flat_index(&z))?.into_pyarray(py))
    }

    /// The decoded values V_k at flat states (NaN where the stage stores none).
    #[pyo3(signature = (flat, slot=0))]
    fn values<'py>(
        &self,
        py: Python<'py>,
        flat: PyReadonlyArray1<u32>,
        slot: usize,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let idx: Vec<u32> = flat.as_array().iter().copied().collect();
        let b = &self.inner;
        Ok(py.detach(|| b.values(slot, &idx))?.into_pyarray(py))
    }
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Encodes a wind library (embedded_export/FORMAT.md, "Wind libraries"). `members` is a list of
/// (speed m/s, ζ6 axis (start, step, count, periodic), [policy binary bytes per direction]);
/// `digest` (64 hex digits, None: all zeros) goes in the trailer.
#[pyfunction]
#[pyo3(signature = (members, *, digest=None))]
fn encode_library<'py>(
    py: Python<'py>,
    members: Vec<(f32, AxisTuple, Vec<Vec<u8>>)>,
    digest: Option<String>,
) -> PyResult<Bound<'py, PyBytes>> {
    let digest = match digest {
        Some(h) => digest_bytes(&h)?,
        None => [0u8; 32],
    };
    let input: Vec<export::LibraryMemberInput> = members
        .into_iter()
        .map(|(speed, (start, step, count, periodic), slices)| {
            Ok(export::LibraryMemberInput {
                speed,
                directions: uavtrack_policy::Axis {
                    count: u32::try_from(count)
                        .map_err(|_| value_error(format!("directions count = {count}: < 2^32")))?,
                    start,
                    step,
                    periodic,
                },
                slices,
            })
        })
        .collect::<PyResult<_>>()?;
    let bytes = py.detach(|| export::encode_library(&input, digest))?;
    Ok(PyBytes::new(py, &bytes))
}

/// A wind library opened (and validated: header, checksum, tables, every slice opened with its
/// own checksum) with the no_std reader. A library the reader refuses raises
/// `uavtrack.exceptions.PolicyFormatError`.
#[pyclass(name = "LibraryBinary", module = "uavtrack._core", frozen)]
struct PyLibraryBinary {
    inner: export::LibraryBinary,
}

#[pymethods]
impl PyLibraryBinary {
    /// Opens and validates `data` (the library's bytes).
    #[new]
    fn new(data: Vec<u8>) -> PyResult<Self> {
        Ok(PyLibraryBinary {
            inner: export::LibraryBinary::open(data)?,
        })
    }

    /// The members' wind speeds (m/s, f32 as stored).
    #[getter]
    fn speeds(&self) -> Vec<f32> {
        self.inner.members().iter().map(|m| m.0).collect()
    }

    /// The members' ζ6 axes: (start, step, count, periodic) each.
    #[getter]
    fn directions(&self) -> Vec<AxisTuple> {
        self.inner
            .members()
            .iter()
            .map(|(_, a)| (a.start, a.step, a.count as usize, a.periodic))
            .collect()
    }

    /// The library's size in bytes.
    #[getter]
    fn file_size(&self) -> usize {
        self.inner.library().file_size()
    }

    /// The trailer's digest as 64 hex digits, None when all zeros.
    #[getter]
    fn digest(&self) -> Option<String> {
        let d = self.inner.config_digest();
        (d != [0u8; 32]).then(|| hex(&d))
    }

    /// The format version of the library.
    #[getter]
    fn format_version(&self) -> u16 {
        self.inner.library().version()
    }

    /// Per wind estimate (m/s) and ζ6 (rad): (member (N,) u32, direction (N,) u32), as the
    /// reader picks them.
    fn select<'py>(
        &self,
        py: Python<'py>,
        wind_speed: PyReadonlyArray1<f64>,
        zeta6: PyReadonlyArray1<f64>,
    ) -> PyResult<PicksPy<'py>> {
        let w: Vec<f64> = wind_speed.as_array().iter().copied().collect();
        let z: Vec<f64> = zeta6.as_array().iter().copied().collect();
        if w.len() != z.len() {
            return Err(value_error(format!(
                "wind_speed has {} entries, zeta6 {}: expected one of each per estimate",
                w.len(),
                z.len()
            )));
        }
        let b = &self.inner;
        let picks = py.detach(|| b.select(&w, &z))?;
        let (m, j): (Vec<u32>, Vec<u32>) = picks.into_iter().unzip();
        Ok((m.into_pyarray(py), j.into_pyarray(py)))
    }

    /// Slice `direction` of member `member` as a PolicyBinary.
    fn slice(&self, member: usize, direction: u32) -> PyResult<PyPolicyBinary> {
        Ok(PyPolicyBinary {
            inner: self.inner.slice(member, direction)?,
        })
    }

    /// The actions at stage slot `slot` for wind estimates `wind_speed` (N,) m/s and states
    /// ζ (N, 6), each in the slice its estimate picks: (command index (N,) u8; distributions
    /// (N, |C|) f32).
    #[pyo3(signature = (wind_speed, zeta, slot=0))]
    fn lookup<'py>(
        &self,
        py: Python<'py>,
        wind_speed: PyReadonlyArray1<f64>,
        zeta: PyReadonlyArray2<f64>,
        slot: usize,
    ) -> PyResult<DecodedPy<'py>> {
        let w: Vec<f64> = wind_speed.as_array().iter().copied().collect();
        let z = rows::<6>("zeta", &zeta)?;
        if w.len() != z.len() {
            return Err(value_error(format!(
                "wind_speed has {} entries, zeta {} rows: expected one estimate per state",
                w.len(),
                z.len()
            )));
        }
        let b = &self.inner;
        decoded_to_py(py, py.detach(|| b.lookup(slot, &w, &z))?)
    }

    /// Decodes every body of every slice once (`PolicyLibrary::validate`).
    fn validate(&self, py: Python<'_>) -> PyResult<()> {
        let b = &self.inner;
        py.detach(|| b.validate())?;
        Ok(())
    }
}

/// Adds this module's functions, classes and constants to `_core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(encode_policy, m)?)?;
    m.add_class::<PyPolicyBinary>()?;
    m.add_function(wrap_pyfunction!(encode_library, m)?)?;
    m.add_class::<PyLibraryBinary>()?;
    m.add("LIBRARY_FORMAT_VERSION", uavtrack_policy::LIBRARY_VERSION)?;
    m.add(
        "LIBRARY_MAGIC",
        PyBytes::new(m.py(), &uavtrack_policy::format::LIBRARY_MAGIC),
    )?;
    m.add("MAX_COMMANDS", uavtrack_policy::MAX_COMMANDS)?;
    m.add("PROB_BITS", uavtrack_policy::PROB_BITS)?;
    m.add("BINARY_FORMAT_VERSION", uavtrack_policy::VERSION)?;
    m.add(
        "BINARY_MAGIC",
        PyBytes::new(m.py(), &uavtrack_policy::format::MAGIC),
    )?;
    Ok(())
}
