"""The intercalate.io package as a whole: nothing below it imports the renderer, and the physics
imports neither. The formats have their own files: test_io_core.py (meshio mesh <-> tissue),
test_io_vtu.py, test_io_pvd.py (paths), test_io_csv.py (traces), test_io_evolver.py,
test_io_trajectory.py."""

from __future__ import annotations

import ast
import re
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "intercalate"


# ----------------------------------------------------------------------------- layering
PHYSICS = [
    "tissue.py",
    "energy.py",
    "minimize.py",
    "transition.py",
    "generate.py",
    "topology.py",
    "geometry.py",
]


def _imports(path: Path) -> set:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            out.add("." * node.level + mod)
            for a in node.names:
                out.add("." * node.level + (mod + "." if mod else "") + a.name)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def test_layering():
    for name in PHYSICS:
        imps = _imports(SRC / name)
        assert not any(
            re.search(r"(^|\.)(io|render)(\.|$)", i)
            for i in imps
            if i.startswith(".") or i.startswith("intercalate")
        ), (name, imps)
    for f in (SRC / "io").glob("*.py"):
        assert not any("render" in i for i in _imports(f)), f
