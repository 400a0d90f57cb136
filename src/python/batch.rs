//! `skimmer._core.BatchEnv`: numpy in, numpy out, GIL released while stepping. Every array
//! handed to Python is freshly allocated, so no caller ever sees a buffer change under it (SB3
//! keeps `_last_obs`).

use std::path::PathBuf;

use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use super::convert::{
    config_dict, count_arg, info_columns, model_constants, obs_matrix, read_actions_into,
    state_dict,
};
use super::env::{load_config, PyActionMap};
use super::errors::{config_err, guard, lock, lock_anew, sim_err};
use super::interrupt::{detach, SignalStop};
use crate::batch::{AutoReset, BatchEnv, Record};
use crate::env::{EnvSnapshot, StartState};
use crate::exclusive::{Exclusive, Held};
use crate::TaskConfig;

fn column<'py, T: numpy::Element>(
    py: Python<'py>,
    recs: &[Record],
    f: impl Fn(&Record) -> T,
) -> Bound<'py, PyArray1<T>> {
    recs.iter().map(f).collect::<Vec<T>>().into_pyarray(py)
}

fn infos<'py>(py: Python<'py>, recs: &[Record]) -> PyResult<Bound<'py, PyDict>> {
    info_columns(py, recs, |r: &Record| &r.info)
}

#[pyclass(name = "BatchEnv", module = "skimmer._core", frozen)]
pub struct PyBatchEnv {
    /// What the batch was built from, which no call changes (read without the lock).
    config: TaskConfig,
    n_envs: usize,
    threads: usize,
    autoreset: AutoReset,
    /// The envs; one call at a time (see `crate::exclusive`).
    live: Exclusive<Live>,
}

struct Live {
    inner: BatchEnv,
    /// The actions of the step being taken, copied out of the caller's array before the GIL is
    /// released (another Python thread could write that array meanwhile); reused, so a step
    /// allocates nothing for it.
    actions: Vec<f64>,
}

const BATCH: &str = "BatchEnv";

impl PyBatchEnv {
    fn build(
        config: TaskConfig,
        n_envs: usize,
        threads: Option<usize>,
        autoreset: AutoReset,
    ) -> PyResult<Self> {
        let live = Live::build(&config, n_envs, threads, autoreset)?;
        Ok(PyBatchEnv {
            config,
            n_envs,
            threads: live.inner.threads(),
            autoreset,
            live: Exclusive::new(live),
        })
    }

    fn lock(&self) -> PyResult<Held<'_, Live>> {
        lock(&self.live, BATCH)
    }

    /// The batch for a call that sets every env's whole state (see `lock_anew`).
    fn lock_anew(&self) -> PyResult<Held<'_, Live>> {
        lock_anew(&self.live, BATCH, || {
            Live::build(
                &self.config,
                self.n_envs,
                Some(self.threads),
                self.autoreset,
            )
        })
    }
}

impl Live {
    fn build(
        config: &TaskConfig,
        n_envs: usize,
        threads: Option<usize>,
        autoreset: AutoReset,
    ) -> PyResult<Self> {
        Ok(Live {
            inner: BatchEnv::new(config.clone(), n_envs, threads, autoreset).map_err(config_err)?,
            actions: Vec::new(),
        })
    }
}

fn autoreset_mode(name: &str) -> PyResult<AutoReset> {
    AutoReset::from_name(name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "autoreset must be \"next_step\", \"same_step\" or \"disabled\", got {name:?}"
        ))
    })
}

pub(crate) fn optional_column(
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

/// Every env's state as bytes (see `Env.get_state`).
fn states<'py>(py: Python<'py>, batch: &BatchEnv) -> Vec<Bound<'py, PyBytes>> {
    batch
        .envs()
        .iter()
        .map(|e| PyBytes::new(py, &e.snapshot().to_bytes()))
        .collect()
}

/// `set_state`'s bytes as snapshots; `ValueError` naming the first bad one.
fn snapshots(states: &[Vec<u8>]) -> PyResult<Vec<EnvSnapshot>> {
    states
        .iter()
        .enumerate()
        .map(|(i, b)| {
            EnvSnapshot::from_bytes(b)
                .map_err(|e| crate::error::SimError::Input(format!("state {i}: {e}")))
        })
        .collect::<Result<_, _>>()
        .map_err(sim_err)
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
        n_envs: &Bound<'_, PyAny>,
        overrides: Option<&Bound<'_, PyDict>>,
        config_path: Option<PathBuf>,
        threads: Option<&Bound<'_, PyAny>>,
        autoreset: &str,
    ) -> PyResult<Self> {
        let n_envs = count_arg("n_envs", n_envs)?;
        let threads = threads.map(|t| count_arg("threads", t)).transpose()?;
        let cfg = load_config(task, overrides, config_path)?;
        PyBatchEnv::build(cfg, n_envs, threads, autoreset_mode(autoreset)?)
    }

    #[getter]
    fn num_envs(slf: &Bound<'_, Self>) -> PyResult<usize> {
        Ok(slf.get().n_envs)
    }
    #[getter]
    fn threads(slf: &Bound<'_, Self>) -> PyResult<usize> {
        Ok(slf.get().threads)
    }

    /// Resets all envs (env i seeded `seed + i`); optional per-env start arrays (SI).
    #[pyo3(signature = (seed=None, y=None, ydot=None, xdot=None, x=None))]
    fn reset<'py>(
        slf: &Bound<'py, Self>,
        seed: Option<u64>,
        y: Option<PyReadonlyArray1<'py, f64>>,
        ydot: Option<PyReadonlyArray1<'py, f64>>,
        xdot: Option<PyReadonlyArray1<'py, f64>>,
        x: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyDict>)> {
        let py = slf.py();
        let mut this = slf.get().lock_anew()?;
        let n = this.inner.len();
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
        let inner = &mut this.inner;
        guard(|| detach(py, || inner.reset(seed, starts.as_deref())).map_err(sim_err))?;
        let recs = this.inner.records();
        Ok((
            obs_matrix(py, recs.iter().map(|r| r.obs))?,
            infos(py, recs)?,
        ))
    }

    /// Steps every env with `actions` of shape (n_envs, 2).
    fn step<'py>(slf: &Bound<'py, Self>, actions: &Bound<'py, PyAny>) -> PyResult<BatchStep<'py>> {
        let py = slf.py();
        let mut guarded = slf.get().lock()?;
        let this = &mut *guarded;
        let n = this.inner.len();
        this.actions.clear();
        read_actions_into(actions, "actions", &[n, 2], &mut this.actions)?;
        let (inner, flat) = (&mut this.inner, &this.actions);
        let stop = SignalStop::new();
        guard(|| detach(py, || inner.step_until(flat, &stop)).map_err(|e| stop.error(e)))?;
        step_tuple(py, &this.inner)
    }

    /// What the last successful `step` returned, rebuilt from the batch's records (for a caller
    /// whose step was interrupted as it returned: see `steps`).
    fn last_step<'py>(slf: &Bound<'py, Self>) -> PyResult<BatchStep<'py>> {
        step_tuple(slf.py(), &slf.get().lock()?.inner)
    }

    /// Successful steps since the batch was built.
    #[getter]
    fn steps(slf: &Bound<'_, Self>) -> PyResult<u64> {
        Ok(slf.get().lock()?.inner.steps())
    }

    /// Every env's exact state (bytes each; see `Env.get_state`).
    fn get_state<'py>(slf: &Bound<'py, Self>) -> PyResult<Vec<Bound<'py, PyBytes>>> {
        Ok(states(slf.py(), &slf.get().lock()?.inner))
    }

    /// Restores `get_state()`; on a bad state (or count) no env changes.
    fn set_state(slf: &Bound<'_, Self>, states: Vec<Vec<u8>>) -> PyResult<()> {
        let snaps = snapshots(&states)?;
        slf.get()
            .lock_anew()?
            .inner
            .restore(&snaps)
            .map_err(sim_err)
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
        let ctor = slf.get_type().getattr("_restore")?;
        let me = slf.get();
        Ok((
            ctor,
            (
                me.config.to_toml_string(),
                me.n_envs,
                me.threads,
                me.autoreset.name(),
                states(py, &me.lock()?.inner),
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
        let me = PyBatchEnv::build(cfg, n_envs, Some(threads), autoreset_mode(autoreset)?)?;
        me.lock()?
            .inner
            .restore(&snapshots(&states)?)
            .map_err(sim_err)?;
        Ok(me)
    }

    /// SI state of env `i`.
    fn state<'py>(slf: &Bound<'py, Self>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        let this = slf.get().lock()?;
        let env = this.inner.envs().get(i).ok_or_else(|| {
            PyValueError::new_err(format!(
                "env index {i} out of range (n_envs = {})",
                this.inner.len()
            ))
        })?;
        state_dict(slf.py(), env.state())
    }

    #[getter]
    fn constants<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        model_constants(slf.py(), slf.get().lock()?.inner.envs()[0].model())
    }

    #[getter]
    fn config<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        config_dict(slf.py(), &slf.get().config)
    }

    /// The batch's action ↔ (q, p) map (every env has the same config).
    #[getter]
    fn action_map(slf: &Bound<'_, Self>) -> PyResult<PyActionMap> {
        Ok(PyActionMap {
            limits: slf.get().config.action.clone(),
        })
    }
}

/// The tuple a batch step returns, from the batch's current records.
fn step_tuple<'py>(py: Python<'py>, batch: &BatchEnv) -> PyResult<BatchStep<'py>> {
    let recs = batch.records();
    let same_step = batch.autoreset() == AutoReset::SameStep;
    let final_obs = if same_step {
        Some(obs_matrix(py, recs.iter().map(|r| r.final_obs))?)
    } else {
        None
    };
    let final_info = if same_step {
        Some(info_columns(py, recs, |r: &Record| &r.final_info)?)
    } else {
        None
    };
    Ok((
        obs_matrix(py, recs.iter().map(|r| r.obs))?,
        column(py, recs, |r| r.reward),
        column(py, recs, |r| r.terminated),
        column(py, recs, |r| r.truncated),
        infos(py, recs)?,
        column(py, recs, |r| r.reset),
        final_obs,
        final_info,
    ))
}
