"""``intercalate barrier`` (:mod:`intercalate.cli.barrier`)."""

import csv
import json

import numpy as np

from intercalate.cli import main


def test_barrier_command_writes_trace_and_summary(tmp_path, capsys):
    rc = main(
        [
            "barrier",
            "--cells",
            "16",
            "--seed",
            "3",
            "--accuracy",
            "fast",
            "-K",
            "4",
            "--edge",
            "longest",
            "-o",
            str(tmp_path),
        ]
    )
    assert rc == 0
    rows = list(csv.DictReader(open(tmp_path / "trace.csv")))
    assert len(rows) == 2 * 4 + 1
    lengths = np.array([float(r["signed_length"]) for r in rows])
    assert lengths[0] < 0 < lengths[-1] and lengths[4] == 0
    summary = json.loads((tmp_path / "barrier.json").read_text())
    du = np.array([float(r["delta_energy"]) for r in rows])
    # the saddle barrier is the maximum of the trace up to the saddle step
    assert summary["barrier"] <= du.max() + 1e-12
    assert summary["barrier"] >= du[4] - 1e-12
    assert "barrier (saddle)" in capsys.readouterr().out


def test_bad_edge_is_a_clear_error(tmp_path, capsys):
    rc = main(["barrier", "--cells", "16", "--edge", "9999", "-o", str(tmp_path)])
    assert rc == 2
    assert "not in the tissue" in capsys.readouterr().err
