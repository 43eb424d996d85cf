"""The survey's default task: every T1 barrier of a relaxed tissue, one row per edge.

A tissue spec is turned into a relaxed tissue once per worker process (cached):

1. points by ``spec.method`` (``"rsa"``, ``"poisson"`` or ``"honeycomb"``) seeded by
   ``spec.seed``, periodic Voronoi, mean cell area 1;
2. the model from ``spec.params``: ``kappa`` (default 1), ``p0`` (3.722), and optionally
   ``a0_spread``: preferred areas ``A0_i`` drawn from a normal distribution of mean 1 and
   this standard deviation (seeded by ``spec.seed``, clipped to [0.2, 1.8], rescaled to
   mean 1 so that the box stays at the preferred density);
3. relaxation with passive T1s allowed (a fresh Voronoi tissue is far from a minimum and
   some of its edges close); ``spec.extra["relax_topology"] = "fixed"`` keeps its topology.

Each edge of the relaxed tissue is then run through :class:`~intercalate.transition.T1Path`
with the survey's settings.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..energy import VertexModel
from ..generate import RSA_JAMMING, check_cell_count, honeycomb, honeycomb_shape, voronoi_tissue
from ..minimize import Minimizer
from ..tissue import Tissue
from ..topology import TopologyError
from ..transition import T1Path
from .runner import failed_row
from .store import SurveySettings, TissueSpec

__all__ = [
    "barrier_task",
    "barrier_row",
    "check_settings",
    "check_spec",
    "model_for",
    "relaxed_tissue",
]


def model_for(spec: TissueSpec) -> VertexModel:
    """The vertex model of a spec (see the module docstring)."""
    p = dict(spec.params)
    kappa = float(p.pop("kappa", 1.0))
    p0 = float(p.pop("p0", 3.722))
    spread = float(p.pop("a0_spread", 0.0))
    if p:
        raise ValueError(f"unknown model parameters {sorted(p)} (known: kappa, p0, a0_spread)")
    a0 = 1.0
    if spread < 0:
        raise ValueError(f"a0_spread must be >= 0, got {spread}")
    if spread > 0:
        rng = np.random.default_rng([spec.seed, 7919])
        a0 = np.clip(rng.normal(1.0, spread, spec.n_cells), 0.2, 1.8)
        a0 = a0 / a0.mean()
    return VertexModel(kappa=kappa, p0=p0, a0=a0)


def initial_tissue(spec: TissueSpec) -> Tissue:
    """The unrelaxed tissue of a spec."""
    if spec.method == "honeycomb":
        return honeycomb(*honeycomb_shape(spec.n_cells))
    kw = {}
    if spec.packing_fraction is not None:
        kw["packing_fraction"] = spec.packing_fraction
    return voronoi_tissue(spec.n_cells, seed=spec.seed, method=spec.method, **kw)


@lru_cache(maxsize=8)
def relaxed_tissue(spec: TissueSpec) -> Tissue:
    """Generate and relax the tissue of a spec (cached per process).

    Raises
    ------
    RuntimeError
        If the relaxation does not converge.
    """
    model = model_for(spec)
    topology = spec.extra.get("relax_topology", "passive")
    res = Minimizer(model, topology=topology).relax(initial_tissue(spec))
    if not res.converged:
        raise RuntimeError(f"relaxing tissue {spec.label} failed: {res.reason}")
    return res.tissue


def _path_for(spec: TissueSpec, settings: SurveySettings) -> T1Path:
    model = model_for(spec)
    mini = Minimizer(
        model,
        settings.minimizer,
        ftol=settings.tolerance,
        maxiter=int(settings.max_iterations),
        topology="fixed",
    )
    # Linear warm starts and a looser tolerance on the constrained steps (with the maximum
    # polished to the full tolerance) give the same barriers to ~1e-12 at a third of the
    # cost (benchmarks/bench_presets_survey.py); settings.extra can turn them off.
    return T1Path(
        model,
        K=int(settings.K),
        minimizer=mini,
        passive_t1=settings.passive_t1,
        warm_start=settings.extra.get("warm_start", "linear"),
        path_ftol=settings.extra.get("path_ftol", 1e-5),
    )


def barrier_row(tissue: Tissue, path: T1Path, e: int, trace: bool = True) -> dict:
    """One survey row for edge ``e`` (a failed row with the reason if the T1 is refused)."""
    try:
        r = path.run(tissue, e)
    except TopologyError as exc:
        return failed_row(e, f"refused: {exc}", L=float(tissue.edge_lengths()[e]))
    s = r.summary()
    row = {
        "edge_id": int(e),
        **{
            k: s[k]
            for k in (
                "E1",
                "E2",
                "S1",
                "S2",
                "Z_E1",
                "Z_E2",
                "Z_S1",
                "Z_S2",
                "Q_S",
                "L",
                "barrier",
                "U_A",
                "U_C",
                "converged",
                "iterations",
                "protocol_barrier",
                "protocol_length",
                "c_stable",
                "flagged",
                "floppy",
                "n_collapsed",
                "passive_t1",
                "evaluations",
            )
        },
        "L_peak": s["barrier_length"],
        "status": "ok" if r.converged else "failed",
        "reason": "" if r.converged else r.reason,
        "saddle_step": -1 if r.saddle_step is None else int(r.saddle_step),
        "flip_index": int(r.flip_index),
        "collapsed": [[int(c[0]), int(c[1]), float(length)] for c, length in r.collapsed],
    }
    if trace:
        row["signed_length"] = [float(v) for v in r.lengths]
        row["energy"] = [float(v) for v in r.energies]
    return row


def barrier_task(spec: TissueSpec, edge_ids, settings: SurveySettings):
    """Survey task: yield one row per requested edge of the spec's relaxed tissue."""
    tissue = relaxed_tissue(spec)
    path = _path_for(spec, settings)
    trace = bool(settings.extra.get("trace", True))
    ids = range(tissue.n_edges) if edge_ids is None else edge_ids
    for e in ids:
        e = int(e)
        if not 0 <= e < tissue.n_edges:
            yield failed_row(e, f"edge {e} is not in the tissue (0..{tissue.n_edges - 1})")
            continue
        yield barrier_row(tissue, path, e, trace)


def _enumerate_edges(spec: TissueSpec, settings: SurveySettings):
    return range(relaxed_tissue(spec).n_edges)


def check_spec(spec: TissueSpec, settings: SurveySettings) -> None:
    """Refuse a spec or settings the barrier task cannot run (cheap: nothing is relaxed).

    Raises
    ------
    ValueError
        Unknown or invalid model parameters, a cell count out of range, a honeycomb that
        does not exist, an RSA packing fraction at or above jamming, or a minimiser
        setting the minimiser refuses.
    """
    model_for(spec)  # the model checks its parameters
    if spec.method == "honeycomb":
        honeycomb_shape(spec.n_cells)
    else:
        check_cell_count(spec.n_cells, minimum=2)
        pf = spec.packing_fraction
        if spec.method == "rsa" and pf is not None and not 0 <= pf < RSA_JAMMING:
            raise ValueError(
                f"packing fraction {pf} is out of range: random sequential addition jams at "
                f"{RSA_JAMMING}"
            )


def check_settings(settings: SurveySettings) -> None:
    """Refuse settings the minimiser or the T1 path refuses (an unknown minimiser, say).

    Raises
    ------
    ValueError
        Naming the setting.
    """
    try:
        Minimizer(VertexModel(), settings.minimizer)
    except ValueError as exc:
        raise ValueError(f"setting minimizer: {exc}") from None
    try:
        _path_for(TissueSpec(2), settings)
    except ValueError as exc:
        raise ValueError(f"survey settings: {exc}") from None


barrier_task.enumerate_edges = _enumerate_edges
barrier_task.check_spec = check_spec
barrier_task.check_settings = check_settings
#: The names the task reads from ``settings.extra`` (others are refused as typos).
barrier_task.settings_extra = ("trace", "warm_start", "path_ftol")
# v2: the saddle test recognises C when merges renumbered its vertices (T1Path
# match_by_cells); v1 rows overestimated some barriers whose path had another edge close.
barrier_task.task_name = "barrier/v2"
