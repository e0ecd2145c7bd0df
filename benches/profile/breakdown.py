#!/usr/bin/env python3
"""Breakdown of a `perf record --call-graph dwarf` profile of a boundary job.

Usage: perf script -i perf.data -F comm,ip,sym --no-inline > s.txt
       python3 benches/profile/breakdown.py s.txt

Each sample is charged to one phase (the first of PHASES found anywhere in
its stack: which part of the job; a bisection's whole-basis stability is the
bisection's) and one operation (the innermost frame matching OPS: what
arithmetic), so that each table sums to 100 %.
"""
import re
import sys
from collections import Counter

PHASES = [  # (label, pattern), the first label whose pattern is in the stack wins
    ("basis check (the larger basis: its build and orbits)", r"basis_check::"),
    ("set-up (modes, tensors, quadrature, condensation)",
     r"NonlinearModalSystem::new|structure_tensors|PistonForces::new|modal_basis|analysis::nonlinear::prepare"),
    ("TW branch (every wave, its stability and bisections)", r"travelling_branch|WaveProblem"),
    ("bisections of bifurcations (orbits and whole-basis stability)", r"illinois|bracketed_zero"),
    ("fold refinement", r"fold_point"),
    ("SW whole-basis stability", r"standing_wave_stability"),
    ("SW branch orbits (harmonic balance)",
     r"continue_branch|arclength|orbit_at_amplitude|harmonic_balance::solve"),
    ("Hopf point", r"hopf_point"),
]
OPS = [  # the innermost frame matching one of these wins (checked in this order per frame)
    ("piston Jacobian (slope products, G∘D, A^T(G∘D))", r"PistonQuadrature::jacobian|slope_products"),
    ("structure Hessian blocks", r"StructureTensors::add_jacobian|hessian_blocks"),
    ("AFT forces: piston contraction", r"PistonQuadrature::contract|PistonTensors.*contract|add_nonlinear"),
    ("AFT forces: structure forces", r"accelerations_from_piston|subtract_scaled"),
    ("LU", r"lu_in_place|PartialPivLu|partial_piv_lu|solve_in_place|triangular_solve"),
    ("monodromies (interpolated RK4)", r"monodromy_interpolated|variational_rk4|harmonic_balance::monodromy"),
    ("Floquet eigenvalues", r"floquet_multipliers|eigen|hessenberg|schur|deflated"),
    ("HB assembly (Galerkin blocks, residual, bordering)",
     r"galerkin_blocks|harmonic_balance::evaluate|residual_only|bordered_jacobian|parameter_column"),
    ("reduced Jacobian (rest: copies, condensation products)", r"reduced_jacobian|decoupled_block"),
    ("condensed inner solve (rest)", r"QuasiStaticAxisymmetric::solve"),
    ("structure tensors (build)", r"StructureTensors::new|structure_tensors|ModeFields|structure_fields|cubic_integral"),
    ("model build (rest)", r"NonlinearModalSystem::new|PistonForces::new|modal_basis|prepare"),
]
OPS_RE = [(lab, re.compile(p)) for lab, p in OPS]


def frames(lines):
    out = []
    for l in lines:
        m = re.match(r"\s*[0-9a-f]+\s+(.*)", l)
        if m:
            out.append(m.group(1))
    return out  # leaf first


def operation(fr):
    for f in fr:
        for lab, p in OPS_RE:
            if p.search(f):
                if lab == "LU":
                    inner = any(re.search(r"reduced_jacobian|QuasiStaticAxisymmetric::solve|decoupled_block", g)
                                for g in fr)
                    return "LU: J_AA (condensation)" if inner else "LU: harmonic-balance Newton matrix"
                return lab
    if any(re.search(r"gemm_", f) for f in fr[:3]):
        return "gemm kernels, caller lost (no unwind tables)"
    return "other"


def main():
    text = open(sys.argv[1]).read()
    phases, ops, total = Counter(), Counter(), 0
    for block in text.split("\n\n"):
        lines = block.strip().splitlines()
        if not lines:
            continue
        fr = frames(lines[1:])
        if not fr:
            continue
        total += 1
        stack = "\n".join(fr)
        ph = next((lab for lab, p in PHASES if re.search(p, stack)), None)
        if ph is None:
            ph = "gemm kernels, caller lost" if any(re.search(r"gemm_", f) for f in fr[:3]) else "other"
        phases[ph] += 1
        ops[operation(fr)] += 1
    print(f"{total} samples")
    for title, c in (("phase", phases), ("operation", ops)):
        print(f"\n| {title} | share |\n|---|---|")
        for lab, k in c.most_common():
            print(f"| {lab} | {100.0 * k / total:.1f} % |")


if __name__ == "__main__":
    main()
