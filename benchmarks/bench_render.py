"""Seconds per exported snapshot and per rendered frame, for N = 64 and N = 1024 cells.

    .venv/bin/python benchmarks/bench_render.py            # N = 64 and 1024
    .venv/bin/python benchmarks/bench_render.py --cells 64 --repeat 5 --json out/bench.json

For each N: a relaxed periodic Voronoi tissue and a short T1 path on its edge 0 (K = 4, so
9 snapshots), then

* ``export``: ``io.write_path`` of the whole path (one ``.vtu`` with every array per
  snapshot, the ``.pvd`` and the CSV), per snapshot;
* ``read``: ``io.read_snapshot`` of one snapshot (rebuilds and checks the tiling);
* ``tissue frame``: one 800 x 800 PNG-sized render of a snapshot (plotter kept open, as a
  movie does; reading the file included);
* ``movie frame``: one composed 960 x 540 frame (tissue + energy trace with its marker);
* ``gif`` / ``mp4``: encoding, per frame.

Times are the median over ``--repeat`` runs. The simulation itself is not timed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time


def _median_time(fn, repeat: int) -> float:
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def bench(n_cells: int, repeat: int, workdir: str) -> dict:
    from intercalate import io
    from intercalate.energy import VertexModel
    from intercalate.generate import voronoi_tissue
    from intercalate.minimize import Minimizer
    from intercalate.render import backend
    from intercalate.render.movie import PathFrames, write_movie
    from intercalate.render.tissue import Style, TissueScene

    model = VertexModel(kappa=1.0, p0=3.722)
    tissue = Minimizer(model).relax(voronoi_tissue(n_cells, seed=1)).tissue
    from intercalate.transition import T1Path

    res = T1Path(model, K=4).run(tissue, 0)
    n = len(res.states)
    d = os.path.join(workdir, f"n{n_cells}")
    out = {"n_cells": n_cells, "snapshots": n}

    files = None

    def export():
        nonlocal files
        files = io.write_path(os.path.join(d, "t1.pvd"), res, model)

    out["export_s_per_snapshot"] = _median_time(export, repeat) / n
    out["vtu_bytes_per_snapshot"] = os.path.getsize(files.snapshots[0])
    out["read_s_per_snapshot"] = _median_time(lambda: io.read_snapshot(files.snapshots[1]), repeat)
    out["backend"] = backend.ensure_offscreen().window_class

    with TissueScene((800, 800)) as scene:
        scene.draw(files.snapshots[0])  # warm-up: first render compiles the shaders
        st = Style(size=(800, 800))
        out["tissue_frame_s"] = _median_time(
            lambda: scene.draw(io.read_snapshot(files.snapshots[1]), st), repeat
        )

    series = io.read_path(files.pvd)
    with PathFrames(series, (960, 540)) as pf:
        pf.frame(0)
        out["movie_frame_s"] = _median_time(lambda: pf.frame(n // 2), repeat)
        frames = [pf.frame(i) for i in range(n)]
    out["gif_s_per_frame"] = (
        _median_time(lambda: write_movie(os.path.join(d, "t1.gif"), frames, 8), repeat) / n
    )
    out["mp4_s_per_frame"] = (
        _median_time(lambda: write_movie(os.path.join(d, "t1.mp4"), frames, 8), repeat) / n
    )
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="Render and export timings.")
    p.add_argument("--cells", type=int, nargs="+", default=[64, 1024])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--json", default=None, help="also write the numbers here")
    args = p.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-render-") as tmp:
        for n in args.cells:
            rows.append(bench(n, args.repeat, tmp))
    cols = [
        ("export_s_per_snapshot", "export/snap"),
        ("read_s_per_snapshot", "read/snap"),
        ("tissue_frame_s", "tissue frame"),
        ("movie_frame_s", "movie frame"),
        ("gif_s_per_frame", "gif/frame"),
        ("mp4_s_per_frame", "mp4/frame"),
    ]
    print(f"{'N':>6} " + " ".join(f"{h:>13}" for _, h in cols) + "   (seconds)")
    for r in rows:
        print(f"{r['n_cells']:>6} " + " ".join(f"{r[k]:>13.4f}" for k, _ in cols))
    print(
        f"window: {rows[0]['backend']}; {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores, python {platform.python_version()}"
    )
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
