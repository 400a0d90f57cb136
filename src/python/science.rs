//! The open-loop science API: `simulate`, `simulate_batch`, `lyapunov`, drag terms, model
//! constants, the defaults and the task registry.

use numpy::{
    Element, IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
};
use pyo3::exceptions::{PyMemoryError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use super::batch::optional_column;
use super::convert::{dict_to_table, from_toml, model_constants, to_python};
use super::errors::{config_err, sim_err};
use super::interrupt::interruptible;
use crate::env::task::{Metric, EPISODE_VALUES};
use crate::env::{env_specs, task_info, EnvSpec, LEVELS};
use crate::model::forces::{air_drag, capillary_wave_drag, water_drag};
use crate::sim::{
    check_size, simulate_batch as core_simulate_batch, simulate_until, Row, Samples, SimDefaults,
    SimResult, SimSetup,
};
use crate::{Model, Params};

/// The setup of the science calls: `args` holds only the keyword arguments the caller set
/// (already named as config keys: n_legs, r, frequency, phi, meniscus, rtol, wetted), `params`
/// further keys of envs/beetle.toml; everything else is the core's default.
fn sim_setup(
    args: Option<&Bound<'_, PyDict>>,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<SimSetup> {
    SimSetup::from_overrides(&dict_to_table(params)?, &dict_to_table(args)?).map_err(config_err)
}

/// `{t, x, xdot, y, ydot, attached}` as fresh numpy arrays (a run's states, or its dense samples).
fn state_arrays(py: Python<'_>, s: Samples) -> PyResult<Bound<'_, PyDict>> {
    let Samples {
        t,
        x,
        xdot,
        y,
        ydot,
        attached,
    } = s;
    let d = PyDict::new(py);
    for (k, v) in [("t", t), ("x", x), ("xdot", xdot), ("y", y), ("ydot", ydot)] {
        d.set_item(k, v.into_pyarray(py))?;
    }
    d.set_item("attached", attached.into_pyarray(py))?;
    Ok(d)
}

/// `f` of every row, as a numpy array.
fn column<'py, R, T: Element>(
    py: Python<'py>,
    rows: &[R],
    f: impl Fn(&R) -> T,
) -> Bound<'py, PyArray1<T>> {
    rows.iter().map(f).collect::<Vec<T>>().into_pyarray(py)
}

/// Open-loop simulation; see `skimmer.simulate` for the documented signature.
#[pyfunction]
#[pyo3(signature = (q, p, n_wingbeats, args=None, params=None, y0=None, ydot0=0.0, xdot0=0.0, x0=0.0, dense=false, dense_per_beat=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    q: PyReadonlyArray1<'py, f64>,
    p: PyReadonlyArray1<'py, f64>,
    n_wingbeats: usize,
    args: Option<&Bound<'py, PyDict>>,
    params: Option<&Bound<'py, PyDict>>,
    y0: Option<f64>,
    ydot0: f64,
    xdot0: f64,
    x0: f64,
    dense: bool,
    dense_per_beat: Option<u32>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut setup = sim_setup(args, params)?;
    setup.y0 = y0;
    setup.ydot0 = ydot0;
    setup.xdot0 = xdot0;
    setup.x0 = x0;
    if dense {
        let per = dense_per_beat.unwrap_or(SimDefaults::default().dense_per_beat);
        if per == 0 {
            return Err(PyValueError::new_err("dense_per_beat must be >= 1, got 0"));
        }
        setup.dense_per_beat = per;
    }
    let qv = q.as_slice()?.to_vec();
    let pv = p.as_slice()?.to_vec();
    let res = interruptible(py, |cancel| {
        simulate_until(&setup, &qv, &pv, n_wingbeats, cancel)
    })?;
    let d = state_arrays(py, res.beats)?;
    d.set_item("wing_work", res.wing_work.into_pyarray(py))?;
    d.set_item("takeoff_times", PyList::new(py, res.takeoff_times)?)?;
    d.set_item("reattach_times", PyList::new(py, res.reattach_times)?)?;
    if let Some(dn) = res.dense {
        d.set_item("dense", state_arrays(py, dn)?)?;
    }
    let s = PyDict::new(py);
    s.set_item("steps", res.stats.steps)?;
    s.set_item("rejected", res.stats.rejected)?;
    s.set_item("events", res.stats.events)?;
    s.set_item("rhs_evals", res.stats.rhs_evals)?;
    d.set_item("stats", s)?;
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
    model_constants(py, &Model::new(p))
}

/// The defaults: `{"physics": envs/beetle.toml, "simulate": envs/simulate.toml}`.
#[pyfunction]
fn defaults<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("physics", to_python(py, &Params::default())?)?;
    d.set_item("simulate", to_python(py, &SimDefaults::default())?)?;
    Ok(d)
}

/// A task's metrics as dicts of their fields (`per`: None or a key of `constants`).
fn metric_list<'py>(py: Python<'py>, metrics: &[Metric]) -> PyResult<Bound<'py, PyList>> {
    let l = PyList::empty(py);
    for m in metrics {
        let d = PyDict::new(py);
        d.set_item("name", m.name)?;
        d.set_item("of", m.of)?;
        d.set_item("over", m.over.name())?;
        d.set_item("aggregate", m.aggregate.name())?;
        d.set_item("per", m.per)?;
        d.set_item("factor", m.factor)?;
        d.set_item("unit", m.unit)?;
        d.set_item("headline", m.headline)?;
        d.set_item("meaning", m.meaning)?;
        l.append(d)?;
    }
    Ok(l)
}

/// An env's Arguments table: dicts of `key`, `default` and `meaning`.
fn argument_list<'py>(py: Python<'py>, spec: &EnvSpec) -> PyResult<Bound<'py, PyList>> {
    let l = PyList::empty(py);
    for (a, default) in spec.arguments().map_err(config_err)? {
        let d = PyDict::new(py);
        d.set_item("key", &a.key)?;
        d.set_item("default", from_toml(py, &default)?)?;
        d.set_item("meaning", &a.meaning)?;
        l.append(d)?;
    }
    Ok(l)
}

/// The registered tasks and levels: a list of dicts with `name`, `id`, `task` (the task's name:
/// itself, or the one a level varies), `level` (bool), `doc`, `config` (the task's built-in
/// file, or the level's file of changes), `survival` (reaching the horizon is a success),
/// `metrics` (what an evaluation reports) and `arguments` (the keys of the task's section with
/// this env's defaults and their meanings).
#[pyfunction]
fn tasks<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    let l = PyList::empty(py);
    for spec in env_specs() {
        let d = PyDict::new(py);
        let level = LEVELS.iter().find(|lv| lv.name == spec.name);
        d.set_item("name", spec.name)?;
        d.set_item("id", spec.id)?;
        d.set_item("task", spec.task.name)?;
        d.set_item("level", level.is_some())?;
        d.set_item("doc", spec.doc())?;
        d.set_item("config", level.map_or(spec.task.toml, |lv| lv.toml))?;
        d.set_item("survival", spec.task.survival_is_success)?;
        d.set_item("metrics", metric_list(py, spec.task.metrics)?)?;
        d.set_item("arguments", argument_list(py, &spec)?)?;
        l.append(d)?;
    }
    Ok(l)
}

/// The built-in task file `envs/<task>.toml` as text.
#[pyfunction]
fn builtin_config(task: &str) -> PyResult<&'static str> {
    Ok(task_info(task).map_err(config_err)?.toml)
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
    let p = Params::with_overrides(&dict_to_table(params)?).map_err(config_err)?;
    let m = Model::new(p);
    let v = xdot.as_slice()?;
    let d = PyDict::new(py);
    let term = |f: fn(&Model, f64) -> f64| v.iter().map(|&x| f(&m, x)).collect::<Vec<_>>();
    d.set_item("air", term(air_drag).into_pyarray(py))?;
    d.set_item("water", term(water_drag).into_pyarray(py))?;
    d.set_item("capillary", term(capillary_wave_drag).into_pyarray(py))?;
    Ok(d)
}

/// Adds the science functions to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(lyapunov, m)?)?;
    m.add_function(wrap_pyfunction!(constants, m)?)?;
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    m.add_function(wrap_pyfunction!(tasks, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_config, m)?)?;
    m.add_function(wrap_pyfunction!(drag_forces, m)?)?;
    let values = PyDict::new(m.py());
    for (name, meaning) in EPISODE_VALUES {
        values.set_item(name, meaning)?;
    }
    m.add("EPISODE_VALUES", values)?;
    Ok(())
}

/// Batched open-loop simulation: rows of q / p schedules (shape (B,) or (B, n)) and starts.
#[pyfunction]
#[pyo3(signature = (q, p, n_wingbeats, y0, ydot0, xdot0, threads, args=None, params=None, row_f=None, row_r=None, row_phi=None))]
#[allow(clippy::too_many_arguments)]
fn simulate_batch<'py>(
    py: Python<'py>,
    q: PyReadonlyArray2<'py, f64>,
    p: PyReadonlyArray2<'py, f64>,
    n_wingbeats: usize,
    y0: PyReadonlyArray1<'py, f64>,
    ydot0: PyReadonlyArray1<'py, f64>,
    xdot0: PyReadonlyArray1<'py, f64>,
    threads: Option<usize>,
    args: Option<&Bound<'py, PyDict>>,
    params: Option<&Bound<'py, PyDict>>,
    row_f: Option<PyReadonlyArray1<'py, f64>>,
    row_r: Option<PyReadonlyArray1<'py, f64>>,
    row_phi: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let setup = sim_setup(args, params)?;
    let (qa, pa) = (q.as_array(), p.as_array());
    let b = qa.shape()[0];
    let (y0, ydot0, xdot0) = (y0.as_slice()?, ydot0.as_slice()?, xdot0.as_slice()?);
    if pa.shape()[0] != b || y0.len() != b || ydot0.len() != b || xdot0.len() != b {
        return Err(PyValueError::new_err(format!(
            "q, p, y0, ydot0, xdot0 must all have {b} rows"
        )));
    }
    // The size checks before the rows are built: 10^7 rows cost seconds and gigabytes first.
    check_size(b, n_wingbeats, setup.dense_per_beat).map_err(sim_err)?;
    let row_f = optional_column("f", row_f, b)?;
    let row_r = optional_column("r", row_r, b)?;
    let row_phi = optional_column("phi", row_phi, b)?;
    let mut rows: Vec<Row> = Vec::new();
    rows.try_reserve_exact(b).map_err(|_| {
        PyMemoryError::new_err(format!("{b} rows do not fit in memory; simulate in pieces"))
    })?;
    rows.extend((0..b).map(|i| Row {
        frequency: row_f.as_ref().map(|c| c[i]),
        r: row_r.as_ref().map(|c| c[i]),
        phi: row_phi.as_ref().map(|c| c[i]),
        q: qa.row(i).to_vec(),
        p: pa.row(i).to_vec(),
        y0: (!y0[i].is_nan()).then_some(y0[i]),
        ydot0: ydot0[i],
        xdot0: xdot0[i],
    }));
    let results = interruptible(py, |cancel| {
        core_simulate_batch(&setup, &rows, n_wingbeats, threads, cancel)
    })?;
    let mut out: Vec<SimResult> = Vec::with_capacity(b);
    for (i, res) in results.into_iter().enumerate() {
        out.push(res.map_err(|e| PyValueError::new_err(format!("row {i}: {e}")))?);
    }
    let m = n_wingbeats + 1;
    let stack = |f: &dyn Fn(&SimResult) -> &Vec<f64>| -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mut v = Vec::with_capacity(b * m);
        for r in &out {
            v.extend_from_slice(f(r));
        }
        v.into_pyarray(py).reshape([b, m])
    };
    let d = PyDict::new(py);
    d.set_item("t", stack(&|r| &r.beats.t)?)?;
    d.set_item("x", stack(&|r| &r.beats.x)?)?;
    d.set_item("xdot", stack(&|r| &r.beats.xdot)?)?;
    d.set_item("y", stack(&|r| &r.beats.y)?)?;
    d.set_item("ydot", stack(&|r| &r.beats.ydot)?)?;
    let mut att = Vec::with_capacity(b * m);
    for r in &out {
        att.extend_from_slice(&r.beats.attached);
    }
    d.set_item("attached", att.into_pyarray(py).reshape([b, m])?)?;
    let tt = PyList::empty(py);
    let rt = PyList::empty(py);
    for r in &out {
        tt.append(PyList::new(py, &r.takeoff_times)?)?;
        rt.append(PyList::new(py, &r.reattach_times)?)?;
    }
    d.set_item("takeoff_times", tt)?;
    d.set_item("reattach_times", rt)?;
    Ok(d)
}

/// Largest Lyapunov exponents for many q at once; see `skimmer.lyapunov`.
#[pyfunction]
#[pyo3(signature = (q, p, transient, beats, d0, threads, args=None, params=None, y0=None))]
#[allow(clippy::too_many_arguments)]
fn lyapunov<'py>(
    py: Python<'py>,
    q: PyReadonlyArray1<'py, f64>,
    p: f64,
    transient: usize,
    beats: usize,
    d0: f64,
    threads: Option<usize>,
    args: Option<&Bound<'py, PyDict>>,
    params: Option<&Bound<'py, PyDict>>,
    y0: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut setup = sim_setup(args, params)?;
    setup.y0 = y0;
    let qs = q.as_slice()?.to_vec();
    let res = interruptible(py, |cancel| {
        crate::analysis::lyapunov_batch(&setup, &qs, p, transient, beats, d0, threads, cancel)
    })?;
    let d = PyDict::new(py);
    d.set_item("q", qs.into_pyarray(py))?;
    d.set_item("exponent", column(py, &res, |l| l.exponent))?;
    d.set_item("beats", column(py, &res, |l| l.beats as i64))?;
    d.set_item("broke", column(py, &res, |l| l.broke))?;
    Ok(d)
}
