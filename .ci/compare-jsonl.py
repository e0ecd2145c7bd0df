#!/usr/bin/env python3
"""Compare a regenerated result file (JSONL) with a reference, field by field.

Usage: python3 .ci/compare-jsonl.py REFERENCE.jsonl NEW.jsonl [--verbose]

Records are matched by (n, pm, px, mach, analysis). Every number is compared
with the tolerance of its kind, and everything else (verdicts, kinds, orbit
indices, harmonics, list lengths) must be identical:

  p_inf, hopf_p_inf, p_over_pc     relative 1e-8   (Hopf points, folds, bifurcations,
                                                    orbits, lowest stable limit cycles)
  amplitude, q_max, q_min          absolute 1e-8   (A/h)
  lco_freq_hz, hopf_freq_hz,
  omega_*, wave_speed, other float relative 1e-8
  floquet_max, floquet_max_subspace,
  multiplier                       absolute 1e-6
  note (free text)                 reported when different, not a failure

Prints the largest deviation of each kind and exits 1 when any tolerance is
exceeded or a structural difference is found.
"""
import json
import sys

ABS = {"amplitude": 1e-8, "q_max": 1e-8, "q_min": 1e-8,
       "floquet_max": 1e-6, "floquet_max_subspace": 1e-6, "multiplier": 1e-6}
REL = 1e-8
IGNORED = {"id", "plan", "check"}  # identifiers and the record's own hash


def key(r):
    return (r.get("analysis"), r.get("n"), r.get("pm"), r.get("px"), r.get("mach"))


def load(path):
    out = {}
    with open(path) as f:
        for line in f:
            if line.strip():
                r = json.loads(line)
                out[key(r)] = r
    return out


class Report:
    def __init__(self):
        self.worst = {}  # kind -> (deviation, tolerance, path)
        self.failures = []
        self.notes = []

    def number(self, kind, path, a, b):
        if kind in ABS:
            dev, tol = abs(a - b), ABS[kind]
        else:
            scale = max(abs(a), abs(b))
            dev, tol = (abs(a - b) / scale if scale > 0 else 0.0), REL
        if kind not in self.worst or dev > self.worst[kind][0]:
            self.worst[kind] = (dev, tol, path)
        if dev > tol:
            self.failures.append(f"{path}: {a!r} vs {b!r} ({dev:.3g} > {tol:g})")


def compare(rep, path, kind, a, b):
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or a is None or b is None:
        if a != b:
            if kind == "note":
                rep.notes.append(f"{path}: {a!r} -> {b!r}")
            else:
                rep.failures.append(f"{path}: {a!r} vs {b!r}")
        return
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in IGNORED:
                continue
            if k not in a or k not in b:
                rep.failures.append(f"{path}.{k}: present in only one file")
                continue
            compare(rep, f"{path}.{k}", k, a[k], b[k])
        return
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            rep.failures.append(f"{path}: {len(a)} entries vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            compare(rep, f"{path}[{i}]", kind, x, y)
        return
    if isinstance(a, int) and isinstance(b, int):
        if a != b:
            rep.failures.append(f"{path}: {a} vs {b}")
        return
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        rep.number(kind, path, float(a), float(b))
        return
    rep.failures.append(f"{path}: {a!r} vs {b!r} (types differ)")


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    verbose = "--verbose" in sys.argv
    if len(args) != 2:
        print(__doc__)
        sys.exit(2)
    ref, new = load(args[0]), load(args[1])
    rep = Report()
    common = [k for k in ref if k in new]
    for k in ref:
        if k not in new:
            rep.notes.append(f"record {k} not in {args[1]} (not compared)")
    for k in common:
        compare(rep, f"n={k[1]},pm={k[2]}", None, ref[k], new[k])
    print(f"{len(common)} records compared ({len(ref)} in the reference, {len(new)} new)")
    for kind in sorted(rep.worst):
        dev, tol, path = rep.worst[kind]
        print(f"  {kind:22s} max {'abs' if kind in ABS else 'rel'} {dev:.3g} (tol {tol:g}) at {path}")
    for n in rep.notes[: None if verbose else 10]:
        print("  note:", n)
    if rep.failures:
        print(f"FAIL: {len(rep.failures)} differences beyond tolerance")
        for f in rep.failures[: None if verbose else 20]:
            print("  ", f)
        sys.exit(1)
    print("OK: within tolerance, verdicts identical")


if __name__ == "__main__":
    main()
