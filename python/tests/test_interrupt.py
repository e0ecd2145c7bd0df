"""Ctrl-C interrupts long calls: a child Python process starts one, receives SIGINT
(what Ctrl-C sends) and must raise KeyboardInterrupt promptly (the call waits with
the GIL released and checks for signals every 50 ms). run_study stops the way the
command line does on SIGINT: the jobs in flight finish, the records on file are
whole, the lock is released, and a second run resumes.

The child restores Python's SIGINT handler itself: a process started from a
non-interactive shell's background job inherits SIGINT ignored."""

import json
import signal
import subprocess
import sys
import textwrap
import time

import shellflutter as sf
from conftest import SEED, SHELL_TOML

PRELUDE = textwrap.dedent(
    f"""
    import signal, sys, time
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import shellflutter as sf
    shell = sf.Shell(**{SEED!r}, elements=20)
    flow = sf.Flow(a_inf=8400.0)
    """
)


def start(code):
    return subprocess.Popen(
        [sys.executable, "-c", PRELUDE + textwrap.dedent(code)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for(p, word, timeout=60.0):
    """Reads the child's stdout until a line `word`."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = p.stdout.readline()
        if line.strip() == word:
            return
        if not line and p.poll() is not None:
            raise AssertionError(f"child ended before {word!r}: {p.stderr.read()}")
    raise AssertionError(f"no {word!r} within {timeout} s")


def test_ctrl_c_interrupts_a_long_analysis():
    # 200 orbits of a 3-axial-mode branch: about 30 s on one core, uninterrupted.
    p = start(
        """
        print("start", flush=True)
        t = time.monotonic()
        try:
            sf.lco_branch(shell, flow, n=23, mach=3.0, pm=0.5, axial_modes=3,
                          continuation_orbits=200)
            print("finished", flush=True)
        except KeyboardInterrupt:
            print("interrupted", round(time.monotonic() - t, 3), flush=True)
        """
    )
    try:
        wait_for(p, "start")
        time.sleep(1.0)
        sent = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
        latency = time.monotonic() - sent
    finally:
        p.kill()
    assert out.startswith("interrupted"), (out, err)
    # The child exits once it has seen the signal; 5 s allows a loaded machine
    # (the signal check itself runs every 50 ms).
    assert latency < 5.0, latency


def test_ctrl_c_interrupts_a_loop_of_short_analyses():
    # modes and flutter run on the calling thread: a Ctrl-C during one raises
    # KeyboardInterrupt as it returns, so a loop of them stops at once.
    p = start(
        """
        auto = sf.Shell(**shell.section | {"elements": "auto"})
        print("start", flush=True)
        calls = 0
        try:
            while True:
                sf.flutter(auto, flow, n=23, mach=3.0, pm=0.5, flutter_modes=20)
                calls += 1
        except KeyboardInterrupt:
            print("interrupted", calls, flush=True)
        """
    )
    try:
        wait_for(p, "start")
        time.sleep(1.0)
        sent = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
        latency = time.monotonic() - sent
    finally:
        p.kill()
    assert out.startswith("interrupted"), (out, err)
    assert int(out.split()[1]) >= 1
    assert latency < 5.0, latency


def test_ctrl_c_stops_run_study_and_a_second_run_resumes(tmp_path):
    # 16 branches of 30 orbits, one thread: about a second each.
    study = tmp_path / "b.toml"
    study.write_text(
        f"""name = "b"
analysis = "nonlinear"
{SHELL_TOML}ends = ["simply-supported", "simply-supported"]
elements = 20
[flow]
a_inf = 8400.0
[grid]
n = [{", ".join(str(n) for n in range(16, 32))}]
pm = [0.5]
mach = [3.0]
[nonlinear]
model = "coupled"
lco = "continuation"
axial_modes = 2
continuation_orbits = 30
"""
    )
    out = tmp_path / "b.jsonl"
    p = start(
        f"""
        import pathlib
        out = pathlib.Path({str(out)!r})
        print("start", flush=True)
        try:
            sf.run_study({str(study)!r}, out=out, threads=1)
            print("finished", flush=True)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
        """
    )
    try:
        wait_for(p, "start")
        # Interrupt once the first record is on file.
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if out.exists() and out.read_text().count("\n") >= 1:
                break
            time.sleep(0.05)
        p.send_signal(signal.SIGINT)
        stdout, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert stdout.strip() == "interrupted", (stdout, err)
    lines = out.read_text().splitlines()
    assert 1 <= len(lines) < 16, len(lines)
    for line in lines:
        json.loads(line)  # every line whole
    # The lock is released: a second run takes it (a held lock raises) and
    # resumes where the first stopped.
    summary = sf.run_study(study, out=out, threads=2)
    assert summary.skipped == len(lines)
    assert summary.ok + summary.errors + summary.skipped == summary.planned == 16
    assert len(sf.read_results(out)) == 16


def test_long_calls_release_the_gil():
    # While a branch (about a second and more) runs on another thread, this
    # thread runs Python code: the call waits without holding the GIL.
    import threading

    shell = sf.Shell(**SEED, elements=20)
    flow = sf.Flow(a_inf=8400.0)
    done = []
    t = threading.Thread(
        target=lambda: done.append(
            sf.lco_branch(shell, flow, n=23, mach=3.0, pm=0.5, axial_modes=2, continuation_orbits=40)
        )
    )
    t.start()
    time.sleep(0.05)
    steps = 0
    until = time.monotonic() + 0.2
    while time.monotonic() < until:
        steps += 1
    running = t.is_alive()
    t.join()
    assert running and steps > 1000, (running, steps)
    assert len(done[0].orbits["p_inf"]) == 40
