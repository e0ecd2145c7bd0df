"""The module's results equal the command line's records for the same jobs, to the
last digit: both call the same entry points of study::analysis, and a result's
``record`` is serialized by the same code as a line of ``shellflutter run``.
Every field is compared (only ``plan``, the study's hash, differs); floats are
compared exactly (JSON round-trips f64 exactly in both directions)."""

import numpy as np

import shellflutter as sf
from conftest import SEED, SHELL_TOML, comparable, run_cli

FLOW_TOML = "[flow]\na_inf = 8400.0\n"


def test_modes_equal_the_cli(cli, tmp_path):
    text = f"""name = "m"
analysis = "modes"
{SHELL_TOML}ends = ["simply-supported", "clamped"]
elements = "auto"
mesh_tolerance = 1e-3
[grid]
n = [0, 5, 23]
pm = [0.0, 0.5]
"""
    records = run_cli(cli, text, tmp_path)
    assert len(records) == 6
    shell = sf.Shell(**SEED, ends=("simply-supported", "clamped"), mesh_tolerance=1e-3)
    for rec in records:
        r = sf.modes(shell, n=rec["n"], pm=rec["pm"])
        assert comparable(r.record) == comparable(rec)
        assert isinstance(r.freqs_hz, np.ndarray)
        assert r.freqs_hz.tolist() == rec["freqs_hz"]
        assert r.elements_used == rec["elements_used"]
        assert r.mesh_error == rec["mesh_error"]
        assert r.converged == rec["converged"]


def test_flutter_equal_the_cli(cli, tmp_path):
    text = f"""name = "f"
analysis = "flutter"
{SHELL_TOML}ends = ["simply-supported", "simply-supported"]
elements = 20
damping_ratio = 0.002
{FLOW_TOML}
[grid]
n = [15, 23]
pm = [0.0, 0.5]
mach = [3.0]
[flutter]
flutter_modes = 8
"""
    records = run_cli(cli, text, tmp_path)
    assert len(records) == 4
    shell = sf.Shell(**SEED, elements=20, damping_ratio=0.002)
    flow = sf.Flow(a_inf=8400.0)
    for rec in records:
        r = sf.flutter(shell, flow, n=rec["n"], mach=3.0, pm=rec["pm"], flutter_modes=8)
        assert comparable(r.record) == comparable(rec)
        assert r.p_inf_crit == rec["p_inf_crit"] and r.p_inf_crit is not None
        assert r.flutter_freq_hz == rec["flutter_freq_hz"]
        assert r.basis_change == rec["basis_change"]
        assert r.converged == rec["converged"]
        assert r.participating_modes == rec["participating_modes"]


def test_nothing_flutters_is_none(cli, tmp_path):
    # p_inf_max far below the onset: no flutter in range, a note, nulls.
    shell = sf.Shell(**SEED, elements=20)
    r = sf.flutter(shell, sf.Flow(a_inf=8400.0), n=23, mach=3.0, pm=0.5, p_inf_max=1e-3)
    assert r.p_inf_crit is None and r.flutter_freq_hz is None
    assert r.note and r.record["p_inf_crit"] is None


def test_frequency_points_equal_the_cli(cli, tmp_path):
    text = f"""name = "p"
analysis = "nonlinear"
{SHELL_TOML}ends = ["simply-supported", "simply-supported"]
elements = 20
{FLOW_TOML}
[grid]
n = [23]
pm = [0.5]
mach = [3.0]
amplitude = [0.5, 1.5]
"""
    records = run_cli(cli, text, tmp_path)
    assert len(records) == 2
    shell = sf.Shell(**SEED, elements=20)
    flow = sf.Flow(a_inf=8400.0)
    for rec in records:
        r = sf.frequency_point(shell, flow, n=23, mach=3.0, pm=0.5, amplitude=rec["amplitude"])
        assert comparable(r.record) == comparable(rec)
        assert r.omega_ratio == rec["omega_ratio"] and r.p_inf == rec["p_inf"]


def test_limit_cycle_and_branch_equal_the_cli(cli, tmp_path):
    common = f"""analysis = "nonlinear"
{SHELL_TOML}ends = ["simply-supported", "simply-supported"]
elements = 20
{FLOW_TOML}"""
    lco = run_cli(
        cli,
        f"""name = "l"
{common}
[grid]
n = [23]
pm = [0.5]
mach = [3.0]
p_inf = [0.2]
amplitude = [0.05]
[nonlinear]
model = "coupled"
lco = true
axial_modes = 2
structure = "linear"
""",
        tmp_path,
        "l",
    )
    shell = sf.Shell(**SEED, elements=20)
    flow = sf.Flow(a_inf=8400.0)
    r = sf.limit_cycle(
        shell, flow, n=23, mach=3.0, pm=0.5, p_inf=0.2, amplitude=0.05, axial_modes=2,
        structure="linear",
    )
    assert comparable(r.record) == comparable(lco[0])
    assert r.lco_amplitude == lco[0]["lco_amplitude"]

    branch = run_cli(
        cli,
        f"""name = "b"
{common}
[grid]
n = [23]
pm = [0.5]
mach = [3.0]
[nonlinear]
model = "coupled"
lco = "continuation"
axial_modes = 2
continuation_orbits = 5
""",
        tmp_path,
        "b",
    )
    b = sf.lco_branch(shell, flow, n=23, mach=3.0, pm=0.5, axial_modes=2, continuation_orbits=5)
    assert comparable(b.record) == comparable(branch[0])
    orbits = b.orbits
    assert orbits["p_inf"].tolist() == [o["p_inf"] for o in branch[0]["branch"]]
    assert orbits["stable"].dtype == bool and len(orbits["amplitude"]) == 5
    assert b.hopf_p_inf == branch[0]["hopf_p_inf"]


def test_read_results_names_the_nonlinear_critical_n(tmp_path):
    """Hand-made boundary records (pm = 0, n = 20..23): the critical n is n = 21's
    lowest stable p_inf, established (its neighbours answered, inside the grid) as
    ``shellflutter table`` states it (study::boundary)."""
    import json

    def row(n, low):
        wave = lambda w: {"wave": w, "hopf_type": "subcritical", "end": "amplitude-cap",
                          "branch": [{"p_inf": 0.5, "amplitude": 2.9, "lco_freq_hz": 250.0,
                                      "stable": False, "floquet_max": 1.1}]}
        return {"id": f"{n:016x}", "analysis": "nonlinear", "n": n, "pm": 0.0, "px": 0.0,
                "mach": 3.0, "status": "ok", "p_inf": 0.6, "lco": "continuation",
                "branches": [wave("standing"), wave("travelling")],
                "lowest_stable_lco": None if low is None else {
                    "p_inf": low, "p_over_pc": low / 0.6, "wave": "standing",
                    "amplitude": 2.0, "lco_freq_hz": 250.0}}

    path = tmp_path / "b.jsonl"
    path.write_text("".join(json.dumps(row(n, low)) + "\n"
                            for n, low in [(20, 0.50), (21, 0.44), (22, None), (23, 0.47)]))
    records = sf.read_results(path)
    assert {r["nonlinear_critical_n"] for r in records} == {21}
    assert all(r["nonlinear_critical_established"] for r in records)
    (group,) = sf.nonlinear_critical(path)
    assert (group["n"], group["p_inf"], group["established"]) == (21, 0.44, True)
