//! An O(2)-symmetric oscillator pair with its Hopf normal form in closed
//! form, for the standing- and travelling-wave solvers (no code of
//! `nonlinear` is used). Two coordinates q = (q_c, q_s) of one wave number,
//! rotated by SO(2) and reflected (q_s → −q_s):
//!
//! ```text
//! q̈ + ω₀² q = ω₀ [ (p − 1) − a |q|² − b |q̇|²/ω₀² ] q̇          (equivariant: only |q|², |q̇|², q, q̇)
//! Hopf point p_c = 1, frequency ω₀ (a double pair ±iω₀)
//! ζ = q_c + i q_s = A e^{iω₀t} + B e^{−iω₀t}, averaging (Golubitsky, Stewart & Schaeffer
//! vol. II ch. XVII §1, the O(2) normal form; Knobloch, Ann. Rev. Fluid Mech. 1986):
//!   Ȧ = (ω₀/2) [ δ − (a + b)|A|² − 2b |B|² ] A,   B likewise,   δ = p − 1
//! travelling wave (B = 0):  r² = |A|² = δ/(a + b), EXACT for every p (|q|, |q̇| constant, ω = ω₀)
//! standing wave (|A| = |B|): max q_c = 2|A|,  r² = 4δ/(a + 3b) + O(δ²)
//! stability (a + b > 0, a + 3b > 0, δ > 0):  TW stable iff b > a;  SW stable iff a > b
//! exponents near onset:  SW companion direction −ω₀ δ (a − b)/(a + 3b);
//!                        TW (|B| growth) (ω₀/2) δ (a − b)/(a + b)
//! ```

/// The oscillator pair of the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct O2Oscillator {
    pub omega0: f64,
    pub a: f64,
    pub b: f64,
}

impl O2Oscillator {
    /// `ẏ` at y = (q_c, q_s, q̇_c, q̇_s).
    pub fn field(&self, p: f64, y: &[f64], dy: &mut [f64]) {
        let w = self.omega0;
        let q2 = y[0] * y[0] + y[1] * y[1];
        let v2 = y[2] * y[2] + y[3] * y[3];
        let s = (p - 1.0) - self.a * q2 - self.b * v2 / (w * w);
        dy[0] = y[2];
        dy[1] = y[3];
        dy[2] = -w * w * y[0] + w * s * y[2];
        dy[3] = -w * w * y[1] + w * s * y[3];
    }

    /// `∂ẏ/∂y` (row-major 4 × 4).
    pub fn jacobian(&self, p: f64, y: &[f64]) -> [[f64; 4]; 4] {
        let w = self.omega0;
        let q2 = y[0] * y[0] + y[1] * y[1];
        let v2 = y[2] * y[2] + y[3] * y[3];
        let s = (p - 1.0) - self.a * q2 - self.b * v2 / (w * w);
        let mut j = [[0.0; 4]; 4];
        j[0][2] = 1.0;
        j[1][3] = 1.0;
        for i in 0..2 {
            let v = y[2 + i];
            for k in 0..2 {
                j[2 + i][k] = -2.0 * w * self.a * v * y[k] - if i == k { w * w } else { 0.0 };
                j[2 + i][2 + k] =
                    -2.0 * self.b * v * y[2 + k] / w + if i == k { w * s } else { 0.0 };
            }
        }
        j
    }

    /// ∂ẏ/∂p.
    pub fn parameter_derivative(&self, y: &[f64], dfdp: &mut [f64]) {
        dfdp[0] = 0.0;
        dfdp[1] = 0.0;
        dfdp[2] = self.omega0 * y[2];
        dfdp[3] = self.omega0 * y[3];
    }

    /// The travelling wave's amplitude at p (exact).
    pub fn travelling_amplitude(&self, p: f64) -> f64 {
        ((p - 1.0) / (self.a + self.b)).sqrt()
    }

    /// The standing wave's r²/δ as δ → 0 (the normal form).
    pub fn standing_amplitude2_per_delta(&self) -> f64 {
        4.0 / (self.a + 3.0 * self.b)
    }

    /// Which wave the normal form calls stable (true: the travelling one).
    pub fn travelling_stable(&self) -> bool {
        self.b > self.a
    }
}
