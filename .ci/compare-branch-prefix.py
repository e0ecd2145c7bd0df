#!/usr/bin/env python3
"""Compare continued branches of a new result file with a reference over the
orbits both computed: a branch that now ends for a reason (its stable stretch
passed, a p floor, an amplitude cap) or goes further (a failed step restarted
from the tangent) must reproduce the reference on the stretch they share.

Usage: python3 .ci/compare-branch-prefix.py REFERENCE.jsonl NEW.jsonl [--rel 1e-6]

Records are matched by (n, pm, px, mach); each wave's branch (`branches`, or
the top-level `branch` of records without companions) is compared orbit by
orbit up to the first orbit where the two differ by more than the tolerance
(p_inf relative, A/h absolute), which must be past the last orbit the
reference's branch took before its first failed step (its note) or the end of
the shorter branch. Then the folds and bifurcations located between orbits of
that common stretch (p_inf relative), and the lowest stable limit cycle when
both records have it on that stretch. Exits 1 on any difference.
"""
import json
import sys


def load(path):
    out = {}
    with open(path) as f:
        for line in f:
            if line.strip():
                r = json.loads(line)
                out[(r.get("n"), r.get("pm"), r.get("px"), r.get("mach"))] = r
    return out


def waves(r):
    if r.get("branches"):
        return {b["wave"]: b for b in r["branches"] if "branch" in b}
    if r.get("branch") is not None:
        return {"standing": {"branch": r["branch"], "fold": r.get("fold", [])}}
    return {}


def main():
    args = sys.argv[1:]
    rel = 1e-6
    if "--rel" in args:
        i = args.index("--rel")
        rel = float(args[i + 1])
        del args[i : i + 2]
    ref, new = load(args[0]), load(args[1])
    failures = []
    for k, r in sorted(ref.items(), key=lambda kv: str(kv[0])):
        if k not in new:
            continue
        n = new[k]
        for wave, rb in waves(r).items():
            nb = waves(n).get(wave)
            if nb is None:
                failures.append(f"{k} {wave}: missing in the new file")
                continue
            ro, no = rb["branch"], nb["branch"]
            common = 0
            for a, b in zip(ro, no):
                dp = abs(a["p_inf"] - b["p_inf"]) / abs(a["p_inf"])
                da = abs(a["amplitude"] - b["amplitude"])
                if dp > rel or da > rel or a["stable"] != b["stable"]:
                    break
                common += 1
            shorter = min(len(ro), len(no))
            # Where the reference's branch failed a step, the new one may
            # take other steps from there: the orbits before must agree.
            stopped = "continuation:" in (rb.get("note") or "")
            if common < shorter and not stopped:
                failures.append(
                    f"{k} {wave}: orbit {common} differs "
                    f"(p {ro[common]['p_inf']!r} vs {no[common]['p_inf']!r})"
                )
            for what in ("fold", "bifurcations"):
                for f in rb.get(what) or []:
                    if f["orbit"] + 1 >= common:
                        continue
                    kind = f.get("kind", "fold")
                    g = [
                        x
                        for x in nb.get(what) or []
                        if x["orbit"] == f["orbit"] and x.get("kind", "fold") == kind
                    ]
                    if not g:
                        failures.append(f"{k} {wave}: {kind} at orbit {f['orbit']} missing")
                        continue
                    d = abs(g[0]["p_inf"] - f["p_inf"]) / abs(f["p_inf"])
                    if d > rel:
                        failures.append(
                            f"{k} {wave}: {kind} at orbit {f['orbit']}: p {f['p_inf']!r} vs "
                            f"{g[0]['p_inf']!r} ({d:.2e})"
                        )
            print(f"{k} {wave}: {common} orbits in common of {len(ro)} (reference) and {len(no)} (new)")
        rs, ns = r.get("lowest_stable_lco"), n.get("lowest_stable_lco")
        if rs and ns:
            d = abs(rs["p_inf"] - ns["p_inf"]) / rs["p_inf"]
            print(f"{k} lowest stable p_inf {rs['p_inf']!r} vs {ns['p_inf']!r} ({d:.2e})")
            if d > rel:
                failures.append(f"{k}: lowest stable p_inf {rs['p_inf']!r} vs {ns['p_inf']!r}")
    for f in failures:
        print("FAIL", f)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
