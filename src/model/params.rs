//! Physical parameters of the beetle and the water (docs/model.md#parameters), with validation.
//!
//! The defaults are not written here: they are parsed from `envs/beetle.toml`, embedded at build
//! time, so that file is the single source of the paper's values.

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// Which reading of the paper's surface-tension law applies for `-H <= y < 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Meniscus {
    /// `S = +F sech((y - H)/R)`: the paper's Eq. S_y read literally (the default; docs/model.md#meniscus-readings).
    Literal,
    /// `S = +F sech((|y| - H)/R)`: mirror image of the upper branch.
    Symmetric,
}

/// Physical parameters, SI units. Field names are the keys of `envs/*.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Body mass m (kg).
    pub mass: f64,
    /// Gravitational acceleration g (m/s²).
    pub gravity: f64,
    /// Surface tension of water σ (N/m).
    pub sigma: f64,
    /// Contact-line radius at the tarsus–claw joint R_claw (m).
    pub r_claw: f64,
    /// Capillary length κ⁻¹ (m).
    pub capillary_length: f64,
    /// Minimum capillary–gravity wave speed c_min (m/s).
    pub c_min: f64,
    /// Water density ρ_w (kg/m³).
    pub rho_water: f64,
    /// Air density ρ_air (kg/m³).
    pub rho_air: f64,
    /// Body drag coefficient C_D,body.
    pub cd_body: f64,
    /// Body ellipse axis a (m).
    pub body_a: f64,
    /// Body ellipse axis b (m).
    pub body_b: f64,
    /// Claw (sphere) drag coefficient C_D,leg.
    pub cd_leg: f64,
    /// Claws in the water: 4 (skimming) or 2 (take-off posture).
    pub n_legs: u32,
    /// Wingbeat frequency f (Hz).
    pub frequency: f64,
    /// Upstroke/downstroke force ratio r.
    pub r: f64,
    /// Wingtip speed (m/s): wing energy = |wing force| × wingtip speed, integrated over time.
    pub wingtip_speed: f64,
    /// Reading of the surface-tension law below the water line.
    pub meniscus: Meniscus,
    /// Wenzel wetting: the meniscus never breaks, `S = -F` for `y > H`.
    pub wetted: bool,
}

/// `impl Default` for a struct whose defaults are an embedded TOML file (`$text`), parsed on
/// first use; the file is part of the build, so a parse failure is a bug (`$what` says what the
/// file must hold).
macro_rules! default_from_toml {
    ($(#[$doc:meta])* $ty:ty, $text:expr, $what:literal) => {
        impl Default for $ty {
            $(#[$doc])*
            fn default() -> Self {
                static DEFAULT: std::sync::OnceLock<$ty> = std::sync::OnceLock::new();
                DEFAULT
                    .get_or_init(|| toml::from_str($text).expect($what))
                    .clone()
            }
        }
    };
}
pub(crate) use default_from_toml;

default_from_toml!(
    /// The paper's values, from `envs/beetle.toml`.
    Params,
    include_str!("../../envs/beetle.toml"),
    "envs/beetle.toml holds every parameter"
);

/// The accepted range of every numeric parameter (SI units), wide around the beetle's values
/// but finite, so that no accepted parameter set can overflow a force, a reward or a time
/// (docs/model.md#parameters lists them).
pub const RANGES: [(&str, f64, f64); 15] = [
    ("mass", 1e-8, 1e-3),
    ("gravity", 0.1, 100.0),
    ("sigma", 1e-5, 1.0),
    ("r_claw", 1e-7, 1e-3),
    ("capillary_length", 1e-5, 0.1),
    ("c_min", 1e-3, 10.0),
    ("rho_water", 1.0, 1e5),
    ("rho_air", 0.0, 100.0),
    ("cd_body", 0.0, 100.0),
    ("body_a", 1e-5, 1.0),
    ("body_b", 1e-5, 1.0),
    ("cd_leg", 0.0, 100.0),
    ("frequency", 1.0, 1e4),
    ("r", 0.0, 1.0),
    ("wingtip_speed", 0.0, 1e3),
];

/// `v` is finite and inside `[lo, hi]`.
pub fn check_in(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            format!("{v:?}"),
            &format!("must be a finite number in [{lo:e}, {hi:e}]"),
        ))
    }
}

impl Params {
    fn numeric(&self) -> [f64; 15] {
        [
            self.mass,
            self.gravity,
            self.sigma,
            self.r_claw,
            self.capillary_length,
            self.c_min,
            self.rho_water,
            self.rho_air,
            self.cd_body,
            self.body_a,
            self.body_b,
            self.cd_leg,
            self.frequency,
            self.r,
            self.wingtip_speed,
        ]
    }

    /// Checks every field; the error names the first bad field and its value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for ((field, lo, hi), v) in RANGES.iter().zip(self.numeric()) {
            check_in(field, v, *lo, *hi)?;
        }
        if self.n_legs != 2 && self.n_legs != 4 {
            return Err(ConfigError::invalid(
                "n_legs",
                self.n_legs,
                "must be 2 or 4",
            ));
        }
        // H = R ln(2κ⁻¹/R) > 0 needs the capillary length to exceed half the claw radius.
        if 2.0 * self.capillary_length <= self.r_claw {
            return Err(ConfigError::invalid(
                "capillary_length",
                self.capillary_length,
                "must exceed r_claw / 2 so that the meniscus height H is positive",
            ));
        }
        Ok(())
    }

    /// The defaults with the keys of `overrides` replaced (unknown keys rejected), validated.
    pub fn with_overrides(overrides: &toml::Table) -> Result<Self, ConfigError> {
        let mut table = toml::Table::try_from(Params::default()).map_err(ConfigError::parse)?;
        merge_known("physics", &mut table, overrides)?;
        let p: Params = table.try_into().map_err(ConfigError::parse)?;
        p.validate()?;
        Ok(p)
    }
}

/// Sets the keys of `overrides` in `table`, refusing keys `table` does not already have.
pub fn merge_known(
    section: &str,
    table: &mut toml::Table,
    overrides: &toml::Table,
) -> Result<(), ConfigError> {
    for (k, v) in overrides {
        match table.get_mut(k) {
            Some(slot) => *slot = v.clone(),
            None => {
                let known: Vec<&str> = table.keys().map(String::as_str).collect();
                return Err(ConfigError::Unknown {
                    key: format!("{section}.{k}"),
                    known: known.join(", "),
                });
            }
        }
    }
    Ok(())
}
