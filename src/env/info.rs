//! Everything a step reports besides observation and reward, and the one table of its fields
//! that both bindings (single env and batch) emit, so both give the same keys and types.

use crate::error::SimError;
use crate::integrate::{SimState, Stats};
use crate::model::state::{X, XDOT, Y, YDOT};

/// `last_break_time` / `last_reattach_time` before the episode's first such event. A finite
/// number, not NaN or None: infos then compare equal across identical runs (gymnasium's env
/// checker), keep one type at every step (Minari), and fit a float array (the batch).
pub const NO_EVENT_YET: f64 = -1.0;

/// Why the integrator failed on a wingbeat (`info["failure"]`, a number): the wingbeat is then
/// discarded, the state kept as before it, the episode truncated, and `budget_exceeded` set.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[repr(i64)]
pub enum Failure {
    /// The wingbeat was integrated.
    #[default]
    None = 0,
    /// The step or event budget of a wingbeat was spent.
    Budget = 1,
    /// The step size fell below its floor.
    StepUnderflow = 2,
    /// The state became non-finite.
    NonFinite = 3,
}

impl Failure {
    /// The failure an integration error is, `None` for an error that is not the integrator's
    /// failing (an interrupt, bad input): those leave the step as an error.
    pub fn of(e: &SimError) -> Option<Failure> {
        match e {
            SimError::Budget { .. } => Some(Failure::Budget),
            SimError::StepUnderflow { .. } => Some(Failure::StepUnderflow),
            SimError::NonFinite { .. } => Some(Failure::NonFinite),
            _ => None,
        }
    }
}

/// Everything a step reports besides observation and reward (SI units).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepInfo {
    pub t: f64,
    pub x: f64,
    pub xdot: f64,
    pub y: f64,
    pub ydot: f64,
    pub attached: bool,
    /// The lift amplitude and thrust ratio actually applied (after clipping and the cap).
    pub q: f64,
    pub p: f64,
    /// Mechanical work of the wing force on the body during this wingbeat (J).
    pub wing_work: f64,
    /// Wing energy of this wingbeat: ∫|F_wing| dt × wingtip speed (J).
    pub wing_energy: f64,
    /// Wing effort of this wingbeat: ∫|F_wing| dt in units of m g / f.
    pub effort: f64,
    /// Meniscus breaks and re-attachments during this wingbeat.
    pub breaks: u32,
    pub reattaches: u32,
    /// Time of the last break / re-attachment in the episode ([`NO_EVENT_YET`]: none yet).
    pub last_break_time: f64,
    pub last_reattach_time: f64,
    /// Time airborne since the last break (0 while attached).
    pub airborne_time: f64,
    /// Take-off achieved (Takeoff) or horizon reached without a break (Skim).
    pub success: bool,
    /// The integrator failed (step or event budget exceeded, step-size underflow, non-finite
    /// state): the wingbeat is discarded, the state kept as before it, the episode truncated.
    /// `failure` says which.
    pub budget_exceeded: bool,
    /// Why the integrator failed, [`Failure::None`] when it did not.
    pub failure: Failure,
    /// Wingbeats taken in this episode.
    pub beat: u64,
    /// Integrator work in this wingbeat.
    pub stats: Stats,
}

impl StepInfo {
    /// The info of a state no wingbeat has led to yet (a reset): no action, no events.
    pub fn of_state(s: &SimState) -> Self {
        StepInfo {
            t: s.t,
            x: s.u[X],
            xdot: s.u[XDOT],
            y: s.u[Y],
            ydot: s.u[YDOT],
            attached: s.attached(),
            last_break_time: NO_EVENT_YET,
            last_reattach_time: NO_EVENT_YET,
            ..Default::default()
        }
    }
}

/// How a field is read and which dtype it has.
#[derive(Clone, Copy)]
pub enum Getter {
    F64(fn(&StepInfo) -> f64),
    I64(fn(&StepInfo) -> i64),
    Bool(fn(&StepInfo) -> bool),
}

/// One step-info field: its key and its getter.
#[derive(Clone, Copy)]
pub struct Field {
    pub key: &'static str,
    pub get: Getter,
}

/// A [`Field`] keyed by the name of the `StepInfo` field it reads (`field!(F64 x)`; counters
/// widen to i64), or a key with its own getter (`field!(I64 "steps" => |s| …)`), so that no
/// key can drift from its field.
macro_rules! field {
    (F64 $name:ident) => {
        field!(F64 stringify!($name) => |s| s.$name)
    };
    (Bool $name:ident) => {
        field!(Bool stringify!($name) => |s| s.$name)
    };
    (I64 $name:ident) => {
        field!(I64 stringify!($name) => |s| s.$name as i64)
    };
    ($kind:ident $key:expr => $get:expr) => {
        Field {
            key: $key,
            get: Getter::$kind($get),
        }
    };
}

/// Every info key, in order. `last_break_time` / `last_reattach_time` are [`NO_EVENT_YET`]
/// (−1) before the first event; `steps` counts step attempts (accepted + rejected), `rhs_evals` and `events`
/// the integrator's work in the wingbeat; `failure` is [`Failure`]'s number (0: none).
pub const FIELDS: [Field; 23] = [
    field!(F64 t),
    field!(F64 x),
    field!(F64 xdot),
    field!(F64 y),
    field!(F64 ydot),
    field!(Bool attached),
    field!(F64 q),
    field!(F64 p),
    field!(F64 wing_work),
    field!(F64 wing_energy),
    field!(F64 effort),
    field!(I64 breaks),
    field!(I64 reattaches),
    field!(F64 last_break_time),
    field!(F64 last_reattach_time),
    field!(F64 airborne_time),
    field!(Bool success),
    field!(Bool budget_exceeded),
    field!(I64 beat),
    field!(I64 "rhs_evals" => |s| s.stats.rhs_evals as i64),
    field!(I64 "events" => |s| s.stats.events as i64),
    field!(I64 "steps" => |s| (s.stats.steps + s.stats.rejected) as i64),
    field!(I64 "failure" => |s| s.failure as i64),
];
