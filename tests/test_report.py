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


def walk_rows(taus):
    return {str(x): {"tau": t, "alpha2_peak_time": t} for x, t in taus.items()}


def test_walks_that_coincide_are_called_so_with_the_b_that_would_shift_them():
    taus = {1.001: 15.97, 1.005: 15.75, 1.01: 15.48}
    scan = {"x": [1.001, 1.01], "b": [1e-4, 1e-8, 1e-12], "tau": [[274, 247], [884, 602], [28, 12]]}
    walks = {"b": 0.01, "walks": walk_rows(taus), "scan": scan}
    (row,) = walks_shift(walks)
    claim, paper, ours, verdict = row
    spread = 100 * (max(taus.values()) / min(taus.values()) - 1)
    assert f"differ by {spread:.2g}%" in ours  # 3.2%, from the numbers given
    assert "15.97 (x = 1.001)" in ours and "15.48 (x = 1.01)" in ours
    assert f"{100 * (274 / 247 - 1):.2g}% at b = 0.0001" in ours
    assert f"a factor {884 / 602:.2g}" not in ours  # 1.47 is below 2: a percentage
    assert f"a factor {28 / 12:.2g} at b = 1e-12" in ours
    assert verdict.startswith("differs")
    assert "the largest that gives a factor 2 is b = 1e-12" in verdict
    scan_none = {**scan, "tau": [[274, 247], [884, 602], [20, 12]]}
    (row,) = walks_shift({**walks, "scan": scan_none})
    assert "not by a factor 2 for any scanned b (down to 1e-12)" in row[3]


def test_the_shifted_set_is_reported_beside_the_papers():
    shift = {1.1: 11.43, 1.5: 4.156, 2.0: 2.372}
    walks = {"b": 0.01, "walks": walk_rows({1.001: 15.97, 1.01: 15.48}), "shift": walk_rows(shift)}
    rows = walks_shift(walks)
    assert len(rows) == 2
    _, _, ours, verdict = rows[1]
    assert f"a spread of a factor {11.43 / 2.372:.2g}" in ours  # 4.8
    assert verdict.startswith("consistent (the curves shift right as x falls")
    rising = walk_rows({1.1: 2.0, 1.5: 4.0, 2.0: 11.0})  # slower at larger x: not the paper's
    assert walks_shift({**walks, "shift": rising})[1][3].startswith("differs")
    table = comparison_rows([result("walks", walks)])
    assert [r["quantity"] for r in table if r["quantity"].startswith("caged walks against x")] == [
        "caged walks against x (the scene's x)",
        "caged walks against x (x further apart, same b)",
    ]


def test_without_a_shifted_set_the_caging_table_says_where_the_shift_is():
    walks = {"b": 0.01, "walks": walk_rows({1.001: 15.97, 1.01: 15.48})}
    xs = np.linspace(0.5, 2.5, 41)
    caging = {"x_sgr": xs, "tau_sgr": {"0.01": 10.0 / (xs - 0.4)}}
    (row,) = walks_shift(walks, caging)
    assert row[3].startswith("differs")
    assert f"{10 / 0.7:.3g} (x = 1.10)" in row[3] and "x = 2.00" in row[3]
    apart = {"b": 0.01, "walks": walk_rows({1.1: 155.0, 2.0: 9.5})}
    assert walks_shift(apart, caging)[0][3].startswith("consistent")


def test_the_walks_statements_follow_the_stage_that_computed_them():
    from intercalate.scene.stages import Result
    from intercalate.scene.stages.migration import stage_walks

    params = {
        "x": [1.001, 1.01],
        "b": 0.01,
        "tracks": 8,
        "frames": 200,
        "cage_size": 0.1,
        "seed": 0,
        "shift_x": [1.2, 2.0],
        "scan_b": [1e-3],
    }
    ctx = SimpleNamespace(log=lambda msg: None)
    r = stage_walks(params, [Result({"kind": "exponential", "eps0": 1.0})], ctx)
    v = r.value
    assert set(v["walks"]) == {"1.001", "1.01"} and set(v["shift"]) == {"1.2", "2.0"}
    t_lo, t_hi = v["scan"]["tau"][0]
    assert t_lo > t_hi > v["walks"]["1.01"]["tau"]  # smaller b: slower, and x -> 1: slower
    rows = walks_shift(v)
    taus = [v["walks"][k]["tau"] for k in ("1.001", "1.01")]
    assert f"differ by {100 * (max(taus) / min(taus) - 1):.2g}%" in rows[0][2]
    s = v["shift"]["1.2"]["tau"] / v["shift"]["2.0"]["tau"]
    assert f"a factor {s:.2g}" in rows[1][2]
    assert rows[1][3].startswith("consistent") == (s >= 2)
    for row in list(v["walks"].values()) + list(v["shift"].values()):
        assert row["time"].shape == row["msd"].shape == row["msd_exact"].shape
    assert r.files["figures/fig4cd_walks.png"].startswith(b"\x89PNG")
