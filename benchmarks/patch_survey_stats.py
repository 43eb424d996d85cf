"""Summary of a local-patch survey store: how many edges went to the whole tissue, and the CPU
time per barrier from the rows' ``cpu_seconds`` (docs/guide/patch_survey_4096.txt).

Usage::

    python benchmarks/patch_survey_stats.py STORE.sqlite
"""

import json
import sqlite3
import sys


def main(path: str) -> None:
    db = sqlite3.connect(path)
    rows = db.execute("select cpu_seconds, seconds, extra, status from transitions").fetchall()
    n = len(rows)
    whole = [r for r in rows if json.loads(r[2]).get("local_whole")]
    patch = [r for r in rows if not json.loads(r[2]).get("local_whole")]
    cpu = sum(r[0] for r in rows)
    print(f"rows {n}, failed {sum(r[3] == 'failed' for r in rows)}")
    w_cpu = sum(r[0] for r in whole)
    print(
        f"whole tissue: {len(whole)} of {n} ({100 * len(whole) / n:.1f}%), "
        f"mean {w_cpu / len(whole):.2f} CPU s, {100 * w_cpu / cpu:.0f}% of the CPU time"
    )
    print(f"patches: {len(patch)}, mean {sum(r[0] for r in patch) / len(patch):.3f} CPU s")
    print(f"all: {cpu:.1f} CPU s, mean {cpu / n:.3f} CPU s a barrier")
    print(f"12288 edges at that mean on 2 cores: {12288 * cpu / n / 2 / 3600:.2f} h")


if __name__ == "__main__":
    main(sys.argv[1])
