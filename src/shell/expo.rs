//! Exponential–polynomial terms `c xᵖ e^{μ (x − a)}` and their exact integrals
//! over an element `0 ≤ x ≤ l`.
//!
//! The hybrid element's displacement functions are sums of such terms: one
//! exponential per characteristic root (p = 0), plus polynomials (μ = 0) for
//! the zero roots of n = 0 and n = 1. Each exponential is anchored at the end
//! of the element where it is largest (`a = 0` if Re μ ≤ 0, `a = l` otherwise),
//! so that every term is bounded by `|c| lᵖ` on the element: thin shells, high
//! n and long elements give `|μ| l` of several hundred, and the unscaled
//! `e^{μ x}` would overflow or cancel.

use num_complex::Complex64 as C64;

/// Anchor of an exponential with rate `mu` on an element of length `l`.
pub fn anchor(mu: C64, l: f64) -> f64 {
    if mu.re > 0.0 { l } else { 0.0 }
}

/// `e^z − 1` for complex z, accurate for small |z|.
///
/// ```text
/// e^{x+iy} − 1 = expm1(x) cos y − 2 sin²(y/2) + i eˣ sin y
/// ```
pub fn expm1_c(z: C64) -> C64 {
    let (s, c) = z.im.sin_cos();
    let half = (0.5 * z.im).sin();
    C64::new(z.re.exp_m1() * c - 2.0 * half * half, z.re.exp() * s)
}

/// `φ₁(z) = (e^z − 1)/z`, with φ₁(0) = 1.
pub fn phi1(z: C64) -> C64 {
    if z.norm_sqr() < 1e-10 {
        // Taylor: 1 + z/2 + z²/6 + z³/24, error < 1e-21 here.
        C64::new(1.0, 0.0) + z * (0.5 + z * (1.0 / 6.0 + z / 24.0))
    } else {
        expm1_c(z) / z
    }
}

/// `E_p(s, l) = ∫₀ˡ xᵖ e^{s x} dx` for Re s ≤ 0 (the integrand is bounded by lᵖ).
///
/// Small |s l|: the series `l^{p+1} Σ_k (s l)^k / (k! (p + k + 1))`.
/// Otherwise the recurrence `E_p = (lᵖ e^{s l} − p E_{p−1}) / s`, started from
/// `E_0 = l φ₁(s l)`; it is stable for |s l| larger than p.
pub fn moment_exp(p: u32, s: C64, l: f64) -> C64 {
    let z = s * l;
    if p == 0 {
        return phi1(z) * l;
    }
    let lp1 = l.powi(p as i32 + 1);
    if z.norm_sqr() <= (p as f64 + 2.0).powi(2) {
        let mut term = C64::new(1.0, 0.0); // z^k / k!
        let mut sum = C64::new(1.0 / (p as f64 + 1.0), 0.0);
        for k in 1..80u32 {
            term *= z / k as f64;
            let add = term / (p + k + 1) as f64;
            sum += add;
            // |add| < 1e-17 |sum|, squared (no hypot in the inner loop).
            if add.norm_sqr() < 1e-34 * sum.norm_sqr() {
                break;
            }
        }
        return sum * lp1;
    }
    let ez = z.exp();
    let mut e = phi1(z) * l;
    for q in 1..=p {
        e = (ez * l.powi(q as i32) - e * q as f64) / s;
    }
    e
}

#[cfg(test)]
fn binomial(p: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (p - i) as f64 / (i + 1) as f64)
}

/// Exact integral of the product of two anchored terms over the element:
///
/// ```text
/// I = ∫₀ˡ xᵖ e^{μ₁ (x − a₁) + μ₂ (x − a₂)} dx,     a_i ∈ {0, l}, Re μ_i (x − a_i) ≤ 0
/// ```
///
/// With `s = μ₁ + μ₂`: if Re s ≤ 0, `I = e^{−μ₁a₁−μ₂a₂} E_p(s, l)`; otherwise
/// substitute `x = l − y`, `I = e^{μ₁(l−a₁)+μ₂(l−a₂)} Σ_k C(p,k) l^{p−k} (−1)^k E_k(−s, l)`.
/// Both prefactors have modulus ≤ 1 by the choice of anchors, so nothing overflows.
pub fn product_integral(p: u32, mu1: C64, a1: f64, mu2: C64, a2: f64, l: f64) -> C64 {
    product_integrals(p, mu1, a1, mu2, a2, l)[p as usize]
}

/// [`product_integral`] for every power `0 ≤ p ≤ p_max` at once: the moments
/// `E_k` are computed once and shared by all powers (an element's polynomial
/// functions meet each exponential with up to ~40 powers).
pub fn product_integrals(p_max: u32, mu1: C64, a1: f64, mu2: C64, a2: f64, l: f64) -> Vec<C64> {
    let s = mu1 + mu2;
    if s.re <= 0.0 {
        let pre = (-(mu1 * a1 + mu2 * a2)).exp();
        (0..=p_max).map(|p| pre * moment_exp(p, s, l)).collect()
    } else {
        let pre = (mu1 * (l - a1) + mu2 * (l - a2)).exp();
        let moments: Vec<C64> = (0..=p_max).map(|k| moment_exp(k, -s, l)).collect();
        (0..=p_max)
            .map(|p| {
                let mut sum = C64::new(0.0, 0.0);
                let mut binom = 1.0;
                for k in 0..=p {
                    let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                    sum += moments[k as usize] * (sign * binom * l.powi((p - k) as i32));
                    binom *= (p - k) as f64 / (k + 1) as f64;
                }
                pre * sum
            })
            .collect()
    }
}

/// The one-power form of [`product_integrals`], kept as its test oracle.
#[cfg(test)]
fn product_integral_direct(p: u32, mu1: C64, a1: f64, mu2: C64, a2: f64, l: f64) -> C64 {
    let s = mu1 + mu2;
    if s.re <= 0.0 {
        let pre = (-(mu1 * a1 + mu2 * a2)).exp();
        pre * moment_exp(p, s, l)
    } else {
        let pre = (mu1 * (l - a1) + mu2 * (l - a2)).exp();
        let mut sum = C64::new(0.0, 0.0);
        for k in 0..=p {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            sum += moment_exp(k, -s, l) * (sign * binomial(p, k) * l.powi((p - k) as i32));
        }
        pre * sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Composite Gauss–Legendre (5 points on each of many panels) as the reference.
    fn quad(f: impl Fn(f64) -> C64, l: f64) -> C64 {
        let xs = [
            0.0,
            -0.538_469_310_105_683,
            0.538_469_310_105_683,
            -0.906_179_845_938_664,
            0.906_179_845_938_664,
        ];
        let ws = [
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
            0.236_926_885_056_189,
        ];
        let panels = 4000;
        let h = l / panels as f64;
        let mut sum = C64::new(0.0, 0.0);
        for k in 0..panels {
            let mid = (k as f64 + 0.5) * h;
            for (x, w) in xs.iter().zip(ws) {
                sum += f(mid + 0.5 * h * x) * (0.5 * h * w);
            }
        }
        sum
    }

    #[test]
    fn product_integral_matches_quadrature() {
        // Tolerance 1e-10 relative: the quadrature reference is good to ~1e-13.
        let l = 0.7;
        let rates = [
            C64::new(-30.0, 12.0),
            C64::new(30.0, -12.0),
            C64::new(0.0, 0.0),
            C64::new(1e-9, 3.0),
            C64::new(-2.0, 0.0),
            C64::new(250.0, 40.0),
        ];
        for &m1 in &rates {
            for &m2 in &rates {
                for p in 0..5u32 {
                    let (a1, a2) = (anchor(m1, l), anchor(m2, l));
                    let exact = product_integral(p, m1, a1, m2, a2, l);
                    let reference = quad(
                        |x| ((m1 * (x - a1) + m2 * (x - a2)).exp()) * x.powi(p as i32),
                        l,
                    );
                    let err = (exact - reference).norm() / reference.norm().max(1e-300);
                    assert!(
                        err < 1e-10,
                        "p={p} mu1={m1} mu2={m2}: {exact} vs {reference}"
                    );
                }
            }
        }
    }

    #[test]
    fn shared_moments_match_the_direct_integral() {
        // The table of all powers against the one-power formula. Both evaluate
        // the same sums in another rounding order, so they agree to ~1e-15 of
        // the sum of the terms' moduli: l^{p+1} for Re s ≤ 0, and
        // Σ_k C(p,k) l^{p−k} |E_k(−s)| for the alternating sum of Re s > 0.
        let l = 0.3;
        for m1 in [
            C64::new(-40.0, 7.0),
            C64::new(0.0, 0.0),
            C64::new(12.0, -3.0),
        ] {
            for m2 in [C64::new(-3.0, 1.0), C64::new(55.0, 2.0), C64::new(0.0, 0.0)] {
                let (a1, a2) = (anchor(m1, l), anchor(m2, l));
                let s = m1 + m2;
                let table = product_integrals(30, m1, a1, m2, a2, l);
                for (p, t) in table.iter().enumerate() {
                    let p = p as u32;
                    let d = product_integral_direct(p, m1, a1, m2, a2, l);
                    let bound = if s.re <= 0.0 {
                        l.powi(p as i32 + 1)
                    } else {
                        let pre = (m1 * (l - a1) + m2 * (l - a2)).exp().norm();
                        (0..=p)
                            .map(|k| {
                                binomial(p, k)
                                    * l.powi((p - k) as i32)
                                    * moment_exp(k, -s, l).norm()
                            })
                            .sum::<f64>()
                            * pre
                    };
                    assert!((t - d).norm() <= 1e-13 * bound, "p={p}: {t} vs {d}");
                }
            }
        }
    }

    #[test]
    fn opposite_roots_do_not_cancel() {
        // λ and −λ: s = 0 exactly, integrand e^{λ l}·1, I = l e^{λ l} (Re λ < 0).
        let mu = C64::new(-400.0, 5.0);
        let l = 1.0;
        let got = product_integral(0, mu, 0.0, -mu, l, l);
        let want = (mu * l).exp() * l;
        assert!((got - want).norm() <= 1e-14 * want.norm().max(1e-300) + 1e-300);
    }
}
