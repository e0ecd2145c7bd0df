"""The flutter-boundary example runs and finds the reference study's boundary
(results/reference/olson-fung-flutter.jsonl: 0.5968 psi at n = 24 without
internal pressure), on one pressure to stay quick."""

import subprocess
import sys

from conftest import REPO


def test_flutter_boundary_example(tmp_path):
    p = subprocess.run(
        [
            sys.executable,
            str(REPO / "python" / "examples" / "flutter_boundary.py"),
            "--pm-max", "0.0",
            "--out", str(tmp_path / "boundary.png"),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    rows = [line.split() for line in p.stdout.splitlines() if line.strip().startswith("0.00")]
    assert rows == [["0.00", "0.5968", "24"]], p.stdout
