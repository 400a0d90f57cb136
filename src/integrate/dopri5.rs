//! Dormand–Prince 5(4) (Hairer & Wanner's DOPRI5): one step, its error estimate and its
//! 4th-order continuous extension (dense output).

use crate::model::state::N;

// The Butcher tableau: the nodes c₂…c₅ (c₆ = c₇ = 1) and the rows a₂…a₆ of the stages.
const C: [f64; 4] = [1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0];
const A2: [f64; 1] = [1.0 / 5.0];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// The 5th-order weights of k1, k3, k4, k5, k6 (that of k2 is 0).
const B: [f64; 5] = [
    35.0 / 384.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// The error estimate's weights (5th minus 4th order) of k1, k3, k4, k5, k6, k7.
const E: [f64; 6] = [
    71.0 / 57600.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// The continuous extension's weights of k1, k3, k4, k5, k6, k7.
const D: [f64; 6] = [
    -12715105075.0 / 11282082432.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// The stages of one step, kept for the error estimate and the dense output. `M` components:
/// the model's state (the default), or several states side by side (the lockstep bench).
#[derive(Debug, Clone, Copy)]
pub struct Step<const M: usize = N> {
    pub t0: f64,
    pub h: f64,
    pub u0: [f64; M],
    pub u1: [f64; M],
    pub k1: [f64; M],
    pub k3: [f64; M],
    pub k4: [f64; M],
    pub k5: [f64; M],
    pub k6: [f64; M],
    /// f(t0 + h, u1): the next step's first stage (FSAL).
    pub k7: [f64; M],
}

#[inline]
fn comb<const M: usize, const K: usize>(
    u: &[f64; M],
    h: f64,
    a: [f64; K],
    ks: [&[f64; M]; K],
) -> [f64; M] {
    let mut out = *u;
    for i in 0..M {
        let mut s = a[0] * ks[0][i];
        for j in 1..K {
            s += a[j] * ks[j][i];
        }
        out[i] += h * s;
    }
    out
}

/// One DOPRI5 step from (t0, u0) with first stage `k1 = f(t0, u0)`.
#[inline]
pub fn step<const M: usize, F: FnMut(f64, &[f64; M]) -> [f64; M]>(
    f: &mut F,
    t0: f64,
    u0: &[f64; M],
    k1: &[f64; M],
    h: f64,
) -> Step<M> {
    let k2 = f(t0 + C[0] * h, &comb(u0, h, A2, [k1]));
    let k3 = f(t0 + C[1] * h, &comb(u0, h, A3, [k1, &k2]));
    let k4 = f(t0 + C[2] * h, &comb(u0, h, A4, [k1, &k2, &k3]));
    let k5 = f(t0 + C[3] * h, &comb(u0, h, A5, [k1, &k2, &k3, &k4]));
    let k6 = f(t0 + h, &comb(u0, h, A6, [k1, &k2, &k3, &k4, &k5]));
    let u1 = comb(u0, h, B, [k1, &k3, &k4, &k5, &k6]);
    let k7 = f(t0 + h, &u1);
    Step {
        t0,
        h,
        u0: *u0,
        u1,
        k1: *k1,
        k3,
        k4,
        k5,
        k6,
        k7,
    }
}

impl<const M: usize> Step<M> {
    /// Σ w_j k_j[i] over k1, k3, k4, k5, k6, k7 (in that order).
    #[inline]
    fn weighted(&self, w: &[f64; 6], i: usize) -> f64 {
        w[0] * self.k1[i]
            + w[1] * self.k3[i]
            + w[2] * self.k4[i]
            + w[3] * self.k5[i]
            + w[4] * self.k6[i]
            + w[5] * self.k7[i]
    }

    /// The embedded error estimate, component by component.
    #[inline]
    pub fn error(&self) -> [f64; M] {
        let mut e = [0.0; M];
        for (i, ei) in e.iter_mut().enumerate() {
            *ei = self.h * self.weighted(&E, i);
        }
        e
    }

    /// The continuous extension at θ ∈ [0, 1] (t = t0 + θh), 4th order.
    #[inline]
    pub fn dense(&self, theta: f64) -> [f64; M] {
        let mut out = [0.0; M];
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.dense_component(i, theta);
        }
        out
    }

    /// One component of the continuous extension.
    #[inline]
    pub fn dense_component(&self, i: usize, theta: f64) -> f64 {
        self.dense_poly(i).at(theta)
    }

    /// The continuous extension of component `i` as a polynomial in θ, computed once for the
    /// many evaluations of a root search.
    #[inline]
    pub fn dense_poly(&self, i: usize) -> DensePoly {
        let r2 = self.u1[i] - self.u0[i];
        let r3 = self.h * self.k1[i] - r2;
        let r4 = r2 - self.h * self.k7[i] - r3;
        let r5 = self.h * self.weighted(&D, i);
        DensePoly {
            r: [self.u0[i], r2, r3, r4, r5],
        }
    }
}

/// One component of a step's continuous extension:
/// u(θ) = r₀ + θ(r₁ + (1 − θ)(r₂ + θ(r₃ + (1 − θ) r₄))).
#[derive(Debug, Clone, Copy)]
pub struct DensePoly {
    r: [f64; 5],
}

impl DensePoly {
    #[inline]
    pub fn at(&self, theta: f64) -> f64 {
        let [r0, r1, r2, r3, r4] = self.r;
        let th1 = 1.0 - theta;
        r0 + theta * (r1 + th1 * (r2 + theta * (r3 + th1 * r4)))
    }

    /// A bound B with |u(θ) − r₀| ≤ B on θ ∈ [0, 1], from the largest values of θ, θ(1 − θ),
    /// θ²(1 − θ) and θ²(1 − θ)² there (1, 1/4, 4/27, 1/16), widened to cover rounding.
    #[inline]
    pub fn reach(&self) -> f64 {
        let [_, r1, r2, r3, r4] = self.r;
        let b = r1.abs() + 0.25 * r2.abs() + (4.0 / 27.0) * r3.abs() + 0.0625 * r4.abs();
        b * (1.0 + 1e-9) + 4.0 * f64::EPSILON * self.r[0].abs()
    }
}
