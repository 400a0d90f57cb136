//! A byte encoding of [`EnvSnapshot`], for pickling and exact replay across processes.
//!
//! Layout (little endian): magic `SKS3`, the config fingerprint (u64), t, the 5 state
//! components, the step suggestion h and the two half-strokes' remembered first steps (f64), mode code (u8) and fast flag (u8), beat (u64), phase (u8), last break and last
//! re-attachment (f64, NaN = none), then the ChaCha8 stream: seed (32 bytes), stream (u64) and
//! word position (u128), the domain factors (3 f64), the last commanded q (f64) and the last
//! observation (4 f32). Nothing else is needed for the next steps to be bit-identical;
//! [`crate::env::Env::check_snapshot`] decides whether a decoded state is one its env could have
//! produced.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::SimError;
use crate::integrate::SimState;
use crate::model::contact::{Level, Mode};
use crate::model::forces::Branch;

/// Where an env is in its episode life cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    NeedsReset,
    Running,
    Ended,
}

/// The whole restorable state of an env (for exact replay).
#[derive(Debug, Clone, PartialEq)]
pub struct EnvSnapshot {
    /// The fingerprint of the config of the env it came from (it restores only into such an env).
    pub fingerprint: u64,
    /// The episode's domain factors (σ, r, mass), the last commanded q, the last observation.
    pub factors: [f64; 3],
    pub prev_q: f64,
    pub prev_obs: [f32; 4],
    pub sim: SimState,
    pub rng: ChaCha8Rng,
    pub beat: u64,
    pub phase: Phase,
    pub last_break: Option<f64>,
    pub last_reattach: Option<f64>,
}

/// Byte offsets of the fields, for tools that edit one of them (the fuzz targets, tests).
pub mod at {
    pub const FINGERPRINT: usize = 4;
    pub const T: usize = 12;
    /// The 5 state components, 8 bytes each.
    pub const U: usize = 20;
    pub const H: usize = 60;
    /// The two half-strokes' remembered first steps.
    pub const H_STRETCH: usize = 68;
    pub const MODE: usize = 84;
    pub const FAST: usize = 85;
    pub const BEAT: usize = 86;
    pub const PHASE: usize = 94;
    pub const LAST_BREAK: usize = 95;
    pub const LAST_REATTACH: usize = 103;
    pub const RNG_SEED: usize = 111;
    pub const RNG_STREAM: usize = 143;
    pub const RNG_WORD_POS: usize = 151;
    /// The 3 domain factors.
    pub const FACTORS: usize = 167;
    pub const PREV_Q: usize = 191;
    /// The 4 float32 values of the last observation.
    pub const PREV_OBS: usize = 199;
}

const MAGIC: &[u8; 4] = b"SKS3";
/// Encoded length in bytes.
pub const LEN: usize = 4 + 8 + 9 * 8 + 2 + 8 + 1 + 2 * 8 + 32 + 8 + 16 + 4 * 8 + 4 * 4;

fn mode_code(m: Mode) -> u8 {
    match m {
        Mode::Free(Branch::Below) => 0,
        Mode::Free(Branch::Lower) => 1,
        Mode::Free(Branch::Upper) => 2,
        Mode::Free(Branch::Above) => 3,
        Mode::Sliding(Level::MinusH) => 4,
        Mode::Sliding(Level::Zero) => 5,
        Mode::Airborne => 6,
    }
}

fn mode_of(c: u8) -> Option<Mode> {
    Some(match c {
        0 => Mode::Free(Branch::Below),
        1 => Mode::Free(Branch::Lower),
        2 => Mode::Free(Branch::Upper),
        3 => Mode::Free(Branch::Above),
        4 => Mode::Sliding(Level::MinusH),
        5 => Mode::Sliding(Level::Zero),
        6 => Mode::Airborne,
        _ => return None,
    })
}

impl EnvSnapshot {
    /// The same state on the random stream `stream` (seed and position kept): an independent
    /// future of the noise, e.g. for a planner's candidates.
    pub fn with_stream(mut self, stream: u64) -> Self {
        let pos = self.rng.get_word_pos();
        self.rng.set_stream(stream);
        self.rng.set_word_pos(pos);
        self
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(LEN);
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&self.fingerprint.to_le_bytes());
        b.extend_from_slice(&self.sim.t.to_le_bytes());
        for v in self.sim.u {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&self.sim.h.to_le_bytes());
        for v in self.sim.h_stretch {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.push(mode_code(self.sim.mode));
        b.push(self.sim.fast as u8);
        b.extend_from_slice(&self.beat.to_le_bytes());
        b.push(match self.phase {
            Phase::NeedsReset => 0,
            Phase::Running => 1,
            Phase::Ended => 2,
        });
        b.extend_from_slice(&self.last_break.unwrap_or(f64::NAN).to_le_bytes());
        b.extend_from_slice(&self.last_reattach.unwrap_or(f64::NAN).to_le_bytes());
        b.extend_from_slice(&self.rng.get_seed());
        b.extend_from_slice(&self.rng.get_stream().to_le_bytes());
        b.extend_from_slice(&self.rng.get_word_pos().to_le_bytes());
        for v in self.factors {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&self.prev_q.to_le_bytes());
        for v in self.prev_obs {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b
    }

    pub fn from_bytes(b: &[u8]) -> Result<Self, SimError> {
        let bad = |why: &str| SimError::Input(format!("not a skimmer env state: {why}"));
        if b.starts_with(b"SKS1") {
            return Err(bad(
                "a state of an older skimmer version (SKS1, no config fingerprint)",
            ));
        }
        if b.starts_with(b"SKS2") {
            return Err(bad(
                "a state of a v0 env (SKS2): v1 envs integrate another step sequence, so a v0 \
                 state has no v1 future; start a new episode",
            ));
        }
        if b.len() != LEN || &b[..4] != MAGIC {
            return Err(bad(&format!(
                "expected {LEN} bytes starting with SKS3, got {} bytes",
                b.len()
            )));
        }
        let fingerprint = u64::from_le_bytes(b[4..12].try_into().expect("8 bytes"));
        let mut at = 12;
        let mut f64_ = || {
            let v = f64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"));
            at += 8;
            v
        };
        let t = f64_();
        let mut u = [0.0; 5];
        for v in &mut u {
            *v = f64_();
        }
        let h = f64_();
        let h_stretch = [f64_(), f64_()];
        let mode = mode_of(b[at]).ok_or_else(|| bad("mode code"))?;
        let fast = b[at + 1] != 0;
        at += 2;
        let beat = u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"));
        at += 8;
        let phase = match b[at] {
            0 => Phase::NeedsReset,
            1 => Phase::Running,
            2 => Phase::Ended,
            _ => return Err(bad("phase code")),
        };
        at += 1;
        let opt = |v: f64| (!v.is_nan()).then_some(v);
        let lb = f64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"));
        let lr = f64::from_le_bytes(b[at + 8..at + 16].try_into().expect("8 bytes"));
        at += 16;
        let seed: [u8; 32] = b[at..at + 32].try_into().expect("32 bytes");
        at += 32;
        let stream = u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"));
        at += 8;
        let word_pos = u128::from_le_bytes(b[at..at + 16].try_into().expect("16 bytes"));
        at += 16;
        let mut factors = [0.0; 3];
        for f in &mut factors {
            *f = f64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"));
            at += 8;
        }
        let prev_q = f64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"));
        at += 8;
        let mut prev_obs = [0.0f32; 4];
        for o in &mut prev_obs {
            *o = f32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"));
            at += 4;
        }
        debug_assert_eq!(at, LEN);
        if !(t.is_finite()
            && u.iter().all(|v| v.is_finite())
            && h.is_finite()
            && h_stretch.iter().all(|v| v.is_finite()))
        {
            return Err(bad("non-finite state"));
        }
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(stream);
        rng.set_word_pos(word_pos);
        Ok(EnvSnapshot {
            fingerprint,
            factors,
            prev_q,
            prev_obs,
            sim: SimState {
                t,
                u,
                mode,
                fast,
                h,
                h_stretch,
            },
            rng,
            beat,
            phase,
            last_break: opt(lb),
            last_reattach: opt(lr),
        })
    }
}
