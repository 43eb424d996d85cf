"""The stage graph of a scene, the plan (what runs, what comes from the cache, what is
skipped), and the runner.

Each requested output pulls in the stages it needs, and they pull in theirs::

    trace, render ............ path <- tissue[seed]
    paraview ................. path, tissue[every seed]
    barrier_statistics ....... statistics, fig2b, fig2c, edge_lengths, survey_csv <- survey
    meanfield ................ meanfield (<- survey when simulated)
    aboav_weaire ............. aboav_weaire <- tissue[every seed]
    trap_correlation, caging_time, walks, tau_contour
                               <- barrier_model (<- survey, statistics when "measured")
    sweep .................... sweep <- statistics at every sweep point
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

import contextlib
import json
import os
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import __version__
from ..recipe import barrier_task, file_sha256
from ..survey.store import SurveySettings, TissueSpec
from .cache import Cache, NullCache, stage_key
from .reading import load_scene
from .schema import SCHEMA, Scene, SceneError
from .stages import STAGES, Context, Result, model_params

__all__ = [
    "Plan",
    "PlannedStage",
    "RunStats",
    "SceneRun",
    "Stage",
    "build_stages",
    "plan",
    "run_scene",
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
    mp = model_params(scene.effects)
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


def _mesh_cells(path: str, box) -> int:
    from .. import io as tio

    try:
        return tio.read(path, **({"box": tuple(box)} if box else {})).n_cells
    except (ValueError, OSError) as exc:
        raise SceneError(f"tissue.mesh: cannot read {path}: {exc}") from exc


class _Builder:
    """Adds the stages of one scene (one sweep point) to a shared key -> stage table."""

    def __init__(self, scene: Scene, table: dict, point: str = ""):
        self.s = scene
        self.table = table  # key -> [kind, name, params, dep keys, set of points]
        self.point = point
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

    def survey(self) -> str:
        settings = path_settings(self.s)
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
    if scene.sweep:
        path, values = scene.sweep["parameter"], scene.sweep["values"]
        for v in values:
            sub = scene.with_value(path, v)
            b = _Builder(sub, table, _point_label(path, v))
            point_targets.append((b.point, b.build(), b.names))
            # statistics of every point for the sweep summary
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
        deps = [ids[names["statistics"]] for _, _, names in point_targets]
        params = {"parameter": ".".join(path), "values": list(values)}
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
        return [i for i, s in self.status.items() if s == status]

    @property
    def to_run(self) -> list[str]:
        return self.ids("run")

    @property
    def from_cache(self) -> list[str]:
        return self.ids("cached")

    def counts(self) -> dict:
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
            f"(K = {s.accuracy.K}, tolerance {s.accuracy.tolerance:g})",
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


def _as_cache(cache) -> Cache:
    if cache is None or cache is True:
        return Cache()
    if cache is False:
        return NullCache()
    if isinstance(cache, Cache):
        return cache
    return Cache(cache)


def _as_scene(scene, overrides) -> Scene:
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
    scene = _as_scene(scene, overrides)
    cache = _as_cache(cache)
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


# ------------------------------------------------------------------------------------------
# running
# ------------------------------------------------------------------------------------------


@dataclass
class RunStats:
    """What a run did, counted by stage kind.

    ``computed`` and ``recomputed`` (the entry was damaged) count stages that ran,
    ``cached`` those read from the cache, ``failed`` those that raised; ``seconds`` is the
    time of each stage that ran.
    """

    computed: Counter = field(default_factory=Counter)
    cached: Counter = field(default_factory=Counter)
    recomputed: Counter = field(default_factory=Counter)
    failed: Counter = field(default_factory=Counter)
    seconds: dict = field(default_factory=dict)
    total_seconds: float = 0.0

    def ran(self, kind: str | None = None) -> int:
        """How many stages (of ``kind``) were computed, damaged entries included."""
        if kind is None:
            return sum(self.computed.values()) + sum(self.recomputed.values())
        return self.computed[kind] + self.recomputed[kind]

    def hits(self, kind: str | None = None) -> int:
        """How many stages (of ``kind``) came from the cache."""
        return sum(self.cached.values()) if kind is None else self.cached[kind]

    def to_dict(self) -> dict:
        return {
            "computed": dict(self.computed),
            "cached": dict(self.cached),
            "recomputed": dict(self.recomputed),
            "failed": dict(self.failed),
            "seconds": {k: round(v, 3) for k, v in self.seconds.items()},
            "total_seconds": round(self.total_seconds, 3),
        }

    def __str__(self) -> str:
        parts = [f"{self.ran()} computed", f"{self.hits()} from the cache"]
        if self.recomputed:
            parts.append(f"{sum(self.recomputed.values())} damaged entries recomputed")
        if self.failed:
            parts.append(f"{sum(self.failed.values())} failed")
        return ", ".join(parts) + f" in {self.total_seconds:.1f} s"


@dataclass
class SceneRun:
    """The outcome of :func:`run_scene`.

    Attributes
    ----------
    scene, plan, stats
    out : Path
        The output folder.
    files : list of Path
        Every file of the outputs.
    results : dict of id to Result
        The results that were computed or read.
    failures : dict of id to str
        Stages that raised, with the message.
    """

    scene: Scene
    plan: Plan
    stats: RunStats
    out: Path
    files: list
    results: dict
    failures: dict

    @property
    def report(self) -> Path | None:
        p = self.out / "report.html"
        return p if p.is_file() else None

    @property
    def exit_code(self) -> int:
        """0 when every output was made, 1 when a stage failed."""
        return 1 if self.failures else 0

    def __int__(self) -> int:
        return self.exit_code


class _Failed:
    def __init__(self, stage_id: str, message: str):
        self.stage_id = stage_id
        self.message = message


def _executor(scene: Scene, jobs, scheduler):
    sched = scheduler if scheduler is not None else scene.run["scheduler"]
    j = jobs if jobs is not None else scene.run["jobs"]
    if sched:
        return sched, None
    if j == 1:
        return "serial", 1
    return None, j


def run_scene(
    scene: Scene | str | os.PathLike | None = None,
    out: str | os.PathLike = "out",
    *,
    cache: Cache | str | bool | None = None,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    overrides: Mapping[str, Any] | None = None,
    log: Callable[[str], None] | None = None,
) -> SceneRun:
    """Run a scene: compute what its outputs need (reusing the cache) and write the outputs.

    Parameters
    ----------
    scene : Scene, path, built-in name or None
        ``None`` runs the paper scene (the default job).
    out : path
        Output folder (figures/, data/, paraview/, report.md, report.html, run.json).
    cache : Cache, path, False or None
        ``None``: the default cache folder; ``False``: no cache.
    jobs : int, optional
        Local processes for surveys (default: the scene's ``[run] jobs``, else all cores).
    scheduler : str, optional
        Dask scheduler for surveys (``"dask"`` or ``"tcp://host:8786"``).
    progress : bool
        Progress bars and stage messages on stderr.
    overrides : mapping, optional
        Dotted keys applied on top of the scene file.
    log : callable, optional
        Where stage messages go (default: stderr when ``progress``).

    Returns
    -------
    SceneRun
        ``exit_code`` is 0 when every output was made. A stage that raises does not stop
        the others (its dependents fail with it); the report then says what is missing.

    Raises
    ------
    SceneError
        Before anything runs, for an invalid scene.
    KeyboardInterrupt
        On Ctrl-C; what was finished stays in the cache (and a survey's rows in its store).
    """
    t_start = time.perf_counter()
    scene = _as_scene(scene, overrides)
    cache = _as_cache(cache)
    cache.prune()
    if log is None:
        log = (
            (lambda msg: print(msg, file=sys.stderr, flush=True))
            if progress
            else (lambda msg: None)
        )
    p = plan(scene, cache)
    c = p.counts()
    log(
        f"intercalate: scene {scene.name}: {len(p.stages)} stages, {c['run']} to run, "
        f"{c['cached']} from the cache, {c['unneeded']} unneeded (everything that reads them "
        "is cached)"
    )
    executor, n_jobs = _executor(scene, jobs, scheduler)
    stats = RunStats()
    results: dict[str, Result | _Failed] = {}
    failures: dict[str, str] = {}
    out = Path(out)

    def get(i: str) -> Result | _Failed:
        if i in results:
            return results[i]
        st = p.stages[i]
        n_corrupt = len(cache.corrupt)
        entry = cache.load(st.key)
        damaged = len(cache.corrupt) > n_corrupt
        if entry is not None:
            stats.cached[st.kind] += 1
            results[i] = entry.value
            return entry.value
        inputs = [get(d) for d in st.deps]
        bad = [x for x in inputs if isinstance(x, _Failed)]
        fn = STAGES[st.kind][0]
        if bad and st.kind != "report":
            msg = f"needs {bad[0].stage_id}, which failed"
            failures[i] = msg
            stats.failed[st.kind] += 1
            results[i] = _Failed(i, msg)
            return results[i]
        if bad:  # the report says what is missing; it is not cached
            inputs = [_placeholder(x, p.stages) if isinstance(x, _Failed) else x for x in inputs]
        ctx = Context(
            survey_store=lambda: str(cache.survey_store(st.key)),
            executor=executor,
            jobs=n_jobs,
            chunk_size=scene.run["chunk_size"],
            progress=progress,
            log=log,
        )

        def compute() -> Result:
            res = fn(st.params, inputs, ctx)
            res.kind, res.stage_id, res.point = st.kind, st.id, st.point
            return res

        log(f"  {st.id}: {st.description} ...")
        t0 = time.perf_counter()
        try:
            beat = progress and st.kind not in OWN_PROGRESS
            with heartbeat(log if beat else None, st.id):
                if bad:
                    res, status = compute(), "computed"
                else:
                    res, status = cache.get_or_compute(
                        st.key, compute, {"stage": st.id, "kind": st.kind, "params": st.params}
                    )
        except KeyboardInterrupt:
            raise
        except Exception as exc:  # noqa: BLE001 - one failed stage must not stop the others
            msg = f"{type(exc).__name__}: {exc}"
            failures[i] = msg
            stats.failed[st.kind] += 1
            log(f"  {st.id}: FAILED: {msg}")
            results[i] = _Failed(i, msg)
            return results[i]
        dt = time.perf_counter() - t0
        if damaged and status == "computed":
            status = "recomputed"
        if status == "cached":
            stats.cached[st.kind] += 1
        elif status == "recomputed":
            stats.recomputed[st.kind] += 1
        else:
            stats.computed[st.kind] += 1
        if status != "cached":
            stats.seconds[i] = dt
            log(f"  {st.id}: done in {dt:.1f} s")
        results[i] = res
        return res

    files: list[Path] = []
    for t in p.targets:
        res = get(t)
        if isinstance(res, Result):
            files += _write_files(out / p.stages[t].outdir, res.files)
    stats.total_seconds = time.perf_counter() - t_start
    run_info = {
        "scene": scene.name,
        "source": scene.source,
        "intercalate": __version__,
        "stats": stats.to_dict(),
        "failures": failures,
        "cache": str(cache.root) if cache.enabled else None,
        "stages": {
            i: {"kind": st.kind, "key": st.key, "plan": p.status[i]} for i, st in p.stages.items()
        },
    }
    if p.targets:
        files += _write_files(
            out,
            {
                "run.json": json.dumps(run_info, indent=2).encode(),
                "scene.toml": scene.text.encode(),
            },
        )
    log(f"intercalate: {stats}; outputs in {out}")
    for i, msg in failures.items():
        log(f"intercalate: {i} failed: {msg}")
    done = {i: r for i, r in results.items() if isinstance(r, Result)}
    return SceneRun(scene, p, stats, out, files, done, failures)


def _placeholder(f: _Failed, stages: dict) -> Result:
    st = stages[f.stage_id]
    return Result(
        None, notes=[f"failed: {f.message}"], kind=st.kind, stage_id=st.id, point=st.point
    )


#: Stage kinds that show progress of their own (no heartbeat lines over their bars).
OWN_PROGRESS = frozenset({"survey", "sweep", "render"})


@contextlib.contextmanager
def heartbeat(log: Callable[[str], None] | None, name: str, every: float = 10.0):
    """While the block runs, log ``"  NAME: still running, T s"`` every ``every`` seconds.

    Stages without progress bars of their own (statistics, caging times) then still show
    that they are alive. ``log=None`` does nothing.
    """
    if log is None:
        yield
        return
    stop = threading.Event()
    t0 = time.perf_counter()

    def beat():
        while not stop.wait(every):
            log(f"  {name}: still running, {time.perf_counter() - t0:.0f} s")

    th = threading.Thread(target=beat, name=f"heartbeat-{name}", daemon=True)
    th.start()
    try:
        yield
    finally:
        stop.set()
        th.join()


def _write_files(folder: Path, files: Mapping[str, bytes]) -> list[Path]:
    """Write files (only those whose content changed); returns their paths."""
    out = []
    for rel, data in files.items():
        path = folder / rel
        if not (path.is_file() and path.stat().st_size == len(data) and path.read_bytes() == data):
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
            tmp.write_bytes(data)
            os.replace(tmp, path)
        out.append(path)
    return out
