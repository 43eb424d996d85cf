"""The predefined sweep studies: the ``p0`` study (64 and 256 cells, the ``p0*`` estimate)
and the robustness of ``c`` (kappa, p0, A0 spread, generation method, passive T1s).

``intercalate sweep --study p0`` / ``--study robustness`` run them.
"""

from __future__ import annotations

from .sweep import Sweep, parse_values

__all__ = ["p0_study", "robustness_study"]


# --------------------------------------------------------------------------------------------
# the studies of issue 9
# --------------------------------------------------------------------------------------------

#: p0 values of the 64-cell sweep: 3.60 .. 3.90 in steps of 0.02, plus 3.79, 3.81, 3.83.
P0_VALUES_64 = sorted(set(parse_values("3.60:3.90:0.02")) | {3.79, 3.81, 3.83})
#: p0 values of the 256-cell sweep (the run in docs/guide/rigidity.md; ``full`` uses
#: :data:`P0_VALUES_64`).
P0_VALUES_256 = [3.70, 3.78, 3.82]


def p0_study(
    full: bool = False,
    *,
    edges_per_tissue: int | None = 6,
    seeds: tuple[int, int] = (20, 4),
    tissue_seeds: int = 20,
) -> dict[str, Sweep]:
    """The ``p0`` sweeps of the rigidity study (``kappa = 1``), by name.

    ``"N64"`` and ``"N256"``: barriers of ``seeds[0]`` tissues of 64 cells on
    :data:`P0_VALUES_64` and of ``seeds[1]`` tissues of 256 cells on :data:`P0_VALUES_256`,
    ``edges_per_tissue`` edges each; ``"N64-tissues"`` and ``"N256-tissues"``: only the
    relaxed tissues (energy, shape index, floppiness; cheap) of ``tissue_seeds`` tissues of
    each size on the 64-cell grid. The defaults are the run reported in
    docs/guide/rigidity.md; edge subsets are prefixes of one permutation, so a larger
    ``edges_per_tissue`` extends a store made with a smaller one. ``full=True``: the issue's
    full size, every edge of 20 tissues at both sizes on the 64-cell grid.
    """
    base = {"kappa": 1.0}
    if full:
        edges_per_tissue, seeds, grid256 = None, (20, 20), P0_VALUES_64
    else:
        grid256 = P0_VALUES_256
    return {
        "N64": Sweep(
            {"p0": P0_VALUES_64},
            n_cells=64,
            seeds=seeds[0],
            params=base,
            edges_per_tissue=edges_per_tissue,
            name="p0-N64",
        ),
        "N256": Sweep(
            {"p0": grid256},
            n_cells=256,
            seeds=seeds[1],
            params=base,
            edges_per_tissue=edges_per_tissue,
            name="p0-N256",
        ),
        "N64-tissues": Sweep(
            {"p0": P0_VALUES_64},
            n_cells=64,
            seeds=tissue_seeds,
            params=base,
            edges_per_tissue=0,
            name="p0-N64-tissues",
        ),
        "N256-tissues": Sweep(
            {"p0": P0_VALUES_64},
            n_cells=256,
            seeds=tissue_seeds,
            params=base,
            edges_per_tissue=0,
            name="p0-N256-tissues",
        ),
    }


def robustness_study(n_tissues: int = 6, edges_per_tissue: int | None = 24) -> dict[str, Sweep]:
    """One sweep per varied quantity around the paper's point (64 cells, kappa 1, p0 3.722).

    ``p0`` is also covered by :func:`p0_study` (more tissues per point); here it is varied
    below the transition with the robustness sampling.
    """
    base = {"kappa": 1.0, "p0": 3.722}
    kw = dict(n_cells=64, seeds=n_tissues, edges_per_tissue=edges_per_tissue)
    return {
        "kappa": Sweep({"kappa": [0.25, 0.5, 1.0, 2.0, 4.0]}, params=base, name="kappa", **kw),
        "p0": Sweep({"p0": [3.55, 3.60, 3.65, 3.70, 3.722, 3.75]}, params=base, name="p0", **kw),
        "a0_spread": Sweep(
            {"a0_spread": [0.0, 0.1, 0.2, 0.3]}, params=base, name="a0_spread", **kw
        ),
        "method": Sweep({"method": ["rsa", "poisson"]}, params=base, name="method", **kw),
        "passive_t1": Sweep({"passive_t1": [False, True]}, params=base, name="passive_t1", **kw),
    }
