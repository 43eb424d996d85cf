"""Scenes: declarative runs that compute only what their outputs need, with an on-disk cache.

A scene is a TOML file naming a tissue, the physics effects to include, the transitions and
the outputs wanted (see :mod:`.schema` and ``docs/guide/scenes.md``)::

    from intercalate.scene import load_scene, plan, run_scene

    scene = load_scene("t1_talk")    # a built-in name, a TOML file, or None: the paper
    print(plan(scene))                                  # what runs, what is cached, skipped
    run = run_scene(scene, out="out/talk")              # writes figures, data, report
    run.stats.ran("survey"), run.stats.hits()           # counted by stage kind

The pieces: :mod:`.schema` (the schema table), :mod:`.validators` (value checks),
:mod:`.reading` (loading and validation, with line numbers), :mod:`.planner` (the stage graph
and the plan, :func:`~intercalate.scene.planner.plan`), :mod:`.run` (the runner),
:mod:`.sweeps` (a ``[sweep]`` as a survey sweep), :mod:`.stages` (the stage functions),
:mod:`.cache` (the content-addressed cache), :mod:`.lookup` (cached results for the gallery)
and :mod:`.report` (Markdown and HTML).
"""

from __future__ import annotations

from .cache import Cache, NullCache, default_cache_dir, stage_key
from .planner import Plan, Stage, build_stages, plan
from .reading import (
    builtin_scene_path,
    builtin_scenes,
    load_scene,
    parse_override,
    parse_scene,
)
from .run import RunStats, SceneRun, run_scene
from .schema import SCHEMA, Scene, SceneError, schema_markdown

__all__ = [
    "SCHEMA",
    "Cache",
    "NullCache",
    "Plan",
    "RunStats",
    "Scene",
    "SceneError",
    "SceneRun",
    "Stage",
    "build_stages",
    "builtin_scene_path",
    "builtin_scenes",
    "default_cache_dir",
    "load_scene",
    "parse_override",
    "parse_scene",
    "plan",
    "run_scene",
    "schema_markdown",
    "stage_key",
]
