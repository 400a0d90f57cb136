//! `skimmer._core.Env` (one env) and `skimmer._core.ActionMap` (its action ↔ (q, p) map).

use std::path::PathBuf;

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArray1, PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use super::convert::{
    config_dict, dict_to_table, info_dict, model_constants, obs_array, read_action, state_dict,
};
use super::errors::{config_err, guard, lock, lock_anew, sim_err};
use super::interrupt::{detach, SignalStop};
use crate::env::{Env, EnvSnapshot, StartState};
use crate::exclusive::Exclusive;
use crate::{ActionLimits, TaskConfig};

/// The config an `Env` / `BatchEnv` of `task` is built from (see [`TaskConfig::load`]).
pub(crate) fn load_config(
    task: &str,
    overrides: Option<&Bound<'_, PyDict>>,
    config_path: Option<PathBuf>,
) -> PyResult<TaskConfig> {
    TaskConfig::load(task, config_path.as_deref(), &dict_to_table(overrides)?).map_err(config_err)
}

/// What `__reduce__` returns: the constructor and its (config, state) arguments.
type Reduced<'py> = (Bound<'py, PyAny>, (String, Bound<'py, PyBytes>));

/// What `step` returns to Python: (obs, reward, terminated, truncated, info).
type StepTuple<'py> = (
    Bound<'py, PyArray1<f32>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

/// One skimmer environment (a wingbeat per step). Wrapped by `skimmer.SkimmerEnv`.
#[pyclass(name = "Env", module = "skimmer._core", frozen)]
pub(crate) struct PyEnv {
    /// The resolved config, which no call changes (read without the lock).
    config: TaskConfig,
    /// The env; one call at a time (see `crate::exclusive`).
    env: Exclusive<Env>,
}

const ENV: &str = "Env";

impl PyEnv {
    fn build(config: TaskConfig) -> PyResult<Self> {
        Ok(PyEnv {
            env: Exclusive::new(Env::new(config.clone()).map_err(config_err)?),
            config,
        })
    }

    /// The env for a call that sets its whole state (see `lock_anew`).
    fn lock_anew(&self) -> PyResult<crate::exclusive::Held<'_, Env>> {
        lock_anew(&self.env, ENV, || {
            Env::new(self.config.clone()).map_err(config_err)
        })
    }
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
        PyEnv::build(load_config(task, overrides, config_path)?)
    }

    /// Starts an episode: `(obs, info)`. `y`, `ydot`, `xdot`, `x` (SI) fix the start.
    #[pyo3(signature = (seed=None, y=None, ydot=None, xdot=None, x=None))]
    fn reset<'py>(
        slf: &Bound<'py, Self>,
        seed: Option<u64>,
        y: Option<f64>,
        ydot: Option<f64>,
        xdot: Option<f64>,
        x: Option<f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let py = slf.py();
        let start = StartState { y, ydot, xdot, x };
        let mut env = slf.get().lock_anew()?;
        let inner = &mut *env;
        let obs = guard(|| inner.reset(seed, &start).map_err(sim_err))?;
        Ok((obs_array(py, &obs), info_dict(py, &env.reset_info())?))
    }

    /// Advances one wingbeat: `(obs, reward, terminated, truncated, info)`.
    fn step<'py>(slf: &Bound<'py, Self>, action: &Bound<'py, PyAny>) -> PyResult<StepTuple<'py>> {
        let py = slf.py();
        let a = read_action(action)?;
        let mut env = lock(&slf.get().env, ENV)?;
        let inner = &mut *env;
        let stop = SignalStop::new();
        let r = guard(|| detach(py, || inner.step_until(a, &stop)).map_err(|e| stop.error(e)))?;
        Ok((
            obs_array(py, &r.obs),
            r.reward,
            r.terminated,
            r.truncated,
            info_dict(py, &r.info)?,
        ))
    }

    /// (q, p) that an action maps to (clipped to [-1, 1], then force-capped).
    fn action_to_qp(slf: &Bound<'_, Self>, action: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
        let a = read_action(action)?;
        slf.get().config.action.to_qp(a).map_err(sim_err)
    }

    /// The env's action ↔ (q, p) map.
    #[getter]
    fn action_map(slf: &Bound<'_, Self>) -> PyResult<PyActionMap> {
        Ok(PyActionMap {
            limits: slf.get().config.action.clone(),
        })
    }

    /// The SI state: dict with t, x, xdot, y, ydot, attached.
    fn state<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        state_dict(slf.py(), lock(&slf.get().env, ENV)?.state())
    }

    /// The env's whole dynamical state and random stream as bytes (see `set_state`).
    fn get_state<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyBytes>> {
        Ok(PyBytes::new(
            slf.py(),
            &lock(&slf.get().env, ENV)?.snapshot().to_bytes(),
        ))
    }

    /// Restores a `get_state()`: the next steps are bit-identical to the original's.
    fn set_state(slf: &Bound<'_, Self>, state: &[u8]) -> PyResult<()> {
        let snap = EnvSnapshot::from_bytes(state).map_err(sim_err)?;
        slf.get().lock_anew()?.restore(&snap).map_err(sim_err)
    }

    /// Pickling (and `copy.deepcopy`): the resolved config and the exact state.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        let ctor = slf.get_type().getattr("_restore")?;
        let me = slf.get();
        let state = PyBytes::new(slf.py(), &lock(&me.env, ENV)?.snapshot().to_bytes());
        Ok((ctor, (me.config.to_toml_string(), state)))
    }

    /// Rebuilds an env from `__reduce__`'s parts.
    #[staticmethod]
    fn _restore(config: &str, state: &[u8]) -> PyResult<Self> {
        let cfg = TaskConfig::from_toml_str(config, &toml::Table::new()).map_err(config_err)?;
        let me = PyEnv::build(cfg)?;
        let snap = EnvSnapshot::from_bytes(state).map_err(sim_err)?;
        lock(&me.env, ENV)?.restore(&snap).map_err(sim_err)?;
        Ok(me)
    }

    /// The whole config as nested dicts.
    #[getter]
    fn config<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        config_dict(slf.py(), &slf.get().config)
    }

    /// Derived constants: H, F, m g, 2πfH, c_min, period, rest height, static threshold, ….
    #[getter]
    fn constants<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        model_constants(slf.py(), lock(&slf.get().env, ENV)?.model())
    }
}

/// A task's action ↔ (q, p) map (its `[action]` limits), vectorised over leading dimensions.
#[pyclass(name = "ActionMap", module = "skimmer._core", frozen)]
pub(crate) struct PyActionMap {
    pub(crate) limits: ActionLimits,
}

#[pymethods]
impl PyActionMap {
    /// The map of the config `Env(task, overrides, config_path)` would use.
    #[new]
    #[pyo3(signature = (task, overrides=None, config_path=None))]
    fn new(
        task: &str,
        overrides: Option<&Bound<'_, PyDict>>,
        config_path: Option<PathBuf>,
    ) -> PyResult<Self> {
        Ok(PyActionMap {
            limits: load_config(task, overrides, config_path)?.action,
        })
    }

    /// `(q, p)` arrays for actions of shape `(..., 2)` (clipped to [-1, 1], force-capped).
    #[allow(clippy::type_complexity)]
    fn to_qp<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>)> {
        let a = actions.as_array();
        let shape = a.shape();
        if shape.last() != Some(&2) {
            return Err(PyValueError::new_err(format!(
                "actions must have shape (..., 2), got {shape:?}"
            )));
        }
        let lead = shape[..shape.len() - 1].to_vec();
        let flat: Vec<f64> = a.iter().copied().collect();
        let mut q = Vec::with_capacity(flat.len() / 2);
        let mut p = Vec::with_capacity(flat.len() / 2);
        for c in flat.chunks(2) {
            let (qi, pi) = self.limits.to_qp([c[0], c[1]]).map_err(sim_err)?;
            q.push(qi);
            p.push(pi);
        }
        let arr = |v: Vec<f64>| ArrayD::from_shape_vec(IxDyn(&lead), v).map(|a| a.into_pyarray(py));
        Ok((
            arr(q).map_err(|e| PyValueError::new_err(e.to_string()))?,
            arr(p).map_err(|e| PyValueError::new_err(e.to_string()))?,
        ))
    }

    /// float32 actions of shape `(..., 2)` asking for `q`, `p` (same shapes; the inverse of the
    /// linear map, clipped to [-1, 1]; the force cap is not inverted).
    fn to_action<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
        p: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let (qa, pa) = (q.as_array(), p.as_array());
        if qa.shape() != pa.shape() {
            return Err(PyValueError::new_err(format!(
                "q and p must have the same shape, got {:?} and {:?}",
                qa.shape(),
                pa.shape()
            )));
        }
        let mut shape = qa.shape().to_vec();
        shape.push(2);
        let mut out = Vec::with_capacity(2 * qa.len());
        for (&qi, &pi) in qa.iter().zip(pa.iter()) {
            let [a0, a1] = self.limits.to_action(qi, pi);
            out.push(a0 as f32);
            out.push(a1 as f32);
        }
        ArrayD::from_shape_vec(IxDyn(&shape), out)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The `[action]` limits as a dict.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        super::convert::to_python(py, &self.limits)
    }
}

/// `state` (bytes of `get_state`) on the random stream `stream`: the seed and position kept, an
/// independent future of the noise. Raises `ValueError` on bytes that are not a state.
#[pyfunction]
pub(crate) fn state_with_stream<'py>(
    py: Python<'py>,
    state: &[u8],
    stream: u64,
) -> PyResult<Bound<'py, PyBytes>> {
    let snap = EnvSnapshot::from_bytes(state).map_err(sim_err)?;
    Ok(PyBytes::new(py, &snap.with_stream(stream).to_bytes()))
}
