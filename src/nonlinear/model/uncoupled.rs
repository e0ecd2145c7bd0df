//! The uncoupled one-mode model, seed Eq. (23)–(24).
//!
//! With `q = A f(t)`, `f(0) = 1`, `ḟ(0) = 0` (seed Eq. 22) and `a = A/h`:
//!
//! ```text
//! f̈ = η ḟ − ω² f + a (λ f² + ζ ḟ² + ξ f ḟ) + a² (σ f³ + χ f² ḟ + ψ f ḟ² + φ ḟ³)
//! ```
//!
//! (the seed's Eq. 23 with every term moved to the right). For the mode
//! `W(x) Θ(θ)` of modal mass m, with `k = γ p∞ / m` and `∫∫ · dA = R ∫∫ · dθ dx`:
//!
//! ```text
//! ω² = ω_s² + k ∫∫ (c_x W' + c_w W) W Θ² dA      η = −k (c_t/a∞) ∫∫ W² Θ² dA
//! λ = −k h (γ+1)/4  M²       ∫∫ W'² W  Θ³ dA       (w,x² : stiffness)
//! ξ = −k h (γ+1)/4  2M/a∞    ∫∫ W'  W² Θ³ dA       (w,x w,t)
//! ζ = −k h (γ+1)/4  1/a∞²    ∫∫ W³     Θ³ dA       (w,t² : damping)
//! σ = −k h² (γ+1)/12 M³      ∫∫ W'³ W  Θ⁴ dA       (w,x³)
//! χ = −k h² (γ+1)/12 3M²/a∞  ∫∫ W'² W² Θ⁴ dA       (w,x² w,t : nonlinear damping)
//! ψ = −k h² (γ+1)/12 3M/a∞²  ∫∫ W'  W³ Θ⁴ dA       (w,x w,t²)
//! φ = −k h² (γ+1)/12 1/a∞³   ∫∫ W⁴     Θ⁴ dA       (w,t³ : nonlinear damping)
//! ```
//!
//! Which vanish, and why:
//! - n ≥ 1: `∫ cos³ nθ dθ = 0`, so **λ = ξ = ζ = 0** (the quadratic terms of a
//!   single asymmetric mode only feed the n = 0 and 2n harmonics, which the
//!   uncoupled model drops: the coupled model keeps them).
//! - W(0) = W(L) = 0 (simply supported or clamped at both ends): the exact
//!   derivatives `W W' = (W²/2)'`, `W² W' = (W³/3)'`, `W³ W' = (W⁴/4)'` integrate
//!   to zero, so the aerodynamic stiffness leaves ω² = ω_s² and **ξ = ψ = 0**
//!   (for n = 0 as well). A free end keeps them.
//! - For a sine-like mode (simply supported, W ≈ sin kx) `∫ W'³ W dx ≈ 0`
//!   too: σ is small, and the frequency shift of the uncoupled model comes
//!   mostly at second order from the damping-like χ and φ — hence its tiny
//!   omega_ratio − 1.

use super::modes::BasisMode;
use crate::aero::Flow;
use serde::Serialize;

/// The nine coefficients of seed Eq. (23)–(24) at one p∞ (SI of the inputs:
/// time in s). Sign convention: the right-hand side of the equation in the
/// module docs (η < 0 is aerodynamic damping).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UncoupledCoefficients {
    /// η: linear damping (1/s).
    pub eta: f64,
    /// ω²: linear stiffness incl. the aerodynamic diagonal (rad²/s²).
    pub omega2: f64,
    /// λ: f² (w,x²).
    pub lambda: f64,
    /// ζ: ḟ² (w,t²).
    pub zeta: f64,
    /// ξ: f ḟ (w,x w,t).
    pub xi: f64,
    /// σ: f³ (w,x³).
    pub sigma: f64,
    /// χ: f² ḟ (w,x² w,t).
    pub chi: f64,
    /// ψ: f ḟ² (w,x w,t²).
    pub psi: f64,
    /// φ: ḟ³ (w,t³).
    pub phi: f64,
}

impl UncoupledCoefficients {
    /// Direct quadrature of the integrals in the module docs for one mode.
    pub fn new(
        mode: &BasisMode,
        weights: &[f64],
        flow: &Flow,
        radius: f64,
        h: f64,
        p_inf: f64,
    ) -> Self {
        let (cx, ct, cw) = flow.linear_coefficients(radius);
        let (g, m, a) = (flow.gamma, flow.mach, flow.a_inf);
        let pi = std::f64::consts::PI;
        // ∫ Θ^k dθ for k = 2, 3, 4.
        let (t2, t3, t4) = if mode.n == 0 {
            (2.0 * pi, 2.0 * pi, 2.0 * pi)
        } else {
            (pi, 0.0, 0.75 * pi)
        };
        let x = |f: &dyn Fn(f64, f64) -> f64| -> f64 {
            radius
                * (0..weights.len())
                    .map(|p| weights[p] * f(mode.w[p], mode.wx[p]))
                    .sum::<f64>()
        };
        let k = g * p_inf / mode.mass;
        let q2 = k * h * (g + 1.0) / 4.0 * t3;
        let q3 = k * h * h * (g + 1.0) / 12.0 * t4;
        Self {
            eta: -k * ct / a * t2 * x(&|w, _| w * w),
            omega2: mode.omega2 + k * t2 * x(&|w, wx| (cx * wx + cw * w) * w),
            lambda: -q2 * m * m * x(&|w, wx| wx * wx * w),
            zeta: -q2 / (a * a) * x(&|w, _| w * w * w),
            xi: -q2 * 2.0 * m / a * x(&|w, wx| wx * w * w),
            sigma: -q3 * m * m * m * x(&|w, wx| wx * wx * wx * w),
            chi: -q3 * 3.0 * m * m / a * x(&|w, wx| wx * wx * w * w),
            psi: -q3 * 3.0 * m / (a * a) * x(&|w, wx| wx * w * w * w),
            phi: -q3 / (a * a * a) * x(&|w, _| w * w * w * w),
        }
    }

    /// `(ḟ, f̈)` of Eq. (23) at amplitude `a = A/h`; `nonlinear = false` keeps η and ω² only.
    #[inline]
    pub fn rhs(&self, a: f64, nonlinear: bool, y: &[f64], dy: &mut [f64]) {
        let (f, v) = (y[0], y[1]);
        let mut acc = self.eta * v - self.omega2 * f;
        if nonlinear {
            acc += a * (self.lambda * f * f + self.zeta * v * v + self.xi * f * v)
                + a * a
                    * (((self.sigma * f + self.chi * v) * f + self.psi * v * v) * f
                        + self.phi * v * v * v);
        }
        dy[0] = v;
        dy[1] = acc;
    }
}
