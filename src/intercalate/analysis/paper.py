"""The paper's survey, the passive-T1 comparison, and our numbers beside the paper's.

Bi, Lopez, Schwarz & Manning (Soft Matter 2014) measured every T1 barrier of six relaxed
64-cell tissues (``kappa = 1``, ``p0 = 3.722``). This module ties the survey
(:mod:`intercalate.survey`) to the statistics (:mod:`intercalate.analysis.barriers`,
:mod:`intercalate.analysis.topology`):

* :func:`paper_specs`, :func:`survey_table`: the paper's tissues, and their survey table read
  from a store, computed (or completed) first when the store lacks rows. The gallery scripts
  use this through :class:`GalleryConfig` (environment variables ``INTERCALATE_OUT``,
  ``INTERCALATE_TISSUES``, ``INTERCALATE_STORE``, ``INTERCALATE_JOBS``).
* :func:`relaxed_tissues`, :func:`tissue_topology`, :func:`aboav_weaire_of`: the relaxed
  tissues themselves, for the side numbers and cell adjacency of Fig. S1.
* :func:`summarize_paths`, :func:`compare_path_sets`, :func:`paired_difference`: barrier
  statistics of several sets of paths side by side (all paths, clean single-T1 paths, paths
  with passive T1s allowed) and whether they agree.
* :func:`paper_numbers`: every number of the "Paper vs intercalate" table of
  ``docs/guide/statistics.md``. ``python -m intercalate.analysis.paper`` prints it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .barriers import analyze_barriers, bootstrap_tail, prepare_barriers, survey_arrays
from .topology import (
    aboav_weaire,
    barrier_vs_length,
    edge_length_statistics,
    merge_tissues,
    qs_statistics,
)

__all__ = [
    "PAPER",
    "GalleryConfig",
    "PathComparison",
    "PathSetSummary",
    "aboav_weaire_of",
    "compare_path_sets",
    "edge_keys",
    "numbers_markdown",
    "paired_difference",
    "paper_numbers",
    "paper_specs",
    "paper_store",
    "passive_comparison",
    "relaxed_tissues",
    "summarize_paths",
    "survey_table",
    "tissue_topology",
]

#: What the paper reports (Bi et al., Soft Matter 2014, Fig. 2 and Fig. S1).
PAPER = {
    "n_tissues": 6,
    "n_cells": 64,
    "kappa": 1.0,
    "p0": 3.722,
    "c": 1.18,
}


# --------------------------------------------------------------------------------------------
# the survey
# --------------------------------------------------------------------------------------------


def paper_specs(n_tissues: int = 6, n_cells: int = 64, first_seed: int = 1, **params: Any) -> list:
    """The paper's tissues: RSA Voronoi tissues of ``n_cells`` cells, seeds ``first_seed ..``.

    ``params`` (e.g. ``p0=3.8``) go to the spec; without them the task's defaults hold
    (``kappa = 1``, ``p0 = 3.722``), and the specs are those of
    ``intercalate survey --cells 64 --seeds 1-6``, so they share its store rows.
    """
    from intercalate.survey import TissueSpec

    return [
        TissueSpec(int(n_cells), seed=s, params=dict(params))
        for s in range(int(first_seed), int(first_seed) + int(n_tissues))
    ]


def paper_store(
    n_tissues: int = 6, *, passive: bool = False, root: str | os.PathLike = "out/surveys"
) -> Path:
    """The conventional store of a paper survey: ``out/surveys/paper6.sqlite`` and so on."""
    return Path(root) / f"paper{int(n_tissues)}{'_passive' if passive else ''}.sqlite"


def survey_table(
    specs: Sequence,
    store: str | os.PathLike,
    settings: Any = None,
    *,
    executor: int | str | None = "serial",
    progress: bool = True,
) -> Any:
    """The survey table of ``specs`` from ``store``, computing whatever it lacks first.

    When the store file exists and holds a row for every edge of every spec (with these
    settings and the default barrier task), its rows are returned without computing
    anything. Otherwise :func:`intercalate.survey.survey` runs into the store, in this
    process, which computes only the missing rows. Do not point two surveys at one store at
    the same time.

    Parameters
    ----------
    specs : sequence of TissueSpec
    store : path
        The SQLite store (created with its folder when missing).
    settings : SurveySettings, mapping or None
        Default: the default preset.
    executor : int, str or None, default "serial"
        As :func:`intercalate.survey.survey`. The default computes in this process: a
        script without an ``if __name__ == "__main__":`` guard (a gallery script) must not
        start local worker processes, which re-import its ``__main__`` and would start it
        again; a guarded script may pass a number of processes.
    progress : bool

    Returns
    -------
    intercalate.survey.Table
    """
    from intercalate.survey import SurveySettings, SurveyStore, resolve_task, survey

    settings = SurveySettings() if settings is None else settings
    if isinstance(settings, Mapping):
        settings = SurveySettings.from_dict(settings)
    specs = list(specs)
    store = Path(store)
    _, task = resolve_task(None)
    if store.exists():
        with SurveyStore(store) as st:
            missing = st.missing(task, specs, settings)
            if all(m == [] for m in missing.values()):
                return st.table(task=task, tissue_keys=specs, settings_key=settings)
    store.parent.mkdir(parents=True, exist_ok=True)
    return survey(specs, settings=settings, store=store, executor=executor, progress=progress)


@dataclass(frozen=True)
class GalleryConfig:
    """Where a gallery script reads its survey and writes its figures.

    ``INTERCALATE_OUT`` (default ``out/gallery``): the figures' directory
    (``INTERCALATE_GALLERY_OUT``, which the Fig. 4 scripts read, is used when it is unset).
    ``INTERCALATE_TISSUES`` (default 6): number of paper tissues (seeds 1, 2, ...).
    ``INTERCALATE_SURVEYS`` (default ``out/surveys``): the folder of the paper stores.
    ``INTERCALATE_STORE`` (default :func:`paper_store` of that number, in that folder): the
    survey store; it is computed there, in the script's process, when it is missing (the
    gallery reads the scene cache of ``make run`` first:
    :func:`intercalate.scene.lookup.gallery_survey_table`).
    ``INTERCALATE_JOBS`` (default: none, serial): worker processes of that survey, for a
    script with an ``if __name__ == "__main__":`` guard only.
    """

    out: Path
    n_tissues: int
    store: Path
    jobs: int | None = None

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None) -> GalleryConfig:
        """The configuration the environment variables describe (see the class docstring)."""
        env = os.environ if environ is None else environ
        n = int(env.get("INTERCALATE_TISSUES", "6"))
        if n < 1:
            raise ValueError(f"INTERCALATE_TISSUES must be >= 1, got {n}")
        root = env.get("INTERCALATE_SURVEYS") or "out/surveys"
        store = (
            Path(env["INTERCALATE_STORE"])
            if env.get("INTERCALATE_STORE")
            else paper_store(n, root=root)
        )
        jobs = int(env["INTERCALATE_JOBS"]) if env.get("INTERCALATE_JOBS") else None
        out = env.get("INTERCALATE_OUT") or env.get("INTERCALATE_GALLERY_OUT") or "out/gallery"
        return cls(Path(out), n, store, jobs)

    @property
    def specs(self) -> list:
        """The specs of the paper tissues (:func:`paper_specs` of ``n_tissues``)."""
        return paper_specs(self.n_tissues)

    def table(self, settings: Any = None) -> Any:
        """The survey table (computed into ``store``, in this process, if it is missing)."""
        return survey_table(
            self.specs, self.store, settings, executor="serial" if self.jobs is None else self.jobs
        )

    def path(self, name: str) -> Path:
        """``out / name``, with the directory created."""
        self.out.mkdir(parents=True, exist_ok=True)
        return self.out / name


# --------------------------------------------------------------------------------------------
# the relaxed tissues (Fig. S1)
# --------------------------------------------------------------------------------------------


def relaxed_tissues(specs: Sequence) -> list:
    """The relaxed tissue of each spec, as the barrier task builds it (recipe, cached)."""
    from intercalate.recipe import relax

    return [relax(s).tissue for s in specs]


def tissue_topology(tissues: Sequence) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Cell pairs of every edge and side numbers of every cell, tissue by tissue."""
    edges = [np.asarray(t.edge_cells, dtype=np.int64) for t in tissues]
    sides = [np.asarray(t.neighbour_counts(), dtype=np.int64) for t in tissues]
    return edges, sides


def aboav_weaire_of(tissues: Sequence, *, per_tissue: bool = False) -> Any:
    """Aboav-Weaire statistics of the pooled tissues (and, optionally, of each one).

    Returns
    -------
    AboavWeaire, or (AboavWeaire, list of AboavWeaire) with ``per_tissue=True``.
    """
    edges, sides = tissue_topology(tissues)
    pooled = aboav_weaire(*merge_tissues(edges, sides))
    if not per_tissue:
        return pooled
    return pooled, [aboav_weaire(e, s) for e, s in zip(edges, sides, strict=True)]


# --------------------------------------------------------------------------------------------
# sets of paths side by side (passive T1s)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PathSetSummary:
    """Barrier statistics of one set of paths.

    ``mean_ci`` and ``c_ci`` are bootstrap intervals (:func:`.barriers.bootstrap_tail`).
    ``qs``, ``qs_mean``, ``qs_sem``, ``qs_count``: the mean barrier per ``Q_S``.
    ``n_flagged``: paths on which another edge collapsed; ``mean_clean`` and ``mean_flagged``
    are the mean barriers of the unflagged and flagged paths (NaN when there are none).
    """

    name: str
    n: int
    mean: float
    mean_ci: tuple[float, float]
    c: float
    c_ci: tuple[float, float]
    eps0: float
    u_min: float
    qs: np.ndarray
    qs_mean: np.ndarray
    qs_sem: np.ndarray
    qs_count: np.ndarray
    n_flagged: int
    mean_clean: float
    mean_flagged: float

    @property
    def flagged_fraction(self) -> float:
        """Fraction of the paths with the passive-T1 flag set (NaN without paths)."""
        return self.n_flagged / self.n if self.n else math.nan

    def mean_at(self, q: int) -> tuple[float, float, int]:
        """``(mean, sem, count)`` at ``Q_S = q`` (NaN, NaN, 0 when absent)."""
        hit = np.flatnonzero(self.qs == int(q))
        if not hit.size:
            return math.nan, math.nan, 0
        i = int(hit[0])
        return float(self.qs_mean[i]), float(self.qs_sem[i]), int(self.qs_count[i])


def summarize_paths(
    name: str,
    du: Any,
    q_s: Any,
    *,
    mask: Any = None,
    flagged: Any = None,
    n_boot: int = 2000,
    seed: int | None = 1,
) -> PathSetSummary:
    """:class:`PathSetSummary` of the paths where ``mask`` holds (default: finite ``du``)."""
    du = np.asarray(du, dtype=float)
    q_s = np.asarray(q_s, dtype=float)
    m = np.isfinite(du) & np.isfinite(q_s)
    if mask is not None:
        m &= np.asarray(mask, dtype=bool)
    if flagged is None:
        fl = np.zeros(du.shape, bool)
    else:
        fl = np.asarray(flagged, dtype=bool)
    s = prepare_barriers(du, mask=m)
    b = bootstrap_tail(s, n_boot=n_boot, seed=seed)
    st = qs_statistics(q_s, du, mask=m, n_boot=0)
    sel = np.flatnonzero(m)

    def mean_of(idx):
        return float(np.mean(du[idx])) if idx.size else math.nan

    return PathSetSummary(
        name=name,
        n=s.n,
        mean=s.mean,
        mean_ci=b.mean_ci,
        c=b.fit.c,
        c_ci=b.c_ci,
        eps0=b.fit.eps0,
        u_min=b.fit.u_min,
        qs=st.q,
        qs_mean=st.mean,
        qs_sem=st.sem,
        qs_count=st.count,
        n_flagged=int(fl[sel].sum()),
        mean_clean=mean_of(sel[~fl[sel]]),
        mean_flagged=mean_of(sel[fl[sel]]),
    )


@dataclass(frozen=True)
class PathComparison:
    """Several :class:`PathSetSummary` side by side, the first being the reference.

    ``paired`` maps the name of each other set to :func:`paired_difference` against the
    reference, when edge keys were given for both.
    """

    sets: list[PathSetSummary]
    paired: dict = field(default_factory=dict)
    min_count: int = 10
    n_sigma: float = 2.0

    def __getitem__(self, name: str) -> PathSetSummary:
        for s in self.sets:
            if s.name == name:
                return s
        raise KeyError(name)

    def qs_values(self) -> np.ndarray:
        """``Q_S`` values with at least ``min_count`` paths in every set."""
        keep = None
        for s in self.sets:
            q = set(int(x) for x in s.qs[s.qs_count >= self.min_count])
            keep = q if keep is None else keep & q
        return np.array(sorted(keep or ()), dtype=int)

    def agreement(self, name: str, reference: str | None = None) -> dict:
        """Whether set ``name`` agrees with the reference set.

        Returns a dict with ``c_overlap`` (the two 95 % intervals of ``c`` overlap),
        ``mean_overlap`` (the intervals of ``<du>`` overlap), ``qs_worst`` (the largest
        ``|difference| / combined s.e.`` of the mean barrier over the ``Q_S`` in
        :meth:`qs_values`), ``qs_agree`` (that is at most ``n_sigma``) and ``agree`` (all
        three). Treating the two sets as independent is conservative for sets that share
        edges, whose differences are positively correlated.
        """
        ref = self.sets[0] if reference is None else self[reference]
        other = self[name]

        def overlap(a, b):
            return bool(a[0] <= b[1] and b[0] <= a[1])

        worst = 0.0
        for q in self.qs_values():
            m1, e1, _ = ref.mean_at(q)
            m2, e2, _ = other.mean_at(q)
            se = math.hypot(np.nan_to_num(e1), np.nan_to_num(e2))
            z = abs(m1 - m2) / se if se > 0 else (0.0 if m1 == m2 else math.inf)
            worst = max(worst, z)
        out = {
            "c_overlap": overlap(ref.c_ci, other.c_ci),
            "mean_overlap": overlap(ref.mean_ci, other.mean_ci),
            "qs_worst": worst,
            "qs_agree": worst <= self.n_sigma,
        }
        out["agree"] = out["c_overlap"] and out["mean_overlap"] and out["qs_agree"]
        return out

    def to_markdown(self, digits: int = 3) -> str:
        """One column per set: counts, ``<du>``, ``c``, ``eps0``, flagged, mean per ``Q_S``."""
        f = f".{digits}f"
        head = "| | " + " | ".join(s.name for s in self.sets) + " |"
        rows = [head, "|---|" + "---:|" * len(self.sets)]

        def row(label, cells):
            rows.append(f"| {label} | " + " | ".join(cells) + " |")

        row("paths", [str(s.n) for s in self.sets])
        row(
            "<du> [95% CI]",
            [f"{s.mean:{f}} [{s.mean_ci[0]:{f}}, {s.mean_ci[1]:{f}}]" for s in self.sets],
        )
        row("c [95% CI]", [f"{s.c:{f}} [{s.c_ci[0]:{f}}, {s.c_ci[1]:{f}}]" for s in self.sets])
        row("eps0 (tail above u_min)", [f"{s.eps0:{f}} (u_min {s.u_min:{f}})" for s in self.sets])
        row(
            "flagged paths",
            [f"{s.n_flagged} ({100 * s.flagged_fraction:.1f}%)" for s in self.sets],
        )
        row(
            "<du> clean / flagged",
            [
                f"{s.mean_clean:{f}} / "
                + ("—" if math.isnan(s.mean_flagged) else f"{s.mean_flagged:{f}}")
                for s in self.sets
            ],
        )
        qs = sorted(set().union(*[set(int(x) for x in s.qs) for s in self.sets]))
        for q in qs:
            cells = []
            for s in self.sets:
                m, e, n = s.mean_at(q)
                if n == 0:
                    cells.append("—")
                elif n == 1:
                    cells.append(f"{m:{f}} (1)")
                else:
                    cells.append(f"{m:{f}} ± {e:{f}} ({n})")
            row(f"<du> at Q_S = {q}", cells)
        for name, p in self.paired.items():
            rows.append("")
            rows.append(
                f"Paired with {self.sets[0].name}: {name}: {p['n_common']} common edges, "
                f"{p['n_changed']} ({100 * p['frac_changed']:.1f}%) with a barrier changed by "
                f"more than {p['tol']:g}; mean change {p['mean_diff']:+.4f}, "
                f"largest |change| {p['max_abs_diff']:.4f}."
            )
        return "\n".join(rows)


def paired_difference(
    keys_a: Sequence, du_a: Any, keys_b: Sequence, du_b: Any, *, tol: float = 1e-6
) -> dict:
    """Per-edge differences ``du_b - du_a`` over the edges present (and finite) in both.

    ``keys_*`` identify edges (e.g. ``(tissue_key, edge_id)`` tuples). Returns ``n_common``,
    ``n_changed`` (``|difference| > tol``), ``frac_changed``, ``mean_diff``, ``max_abs_diff``
    and ``tol``.
    """
    a = {k: float(v) for k, v in zip(keys_a, du_a, strict=True) if np.isfinite(v)}
    d = np.array(
        [float(v) - a[k] for k, v in zip(keys_b, du_b, strict=True) if k in a and np.isfinite(v)]
    )
    n = int(d.size)
    changed = int(np.sum(np.abs(d) > tol)) if n else 0
    return {
        "n_common": n,
        "n_changed": changed,
        "frac_changed": changed / n if n else math.nan,
        "mean_diff": float(d.mean()) if n else math.nan,
        "max_abs_diff": float(np.abs(d).max()) if n else math.nan,
        "tol": tol,
    }


def compare_path_sets(
    sets: Mapping[str, Mapping],
    *,
    n_boot: int = 2000,
    seed: int | None = 1,
    min_count: int = 10,
    n_sigma: float = 2.0,
) -> PathComparison:
    """Summarise several sets of paths and pair each with the first.

    Parameters
    ----------
    sets : mapping of name -> dict
        Each dict holds ``du`` and ``q_s`` (arrays), and optionally ``mask`` (paths to use),
        ``flagged`` (another edge collapsed on the path) and ``keys`` (edge identities, for
        :func:`paired_difference`). The first set is the reference.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> q = rng.integers(-2, 3, 800)
    >>> du = rng.exponential(0.1 * (3 - q))
    >>> cmp = compare_path_sets({"a": {"du": du, "q_s": q}, "b": {"du": du * 1.0, "q_s": q}},
    ...                         n_boot=100)
    >>> cmp.agreement("b")["agree"]
    True
    """
    names = list(sets)
    if not names:
        raise ValueError("no sets of paths")
    summaries = []
    for k, name in enumerate(names):
        d = sets[name]
        summaries.append(
            summarize_paths(
                name,
                d["du"],
                d["q_s"],
                mask=d.get("mask"),
                flagged=d.get("flagged"),
                n_boot=n_boot,
                seed=None if seed is None else int(seed) + k,
            )
        )
    paired = {}
    ref = sets[names[0]]
    if "keys" in ref:
        ka, da = _masked_keys(ref)
        for name in names[1:]:
            if "keys" in sets[name]:
                kb, db = _masked_keys(sets[name])
                paired[name] = paired_difference(ka, da, kb, db)
    return PathComparison(summaries, paired, min_count, n_sigma)


def _masked_keys(d):
    du = np.asarray(d["du"], dtype=float)
    keys = list(d["keys"])
    m = np.ones(du.shape, bool) if d.get("mask") is None else np.asarray(d["mask"], bool)
    return [k for k, ok in zip(keys, m, strict=True) if ok], du[m]


def edge_keys(table: Mapping) -> list[tuple[str, int]]:
    """``(tissue_key, edge_id)`` of every row of a survey table."""
    return [(str(k), int(e)) for k, e in zip(table["tissue_key"], table["edge_id"], strict=True)]


def passive_comparison(
    fixed: Mapping, passive: Mapping, *, n_boot: int = 2000, seed: int | None = 1
) -> PathComparison:
    """The three sets of the passive-T1 question, from two surveys of the same tissues.

    ``fixed`` is a survey table at fixed topology (``SurveySettings(passive_t1=False)``),
    ``passive`` one with passive T1s allowed (``passive_t1=True``). The sets are (a) all valid
    paths of ``fixed``, (b) its clean single-T1 paths only and (c) all valid paths of
    ``passive``; (b) and (c) are paired edge by edge with (a).
    """
    a, p = survey_arrays(fixed), survey_arrays(passive)
    ka, kp = edge_keys(fixed), edge_keys(passive)
    sets = {
        "(a) all paths, fixed topology": {
            "du": a["du"], "q_s": a["q_s"], "mask": a["valid"], "flagged": a.get("flagged"),
            "keys": ka,
        },
        "(b) clean single-T1 paths": {
            "du": a["du"], "q_s": a["q_s"], "mask": a["clean"], "flagged": a.get("flagged"),
            "keys": ka,
        },
        "(c) passive T1s allowed": {
            "du": p["du"], "q_s": p["q_s"], "mask": p["valid"], "flagged": p.get("flagged"),
            "keys": kp,
        },
    }  # fmt: skip
    return compare_path_sets(sets, n_boot=n_boot, seed=seed)


# --------------------------------------------------------------------------------------------
# every number of the side-by-side table
# --------------------------------------------------------------------------------------------


def paper_numbers(
    table: Mapping,
    tissues: Sequence | None = None,
    *,
    n_boot: int = 2000,
    n_sim: int = 500,
    seed: int | None = 1,
) -> dict:
    """The numbers of the "Paper vs intercalate" table for one survey.

    Parameters
    ----------
    table : survey Table (or anything :func:`.barriers.survey_arrays` reads)
    tissues : list of Tissue, optional
        The relaxed tissues, for Aboav-Weaire (left out without them).

    Returns
    -------
    dict
        ``report`` (:class:`~.barriers.BarrierReport`, all and clean), ``qs``
        (:class:`~.topology.QSStatistics` of all valid paths), ``lengths``
        (:class:`~.topology.LengthDistribution`), ``vs_length``
        (:class:`~.topology.BarrierLengthFit`), ``aw`` and ``aw_tissues`` (pooled and per
        tissue), ``flagged_fraction``, ``c_unstable_fraction``, ``mean_barrier``,
        ``mean_protocol_barrier``, ``n_tissues``, ``n_paths``, ``n_failed``.
    """
    a = survey_arrays(table)
    valid = a["valid"]
    report = analyze_barriers(
        a["du"], clean=a["clean"], valid=valid, n_boot=n_boot, n_sim=n_sim, seed=seed
    )
    out = {
        "report": report,
        "qs": qs_statistics(a["q_s"], a["du"], mask=valid, n_boot=1000, seed=seed),
        "lengths": edge_length_statistics(a["L"], n_sim=999, seed=seed),
        "vs_length": barrier_vs_length(a["L"], a["du"], mask=valid),
        "flagged_fraction": float(np.mean(a["flagged"][valid])) if "flagged" in a else math.nan,
        "n_paths": int(valid.sum()),
        "n_failed": int((~valid).sum()),
        "n_tissues": len(set(np.asarray(table["tissue_key"]).tolist())),
        "mean_barrier": float(np.mean(a["du"][valid])),
    }
    if "c_stable" in table:
        cs = np.asarray(table["c_stable"])
        out["c_unstable_fraction"] = float(np.mean(~cs[valid].astype(bool)))
    if "protocol_barrier" in table:
        pb = np.asarray(table["protocol_barrier"], dtype=float)
        out["mean_protocol_barrier"] = float(np.mean(pb[valid]))
    if tissues is not None:
        out["aw"], out["aw_tissues"] = aboav_weaire_of(tissues, per_tissue=True)
    return out


def _fmt_ci(x, ci, digits=3):
    return f"{x:.{digits}f} [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def numbers_markdown(numbers: Mapping[str, dict], qs_range: Sequence[int] = range(-3, 3)) -> str:
    """The side-by-side table: the paper's column and one column per survey in ``numbers``."""
    names = list(numbers)
    rows = ["| quantity | paper | " + " | ".join(names) + " |", "|---|---|" + "---|" * len(names)]

    def row(label, paper, fn):
        cells = []
        for n in names:
            try:
                cells.append(fn(numbers[n]))
            except (KeyError, AttributeError):
                cells.append("—")
        rows.append(f"| {label} | {paper} | " + " | ".join(cells) + " |")

    row("tissues × cells", "6 × 64", lambda d: f"{d['n_tissues']} × 64")
    row("paths (valid / failed)", "—", lambda d: f"{d['n_paths']} / {d['n_failed']}")
    for which in ("all", "clean"):
        lab = "all paths" if which == "all" else "clean paths"
        paper_c = f"{PAPER['c']}" if which == "all" else "—"
        row(
            f"c, {lab} [95% CI]",
            paper_c,
            lambda d, w=which: _fmt_ci(d["report"][w].fit.c, d["report"][w].bootstrap.c_ci),
        )
        row(
            f"<du>, {lab} [95% CI]",
            "—",
            lambda d, w=which: _fmt_ci(
                d["report"][w].fit.mean, d["report"][w].bootstrap.mean_ci, 4
            ),
        )
        row(
            f"eps0, {lab} [95% CI]",
            "—",
            lambda d, w=which: _fmt_ci(
                d["report"][w].fit.eps0, d["report"][w].bootstrap.eps0_ci, 4
            ),
        )
        row(
            f"tail threshold u_min, {lab} (quantile, n_tail)",
            "—",
            lambda d, w=which: (
                f"{d['report'][w].fit.u_min:.4f} (q = {d['report'][w].fit.quantile:.2f}, "
                f"{d['report'][w].fit.n_tail})"
            ),
        )
        row(
            f"goodness of fit, {lab}: KS p, AD p",
            "—",
            lambda d, w=which: (
                f"{d['report'][w].gof.ks_pvalue:.3f}, {d['report'][w].gof.ad_pvalue:.3f}"
            ),
        )
        row(
            f"power law with cutoff, {lab}",
            "—",
            lambda d, w=which: _verdict(d["report"][w].comparison),
        )
    for q in qs_range:
        paper = "nearly 0" if q == 2 else ("falls with Q_S" if q == qs_range[0] else "")
        row(f"<du> at Q_S = {q} (n)", paper, lambda d, q=q: _qs_cell(d["qs"], q))
    row(
        "Spearman rho(du, Q_S)",
        "negative",
        lambda d: f"{d['qs'].spearman:.3f} (p = {d['qs'].spearman_pvalue:.1g})",
    )
    row(
        "Aboav-Weaire a (free fit)",
        "law holds",
        lambda d: f"{d['aw'].a:.3f} ± {_aw_spread(d, 'a')}",
    )
    row(
        "Aboav-Weaire mu2: measured / fitted",
        "—",
        lambda d: f"{d['aw'].mu2:.3f} / {d['aw'].mu2_fit:.3f}",
    )
    row("<Z>, R² of n m(n) fit", "—", lambda d: f"{d['aw'].mean_sides:.3f}, {d['aw'].r2:.3f}")
    row(
        "edge length L: mean, sd, skewness",
        "Gaussian",
        lambda d: f"{d['lengths'].mean:.3f}, {d['lengths'].std:.3f}, {d['lengths'].skewness:.3f}",
    )
    row(
        "edge length Gaussian? KS p, AD p",
        "yes",
        lambda d: f"{d['lengths'].ks_pvalue:.3f}, {d['lengths'].ad_pvalue:.3f}",
    )
    row(
        "du vs L: log-log slope; R² of b0+b1 L+b2 L²",
        "quadratic",
        lambda d: (
            f"{d['vs_length'].exponent:.2f} ± {d['vs_length'].exponent_se:.2f}; "
            f"{d['vs_length'].r2:.3f}"
        ),
    )
    row("du = k L²: k, R²", "—", lambda d: f"{d['vs_length'].k:.4f}, {d['vs_length'].r2_k:.3f}")
    row(
        "paths with another edge collapsing (flagged)",
        "—",
        lambda d: f"{100 * d['flagged_fraction']:.1f}%",
    )
    row("paths whose C is not stable", "—", lambda d: f"{100 * d['c_unstable_fraction']:.1f}%")
    row(
        "mean barrier: saddle / forced protocol",
        "—",
        lambda d: f"{d['mean_barrier']:.4f} / {d['mean_protocol_barrier']:.4f}",
    )
    return "\n".join(rows)


def _verdict(m) -> str:
    p = m.lr_pvalue_sim if m.lr_pvalue_sim is not None else m.lr_pvalue
    pref = "exponential" if m.preferred == "exponential" else "cutoff power law"
    return f"alpha = {m.cutoff.alpha:.2f}, LR p = {p:.2f}: {pref} preferred"


def _qs_cell(st, q) -> str:
    hit = np.flatnonzero(st.q == q)
    if not hit.size:
        return "—"
    i = int(hit[0])
    if st.count[i] < 2:
        return f"{st.mean[i]:.4f} ({st.count[i]})"
    return f"{st.mean[i]:.4f} ± {st.sem[i]:.4f} ({st.count[i]})"


def _aw_spread(d, attr) -> str:
    """The standard error of ``attr`` across tissues (the honest error), or the fit's."""
    per = d.get("aw_tissues") or []
    vals = np.array([getattr(a, attr) for a in per], dtype=float)
    vals = vals[np.isfinite(vals)]
    if vals.size >= 3:
        return f"{vals.std(ddof=1) / math.sqrt(vals.size):.3f} (s.e. over {vals.size} tissues)"
    return f"{getattr(d['aw'], attr + '_se'):.3f} (fit)"
