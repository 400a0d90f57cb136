//! N envs of one task config stepped together over a fixed pool of worker threads.
//!
//! Every env owns its random stream (env i is seeded `seed + i`), and envs never interact, so
//! results are bit-identical for any thread count and any partition of the batch.

use crate::env::config::TaskConfig;
use crate::env::environment::{Env, StartState};
use crate::env::info::StepInfo;
use crate::env::obs::OBS_DIM;
use crate::env::snapshot::{EnvSnapshot, Phase};
use crate::error::{ConfigError, SimError};
use crate::pool::{available_threads, Never, Pool, Stop, MAX_THREADS};
use crate::spread::{Chooser, Way};
use std::sync::Mutex;
use std::time::Instant;

/// What happens to an env whose episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AutoReset {
    /// gymnasium's default: the next step resets it (its action is ignored, reward 0).
    NextStep,
    /// Reset in the same step; the final observation is reported separately (SB3's way).
    SameStep,
    /// Never; stepping an ended env is an error.
    Disabled,
}

impl AutoReset {
    /// The mode named `"next_step"`, `"same_step"` or `"disabled"` (gymnasium's spelling).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "next_step" => Some(AutoReset::NextStep),
            "same_step" => Some(AutoReset::SameStep),
            "disabled" => Some(AutoReset::Disabled),
            _ => None,
        }
    }

    /// The inverse of [`AutoReset::from_name`].
    pub fn name(self) -> &'static str {
        match self {
            AutoReset::NextStep => "next_step",
            AutoReset::SameStep => "same_step",
            AutoReset::Disabled => "disabled",
        }
    }
}

/// One env's outcome of a batch step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Record {
    pub obs: [f32; OBS_DIM],
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    /// The env was reset during this step (NextStep: instead of stepping; SameStep: after it).
    pub reset: bool,
    /// SameStep only: the observation the ended episode finished on.
    pub final_obs: [f32; OBS_DIM],
    /// The info that goes with `obs`: the step's, or that of the reset state (`beat` 0) when
    /// the env was reset in this step.
    pub info: StepInfo,
    /// SameStep only: the info of the step that ended the episode.
    pub final_info: StepInfo,
}

/// The most envs one batch may hold (more would be a typo). Each env holds its own config,
/// model, state buffers and record: kilobytes, not bytes, so 2^20 envs are gigabytes.
pub const MAX_ENVS: usize = 1 << 20;

/// Chunks per thread in a batch step (see `BatchEnv::chunk`).
const CHUNKS_PER_THREAD: usize = 16;

/// The fewest envs in a chunk: handing a chunk to another thread costs about a wake-up (tens of
/// µs, and a scheduler slice when another process keeps that core busy), a few envs' steps, so
/// a batch of at most this many envs runs on the calling thread alone.
const MIN_CHUNK: usize = 8;

/// A batch of envs.
pub struct BatchEnv {
    envs: Vec<Env>,
    records: Vec<Record>,
    /// Second buffers of the same length: a step or reset writes here and swaps them in only if
    /// every env succeeded, so a failure leaves the whole batch as it was (and costs no
    /// allocation).
    staged: Vec<Env>,
    staged_records: Vec<Record>,
    pool: Pool,
    autoreset: AutoReset,
    /// Successful steps since the batch was built: a caller whose own bookkeeping may have been
    /// cut short (Ctrl-C raised as a step returns) tells from it whether the step happened.
    steps: u64,
    /// Whether a step spreads over the workers or runs on the calling thread (`crate::spread`).
    chooser: Chooser,
    /// The workers that helped with the last step or reset.
    helpers: usize,
}

/// The memory one env costs a batch: the env and its record, each twice (the second buffers
/// that make a step all or nothing). Heap memory: none (no field of an env allocates).
pub fn bytes_per_env() -> usize {
    2 * (std::mem::size_of::<Env>() + std::mem::size_of::<Record>())
}

/// A vector of `n` copies of `v`, or an error (not an abort) when memory runs out.
fn filled<V: Clone>(what: &str, n: usize, v: V) -> Result<Vec<V>, ConfigError> {
    let mut out = Vec::new();
    out.try_reserve_exact(n).map_err(|_| {
        ConfigError::invalid(
            "n_envs",
            n,
            &format!("cannot allocate {what} for {n} envs (out of memory)"),
        )
    })?;
    out.resize(n, v);
    Ok(out)
}

impl BatchEnv {
    /// `n` envs of `cfg` on `threads` workers (`None`: all available cores).
    pub fn new(
        cfg: TaskConfig,
        n: usize,
        threads: Option<usize>,
        autoreset: AutoReset,
    ) -> Result<Self, ConfigError> {
        if n == 0 || n > MAX_ENVS {
            return Err(ConfigError::invalid(
                "n_envs",
                n,
                &format!("must lie in [1, {MAX_ENVS}]"),
            ));
        }
        if let Some(t) = threads {
            if t == 0 || t > MAX_THREADS {
                return Err(ConfigError::invalid(
                    "threads",
                    t,
                    &format!("must lie in [1, {MAX_THREADS}]"),
                ));
            }
        }
        let env = Env::new(cfg)?;
        let pool = Pool::new(threads).map_err(|e| {
            ConfigError::invalid("threads", threads.unwrap_or_else(available_threads), &e)
        })?;
        Ok(BatchEnv {
            envs: filled("the envs", n, env.clone())?,
            staged: filled("the envs", n, env)?,
            records: filled("the records", n, Record::default())?,
            staged_records: filled("the records", n, Record::default())?,
            pool,
            autoreset,
            steps: 0,
            chooser: Chooser::default(),
            helpers: 0,
        })
    }

    pub fn len(&self) -> usize {
        self.envs.len()
    }
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }
    pub fn threads(&self) -> usize {
        self.pool.threads()
    }
    pub fn autoreset(&self) -> AutoReset {
        self.autoreset
    }
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }
    /// The pieces a step or reset is split into (1: the calling thread does it alone).
    pub fn chunks(&self) -> usize {
        self.envs.len().div_ceil(self.chunk())
    }

    /// The worker threads that helped with the last step or reset (0: the calling thread did
    /// it alone, as it does for a batch of at most one chunk).
    pub fn helpers_of_last_job(&self) -> usize {
        self.helpers
    }

    /// The running cost per env of a step on the calling thread alone and of one spread over the
    /// workers, in nanoseconds (`None` until timed; see `crate::spread`).
    pub fn step_costs(&self) -> (Option<f64>, Option<f64>) {
        self.chooser.costs()
    }

    /// Successful [`BatchEnv::step`]s since the batch was built.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The records of the last `step` / `reset`.
    pub fn records(&self) -> &[Record] {
        &self.records
    }

    /// Restores every env from `snaps` (one per env); each is checked against its env first, and
    /// on any error no env changes.
    pub fn restore(&mut self, snaps: &[EnvSnapshot]) -> Result<(), SimError> {
        if snaps.len() != self.envs.len() {
            return Err(SimError::Input(format!(
                "{} states for {} envs",
                snaps.len(),
                self.envs.len()
            )));
        }
        for (i, (env, s)) in self.envs.iter().zip(snaps).enumerate() {
            env.check_snapshot(s)
                .map_err(|e| SimError::Input(format!("state {i}: {e}")))?;
            // A same-step batch resets an env in the step that ends its episode, so it never
            // holds an ended one (and could not step it).
            if self.autoreset == AutoReset::SameStep && s.phase == Phase::Ended {
                return Err(SimError::Input(format!(
                    "state {i}: its episode has ended (a state taken between an episode's end and \
                     its autoreset); this batch resets envs in the step that ends them, so it \
                     cannot continue it: restore a state of a running or fresh env, or reset"
                )));
            }
        }
        for (env, s) in self.envs.iter_mut().zip(snaps) {
            env.restore(s)?;
        }
        Ok(())
    }

    /// A chunk size that gives each thread several pieces (the envs' costs differ: chaos), the
    /// threads claiming them in turn, so the last one finishes at most a chunk after the others.
    fn chunk(&self) -> usize {
        self.envs
            .len()
            .div_ceil(self.threads() * CHUNKS_PER_THREAD)
            .max(MIN_CHUNK)
    }

    /// Runs `f` on every (env, record) pair of the staged copies, in parallel chunks or on the
    /// calling thread alone (`crate::spread`: a `timed` call, a step, is timed for the choice),
    /// then swaps the copies in if every call succeeded.
    fn transact(
        &mut self,
        timed: bool,
        f: impl Fn(usize, &mut Env, &mut Record) -> Result<(), SimError> + Sync,
    ) -> Result<(), SimError> {
        let chunk = self.chunk();
        let n = self.envs.len();
        // A choice only where there is one: several threads and several chunks.
        let choosable = self.threads() > 1 && n > chunk;
        let way = match (choosable, timed) {
            (false, _) => Way::Spread,
            (true, true) => self.chooser.choose(),
            (true, false) => self.chooser.best(),
        };
        let t0 = Instant::now();
        let live = &self.envs;
        // The error of the lowest chunk (the one a sequential loop would meet first), so which
        // thread failed first does not decide what the caller sees.
        let first: Mutex<Option<(usize, SimError)>> = Mutex::new(None);
        // Each thread copies its chunk's envs into the staging buffer, then steps the copies.
        let run = |c: usize, staged: &mut [Env], recs: &mut [Record]| {
            let lo = c * chunk;
            staged.clone_from_slice(&live[lo..lo + staged.len()]);
            for (j, (env, rec)) in staged.iter_mut().zip(recs.iter_mut()).enumerate() {
                if let Err(e) = f(lo + j, env, rec) {
                    let mut g = first.lock().unwrap_or_else(|p| p.into_inner());
                    if g.as_ref().is_none_or(|(k, _)| c < *k) {
                        *g = Some((c, e));
                    }
                    return;
                }
            }
        };
        match way {
            Way::Spread => {
                self.pool
                    .for_chunks(&mut self.staged, &mut self.staged_records, chunk, &run)
                    .map_err(SimError::Input)?;
                self.helpers = self.pool.helpers_of_last_job();
            }
            Way::Alone => {
                let pieces = self.staged.chunks_mut(chunk);
                for (c, (a, b)) in pieces
                    .zip(self.staged_records.chunks_mut(chunk))
                    .enumerate()
                {
                    run(c, a, b);
                }
                self.helpers = 0;
            }
        }
        if let Some((_, e)) = first.into_inner().unwrap_or_else(|p| p.into_inner()) {
            return Err(e);
        }
        if choosable && timed {
            self.chooser
                .record(way, t0.elapsed().as_nanos() as f64 / n as f64);
        }
        std::mem::swap(&mut self.envs, &mut self.staged);
        std::mem::swap(&mut self.records, &mut self.staged_records);
        Ok(())
    }

    /// Resets every env: env i is seeded `seed + i` (wrapping), or continues its stream when
    /// `seed` is `None`. `starts[i]` (if given) fixes parts of env i's start state. On error no
    /// env changes.
    pub fn reset(
        &mut self,
        seed: Option<u64>,
        starts: Option<&[StartState]>,
    ) -> Result<(), SimError> {
        if let Some(s) = starts {
            if s.len() != self.envs.len() {
                return Err(SimError::Input(format!(
                    "{} start states for {} envs",
                    s.len(),
                    self.envs.len()
                )));
            }
        }
        self.transact(false, |i, env, rec| {
            let start = starts.map_or(StartState::default(), |s| s[i]);
            let obs = env.reset(seed.map(|s| s.wrapping_add(i as u64)), &start)?;
            *rec = Record {
                obs,
                reset: true,
                info: env.reset_info(),
                ..Default::default()
            };
            Ok(())
        })
    }

    /// Steps every env with its row of `actions` (length 2·N, row-major). Bad actions (NaN,
    /// inf) and, with autoreset disabled, ended or unreset envs are refused before any env
    /// moves.
    pub fn step(&mut self, actions: &[f64]) -> Result<(), SimError> {
        self.step_until(actions, &Never)
    }

    /// [`BatchEnv::step`], stopping with [`SimError::Interrupted`] when `stop` says so (asked
    /// before each env's step and at the integrator's polls inside it); no env changes then.
    pub fn step_until(&mut self, actions: &[f64], stop: &dyn Stop) -> Result<(), SimError> {
        let n = self.envs.len();
        if actions.len() != 2 * n {
            return Err(SimError::Action(format!(
                "expected {} action values ({n} envs × 2), got {}",
                2 * n,
                actions.len()
            )));
        }
        if let Some(k) = actions.iter().position(|a| !a.is_finite()) {
            return Err(SimError::Action(format!(
                "actions[{}, {}] = {} is not finite (actions must be finite numbers in [-1, 1])",
                k / 2,
                k % 2,
                actions[k]
            )));
        }
        for (i, env) in self.envs.iter().enumerate() {
            match (env.phase(), self.autoreset) {
                (Phase::NeedsReset, _) => {
                    return Err(SimError::State(format!(
                        "env {i}: step() called before reset()"
                    )))
                }
                (Phase::Ended, AutoReset::Disabled) | (Phase::Ended, AutoReset::SameStep) => {
                    return Err(SimError::State(format!(
                        "env {i}: step() called after its episode ended; call reset()"
                    )))
                }
                _ => {}
            }
        }
        let mode = self.autoreset;
        self.transact(true, |i, env, rec| {
            if stop.stop() {
                return Err(SimError::Interrupted);
            }
            *rec = step_one(env, [actions[2 * i], actions[2 * i + 1]], mode, stop)?;
            Ok(())
        })?;
        self.steps += 1;
        Ok(())
    }
}

fn step_one(
    env: &mut Env,
    action: [f64; 2],
    mode: AutoReset,
    stop: &dyn Stop,
) -> Result<Record, SimError> {
    if env.phase() == Phase::Ended && mode == AutoReset::NextStep {
        let obs = env.reset(None, &StartState::default())?;
        return Ok(Record {
            obs,
            reset: true,
            info: env.reset_info(),
            ..Default::default()
        });
    }
    let r = env.step_until(action, stop)?;
    let mut rec = Record {
        obs: r.obs,
        reward: r.reward,
        terminated: r.terminated,
        truncated: r.truncated,
        info: r.info,
        ..Default::default()
    };
    if mode == AutoReset::SameStep && (r.terminated || r.truncated) {
        rec.final_obs = r.obs;
        rec.final_info = r.info;
        rec.obs = env.reset(None, &StartState::default())?;
        rec.info = env.reset_info();
        rec.reset = true;
    }
    Ok(rec)
}
