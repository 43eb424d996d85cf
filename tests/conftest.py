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
