"""``intercalate export`` (:mod:`intercalate.cli.export`)."""

from __future__ import annotations

import subprocess
import sys

from intercalate import io
from intercalate.cli.export import main as export_main
from intercalate.generate import voronoi_tissue


def test_export_command_line(tmp_path):
    assert export_main([str(tmp_path / "t.vtu"), "--cells", "16", "-q"]) == 0
    assert io.read(tmp_path / "t.vtu").n_cells == 16
    assert export_main([str(tmp_path / "p" / "x.pvd"), "--cells", "16", "-K", "2", "-q"]) == 0
    assert len(io.read_path(tmp_path / "p" / "x.pvd")) == 5
    # a tissue from another code, with its box
    t = voronoi_tissue(16, seed=2)
    io.write(tmp_path / "other.obj", t)
    assert (
        export_main(
            [
                str(tmp_path / "again.vtu"),
                "--input",
                str(tmp_path / "other.obj"),
                "--box",
                *map(str, t.box),
                "--no-relax",
                "-q",
            ]
        )
        == 0
    )
    assert io.read(tmp_path / "again.vtu").n_cells == 16
    assert export_main([str(tmp_path / "e.vtu"), "--input", str(tmp_path / "other.obj"), "-q"]) == 1


def test_python_m_entry_point(tmp_path):
    cp = subprocess.run(
        [
            sys.executable,
            "-m",
            "intercalate.cli",
            "export",
            str(tmp_path / "t.vtu"),
            "--cells",
            "9",
            "--no-relax",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert cp.returncode == 0, cp.stderr
    assert "wrote" in cp.stdout
