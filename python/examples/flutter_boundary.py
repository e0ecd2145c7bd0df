"""The flutter boundary of the seed shell (Olson & Fung's copper cylinder, Mach 3,
simply supported) over the circumferential wave number n and the internal
pressure pm, from Python.

For every pm, the onset p_inf_crit(n) is computed for n = 14..35 and the boundary
is its lowest value over n (the critical wave number). The calls release the GIL,
so a thread pool runs them on every core. With matplotlib installed the curves
and the boundary are plotted to flutter_boundary.png (or --out).

    python python/examples/flutter_boundary.py [--pm-max 1.0] [--pm-step 0.1]

n <= 13 is left out: there the onset comes from the dense band of modes near the
ring frequency and does not converge in any tractable basis (the study
studies/olson-fung-flutter.toml says why).
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import shellflutter as sf

SHELL = sf.Shell(
    E=16.0e6,  # psi
    nu=0.35,
    h=0.004,  # in
    L=15.4,  # in
    R=8.0,  # in
    rho=0.000833,  # lbf s^2 / in^4
    ends=("simply-supported", "simply-supported"),
    elements="auto",
    mesh_tolerance=1e-4,
)
FLOW = sf.Flow(a_inf=8400.0, gamma=1.4, piston_order=3)  # in/s
MACH = 3.0


def onset(n: int, pm: float) -> float:
    """p_inf_crit (psi) of wave number n at internal pressure pm; NaN if none."""
    r = sf.flutter(SHELL, FLOW, n=n, mach=MACH, pm=pm, flutter_modes=20, p_inf_max=20.0)
    return np.nan if r.p_inf_crit is None else r.p_inf_crit


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pm-max", type=float, default=1.0, help="largest pm (psi)")
    parser.add_argument("--pm-step", type=float, default=0.1, help="pm spacing (psi)")
    parser.add_argument("--out", default="flutter_boundary.png", help="plot file")
    args = parser.parse_args()

    ns = np.arange(14, 36)
    pms = np.round(np.arange(0.0, args.pm_max + 1e-9, args.pm_step), 10)
    start = time.perf_counter()
    with ThreadPoolExecutor(max_workers=os.cpu_count()) as pool:
        grid = np.array(
            list(pool.map(lambda job: onset(*job), [(int(n), float(pm)) for pm in pms for n in ns]))
        ).reshape(len(pms), len(ns))
    seconds = time.perf_counter() - start

    print(f"{grid.size} flutter onsets in {seconds:.1f} s")
    print(f"{'pm (psi)':>9} {'p_inf_crit (psi)':>17} {'n':>3}")
    for pm, row in zip(pms, grid):
        i = int(np.nanargmin(row))
        print(f"{pm:9.2f} {row[i]:17.4f} {ns[i]:3d}")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (pip install matplotlib)")
        return
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for i, (pm, row) in enumerate(zip(pms, grid)):
        color = plt.cm.viridis(i / max(len(pms) - 1, 1))
        left.plot(ns, row, marker=".", color=color, label=f"pm = {pm:g}")
    left.set_xlabel("circumferential wave number n")
    left.set_ylabel("flutter onset p_inf (psi)")
    left.set_title(f"Onset by wave number, M = {MACH:g}")
    left.legend(fontsize="small", ncol=2)
    right.plot(pms, np.nanmin(grid, axis=1), marker="o")
    for pm, row in zip(pms, grid):
        right.annotate(str(ns[int(np.nanargmin(row))]), (pm, np.nanmin(row)),
                       textcoords="offset points", xytext=(0, 6), ha="center", fontsize=8)
    right.set_xlabel("internal pressure pm (psi)")
    right.set_ylabel("critical p_inf (psi)")
    right.set_title("Flutter boundary (labels: critical n)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"plot: {args.out}")


if __name__ == "__main__":
    main()
