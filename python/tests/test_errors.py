"""Bad input raises ValueError with the command line's message: the keyword
arguments become the study file's sections and go through the same validation,
so the message names the same key and value. The command line prefixes the study
file's path ("error: s.toml: shell.nu = 0.7: ..."), the module the call's name
("shellflutter.Shell: shell.nu = 0.7: ..."); the rest must be the same text."""

import re
import subprocess

import pytest

import shellflutter as sf
from conftest import SEED

FLOW = "[flow]\na_inf = 8400.0\n"


def shell_toml(**change):
    keys = dict(SEED, ends=["simply-supported", "simply-supported"], elements="auto")
    keys.update(change)
    lines = []
    for k, v in keys.items():
        if isinstance(v, str):
            lines.append(f'{k} = "{v}"')
        elif isinstance(v, (list, tuple)):
            lines.append(f"{k} = [" + ", ".join(f'"{x}"' for x in v) + "]")
        else:
            lines.append(f"{k} = {v!r}")
    return "[shell]\n" + "\n".join(lines) + "\n"


def cli_message(cli, tmp_path, text):
    """The command line's message for a study text (`plan` exits 2 on bad input),
    without the line and column of a parse error (the module's study text is
    built from the keywords: it leaves them out)."""
    path = tmp_path / "bad.toml"
    path.write_text(text)
    p = subprocess.run([cli, "plan", str(path)], capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    prefix = f"error: {path}: "
    line = p.stderr.strip()
    assert line.startswith(prefix), line
    return re.sub(r" \(line \d+, column \d+\)$", "", line[len(prefix) :])


def module_message(excinfo, call):
    text = str(excinfo.value)
    prefix = f"{call}: "
    assert text.startswith(prefix), text
    return text[len(prefix) :]


SHELL_CASES = [
    (dict(nu=0.7), "shell.nu = 0.7"),
    (dict(h=-0.004), "shell.h = -0.004"),
    (dict(elements="many"), 'shell.elements = "many"'),
    (dict(ends=("clamped", "glued")), 'shell.ends[1] = "glued"'),
    (dict(mesh_tolerance=0.0), "shell.mesh_tolerance = 0"),
]


@pytest.mark.parametrize("change,named", SHELL_CASES)
def test_shell_errors_are_the_cli_messages(cli, tmp_path, change, named):
    with pytest.raises(ValueError) as e:
        sf.Shell(**dict(SEED, **change))
    got = module_message(e, "shellflutter.Shell")
    assert got.startswith(named), got
    text = f'name = "bad"\nanalysis = "modes"\n{shell_toml(**change)}[grid]\nn = [0]\n'
    assert got == cli_message(cli, tmp_path, text)


GRID_CASES = [
    ("modes", dict(n=-1), "[grid]\nn = [-1]\n", "grid.n = -1"),
    ("modes", dict(n=2.5), "[grid]\nn = [2.5]\n", "grid.n = 2.5"),
    ("modes", dict(n=3, pm=float("nan")), "[grid]\nn = [3]\npm = [nan]\n", "grid.pm = NaN"),
    (
        "flutter",
        dict(n=23, mach=0.5),
        f"{FLOW}[grid]\nn = [23]\nmach = [0.5]\n",
        "grid.mach = 0.5",
    ),
    (
        "flutter",
        dict(n=23, mach=3.0, flutter_modes=0.5),
        f"{FLOW}[grid]\nn = [23]\nmach = [3.0]\n[flutter]\nflutter_modes = 0.5\n",
        "flutter.flutter_modes: invalid type: floating point `0.5`",
    ),
]


@pytest.mark.parametrize("analysis,kwargs,sections,named", GRID_CASES)
def test_call_errors_are_the_cli_messages(cli, tmp_path, analysis, kwargs, sections, named):
    shell = sf.Shell(**SEED)
    flow = sf.Flow(a_inf=8400.0)
    with pytest.raises(ValueError) as e:
        if analysis == "modes":
            sf.modes(shell, **kwargs)
        else:
            sf.flutter(shell, flow, **kwargs)
    got = module_message(e, f"shellflutter.{analysis}")
    assert named in got, got
    text = f'name = "bad"\nanalysis = "{analysis}"\n{shell_toml()}{sections}'
    assert got == cli_message(cli, tmp_path, text)


def test_inplane_degree_errors_are_the_cli_messages(cli, tmp_path):
    """The in-plane degree of a nonlinear structure: out of range, and with the
    linear structure (which condenses no in-plane field), as the command line says."""
    shell = sf.Shell(**SEED)
    flow = sf.Flow(a_inf=8400.0)
    for structure, degree, named in [
        ("donnell", 0, "nonlinear.inplane_degree = 0: must lie in 1..=60"),
        ("donnell", 61, "nonlinear.inplane_degree = 61: must lie in 1..=60"),
        ("linear", 32, "nonlinear.inplane_degree = 32: is the in-plane fields'"),
    ]:
        with pytest.raises(ValueError) as e:
            sf.lco_branch(shell, flow, n=23, mach=3.0, structure=structure, inplane_degree=degree)
        got = module_message(e, "shellflutter.lco_branch")
        assert named in got, got
        text = (
            f'name = "bad"\nanalysis = "nonlinear"\n{shell_toml()}{FLOW}'
            f"[grid]\nn = [23]\nmach = [3.0]\n[nonlinear]\nmodel = \"coupled\"\n"
            f'lco = "continuation"\nstructure = "{structure}"\ninplane_degree = {degree}\n'
        )
        assert got == cli_message(cli, tmp_path, text)


def test_flow_errors_name_key_and_value():
    with pytest.raises(ValueError, match=r"^shellflutter\.Flow: flow\.a_inf = -1: "):
        sf.Flow(a_inf=-1)
    with pytest.raises(ValueError, match=r"^shellflutter\.Flow: flow\.piston_order = 2: must be 1 or 3"):
        sf.Flow(a_inf=8400.0, piston_order=2)


def test_wrong_python_types_name_the_key():
    with pytest.raises(ValueError, match=r"^E = \{\}: expected a number"):
        sf.Shell(**dict(SEED, E={}))


def test_run_study_errors_are_the_cli_messages(cli, tmp_path):
    text = f'name = "bad"\nanalysis = "modes"\n{shell_toml(nu=0.7)}[grid]\nn = [0]\n'
    expected = cli_message(cli, tmp_path, text)
    with pytest.raises(ValueError) as e:
        sf.run_study(tmp_path / "bad.toml", out=tmp_path / "bad.jsonl")
    assert str(e.value) == f"{tmp_path / 'bad.toml'}: {expected}"
    assert not (tmp_path / "bad.jsonl").exists()


def test_missing_files_are_os_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot read study file"):
        sf.run_study(tmp_path / "none.toml")
    with pytest.raises(FileNotFoundError, match="none.jsonl"):
        sf.read_results(tmp_path / "none.jsonl")


def test_an_analysis_without_result_raises_analysis_failed(cli, tmp_path):
    # A buckled shell: the same message as the error record of the command line.
    shell = sf.Shell(**SEED)
    with pytest.raises(sf.AnalysisFailed) as e:
        sf.modes(shell, n=3, px=1e6)
    assert isinstance(e.value, RuntimeError)
    study = tmp_path / "buckled.toml"
    study.write_text(f'name = "b"\nanalysis = "modes"\n{shell_toml()}[grid]\nn = [3]\npx = [1e6]\n')
    out = tmp_path / "buckled.jsonl"
    subprocess.run([cli, "run", str(study), "--out", str(out)], capture_output=True, check=False)
    (record,) = sf.read_results(out)
    assert "buckled" in record["error"]
    assert str(e.value) == record["error"]
