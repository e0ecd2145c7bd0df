"""Shared fixtures: the seed shell (Olson & Fung's copper shell, SPEC §2) and the
engine's command line, to compare the module's results with its records."""

import os
import pathlib
import shutil
import subprocess

import pytest

import shellflutter as sf

REPO = pathlib.Path(__file__).resolve().parents[2]

SEED = dict(E=16.0e6, nu=0.35, h=0.004, L=15.4, R=8.0, rho=0.000833)

SHELL_TOML = """[shell]
E = 16.0e6
nu = 0.35
h = 0.004
L = 15.4
R = 8.0
rho = 0.000833
"""


@pytest.fixture(scope="session")
def cli():
    """The shellflutter binary: $SHELLFLUTTER_BIN, the checkout's release build, or PATH."""
    candidates = [
        os.environ.get("SHELLFLUTTER_BIN"),
        str(REPO / "target" / "release" / "shellflutter"),
        shutil.which("shellflutter"),
    ]
    for c in candidates:
        if c and os.path.exists(c):
            return c
    pytest.skip("no shellflutter binary (cargo build --release, or set SHELLFLUTTER_BIN)")


def run_cli(cli, study_text, tmp_path, name="s"):
    """Runs a study through the command line; its records by (n, pm, px, mach, amplitude)."""
    study = tmp_path / f"{name}.toml"
    study.write_text(study_text)
    out = tmp_path / f"{name}.jsonl"
    subprocess.run(
        [cli, "run", str(study), "--out", str(out), "--threads", "2"],
        check=True,
        capture_output=True,
    )
    return sf.read_results(out)


def comparable(record):
    """A record without what differs between two runs of one job: its plan hash,
    and the nonlinear critical n that `read_results` adds to a boundary record
    from the other rows of its file (a job's own record has none)."""
    r = dict(record)
    r.pop("plan", None)
    r.pop("check", None)
    for key in ("nonlinear_critical_n", "nonlinear_critical_established", "nonlinear_critical_note"):
        r.pop(key, None)
    return r
