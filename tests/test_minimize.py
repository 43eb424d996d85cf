import numpy as np
import pytest

from intercalate import topology as topo
from intercalate.energy import VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.minimize import EdgeLength, Minimizer, State
from intercalate.pathsteps import set_length


def max_component(model, tissue):
    return float(np.abs(model.gradient(tissue)).max())


@pytest.mark.parametrize("method", ["lbfgs", "fire", "newton"])
def test_random_tissue_relaxes_to_a_minimum(method):
    m = VertexModel()
    res = Minimizer(m, method, ftol=1e-9).relax(voronoi_tissue(64, seed=1))
    assert res.converged, res.reason
    t = res.tissue
    t.check()
    # an independent evaluation of the force on the compact tissue
    assert max_component(m, t) < 1e-9
    # no edge is left pulled shut at the kink
    assert t.edge_lengths().min() > 1e-6


def test_lbfgs_and_fire_find_the_same_minimum():
    m = VertexModel()
    t = voronoi_tissue(64, seed=1)
    a = Minimizer(m, "lbfgs").relax(t)
    b = Minimizer(m, "fire").relax(t)
    assert a.energy == pytest.approx(b.energy, abs=1e-10)


def test_relax_does_not_modify_input():
    t = voronoi_tissue(16, seed=0)
    x = t.vertices.copy()
    Minimizer(VertexModel()).relax(t)
    assert np.array_equal(t.vertices, x)


def test_passive_t1s_are_counted_and_fixed_topology_keeps_neighbours():
    m = VertexModel()
    t = voronoi_tissue(64, seed=0)
    passive = Minimizer(m, topology="passive").relax(t)
    assert passive.converged
    assert passive.passive_t1 >= 1
    assert topo.adjacency_pairs(passive.state.cells) != topo.adjacency_pairs(t.cells)
    fixed = Minimizer(m, topology="fixed").relax(t)
    assert fixed.converged, fixed.reason
    assert fixed.passive_t1 == 0
    assert fixed.collapsed_edges, "seed 0 has edges that close at fixed topology"
    # every collapsed edge is now a stable multi-fold vertex: no split lowers the energy
    mini = Minimizer(m, topology="fixed")
    st = fixed.state
    deg = topo.vertex_degrees(st.cells, len(st.x))
    for v in np.flatnonzero(deg > 3):
        pairs = topo.adjacency_pairs(t.cells)
        for rate, pair, _ in mini._split_rates(st, int(v)):
            if tuple(sorted(pair)) in pairs:
                assert rate >= -1e-9
    # at fixed topology the neighbour graph only loses the collapsed pairs
    after = topo.adjacency_pairs(st.cells)
    assert after <= topo.adjacency_pairs(t.cells)


def test_split_rate_is_the_first_order_energy_change():
    m = VertexModel()
    fixed = Minimizer(m, topology="fixed").relax(voronoi_tissue(64, seed=0))
    st = fixed.state
    mini = Minimizer(m)
    v = int(np.flatnonzero(topo.vertex_degrees(st.cells, len(st.x)) == 4)[0])
    e0 = mini._eval(st.x, st)[0]
    for rate, pair, u in mini._split_rates(st, v):
        for delta in (1e-6,):
            trial = st.copy()
            mini.split(trial, v, pair, u, delta)
            de = mini._eval(trial.x, trial)[0] - e0
            assert de / delta == pytest.approx(rate, abs=2e-5 + 1e-3 * abs(rate))


def test_edge_length_constraint_is_exact():
    m = VertexModel()
    t = Minimizer(m).relax(voronoi_tissue(32, seed=2)).tissue
    a, b = (int(v) for v in t.edges[5])
    state = State.from_tissue(t)
    for length in (0.3, 1e-3, 1e-8):
        set_length(state, a, b, length)
        res = Minimizer(m, topology="fixed").minimize(state, constraint=EdgeLength(a, b, length))
        assert res.converged, res.reason
        got = np.linalg.norm(state.edge_vector(a, b))
        assert got == pytest.approx(length, rel=1e-9, abs=1e-15)


def test_constrained_minimum_is_stationary_except_along_the_edge():
    m = VertexModel()
    t = Minimizer(m).relax(voronoi_tissue(32, seed=2)).tissue
    a, b = (int(v) for v in t.edges[3])
    state = State.from_tissue(t)
    set_length(state, a, b, 0.2)
    Minimizer(m, topology="fixed", ftol=1e-10).minimize(state, constraint=EdgeLength(a, b, 0.2))
    tt, keep = state.to_tissue()
    g = m.gradient(tt)
    ia, ib = (int(np.flatnonzero(keep == v)[0]) for v in (a, b))
    others = np.delete(np.arange(len(g)), [ia, ib])
    assert np.abs(g[others]).max() < 1e-9
    # at a and b the gradient is a pair of equal and opposite forces along the edge
    d = state.edge_vector(a, b)
    u = d / np.linalg.norm(d)
    assert np.allclose(g[ia] + g[ib], 0, atol=1e-9)
    perp = np.array([-u[1], u[0]])
    assert abs(np.dot(g[ib] - g[ia], perp)) < 1e-8


@pytest.mark.parametrize(
    "kwargs", [dict(kappa=0.01), dict(kappa=100.0), dict(p0=3.95), dict(p0=3.5)]
)
def test_hard_parameters_relax(kwargs):
    m = VertexModel(**kwargs)
    res = Minimizer(m).relax(voronoi_tissue(36, seed=3))
    assert res.converged, res.reason
    assert np.isfinite(res.energy)
    assert max_component(m, res.tissue) < 1e-9
    res.tissue.check()


def test_tiny_box_and_large_tissue_relax():
    m = VertexModel()
    small = Minimizer(m).relax(voronoi_tissue(4, seed=1))
    assert small.converged, small.reason
    small.tissue.check()
    big = Minimizer(m).relax(voronoi_tissue(1000, seed=1))
    assert big.converged, big.reason
    assert max_component(m, big.tissue) < 1e-9


def test_honeycomb_is_already_a_minimum():
    m = VertexModel(p0=3.6)
    res = Minimizer(m).relax(honeycomb(4, 4))
    assert res.converged and res.iterations <= 2
    assert not res.events


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(method="bfgs"), "method"),
        (dict(topology="frozen"), "topology"),
        (dict(ftol=-1.0), "ftol"),
        (dict(kernel="gpu"), "kernel"),
    ],
)
def test_bad_minimizer_settings(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Minimizer(VertexModel(), **kwargs)


def test_bad_constraint():
    with pytest.raises(ValueError, match="finite"):
        EdgeLength(0, 1, np.nan)
    with pytest.raises(ValueError, match="two different"):
        EdgeLength(1, 1, 0.5)


def test_non_convergence_is_reported_not_hidden():
    res = Minimizer(VertexModel(), maxiter=3).relax(voronoi_tissue(64, seed=1))
    assert not res.converged
    assert "iterations" in res.reason
    with pytest.raises(RuntimeError):
        res.raise_if_failed()


def test_two_stage_minimize_ends_at_the_tolerance_and_counts_both_stages():
    from intercalate.minimize import two_stage_minimize
    from intercalate.presets import TWO_STAGE_FORCE

    model = VertexModel(p0=3.7)
    start = voronoi_tissue(64, seed=4)
    st = State.from_tissue(start)
    ref = topo.adjacency_pairs(st.cells)
    mini = Minimizer(model, ftol=1e-10)
    res = two_stage_minimize(mini, st, reference_pairs=ref, certify=True)
    assert res.converged and res.certified and res.max_force < 1e-10
    # an independent evaluation of the final positions
    assert np.abs(mini.evaluate(st.x, st)[1]).max() < 1e-9
    first = Minimizer(model, ftol=TWO_STAGE_FORCE).minimize(
        State.from_tissue(start), reference_pairs=ref
    )
    assert res.iterations > first.iterations and res.evaluations > first.evaluations
    assert mini.method == "lbfgs" and mini.ftol == 1e-10  # the minimiser is not changed
    # a first stage that does not converge is the result, unconverged
    tiny = Minimizer(model, ftol=1e-10, maxiter=3)
    bad = two_stage_minimize(tiny, State.from_tissue(start), reference_pairs=ref)
    assert not bad.converged and "no convergence" in bad.reason


def test_a_stretch_out_of_iterations_escalates_to_the_next_method_from_where_it_stopped():
    model = VertexModel(p0=3.86)  # a flat landscape near the rigidity transition
    start = voronoi_tissue(64, seed=3)
    plain = Minimizer(model, maxiter=60).relax(start)
    assert not plain.converged and "no convergence in 60 iterations" in plain.reason
    assert plain.escalated == []
    esc = Minimizer(model, maxiter=60, escalate=("plbfgs", "newton")).relax(start)
    assert esc.converged and esc.escalated[0] == "plbfgs", esc.reason
    assert max_component(model, esc.tissue) < 1e-9
    # it went on from L-BFGS's 60 iterations: more iterations in all than that stretch
    assert esc.iterations > 60
    # unset, the settings (cache keys) are those of before; set, they say so
    assert "escalate" not in Minimizer(model).settings()
    assert Minimizer(model, escalate="plbfgs").settings()["escalate"] == ["plbfgs"]
    with pytest.raises(ValueError, match="escalate must name methods"):
        Minimizer(model, escalate=("bfgs",))
