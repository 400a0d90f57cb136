//! Dormand–Prince 5(4) (Hairer & Wanner's DOPRI5): one step, its error estimate and its
//! 4th-order continuous extension (dense output).

use crate::model::state::{State, N};

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The stages of one step, kept for the error estimate and the dense output.
#[derive(Debug, Clone, Copy)]
pub struct Step {
    pub t0: f64,
    pub h: f64,
    pub u0: State,
    pub u1: State,
    pub k1: State,
    pub k3: State,
    pub k4: State,
    pub k5: State,
    pub k6: State,
    /// f(t0 + h, u1): the next step's first stage (FSAL).
    pub k7: State,
}

#[inline]
fn comb<const K: usize>(u: &State, h: f64, a: [f64; K], ks: [&State; K]) -> State {
    let mut out = *u;
    for i in 0..N {
        let mut s = 0.0;
        for j in 0..K {
            s += a[j] * ks[j][i];
        }
        out[i] += h * s;
    }
    out
}

/// One DOPRI5 step from (t0, u0) with first stage `k1 = f(t0, u0)`.
#[inline]
pub fn step<F: FnMut(f64, &State) -> State>(
    f: &mut F,
    t0: f64,
    u0: &State,
    k1: &State,
    h: f64,
) -> Step {
    let k2 = f(t0 + C2 * h, &comb(u0, h, [A21], [k1]));
    let k3 = f(t0 + C3 * h, &comb(u0, h, [A31, A32], [k1, &k2]));
    let k4 = f(t0 + C4 * h, &comb(u0, h, [A41, A42, A43], [k1, &k2, &k3]));
    let k5 = f(
        t0 + C5 * h,
        &comb(u0, h, [A51, A52, A53, A54], [k1, &k2, &k3, &k4]),
    );
    let k6 = f(
        t0 + h,
        &comb(u0, h, [A61, A62, A63, A64, A65], [k1, &k2, &k3, &k4, &k5]),
    );
    let u1 = comb(u0, h, [A71, A73, A74, A75, A76], [k1, &k3, &k4, &k5, &k6]);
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

impl Step {
    /// The embedded error estimate, component by component.
    #[inline]
    pub fn error(&self) -> State {
        let mut e = [0.0; N];
        for (i, ei) in e.iter_mut().enumerate() {
            *ei = self.h
                * (E1 * self.k1[i]
                    + E3 * self.k3[i]
                    + E4 * self.k4[i]
                    + E5 * self.k5[i]
                    + E6 * self.k6[i]
                    + E7 * self.k7[i]);
        }
        e
    }

    /// The continuous extension at θ ∈ [0, 1] (t = t0 + θh), 4th order.
    #[inline]
    pub fn dense(&self, theta: f64) -> State {
        let mut out = [0.0; N];
        let th1 = 1.0 - theta;
        for (i, o) in out.iter_mut().enumerate() {
            let r2 = self.u1[i] - self.u0[i];
            let r3 = self.h * self.k1[i] - r2;
            let r4 = r2 - self.h * self.k7[i] - r3;
            let r5 = self.h
                * (D1 * self.k1[i]
                    + D3 * self.k3[i]
                    + D4 * self.k4[i]
                    + D5 * self.k5[i]
                    + D6 * self.k6[i]
                    + D7 * self.k7[i]);
            *o = self.u0[i] + theta * (r2 + th1 * (r3 + theta * (r4 + th1 * r5)));
        }
        out
    }

    /// One component of the continuous extension (cheaper inside root finding).
    #[inline]
    pub fn dense_component(&self, i: usize, theta: f64) -> f64 {
        let th1 = 1.0 - theta;
        let r2 = self.u1[i] - self.u0[i];
        let r3 = self.h * self.k1[i] - r2;
        let r4 = r2 - self.h * self.k7[i] - r3;
        let r5 = self.h
            * (D1 * self.k1[i]
                + D3 * self.k3[i]
                + D4 * self.k4[i]
                + D5 * self.k5[i]
                + D6 * self.k6[i]
                + D7 * self.k7[i]);
        self.u0[i] + theta * (r2 + th1 * (r3 + theta * (r4 + th1 * r5)))
    }
}
