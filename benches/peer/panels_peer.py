"""Peer timing: panels 0.14.0, cylshell_clpt_sanders, m = n = 8 Bardell terms,
seed shell (Olson & Fung, lbf-in-s units), shear-diaphragm ends, lowest
frequency of circumferential wave numbers n = 10..30, against the Sanders
closed form (m = 1, lowest of the three roots).

Wave number n is imposed the way a panels user does it (panels has no
"fix the circumferential wave number" option and no periodic closure of a
single Shell): a sector of angle pi/n (arc b = pi R / n) between two
adjacent nodal lines of w, where the exact mode has u = w = 0 and v free
(antisymmetry edges: y1u = y2u = 0, y1w = y2w = 0, y1v = y2v = 1, all
derivative flags free). The sector's modes are the full cylinder's with
wave numbers j*n, j >= 1; for n >= 10 on this shell f(j*n) > f(n), so the
lowest sector eigenvalue is the n mode. Ends x = 0, L: shear diaphragm
v = w = 0, u free (x1u = x2u = 1; panels' default x1u = x2u = 0 is an axially
restrained end, not the closed form's).

The issue-8 peer comparison, kept outside the crate (the project does not
depend on Python). Outside the repository:

    python3 -m venv /tmp/peer && /tmp/peer/bin/pip install panels==0.14.0
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 /tmp/peer/bin/python \
        benches/peer/panels_peer.py --reps 5

and compare with `cargo bench --bench study -- modes_study_21` (the same
21 frequencies and more: ten per n, 160 elements, one thread).

Usage: python panels_peer.py [--symmetric] [--reps 3]
"""
import os
import sys
import time

T_START = time.perf_counter()
import numpy as np  # noqa: E402
from panels.shell import Shell  # noqa: E402
from structsolve import freq  # noqa: E402
T_IMPORTS = time.perf_counter() - T_START

# Seed shell, SPEC section 2 / src/reference/ss_closed_form.rs (lbf, in, s)
E, NU, H, L, R, RHO = 16.0e6, 0.35, 0.004, 15.4, 8.0, 0.000833
G = E / (2.0 * (1.0 + NU))
TERMS = 8
NS = list(range(10, 31))


# ----------------------------------------------------------------------------
# Closed form, written independently of the Rust reference: the Sanders
# strains of the textbook (Leissa NASA SP-288 Sec. 2.1, Sanders 1959),
#   eps_x = u,x          eps_t = (v,t + w)/R       gam = v,x + u,t/R
#   kap_x = -w,xx        kap_t = (v,t - w,tt)/R^2
#   2kap_xt = -2 w,xt/R + (3 v,x/R - u,t/R^2)/2
# are evaluated for the shear-diaphragm fields u = A cos kx cos nt,
# v = B sin kx sin nt, w = C sin kx cos nt at Gauss points over one period
# and integrated numerically (no hand-reduced 3x3 formula), giving
# U = 1/2 q^T K q and T = 1/2 rho h q'^T Mq q' (translational inertia only).
# ----------------------------------------------------------------------------
def closed_form_hz(n, m=1):
    k = m * np.pi / L
    D = E * H / (1 - NU**2)
    Kb = E * H**3 / (12 * (1 - NU**2))
    Cm = D * np.array([[1, NU, 0], [NU, 1, 0], [0, 0, (1 - NU) / 2]])
    Cb = Kb * np.array([[1, NU, 0], [NU, 1, 0], [0, 0, (1 - NU) / 2]])
    gx, wx = np.polynomial.legendre.leggauss(24)
    gt, wt = np.polynomial.legendre.leggauss(24)
    xs = 0.5 * L * (gx + 1)
    wxs = 0.5 * L * wx
    ts = np.pi / n * (gt + 1)  # one full circumferential period 2 pi / n
    wts = np.pi / n * wt
    K = np.zeros((3, 3))
    Mq = np.zeros((3, 3))
    for x, wxi in zip(xs, wxs):
        s, c = np.sin(k * x), np.cos(k * x)
        for t, wti in zip(ts, wts):
            sn, cn = np.sin(n * t), np.cos(n * t)
            # derivatives of (u, v, w) w.r.t. q = (A, B, C), one row per q
            u = np.array([c * cn, 0, 0]); u_x = np.array([-k * s * cn, 0, 0])
            u_t = np.array([-n * c * sn, 0, 0])
            v = np.array([0, s * sn, 0]); v_x = np.array([0, k * c * sn, 0])
            v_t = np.array([0, n * s * cn, 0])
            w = np.array([0, 0, s * cn]); w_t = np.array([0, 0, -n * s * sn])
            w_xx = np.array([0, 0, -k * k * s * cn])
            w_tt = np.array([0, 0, -n * n * s * cn])
            w_xt = np.array([0, 0, -n * k * c * sn])
            Bm = np.array([u_x, (v_t + w) / R, v_x + u_t / R])
            Bb = np.array([-w_xx, (v_t - w_tt) / R**2,
                           -2 * w_xt / R + 0.5 * (3 * v_x / R - u_t / R**2)])
            dA = wxi * wti * R
            K += dA * (Bm.T @ Cm @ Bm + Bb.T @ Cb @ Bb)
            Mq += dA * RHO * H * (np.outer(u, u) + np.outer(v, v) + np.outer(w, w))
    ev = np.linalg.eigvalsh(np.linalg.solve(np.linalg.cholesky(Mq),
                            np.linalg.solve(np.linalg.cholesky(Mq), K).T))
    return np.sqrt(np.sort(ev)) / (2 * np.pi)


def panels_lowest_hz(n, symmetric):
    """Lowest natural frequency (Hz) of wave number n with panels; also the
    wall times of (Shell() constructor, kC, kM, eigen solve)."""
    t0 = time.perf_counter()
    s = Shell(a=L, b=np.pi * R / n, r=R, stack=[0], plyt=H,
              laminaprop=(E, E, NU, G, G, G), rho=RHO, m=TERMS, n=TERMS,
              model='cylshell_clpt_sanders',
              x1u=1, x2u=1,              # shear diaphragm: u free at x = 0, L
              y1u=0, y2u=0, y1w=0, y2w=0,  # nodal lines of w: u = w = 0
              y1v=1, y2v=1)              # v free there
    ts = time.perf_counter()
    kC = s.calc_kC()
    t1 = time.perf_counter()
    kM = s.calc_kM()
    t2 = time.perf_counter()
    if symmetric:
        lambda2, _ = freq(kC, kM, silent=True, symmetric=True)
    else:
        lambda2, _ = freq(kC, kM, silent=True)
    t3 = time.perf_counter()
    f = np.sqrt(-np.real(lambda2[0])) / (2 * np.pi)
    return f, (ts - t0, t1 - ts, t2 - t1, t3 - t2)


def main():
    symmetric = '--symmetric' in sys.argv
    reps = int(sys.argv[sys.argv.index('--reps') + 1]) if '--reps' in sys.argv else 3
    env = {k: os.environ.get(k, '(unset)') for k in
           ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS')}
    print('thread env:', env)
    try:
        from threadpoolctl import threadpool_info
        print('threadpools:', [(d['internal_api'], d['num_threads']) for d in threadpool_info()])
    except ImportError:
        pass
    print('numpy', np.__version__, '| imports (not timed) %.3f s' % T_IMPORTS)
    print('freq(..., symmetric=%s), m = n = %d terms, %d dofs per model'
          % (symmetric, TERMS, 3 * TERMS * TERMS))

    cf = {n: closed_form_hz(n)[0] for n in NS}

    totals, cpus, per_n = [], [], []
    for rep in range(reps):
        c0 = time.process_time()
        t0 = time.perf_counter()
        res = {n: panels_lowest_hz(n, symmetric) for n in NS}
        totals.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        per_n.append(res)
    med = int(np.argsort(totals)[len(totals) // 2])
    res = per_n[med]

    print('\n  n   panels f1 (Hz)   closed form (Hz)   rel.err      '
          'Shell()   kC      kM      freq    (ms, median rep)')
    worst = 0.0
    for n in NS:
        f, (tb, tk, tm, te) = res[n]
        e = (f - cf[n]) / cf[n]
        worst = max(worst, abs(e))
        print(' %2d  %14.6f  %16.6f  %+.3e  %7.2f %7.2f %7.2f %7.2f'
              % (n, f, cf[n], e, 1e3 * tb, 1e3 * tk, 1e3 * tm, 1e3 * te))
    ph = np.array([res[n][1] for n in NS]).sum(axis=0)
    print('\nrepetition totals (s): ' + ', '.join('%.4f' % t for t in totals))
    print('median in-process time, 21 frequencies: %.4f s' % float(np.median(totals)))
    print('process CPU time per repetition (s, all threads): '
          + ', '.join('%.4f' % t for t in cpus))
    print('  of which Shell() %.4f s (mostly its gc.collect()), kC %.4f s, '
          'kM %.4f s, eigen %.4f s (median rep)' % tuple(ph))
    print('load average at end:', os.getloadavg())
    print('worst |relative error| vs closed form: %.3e' % worst)


if __name__ == '__main__':
    main()
