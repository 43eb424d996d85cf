"""Shared fixtures. Rendering tests run off-screen."""

import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def relaxed64():
    """A relaxed 64-cell RSA tissue (kappa 1, p0 3.722), seed 1."""
    from intercalate.energy import VertexModel
    from intercalate.generate import voronoi_tissue
    from intercalate.minimize import Minimizer

    res = Minimizer(VertexModel()).relax(voronoi_tissue(64, seed=1))
    assert res.converged
    return res.tissue


@pytest.fixture(scope="session")
def exported(tmp_path_factory):
    """A short T1 path on the relaxed 64-cell tissue written as .pvd: ``(T1Result, PathFiles)``
    (the render, movie, trace and backend tests draw from it)."""
    from render_conftest_helpers import t1_path

    from intercalate import io

    model, _, res = t1_path()
    d = tmp_path_factory.mktemp("render")
    files = io.write_path(d / "t1.pvd", res, model)
    return res, files
