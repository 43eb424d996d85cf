"""The intercalate.dynamics package: its public names are the integrator's objects, and every
module its docstring lists exists."""

from __future__ import annotations

import importlib
import re

import intercalate.dynamics as pkg
from intercalate.dynamics import integrator


def test_public_names_are_the_integrators():
    assert sorted(pkg.__all__) == ["Dynamics", "DynamicsError", "DynamicsSettings", "T1Event"]
    for n in pkg.__all__:
        assert getattr(pkg, n) is getattr(integrator, n)
        assert getattr(pkg, n).__module__ == "intercalate.dynamics.integrator"
    assert issubclass(pkg.DynamicsError, Exception)


def test_star_import_gives_exactly_the_public_names():
    ns: dict = {}
    exec("from intercalate.dynamics import *", ns)
    assert sorted(k for k in ns if k != "__builtins__") == sorted(pkg.__all__)


def test_the_modules_the_docstring_names_import():
    named = re.findall(r":mod:`~intercalate\.dynamics\.(\w+)`", pkg.__doc__)
    assert named == ["integrator", "kernels", "store", "observables", "kramers", "caging"]
    for m in named:
        assert importlib.import_module(f"intercalate.dynamics.{m}").__name__.endswith(m)
