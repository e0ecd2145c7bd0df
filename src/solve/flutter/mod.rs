//! Linear supersonic flutter in the basis of the in-vacuo modes (SPEC §2).
//!
//! ```text
//! M δ̈ + CA(p∞) δ̇ + (Ks + KI + KA(p∞)) δ = 0,   δ = Φ q,  Φᵀ M Φ = I,  Φᵀ (Ks+KI) Φ = Ω²
//! q̈ + C_q q̇ + (Ω² + K_q) q = 0,   K_q = Φᵀ KA Φ,  C_q = Φᵀ CA Φ
//! ```
//!
//! With modal viscous damping `D = diag(2 ζ_i ω_i)` (`[shell] damping_ratio`),
//! `q̈ + (C_q + D) q̇ + (Ω² + K_q) q = 0`.
//!
//! State `y = (S q, q̇)`, `S = diag(ω_i)`, so that the state matrix
//! `[[0, S], [−(Ω² + K_q) S⁻¹, −C_q − D]]` has norm ~ω_max and its eigenvalues
//! `s` are accurate to ~ε ω_max. Flutter onset: the lowest p∞ > 0 at which some
//! `Re s > 0`; the flutter frequency is `|Im s| / 2π` of that eigenvalue.

mod proof;

use crate::aero::Flow;
use crate::error::{Error, Result};
use crate::linalg::{Banded, SymmetricEigen};
use crate::shell::{Prestress, StructuralSystem, invalid};
use faer::Mat;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Options of the flutter search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlutterOptions {
    /// Lowest in-vacuo modes kept in the basis; 0 = all (the full FE system).
    pub modes: usize,
    /// Upper end of the searched range (0, p_inf_max].
    pub p_inf_max: f64,
    /// Relative width of the final bracket of p∞_crit.
    pub rel_tol: f64,
    /// Geometric scan points over [1e-4 p_inf_max, p_inf_max].
    pub scan_points: usize,
}

impl Default for FlutterOptions {
    fn default() -> Self {
        Self {
            modes: 10,
            p_inf_max: 20.0,
            rel_tol: 1e-6,
            scan_points: 28,
        }
    }
}

impl FlutterOptions {
    pub fn validate(&self) -> Result<()> {
        if !(self.p_inf_max.is_finite() && self.p_inf_max > 0.0) {
            return Err(invalid(
                "flutter.p_inf_max",
                self.p_inf_max,
                "must be finite and > 0",
            ));
        }
        if !(self.rel_tol > 0.0 && self.rel_tol < 0.1) {
            return Err(invalid(
                "flutter.rel_tol",
                self.rel_tol,
                "must lie in (0, 0.1)",
            ));
        }
        if self.scan_points < 4 {
            return Err(invalid(
                "flutter.scan_points",
                self.scan_points,
                "need at least 4",
            ));
        }
        Ok(())
    }
}

/// Outcome of a flutter search at one (n, pm, px, M).
#[derive(Debug, Clone, PartialEq)]
pub struct FlutterResult {
    /// Onset freestream pressure; `None` if stable over the whole range.
    pub p_inf_crit: Option<f64>,
    /// `|Im s| / 2π` of the eigenvalue that goes unstable (Hz).
    pub flutter_freq_hz: Option<f64>,
    /// In-vacuo modes (1-based, ascending frequency) whose modal amplitude in the
    /// critical eigenvector is at least 10 % of the largest, largest first.
    pub participating_modes: Vec<usize>,
    /// Their in-vacuo frequencies (Hz).
    pub participating_freqs_hz: Vec<f64>,
    /// Number of state-space eigen solves the search used.
    pub eigen_solves: usize,
    /// Modes in the basis.
    pub basis_size: usize,
    /// Why there is no onset, when there is none.
    pub note: Option<String>,
}

/// The aeroelastic system of one (shell, n, pm, px, flow) in a modal basis.
#[derive(Debug)]
pub struct AeroelasticSystem {
    /// In-vacuo circular frequencies of the basis (rad/s), ascending.
    pub omega: Vec<f64>,
    /// State scaling `S = diag(s_i)`, `s_i = ω_i` (1 for rigid-body modes).
    scale: Vec<f64>,
    /// `Φᵀ (γ c_x ∫∫N_wᵀN_w,x + γ c_w ∫∫N_wᵀN_w) Φ`: aerodynamic stiffness per unit p∞.
    k_aero: Mat<f64>,
    /// `Φᵀ (γ c_t/a∞ ∫∫N_wᵀN_w) Φ`: aerodynamic damping per unit p∞.
    c_aero: Mat<f64>,
    /// `2 ζ_i ω_i`: modal viscous damping (zero unless [`Self::with_damping`]).
    damping: Vec<f64>,
    /// Eigen solves since the last search started (atomic: the system is Sync).
    solves: AtomicUsize,
    /// The last two solves' p∞ and eigenvalues: the onset's mode is found at
    /// the bracket's unstable end, which the refinement has just solved.
    recent: Mutex<Vec<(f64, Vec<C64>)>>,
}

impl AeroelasticSystem {
    /// Projects the piston-theory matrices on the lowest `modes` in-vacuo modes
    /// of the prestressed shell (all of them if `modes` is 0 or too large).
    pub fn new(
        sys: &StructuralSystem,
        prestress: Prestress,
        flow: &Flow,
        modes: usize,
    ) -> Result<Self> {
        let eig = Self::in_vacuo_basis(sys, prestress, modes)?;
        Self::from_eigen(sys, &eig, modes, flow)
    }

    /// The in-vacuo eigenpairs of a basis of `modes`: the lowest ones from the
    /// banded Lanczos solver; `modes = 0` (the full FE system) from the dense one.
    pub fn in_vacuo_basis(
        sys: &StructuralSystem,
        prestress: Prestress,
        modes: usize,
    ) -> Result<SymmetricEigen> {
        if modes == 0 {
            sys.in_vacuo_eigen(prestress)
        } else {
            sys.in_vacuo_eigen_lowest(prestress, modes)
        }
    }

    /// The aeroelastic system on the lowest `modes` of `eig` (all if 0 or
    /// more than there are): one eigen solve serves several basis sizes.
    pub fn from_eigen(
        sys: &StructuralSystem,
        eig: &SymmetricEigen,
        modes: usize,
        flow: &Flow,
    ) -> Result<Self> {
        flow.validate()?;
        let total = eig.values.len();
        let count = if modes == 0 { total } else { modes.min(total) };
        let phi = eig.vectors.subcols(0, count);
        let (cx, ct, cw) = flow.linear_coefficients(sys.shell.radius);
        let g = flow.gamma;
        let wx = sys.reduce(&sys.w_wx);
        let ww = sys.reduce(&sys.w_w);
        let k_aero = Banded::combination(&[(g * cx, &wx), (g * cw, &ww)]).project(phi);
        let c_aero = ww.project(phi) * (g * ct / flow.a_inf);
        let omega: Vec<f64> = eig.values[..count]
            .iter()
            .map(|v| v.max(0.0).sqrt())
            .collect();
        Ok(Self {
            damping: vec![0.0; count],
            scale: state_scale(&omega),
            omega,
            k_aero,
            c_aero,
            solves: AtomicUsize::new(0),
            recent: Mutex::new(Vec::new()),
        })
    }

    /// The system on the lowest `modes` of this one's basis (all if 0 or
    /// more than there are): the leading blocks of its modal matrices, so
    /// that a study's search basis and its larger check basis share one
    /// projection. The same system as [`Self::from_eigen`] on those modes
    /// (to the summation order of the projection).
    pub fn leading(&self, modes: usize) -> Self {
        let total = self.basis_size();
        let count = if modes == 0 { total } else { modes.min(total) };
        let omega = self.omega[..count].to_vec();
        Self {
            scale: state_scale(&omega),
            omega,
            k_aero: self.k_aero.subcols(0, count).subrows(0, count).to_owned(),
            c_aero: self.c_aero.subcols(0, count).subrows(0, count).to_owned(),
            damping: self.damping[..count].to_vec(),
            solves: AtomicUsize::new(0),
            recent: Mutex::new(Vec::new()),
        }
    }

    /// Modal viscous damping: `q̈_i + 2 ζ_i ω_i q̇_i + …`, ζ_i = `zeta(i)` for
    /// the basis' modes (0-based), as flutter codes take structural damping
    /// (Nastran's modal damping tables).
    pub fn with_damping(mut self, zeta: impl Fn(usize) -> f64) -> Self {
        self.damping = self
            .omega
            .iter()
            .enumerate()
            .map(|(i, w)| 2.0 * zeta(i) * w)
            .collect();
        self
    }

    pub fn basis_size(&self) -> usize {
        self.omega.len()
    }

    /// The state matrix at p∞, row-major (the QR's layout), built by blocks.
    fn state_matrix(&self, p_inf: f64) -> Vec<f64> {
        let m = self.basis_size();
        let n = 2 * m;
        let s = &self.scale;
        let mut a = vec![0.0; n * n];
        for i in 0..m {
            a[i * n + m + i] = s[i];
            let row = &mut a[(m + i) * n..(m + i + 1) * n];
            for j in 0..m {
                let diag = if i == j {
                    self.omega[i] * self.omega[i]
                } else {
                    0.0
                };
                row[j] = -(diag + p_inf * self.k_aero[(i, j)]) / s[j];
                let d = if i == j { self.damping[i] } else { 0.0 };
                row[m + j] = -p_inf * self.c_aero[(i, j)] - d;
            }
        }
        a
    }

    /// Eigenvalues `s` (1/s) of the state matrix at p∞.
    ///
    /// By the small-matrix Hessenberg–QR of [`crate::linalg::small_eigen`]
    /// (3–4× faster than faer's general solver at these sizes), with faer's
    /// as the fallback should the QR iteration not converge.
    pub fn eigenvalues(&self, p_inf: f64) -> Result<Vec<C64>> {
        let recent = |memo: &Vec<(f64, Vec<C64>)>| {
            memo.iter()
                .find(|(p, _)| p.to_bits() == p_inf.to_bits())
                .map(|(_, v)| v.clone())
        };
        if let Some(values) = recent(&self.recent.lock().unwrap()) {
            return Ok(values);
        }
        self.solves.fetch_add(1, Ordering::Relaxed);
        let n = 2 * self.basis_size();
        let mut dense = self.state_matrix(p_inf);
        let values = match crate::linalg::small_eigen::real_eigenvalues(&mut dense, n) {
            Some(values) => values,
            None => {
                let a = self.state_matrix(p_inf);
                Mat::from_fn(n, n, |i, j| a[i * n + j])
                    .eigenvalues()
                    .map_err(|e| {
                        Error::Eigen(format!("aeroelastic eigenvalues at p_inf = {p_inf}: {e:?}"))
                    })?
            }
        };
        let mut memo = self.recent.lock().unwrap();
        if memo.len() == 2 {
            memo.remove(0);
        }
        memo.push((p_inf, values.clone()));
        Ok(values)
    }

    /// `max Re s` at p∞: negative when every mode is damped.
    pub fn growth_rate(&self, p_inf: f64) -> Result<f64> {
        Ok(self
            .eigenvalues(p_inf)?
            .iter()
            .map(|s| s.re)
            .fold(f64::NEG_INFINITY, f64::max))
    }

    /// `max Re s` over the eigenvalues that are not truncation artifacts, and
    /// the in-vacuo mode (1-based) dominating an ignored unstable one, if any.
    ///
    /// Piston theory couples neighbouring axial modes; the top modes of a
    /// truncated basis lack their partners and can flutter spuriously (the
    /// Galerkin reference shows such onsets moving erratically with the basis
    /// size and vanishing in a complete basis). An unstable eigenvalue whose
    /// eigenvector is dominated by a mode of the top fifth of the basis (bases of
    /// 5 modes or more) is such an artifact: it is reported, not taken as onset.
    pub fn trusted_growth_rate(&self, p_inf: f64) -> Result<(f64, Option<usize>)> {
        let noise = self.noise();
        let values = self.eigenvalues(p_inf)?;
        let raw = values
            .iter()
            .map(|s| s.re)
            .fold(f64::NEG_INFINITY, f64::max);
        let size = self.basis_size();
        if raw <= noise || size < 5 {
            return Ok((raw, None));
        }
        let mut trusted = f64::NEG_INFINITY;
        let mut artifact = None;
        for s in &values {
            // One eigenvector per conjugate pair: the Im ≥ 0 member classifies both.
            let unstable = s.re > noise;
            let dominant = if unstable {
                let t = if s.im >= 0.0 { *s } else { s.conj() };
                dominant_mode(&self.modal_amplitudes(p_inf, t)?)
            } else {
                0
            };
            if unstable && dominant * 5 > size * 4 {
                artifact = Some(dominant);
            } else {
                trusted = trusted.max(s.re);
            }
        }
        Ok((trusted, artifact))
    }

    /// Modal amplitudes |q_i| of the eigenvector of eigenvalue `s` of the
    /// state matrix at p∞, by two steps of inverse iteration with a shift μ
    /// just off `s` on the modal equations themselves,
    ///
    /// ```text
    /// Q(μ) q = (μ² I + μ (p C_q + D) + Ω² + p K_q) q       (q̇ = s q)
    /// ```
    ///
    /// one complex LU of m×m (an eighth of the 2m×2m state matrix's).
    fn modal_amplitudes(&self, p_inf: f64, s: C64) -> Result<Vec<f64>> {
        use faer::linalg::solvers::Solve;
        let m = self.basis_size();
        let mu = s + C64::new(0.0, 1e-9 * s.norm().max(1.0));
        let q = Mat::<C64>::from_fn(m, m, |i, j| {
            let (w2, d) = if i == j {
                (self.omega[i] * self.omega[i], self.damping[i])
            } else {
                (0.0, 0.0)
            };
            mu * (p_inf * self.c_aero[(i, j)] + d)
                + (w2 + p_inf * self.k_aero[(i, j)])
                + if i == j { mu * mu } else { C64::new(0.0, 0.0) }
        });
        let lu = q.partial_piv_lu();
        let mut x = Mat::<C64>::from_fn(m, 1, |i, _| C64::new(1.0 + 0.1 * i as f64, 0.0));
        for _ in 0..2 {
            x = lu.solve(&x);
            let norm = x.norm_l2();
            if !(norm.is_finite() && norm > 0.0) {
                return Err(Error::Eigen(format!("inverse iteration at s = {s}")));
            }
            x = x * faer::Scale(C64::new(1.0 / norm, 0.0));
        }
        Ok((0..m).map(|i| x[(i, 0)].norm()).collect())
    }

    /// Round-off level of eigenvalue real parts: `Re s` above it is growth.
    fn noise(&self) -> f64 {
        1e-11 * self.omega.last().copied().unwrap_or(1.0).max(1.0)
    }

    /// The lowest p∞ in (0, p_inf_max] at which some eigenvalue has `Re s > 0`,
    /// truncation artifacts of the basis' top modes excepted (they are named in
    /// the note; see [`Self::trusted_growth_rate`]).
    ///
    /// A geometric scan brackets the first sign change of `max Re s` (it is
    /// continuous in p∞ even where modes swap); between scan points whose growth
    /// rate peaks below zero, a golden-section search looks for a narrow
    /// unstable window that the scan stepped over. Brent's method (inverse
    /// quadratic interpolation safeguarded by bisection) then narrows the
    /// bracket to `rel_tol`, keeping the unstable end.
    pub fn critical_p_inf(&self, opts: &FlutterOptions) -> Result<FlutterResult> {
        self.search(opts, true)
    }

    /// [`Self::critical_p_inf`] with every scan point's eigenvalues solved,
    /// none proved stable instead: the oracle of the tests that the proof
    /// changes no step of the search.
    #[doc(hidden)]
    pub fn critical_p_inf_solving_every_point(
        &self,
        opts: &FlutterOptions,
    ) -> Result<FlutterResult> {
        self.search(opts, false)
    }

    fn search(&self, opts: &FlutterOptions, certify: bool) -> Result<FlutterResult> {
        opts.validate()?;
        self.solves.store(0, Ordering::Relaxed);
        let noise = self.noise();
        let count = opts.scan_points;
        let lo = opts.p_inf_max * 1e-4;
        let ratio = (opts.p_inf_max / lo).powf(1.0 / (count - 1) as f64);
        let grid: Vec<f64> = (0..count).map(|k| lo * ratio.powi(k as i32)).collect();
        // Scan points whose interval from the previous one is proved stable
        // ([`Self::proved_stable`]) get their growth rate only if a later step
        // reads it: the search takes the same steps as with every rate solved.
        // The proof is second order in the coupling, which grows with p∞:
        // once it fails, the scan stops trying.
        let mut certified = vec![false; count];
        let mut proving = certify;
        let mut rates: Vec<Option<f64>> = vec![None; count];
        let mut artifact: Option<(f64, usize)> = None;
        let rate = |k: usize,
                    rates: &mut [Option<f64>],
                    artifact: &mut Option<(f64, usize)>|
         -> Result<f64> {
            if let Some(g) = rates[k] {
                return Ok(g);
            }
            let (g, art) = self.trusted_growth_rate(grid[k])?;
            if let (None, Some(mode)) = (*artifact, art) {
                *artifact = Some((grid[k], mode));
            }
            rates[k] = Some(g);
            Ok(g)
        };
        let mut bracket = None;
        for (k, &p) in grid.iter().enumerate() {
            if proving {
                certified[k] = self.proved_stable(grid[k.saturating_sub(1)], p);
                proving = certified[k];
            }
            if !certified[k] {
                let g = rate(k, &mut rates, &mut artifact)?;
                if g > noise {
                    // The scan's growth rates at both ends serve the refinement.
                    let below = if k == 0 {
                        (0.0, Some(-noise))
                    } else {
                        (
                            grid[k - 1],
                            Some(rate(k - 1, &mut rates, &mut artifact)? - noise),
                        )
                    };
                    bracket = Some((below, (p, Some(g - noise))));
                    break;
                }
            }
            // Peak below zero at k−1: look between k−2 and k for a hidden
            // window (none where both intervals are proved stable).
            if k >= 2 && !(certified[k - 1] && certified[k]) {
                let g1 = rate(k - 1, &mut rates, &mut artifact)?;
                if g1 > rate(k, &mut rates, &mut artifact)?
                    && g1 > rate(k - 2, &mut rates, &mut artifact)?
                {
                    if let Some(b) = self.hidden_window(grid[k - 2], grid[k], noise)? {
                        bracket = Some(((b.0, None), (b.1, None)));
                        break;
                    }
                }
            }
        }
        let size = self.basis_size();
        let artifact_note = |(p, mode): (f64, usize)| {
            format!(
                "ignored a truncation artifact: an eigenvalue dominated by in-vacuo mode \
                 {mode} of {size} is unstable from p_inf ≈ {p:.6} (first scan point); \
                 compare with another flutter_modes"
            )
        };
        let Some((a, b)) = bracket else {
            let mut note = format!("no flutter for p_inf in (0, {}]", opts.p_inf_max);
            if let Some(art) = artifact {
                note = format!("{note}; {}", artifact_note(art));
            }
            return Ok(FlutterResult {
                p_inf_crit: None,
                flutter_freq_hz: None,
                participating_modes: Vec::new(),
                participating_freqs_hz: Vec::new(),
                eigen_solves: self.solves.load(Ordering::Relaxed),
                basis_size: size,
                note: Some(note),
            });
        };
        let b = self.refine_onset(a, b, opts.rel_tol, noise)?;
        let (freq, modes) = self.critical_mode(b)?;
        let note = artifact.map(artifact_note);
        Ok(FlutterResult {
            p_inf_crit: Some(b),
            flutter_freq_hz: Some(freq),
            participating_freqs_hz: modes
                .iter()
                .map(|&i| self.omega[i - 1] / (2.0 * PI))
                .collect(),
            participating_modes: modes,
            eigen_solves: self.solves.load(Ordering::Relaxed),
            basis_size: size,
            note,
        })
    }

    /// Root finder on `g(p) = max Re s − noise` over the bracket (g(a) ≤ 0 <
    /// g(b), either value given if known); returns the unstable end of a bracket narrower than `rel_tol · b`.
    ///
    /// `g` is smooth on the unstable side only: there it is the real part of
    /// the critical eigenvalue, below the onset that of another one (a kink at
    /// the root), so interpolating across the root stalls. The unstable side's
    /// two points nearest the root give two estimates that straddle it for a
    /// crossing `g ∝ (p − p_c)^κ`, ½ ≤ κ ≤ 1 (a single mode's, κ = 1, or a
    /// coalescence, κ = ½):
    ///
    /// ```text
    /// secant on g:   p₁ − g₁ (p₂ − p₁)/(g₂ − g₁)      exact for κ = 1, below p_c for κ < 1
    /// secant on g²:  p₁ − g₁² (p₂ − p₁)/(g₂² − g₁²)   exact for κ = ½, above p_c for κ > ½
    /// ```
    ///
    /// The first is tried, then the second if it fell stable. Each estimate is
    /// evaluated just either side (± 0.45 rel_tol), which closes the bracket at
    /// once when it is right. Brent's steps (inverse quadratic interpolation
    /// through the last three points, safeguarded by bisection) take over
    /// while the unstable side has one point, or when two steps did not halve
    /// the bracket.
    fn refine_onset(
        &self,
        (a, ga): (f64, Option<f64>),
        (b, gb): (f64, Option<f64>),
        rel_tol: f64,
        noise: f64,
    ) -> Result<f64> {
        let g = |p: f64| -> Result<f64> { Ok(self.trusted_growth_rate(p)?.0 - noise) };
        // Invariant: lo is stable (g ≤ 0), hi unstable (g > 0); (hi2, ghi2) the
        // unstable point next above hi, once there is one. Values the scan
        // found are not computed again.
        let (mut lo, mut hi) = (a, b);
        let mut glo = match ga {
            Some(v) => v,
            None if a > 0.0 => g(a)?,
            None => -noise,
        };
        let mut ghi = match gb {
            Some(v) => v,
            None => g(b)?,
        };
        let mut hi2: Option<(f64, f64)> = None;
        let mut prev: Option<(f64, f64)> = None;
        let mut slow = 0;
        let mut squared_next = false;
        for _ in 0..100 {
            if hi - lo <= rel_tol * hi {
                break;
            }
            let width = hi - lo;
            let tau = 0.45 * rel_tol * hi;
            let inside = |x: f64| x.is_finite() && x > lo + tau && x < hi - tau;
            let unstable_side = hi2.map(|(p2, g2)| {
                if squared_next {
                    hi - ghi * ghi * (p2 - hi) / (g2 * g2 - ghi * ghi)
                } else {
                    hi - ghi * (p2 - hi) / (g2 - ghi)
                }
            });
            let (mut x, pair) = match unstable_side {
                Some(x) if inside(x) && slow < 2 => (x, true),
                _ => {
                    let x = match prev {
                        Some((pc, gc)) if gc != glo && gc != ghi && glo != ghi => {
                            lo * ghi * gc / ((glo - ghi) * (glo - gc))
                                + hi * glo * gc / ((ghi - glo) * (ghi - gc))
                                + pc * glo * ghi / ((gc - glo) * (gc - ghi))
                        }
                        _ => lo - glo * (hi - lo) / (ghi - glo),
                    };
                    (x, false)
                }
            };
            if !inside(x) || slow >= 2 {
                x = 0.5 * (lo + hi);
                slow = 0;
            }
            let points: &[f64] = if pair || width < 1e-2 * hi {
                &[x - tau, x + tau]
            } else {
                &[x]
            };
            let mut fell_stable = false;
            for &xp in points {
                if !(xp > lo && xp < hi) {
                    continue;
                }
                let gx = g(xp)?;
                if gx > 0.0 {
                    hi2 = Some((hi, ghi));
                    prev = Some((hi, ghi));
                    hi = xp;
                    ghi = gx;
                } else {
                    prev = Some((lo, glo));
                    lo = xp;
                    glo = gx;
                    fell_stable = true;
                }
            }
            // A secant on g that fell stable overshot a κ < 1 crossing: try g² next.
            squared_next = pair && fell_stable && !squared_next;
            slow = if hi - lo > 0.5 * width { slow + 1 } else { 0 };
        }
        Ok(hi)
    }

    /// Golden-section maximisation of the growth rate on [a, b]; returns a
    /// bracket (stable, unstable) if the maximum is above the noise.
    fn hidden_window(&self, a: f64, b: f64, noise: f64) -> Result<Option<(f64, f64)>> {
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        let (mut a, mut b) = (a, b);
        let left = a;
        let mut x1 = b - phi * (b - a);
        let mut x2 = a + phi * (b - a);
        let g = |p: f64| -> Result<f64> { Ok(self.trusted_growth_rate(p)?.0) };
        let (mut g1, mut g2) = (g(x1)?, g(x2)?);
        for _ in 0..30 {
            if g1.max(g2) > noise {
                let p = if g1 > noise { x1 } else { x2 };
                return Ok(Some((left, p)));
            }
            if g1 > g2 {
                b = x2;
                x2 = x1;
                g2 = g1;
                x1 = b - phi * (b - a);
                g1 = g(x1)?;
            } else {
                a = x1;
                x1 = x2;
                g1 = g2;
                x2 = a + phi * (b - a);
                g2 = g(x2)?;
            }
            if b - a < 1e-6 * b {
                break;
            }
        }
        Ok(None)
    }

    /// Frequency (Hz) of the fastest-growing trusted eigenvalue at p∞ (see
    /// [`Self::trusted_growth_rate`]) and the in-vacuo modes that take part in
    /// it: amplitude at least 10 % of the largest, largest first.
    fn critical_mode(&self, p_inf: f64) -> Result<(f64, Vec<usize>)> {
        // Eigenvalues by the QR iteration, then an eigenvector by inverse
        // iteration only for the candidates (fastest-growing first) until one
        // is trusted: the same choice as classifying every eigenvector.
        let mut values = self.eigenvalues(p_inf)?;
        values.sort_by(|a, b| b.re.total_cmp(&a.re));
        let size = self.basis_size();
        let noise = self.noise();
        let mut chosen = None;
        for s in &values {
            let t = if s.im >= 0.0 { *s } else { s.conj() };
            let amp = self.modal_amplitudes(p_inf, t)?;
            let artifact = size >= 5 && s.re > noise && dominant_mode(&amp) * 5 > size * 4;
            if !artifact {
                chosen = Some((*s, amp));
                break;
            }
        }
        let (s, amp) = match chosen {
            Some(c) => c,
            None => {
                let s = values[0];
                let amp = self.modal_amplitudes(p_inf, if s.im >= 0.0 { s } else { s.conj() })?;
                (s, amp)
            }
        };
        let top = amp.iter().copied().fold(0.0, f64::max);
        let mut modes: Vec<usize> = (0..size).filter(|&i| amp[i] >= 0.1 * top).collect();
        modes.sort_by(|&i, &j| amp[j].total_cmp(&amp[i]));
        Ok((
            s.im.abs() / (2.0 * PI),
            modes.into_iter().map(|i| i + 1).collect(),
        ))
    }
}

/// `s_i = ω_i`, 1 for rigid-body modes (ω below 1e-6 of the basis' top).
fn state_scale(omega: &[f64]) -> Vec<f64> {
    let top = omega.last().copied().unwrap_or(1.0);
    omega
        .iter()
        .map(|&w| if w > 1e-6 * top { w } else { 1.0 })
        .collect()
}

/// The in-vacuo mode (1-based) with the largest modal amplitude.
fn dominant_mode(amplitudes: &[f64]) -> usize {
    (0..amplitudes.len())
        .max_by(|&i, &j| amplitudes[i].total_cmp(&amplitudes[j]))
        .map_or(0, |i| i + 1)
}
