"""Re-checking stored rows (`intercalate.survey.verify`): a recomputation gives the stored
bits back; a tampered row is found, with its size told apart from rounding."""

import sqlite3

import pytest

from intercalate.survey.sweep import Sweep
from intercalate.survey.verify import verify_rows


@pytest.fixture(scope="module")
def filled(tmp_path_factory):
    store = str(tmp_path_factory.mktemp("verify") / "s.sqlite")
    sw = Sweep({"p0": [3.70]}, n_cells=16, seeds=2, edges_per_tissue=2, name="v")
    sw.run(store, progress=False, executor="serial")
    return sw, store


def _barrier_keys(store):
    with sqlite3.connect(store) as db:
        q = "select tissue_key, edge_id from transitions where task like 'barrier%' order by 1, 2"
        return db.execute(q).fetchall()


def _scale(store, key, factor):
    with sqlite3.connect(store) as db:
        db.execute(
            "update transitions set barrier = barrier * ? where task like 'barrier%' "
            "and tissue_key = ? and edge_id = ?",
            (factor, *key),
        )


def test_recomputed_rows_equal_the_stored_ones_bitwise(filled):
    sw, store = filled
    r = verify_rows(sw, store, 10, progress=False)
    assert r.n_stored == 4 and len(r.rows) == 4
    assert r.count("equal") == 4 and r.n_moved == 0
    assert all(q["stored"] == q["recomputed"] for q in r.rows)
    assert all(q["evaluations"][0] == q["evaluations"][1] for q in r.rows)
    assert "4 equal (same bits and status), 0 within rel. 1e-09, 0 moved" in r.text()
    # the same seed draws the same rows
    a = [(q["seed"], q["edge_id"]) for q in verify_rows(sw, store, 2, progress=False).rows]
    b = [(q["seed"], q["edge_id"]) for q in verify_rows(sw, store, 2, progress=False).rows]
    assert a == b and len(a) == 2


def test_a_tampered_row_moves_and_rounding_is_close(tmp_path, filled):
    import shutil

    sw, store = filled
    mine = str(tmp_path / "t.sqlite")
    shutil.copy(store, mine)
    keys = _barrier_keys(mine)
    assert len(keys) == 4
    big, small = keys[0], keys[-1]
    _scale(mine, big, 1.001)
    _scale(mine, small, 1 + 1e-12)
    seed_of = {s.key: s.seed for s in sw.specs}
    r = verify_rows(sw, mine, 10, progress=False)
    assert r.n_moved == 1 and r.count("close") == 1 and r.count("equal") == 2
    moved = next(q for q in r.rows if q["verdict"] == "moved")
    assert (moved["seed"], moved["edge_id"]) == (seed_of[big[0]], big[1])
    assert moved["rel_change"] == pytest.approx(1e-3 / 1.001, rel=1e-6)
    # with a looser tolerance the 0.1% change is close, not moved
    assert verify_rows(sw, mine, 10, rtol=1e-2, progress=False).n_moved == 0


def test_bad_arguments_are_refused(filled):
    sw, store = filled
    with pytest.raises(ValueError, match="k must be >= 1"):
        verify_rows(sw, store, 0)
    with pytest.raises(ValueError, match="rtol"):
        verify_rows(sw, store, 1, rtol=float("nan"))
