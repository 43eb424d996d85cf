"""A scene's results read back from the cache, without running anything.

After ``make run`` (the paper scene) the cache holds the survey of the paper's six tissues and
every other stage's result. The gallery scripts, and so the documentation build, read them
from there in a fraction of a second instead of computing them again; when the cache does not
hold them, the caller decides what to compute (:func:`gallery_survey_table` runs the survey
into its own store).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from .planner import plan
from .stages import Result

__all__ = ["cached_results", "gallery_survey_table", "paper_result", "paper_survey_table"]


def cached_results(
    kind: str,
    scene: Any = None,
    cache: Any = None,
    *,
    overrides: Mapping[str, Any] | None = None,
) -> list[Result]:
    """The cached results of every stage of one kind in a scene's plan.

    Parameters
    ----------
    kind : str
        A stage kind (a key of :data:`intercalate.scene.stages.STAGES`), e.g. ``"survey"``.
    scene : Scene, path, built-in name or None
        As :func:`intercalate.scene.planner.plan`; ``None`` is the paper scene.
    cache : Cache, path or None
        ``None``: the default cache folder.
    overrides : mapping, optional
        As :func:`intercalate.scene.reading.load_scene`.

    Returns
    -------
    list of Result
        In the plan's order; stages the cache does not hold (or holds damaged) are left out,
        so the list is empty when nothing was computed yet. Nothing is ever computed here.

    Examples
    --------
    >>> from intercalate.scene import NullCache
    >>> cached_results("survey", "paper", NullCache())
    []
    """
    p = plan(scene, cache, overrides=overrides)
    found = []
    for st in p.stages.values():
        if st.kind != kind:
            continue
        entry = p.cache.load(st.key)
        if entry is not None:
            found.append(entry.value)
    return found


def paper_result(kind: str, cache: Any = None, *, say: bool = True) -> Result | None:
    """The paper scene's cached result of the first stage of one kind, or ``None``.

    What a gallery script reads after ``make run`` instead of computing it again (the
    ``caging_time`` of Fig. 4(b), the ``walks`` of Fig. 4(c,d), the ``tau_contour`` of Fig. S3,
    the ``aboav_weaire`` of Fig. S1, the ``path`` of the T1 movie).

    Parameters
    ----------
    kind : str
        A stage kind of the paper scene (a key of :data:`intercalate.scene.stages.STAGES`).
    cache : Cache, path or None
        ``None``: the default cache folder.
    say : bool
        Print where the result comes from (the cache, or not there: the caller computes it).

    Returns
    -------
    Result or None

    Examples
    --------
    >>> from intercalate.scene import NullCache
    >>> paper_result("walks", NullCache(), say=False) is None
    True
    """
    found = cached_results(kind, "paper", cache)
    if say:
        print(
            f"{kind}: read from the scene cache (make run)"
            if found
            else f"{kind}: not in the scene cache (run `make run` first): computed here"
        )
    return found[0] if found else None


def paper_survey_table(n_tissues: int = 6, cache: Any = None) -> dict | None:
    """The barrier table of the paper scene's survey of ``n_tissues`` tissues, if cached.

    Parameters
    ----------
    n_tissues : int
        Seeds ``1 .. n_tissues`` (the paper scene has 6, which ``make run`` computes).
    cache : Cache, path or None
        ``None``: the default cache folder.

    Returns
    -------
    dict of str to numpy.ndarray, or None
        One column per survey field (``du``, ``status``, ``q_s`` ...), one row per edge, as
        :func:`intercalate.survey.survey` returns them; ``None`` when the cache does not
        hold the survey.
    """
    seeds = list(range(1, int(n_tissues) + 1))
    overrides = None if seeds == [1, 2, 3, 4, 5, 6] else {"tissue.seeds": seeds}
    results = cached_results("survey", "paper", cache, overrides=overrides)
    return dict(results[0].value["table"]) if results else None


def gallery_survey_table(cfg: Any, environ: Mapping[str, str] | None = None) -> dict:
    """The survey table of a gallery script: from the scene cache, else from its own store.

    The paper scene's cached survey is used unless ``INTERCALATE_STORE`` names a store
    explicitly; otherwise ``cfg.table()`` reads (or computes) the store of
    :class:`intercalate.analysis.paper.GalleryConfig`. The source is printed.

    Parameters
    ----------
    cfg : intercalate.analysis.paper.GalleryConfig
    environ : mapping, optional
        The environment (default ``os.environ``).
    """
    env = os.environ if environ is None else environ
    if not env.get("INTERCALATE_STORE"):
        table = paper_survey_table(cfg.n_tissues)
        if table is not None:
            print(f"survey of {cfg.n_tissues} tissues read from the scene cache (make run)")
            return table
    print(f"survey of {cfg.n_tissues} tissues from {cfg.store} (computed there when missing)")
    return cfg.table()
