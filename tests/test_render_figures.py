"""The figures package (``intercalate.render.figures``): it exports the common helpers, and no
figure module goes through ``pyplot`` (no window, no global state). Each figure module has its
own file (test_render_figures_<module>.py)."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np

import intercalate.render.figures as figures
from intercalate.render.figures import common


def test_the_package_exports_the_common_helpers():
    assert sorted(figures.__all__) == ["new_figure", "png_bytes", "save_figure"]
    for name in figures.__all__:
        assert getattr(figures, name) is getattr(common, name)


def test_no_figure_module_imports_pyplot():
    root = Path(figures.__file__).parent
    modules = sorted(root.glob("*.py"))
    assert {"barriers.py", "meanfield.py", "migration.py", "rigidity.py"} <= {
        p.name for p in modules
    }
    offenders = []
    for p in modules:
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""] + [f"{node.module}.{a.name}" for a in node.names]
            else:
                continue
            if any(n == "matplotlib.pyplot" for n in names):
                offenders.append(p.name)
    assert offenders == []


def test_a_figure_leaves_pyplot_state_alone(tmp_path):
    import matplotlib.pyplot as plt

    from intercalate.render.figures.barriers import figure_2b

    before = plt.get_fignums()
    fig = figure_2b(np.random.default_rng(0).exponential(0.1, 300))
    assert plt.get_fignums() == before  # not registered with pyplot
    png = figures.png_bytes(fig, dpi=40)
    assert png.startswith(b"\x89PNG") and len(png) > 1000
    assert figures.save_figure(fig, tmp_path / "f.png", dpi=40).read_bytes() == png
    assert plt.get_fignums() == before
