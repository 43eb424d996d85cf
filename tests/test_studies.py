"""The predefined studies' helpers (``intercalate.survey.studies``)."""

import math

from intercalate.recipe import SurveySettings, TissueSpec
from intercalate.survey.store import SurveyStore
from intercalate.survey.studies import STALE_EIGENVALUE_BOUND, stale_modulus_rows
from intercalate.survey.sweep import tissue_task


def _row(**g):
    return {"edge_id": 0, "U_A": 1.0, "converged": True, "G": 1e-3, "G_certified": True, **g}


def test_stale_modulus_rows_are_exactly_those_the_zero_band_may_change(tmp_path):
    path = tmp_path / "s.sqlite"
    settings = SurveySettings()
    cases = {
        1: _row(G_min_eigenvalue=1e-2, G_solver="dense"),  # far from the band: kept
        2: _row(G_min_eigenvalue=3e-8, G_solver="dense"),  # near the band: stale
        3: _row(G_certified=False, G_min_eigenvalue=-4e-8, G_solver="dense"),  # rejected: stale
        4: _row(G=0.0, G_min_eigenvalue=math.nan, G_solver="floppy"),  # floppy: kept
        5: _row(G_min_eigenvalue=3e-8, G_solver="dense", G_zero_tol=5e-8),  # new rule: kept
        6: _row(G_min_eigenvalue=math.nan, G_solver="sparse"),  # no eigenvalue: stale
        7: _row(G_min_eigenvalue=-0.5 * STALE_EIGENVALUE_BOUND, G_solver="dense"),  # stale
    }
    with SurveyStore(path) as st:
        for seed, row in cases.items():
            spec = TissueSpec(16, seed=seed, params={"p0": 3.86})
            st.register([spec], settings)
            st.put_rows(tissue_task.task_name, spec, settings, [row])
        st.put_rows("barrier/v3", TissueSpec(16, seed=9), settings, [{"edge_id": 3}])
    found = stale_modulus_rows(path)
    assert sorted(r["seed"] for r in found) == [2, 3, 6, 7]
    assert {r["p0"] for r in found} == {3.86}
    assert stale_modulus_rows(path, delete=True) == found
    assert stale_modulus_rows(path) == []
    with SurveyStore(path) as st:  # the others, and other tasks' rows, are untouched
        assert st.count(task=tissue_task.task_name) == 3
        assert st.count(task="barrier/v3") == 1
