"""Summary of a local-patch survey store: how many edges came from patches (directly, or after
fragile patch paths grew the patch) and how many went to the whole tissue, with the CPU time
per barrier from the rows' ``cpu_seconds`` (docs/guide/patch_survey_4096.txt).

Usage::

    python benchmarks/patch_survey_stats.py STORE.sqlite [--edges 12288] [--against OLD.sqlite]

``--edges``: the tissue's number of edges, for the projected time of all of them when the
store holds fewer rows (an interrupted survey). ``--against``: another store of the same
survey (an earlier run): the barriers of the edges both hold, compared, grouped by how the
other store computed them (patches, or the whole tissue, which is exact).
"""

import argparse
import json
import sqlite3


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store")
    ap.add_argument("--edges", type=int, default=None, help="edges of the tissue")
    ap.add_argument("--against", default=None, help="an earlier store of the same survey")
    args = ap.parse_args(argv)
    db = sqlite3.connect(args.store)
    rows = db.execute("select cpu_seconds, extra, status from transitions").fetchall()
    n = len(rows)
    extra = [json.loads(r[1]) for r in rows]
    cpu = sum(r[0] for r in rows)
    print(f"rows {n}, failed {sum(r[2] == 'failed' for r in rows)}")
    groups = {
        "whole tissue": [i for i, x in enumerate(extra) if x.get("local_whole")],
        "patches after fragile patch paths": [
            i
            for i, x in enumerate(extra)
            if not x.get("local_whole") and x.get("local_reason", "").startswith("ok after")
        ],
        "patches at once": [
            i
            for i, x in enumerate(extra)
            if not x.get("local_whole") and x.get("local_reason") == "ok"
        ],
    }
    for name, idx in groups.items():
        c = sum(rows[i][0] for i in idx)
        mean = f"mean {c / len(idx):.3f} CPU s" if idx else "-"
        print(
            f"{name}: {len(idx)} of {n} ({100 * len(idx) / n:.1f}%), {mean}, "
            f"{100 * c / cpu:.0f}% of the CPU time"
        )
    rings = [x.get("local_rings") for x in extra if not x.get("local_whole")]
    if rings:
        print(f"rings of the patch results: {min(rings)} to {max(rings)}")
    print(f"all: {cpu:.1f} CPU s, mean {cpu / n:.3f} CPU s a barrier")
    if args.edges and args.edges != n:
        print(
            f"{args.edges} edges at that mean on 2 cores: {args.edges * cpu / n / 2 / 3600:.2f} h"
        )
    if args.against:
        _compare(db, args.against)


def _compare(db, other: str) -> None:
    """The barriers of the edges both stores hold, by how the other store computed them."""
    db.execute("attach database ? as other", (other,))
    rows = db.execute(
        "select json_extract(o.extra, '$.local_whole'), n.barrier, o.barrier "
        "from transitions n join other.transitions o using (edge_id)"
    ).fetchall()
    print(f"against {other}: {len(rows)} edges in both")
    for whole, name in ((0, "patches there"), (1, "the whole tissue there")):
        pairs = [(a, b) for w, a, b in rows if bool(w) == bool(whole)]
        if pairs:
            rel = max(abs(a / b - 1) for a, b in pairs)
            same = sum(a == b for a, b in pairs)
            print(
                f"  {name}: {len(pairs)}, bitwise equal {same}, largest relative change {rel:.2g}"
            )


if __name__ == "__main__":
    main()
