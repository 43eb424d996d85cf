"""``intercalate render`` (:mod:`intercalate.cli.render`), and ``python -m intercalate.render
--check`` (the Makefile's check)."""

from __future__ import annotations

import subprocess
import sys

import pytest
from render_conftest_helpers import read_png, t1_path

from intercalate import io
from intercalate.cli.render import main as render_main


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    model, _, res = t1_path()
    d = tmp_path_factory.mktemp("render")
    files = io.write_path(d / "t1.pvd", res, model)
    return res, files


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
