//! The pyo3 module `skimmer._core`: conversions, GIL release and error mapping only.

mod batch;

use std::path::PathBuf;

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::env::{Env, EnvSnapshot, StartState, StepResult};
use crate::error::{ConfigError, SimError};
use crate::params::{Meniscus, Params};
use crate::sim::{simulate as core_simulate, SimSetup};
use crate::{SolverOptions, TaskConfig};

/// Runs `f`, turning a Rust panic into a Python `RuntimeError` (pyo3 would raise
/// `PanicException`, a `BaseException` that `except Exception` does not catch).
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in skimmer's Rust core (please report): {msg}"
            )))
        }
    }
}

/// Panics on purpose inside the guard (for the tests of panic handling).
#[pyfunction]
fn _debug_panic(msg: &str) -> PyResult<()> {
    guard(|| panic!("{msg}"))
}

pub(crate) fn config_err(e: ConfigError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

pub(crate) fn sim_err(e: SimError) -> PyErr {
    match e {
        SimError::Action(_) | SimError::Input(_) | SimError::Config(_) => {
            PyValueError::new_err(e.to_string())
        }
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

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
    // numpy scalars and other numbers: go through float / int.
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
fn from_toml<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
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

/// Reads a length-2 float action from any array-like, with errors naming the problem.
fn read_action(a: &Bound<'_, PyAny>) -> PyResult<[f64; 2]> {
    let v: Vec<f64> = if let Ok(arr) = a.extract::<PyReadonlyArray1<'_, f64>>() {
        arr.as_slice()?.to_vec()
    } else if let Ok(arr) = a.extract::<PyReadonlyArray1<'_, f32>>() {
        arr.as_slice()?.iter().map(|&x| x as f64).collect()
    } else {
        a.extract::<Vec<f64>>().map_err(|_| {
            PyValueError::new_err(format!(
                "action must be a 1-D array of 2 floats, got {}",
                a.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })?
    };
    if v.len() != 2 {
        return Err(PyValueError::new_err(format!(
            "action must have shape (2,), got {} elements",
            v.len()
        )));
    }
    Ok([v[0], v[1]])
}

/// What `__reduce__` returns: the constructor and its (config, state) arguments.
type Reduced<'py> = (Bound<'py, PyAny>, (String, Bound<'py, PyBytes>));

/// One skimmer environment (a wingbeat per step). Wrapped by `skimmer.SkimmerEnv`.
#[pyclass(name = "Env", module = "skimmer._core")]
struct PyEnv {
    inner: Env,
}

/// What `step` returns to Python: (obs, reward, terminated, truncated, info).
type StepTuple<'py> = (
    Bound<'py, PyArray1<f32>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

fn obs_array<'py>(py: Python<'py>, obs: &[f32]) -> Bound<'py, PyArray1<f32>> {
    obs.to_vec().into_pyarray(py)
}

fn info_dict<'py>(py: Python<'py>, r: &StepResult) -> PyResult<Bound<'py, PyDict>> {
    let i = &r.info;
    let d = PyDict::new(py);
    d.set_item("t", i.t)?;
    d.set_item("x", i.x)?;
    d.set_item("xdot", i.xdot)?;
    d.set_item("y", i.y)?;
    d.set_item("ydot", i.ydot)?;
    d.set_item("attached", i.attached)?;
    d.set_item("q", i.q)?;
    d.set_item("p", i.p)?;
    d.set_item("wing_work", i.wing_work)?;
    d.set_item("wing_energy", i.wing_energy)?;
    d.set_item("effort", i.effort)?;
    d.set_item("breaks", i.breaks)?;
    d.set_item("reattaches", i.reattaches)?;
    // None (not NaN) before the first event, so infos compare equal across identical runs.
    let opt = |v: f64| if v.is_nan() { None } else { Some(v) };
    d.set_item("last_break_time", opt(i.last_break_time))?;
    d.set_item("last_reattach_time", opt(i.last_reattach_time))?;
    d.set_item("airborne_time", i.airborne_time)?;
    d.set_item("success", i.success)?;
    d.set_item("budget_exceeded", i.budget_exceeded)?;
    d.set_item("beat", i.beat)?;
    d.set_item("rhs_evals", i.stats.rhs_evals)?;
    d.set_item("events", i.stats.events)?;
    Ok(d)
}

#[pymethods]
impl PyEnv {
    /// `Env(task, overrides=None, config_path=None)`: the built-in `envs/<task>.toml`, or the
    /// file at `config_path`, with `overrides` (`{"key" or "section.key": value}`) applied.
    #[new]
    #[pyo3(signature = (task, overrides=None, config_path=None))]
    fn new(
        task: &str,
        overrides: Option<&Bound<'_, PyDict>>,
        config_path: Option<PathBuf>,
    ) -> PyResult<Self> {
        let cfg = load_config(task, overrides, config_path)?;
        Ok(PyEnv {
            inner: Env::new(cfg).map_err(config_err)?,
        })
    }

    /// Starts an episode; returns the observation. `y`, `ydot`, `xdot`, `x` (SI) fix the start.
    #[pyo3(signature = (seed=None, y=None, ydot=None, xdot=None, x=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        y: Option<f64>,
        ydot: Option<f64>,
        xdot: Option<f64>,
        x: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let start = StartState { y, ydot, xdot, x };
        let inner = &mut self.inner;
        let obs = guard(|| inner.reset(seed, &start).map_err(sim_err))?;
        Ok(obs_array(py, &obs))
    }

    /// Advances one wingbeat: `(obs, reward, terminated, truncated, info)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<StepTuple<'py>> {
        let a = read_action(action)?;
        let inner = &mut self.inner;
        let r = guard(|| py.detach(|| inner.step(a)).map_err(sim_err))?;
        Ok((
            obs_array(py, &r.obs),
            r.reward,
            r.terminated,
            r.truncated,
            info_dict(py, &r)?,
        ))
    }

    /// (q, p) that an action maps to (clipped to [-1, 1], then force-capped).
    fn action_to_qp(&self, action: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
        self.inner
            .action_to_qp(read_action(action)?)
            .map_err(sim_err)
    }

    /// The SI state: dict with t, x, xdot, y, ydot, attached.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        state_dict(py, self.inner.state())
    }

    /// The env's whole dynamical state and random stream as bytes (see `set_state`).
    fn get_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.inner.snapshot().to_bytes())
    }

    /// Restores a `get_state()`: the next steps are bit-identical to the original's.
    fn set_state(&mut self, state: &[u8]) -> PyResult<()> {
        let snap = EnvSnapshot::from_bytes(state).map_err(sim_err)?;
        self.inner.restore(&snap);
        Ok(())
    }

    /// Pickling (and `copy.deepcopy`): the resolved config and the exact state.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        let py = slf.py();
        let this = slf.borrow();
        let ctor = slf.get_type().getattr("_restore")?;
        Ok((
            ctor,
            (this.inner.config().to_toml_string(), this.get_state(py)),
        ))
    }

    /// Rebuilds an env from `__reduce__`'s parts.
    #[staticmethod]
    fn _restore(config: &str, state: &[u8]) -> PyResult<Self> {
        let cfg = TaskConfig::from_toml_str(config, &toml::Table::new()).map_err(config_err)?;
        let mut env = PyEnv {
            inner: Env::new(cfg).map_err(config_err)?,
        };
        env.set_state(state)?;
        Ok(env)
    }

    /// The whole config as nested dicts.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        config_dict(py, self.inner.config())
    }

    /// Derived constants: H, F, m g, 2πfH, c_min, period, rest height, static threshold.
    #[getter]
    fn constants<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        model_constants(py, self.inner.model())
    }
}

/// A task config as nested Python dicts.
pub(crate) fn config_dict<'py>(py: Python<'py>, cfg: &TaskConfig) -> PyResult<Bound<'py, PyAny>> {
    let v = toml::Value::try_from(cfg).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    from_toml(py, &v)
}

/// The built-in `envs/<task>.toml` or the file at `config_path` (which must be for `task`),
/// with `overrides` applied: what `Env(...)` and `BatchEnv(...)` are built from.
pub(crate) fn load_config(
    task: &str,
    overrides: Option<&Bound<'_, PyDict>>,
    config_path: Option<PathBuf>,
) -> PyResult<TaskConfig> {
    let over = dict_to_table(overrides)?;
    let cfg = match config_path {
        Some(p) => TaskConfig::from_file(&p, &over),
        None => TaskConfig::builtin(task, &over),
    }
    .map_err(config_err)?;
    if config_path_task_mismatch(task, &cfg) {
        return Err(PyValueError::new_err(format!(
            "config file is for task {:?}, not {task:?}",
            cfg.task
        )));
    }
    Ok(cfg)
}

/// An env's SI state as a dict: t, x, xdot, y, ydot, attached.
pub(crate) fn state_dict<'py>(
    py: Python<'py>,
    s: &crate::SimState,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", s.t)?;
    d.set_item("x", s.u[0])?;
    d.set_item("xdot", s.u[1])?;
    d.set_item("y", s.u[2])?;
    d.set_item("ydot", s.u[3])?;
    d.set_item("attached", s.attached())?;
    Ok(d)
}

fn config_path_task_mismatch(task: &str, cfg: &TaskConfig) -> bool {
    let t = match cfg.task {
        crate::TaskKind::Takeoff => "takeoff",
        crate::TaskKind::Skim => "skim",
    };
    t != task
}

pub(crate) fn model_constants<'py>(
    py: Python<'py>,
    m: &crate::Model,
) -> PyResult<Bound<'py, PyDict>> {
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
    Ok(d)
}

/// The model constants of a parameter set (`params`: overrides of envs/beetle.toml).
#[pyfunction]
#[pyo3(signature = (params=None))]
fn constants<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = Params::with_overrides(&dict_to_table(params)?).map_err(config_err)?;
    model_constants(py, &crate::Model::new(p))
}

/// The `SimSetup` of simulate()'s keyword arguments (`params` may not repeat them).
#[allow(clippy::too_many_arguments)]
pub(crate) fn sim_setup(
    legs: u32,
    r: f64,
    phi: f64,
    f: f64,
    meniscus: &str,
    rtol: f64,
    wetted: bool,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<SimSetup> {
    let mut over = dict_to_table(params)?;
    for key in ["n_legs", "r", "frequency", "wetted", "meniscus"] {
        if over.contains_key(key) {
            return Err(PyValueError::new_err(format!(
                "params[{key:?}] conflicts with simulate()'s own argument; pass it as the keyword \
                 (legs=, r=, f=, wetted=, meniscus=) instead"
            )));
        }
    }
    over.insert("n_legs".into(), toml::Value::Integer(legs as i64));
    over.insert("r".into(), toml::Value::Float(r));
    over.insert("frequency".into(), toml::Value::Float(f));
    over.insert("wetted".into(), toml::Value::Boolean(wetted));
    let men = match meniscus {
        "literal" => Meniscus::Literal,
        "symmetric" => Meniscus::Symmetric,
        other => {
            return Err(PyValueError::new_err(format!(
                "meniscus must be \"literal\" or \"symmetric\", got {other:?}"
            )))
        }
    };
    let mut params = Params::with_overrides(&over).map_err(config_err)?;
    params.meniscus = men;
    let mut setup = SimSetup::new(params);
    setup.phi = phi;
    let solver = SolverOptions::with_rtol(rtol);
    solver.validate().map_err(config_err)?;
    setup.solver = solver;
    Ok(setup)
}

/// Open-loop simulation; see `skimmer.simulate` for the documented signature.
#[pyfunction]
#[pyo3(signature = (q, p, n_wingbeats, legs, r, phi, f, y0, ydot0, xdot0, meniscus, rtol, dense_per_beat, wetted, x0, params))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    q: PyReadonlyArray1<'py, f64>,
    p: PyReadonlyArray1<'py, f64>,
    n_wingbeats: usize,
    legs: u32,
    r: f64,
    phi: f64,
    f: f64,
    y0: Option<f64>,
    ydot0: f64,
    xdot0: f64,
    meniscus: &str,
    rtol: f64,
    dense_per_beat: u32,
    wetted: bool,
    x0: f64,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut setup = sim_setup(legs, r, phi, f, meniscus, rtol, wetted, params)?;
    setup.y0 = y0;
    setup.ydot0 = ydot0;
    setup.xdot0 = xdot0;
    setup.x0 = x0;
    setup.dense_per_beat = dense_per_beat;
    let qv = q.as_slice()?.to_vec();
    let pv = p.as_slice()?.to_vec();
    let res = guard(|| {
        py.detach(|| core_simulate(&setup, &qv, &pv, n_wingbeats))
            .map_err(sim_err)
    })?;
    let d = PyDict::new(py);
    d.set_item("t", res.t.into_pyarray(py))?;
    d.set_item("x", res.x.into_pyarray(py))?;
    d.set_item("xdot", res.xdot.into_pyarray(py))?;
    d.set_item("y", res.y.into_pyarray(py))?;
    d.set_item("ydot", res.ydot.into_pyarray(py))?;
    d.set_item("attached", res.attached.into_pyarray(py))?;
    d.set_item("wing_work", res.wing_work.into_pyarray(py))?;
    d.set_item("takeoff_times", PyList::new(py, res.takeoff_times)?)?;
    d.set_item("reattach_times", PyList::new(py, res.reattach_times)?)?;
    if let Some(dn) = res.dense {
        let dd = PyDict::new(py);
        dd.set_item("t", dn.t.into_pyarray(py))?;
        dd.set_item("x", dn.x.into_pyarray(py))?;
        dd.set_item("xdot", dn.xdot.into_pyarray(py))?;
        dd.set_item("y", dn.y.into_pyarray(py))?;
        dd.set_item("ydot", dn.ydot.into_pyarray(py))?;
        dd.set_item("attached", dn.attached.into_pyarray(py))?;
        d.set_item("dense", dd)?;
    }
    let s = PyDict::new(py);
    s.set_item("steps", res.stats.steps)?;
    s.set_item("rejected", res.stats.rejected)?;
    s.set_item("events", res.stats.events)?;
    s.set_item("rhs_evals", res.stats.rhs_evals)?;
    d.set_item("stats", s)?;
    Ok(d)
}

/// The horizontal drag terms of the core's force functions (N) at speeds `xdot` (m/s):
/// air, water (claws) and capillary–gravity wave drag, for `params` (overrides of beetle.toml).
#[pyfunction]
#[pyo3(signature = (xdot, params=None))]
fn drag_forces<'py>(
    py: Python<'py>,
    xdot: PyReadonlyArray1<'py, f64>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    use crate::forces::{air_drag, capillary_wave_drag, water_drag};
    let p = Params::with_overrides(&dict_to_table(params)?).map_err(config_err)?;
    let m = crate::Model::new(p);
    let v = xdot.as_slice()?;
    let d = PyDict::new(py);
    d.set_item(
        "air",
        v.iter()
            .map(|&x| air_drag(&m, x))
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "water",
        v.iter()
            .map(|&x| water_drag(&m, x))
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "capillary",
        v.iter()
            .map(|&x| capillary_wave_drag(&m, x))
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    Ok(d)
}

/// The built-in task file `envs/<task>.toml` as text.
#[pyfunction]
fn builtin_config(task: &str) -> PyResult<&'static str> {
    match task {
        "takeoff" => Ok(crate::env::TAKEOFF_TOML),
        "skim" => Ok(crate::env::SKIM_TOML),
        other => Err(PyValueError::new_err(format!(
            "unknown task {other:?}: expected \"takeoff\" or \"skim\""
        ))),
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEnv>()?;
    m.add_class::<batch::PyBatchEnv>()?;
    m.add_function(wrap_pyfunction!(batch::simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch::lyapunov, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(constants, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_config, m)?)?;
    m.add_function(wrap_pyfunction!(_debug_panic, m)?)?;
    m.add_function(wrap_pyfunction!(drag_forces, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("OBS_LIMIT", crate::env::obs::OBS_LIMIT)?;
    Ok(())
}
