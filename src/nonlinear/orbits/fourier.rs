//! Real trigonometric polynomials of several coordinates ([`FourierSeries`]):
//! the unknowns of the harmonic balance and the stored form of a periodic orbit.
//!
//! ```text
//! q(τ) = Q₀ + Σ_{k=1..H} (Q_ck cos kτ + Q_sk sin kτ),   τ = ω t
//! γ_0 = 1,  γ_{2k−1} = cos kτ,  γ_{2k} = sin kτ,   coef[b·n + i] the block-b coefficient of q_i
//! ```

use std::f64::consts::PI;

/// A real trigonometric polynomial of `n` coordinates up to harmonic `H`:
/// `coef[b·n + i]`, blocks b = 0 (constant), 2k − 1 (cos kτ), 2k (sin kτ).
#[derive(Debug, Clone, PartialEq)]
pub struct FourierSeries {
    pub coordinates: usize,
    pub harmonics: usize,
    pub coef: Vec<f64>,
}

/// γ_b(τ) and γ_b'(τ) of block b.
#[inline]
pub(super) fn basis(b: usize, tau: f64) -> (f64, f64) {
    if b == 0 {
        return (1.0, 0.0);
    }
    let k = b.div_ceil(2) as f64;
    let (s, c) = (k * tau).sin_cos();
    if b % 2 == 1 { (c, -k * s) } else { (s, k * c) }
}

/// k² of block b.
#[inline]
pub(super) fn k2(b: usize) -> f64 {
    let k = b.div_ceil(2) as f64;
    k * k
}

impl FourierSeries {
    pub fn zeros(coordinates: usize, harmonics: usize) -> Self {
        Self {
            coordinates,
            harmonics,
            coef: vec![0.0; coordinates * (2 * harmonics + 1)],
        }
    }

    /// The harmonic motion with `q(0) = q0`, `q̇(0) = v0` at frequency ω:
    /// `q = q0 cos τ + (v0/ω) sin τ`.
    pub fn harmonic(q0: &[f64], v0: &[f64], omega: f64, harmonics: usize) -> Self {
        let n = q0.len();
        let mut s = Self::zeros(n, harmonics.max(1));
        for i in 0..n {
            s.coef[n + i] = q0[i];
            s.coef[2 * n + i] = v0[i] / omega;
        }
        s
    }

    fn blocks(&self) -> usize {
        2 * self.harmonics + 1
    }

    /// The series of an orbit `f` times the size near a Hopf point: harmonic
    /// k times f^k, the mean times f² (normal form: the k-th harmonic of a
    /// small orbit of amplitude a is O(a^k), the mean O(a²)).
    pub fn scaled_as_hopf_orbit(&self, f: f64) -> Self {
        let n = self.coordinates;
        let mut s = self.clone();
        for b in 0..self.blocks() {
            let fk = f.powi(if b == 0 { 2 } else { b.div_ceil(2) as i32 });
            s.coef[b * n..(b + 1) * n].iter_mut().for_each(|v| *v *= fk);
        }
        s
    }

    /// The same series with `harmonics` (padded with zeros or truncated).
    pub fn resized(&self, harmonics: usize) -> Self {
        let n = self.coordinates;
        let mut s = Self::zeros(n, harmonics);
        let m = s.coef.len().min(self.coef.len());
        s.coef[..m].copy_from_slice(&self.coef[..m]);
        s
    }

    /// q(τ) and q'(τ) = dq/dτ.
    pub fn eval(&self, tau: f64, q: &mut [f64], dq: &mut [f64]) {
        let n = self.coordinates;
        q.iter_mut().for_each(|v| *v = 0.0);
        dq.iter_mut().for_each(|v| *v = 0.0);
        for b in 0..self.blocks() {
            let (g, dg) = basis(b, tau);
            let c = &self.coef[b * n..(b + 1) * n];
            for i in 0..n {
                q[i] += g * c[i];
                dq[i] += dg * c[i];
            }
        }
    }

    /// Coordinate i at τ, and its first and second τ-derivatives.
    fn coordinate(&self, i: usize, tau: f64) -> (f64, f64, f64) {
        let n = self.coordinates;
        let (mut v, mut d, mut dd) = (self.coef[i], 0.0, 0.0);
        for k in 1..=self.harmonics {
            let (s, c) = (k as f64 * tau).sin_cos();
            let (a, b) = (self.coef[(2 * k - 1) * n + i], self.coef[2 * k * n + i]);
            let kf = k as f64;
            v += a * c + b * s;
            d += kf * (b * c - a * s);
            dd -= kf * kf * (a * c + b * s);
        }
        (v, d, dd)
    }

    /// Max and min of coordinate i over a period: the extrema of a fine
    /// sampling (16 points per period of the top harmonic) polished by
    /// Newton on q'(τ) = 0.
    pub fn extrema(&self, i: usize) -> (f64, f64) {
        let m = 16 * (self.harmonics + 1);
        let vals: Vec<f64> = (0..m)
            .map(|j| self.coordinate(i, 2.0 * PI * j as f64 / m as f64).0)
            .collect();
        let polish = |j: usize| {
            let mut tau = 2.0 * PI * j as f64 / m as f64;
            let mut best = self.coordinate(i, tau).0;
            for _ in 0..8 {
                let (_, d, dd) = self.coordinate(i, tau);
                if dd == 0.0 {
                    break;
                }
                let next = tau - d / dd;
                // Stay within one sampling interval of the sample.
                if (next - tau).abs() > 2.0 * PI / m as f64 {
                    break;
                }
                tau = next;
                best = self.coordinate(i, tau).0;
            }
            best
        };
        let (mut hi, mut lo) = (f64::NEG_INFINITY, f64::INFINITY);
        for j in 0..m {
            let (a, b, c) = (vals[(j + m - 1) % m], vals[j], vals[(j + 1) % m]);
            if b >= a && b >= c {
                hi = hi.max(polish(j).max(b));
            }
            if b <= a && b <= c {
                lo = lo.min(polish(j).min(b));
            }
        }
        (hi, lo)
    }

    /// `max_{k ∈ {H−1, H}} ‖(Q_ck, Q_sk)‖ / ‖Q‖` over all coordinates
    /// (module docs).
    pub fn top_share(&self) -> f64 {
        let n = self.coordinates;
        let norm2 = |b: usize| -> f64 { self.coef[b * n..(b + 1) * n].iter().map(|v| v * v).sum() };
        let total: f64 = (0..self.blocks()).map(norm2).sum::<f64>().sqrt();
        if total == 0.0 {
            return 0.0;
        }
        let h = self.harmonics;
        let top = |k: usize| (norm2(2 * k - 1) + norm2(2 * k)).sqrt();
        let mut share = top(h);
        if h >= 2 {
            share = share.max(top(h - 1));
        }
        share / total
    }
}
