//! `skimmer._core.BatchEnv` and `simulate_batch`: numpy in, numpy out, GIL released while
//! stepping. Every array handed to Python is freshly allocated, so no caller ever sees a
//! buffer change under it (SB3 keeps `_last_obs`).

use std::path::PathBuf;

use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use super::{config_err, guard, load_config, model_constants, sim_err, sim_setup, state_dict};
use crate::batch::{AutoReset, BatchEnv, Record};
use crate::env::{EnvSnapshot, StartState, StepInfo, OBS_DIM};
use crate::sim::{simulate_batch as core_simulate_batch, Row};
use crate::TaskConfig;

#[pyclass(name = "BatchEnv", module = "skimmer._core")]
pub struct PyBatchEnv {
    inner: BatchEnv,
}

fn obs_matrix<'py>(
    py: Python<'py>,
    recs: &[Record],
    final_obs: bool,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let mut v = Vec::with_capacity(recs.len() * OBS_DIM);
    for r in recs {
        v.extend_from_slice(if final_obs { &r.final_obs } else { &r.obs });
    }
    v.into_pyarray(py).reshape([recs.len(), OBS_DIM])
}

fn column<'py, T: numpy::Element>(
    py: Python<'py>,
    recs: &[Record],
    f: impl Fn(&Record) -> T,
) -> Bound<'py, PyArray1<T>> {
    recs.iter().map(f).collect::<Vec<T>>().into_pyarray(py)
}

fn infos<'py>(py: Python<'py>, recs: &[Record]) -> PyResult<Bound<'py, PyDict>> {
    info_columns(py, recs, |r| &r.info)
}

/// Info keys by dtype; each group travels as one fresh (keys, n_envs) array, whose rows the
/// Python side hands out as views (two dozen small arrays per step would cost more than
/// stepping a few envs).
const F64_KEYS: [&str; 13] = [
    "t",
    "x",
    "xdot",
    "y",
    "ydot",
    "q",
    "p",
    "wing_work",
    "wing_energy",
    "effort",
    "last_break_time",
    "last_reattach_time",
    "airborne_time",
];
const I64_KEYS: [&str; 6] = [
    "breaks",
    "reattaches",
    "beat",
    "rhs_evals",
    "events",
    "steps",
];
const BOOL_KEYS: [&str; 3] = ["attached", "success", "budget_exceeded"];

fn f64_fields(i: &StepInfo) -> [f64; F64_KEYS.len()] {
    [
        i.t,
        i.x,
        i.xdot,
        i.y,
        i.ydot,
        i.q,
        i.p,
        i.wing_work,
        i.wing_energy,
        i.effort,
        i.last_break_time,
        i.last_reattach_time,
        i.airborne_time,
    ]
}

fn i64_fields(i: &StepInfo) -> [i64; I64_KEYS.len()] {
    [
        i.breaks as i64,
        i.reattaches as i64,
        i.beat as i64,
        i.stats.rhs_evals as i64,
        i.stats.events as i64,
        (i.stats.steps + i.stats.rejected) as i64,
    ]
}

fn bool_fields(i: &StepInfo) -> [bool; BOOL_KEYS.len()] {
    [i.attached, i.success, i.budget_exceeded]
}

/// Scatters each env's fields into a (keys, n) row-major matrix in one pass over the envs.
fn scatter<T: Copy + Default, const K: usize>(
    recs: &[Record],
    fields: impl Fn(&Record) -> [T; K],
) -> Vec<T> {
    let n = recs.len();
    let mut m = vec![T::default(); K * n];
    for (j, r) in recs.iter().enumerate() {
        for (key, v) in fields(r).into_iter().enumerate() {
            m[key * n + j] = v;
        }
    }
    m
}

fn info_columns<'py>(
    py: Python<'py>,
    recs: &[Record],
    get: impl Fn(&Record) -> &StepInfo,
) -> PyResult<Bound<'py, PyDict>> {
    let n = recs.len();
    let f = scatter(recs, |r| f64_fields(get(r)));
    let k = scatter(recs, |r| i64_fields(get(r)));
    let b = scatter(recs, |r| bool_fields(get(r)));
    let d = PyDict::new(py);
    d.set_item("f64_keys", F64_KEYS.to_vec())?;
    d.set_item("f64", f.into_pyarray(py).reshape([F64_KEYS.len(), n])?)?;
    d.set_item("i64_keys", I64_KEYS.to_vec())?;
    d.set_item("i64", k.into_pyarray(py).reshape([I64_KEYS.len(), n])?)?;
    d.set_item("bool_keys", BOOL_KEYS.to_vec())?;
    d.set_item("bool", b.into_pyarray(py).reshape([BOOL_KEYS.len(), n])?)?;
    Ok(d)
}

fn autoreset_mode(name: &str) -> PyResult<AutoReset> {
    AutoReset::from_name(name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "autoreset must be \"next_step\", \"same_step\" or \"disabled\", got {name:?}"
        ))
    })
}

fn optional_column(
    name: &str,
    v: Option<PyReadonlyArray1<'_, f64>>,
    n: usize,
) -> PyResult<Option<Vec<f64>>> {
    match v {
        None => Ok(None),
        Some(a) => {
            let s = a.as_slice()?;
            if s.len() != n {
                return Err(PyValueError::new_err(format!(
                    "`{name}` must have one value per env ({n}), got {}",
                    s.len()
                )));
            }
            Ok(Some(s.to_vec()))
        }
    }
}

/// (obs, rewards, terminated, truncated, infos, reset mask, final obs and final infos (SameStep
/// only, else None)).
type BatchStep<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyDict>,
    Bound<'py, PyArray1<bool>>,
    Option<Bound<'py, PyArray2<f32>>>,
    Option<Bound<'py, PyDict>>,
);

#[pymethods]
impl PyBatchEnv {
    /// `BatchEnv(task, n_envs, overrides=None, config_path=None, threads=None, autoreset="next_step")`.
    #[new]
    #[pyo3(signature = (task, n_envs, overrides=None, config_path=None, threads=None, autoreset="next_step"))]
    fn new(
        task: &str,
        n_envs: usize,
        overrides: Option<&Bound<'_, PyDict>>,
        config_path: Option<PathBuf>,
        threads: Option<usize>,
        autoreset: &str,
    ) -> PyResult<Self> {
        let cfg = load_config(task, overrides, config_path)?;
        let mode = autoreset_mode(autoreset)?;
        Ok(PyBatchEnv {
            inner: BatchEnv::new(cfg, n_envs, threads, mode).map_err(config_err)?,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }
    #[getter]
    fn threads(&self) -> usize {
        self.inner.threads()
    }

    /// Resets all envs (env i seeded `seed + i`); optional per-env start arrays (SI).
    #[pyo3(signature = (seed=None, y=None, ydot=None, xdot=None, x=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        y: Option<PyReadonlyArray1<'py, f64>>,
        ydot: Option<PyReadonlyArray1<'py, f64>>,
        xdot: Option<PyReadonlyArray1<'py, f64>>,
        x: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyDict>)> {
        let n = self.inner.len();
        let cols = [
            optional_column("y", y, n)?,
            optional_column("ydot", ydot, n)?,
            optional_column("xdot", xdot, n)?,
            optional_column("x", x, n)?,
        ];
        let starts: Option<Vec<StartState>> = cols.iter().any(Option::is_some).then(|| {
            (0..n)
                .map(|i| StartState {
                    y: cols[0].as_ref().map(|c| c[i]),
                    ydot: cols[1].as_ref().map(|c| c[i]),
                    xdot: cols[2].as_ref().map(|c| c[i]),
                    x: cols[3].as_ref().map(|c| c[i]),
                })
                .collect()
        });
        let inner = &mut self.inner;
        guard(|| {
            py.detach(|| inner.reset(seed, starts.as_deref()))
                .map_err(sim_err)
        })?;
        let recs = self.inner.records();
        Ok((obs_matrix(py, recs, false)?, infos(py, recs)?))
    }

    /// Steps every env with `actions` of shape (n_envs, 2).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<BatchStep<'py>> {
        let n = self.inner.len();
        let arr: PyReadonlyArray2<'py, f64> = actions.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "actions must be a float array of shape ({n}, 2), got {}",
                actions.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })?;
        if arr.shape() != [n, 2] {
            return Err(PyValueError::new_err(format!(
                "actions must have shape ({n}, 2), got {:?}",
                arr.shape()
            )));
        }
        let flat: Vec<f64> = arr.as_array().iter().copied().collect();
        let inner = &mut self.inner;
        guard(|| py.detach(|| inner.step(&flat)).map_err(sim_err))?;
        let recs = self.inner.records();
        let same_step = self.inner.autoreset() == AutoReset::SameStep;
        let final_obs = if same_step {
            Some(obs_matrix(py, recs, true)?)
        } else {
            None
        };
        let final_info = if same_step {
            Some(info_columns(py, recs, |r| &r.final_info)?)
        } else {
            None
        };
        Ok((
            obs_matrix(py, recs, false)?,
            column(py, recs, |r| r.reward),
            column(py, recs, |r| r.terminated),
            column(py, recs, |r| r.truncated),
            infos(py, recs)?,
            column(py, recs, |r| r.reset),
            final_obs,
            final_info,
        ))
    }

    /// Every env's exact state (bytes each; see `Env.get_state`).
    fn get_state<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyBytes>> {
        self.inner
            .envs()
            .iter()
            .map(|e| PyBytes::new(py, &e.snapshot().to_bytes()))
            .collect()
    }

    /// Restores `get_state()`; on a bad state (or count) no env changes.
    fn set_state(&mut self, states: Vec<Vec<u8>>) -> PyResult<()> {
        if states.len() != self.inner.len() {
            return Err(PyValueError::new_err(format!(
                "{} states for {} envs",
                states.len(),
                self.inner.len()
            )));
        }
        let snaps: Vec<EnvSnapshot> = states
            .iter()
            .map(|b| EnvSnapshot::from_bytes(b))
            .collect::<Result<_, _>>()
            .map_err(sim_err)?;
        for (env, s) in self.inner.envs_mut().iter_mut().zip(&snaps) {
            env.restore(s);
        }
        Ok(())
    }

    /// Pickling (and `copy.deepcopy`): config, size, threads, autoreset mode and exact states.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (String, usize, usize, &'static str, Vec<Bound<'py, PyBytes>>),
    )> {
        let py = slf.py();
        let this = slf.borrow();
        let ctor = slf.get_type().getattr("_restore")?;
        let mode = this.inner.autoreset().name();
        Ok((
            ctor,
            (
                this.inner.envs()[0].config().to_toml_string(),
                this.inner.len(),
                this.inner.threads(),
                mode,
                this.get_state(py),
            ),
        ))
    }

    /// Rebuilds a batch from `__reduce__`'s parts.
    #[staticmethod]
    fn _restore(
        config: &str,
        n_envs: usize,
        threads: usize,
        autoreset: &str,
        states: Vec<Vec<u8>>,
    ) -> PyResult<Self> {
        let cfg = TaskConfig::from_toml_str(config, &toml::Table::new()).map_err(config_err)?;
        let mode = autoreset_mode(autoreset)?;
        let mut b = PyBatchEnv {
            inner: BatchEnv::new(cfg, n_envs, Some(threads), mode).map_err(config_err)?,
        };
        b.set_state(states)?;
        Ok(b)
    }

    /// SI state of env `i`.
    fn state<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        let env = self.inner.envs().get(i).ok_or_else(|| {
            PyValueError::new_err(format!(
                "env index {i} out of range (n_envs = {})",
                self.inner.len()
            ))
        })?;
        state_dict(py, env.state())
    }

    #[getter]
    fn constants<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        model_constants(py, self.inner.envs()[0].model())
    }

    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        super::config_dict(py, self.inner.envs()[0].config())
    }
}

/// Batched open-loop simulation: rows of q / p schedules (shape (B,) or (B, n)) and starts.
#[pyfunction]
#[pyo3(signature = (q, p, n_wingbeats, y0, ydot0, xdot0, threads, legs, r, phi, f, meniscus, rtol, wetted, params, row_f=None, row_r=None, row_phi=None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_batch<'py>(
    py: Python<'py>,
    q: PyReadonlyArray2<'py, f64>,
    p: PyReadonlyArray2<'py, f64>,
    n_wingbeats: usize,
    y0: PyReadonlyArray1<'py, f64>,
    ydot0: PyReadonlyArray1<'py, f64>,
    xdot0: PyReadonlyArray1<'py, f64>,
    threads: Option<usize>,
    legs: u32,
    r: f64,
    phi: f64,
    f: f64,
    meniscus: &str,
    rtol: f64,
    wetted: bool,
    params: Option<&Bound<'py, PyDict>>,
    row_f: Option<PyReadonlyArray1<'py, f64>>,
    row_r: Option<PyReadonlyArray1<'py, f64>>,
    row_phi: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let setup = sim_setup(legs, r, phi, f, meniscus, rtol, wetted, params)?;
    let (qa, pa) = (q.as_array(), p.as_array());
    let b = qa.shape()[0];
    let (y0, ydot0, xdot0) = (y0.as_slice()?, ydot0.as_slice()?, xdot0.as_slice()?);
    if pa.shape()[0] != b || y0.len() != b || ydot0.len() != b || xdot0.len() != b {
        return Err(PyValueError::new_err(format!(
            "q, p, y0, ydot0, xdot0 must all have {b} rows"
        )));
    }
    let row_f = optional_column("f", row_f, b)?;
    let row_r = optional_column("r", row_r, b)?;
    let row_phi = optional_column("phi", row_phi, b)?;
    let rows: Vec<Row> = (0..b)
        .map(|i| Row {
            frequency: row_f.as_ref().map(|c| c[i]),
            r: row_r.as_ref().map(|c| c[i]),
            phi: row_phi.as_ref().map(|c| c[i]),
            q: qa.row(i).to_vec(),
            p: pa.row(i).to_vec(),
            y0: (!y0[i].is_nan()).then_some(y0[i]),
            ydot0: ydot0[i],
            xdot0: xdot0[i],
        })
        .collect();
    let results = guard(|| {
        py.detach(|| core_simulate_batch(&setup, &rows, n_wingbeats, threads))
            .map_err(sim_err)
    })?;
    let mut out: Vec<crate::sim::SimResult> = Vec::with_capacity(b);
    for (i, res) in results.into_iter().enumerate() {
        out.push(res.map_err(|e| PyValueError::new_err(format!("row {i}: {e}")))?);
    }
    let m = n_wingbeats + 1;
    let stack =
        |f: &dyn Fn(&crate::sim::SimResult) -> &Vec<f64>| -> PyResult<Bound<'py, PyArray2<f64>>> {
            let mut v = Vec::with_capacity(b * m);
            for r in &out {
                v.extend_from_slice(f(r));
            }
            v.into_pyarray(py).reshape([b, m])
        };
    let d = PyDict::new(py);
    d.set_item("t", stack(&|r| &r.t)?)?;
    d.set_item("x", stack(&|r| &r.x)?)?;
    d.set_item("xdot", stack(&|r| &r.xdot)?)?;
    d.set_item("y", stack(&|r| &r.y)?)?;
    d.set_item("ydot", stack(&|r| &r.ydot)?)?;
    let mut att = Vec::with_capacity(b * m);
    for r in &out {
        att.extend_from_slice(&r.attached);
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
#[pyo3(signature = (q, p, transient, beats, d0, threads, legs, r, phi, f, meniscus, rtol, wetted, params, y0=None))]
#[allow(clippy::too_many_arguments)]
pub fn lyapunov<'py>(
    py: Python<'py>,
    q: PyReadonlyArray1<'py, f64>,
    p: f64,
    transient: usize,
    beats: usize,
    d0: f64,
    threads: Option<usize>,
    legs: u32,
    r: f64,
    phi: f64,
    f: f64,
    meniscus: &str,
    rtol: f64,
    wetted: bool,
    params: Option<&Bound<'py, PyDict>>,
    y0: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut setup = sim_setup(legs, r, phi, f, meniscus, rtol, wetted, params)?;
    setup.y0 = y0;
    let qs = q.as_slice()?.to_vec();
    let res = guard(|| {
        py.detach(|| crate::analysis::lyapunov_batch(&setup, &qs, p, transient, beats, d0, threads))
            .map_err(sim_err)
    })?;
    let d = PyDict::new(py);
    d.set_item("q", qs.into_pyarray(py))?;
    d.set_item(
        "exponent",
        res.iter()
            .map(|l| l.exponent)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "beats",
        res.iter()
            .map(|l| l.beats as i64)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "broke",
        res.iter()
            .map(|l| l.broke)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    Ok(d)
}
