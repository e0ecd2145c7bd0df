//! The axisymmetric family condensed quasi-statically for periodic orbits
//! (against the dynamic family: the difference shown and converged).
//!
//! Limit cycles of a basis with its breathing (n = 0) modes as dynamic
//! coordinates do not converge in their number
//! (`tests/nonlinear_continuation_robust.rs`): piston theory couples the
//! crowded breathing modes into a flutter of their own from about 10 of them,
//! and the lead's quadratic load `w,θ²`, nearly uniform in x, projects on
//! their sine modes with a slow 1/m decay. Condensed, they carry no inertia
//! and no velocity (their frequency, the ring frequency, is 4–12× the
//! flutter frequency): at every state of the other coordinates F,
//!
//! ```text
//! q̈_a(q_F, q_A, q̇_F, q̇_A = 0) = 0   for every axisymmetric a     (Newton, from the last solution)
//! ẏ_F = f_F(q_F, q_A(q_F, q̇_F), q̇_F, 0)
//! ∂ẏ_F/∂y_F = J_FF − J_FA J_AA⁻¹ J_AF                              (implicit function theorem)
//! ```
//!
//! so the family cannot flutter on its own and the step is set by the
//! fastest non-axisymmetric mode. Measured (seed n = 23, pm = 0.5, 20
//! elements, 4 + 4 modes of cos nθ and cos 2nθ, ζ = 0.002): the condensed
//! and the dynamic models agree where the dynamic one is valid (3 modes:
//! A/h 0.0254 at 1.0087 p_c against 0.0273 at 1.01), and from 10 modes on
//! the condensed Hopf point is subcritical and converged (test below).

use super::piston::PistonForces;
use super::structure::StructureTensors;
use super::system::NonlinearModalSystem;
use crate::error::{Error, Result};
use crate::nonlinear::orbits::periodic::PeriodicSystem;
use faer::Mat;
use faer::linalg::solvers::{PartialPivLu, Solve};
use std::f64::consts::PI;
use std::sync::{Mutex, OnceLock};

/// A [`NonlinearModalSystem`] whose axisymmetric coordinates follow the
/// others quasi-statically (module docs); a [`PeriodicSystem`] on the others.
#[derive(Debug)]
pub struct QuasiStaticAxisymmetric<'a> {
    system: &'a NonlinearModalSystem,
    /// The piston operators without the entries of q̇_A (always zero here).
    piston: PistonForces,
    /// Basis indices of the dynamic (F) and the condensed (A) coordinates.
    free: Vec<usize>,
    slaved: Vec<usize>,
    lead: usize,
    dt: f64,
    /// Newton's tolerance on the A rows' accelerations.
    tol: f64,
    last: Mutex<Last>,
    /// The operators without the coordinates of the first decoupled block
    /// asked for ([`PeriodicSystem::decoupled_block_at_sample`]).
    decoupled: OnceLock<Decoupled>,
}

/// The operators an inner solve evaluates: the system's own, or a
/// reduction exact on the states at hand.
#[derive(Clone, Copy)]
struct Operators<'b> {
    piston: &'b PistonForces,
    structure: Option<&'b StructureTensors>,
}

/// The piston and structural operators without the modes `zeroed` (rows
/// and variables): exact on states that vanish there.
#[derive(Debug)]
struct Decoupled {
    zeroed: Vec<usize>,
    piston: PistonForces,
    structure: Option<StructureTensors>,
}

/// What the last solve left for the next one: Newton's start is the last
/// q_A plus its sensitivity times the change of y_F (RK4's stages lie close),
/// and its matrix the last J_AA (a chord iteration: the ring-frequency
/// stiffness dominates J_AA, the state changes it little).
///
/// Beside it, the solution at each sample of the last sampled orbit
/// (`slots`, by sample index): the same sample of the previous Newton
/// iterate lies closer than the neighbouring sample once Newton settles, so
/// the inner solve starts from whichever of the two needs the smaller
/// first-order correction (each carried to first order in y_F and p).
#[derive(Debug, Default)]
struct Last {
    yf: Vec<f64>,
    qa: Vec<f64>,
    /// ∂q_A/∂y_F (na × 2nf) at `yf`.
    sensitivity: Option<Mat<f64>>,
    /// p of the last solve and ∂q_A/∂p there (when known).
    p: f64,
    dqa_dp: Option<Vec<f64>>,
    jaa: Option<PartialPivLu<f64>>,
    slots: Vec<Option<Slot>>,
}

/// A solved sample: y_F, p, q_A, ∂q_A/∂y_F and ∂q_A/∂p.
#[derive(Debug)]
struct Slot {
    yf: Vec<f64>,
    p: f64,
    qa: Vec<f64>,
    sensitivity: Mat<f64>,
    dqa_dp: Vec<f64>,
}

/// q_A predicted from a solved point to first order, and the size of the
/// correction (max norm).
fn predicted(
    qa: &[f64],
    sensitivity: Option<&Mat<f64>>,
    dqa_dp: Option<&[f64]>,
    dy: impl Iterator<Item = f64>,
    dp: f64,
) -> (Vec<f64>, f64) {
    let mut out = qa.to_vec();
    if let Some(s) = sensitivity {
        for (c, d) in dy.enumerate() {
            if d != 0.0 {
                for (k, q) in out.iter_mut().enumerate() {
                    *q += s[(k, c)] * d;
                }
            }
        }
    }
    if let Some(sp) = dqa_dp {
        for (q, s) in out.iter_mut().zip(sp) {
            *q += s * dp;
        }
    }
    let change = out
        .iter()
        .zip(qa)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    (out, change)
}

impl<'a> QuasiStaticAxisymmetric<'a> {
    /// The condensed system; `steps_per_period` RK4 steps per period of the
    /// fastest non-axisymmetric mode. Fails if the lead is axisymmetric or
    /// the basis has no axisymmetric mode.
    pub fn new(system: &'a NonlinearModalSystem, steps_per_period: usize) -> Result<Self> {
        let n = system.basis_size();
        let free: Vec<usize> = (0..n).filter(|&i| system.basis[i].n != 0).collect();
        let slaved: Vec<usize> = (0..n).filter(|&i| system.basis[i].n == 0).collect();
        let lead = free.iter().position(|&i| i == system.lead).ok_or_else(|| {
            Error::Other("quasi-static axisymmetric: the lead is axisymmetric".into())
        })?;
        if slaved.is_empty() {
            return Err(Error::Other(
                "quasi-static axisymmetric: the basis has no axisymmetric mode".into(),
            ));
        }
        let w_max = free
            .iter()
            .map(|&i| system.basis[i].omega2.max(0.0).sqrt())
            .fold(0.0, f64::max);
        let keep: Vec<bool> = (0..2 * n)
            .map(|a| a < n || system.basis[a - n].n != 0)
            .collect();
        let tol = 1e-13
            * slaved
                .iter()
                .map(|&i| system.basis[i].omega2 * system.h)
                .fold(0.0, f64::max);
        Ok(Self {
            system,
            piston: system.piston.without_variables(&keep),
            lead,
            dt: 2.0 * PI / (w_max * steps_per_period as f64),
            tol,
            last: Mutex::new(Last::default()),
            decoupled: OnceLock::new(),
            free,
            slaved,
        })
    }

    /// Basis indices of the dynamic coordinates (the reduced state's order).
    pub fn free(&self) -> &[usize] {
        &self.free
    }

    /// The modal system it condenses.
    pub fn system(&self) -> &NonlinearModalSystem {
        self.system
    }

    /// Basis indices of the condensed coordinates.
    pub fn slaved(&self) -> &[usize] {
        &self.slaved
    }

    /// q̈ of [`NonlinearModalSystem::coupled_rhs`] (nonlinear terms on) of
    /// every mode at a full state with q̇_A = 0 into `acc`, and the piston
    /// contraction c(y) (`Q_piston = −p∞ c`) into `c` (N entries each; c is
    /// left untouched at p∞ = 0, where the force skips it).
    fn accelerations(&self, ops: Operators, p: f64, y: &[f64], acc: &mut [f64], c: &mut [f64]) {
        let m = self.system;
        if p != 0.0 {
            ops.piston.contract(y, true, c);
            acc.copy_from_slice(c);
        }
        NonlinearModalSystem::accelerations_from_piston(
            ops.structure,
            &m.omega2,
            &m.inv_mass,
            &m.damping,
            p,
            true,
            y,
            acc,
        );
    }

    /// J_AA = ∂q̈_A/∂q_A at a full state.
    fn jaa(&self, ops: Operators, p: f64, y: &[f64]) -> Mat<f64> {
        let j =
            self.system
                .acceleration_jacobian_with(ops.piston, ops.structure, p, y, &self.slaved);
        let na = self.slaved.len();
        Mat::from_fn(na, na, |r, c| j[(self.slaved[r], self.slaved[c])])
    }

    /// The full state `(q, q̇)` of the basis for a state `y_F` of the dynamic
    /// coordinates: q_A solved, q̇_A = 0.
    pub fn full_state(&self, p: f64, yf: &[f64]) -> Vec<f64> {
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        self.solve(self.own(), p, yf, &mut last, None).y
    }

    /// The system's own operators.
    fn own(&self) -> Operators<'_> {
        Operators {
            piston: &self.piston,
            structure: self.system.structure.as_ref(),
        }
    }

    fn solve(
        &self,
        ops: Operators,
        p: f64,
        yf: &[f64],
        last: &mut Last,
        slot: Option<usize>,
    ) -> Solved {
        let m = self.system;
        let n = m.basis_size();
        let (nf, na) = (self.free.len(), self.slaved.len());
        let mut y = vec![0.0; 2 * n];
        for (k, &i) in self.free.iter().enumerate() {
            y[i] = yf[k];
            y[n + i] = yf[nf + k];
        }
        let sequential =
            (last.qa.len() == na && last.qa.iter().all(|v| v.is_finite())).then(|| {
                let dp = if last.dqa_dp.is_some() {
                    p - last.p
                } else {
                    0.0
                };
                predicted(
                    &last.qa,
                    last.sensitivity.as_ref(),
                    last.dqa_dp.as_deref(),
                    yf.iter().zip(&last.yf).map(|(a, b)| a - b),
                    dp,
                )
            });
        let same_sample = slot
            .and_then(|k| last.slots.get(k))
            .and_then(|s| s.as_ref())
            .filter(|s| s.qa.len() == na && s.yf.len() == yf.len())
            .map(|s| {
                predicted(
                    &s.qa,
                    Some(&s.sensitivity),
                    Some(&s.dqa_dp),
                    yf.iter().zip(&s.yf).map(|(a, b)| a - b),
                    p - s.p,
                )
            });
        let mut qa = match (sequential, same_sample) {
            (Some((a, ca)), Some((b, cb))) => {
                if cb < ca {
                    b
                } else {
                    a
                }
            }
            (Some((a, _)), None) | (None, Some((a, _))) => a,
            (None, None) => vec![0.0; na],
        };
        let mut res = vec![0.0; na];
        let mut acc = vec![0.0; n];
        let mut c = vec![0.0; n];
        let mut previous = f64::INFINITY;
        let mut settled = false;
        let residual = |acc: &[f64]| {
            self.slaved.iter().fold(0.0f64, |s, &i| {
                if acc[i].is_nan() {
                    f64::NAN
                } else {
                    s.max(acc[i].abs())
                }
            })
        };
        for _ in 0..30 {
            for (k, &i) in self.slaved.iter().enumerate() {
                y[i] = qa[k];
            }
            self.accelerations(ops, p, &y, &mut acc, &mut c);
            for (r, &i) in self.slaved.iter().enumerate() {
                res[r] = acc[i];
            }
            let norm = residual(&acc);
            if !norm.is_finite() {
                break;
            }
            if norm < self.tol {
                settled = true;
                break;
            }
            // A chord step that does not contract well enough gets a fresh J_AA.
            if last.jaa.is_none() || norm > 0.25 * previous {
                last.jaa = Some(self.jaa(ops, p, &y).partial_piv_lu());
            }
            previous = norm;
            let rhs = Mat::from_fn(na, 1, |r, _| -res[r]);
            let d = last.jaa.as_ref().expect("set above").solve(&rhs);
            for (k, q) in qa.iter_mut().enumerate() {
                *q += d[(k, 0)];
            }
        }
        for (k, &i) in self.slaved.iter().enumerate() {
            y[i] = qa[k];
        }
        last.qa = qa;
        last.yf.clear();
        last.yf.extend_from_slice(yf);
        last.p = p;
        last.dqa_dp = None;
        if !settled {
            // The last step moved q_A past the evaluated state.
            self.accelerations(ops, p, &y, &mut acc, &mut c);
            // An inner solve that did not settle (30 chord steps, or a
            // non-finite residual) must not pass for a state of the reduced
            // system: its field is poisoned, so the caller's Newton step fails
            // (a non-finite sample is an error there) and the step is halved,
            // never a result. Round-off stagnation just above tol is benign.
            let norm = residual(&acc);
            if !(norm.is_finite() && norm <= 1e3 * self.tol) {
                acc.fill(f64::NAN);
                last.qa.clear();
            }
        }
        Solved { y, acc, c }
    }

    /// The reduced field and Jacobian (and ∂f/∂p) at y_F, the inner solve
    /// started from sample `slot`'s solution where that is nearer.
    fn linearization_slot(
        &self,
        p: f64,
        yf: &[f64],
        dyf: &mut [f64],
        dfdp: Option<&mut [f64]>,
        slot: Option<usize>,
    ) -> Mat<f64> {
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        let solved = self.solve(self.own(), p, yf, &mut last, slot);
        self.reduced_field(&solved, dyf);
        self.reduced_jacobian(p, &solved, &mut last, dfdp, slot)
    }

    /// [`PeriodicSystem::decoupled_block_at_sample`]: where `block` is the
    /// coordinates C then their velocities and y vanishes on them, q_A is
    /// taken from `model_state` (when it is a state at y) or solved on the
    /// operators without C (exact there), and the block is
    /// `∂q̈_C/∂y_C` of the full operators: its condensation term
    /// `J_CA ∂q_A/∂y_C` vanishes with `J_AC` (the caller's decoupling).
    /// Otherwise the whole reduced Jacobian, restricted.
    fn decoupled_block(
        &self,
        p: f64,
        yf: &[f64],
        block: &[usize],
        slot: usize,
        model_state: Option<&[f64]>,
    ) -> Mat<f64> {
        let nf = self.free.len();
        let half = block.len() / 2;
        let (coords, rates) = block.split_at(half);
        let shaped = block.len() % 2 == 0
            && coords
                .iter()
                .zip(rates)
                .all(|(&c, &v)| c < nf && v == nf + c)
            && block.iter().all(|&i| yf[i] == 0.0);
        let zeroed: Vec<usize> = coords.iter().map(|&c| self.free[c]).collect();
        let ops = self.decoupled.get_or_init(|| {
            let mut active = vec![true; self.system.basis_size()];
            zeroed.iter().for_each(|&i| active[i] = false);
            Decoupled {
                zeroed: zeroed.clone(),
                piston: self.piston.restricted(&active),
                structure: self
                    .system
                    .structure
                    .as_ref()
                    .map(|t| t.restricted(&active)),
            }
        });
        if !shaped || ops.zeroed != zeroed {
            return crate::nonlinear::orbits::periodic::restricted_linearization(
                self, p, yf, block, slot,
            );
        }
        let n = self.system.basis_size();
        let given = model_state.filter(|y| {
            y.len() == 2 * n
                && (0..2 * nf).all(|c| y[self.full_index(c)] == yf[c])
                && self.slaved.iter().all(|&a| y[n + a] == 0.0)
        });
        let solved = match given {
            Some(y) => y.to_vec(),
            None => {
                let reduced = Operators {
                    piston: &ops.piston,
                    structure: ops.structure.as_ref(),
                };
                let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
                self.solve(reduced, p, yf, &mut last, None).y
            }
        };
        let j = self
            .system
            .acceleration_jacobian(&self.piston, p, &solved, &zeroed);
        Mat::from_fn(block.len(), block.len(), |r, c| {
            if r < half {
                return (c == half + r) as u8 as f64;
            }
            let col = if c < half {
                zeroed[c]
            } else {
                n + zeroed[c - half]
            };
            j[(zeroed[r - half], col)]
        })
    }

    /// Index of the full state of reduced state entry `c` (q_F then q̇_F).
    fn full_index(&self, c: usize) -> usize {
        let nf = self.free.len();
        if c < nf {
            self.free[c]
        } else {
            self.system.basis_size() + self.free[c - nf]
        }
    }

    /// `dy_F` at a solved full state.
    fn reduced_field(&self, solved: &Solved, dyf: &mut [f64]) {
        let n = self.system.basis_size();
        let nf = self.free.len();
        for (k, &i) in self.free.iter().enumerate() {
            dyf[k] = solved.y[n + i];
            dyf[nf + k] = solved.acc[i];
        }
    }

    /// The reduced Jacobian at a solved full state; leaves J_AA and ∂q_A/∂y_F
    /// for the next solve. With `dfdp`, also the reduced ∂f/∂p: the explicit
    /// `∂q̈/∂p = −c / m` of every mode, the condensed ones' carried through
    /// their sensitivity, `∂q_A/∂p = −J_AA⁻¹ ∂q̈_A/∂p`.
    fn reduced_jacobian(
        &self,
        p: f64,
        solved: &Solved,
        last: &mut Last,
        dfdp: Option<&mut [f64]>,
        slot: Option<usize>,
    ) -> Mat<f64> {
        let y = &solved.y;
        let n = self.system.basis_size();
        let (nf, na) = (self.free.len(), self.slaved.len());
        // Rows of the accelerations of every coordinate.
        let rows: Vec<usize> = (0..n).collect();
        let j = self.system.acceleration_jacobian(&self.piston, p, y, &rows);
        let jaa = Mat::from_fn(na, na, |r, c| j[(self.slaved[r], self.slaved[c])]);
        let minus_jaf = Mat::from_fn(na, 2 * nf, |r, c| -j[(self.slaved[r], self.full_index(c))]);
        let lu = jaa.partial_piv_lu();
        // ∂q_A/∂y_F = −J_AA⁻¹ J_AF
        let s = lu.solve(&minus_jaf);
        let out = Mat::from_fn(2 * nf, 2 * nf, |r, c| {
            if r < nf {
                // d q_F / dt = q̇_F
                return (c == nf + r) as u8 as f64;
            }
            let row = self.free[r - nf];
            let mut v = j[(row, self.full_index(c))];
            for (k, &a) in self.slaved.iter().enumerate() {
                v += j[(row, a)] * s[(k, c)];
            }
            v
        });
        // ∂q_A/∂p (free where p ≠ 0: the contraction c is the solve's).
        let mut dqa_dp = None;
        if dfdp.is_some() || p != 0.0 {
            let m = self.system;
            let mut c = solved.c.clone();
            if p == 0.0 {
                self.piston.contract(y, true, &mut c);
            }
            let e: Vec<f64> = c.iter().zip(&m.inv_mass).map(|(c, w)| -c * w).collect();
            let sp = lu.solve(Mat::from_fn(na, 1, |r, _| -e[self.slaved[r]]));
            if let Some(d) = dfdp {
                d[..nf].iter_mut().for_each(|v| *v = 0.0);
                for (r, &row) in self.free.iter().enumerate() {
                    let mut v = e[row];
                    for (k, &a) in self.slaved.iter().enumerate() {
                        v += j[(row, a)] * sp[(k, 0)];
                    }
                    d[nf + r] = v;
                }
            }
            dqa_dp = Some((0..na).map(|k| sp[(k, 0)]).collect::<Vec<f64>>());
        }
        if let (Some(k), Some(sp)) = (slot, &dqa_dp) {
            if last.slots.len() <= k {
                last.slots.resize_with(k + 1, || None);
            }
            last.slots[k] = Some(Slot {
                yf: last.yf.clone(),
                p,
                qa: last.qa.clone(),
                sensitivity: s.clone(),
                dqa_dp: sp.clone(),
            });
        }
        last.dqa_dp = dqa_dp;
        last.jaa = Some(lu);
        last.sensitivity = Some(s);
        out
    }
}

/// A full state with its condensed coordinates solved, the accelerations of
/// every mode there and the piston contraction c(y).
struct Solved {
    y: Vec<f64>,
    acc: Vec<f64>,
    c: Vec<f64>,
}

impl PeriodicSystem for QuasiStaticAxisymmetric<'_> {
    fn coordinates(&self) -> usize {
        self.free.len()
    }
    fn lead(&self) -> usize {
        self.lead
    }
    fn length_scale(&self) -> f64 {
        self.system.h
    }
    fn time_step(&self) -> f64 {
        self.dt
    }
    fn vector_field(&self, p: f64, yf: &[f64], dyf: &mut [f64]) {
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        let solved = self.solve(self.own(), p, yf, &mut last, None);
        self.reduced_field(&solved, dyf);
    }
    fn vector_field_jacobian(&self, p: f64, yf: &[f64]) -> Mat<f64> {
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        let solved = self.solve(self.own(), p, yf, &mut last, None);
        self.reduced_jacobian(p, &solved, &mut last, None, None)
    }
    fn vector_field_and_jacobian(&self, p: f64, yf: &[f64], dyf: &mut [f64]) -> Mat<f64> {
        self.linearization(p, yf, dyf, None)
    }
    fn linearization(
        &self,
        p: f64,
        yf: &[f64],
        dyf: &mut [f64],
        dfdp: Option<&mut [f64]>,
    ) -> Mat<f64> {
        self.linearization_slot(p, yf, dyf, dfdp, None)
    }
    fn linearization_at_sample(
        &self,
        p: f64,
        yf: &[f64],
        dyf: &mut [f64],
        dfdp: Option<&mut [f64]>,
        slot: usize,
    ) -> Mat<f64> {
        self.linearization_slot(p, yf, dyf, dfdp, Some(slot))
    }
    fn decoupled_block_at_sample(
        &self,
        p: f64,
        yf: &[f64],
        block: &[usize],
        slot: usize,
        model_state: Option<&[f64]>,
    ) -> Mat<f64> {
        self.decoupled_block(p, yf, block, slot, model_state)
    }
    fn model_state_at_sample(&self, p: f64, yf: &[f64], slot: usize) -> Option<Vec<f64>> {
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        Some(self.solve(self.own(), p, yf, &mut last, Some(slot)).y)
    }
    /// ∂f/∂p of the reduced field, exact (`linearization`).
    fn parameter_derivative(&self, p: f64, yf: &[f64], _f: &[f64], dfdp: &mut [f64]) {
        let mut dy = vec![0.0; yf.len()];
        self.linearization(p, yf, &mut dy, Some(dfdp));
    }
}
