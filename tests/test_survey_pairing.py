"""Paired rows of a sweep (`intercalate.survey.pairing`): the edge of the same two cells at
neighbouring points, computed into the store without changing the sweep's own statistics."""

import numpy as np

from intercalate.analysis.rigidity_barriers import paired_neighbours
from intercalate.recipe import relax
from intercalate.survey.pairing import completion_edges, neighbour_points
from intercalate.survey.sweep import Sweep


def test_neighbour_points_follow_p0_order_inside_the_window():
    sw = Sweep({"p0": [3.84, 3.70, 3.90, 3.74]}, n_cells=16, seeds=1, edges_per_tissue=1)
    assert neighbour_points(sw, window=(3.70, 3.84)) == [(1, 3), (3, 0)]
    assert neighbour_points(sw, window=(3.75, 3.80)) == []


def test_completion_computes_the_same_contacts_at_the_neighbour_and_only_once(tmp_path):
    store = str(tmp_path / "s.sqlite")
    # at 3.90 the relaxation changed the topology of these tissues: the same edge ids name
    # other contacts than at 3.70
    sw = Sweep({"p0": [3.70, 3.90]}, n_cells=16, seeds=3, edges_per_tissue=4)
    before = sw.run(store, progress=False, executor="serial")
    window = (3.70, 3.90)
    extra, counts = completion_edges(sw, store, window=window, progress=False)
    assert counts["wanted"] == counts["edges"] + counts["lost"] + counts["unrelaxed"]
    assert counts["edges"] == sum(len(v) for v in extra.values()) > 0
    # every extra edge joins the cells of a study row at the other point
    for p_here, p_there in ((1, 0), (0, 1)):
        for k, spec in enumerate(sw.points[p_here].specs):
            ids = extra.get(spec.key, [])
            t = relax(spec, sw.points[p_here].settings.accuracy).tissue
            cells_there = {tuple(c) for c in before.points[p_there].tissues[k].cells.tolist()}
            for e in ids:
                assert tuple(sorted(int(c) for c in t.edge_cells[e])) in cells_there
    after = sw.with_extra_edges(extra).run(store, progress=False, executor="serial")
    # the sweep's own statistics are unchanged: the extra rows are not its selection
    for p, q in zip(before.points, after.points, strict=True):
        assert p.n_valid == q.n_valid and p.mean_du == q.mean_du
    every = sw.collect(store, every_row=True)
    assert sum(len(t.du) for p in every.points for t in p.tissues) == (
        sum(len(t.du) for p in before.points for t in p.tissues) + counts["edges"]
    )
    # nothing left to pair, and every wanted contact that is still an edge is paired
    again, c2 = completion_edges(sw, store, window=window, progress=False)
    assert again == {} and c2["wanted"] == counts["lost"] + counts["unrelaxed"]
    r = paired_neighbours(before, every, window=window)
    (q,) = r["pairs"]
    n_bad = sum(int(np.sum(~t.valid)) for p in every.points for t in p.tissues)
    assert q["n_matched"] >= q["n_wanted"] - counts["lost"] - n_bad
    assert q["n_matched"] > 0
    # without the pairing rows, fewer contacts are paired
    (q0,) = paired_neighbours(before, before, window=window)["pairs"]
    assert q0["n_wanted"] == q["n_wanted"] and q0["n_matched"] < q["n_matched"]


def test_extra_edges_need_a_selection():
    import pytest

    with pytest.raises(ValueError, match="edge selection"):
        Sweep({"p0": [3.7]}, n_cells=16, seeds=1, extra_edges={"x": [1]})
