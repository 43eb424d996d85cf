"""The Examples sections of every module's docstrings run, and print what they say.

Modules are found by walking the package, so a new or moved module is covered without
editing this file. The examples are the ones the API reference shows.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import numpy as np
import pytest

import intercalate

MODULES = sorted(
    m.name
    for m in pkgutil.walk_packages(intercalate.__path__, "intercalate.")
    if not m.name.rsplit(".", 1)[-1].startswith("__")
)
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def module_doctests(name: str) -> list[doctest.DocTest]:
    """The non-empty doctests of one module (its own objects only, not imported ones)."""
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    return [t for t in finder.find(module, name) if t.examples]


def test_walk_finds_the_package():
    # The walk must see the subpackages, or the parametrisation below would be vacuous.
    assert {"intercalate.transition", "intercalate.survey.store", "intercalate.io.vtu"} <= set(
        MODULES
    )
    assert sum(len(module_doctests(m)) for m in MODULES) >= 20


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # examples that write files write them here
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    failures = []
    for test in module_doctests(name):
        test.globs = {**test.globs, "np": np}
        runner.run(test, out=failures.append)
    assert runner.failures == 0, "".join(failures)
