"""Progress bar benchmark: the package's own bar against ``rich.progress`` (already installed).

Run: ``.venv/bin/python benchmarks/bench_progress.py [--updates 200000]``. Prints a table;
asserts nothing.

1. Import time of each after ``import intercalate`` (our bar's module file alone, not the
   survey package; a fresh interpreter per import, median of five).
2. CPU time per ``update()`` call, driving each to a terminal-like stream (redraws limited
   to ten a second by both) and to a log stream (a file: ours writes a line every 30 s,
   rich's non-terminal console renders once at the end).

A survey calls ``update`` once per finished transition (milliseconds to seconds of work
each), so the per-call cost matters only against that; the import time is paid by every
``intercalate`` command.
"""

from __future__ import annotations

import argparse
import io
import statistics
import subprocess
import sys
import time

from intercalate.survey import progress as progress_module
from intercalate.survey.progress import Progress


class FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


def import_seconds(module: str, repeat: int = 5) -> float:
    """Median seconds to import ``module`` (a file path: that file alone) after ``intercalate``."""
    if module.endswith(".py"):
        load = (
            "import importlib.util as u; s = u.spec_from_file_location('bar', "
            f"{module!r}); s.loader.exec_module(u.module_from_spec(s))"
        )
    else:
        load = f"import {module}"
    code = (
        f"import time, intercalate; t = time.perf_counter(); {load}; print(time.perf_counter() - t)"
    )
    runs = [
        float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout)
        for _ in range(repeat)
    ]
    return statistics.median(runs)


def ours(n: int, tty: bool) -> float:
    stream = FakeTTY() if tty else io.StringIO()
    bar = Progress(n, stream=stream, tty=tty)
    t = time.process_time()
    for _ in range(n):
        bar.update()
    bar.close()
    return (time.process_time() - t) / n


def theirs(n: int, tty: bool) -> float:
    from rich.console import Console
    from rich.progress import Progress as RichProgress

    stream = FakeTTY() if tty else io.StringIO()
    console = Console(file=stream, force_terminal=tty, width=100)
    t = time.process_time()
    with RichProgress(console=console, refresh_per_second=10) as bar:
        task = bar.add_task("survey", total=n)
        for _ in range(n):
            bar.update(task, advance=1)
    return (time.process_time() - t) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=200_000)
    n = ap.parse_args().updates
    rows = [
        (
            "intercalate.survey.progress",
            import_seconds(progress_module.__file__),
            ours(n, True),
            ours(n, False),
        ),
        ("rich.progress", import_seconds("rich.progress"), theirs(n, True), theirs(n, False)),
    ]
    print(f"{n} updates each; CPU time per update() call")
    print(f"{'bar':<30} {'import (ms)':>12} {'tty (us/call)':>14} {'log (us/call)':>14}")
    for name, imp, tty, log in rows:
        print(f"{name:<30} {1e3 * imp:12.1f} {1e6 * tty:14.2f} {1e6 * log:14.2f}")
    print(
        f"rich / ours: import {rows[1][1] / rows[0][1]:.1f}x, per call (tty) "
        f"{rows[1][2] / rows[0][2]:.1f}x, per call (log) {rows[1][3] / rows[0][3]:.1f}x"
    )


if __name__ == "__main__":
    main()
