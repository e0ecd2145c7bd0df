//! Classical fourth-order Runge–Kutta with a fixed step (seed §III), and the
//! cubic Hermite interpolant of a step (its value, root and extremum), which
//! zero crossings and peaks of a sampled motion are read from.
//!
//! ```text
//! k1 = f(t, y),  k2 = f(t + h/2, y + h/2 k1),  k3 = f(t + h/2, y + h/2 k2),  k4 = f(t + h, y + h k3)
//! y(t + h) = y + h/6 (k1 + 2 k2 + 2 k3 + k4)          (global error O(h⁴))
//! ```

/// Work buffers of an RK4 step ([`Rk4::step`]), allocated once per integration.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    pub fn new(dim: usize) -> Self {
        Self {
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            tmp: vec![0.0; dim],
        }
    }

    /// One classical RK4 step of `ẏ = f(y)` (autonomous) from `y` in place.
    pub fn step(&mut self, f: &mut impl FnMut(&[f64], &mut [f64]), y: &mut [f64], h: f64) {
        let n = y.len();
        f(y, &mut self.k1);
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * h * self.k1[i];
        }
        f(&self.tmp, &mut self.k2);
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * h * self.k2[i];
        }
        f(&self.tmp, &mut self.k3);
        for i in 0..n {
            self.tmp[i] = y[i] + h * self.k3[i];
        }
        f(&self.tmp, &mut self.k4);
        for i in 0..n {
            y[i] += h / 6.0 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
    }
}

/// Integrates `ẏ = f(y)` over `steps` fixed steps of `h` from `y0`; returns y(steps·h).
pub fn rk4_integrate(
    mut f: impl FnMut(&[f64], &mut [f64]),
    y0: &[f64],
    h: f64,
    steps: usize,
) -> Vec<f64> {
    let mut y = y0.to_vec();
    let mut rk = Rk4::new(y.len());
    for _ in 0..steps {
        rk.step(&mut f, &mut y, h);
    }
    y
}

/// Cubic Hermite interpolant on a step: value at s ∈ [0, 1].
pub fn hermite(x0: f64, v0: f64, x1: f64, v1: f64, dt: f64, s: f64) -> f64 {
    let s2 = s * s;
    let s3 = s2 * s;
    (2.0 * s3 - 3.0 * s2 + 1.0) * x0
        + (s3 - 2.0 * s2 + s) * dt * v0
        + (-2.0 * s3 + 3.0 * s2) * x1
        + (s3 - s2) * dt * v1
}

fn hermite_slope(x0: f64, v0: f64, x1: f64, v1: f64, dt: f64, s: f64) -> f64 {
    let s2 = s * s;
    (6.0 * s2 - 6.0 * s) * x0
        + (3.0 * s2 - 4.0 * s + 1.0) * dt * v0
        + (-6.0 * s2 + 6.0 * s) * x1
        + (3.0 * s2 - 2.0 * s) * dt * v1
}

/// Root in [0, 1] of the Hermite interpolant of a step whose ends have
/// opposite signs (x0 · x1 ≤ 0): Newton safeguarded by bisection.
pub fn hermite_root(x0: f64, v0: f64, x1: f64, v1: f64, dt: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    let f_lo = x0;
    let mut s = if x0 != x1 { x0 / (x0 - x1) } else { 0.5 };
    for _ in 0..60 {
        let f = hermite(x0, v0, x1, v1, dt, s);
        if f == 0.0 {
            return s;
        }
        if (f > 0.0) == (f_lo > 0.0) {
            lo = s;
        } else {
            hi = s;
        }
        let d = hermite_slope(x0, v0, x1, v1, dt, s);
        let mut next = if d != 0.0 { s - f / d } else { 0.5 * (lo + hi) };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - s).abs() < 1e-16 {
            return next;
        }
        s = next;
    }
    s
}

/// Value at the extremum (slope zero) of a step's cubic Hermite interpolant.
pub fn hermite_extremum(x0: f64, v0: f64, x1: f64, v1: f64, dt: f64) -> f64 {
    // p'(s)/dt: a s² + b s + c with v(0) = v0, v(1) = v1.
    let d = x1 - x0;
    let a = 3.0 * (v0 + v1) * dt - 6.0 * d;
    let b = 6.0 * d - (4.0 * v0 + 2.0 * v1) * dt;
    let c = v0 * dt;
    let s = if a.abs() < 1e-300 {
        if b != 0.0 { -c / b } else { 0.5 }
    } else {
        let disc = (b * b - 4.0 * a * c).max(0.0).sqrt();
        let r1 = (-b + disc) / (2.0 * a);
        let r2 = (-b - disc) / (2.0 * a);
        if (0.0..=1.0).contains(&r1) { r1 } else { r2 }
    };
    hermite(x0, v0, x1, v1, dt, s.clamp(0.0, 1.0))
}
