"""The report: distinct captions, a self-contained HTML page, plain statements of what the
model gives (scene/report.py)."""

from __future__ import annotations

import base64
import re
from types import SimpleNamespace

import numpy as np

from intercalate.scene.report import FIGURES, build_report, comparison_rows, walks_shift

PNG = b"\x89PNG\r\n\x1a\n" + b"fake image bytes"


def result(kind, value, files=None, notes=()):
    return SimpleNamespace(
        kind=kind, value=value, files=files or {}, notes=list(notes), point="", stage_id=kind
    )


def test_every_figure_has_its_own_label():
    labels = [lab for rel, lab, _ in FIGURES if not rel.endswith(".mp4")]
    assert len(labels) == len(set(labels))
    assert "text" not in labels


def test_html_embeds_its_images_and_the_scene_is_short():
    files = {"figures/fig1_trace.png": PNG, "figures/fig1_tissue.png": PNG + b"2"}
    scene = {
        "scene": {"accuracy": {"K": 10, "tolerance": 1e-9}, "minimizer": "lbfgs"},
        "tissue": {"cells": 64, "seeds": [1, 2], "method": "rsa", "relax": "passive"},
        "effects": {},
        "outputs": {"trace": {"format": "png"}},
    }
    md, html = build_report({"title": "t", "scene": scene}, [result("trace", {}, files)])
    assert 'src="figures/' not in html  # no relative links: one self-contained file
    uris = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    assert sorted(base64.b64decode(u) for u in uris) == sorted(files.values())
    assert "Fig. 1(a)" in md and "Fig. 1(b)" in md
    tail = md[md.index("## Scene") :].splitlines()
    assert len(tail) < 12  # one line per section, not one value per line


def test_walks_that_coincide_are_called_so():
    walks = {
        "b": 0.01,
        "walks": {
            "1.001": {"tau": 15.97, "alpha2_peak_time": 35.0},
            "1.01": {"tau": 15.48, "alpha2_peak_time": 33.0},
        },
    }
    xs = np.linspace(0.5, 2.5, 41)
    caging = {"x_sgr": xs, "tau_sgr": {"0.01": 10.0 / (xs - 0.4)}}
    ours, verdict = walks_shift(walks, caging)
    assert "spread of 3.2%" in ours
    assert verdict.startswith("no shift at these parameters")
    assert "x = 1.10" in verdict and "x = 2.00" in verdict
    rows = comparison_rows([result("walks", walks), result("caging_time", caging)])
    assert any(r["quantity"] == "caged walks against x" for r in rows)
    apart = {"b": 0.01, "walks": {"1.1": {"tau": 155.0}, "2.0": {"tau": 9.5}}}
    assert walks_shift(apart, caging)[1].startswith("consistent")
