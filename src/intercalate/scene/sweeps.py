"""A scene's ``[sweep]`` compiled to the survey's :class:`~intercalate.survey.sweep.Sweep`.

A scene sweep is one sweep (one runner, one store, the survey's row keys): the
barrier rows of every point, and a tissue row (energy, shape index, shear modulus) of every
tissue, go into one SQLite store, by default ``sweep.sqlite`` in the cache's ``surveys``
folder, or the scene's ``[run] store``. ``intercalate sweep --store STORE`` with the same grid
reads and writes the same rows, and an interrupted scene sweep resumes where it stopped.

How the scene's keys map to the sweep's:

=============================================  =====================================
scene                                          ``Sweep``
=============================================  =====================================
``tissue.cells``, ``seeds``, ``method``,       ``n_cells``, ``seeds``, ``method``,
``packing_fraction``, ``relax``                ``packing_fraction``, ``relax``
the energy effects                             ``params`` (:func:`spec_params`)
``accuracy``, ``local_rtol``, ``passive_t1``   ``settings`` (``survey_settings``)
``transitions.edges``                          ``edges`` (``"all"``: every edge)
``sweep.edges_per_tissue``                     ``edges_per_tissue``
``sweep.parameter``                            the axis (:data:`SWEEP_AXES`)
=============================================  =====================================

A swept key that does not change a barrier or a tissue (``effects.noise.eps0``, say) is no
axis of the sweep: every scene point then reads the same rows.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..recipe import ModelSpec
from ..survey.sweep import Sweep
from ..task import SurveySettings
from .schema import Scene, SceneError
from .stages.base import model_params

__all__ = ["SWEEP_AXES", "point_index", "scene_sweep", "spec_params"]

#: The scene keys that are axes of the compiled sweep, and the axis names.
SWEEP_AXES: dict[tuple, str] = {
    ("tissue", "cells"): "n_cells",
    ("tissue", "packing_fraction"): "packing_fraction",
    ("effects", "area_elasticity", "k"): "area_k",
    ("effects", "area_elasticity", "a0"): "a0",
    ("effects", "perimeter_elasticity", "kappa"): "kappa",
    ("effects", "perimeter_elasticity", "p0"): "p0",
    ("effects", "line_tension", "gamma"): "gamma",
    ("effects", "preferred_area_variation", "spread"): "a0_spread",
    ("effects", "passive_t1", "threshold"): "threshold",
}

_DEFAULTS = ModelSpec()


def spec_params(effects: Mapping) -> dict:
    """The ``TissueSpec.params`` of a scene's energy effects, spelled as surveys spell them.

    :func:`intercalate.scene.stages.base.model_params` less what equals the recipe's default
    (:class:`~intercalate.recipe.ModelSpec`), except that the perimeter term is always
    named (``kappa`` and ``p0``): the area term at ``k = 1, a0 = 1`` is left implicit, so a
    scene of area and perimeter elasticity with ``kappa = 1`` names the tissues as
    ``Sweep(..., params={"kappa": 1.0})`` (the rigidity studies) and
    ``intercalate sweep --set kappa=1`` do, and their rows are the same rows.

    Parameters
    ----------
    effects : mapping
        The ``[effects]`` of a checked scene.

    Returns
    -------
    dict
        ``TissueSpec.params``.

    Examples
    --------
    >>> spec_params({"area_elasticity": {"k": 1.0, "a0": 1.0},
    ...              "perimeter_elasticity": {"kappa": 1.0, "p0": 3.8}})
    {'kappa': 1.0, 'p0': 3.8}
    >>> spec_params({"perimeter_elasticity": {"kappa": 2.0, "p0": 3.722}})
    {'area_k': None, 'kappa': 2.0, 'p0': 3.722}
    """
    out = {}
    for k, v in model_params(effects).items():
        if k in ("kappa", "p0") and effects.get("perimeter_elasticity") is not None:
            out[k] = v
        elif v != getattr(_DEFAULTS, k):
            out[k] = v
    return out


def _axis(scene: Scene) -> str | None:
    """The sweep axis of the scene's swept key (None: it changes no row)."""
    return SWEEP_AXES.get(tuple(scene.sweep["parameter"]))


def scene_sweep(scene: Scene) -> Sweep:
    """The :class:`~intercalate.survey.sweep.Sweep` of a scene with a ``[sweep]``.

    Parameters
    ----------
    scene : Scene

    Returns
    -------
    Sweep
        Its points are the scene's sweep values in order (one point, ``base``, when the
        swept key changes no barrier or tissue).

    Raises
    ------
    SceneError
        For a scene without ``[sweep]``, or whose tissues are read from a mesh file.
    """
    from .planner import survey_settings

    if not scene.sweep:
        raise SceneError("the scene has no [sweep]")
    t = scene.tissue
    if t["mesh"]:
        raise SceneError("tissue.mesh: a [sweep] needs generated tissues (cells and seeds)")
    axis = _axis(scene)
    settings: SurveySettings = survey_settings(scene)
    if axis == "threshold" and not settings.passive_t1:  # pragma: no cover - schema refuses
        raise SceneError("sweeping effects.passive_t1.threshold needs the passive_t1 effect")
    edges: Any = scene.transitions["edges"]
    per = scene.sweep.get("edges_per_tissue")
    return Sweep(
        {axis: list(scene.sweep["values"])} if axis else {},
        n_cells=int(t["cells"]),
        seeds=list(scene.seeds),
        method=t["method"],
        packing_fraction=t["packing_fraction"],
        relax=t["relax"],
        params=spec_params(scene.effects),
        settings=settings,
        edges=None if per is not None else edges,
        edges_per_tissue=per,
        name=scene.name,
    )


def point_index(sweep: Sweep, scene: Scene, i: int) -> int:
    """The :class:`~intercalate.survey.sweep.Sweep` point of the scene's ``i``-th sweep value.

    Parameters
    ----------
    sweep : Sweep
        :func:`scene_sweep` of ``scene``.
    scene : Scene
    i : int

    Returns
    -------
    int
    """
    return i if _axis(scene) else 0
