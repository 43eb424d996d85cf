"""intercalate.scene.stages.paths: the Fig. 1 trace stage's files, and the renderer lookup."""

from __future__ import annotations

import io as _io
import json

import numpy as np
import pytest
from render_conftest_helpers import t1_path

from intercalate.scene.stages import StageNotAvailable
from intercalate.scene.stages.base import Context, Result
from intercalate.scene.stages.paths import render_modules, stage_trace


def test_trace_stage_writes_the_paths_csv_json_and_png():
    _, _, res = t1_path()
    summary = {
        "barrier": res.barrier,
        "protocol_barrier": res.protocol_barrier,
        "L": res.L,
        "Q_S": 6,
        "converged": True,
        "passive_t1": 0,
        "flagged": False,
        "extra": "kept in the JSON only",
    }
    pv = {"result": res, "edge": 0, "seed": 1, "summary": summary}
    r = stage_trace({}, [Result(pv)], Context(progress=False))
    assert set(r.files) == {"data/fig1_trace.csv", "data/fig1_path.json", "figures/fig1_trace.png"}
    expected = {k: v for k, v in summary.items() if k != "extra"}
    assert r.value == {**expected, "edge": 0, "seed": 1}
    assert json.loads(r.files["data/fig1_path.json"]) == {**summary, "edge": 0, "seed": 1}
    assert r.files["figures/fig1_trace.png"][:8] == b"\x89PNG\r\n\x1a\n"
    lines = r.files["data/fig1_trace.csv"].decode().splitlines()
    assert lines[0] == "step,signed_length,energy,delta_energy,phase,file"
    assert len(lines) == 1 + len(res.energies)
    energies = np.loadtxt(_io.StringIO("\n".join(lines[1:])), delimiter=",", usecols=2)
    np.testing.assert_allclose(energies, res.energies, rtol=1e-12)


def test_render_modules_are_the_renderers_functions():
    from intercalate import render

    assert render_modules() == (render.render_path, render.render_frame, render.render_tissue)


def test_without_the_renderer_the_stage_is_not_available(monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "intercalate.render", None)
    with pytest.raises(StageNotAvailable, match="rendering needs intercalate.render"):
        render_modules()
