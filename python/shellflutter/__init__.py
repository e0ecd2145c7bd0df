"""shellflutter: vibration and supersonic flutter of thin circular cylindrical shells.

Sanders hybrid finite elements, piston theory, nonlinear modal dynamics and the
study engine of the ``shellflutter`` command line, from Python. Keyword names are
the study file's keys; result attributes are the record's fields (``.record``
gives the whole record as ``shellflutter run`` writes it).

    import shellflutter as sf
    shell = sf.Shell(E=16e6, nu=0.35, h=0.004, L=15.4, R=8.0, rho=0.000833)
    flow = sf.Flow(a_inf=8400.0)
    sf.modes(shell, n=23).freqs_hz
    sf.flutter(shell, flow, n=23, mach=3.0, pm=0.5).p_inf_crit

See docs/python.md in the repository.
"""

from __future__ import annotations

import json
import os
import warnings

from ._shellflutter import (
    AnalysisFailed,
    Branch,
    Flow,
    FrequencyPoint,
    Flutter,
    LimitCycle,
    Modes,
    RunSummary,
    Shell,
    __version__,
    _nonlinear_critical,
    _read_records,
    flutter,
    frequency_point,
    lco_branch,
    limit_cycle,
    modes,
    run_study,
)

__all__ = [
    "AnalysisFailed",
    "Branch",
    "Flow",
    "FrequencyPoint",
    "Flutter",
    "LimitCycle",
    "Modes",
    "RunSummary",
    "Shell",
    "__version__",
    "flutter",
    "frequency_point",
    "lco_branch",
    "limit_cycle",
    "modes",
    "nonlinear_critical",
    "read_results",
    "run_study",
]


def read_results(path, as_frame=False):
    """The records of one result file (or a list of files: the shards of a study).

    Each record is a dict of the fields ``shellflutter run`` wrote (the line's
    seal ``check`` left out), one per job. Lines that are no record (a torn last
    line of a killed run, a line changed since written) are skipped with a
    warning, as ``shellflutter table`` skips them. With ``as_frame=True`` the
    records are a pandas DataFrame (ImportError when pandas is not installed).
    """
    paths = [path] if isinstance(path, (str, os.PathLike)) else list(path)
    texts, faults = _read_records([os.fspath(p) for p in paths])
    if faults:
        warnings.warn(
            f"{len(faults)} line(s) are no records and were skipped: " + "; ".join(faults[:5]),
            stacklevel=2,
        )
    records = []
    for text in texts:
        record = json.loads(text)
        record.pop("check", None)
        records.append(record)
    # Boundary records (with companions) get their group's nonlinear critical
    # n, as the table and the plot state it.
    if any("lowest_stable_lco" in r for r in records):
        groups = nonlinear_critical(paths)
        for r in records:
            if "lowest_stable_lco" not in r:
                continue
            c = next(
                (g for g in groups if (g["pm"], g["px"], g["mach"]) == (r["pm"], r["px"], r.get("mach"))),
                None,
            )
            if c is not None:
                r["nonlinear_critical_n"] = c["n"]
                r["nonlinear_critical_established"] = c["established"]
                r["nonlinear_critical_note"] = "; ".join(c["why"])
    if not as_frame:
        return records
    try:
        import pandas
    except ImportError as e:
        raise ImportError(
            "read_results(..., as_frame=True) needs pandas: pip install pandas"
        ) from e
    return pandas.DataFrame.from_records(records)


def nonlinear_critical(path):
    """The nonlinear critical n of each (pm, px, mach) of the boundary records
    (records with companions) in one result file or a list of files: a list of
    dicts ``{pm, px, mach, n, p_inf, p_over_pc, p_c, wave, amplitude,
    lco_freq_hz, established, why}``, ``n`` the row of the lowest stable limit
    cycle (None when no row has one), ``established`` false where a neighbouring
    row is missing, not answered or not converged, or the minimum lies on the
    grid's edge (``why`` says which), as ``shellflutter table`` states it."""
    paths = [path] if isinstance(path, (str, os.PathLike)) else list(path)
    return [json.loads(t) for t in _nonlinear_critical([os.fspath(p) for p in paths])]
