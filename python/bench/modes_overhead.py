"""The cost of sf.modes against the same entry point called from Rust.

The Rust baseline is `cargo bench --bench kernel -- modes_entry_point`: the seed
shell at n = 23, pm = 0.5 on 20 and 80 elements and on "auto" (printed as 0),
one core. This script times the same calls through the module, the same way
(fastest and median of 100 samples of one call each, after a warm-up), so the two
tables compare directly (docs/python.md gives the numbers).

    python python/bench/modes_overhead.py [--samples 100]
"""

import argparse
import statistics
import time

import shellflutter as sf

SEED = dict(E=16.0e6, nu=0.35, h=0.004, L=15.4, R=8.0, rho=0.000833)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--samples", type=int, default=100)
    args = parser.parse_args()
    print(f"{'elements':>8} {'fastest':>10} {'median':>10} {'mean':>10}")
    for elements in (20, 80, "auto"):
        shell = sf.Shell(**SEED, elements=elements)
        for _ in range(5):
            sf.modes(shell, n=23, pm=0.5)
        times = []
        for _ in range(args.samples):
            t = time.perf_counter()
            r = sf.modes(shell, n=23, pm=0.5)
            r.freqs_hz  # the array the caller reads
            times.append(time.perf_counter() - t)
        us = [t * 1e6 for t in times]
        print(
            f"{elements!s:>8} {min(us):8.1f}µs {statistics.median(us):8.1f}µs "
            f"{statistics.fmean(us):8.1f}µs"
        )


if __name__ == "__main__":
    main()
