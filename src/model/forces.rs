//! One pure function per force term of the model (docs/model.md#forces), each named after the paper's symbol.
//!
//! They take a [`Model`]: the parameters with the derived constants (F, H, drag prefactors)
//! computed once, so a right-hand-side evaluation does no redundant arithmetic.

use std::f64::consts::PI;

use crate::model::params::{Meniscus, Params};

/// Parameters plus the constants derived from them.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub params: Params,
    /// Weight m g (N).
    pub weight: f64,
    /// F = n_legs · 2πσR_claw (N), the largest capillary pull of the menisci.
    pub f_max: f64,
    /// H = R_claw · ln(2κ⁻¹/R_claw) (m), the highest meniscus before it breaks.
    pub h_max: f64,
    /// 1 / R_claw (1/m).
    pub inv_r: f64,
    /// ½ ρ_air C_D,body π a b (kg/m).
    pub k_air: f64,
    /// n_legs · ½ ρ_w C_D,leg π R_claw² (kg/m).
    pub k_water: f64,
    /// n_legs · ρ_w c_min² κ⁻¹ · 2R_claw (N).
    pub k_wave: f64,
    /// 2π f (rad/s).
    pub omega: f64,
}

impl Model {
    pub fn new(params: Params) -> Self {
        let p = &params;
        let n = p.n_legs as f64;
        Model {
            weight: p.mass * p.gravity,
            f_max: max_capillary_force(p),
            h_max: meniscus_height(p),
            inv_r: 1.0 / p.r_claw,
            k_air: 0.5 * p.rho_air * p.cd_body * PI * p.body_a * p.body_b,
            k_water: n * 0.5 * p.rho_water * p.cd_leg * PI * p.r_claw * p.r_claw,
            k_wave: n * p.rho_water * p.c_min * p.c_min * p.capillary_length * 2.0 * p.r_claw,
            omega: 2.0 * PI * p.frequency,
            params,
        }
    }

    /// Wingbeat period 1/f (s).
    pub fn period(&self) -> f64 {
        1.0 / self.params.frequency
    }

    /// Scale of ẏ: 2πfH (m/s), the speed of an oscillation of amplitude H at the wingbeat.
    pub fn ydot_scale(&self) -> f64 {
        self.omega * self.h_max
    }

    /// Static take-off threshold q = (F + m g) / (m g).
    pub fn q_static(&self) -> f64 {
        (self.f_max + self.weight) / self.weight
    }

    /// Height at which the claw rests with no lift: `-H` in the literal reading (it sits on the
    /// discontinuity), `S(y) = m g` on the lower branch in the symmetric one.
    pub fn rest_height(&self) -> f64 {
        match self.params.meniscus {
            Meniscus::Literal => -self.h_max,
            Meniscus::Symmetric => {
                let ratio = self.f_max / self.weight;
                if ratio <= 1.0 {
                    // Surface tension cannot hold the weight: it sinks onto the slipping branch.
                    -self.h_max
                } else {
                    -self.h_max + self.params.r_claw * ratio.acosh()
                }
            }
        }
    }
}

/// F = n_legs · 2πσR_claw.
pub fn max_capillary_force(p: &Params) -> f64 {
    p.n_legs as f64 * 2.0 * PI * p.sigma * p.r_claw
}

/// H = R_claw · ln(2κ⁻¹ / R_claw).
pub fn meniscus_height(p: &Params) -> f64 {
    p.r_claw * (2.0 * p.capillary_length / p.r_claw).ln()
}

/// s = sin(2πf t + φ), the stroke signal (s ≥ 0 on the downstroke).
#[inline]
pub fn stroke(m: &Model, t: f64, phi: f64) -> f64 {
    (m.omega * t + phi).sin()
}

/// L_y = L·s for s ≥ 0 (downstroke), r·L·s for s < 0 (upstroke).
#[inline]
pub fn wing_lift(lift: f64, r: f64, s: f64) -> f64 {
    if s >= 0.0 {
        lift * s
    } else {
        r * lift * s
    }
}

/// T_x = p·L_y.
#[inline]
pub fn wing_thrust(p: f64, lift_y: f64) -> f64 {
    p * lift_y
}

/// G_y = m g.
#[inline]
pub fn gravity(m: &Model) -> f64 {
    m.weight
}

/// A_x = ½ ρ_air C_D,body π a b · ẋ|ẋ|.
#[inline]
pub fn air_drag(m: &Model, xdot: f64) -> f64 {
    m.k_air * xdot * xdot.abs()
}

/// W_d = n_legs · ½ ρ_w C_D,leg π R_claw² · ḋ|ḋ| (d = x or y; attached only).
#[inline]
pub fn water_drag(m: &Model, v: f64) -> f64 {
    m.k_water * v * v.abs()
}

/// C_x = n_legs ρ_w c_min² κ⁻¹ · 2R_claw · √(|ẋ|/c_min − 1) · sgn(ẋ) for |ẋ| > c_min, else 0.
#[inline]
pub fn capillary_wave_drag(m: &Model, xdot: f64) -> f64 {
    let u = xdot.abs() / m.params.c_min - 1.0;
    if u > 0.0 {
        m.k_wave * u.sqrt() * xdot.signum()
    } else {
        0.0
    }
}

/// The same term on a fixed side of the `|ẋ| = c_min` switch, smoothly continued past it, so an
/// integrator stage that strays over the switch sees one smooth branch: `fast` = √ branch on.
#[inline]
pub fn capillary_wave_drag_branch(m: &Model, xdot: f64, fast: bool) -> f64 {
    if fast {
        let u = (xdot.abs() / m.params.c_min - 1.0).max(0.0);
        m.k_wave * u.sqrt() * xdot.signum()
    } else {
        0.0
    }
}

/// sech(z) = 1 / cosh(z), written so that large |z| underflows to 0 instead of overflowing.
#[inline]
pub fn sech(z: f64) -> f64 {
    let e = (-z.abs()).exp();
    2.0 * e / (1.0 + e * e)
}

/// The branches of the surface-tension law S(y) (docs/model.md#surface-tension), for an attached claw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Branch {
    /// y < −H: S = +F (contact line slips along the tarsus).
    Below,
    /// −H ≤ y < 0: S = +F sech((y − H)/R) (literal) or +F sech((|y| − H)/R) (symmetric).
    Lower,
    /// 0 ≤ y ≤ H: S = −F sech((y − H)/R).
    Upper,
    /// y > H, wetted only: S = −F.
    Above,
}

impl Branch {
    /// The branch that holds at height `y` (for points off the switches).
    pub fn at(m: &Model, y: f64) -> Branch {
        let h = m.h_max;
        if y < -h {
            Branch::Below
        } else if y < 0.0 {
            Branch::Lower
        } else if y <= h {
            Branch::Upper
        } else {
            Branch::Above
        }
    }

    /// The y-interval `[lo, hi]` where this branch holds.
    pub fn interval(self, m: &Model) -> (f64, f64) {
        let h = m.h_max;
        match self {
            Branch::Below => (f64::NEG_INFINITY, -h),
            Branch::Lower => (-h, 0.0),
            Branch::Upper => (0.0, h),
            Branch::Above => (h, f64::INFINITY),
        }
    }
}

/// S(y) on a given branch (S > 0 pulls up), continued smoothly beyond the branch's interval.
#[inline]
pub fn surface_tension(m: &Model, y: f64, branch: Branch) -> f64 {
    match branch {
        Branch::Below => m.f_max,
        Branch::Lower => match m.params.meniscus {
            Meniscus::Literal => m.f_max * sech((y - m.h_max) * m.inv_r),
            Meniscus::Symmetric => m.f_max * sech((y.abs() - m.h_max) * m.inv_r),
        },
        Branch::Upper => -m.f_max * sech((y - m.h_max) * m.inv_r),
        Branch::Above => -m.f_max,
    }
}

/// S(y) for an attached claw at height `y`, choosing the branch from `y` alone. Above `+H` the
/// unwetted meniscus has broken (S = 0); callers that track contact use [`surface_tension`].
pub fn surface_tension_at(m: &Model, y: f64) -> f64 {
    let b = Branch::at(m, y);
    if b == Branch::Above && !m.params.wetted {
        0.0
    } else {
        surface_tension(m, y, b)
    }
}
