"""The stage graph of a scene and the plan (what runs, what comes from the cache, what is
skipped); the runner is :mod:`intercalate.scene.run`.

Each requested output pulls in the stages it needs, and they pull in theirs::

    trace, render ............ path <- tissue[seed]
    paraview ................. path, tissue[every seed]
    barrier_statistics ....... statistics, fig2b, fig2c, edge_lengths, survey_csv <- survey
    meanfield ................ meanfield (<- survey when simulated)
    aboav_weaire ............. aboav_weaire <- tissue[every seed]
    trap_correlation, caging_time, walks, tau_contour
                               <- barrier_model (<- survey, statistics when "measured")
    sweep .................... sweep <- sweep_run (the Sweep: every point's rows, one store)
                               (and statistics at every point, with barrier_statistics)
    survey at a sweep point .. sweep_point <- sweep_run (its rows, read from the store)
    report ................... report <- every other requested stage

``survey`` needs the parent's tissues only for edge rules ("shortest", cell pairs); for
``"all"`` or indices its workers build the tissues themselves. A trap-only scene therefore
builds no tissue, and a render of one path runs no survey.

A stage's key hashes its kind, code version, parameters, the keys of its inputs and the
package version (:func:`intercalate.scene.cache.stage_key`), so keys are known before
anything runs: :func:`plan` asks the cache which targets it holds and marks a stage

``run``
    to compute (not in the cache, and some output needs its value);
``cached``
    to read from the cache;
``unneeded``
    part of the scene, but every stage that reads it is cached, so it is neither run nor read;

and lists the stage kinds no output needs as skipped. :func:`run_scene` then computes
exactly that (a damaged cache entry is detected and recomputed), writes every output's files
into the output folder, and returns a :class:`SceneRun` whose :class:`RunStats` count what
ran, stage kind by stage kind.
"""

from __future__ import annotations

import json
import os
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from .. import __version__
from ..recipe import file_sha256
from ..survey.store import SurveySettings, TissueSpec
from ..survey.sweep import tissue_task
from ..task import barrier_task
from .cache import Cache, NullCache, stage_key
from .reading import load_scene
from .schema import SCHEMA, Scene, SceneError
from .stages import STAGES
from .sweeps import point_index, scene_sweep, spec_params

__all__ = [
    "Plan",
    "PlannedStage",
    "Stage",
    "build_stages",
    "plan",
    "as_cache",
    "as_scene",
    "OUTPUT_STAGES",
]

#: The stage kinds each output asks for (besides what they pull in).
OUTPUT_STAGES: dict[str, tuple[str, ...]] = {
    "trace": ("trace",),
    "render": ("render",),
    "paraview": ("paraview",),
    "barrier_statistics": ("statistics", "fig2b", "fig2c", "edge_lengths", "survey_csv"),
    "meanfield": ("meanfield",),
    "aboav_weaire": ("aboav_weaire",),
    "trap_correlation": ("trap_correlation",),
    "caging_time": ("caging_time",),
    "walks": ("walks",),
    "tau_contour": ("tau_contour",),
    "sweep": ("sweep",),
    "report": ("report",),
}


@dataclass
class Stage:
    """One node of the graph.

    Attributes
    ----------
    id : str
        Unique name, e.g. ``tissue[seed=1]``, ``survey@p0=3.8``.
    kind : str
        Key of :data:`intercalate.scene.stages.STAGES`.
    params : dict
        What the stage function receives (and the key hashes).
    deps : list of str
        Ids of its inputs, in the order the function expects.
    key : str
        Cache key.
    outdir : str
        Sub-folder of the output folder for its files (a sweep point's, or "").
    point : str
        Sweep point label ("" outside sweeps).
    """

    id: str
    kind: str
    params: dict
    deps: list
    key: str
    outdir: str = ""
    point: str = ""

    @property
    def description(self) -> str:
        """The stage kind's one-line description (:data:`~intercalate.scene.stages.STAGES`)."""
        return STAGES[self.kind][2]


# ------------------------------------------------------------------------------------------
# building the graph
# ------------------------------------------------------------------------------------------


def _defaults(output: str) -> dict:
    return {k: v.default for k, v in SCHEMA["outputs"][output].keys.items()}


def tissue_spec(scene: Scene, seed: int) -> TissueSpec:
    """The recipe's spec of one of the scene's tissues (also the ``tissue`` stage's input).

    Parameters
    ----------
    scene : Scene
    seed : int

    Returns
    -------
    TissueSpec
    """
    t = scene.tissue
    mp = spec_params(scene.effects)
    if t["mesh"]:
        # a mesh-file tissue: the file (by content) is the tissue; "method" is a placeholder
        return TissueSpec(
            _mesh_cells(t["mesh"], t["box"]),
            seed=0,
            method="rsa",
            params=mp,
            relax=t["relax"],
            mesh=t["mesh"],
            mesh_sha256=file_sha256(t["mesh"]),
            box=list(t["box"]) if t["box"] else None,
        )
    return TissueSpec(
        t["cells"],
        seed=int(seed),
        method=t["method"],
        packing_fraction=t["packing_fraction"],
        params=mp,
        relax=t["relax"],
    )


def path_settings(scene: Scene) -> SurveySettings:
    """The recipe's settings of the scene's T1 paths: its accuracy and passive-T1 effect.

    Parameters
    ----------
    scene : Scene

    Returns
    -------
    SurveySettings
    """
    e = scene.effects
    passive = "passive_t1" in e
    return SurveySettings(
        scene.accuracy,
        passive_t1=passive,
        threshold=e["passive_t1"]["threshold"] if passive else 1e-6,
        trace=True,
    )


def survey_settings(scene: Scene) -> SurveySettings:
    """The recipe's settings of the scene's surveyed barriers: :func:`path_settings` and, when
    the scene asks for it, ``local_rtol`` (barriers on local patches).

    The single T1 path (``trace``, ``render``, ``paraview``) keeps :func:`path_settings`: it
    is a whole-tissue path whatever ``local_rtol`` says. Without ``local_rtol`` these are
    :func:`path_settings` (the same key).

    Parameters
    ----------
    scene : Scene

    Returns
    -------
    SurveySettings
    """
    settings = path_settings(scene)
    if scene.local_rtol is None:
        return settings
    return replace(settings, local_rtol=scene.local_rtol)


def _mesh_cells(path: str, box) -> int:
    from .. import io as tio

    try:
        return tio.read(path, **({"box": tuple(box)} if box else {})).n_cells
    except (ValueError, OSError) as exc:
        raise SceneError(f"tissue.mesh: cannot read {path}: {exc}") from exc


class _Builder:
    """Adds the stages of one scene (one sweep point) to a shared key -> stage table."""

    def __init__(self, scene: Scene, table: dict, point: str = "", sweep: dict | None = None):
        self.s = scene
        self.table = table  # key -> [kind, name, params, dep keys, set of points]
        self.point = point
        self.sweep = sweep  # {"run": sweep_run params, "point": index} at a sweep point
        self.names: dict[str, str] = {}  # name -> key (this point)
        self.targets: list[str] = []

    def add(self, kind: str, name: str, params: dict, deps: list[str]) -> str:
        version = STAGES[kind][1]
        key = stage_key(kind, params, deps, version=version)
        if key not in self.table:
            self.table[key] = {
                "kind": kind,
                "name": name,
                "params": params,
                "deps": deps,
                "points": [],
            }
        if self.point not in self.table[key]["points"]:
            self.table[key]["points"].append(self.point)
        self.names[name] = key
        return key

    # -- pieces ---------------------------------------------------------------------------
    def tissue(self, seed: int) -> str:
        spec = tissue_spec(self.s, seed)
        name = "tissue[mesh]" if self.s.tissue["mesh"] else f"tissue[seed={seed}]"
        params = {"spec": spec.to_dict(), "accuracy": self.s.accuracy.to_dict()}
        return self.add("tissue", name, params, [])

    def path(self) -> str:
        tr = self.s.transitions
        return self.add(
            "path",
            "path",
            {"edge": tr["path"], "settings": path_settings(self.s).to_dict()},
            [self.tissue(tr["path_seed"])],
        )

    def sweep_run(self) -> str:
        return self.add("sweep_run", "sweep_run", self.sweep["run"], [])

    def survey(self) -> str:
        if self.sweep is not None:  # a sweep point's survey is the sweep's rows
            params = {
                "sweep": self.sweep["run"]["sweep"],
                "point": self.sweep["point"],
                "task": barrier_task.task_name,
            }
            return self.add("sweep_point", "survey", params, [self.sweep_run()])
        settings = survey_settings(self.s)
        edges = self.s.transitions["edges"]
        plain = edges == "all" or (
            isinstance(edges, list) and all(isinstance(x, int) for x in edges)
        )
        if isinstance(edges, int):
            edges, plain = [edges], True
        specs = [tissue_spec(self.s, sd).to_dict() for sd in self.s.seeds]
        deps = [] if plain else [self.tissue(sd) for sd in self.s.seeds]
        return self.add(
            "survey",
            "survey",
            {
                "specs": specs,
                "settings": settings.to_dict(),
                "edges": edges,
                "task": barrier_task.task_name,
            },
            deps,
        )

    def _bs(self) -> dict:
        return self.s.outputs.get("barrier_statistics") or _defaults("barrier_statistics")

    def statistics(self) -> str:
        b = self._bs()
        return self.add(
            "statistics",
            "statistics",
            {k: b[k] for k in ("n_boot", "n_sim", "seed")},
            [self.survey()],
        )

    def barrier_model(self) -> str:
        n = self.s.effects["noise"]
        if n["barriers"] == "exponential":
            return self.add(
                "barrier_model", "barrier_model", {"barriers": "exponential", "eps0": n["eps0"]}, []
            )
        return self.add(
            "barrier_model",
            "barrier_model",
            {"barriers": "measured"},
            [self.survey(), self.statistics()],
        )

    def _energy(self) -> tuple[float | None, float | None]:
        """kappa, p0 of the mean field: the perimeter term's (kappa = 0 without one; the
        mean field knows the area and perimeter terms only)."""
        pe = self.s.effects.get("perimeter_elasticity")
        return (pe["kappa"], pe["p0"]) if pe else (0.0, 3.722)

    # -- outputs --------------------------------------------------------------------------
    def output(self, name: str, o: dict) -> list[str]:
        s = self.s
        if name == "trace":
            return [self.add("trace", "trace", {}, [self.path()])]
        if name == "render":
            return [self.add("render", "render", dict(o), [self.path()])]
        if name == "paraview":
            deps = ([self.path()] if o["path"] else []) + (
                [self.tissue(sd) for sd in s.seeds] if o["tissues"] else []
            )
            return [self.add("paraview", "paraview", dict(o), deps)]
        if name == "barrier_statistics":
            kappa, p0 = self._energy()
            out = [
                self.statistics(),
                self.add("fig2b", "fig2b", {"bins": o["bins"]}, [self.survey(), self.statistics()]),
                self.add(
                    "fig2c",
                    "fig2c",
                    {"bins": o["bins"], "meanfield": kappa is not None, "kappa": kappa, "p0": p0},
                    [self.survey()],
                ),
            ]
            if o["lengths"]:
                out.append(self.add("edge_lengths", "edge_lengths", {}, [self.survey()]))
            if o["csv"]:
                out.append(self.add("survey_csv", "survey_csv", {}, [self.survey()]))
            return out
        if name == "meanfield":
            kappa, p0 = self._energy()
            deps = [self.survey()] if o["simulated"] else []
            return [
                self.add(
                    "meanfield",
                    "meanfield",
                    {"kappa": kappa, "p0": p0, "q_s": o["q_s"], "simulated": o["simulated"]},
                    deps,
                )
            ]
        if name == "aboav_weaire":
            return [
                self.add("aboav_weaire", "aboav_weaire", {}, [self.tissue(sd) for sd in s.seeds])
            ]
        dm = s.effects.get("directed_motion")
        b_list = list(dm["b"]) if dm else []
        if name == "trap_correlation":
            return [
                self.add("trap_correlation", "trap_correlation", dict(o), [self.barrier_model()])
            ]
        if name == "caging_time":
            return [
                self.add("caging_time", "caging_time", {**o, "b": b_list}, [self.barrier_model()])
            ]
        if name == "walks":
            return [self.add("walks", "walks", dict(o), [self.barrier_model()])]
        if name == "tau_contour":
            return [self.add("tau_contour", "tau_contour", dict(o), [self.barrier_model()])]
        raise AssertionError(name)  # pragma: no cover

    def build(self) -> list[str]:
        for name, o in self.s.outputs.items():
            if name in ("sweep", "report"):
                continue
            for key in self.output(name, o):
                if key not in self.targets:
                    self.targets.append(key)
        dyn = self.s.effects.get("dynamics")
        if dyn is not None:  # runs only when the scene asks for it
            key = self.add("dynamics", "dynamics", dict(dyn), [self.tissue(self.s.seeds[0])])
            if key not in self.targets:
                self.targets.append(key)
        return self.targets


def _point_label(path: tuple, value) -> str:
    v = f"{value:g}" if isinstance(value, float) else str(value)
    return f"{path[-1]}={v}"


def build_stages(scene: Scene) -> tuple[dict[str, Stage], list[str]]:
    """The stages a scene needs (in an order where inputs come first) and its targets.

    Returns
    -------
    stages : dict of id to Stage
    targets : list of str
        Ids of the stages whose results the outputs are (their files are written).
    """
    table: dict[str, dict] = {}
    point_targets: list[tuple[str, list[str], dict]] = []
    sweep_points: list[int] = []
    # the per-point barrier statistics (c, the Q_S trend) join the sweep's summary when the
    # scene asks for them; the summary itself is the Sweep's
    barriers = "barrier_statistics" in scene.outputs
    if scene.sweep:
        path, values = scene.sweep["parameter"], scene.sweep["values"]
        sw = scene_sweep(scene)
        run = {
            "sweep": sw.to_dict(),
            "tasks": [barrier_task.task_name, tissue_task.task_name],
        }
        for i, v in enumerate(values):
            sub = scene.with_value(path, v)
            sweep_points.append(point_index(sw, scene, i))
            sweep = {"run": run, "point": sweep_points[-1]}
            b = _Builder(sub, table, _point_label(path, v), sweep)
            point_targets.append((b.point, b.build(), b.names))
            b.names.setdefault("sweep_run", b.sweep_run())
            if barriers:
                b.names.setdefault("statistics", b.statistics())
    else:
        b = _Builder(scene, table, "")
        point_targets.append(("", b.build(), b.names))
    n_points = len(point_targets)

    ids: dict[str, str] = {}
    for key, t in table.items():
        shared = len(t["points"]) == n_points or t["points"] == [""]
        ids[key] = t["name"] if shared else f"{t['name']}@{t['points'][0]}"
        t["outdir"] = "" if shared else t["points"][0]
    # names must be unique: a stage with the same name and different keys at the *same*
    # point cannot happen (one builder gives one key per name), across points it gets @point
    stages: dict[str, Stage] = {}
    for key, t in table.items():
        stages[ids[key]] = Stage(
            ids[key],
            t["kind"],
            t["params"],
            [ids[d] for d in t["deps"]],
            key,
            t["outdir"],
            "" if not t["outdir"] else t["outdir"],
        )
    targets: list[str] = []
    for _, tk, _ in point_targets:
        for key in tk:
            if ids[key] not in targets:
                targets.append(ids[key])

    if scene.sweep and "sweep" in scene.outputs:
        path, values = scene.sweep["parameter"], scene.sweep["values"]
        deps = [ids[point_targets[0][2]["sweep_run"]]]
        if barriers:
            deps += [ids[names["statistics"]] for _, _, names in point_targets]
        params = {
            "parameter": ".".join(path),
            "values": list(values),
            "points": sweep_points,
            "statistics": barriers,
        }
        key = stage_key("sweep", params, [stages[d].key for d in deps], version=STAGES["sweep"][1])
        stages["sweep"] = Stage("sweep", "sweep", params, deps, key)
        targets.append("sweep")
    if "report" in scene.outputs:
        deps = list(targets)
        params = {
            "title": scene.outputs["report"]["title"] or scene.name,
            "scene": _report_scene(scene),
            "version": __version__,
        }
        key = stage_key(
            "report", params, [stages[d].key for d in deps], version=STAGES["report"][1]
        )
        stages["report"] = Stage("report", "report", params, deps, key)
        targets.append("report")
    return stages, targets


def _report_scene(scene: Scene) -> dict:
    d = scene.to_dict()
    d.pop("run", None)
    d["accuracy_name"] = scene.accuracy.name
    d["needs_tissue"] = scene.needs_tissue()
    return json.loads(json.dumps(d, default=str))


# ------------------------------------------------------------------------------------------
# the plan
# ------------------------------------------------------------------------------------------


@dataclass
class PlannedStage:
    """A stage and what the plan will do with it."""

    stage: Stage
    status: str  # "run", "cached" or "unneeded"


@dataclass
class Plan:
    """What a run of the scene will do.

    Attributes
    ----------
    scene : Scene
    stages : dict of id to Stage
        Every stage the outputs need (inputs before the stages that read them).
    targets : list of str
        The stages whose results are the outputs.
    status : dict of id to str
        ``"run"``, ``"cached"`` or ``"unneeded"``.
    skipped : list of str
        Stage kinds no output of this scene needs.
    cache : Cache
    """

    scene: Scene
    stages: dict
    targets: list
    status: dict
    skipped: list
    cache: Cache

    def ids(self, status: str) -> list[str]:
        """Ids of the stages of one status (``run``, ``cached`` or ``unneeded``)."""
        return [i for i, s in self.status.items() if s == status]

    @property
    def to_run(self) -> list[str]:
        """Ids of the stages that will run."""
        return self.ids("run")

    @property
    def from_cache(self) -> list[str]:
        """Ids of the stages read from the cache."""
        return self.ids("cached")

    def counts(self) -> dict:
        """Stages of each status, counted."""
        c = Counter(self.status.values())
        return {
            "run": c["run"],
            "cached": c["cached"],
            "unneeded": c["unneeded"],
            "skipped": len(self.skipped),
        }

    def kinds(self, status: str) -> Counter:
        """Stage kinds with that status, counted."""
        return Counter(self.stages[i].kind for i in self.ids(status))

    def format(self, *, keys: bool = True) -> str:
        """The plan as text (what ``intercalate plan`` prints)."""
        s = self.scene
        t = s.tissue
        what = (
            "no tissue"
            if not s.needs_tissue()
            else f"the mesh {t['mesh']}"
            if t["mesh"]
            else f"{len(t['seeds'])} tissue{'s' * (len(t['seeds']) > 1)} of {t['cells']} cells "
            f"({t['method']}, seeds {', '.join(map(str, t['seeds']))})"
        )
        lines = [
            f"scene {s.name} ({s.source}): {what}; accuracy {s.accuracy.name} "
            f"(K = {s.accuracy.K}, tolerance {s.accuracy.tolerance:g})"
            + (
                ""
                if s.local_rtol is None
                else f"; surveyed barriers on local patches at rtol {s.local_rtol:g}"
            ),
            f"effects: {', '.join(s.effects) or 'none'}",
            f"outputs: {', '.join(s.outputs) or 'none'}",
            f"cache: {self.cache.root if self.cache.enabled else 'off'}",
        ]
        label = {"run": "run", "cached": "cached", "unneeded": "unneeded"}
        w = max([len(i) for i in self.stages] + [5])
        for i, st in self.stages.items():
            tag = label[self.status[i]]
            extra = "  <- output" if i in self.targets else ""
            key = f"  {st.key[:12]}" if keys else ""
            lines.append(f"  {tag:<8} {i:<{w}}  {st.description}{key}{extra}")
        if self.skipped:
            lines.append(f"  skipped (no output needs them): {', '.join(self.skipped)}")
        c = self.counts()
        lines.append(
            f"{len(self.stages)} stages: {c['run']} to run, {c['cached']} from the "
            f"cache, {c['unneeded']} unneeded (everything that reads them is cached);"
            f" {c['skipped']} stage kinds skipped"
        )
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.format()


def as_cache(cache: Cache | str | os.PathLike | bool | None) -> Cache:
    """The cache a ``cache=`` argument means: None/True the default, False none, a folder."""
    if cache is None or cache is True:
        return Cache()
    if cache is False:
        return NullCache()
    if isinstance(cache, Cache):
        return cache
    return Cache(cache)


def as_scene(scene: Scene | str | os.PathLike | None, overrides: Mapping | None) -> Scene:
    """The :class:`Scene` a ``scene=`` argument means: a Scene, a path or name (loaded)."""
    if isinstance(scene, Scene):
        if overrides:
            raise ValueError("overrides apply to a scene file; load the Scene with them")
        return scene
    return load_scene(scene, overrides=overrides)


def plan(
    scene: Scene | str | os.PathLike | None = None,
    cache: Cache | str | bool | None = None,
    *,
    overrides: Mapping[str, Any] | None = None,
) -> Plan:
    """Plan a scene: the stages its outputs need, which run and which come from the cache.

    Parameters
    ----------
    scene : Scene, path, built-in name or None
        ``None`` is the paper scene.
    cache : Cache, path, False or None
        ``None``: the default cache folder; ``False``: no cache (everything runs).
    overrides : mapping, optional
        As :func:`intercalate.scene.load_scene`.
    """
    scene = as_scene(scene, overrides)
    cache = as_cache(cache)
    stages, targets = build_stages(scene)
    status: dict[str, str] = {}

    def need(i: str) -> None:
        if i in status:
            return
        st = stages[i]
        if cache.has(st.key):
            status[i] = "cached"
            return
        status[i] = "run"
        for d in st.deps:
            need(d)

    for t in targets:
        need(t)
    for i in stages:
        status.setdefault(i, "unneeded")
    status = {i: status[i] for i in stages}
    used = {st.kind for st in stages.values()}
    skipped = [k for k in STAGES if k not in used]
    return Plan(scene, stages, targets, status, skipped, cache)


# the runner's names, importable from here as before (the runner imports this module)
_RUN = ("RunStats", "SceneRun", "run_scene", "heartbeat", "OWN_PROGRESS")


def __getattr__(name: str):
    if name in _RUN:
        from . import run

        return getattr(run, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
