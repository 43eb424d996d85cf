"""``intercalate render`` (:mod:`intercalate.cli.render`), and ``python -m intercalate.render
--check`` (the Makefile's check)."""

from __future__ import annotations

import subprocess
import sys

from render_conftest_helpers import read_png

from intercalate.cli.render import main as render_main


def test_render_command_line(exported, tmp_path):
    res, files = exported
    assert (
        render_main(
            [
                files.snapshots[0],
                "-o",
                str(tmp_path / "t.png"),
                "--size",
                "120",
                "100",
                "--color-by",
                "neighbour_count",
                "--cmap",
                "coolwarm",
            ]
        )
        == 0
    )
    assert read_png(tmp_path / "t.png").shape == (100, 120, 3)
    assert render_main([files.pvd, "-o", str(tmp_path / "f.png"), "--size", "240", "120"]) == 0
    assert read_png(tmp_path / "f.png").shape == (120, 240, 3)
    assert (
        render_main(
            [
                files.pvd,
                "-o",
                str(tmp_path / "m.gif"),
                "--size",
                "160",
                "80",
                "--fps",
                "12",
                "--layout",
                "below",
                "--no-labels",
            ]
        )
        == 0
    )
    assert render_main([files.csv, "-o", str(tmp_path / "e.svg")]) == 0
    assert (
        render_main([files.snapshots[0], "-o", str(tmp_path / "bad.png"), "--color-by", "nope"])
        == 1
    )
    assert render_main([]) == 1


def test_backend_check_command():
    cp = subprocess.run(
        [sys.executable, "-m", "intercalate.render", "--check"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert cp.returncode == 0, cp.stderr
    assert "OK" in cp.stdout
