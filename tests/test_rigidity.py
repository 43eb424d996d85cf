"""p0* from the shear modulus: fraction rigid, per-tissue transitions, intervals."""

import numpy as np
import pytest

from intercalate.analysis.rigidity import fraction_rigid, rigidity_estimate, tissue_transitions


def _linear_G(p0, stars, slope=0.7):
    return slope * np.clip(np.asarray(stars)[:, None] - p0[None, :], 0, None)


def test_linear_vanishing_is_located_exactly():
    p0 = np.round(np.arange(3.70, 3.9001, 0.01), 4)
    rng = np.random.default_rng(3)
    stars = rng.uniform(3.78, 3.88, 25)
    G = _linear_G(p0, stars)
    assert np.allclose(tissue_transitions(p0, G), stars, atol=1e-12)
    est = rigidity_estimate(p0, G, n_boot=300)
    assert est.p0_median == pytest.approx(np.median(stars), abs=1e-12)
    lo, hi = est.p0_median_ci
    assert lo <= est.p0_median <= hi and hi - lo < 0.05
    # fraction rigid at each grid point: the share of transitions above it
    assert np.allclose(est.fraction, [(stars > p).mean() for p in p0])
    assert est.p0_half_ci[0] <= est.p0_half <= est.p0_half_ci[1]
    assert abs(est.p0_half - np.median(stars)) < 0.01
    assert "tissues" in str(est)


def test_missing_states_are_not_floppy():
    p0 = np.array([3.7, 3.75, 3.8, 3.85, 3.9])
    G = _linear_G(p0, [3.86])
    G[0, 2] = np.nan  # an uncertified state in the middle of the rigid range
    assert tissue_transitions(p0, G)[0] == pytest.approx(3.86)
    assert fraction_rigid(G)[2] == 0.0  # no tissue at that p0 counted at all
    assert np.isnan(tissue_transitions(p0, _linear_G(p0, [4.0]))[0])  # never floppy


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="shape"):
        tissue_transitions([3.7, 3.8], [[0.1, 0.2, 0.3]])
    with pytest.raises(ValueError, match="increase"):
        tissue_transitions([3.8, 3.7], [[0.1, 0.0]])


def test_the_embedded_shear_moduli_give_the_guides_p0_star():
    """gallery/data/shear_modulus_N64.json (the gallery reads it instead of half an hour of
    relaxations) is the run behind docs/guide/elasticity.md: it gives the guide's p0*."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    done = json.loads((root / "gallery" / "data" / "shear_modulus_N64.json").read_text())
    rows = [done[k] for k in sorted(done, key=int)]
    grid = np.array([r["p0"] for r in rows[0]])
    assert all([r["p0"] for r in rs] == grid.tolist() for rs in rows)
    G = np.array([[r["G"] for r in rs] for rs in rows])
    cert = np.array([[r["certified"] for r in rs] for rs in rows])
    est = rigidity_estimate(grid, np.where(cert, G, np.nan))
    guide = (root / "docs" / "guide" / "elasticity.md").read_text()
    lo, hi = est.p0_half_ci
    assert f"`p0*` (half rigid) = **{est.p0_half:.3f} [{lo:.3f}, {hi:.3f}]**" in guide
    assert f"**Only {len(rows)} tissues at N = 64 were" in guide.replace("\n", " ")
