"""The intercalate.analysis package: its public names are the defining modules' objects, and
importing it loads no plotting library (the figures live in intercalate.render.figures)."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import intercalate.analysis as pkg

DEFINED_IN = {
    "barriers": [
        "ZERO_TOL",
        "analyze_barriers",
        "as_columns",
        "barrier_density",
        "bootstrap_tail",
        "clean_barriers",
        "compare_tail_models",
        "fit_exponential_tail",
        "fit_power_law_cutoff",
        "prepare_barriers",
        "survey_arrays",
        "tail_goodness_of_fit",
        "threshold_scan",
    ],
    "kmc": ["RegionsKMC"],
    "sgr": ["SGRModel", "sgr_caging_time"],
    "topology": [
        "aboav_weaire",
        "barrier_vs_length",
        "edge_length_statistics",
        "merge_tissues",
        "q_s_from_sides",
        "qs_barrier_histogram",
        "qs_statistics",
    ],
    "trap": [
        "AccuracyWarning",
        "CallableBarriers",
        "EmpiricalBarriers",
        "ExponentialBarriers",
        "NoSteadyStateError",
        "TrapModel",
        "trap_caging_time",
        "trap_caging_time_asymptotic",
        "trap_correlation",
    ],
    "walks": ["CagedWalk", "displacement_moments", "non_gaussian_parameter"],
}


def test_public_names_are_the_defining_modules_objects():
    names = [n for ns in DEFINED_IN.values() for n in ns]
    assert sorted(pkg.__all__) == sorted(names)
    assert len(set(pkg.__all__)) == len(pkg.__all__)
    for mod, ns in DEFINED_IN.items():
        sub = importlib.import_module(f"intercalate.analysis.{mod}")
        for n in ns:
            assert getattr(pkg, n) is getattr(sub, n), (mod, n)
            obj = getattr(sub, n)
            if callable(obj):  # defined in the package (barriers re-exports barrier_sample's)
                assert obj.__module__.startswith("intercalate.analysis."), (n, obj.__module__)
                assert getattr(importlib.import_module(obj.__module__), n) is obj


def test_star_import_gives_exactly_the_public_names():
    ns: dict = {}
    exec("from intercalate.analysis import *", ns)
    assert sorted(k for k in ns if k != "__builtins__") == sorted(pkg.__all__)


def test_no_module_of_the_package_imports_matplotlib_or_the_renderer_when_imported():
    """Module-level imports only: plotting methods import the figures on first use."""
    for f in sorted(Path(pkg.__file__).parent.glob("*.py")):
        for node in ast.parse(f.read_text()).body:
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                mods = [node.module or ""]
            else:
                continue
            for m in mods:
                assert not m.startswith("matplotlib"), (f.name, m)
                assert "render" not in m.split("."), (f.name, m)
