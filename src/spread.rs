//! Whether a batch step spreads its envs over the pool's workers or steps them on the calling
//! thread alone, chosen from what each way has cost lately.
//!
//! A worker whose core another process keeps busy (torch beside the env, in training) can be
//! descheduled in the middle of its chunk, and the caller then waits up to a scheduler slice for
//! it: beside a busy core, 16–64 envs stepped on two threads ran at 0.75–0.78× of one
//! (`results/bench/busy_neighbour.txt`). So a batch times its steps both ways, takes the way that
//! has cost less per env, and tries the other way once every [`PROBE_EVERY`] steps, so that a
//! neighbour that comes or goes is noticed. The choice moves no result: an env's step is the
//! same whatever thread takes it.

/// One step in this many goes the other way, to keep its cost current.
pub const PROBE_EVERY: u64 = 64;
/// The weight of the newest step in a way's running cost (an exponential moving average): the
/// envs' costs vary from step to step (chaos, resets), a neighbour comes and goes in seconds.
const WEIGHT: f64 = 0.25;

/// How a batch step runs its envs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Way {
    /// On the calling thread, one chunk after another.
    Alone,
    /// Chunks handed to the pool's workers and the calling thread.
    Spread,
}

impl Way {
    fn other(self) -> Way {
        match self {
            Way::Alone => Way::Spread,
            Way::Spread => Way::Alone,
        }
    }
}

/// The running cost of each way, in nanoseconds per env, and which way the next step takes.
#[derive(Debug, Clone, Default)]
pub struct Chooser {
    alone: Option<f64>,
    spread: Option<f64>,
    steps: u64,
}

impl Chooser {
    /// The way of the next step: each way once first (spread, then alone), then the cheaper,
    /// and the other every [`PROBE_EVERY`] steps.
    pub fn choose(&mut self) -> Way {
        self.steps += 1;
        match (self.alone, self.spread) {
            (_, None) => Way::Spread,
            (None, _) => Way::Alone,
            (Some(a), Some(s)) => {
                let best = if a < s { Way::Alone } else { Way::Spread };
                if self.steps.is_multiple_of(PROBE_EVERY) {
                    best.other()
                } else {
                    best
                }
            }
        }
    }

    /// The way that costs less per env now (`Spread` until both have been timed).
    pub fn best(&self) -> Way {
        match (self.alone, self.spread) {
            (Some(a), Some(s)) if a < s => Way::Alone,
            _ => Way::Spread,
        }
    }

    /// A step that went `way` cost `ns_per_env`.
    pub fn record(&mut self, way: Way, ns_per_env: f64) {
        if !(ns_per_env.is_finite() && ns_per_env >= 0.0) {
            return;
        }
        let cost = match way {
            Way::Alone => &mut self.alone,
            Way::Spread => &mut self.spread,
        };
        *cost = Some(match *cost {
            None => ns_per_env,
            Some(old) => old + WEIGHT * (ns_per_env - old),
        });
    }

    /// The running costs (alone, spread), in nanoseconds per env.
    pub fn costs(&self) -> (Option<f64>, Option<f64>) {
        (self.alone, self.spread)
    }
}
