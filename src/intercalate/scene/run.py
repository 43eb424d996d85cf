"""Running a scene: compute exactly what :func:`~intercalate.scene.planner.plan` marks to run
(a damaged cache entry is detected and recomputed), write every output's files into the output
folder, and return a :class:`SceneRun` whose :class:`RunStats` count what ran, stage kind by
stage kind. Long stages report a heartbeat (:func:`heartbeat`).
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import __version__
from .cache import Cache
from .planner import Plan, as_cache, as_scene, plan
from .schema import Scene
from .stages import STAGES, Context, Result

__all__ = ["RunStats", "SceneRun", "run_scene", "heartbeat", "OWN_PROGRESS"]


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
        """The counts per stage kind and the timings (seconds, rounded to ms), as JSON data."""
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
        """The run's ``report.html`` in ``out``, or None when it was not written."""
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
    scene = as_scene(scene, overrides)
    cache = as_cache(cache)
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
            sweep_store=lambda: str(scene.run.get("store") or cache.sweep_store()),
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
OWN_PROGRESS = frozenset({"survey", "sweep_run", "sweep_point", "render"})


@contextlib.contextmanager
def heartbeat(log: Callable[[str], None] | None, name: str, every: float = 10.0) -> Iterator[None]:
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
