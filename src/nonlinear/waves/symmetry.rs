//! The shell's O(2) symmetry on the modal coordinates: rotations θ → θ + φ
//! and the reflection θ → −θ of a perfect shell in axial flow (Golubitsky,
//! Stewart & Schaeffer, *Singularities and Groups in Bifurcation Theory*
//! vol. II, ch. XVII), and the periodic system restricted to the subspace
//! the reflection fixes (the standing waves of cos nθ).
//!
//! ```text
//! w = Σ_j W_j(x) (a_j cos kθ + b_j sin kθ)                  (a pair of modes of wave number k)
//! rotation R(φ): w(θ − φ):   a' = a cos kφ − b sin kφ,   b' = a sin kφ + b cos kφ
//! generator G = dR/dφ at 0:  (G q)_a = −k b,   (G q)_b = k a,   R(φ) = exp(φ G)
//! reflection κ:  w(−θ):      a' = a,  b' = −b               (n = 0 fixed by both)
//! equivariance:  f(R y) = R f(y),  f(κ y) = κ f(y),   y = (q, q̇), R and κ on q and q̇ alike
//! ```
//!
//! The companion of a mode (`Trig::Sin`) has the same x-functions with u, v
//! and w of the cos mode rotated by a quarter wave (SPEC §2: u sin, v −cos,
//! w sin), so that the rotation of a cos mode is a combination of it and its
//! companion, exactly. `tests/nonlinear_o2_symmetry.rs` checks the equivariance
//! of the shell's vector field to round-off.

use crate::error::{Error, Result};
use crate::nonlinear::model::condensed::QuasiStaticAxisymmetric;
use crate::nonlinear::model::modes::{BasisMode, Trig};
use crate::nonlinear::model::system::NonlinearModalSystem;
use crate::nonlinear::orbits::periodic::PeriodicSystem;
use faer::Mat;

/// The O(2) action on the N coordinates of a modal system (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct O2Action {
    /// Wave number k of each coordinate.
    wave: Vec<usize>,
    /// Whether the coordinate is a sin kθ one (odd under the reflection).
    odd: Vec<bool>,
    /// The coordinate of the same k and axial shape with the other trig factor.
    partner: Vec<Option<usize>>,
}

impl O2Action {
    /// The action on coordinates whose modes are `modes` (in order).
    pub fn new(modes: &[&BasisMode]) -> Self {
        Self::from_factors(
            &modes
                .iter()
                .map(|m| (m.n, m.trig, m.axial))
                .collect::<Vec<_>>(),
        )
    }

    /// The action on coordinates of circumferential factors `(k, trig,
    /// axial index)`: two coordinates of one k and axial index with either
    /// trig are a pair.
    pub fn from_factors(factors: &[(usize, Trig, usize)]) -> Self {
        let partner = factors
            .iter()
            .map(|&(k, t, a)| {
                (k != 0)
                    .then(|| {
                        factors
                            .iter()
                            .position(|&(k2, t2, a2)| k2 == k && a2 == a && t2 != t)
                    })
                    .flatten()
            })
            .collect();
        Self {
            wave: factors.iter().map(|f| f.0).collect(),
            odd: factors
                .iter()
                .map(|&(k, t, _)| k != 0 && t == Trig::Sin)
                .collect(),
            partner,
        }
    }

    /// The action on a modal system's coordinates (its whole basis).
    pub fn of_system(s: &NonlinearModalSystem) -> Self {
        Self::new(&s.basis.iter().collect::<Vec<_>>())
    }

    /// The action on a condensed system's dynamic coordinates.
    pub fn of_condensed(c: &QuasiStaticAxisymmetric) -> Self {
        let basis = &c.system().basis;
        Self::new(&c.free().iter().map(|&i| &basis[i]).collect::<Vec<_>>())
    }

    pub fn coordinates(&self) -> usize {
        self.wave.len()
    }

    /// Wave number of coordinate i.
    pub fn wave(&self, i: usize) -> usize {
        self.wave[i]
    }

    /// The coordinate paired with i by the rotations (its companion, or the
    /// cos mode of a companion).
    pub fn partner(&self, i: usize) -> Option<usize> {
        self.partner[i]
    }

    /// Ok when every coordinate of k ≠ 0 has its partner, so that the
    /// rotations map the coordinates' span onto itself; otherwise an error
    /// naming the first unpaired mode.
    pub fn check_rotations(&self) -> Result<()> {
        match (0..self.coordinates()).find(|&i| self.wave[i] != 0 && self.partner[i].is_none()) {
            None => Ok(()),
            Some(i) => Err(Error::Other(format!(
                "O(2) symmetry: coordinate {i} ({} {}θ) has no partner in the basis, so the \
                 rotations leave it (companions of every family of n ≠ 0 are needed: \
                 companion and double_companion)",
                if self.odd[i] { "sin" } else { "cos" },
                self.wave[i]
            ))),
        }
    }

    /// Coordinates fixed by the reflection (cos kθ and n = 0), ascending.
    pub fn even(&self) -> Vec<usize> {
        (0..self.coordinates()).filter(|&i| !self.odd[i]).collect()
    }

    /// Coordinates the reflection changes in sign (sin kθ), ascending.
    pub fn odd(&self) -> Vec<usize> {
        (0..self.coordinates()).filter(|&i| self.odd[i]).collect()
    }

    /// `R(φ) z` for `z` of N entries or a state of 2N (q and q̇ alike).
    pub fn rotate(&self, phi: f64, z: &[f64]) -> Vec<f64> {
        let n = self.coordinates();
        let mut out = z.to_vec();
        for block in 0..z.len() / n {
            let off = block * n;
            for i in 0..n {
                let (Some(j), false) = (self.partner[i], self.odd[i]) else {
                    continue;
                };
                let (s, c) = (self.wave[i] as f64 * phi).sin_cos();
                let (a, b) = (z[off + i], z[off + j]);
                out[off + i] = a * c - b * s;
                out[off + j] = a * s + b * c;
            }
        }
        out
    }

    /// `κ z` for `z` of N or 2N entries.
    pub fn reflect(&self, z: &[f64]) -> Vec<f64> {
        let n = self.coordinates();
        z.iter()
            .enumerate()
            .map(|(k, v)| if self.odd[k % n] { -v } else { *v })
            .collect()
    }

    /// `G z` for `z` of N or 2N entries (blockwise).
    pub fn generate(&self, z: &[f64]) -> Vec<f64> {
        let n = self.coordinates();
        let mut out = vec![0.0; z.len()];
        for block in 0..z.len() / n {
            let off = block * n;
            for i in 0..n {
                if let Some(j) = self.partner[i] {
                    let k = self.wave[i] as f64;
                    // cos: (G q)_a = −k b; sin: (G q)_b = k a.
                    out[off + i] = if self.odd[i] {
                        k * z[off + j]
                    } else {
                        -k * z[off + j]
                    };
                }
            }
        }
        out
    }

    /// The generator G (N × N).
    pub fn generator(&self) -> Mat<f64> {
        let n = self.coordinates();
        let mut g = Mat::zeros(n, n);
        for i in 0..n {
            if let Some(j) = self.partner[i] {
                let k = self.wave[i] as f64;
                g[(i, j)] = if self.odd[i] { k } else { -k };
            }
        }
        g
    }
}

/// A [`PeriodicSystem`] restricted to the coordinates `keep` of another
/// (the others held at zero): exact where the subspace is invariant, as the
/// reflection-fixed one is (`f(κ y) = κ f(y)`, so the odd rows vanish on it).
#[derive(Debug)]
pub struct FixedSubspace<'a, S: PeriodicSystem + ?Sized> {
    system: &'a S,
    keep: Vec<usize>,
    lead: usize,
    /// The symmetry whose reflection fixes the subspace, when known.
    action: Option<O2Action>,
}

impl<'a, S: PeriodicSystem + ?Sized> FixedSubspace<'a, S> {
    /// The subspace of `keep` (coordinates of `system`, ascending), which
    /// must hold the lead.
    pub fn new(system: &'a S, keep: Vec<usize>) -> Result<Self> {
        let lead = keep
            .iter()
            .position(|&i| i == system.lead())
            .ok_or_else(|| {
                Error::Other("fixed subspace: the lead coordinate is not in it".into())
            })?;
        Ok(Self {
            system,
            keep,
            lead,
            action: None,
        })
    }

    /// The reflection-fixed subspace of `system` under `action`.
    pub fn reflection_fixed(system: &'a S, action: &O2Action) -> Result<Self> {
        let mut sub = Self::new(system, action.even())?;
        sub.action = Some(action.clone());
        Ok(sub)
    }

    /// The symmetry whose reflection fixes the subspace
    /// ([`Self::reflection_fixed`]; `None` for [`Self::new`]).
    pub fn action(&self) -> Option<&O2Action> {
        self.action.as_ref()
    }

    /// Indices (of the whole system's coordinates) of the kept ones.
    pub fn kept(&self) -> &[usize] {
        &self.keep
    }

    /// The whole system's state of a state of the subspace.
    pub fn embed(&self, y: &[f64]) -> Vec<f64> {
        let (n, m) = (self.system.coordinates(), self.keep.len());
        let mut full = vec![0.0; 2 * n];
        for (k, &i) in self.keep.iter().enumerate() {
            full[i] = y[k];
            full[n + i] = y[m + k];
        }
        full
    }

    fn full_index(&self, c: usize) -> usize {
        let m = self.keep.len();
        if c < m {
            self.keep[c]
        } else {
            self.system.coordinates() + self.keep[c - m]
        }
    }

    fn extract(&self, full: &[f64], out: &mut [f64]) {
        for (c, v) in out.iter_mut().enumerate() {
            *v = full[self.full_index(c)];
        }
    }

    fn restrict(&self, j: &Mat<f64>) -> Mat<f64> {
        let m2 = 2 * self.keep.len();
        Mat::from_fn(m2, m2, |r, c| j[(self.full_index(r), self.full_index(c))])
    }
}

impl<S: PeriodicSystem + ?Sized> PeriodicSystem for FixedSubspace<'_, S> {
    fn coordinates(&self) -> usize {
        self.keep.len()
    }
    fn lead(&self) -> usize {
        self.lead
    }
    fn length_scale(&self) -> f64 {
        self.system.length_scale()
    }
    fn time_step(&self) -> f64 {
        self.system.time_step()
    }
    fn vector_field(&self, p: f64, y: &[f64], dy: &mut [f64]) {
        let full = self.embed(y);
        let mut df = vec![0.0; full.len()];
        self.system.vector_field(p, &full, &mut df);
        self.extract(&df, dy);
    }
    fn vector_field_jacobian(&self, p: f64, y: &[f64]) -> Mat<f64> {
        self.restrict(&self.system.vector_field_jacobian(p, &self.embed(y)))
    }
    fn vector_field_and_jacobian(&self, p: f64, y: &[f64], dy: &mut [f64]) -> Mat<f64> {
        let full = self.embed(y);
        let mut df = vec![0.0; full.len()];
        let j = self.system.vector_field_and_jacobian(p, &full, &mut df);
        self.extract(&df, dy);
        self.restrict(&j)
    }
    fn linearization(
        &self,
        p: f64,
        y: &[f64],
        dy: &mut [f64],
        dfdp: Option<&mut [f64]>,
    ) -> Mat<f64> {
        self.linearization_at_sample(p, y, dy, dfdp, usize::MAX)
    }
    fn linearization_at_sample(
        &self,
        p: f64,
        y: &[f64],
        dy: &mut [f64],
        dfdp: Option<&mut [f64]>,
        slot: usize,
    ) -> Mat<f64> {
        let full = self.embed(y);
        let mut df = vec![0.0; full.len()];
        let mut dp = dfdp.as_ref().map(|_| vec![0.0; full.len()]);
        let j = if slot == usize::MAX {
            self.system
                .linearization(p, &full, &mut df, dp.as_deref_mut())
        } else {
            self.system
                .linearization_at_sample(p, &full, &mut df, dp.as_deref_mut(), slot)
        };
        self.extract(&df, dy);
        if let (Some(out), Some(d)) = (dfdp, dp) {
            self.extract(&d, out);
        }
        self.restrict(&j)
    }
    fn model_state_at_sample(&self, p: f64, y: &[f64], slot: usize) -> Option<Vec<f64>> {
        self.system.model_state_at_sample(p, &self.embed(y), slot)
    }
    fn parameter_derivative(&self, p: f64, y: &[f64], f: &[f64], dfdp: &mut [f64]) {
        let full = self.embed(y);
        let mut ff = vec![0.0; full.len()];
        for (c, v) in f.iter().enumerate() {
            ff[self.full_index(c)] = *v;
        }
        let mut d = vec![0.0; full.len()];
        self.system.parameter_derivative(p, &full, &ff, &mut d);
        self.extract(&d, dfdp);
    }
}

/// The modal system with its operators restricted to the reflection-fixed
/// modes (cos families and n = 0): the same field on the subspace at the
/// cost of the cos families alone (the sin rows and variables dropped).
pub fn reflection_fixed_operators(s: &NonlinearModalSystem) -> NonlinearModalSystem {
    let act = O2Action::of_system(s);
    let mut even = vec![false; s.basis_size()];
    act.even().into_iter().for_each(|i| even[i] = true);
    let mut out = s.clone();
    out.piston = s.piston.restricted(&even);
    out.structure = s.structure.as_ref().map(|t| t.restricted(&even));
    out
}
