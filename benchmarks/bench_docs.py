"""How long ``make docs`` takes after ``make run``: the whole build and each gallery script.

    .venv/bin/python benchmarks/bench_docs.py            # build, print the table
    .venv/bin/python benchmarks/bench_docs.py --write    # also the JSON and the README block

Runs the Makefile's sphinx command (``python -m sphinx -b html -j auto docs docs/_build/html``,
the gallery executed) from a clean ``docs/_build``, ``docs/gallery`` and ``docs/api`` (so every
script runs and every API page is generated: the first build of a fresh clone), with the
environment as it is (``INTERCALATE_CACHE`` names the scene cache that ``make run`` filled).
It records the wall time, the CPU time of the build's processes, the load average before and
after (the machine is shared: the load says what else was running) and each gallery script's
own time (sphinx-gallery's "Total running time of the script" on its page).

``--write`` keeps the numbers in ``docs/guide/docs_build.json`` and writes the README's
block between :data:`BEGIN` and :data:`END` from them (:func:`render`);
``tests/test_readme.py`` checks that the block is exactly ``render`` of the committed JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
JSON = ROOT / "docs" / "guide" / "docs_build.json"
README = ROOT / "README.md"
BEGIN = "<!-- generated: docs-build (python benchmarks/bench_docs.py --write) -->"
END = "<!-- end: docs-build -->"
TIME_RE = re.compile(
    r"\*\*Total running time of the script:\*\*\s*\(\s*(\d+)\s*minutes\s*([\d.]+)\s*seconds\)"
)


def minutes(seconds: float) -> str:
    """``372.4`` -> ``"6 min 12 s"``; under a minute, ``"41 s"``."""
    s = int(round(seconds))
    return f"{s // 60} min {s % 60} s" if s >= 60 else f"{s} s"


def script_times(gallery: Path) -> dict[str, float]:
    """Seconds of each executed gallery script, from its generated page."""
    out = {}
    for page in sorted(gallery.glob("plot_*.rst")):
        m = TIME_RE.search(page.read_text())
        if m:
            out[page.stem] = 60 * int(m.group(1)) + float(m.group(2))
    return out


def build(clean: bool = True) -> dict:
    """Run the sphinx build; return the measurements (plain JSON data)."""
    docs = ROOT / "docs"
    if clean:
        for d in ("_build", "gallery", "api"):
            shutil.rmtree(docs / d, ignore_errors=True)
    cmd = [sys.executable, "-m", "sphinx", "-b", "html", "-j", "auto", "-q", "docs"]
    cmd.append("docs/_build/html")
    load0 = os.getloadavg()
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    rc = subprocess.run(cmd, cwd=ROOT).returncode
    wall = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    load1 = os.getloadavg()
    if rc != 0:
        raise SystemExit(f"bench_docs: the sphinx build stopped with exit code {rc}")
    scripts = script_times(docs / "gallery")
    every = sorted(p.stem for p in (ROOT / "gallery").glob("plot_*.py"))
    return {
        "untimed": [k for k in every if k not in scripts],
        "command": " ".join(["python"] + cmd[1:]),
        "clean": clean,
        "wall_s": round(wall, 1),
        "cpu_s": round((cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime), 1),
        "load_before": [round(x, 2) for x in load0],
        "load_after": [round(x, 2) for x in load1],
        "cores": os.cpu_count(),
        "scene_cache": os.environ.get("INTERCALATE_CACHE", "(default)"),
        "scripts": {k: round(v, 1) for k, v in scripts.items()},
    }


def render(n: dict) -> str:
    """The README's paragraph (without the markers) from :func:`build` output."""
    scripts = n["scripts"]
    slow = sorted(scripts.items(), key=lambda kv: -kv[1])[:3]
    total = sum(scripts.values())
    untimed = n.get("untimed", [])
    return (
        f"After `make run`, a first `make docs` (clean, every gallery script run, every API page "
        f"generated) took {minutes(n['wall_s'])} of wall time and {minutes(n['cpu_s'])} of CPU "
        f"time on {n['cores']} cores at a load average of {n['load_before'][0]:.1f} before and "
        f"{n['load_after'][0]:.1f} after (other jobs were running). The gallery scripts' own "
        f"times add up to {minutes(total)} ({len(scripts)} timed"
        + (
            f"; {len(untimed)} not timed: under a second, or not run without their sweep store"
            if untimed
            else ""
        )
        + "); the longest: "
        + ", ".join(f"`{k}` {minutes(v)}" for k, v in slow)
        + ". The rest is the API reference and the HTML. The heavy scripts read the scene "
        "cache `make run` filled, or rows embedded in "
        "`gallery/data/` (locality, shear modulus); sphinx-gallery re-runs only the scripts "
        "that changed, so a second `make docs` costs the HTML build alone. Measured by "
        "`python benchmarks/bench_docs.py --write`, which keeps the numbers in "
        "`docs/guide/docs_build.json`."
    )


def generated_block(text: str) -> str | None:
    """The text between the README's markers, or None."""
    if BEGIN not in text or END not in text:
        return None
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip("\n")


def update_readme(n: dict, path: Path = README) -> None:
    """Replace the README's block with :func:`render` of ``n``."""
    text = path.read_text()
    if generated_block(text) is None:
        raise SystemExit(f"bench_docs: {path} has no block between {BEGIN!r} and {END!r}")
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    path.write_text(f"{head}{BEGIN}\n{render(n)}\n{END}{tail}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--write", action="store_true", help="write the JSON and the README block")
    p.add_argument("--no-clean", action="store_true", help="keep docs/_build, docs/gallery")
    p.add_argument(
        "--render-only",
        action="store_true",
        help="no build: rewrite the README block from the committed JSON",
    )
    args = p.parse_args(argv)
    if args.render_only:
        update_readme(json.loads(JSON.read_text()))
        return 0
    n = build(clean=not args.no_clean)
    print(f"{n['command']}: wall {minutes(n['wall_s'])}, CPU {minutes(n['cpu_s'])}")
    print(f"load average before {n['load_before']}, after {n['load_after']}")
    print("| script | s |")
    print("|---|---:|")
    for k, v in sorted(n["scripts"].items(), key=lambda kv: -kv[1]):
        print(f"| {k} | {v:.1f} |")
    if args.write:
        JSON.write_text(json.dumps(n, indent=1) + "\n")
        update_readme(n)
        print(f"wrote {JSON.relative_to(ROOT)} and the block of {README.name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
