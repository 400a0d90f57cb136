//! Conversions between Python values and the core's types: config overrides, actions, the
//! step-info table (one for the single env and the batch), states, constants.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::env::config::TaskConfig;
use crate::env::info::{Getter, StepInfo, FIELDS};
use crate::env::OBS_DIM;
use crate::{Model, SimState};

/// Python value → TOML value (for config overrides), naming the key on failure.
fn to_toml(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    // numpy.bool_ has no __index__ and would otherwise pass as a float.
    let type_name = v.get_type().name()?.to_string();
    if type_name == "bool" || type_name == "bool_" {
        return Ok(toml::Value::Boolean(v.is_truthy()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract().map_err(|_| {
            PyValueError::new_err(format!("config key `{key}`: integer {v} out of range"))
        })?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.extract()?;
        let vals: PyResult<Vec<toml::Value>> = items.iter().map(|x| to_toml(key, x)).collect();
        return Ok(toml::Value::Array(vals?));
    }
    // numpy scalars and other numbers: go through int / float.
    if let Ok(i) = v.call_method0("__index__").and_then(|i| i.extract::<i64>()) {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.call_method0("__float__").and_then(|f| f.extract::<f64>()) {
        return Ok(toml::Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "config key `{key}`: unsupported value {} of type {}",
        v.repr()?,
        v.get_type().name()?
    )))
}

/// A `{key: value}` dict (or None) as a TOML table.
pub(crate) fn dict_to_table(d: Option<&Bound<'_, PyDict>>) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("config keys must be str, got {k}")))?;
            let val = to_toml(&key, &v)?;
            t.insert(key, val);
        }
    }
    Ok(t)
}

/// TOML value → Python object (for reading a config back).
pub(crate) fn from_toml<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(a) => {
            let items: PyResult<Vec<Bound<'py, PyAny>>> =
                a.iter().map(|x| from_toml(py, x)).collect();
            PyList::new(py, items?)?.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, from_toml(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Anything serde can write as TOML, as nested Python dicts.
pub(crate) fn to_python<'py, S: serde::Serialize>(
    py: Python<'py>,
    v: &S,
) -> PyResult<Bound<'py, PyAny>> {
    let v = toml::Value::try_from(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    from_toml(py, &v)
}

/// A task config as nested Python dicts.
pub(crate) fn config_dict<'py>(py: Python<'py>, cfg: &TaskConfig) -> PyResult<Bound<'py, PyAny>> {
    from_toml(py, &toml::Value::Table(cfg.to_table()))
}

/// A shape as Python writes it: `(2,)`, `(3, 2)`.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => {
            let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
            format!("({})", dims.join(", "))
        }
    }
}

/// The one check of actions on their way from Python: `a` must be a numeric array-like (not a
/// masked one, whose mask would be ignored) of exactly `shape`; its values are appended to
/// `out` as float64 in row-major order. Errors are `ValueError`s naming `what`.
pub(crate) fn read_actions_into(
    a: &Bound<'_, PyAny>,
    what: &str,
    shape: &[usize],
    out: &mut Vec<f64>,
) -> PyResult<()> {
    let py = a.py();
    let shown = || a.repr().map(|r| r.to_string()).unwrap_or_default();
    let np = py.import(intern!(py, "numpy"))?;
    let masked = np
        .getattr(intern!(py, "ma"))?
        .getattr(intern!(py, "MaskedArray"))?;
    if a.is_instance(&masked)? {
        return Err(PyValueError::new_err(format!(
            "{what} must not be a masked array (its mask would be ignored); got {}",
            shown()
        )));
    }
    let arr = np.call_method1(intern!(py, "asarray"), (a,)).map_err(|_| {
        PyValueError::new_err(format!(
            "{what} must be an array of floats, got {}",
            shown()
        ))
    })?;
    let dtype = arr.getattr(intern!(py, "dtype"))?;
    let kind: String = dtype.getattr(intern!(py, "kind"))?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u" | "b") {
        return Err(PyValueError::new_err(format!(
            "{what} must be numeric, got dtype {} ({})",
            dtype.str()?,
            shown()
        )));
    }
    let got: Vec<usize> = arr.getattr(intern!(py, "shape"))?.extract()?;
    if got != shape {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape {}, got shape {}",
            shape_text(shape),
            shape_text(&got)
        )));
    }
    let f64s = np.getattr(intern!(py, "float64"))?;
    let arr = np.call_method1(intern!(py, "ascontiguousarray"), (arr, f64s))?;
    let arr: PyReadonlyArrayDyn<'_, f64> = arr.extract()?;
    out.extend_from_slice(arr.as_slice()?);
    Ok(())
}

/// One env's action (shape `(2,)`), checked by [`read_actions_into`].
pub(crate) fn read_action(a: &Bound<'_, PyAny>) -> PyResult<[f64; 2]> {
    let mut v = Vec::with_capacity(2);
    read_actions_into(a, "action", &[2], &mut v)?;
    Ok([v[0], v[1]])
}

/// An observation as a fresh float32 array.
pub(crate) fn obs_array<'py>(py: Python<'py>, obs: &[f32; OBS_DIM]) -> Bound<'py, PyArray1<f32>> {
    obs.to_vec().into_pyarray(py)
}

/// One env's info as a dict, every key of the table ([`FIELDS`]).
pub(crate) fn info_dict<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for f in &FIELDS {
        match f.get {
            Getter::F64(g) => d.set_item(f.key, g(info))?,
            Getter::I64(g) => d.set_item(f.key, g(info))?,
            Getter::Bool(g) => d.set_item(f.key, g(info))?,
        }
    }
    Ok(d)
}

/// The keys of the info table by dtype (f64, i64, bool), in table order, as Python tuples
/// made once per process: the batch hands the same key objects out at every step.
fn key_tuples(py: Python<'_>) -> PyResult<&[Py<PyTuple>; 3]> {
    static KEYS: PyOnceLock<[Py<PyTuple>; 3]> = PyOnceLock::new();
    KEYS.get_or_try_init(py, || {
        let of = |kind: fn(&Getter) -> bool| -> PyResult<Py<PyTuple>> {
            let keys: Vec<&str> = FIELDS
                .iter()
                .filter(|f| kind(&f.get))
                .map(|f| f.key)
                .collect();
            Ok(PyTuple::new(py, keys)?.unbind())
        };
        Ok([
            of(|g| matches!(g, Getter::F64(_)))?,
            of(|g| matches!(g, Getter::I64(_)))?,
            of(|g| matches!(g, Getter::Bool(_)))?,
        ])
    })
}

/// Many envs' infos packed by dtype: `{"f64_keys": [...], "f64": (keys, n) array, "i64_keys",
/// "i64", "bool_keys", "bool"}`; each group is one fresh array, whose rows the Python side
/// hands out as views (two dozen small arrays per step would cost more than stepping envs).
pub(crate) fn info_columns<'py, I>(
    py: Python<'py>,
    items: &[I],
    get: impl Fn(&I) -> &StepInfo,
) -> PyResult<Bound<'py, PyDict>> {
    let n = items.len();
    let d = PyDict::new(py);
    let count = |kind: fn(&Getter) -> bool| FIELDS.iter().filter(|f| kind(&f.get)).count() * n;
    let mut f64s: Vec<f64> = Vec::with_capacity(count(|g| matches!(g, Getter::F64(_))));
    let mut i64s: Vec<i64> = Vec::with_capacity(count(|g| matches!(g, Getter::I64(_))));
    let mut bools: Vec<bool> = Vec::with_capacity(count(|g| matches!(g, Getter::Bool(_))));
    for f in &FIELDS {
        match f.get {
            Getter::F64(g) => f64s.extend(items.iter().map(|i| g(get(i)))),
            Getter::I64(g) => i64s.extend(items.iter().map(|i| g(get(i)))),
            Getter::Bool(g) => bools.extend(items.iter().map(|i| g(get(i)))),
        }
    }
    let [f_keys, i_keys, b_keys] = key_tuples(py)?;
    let rows = |k: &Py<PyTuple>| [k.bind(py).len(), n];
    d.set_item(
        intern!(py, "f64"),
        f64s.into_pyarray(py).reshape(rows(f_keys))?,
    )?;
    d.set_item(
        intern!(py, "i64"),
        i64s.into_pyarray(py).reshape(rows(i_keys))?,
    )?;
    d.set_item(
        intern!(py, "bool"),
        bools.into_pyarray(py).reshape(rows(b_keys))?,
    )?;
    d.set_item(intern!(py, "f64_keys"), f_keys.bind(py))?;
    d.set_item(intern!(py, "i64_keys"), i_keys.bind(py))?;
    d.set_item(intern!(py, "bool_keys"), b_keys.bind(py))?;
    Ok(d)
}

/// Observations of many envs as a fresh (n, OBS_DIM) float32 array.
pub(crate) fn obs_matrix<'py>(
    py: Python<'py>,
    obs: impl ExactSizeIterator<Item = [f32; OBS_DIM]>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let n = obs.len();
    let mut v = Vec::with_capacity(n * OBS_DIM);
    for o in obs {
        v.extend_from_slice(&o);
    }
    v.into_pyarray(py).reshape([n, OBS_DIM])
}

/// An env's SI state as a dict: t, x, xdot, y, ydot, attached.
pub(crate) fn state_dict<'py>(py: Python<'py>, s: &SimState) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", s.t)?;
    d.set_item("x", s.u[0])?;
    d.set_item("xdot", s.u[1])?;
    d.set_item("y", s.u[2])?;
    d.set_item("ydot", s.u[3])?;
    d.set_item("attached", s.attached())?;
    Ok(d)
}

/// The derived constants of a model: H, F, m g, 2πfH, c_min, period, rest height, q_static,
/// r_claw, frequency, r.
pub(crate) fn model_constants<'py>(py: Python<'py>, m: &Model) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("H", m.h_max)?;
    d.set_item("F", m.f_max)?;
    d.set_item("weight", m.weight)?;
    d.set_item("ydot_scale", m.ydot_scale())?;
    d.set_item("c_min", m.params.c_min)?;
    d.set_item("period", m.period())?;
    d.set_item("rest_height", m.rest_height())?;
    d.set_item("q_static", m.q_static())?;
    d.set_item("r_claw", m.params.r_claw)?;
    d.set_item("frequency", m.params.frequency)?;
    d.set_item("r", m.params.r)?;
    Ok(d)
}

/// A count argument (`n_envs`, `threads`): a Python integer (or numpy integer), not a bool, a
/// float or a string (`TypeError` naming the value), and not negative (`ValueError` naming it;
/// pyo3 alone raises `OverflowError`). The core checks the range.
pub(crate) fn count_arg(name: &str, v: &Bound<'_, PyAny>) -> PyResult<usize> {
    let bad = || v.repr().map(|r| r.to_string()).unwrap_or_default();
    if v.is_instance_of::<PyBool>() || !v.hasattr(intern!(v.py(), "__index__"))? {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an integer, got {} {}",
            v.get_type().name()?,
            bad()
        )));
    }
    let i = v.call_method0(intern!(v.py(), "__index__"))?;
    if i.lt(0)? {
        return Err(PyValueError::new_err(format!(
            "{name} must be positive, got {}",
            bad()
        )));
    }
    i.extract::<usize>()
        .map_err(|_| PyValueError::new_err(format!("{name} is far too large, got {}", bad())))
}
