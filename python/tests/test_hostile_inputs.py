"""Inputs a careless caller passes: numpy integers and 0-d arrays wherever a
Python int is accepted, whole numbers too large for any key, and `threads` out
of the command line's range. Each was refused as "expected a whole number",
raised OverflowError, or (threads = 0, 10**6) ran with a thread count the
command line refuses; each must be accepted, or be a ValueError naming the key."""

import numpy as np
import pytest

import shellflutter as sf
from conftest import SEED

FLOW = dict(a_inf=8400.0)


def test_numpy_integers_and_0d_arrays_are_whole_numbers():
    plain = sf.Shell(**SEED, elements=20)
    for elements in (np.int64(20), np.int32(20), np.uint16(20), np.array(20)):
        shell = sf.Shell(**SEED, elements=elements)
        assert shell.elements == plain.elements, elements
        got = sf.modes(shell, n=np.int64(5)).freqs_hz
        assert np.array_equal(got, sf.modes(plain, n=5).freqs_hz)
    flow = sf.Flow(**FLOW)
    a = sf.flutter(plain, flow, n=np.int64(23), mach=3.0, flutter_modes=np.int64(12))
    b = sf.flutter(plain, flow, n=23, mach=3.0, flutter_modes=12)
    assert a.p_inf_crit == b.p_inf_crit
    # A 0-d float array is a float, as before.
    shell = sf.Shell(**dict(SEED, E=np.array(16.0e6)), elements=20)
    assert np.array_equal(sf.modes(shell, n=5).freqs_hz, sf.modes(plain, n=5).freqs_hz)


@pytest.mark.parametrize(
    "call, key",
    [
        (lambda: sf.Shell(**dict(SEED, E=10**400)), "E"),
        (lambda: sf.Shell(**SEED, elements=2**64), "elements"),
        (lambda: sf.modes(sf.Shell(**SEED, elements=20), n=10**30), "n"),
        (
            lambda: sf.flutter(sf.Shell(**SEED, elements=20), sf.Flow(**FLOW), n=2**63, mach=3.0),
            "n",
        ),
        (lambda: sf.modes(sf.Shell(**SEED, elements=20), n=np.uint64(2**64 - 1)), "n"),
    ],
)
def test_huge_whole_numbers_are_a_value_error_naming_the_key(call, key):
    with pytest.raises(ValueError) as e:
        call()
    assert not isinstance(e.value, OverflowError)
    assert f"{key} = " in str(e.value), str(e.value)


@pytest.mark.parametrize("threads", [0, -1, 4097, 10**6, 2**70, 2.0, "2", True])
def test_threads_are_checked_as_the_command_line_checks_them(tmp_path, threads):
    study = tmp_path / "s.toml"
    study.write_text("not read: threads is checked first\n")
    with pytest.raises(ValueError) as e:
        sf.run_study(study, out=tmp_path / "o.jsonl", threads=threads)
    assert not isinstance(e.value, OverflowError)
    assert str(e.value).startswith("threads = "), str(e.value)
    assert "1..=4096" in str(e.value)
    assert not (tmp_path / "o.jsonl").exists()


def test_numpy_threads_are_accepted(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(
        'name = "t"\nanalysis = "modes"\n[shell]\nE = 16.0e6\nnu = 0.35\nh = 0.004\n'
        "L = 15.4\nR = 8.0\nrho = 0.000833\n"
        'ends = ["simply-supported", "simply-supported"]\nelements = 4\n'
        "[grid]\nn = [1, 2]\n"
    )
    s = sf.run_study(study, out=tmp_path / "o.jsonl", threads=np.int64(1))
    assert (s.ok, s.threads) == (2, 1)
