//! Typed library errors. Each variant carries the values that caused it, so a
//! job record can say exactly which design point failed and why.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    #[error("invalid input: {key} = {value}: {reason}")]
    InvalidInput {
        key: String,
        value: String,
        reason: String,
    },

    #[error(
        "characteristic roots of Sanders' equations are repeated for n = {n} \
         (h/R = {h_over_r:e}, element l/R = {l_over_r:e}): the exponential displacement \
         functions are degenerate (closest pair {lambda_a} and {lambda_b})"
    )]
    RepeatedRoots {
        n: usize,
        h_over_r: f64,
        l_over_r: f64,
        lambda_a: String,
        lambda_b: String,
    },

    #[error(
        "element matrix [A] is ill-conditioned for n = {n} (h/R = {h_over_r:e}, element \
         l/R = {l_over_r:e}): condition number {cond:e}; use more or fewer elements"
    )]
    IllConditioned {
        n: usize,
        h_over_r: f64,
        l_over_r: f64,
        cond: f64,
    },

    #[error(
        "element matrices lost accuracy for n = {n} (h/R = {h_over_r:e}, element l/R = \
         {l_over_r:e}): {what} = {value:e}"
    )]
    LostAccuracy {
        n: usize,
        h_over_r: f64,
        l_over_r: f64,
        what: &'static str,
        value: f64,
    },

    /// The shell's matrices overflow 64-bit floats (E = 1e308, say): the
    /// values are out of the range the model can compute in.
    #[error(
        "the shell's matrices for n = {n} are not finite: a value of the shell (E, rho, \
         h, L, R or a prestress) is out of the model's range (its products overflow \
         64-bit floats); use consistent units of ordinary size"
    )]
    OutOfModelRange { n: usize },

    #[error(
        "the prestressed shell is unstable (buckled) for n = {n}, pm = {pm}, px = {px}: \
         lowest eigenvalue ω² = {eigenvalue:e} rad²/s² < 0"
    )]
    Buckled {
        n: usize,
        pm: f64,
        px: f64,
        eigenvalue: f64,
    },

    #[error("stiffness matrix is not positive definite (lowest eigenvalue {lowest:e})")]
    NotPositiveDefinite { lowest: f64 },

    #[error("mass matrix is not positive definite for n = {n}")]
    MassNotPositiveDefinite { n: usize },

    #[error("eigen solver failed: {0}")]
    Eigen(String),

    #[error("no flutter bracket: growth rate did not change sign in (0, {p_inf_max}]")]
    FlutterNotBracketed { p_inf_max: f64 },

    #[error(
        "harmonic balance did not converge at p_inf = {p_inf} with {harmonics} harmonics: \
         scaled residual {residual:e} after {iterations} Newton iterations"
    )]
    HarmonicBalanceNotConverged {
        p_inf: f64,
        harmonics: usize,
        iterations: usize,
        residual: f64,
    },

    #[error(
        "harmonic balance at p_inf = {p_inf}: the top harmonics' share {share:e} of the orbit \
         is above {share_tol:e} with {harmonics} harmonics (the most allowed)"
    )]
    HarmonicsNotConverged {
        p_inf: f64,
        harmonics: usize,
        share: f64,
        share_tol: f64,
    },

    #[error("{0}")]
    Other(String),
}

pub type Result<T> = std::result::Result<T, Error>;
