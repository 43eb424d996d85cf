"""``intercalate sweep``: parameter sweeps and the predefined studies (p0, robustness).

Resumable: re-run the same command. See :class:`intercalate.survey.sweep.Sweep`.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ..survey.sweep import Sweep, SweepResult

__all__ = ["add_arguments", "main", "register", "run_from_args"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` subcommand to an ``argparse`` subparsers object."""
    p = sub.add_parser("sweep", help="parameter sweeps over many tissues (p0 rigidity, robustness)")
    add_arguments(p)
    p.set_defaults(func=run_from_args)


def _print_p0_report(results: Mapping[str, SweepResult], n_boot: int, file=sys.stdout):
    from ..analysis.rigidity_barriers import p0_report

    for r in results.values():
        print(r.sweep.describe(), file=file)
        print(r.text(), file=file)
    est = p0_report(results, n_boot=n_boot)
    for name, e in est.items():
        print(f"{name}: {e if e is not None else 'no estimate (no crossing or no fit)'}", file=file)
    return est


def _print_tail_report(name: str, result: SweepResult, n_boot: int, file=sys.stdout) -> list:
    from ..analysis.rigidity_barriers import tail_by_point

    rows = tail_by_point(result, n_boot=n_boot)
    print(f"{name}: the exponential tail at each point", file=file)
    for r in rows:
        if "error" in r:
            print(f"  {r['label']:<22} n={r['n']:>4}  {r['error']}", file=file)
            continue
        print(
            f"  {r['label']:<22} n={r['n']:>4} zeros={r['n_zero']:>3} <du>={r['mean_du']:.4f} "
            f"c={r['c']:.3f} [{r['c_ci'][0]:.3f}, {r['c_ci'][1]:.3f}] n_tail={r['n_tail']} "
            f"KS p={r['ks_p']:.2f}",
            file=file,
        )
    return rows


def add_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand's options to ``parser``."""
    p = parser
    p.add_argument(
        "--study",
        choices=["p0", "sizes", "protocol", "robustness"],
        default=None,
        help="run a predefined study: the p0 sweep at 64 and 256 cells with the p0* estimate; "
        "'sizes', the rigidity study at 64, 256 and 1024 cells (shear modulus and barriers, "
        "finite-size analysis); 'protocol', passive T1s and Poisson points against the "
        "reference at 64 cells (reported with --study sizes); or the robustness of c "
        "(kappa, p0, A0 spread, generation method, passive T1s)",
    )
    p.add_argument("--full", action="store_true", help="the issue-size p0 study (all edges)")
    p.add_argument(
        "--p0",
        default=None,
        help="with --study sizes or protocol: only these p0 values (e.g. 3.80,3.84 or "
        "3.78:3.88:0.02); "
        "their rows are the full study's, so a later full run reuses them",
    )
    p.add_argument(
        "--tissues",
        default=None,
        metavar="N=T,...",
        help="with --study sizes: tissues per size (default 64=40,256=20,1024=8; seeds "
        "1..T, so fewer tissues are a subset); with --study protocol: 64=T (default 20)",
    )
    p.add_argument(
        "--edges",
        default=None,
        metavar="N=K,...",
        help="with --study sizes: barrier edges per tissue per size (default 64=4,256=2,1024=1; "
        "the first K of each tissue's fixed edge permutation, so more extend the store; give "
        "the same option to the --no-compute run that writes the tables)",
    )
    p.add_argument(
        "--only",
        default=None,
        help="with --study: run only these of its sweeps (comma-separated names)",
    )
    p.add_argument(
        "--param",
        action="append",
        metavar="NAME=VALUES",
        help="swept parameter, e.g. p0=3.60:3.90:0.02,3.79 (repeatable: a grid)",
    )
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="fixed model parameter")
    p.add_argument("--cells", type=int, default=64, help="cells per tissue (default 64)")
    p.add_argument("--seeds", type=int, default=20, help="tissues per point (default 20)")
    p.add_argument("--method", default="rsa", help="rsa (default), poisson or honeycomb")
    p.add_argument(
        "--edges-per-tissue", type=int, default=None, help="edges per tissue (default all)"
    )
    p.add_argument("--setting", action="append", metavar="NAME=VALUE", help="survey setting")
    p.add_argument("--store", default="sweep.sqlite", help="SQLite store (default sweep.sqlite)")
    p.add_argument("-j", "--jobs", type=int, default=None, help="local processes")
    p.add_argument("--executor", default=None, help="processes, serial, dask or tcp://host:port")
    p.add_argument("--chunk-size", type=int, default=8)
    p.add_argument("--no-compute", action="store_true", help="only summarise the store")
    p.add_argument(
        "--verify",
        type=int,
        default=None,
        metavar="K",
        help="with --study sizes or protocol: recompute K randomly drawn stored barrier rows "
        "of each selected sweep with this code and report what moved (nothing is stored; "
        "exit 1 if a row moved)",
    )
    p.add_argument(
        "--verify-rtol",
        type=float,
        default=1e-9,
        help="relative change of a barrier up to which --verify calls a row close (1e-9)",
    )
    p.add_argument("--verify-seed", type=int, default=0, help="seed of the --verify draw (0)")
    p.add_argument(
        "--retry-failed", action="store_true", help="compute again the rows stored as failed"
    )
    p.add_argument("--n-boot", type=int, default=500, help="bootstrap replicates (default 500)")
    p.add_argument("--json", default=None, help="write the point summaries to this JSON file")
    p.add_argument(
        "--page",
        default=None,
        help="with --study sizes: rewrite the generated block of this page (rigidity.md)",
    )
    p.add_argument(
        "--readme", default=None, help="with --study sizes: rewrite the README's summary line"
    )
    p.add_argument(
        "--figure",
        default=None,
        help="with --study sizes: write the figure (PNG), and beside it NAME_paired.png",
    )
    p.add_argument("-q", "--quiet", action="store_true")
    return p


def _sizes(text: str | None, option: str, what: str = "TISSUES") -> dict[int, int] | None:
    """``"64=40,256=20"`` -> ``{64: 40, 256: 20}`` (None for None); a bad item is an error."""
    if text is None:
        return None
    out = {}
    for item in text.split(","):
        n, eq, t = item.partition("=")
        try:
            out[int(n)] = int(t)
        except ValueError:
            raise ValueError(f"{option}: {item!r} is not N={what} (e.g. 64=40)") from None
        if not eq or out[int(n)] < 1:
            raise ValueError(f"{option}: {item!r} is not N={what} with {what} >= 1")
    return out


def _paired_rows(name: str, sweep: Sweep, args: argparse.Namespace, kw: Mapping) -> SweepResult:
    """Compute (unless ``--no-compute``) the rows that pair the study's edges across
    neighbouring points, and read every stored row of the sweep."""
    from ..survey.pairing import completion_edges

    if not args.no_compute:
        extra, counts = completion_edges(sweep, args.store, progress=not args.quiet)
        print(
            f"{name}: pairing neighbouring points: {counts['wanted']} contacts without a row at "
            f"the neighbour, {counts['edges']} to compute, {counts['lost']} lost there, "
            f"{counts['unrelaxed']} in unrelaxed tissues",
            flush=True,
        )
        if extra:
            sweep.with_extra_edges(extra).run(args.store, **kw)
    return sweep.collect(args.store, every_row=True)


def _verify(study: Mapping[str, Sweep], args: argparse.Namespace) -> int:
    """``--verify K``: recompute K stored rows of each barrier sweep; 1 if any moved."""
    from ..survey.verify import verify_rows

    if args.verify < 1:
        raise ValueError(f"--verify: K must be >= 1, got {args.verify}")
    moved = stored = 0
    for s in study.values():
        if s.edges_per_tissue == 0:
            continue  # tissue rows only
        r = verify_rows(
            s,
            args.store,
            args.verify,
            seed=args.verify_seed,
            rtol=args.verify_rtol,
            progress=not args.quiet,
        )
        print(r.text(), flush=True)
        moved += r.n_moved
        stored += r.n_stored
    if not stored:
        raise ValueError(f"--verify: {args.store} holds no barrier row of these sweeps")
    if moved:
        print(f"verify: {moved} rows moved beyond rel. {args.verify_rtol:g}", file=sys.stderr)
    return 1 if moved else 0


def _sizes_outputs(
    done: Mapping[str, SweepResult],
    args: argparse.Namespace,
    every: Mapping[str, SweepResult] | None = None,
) -> int:
    """The three-size study's report: printed; ``--json``, ``--page``, ``--figure``."""
    from ..analysis.rigidity_sizes import protocol_report, sizes_report
    from ..scene.readme import render_rigidity, update_rigidity_page
    from ..survey.studies import p0_protocol_study

    report = sizes_report(done, n_boot=args.n_boot, every=every)
    if "N64" in done:  # the protocol comparison, from what the store holds (never computed)
        proto = {k: s.collect(args.store) for k, s in p0_protocol_study().items()}
        report["protocol"] = protocol_report(proto, done["N64"], n_boot=args.n_boot)
    print(render_rigidity(report), end="")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"command": " ".join(sys.argv), **report}, fh, indent=1)
            fh.write("\n")
    for page in (args.page, args.readme):
        if page:
            changed = update_rigidity_page(page, report)
            print(f"{page}: {'updated' if changed else 'unchanged'}")
    if args.figure:
        from ..render.figures.common import save_figure
        from ..render.figures.rigidity import figure_rigidity_paired, figure_rigidity_sizes

        save_figure(figure_rigidity_sizes(report), args.figure)
        print(f"figure: {args.figure}")
        if report.get("du_paired"):
            root, ext = os.path.splitext(args.figure)
            paired = f"{root}_paired{ext or '.png'}"
            save_figure(figure_rigidity_paired(report), paired)
            print(f"figure: {paired}")
    return 0


def _kv(items: Sequence[str] | None) -> dict[str, list]:
    from ..survey.sweep import parse_values

    out: dict[str, list] = {}
    for it in items or []:
        k, eq, v = it.partition("=")
        if not eq:
            raise SystemExit(f"expected NAME=VALUE, got {it!r}")
        out[k.strip()] = parse_values(v)
    return out


def select_sweeps(study: Mapping[str, Sweep], only: str | None) -> dict[str, Sweep]:
    """The sweeps of a study named in ``only`` (comma-separated; ``None``: all of them).

    Parameters
    ----------
    study : mapping of str to Sweep
    only : str or None

    Returns
    -------
    dict of str to Sweep

    Raises
    ------
    ValueError
        For a name the study does not have (the known names are listed).
    """
    if not only:
        return dict(study)
    names = [n.strip() for n in only.split(",") if n.strip()]
    unknown = [n for n in names if n not in study]
    if unknown or not names:
        raise ValueError(
            f"--only {only!r}: the study has no sweep {', '.join(unknown) or '(none given)'}; "
            f"its sweeps are {', '.join(study)}"
        )
    return {k: v for k, v in study.items() if k in names}


def run_from_args(args: argparse.Namespace) -> int:
    """Run the sweep (or study) described by :func:`add_arguments` options; the exit code."""
    from ..analysis.rigidity_barriers import estimate_p0_star
    from ..survey.studies import p0_protocol_study, p0_sizes_study, p0_study, robustness_study
    from ..survey.sweep import Sweep, parse_values

    if args.verify is not None and args.study not in ("sizes", "protocol"):
        raise ValueError("--verify works with --study sizes or --study protocol")
    executor = args.executor if args.executor is not None else args.jobs
    kw = dict(
        executor=executor,
        chunk_size=args.chunk_size,
        progress=not args.quiet,
        compute=not args.no_compute,
        retry_failed=args.retry_failed,
    )
    try:
        if args.study == "p0":
            study = p0_study(
                full=args.full,
                **(
                    {}
                    if args.edges_per_tissue is None
                    else {"edges_per_tissue": args.edges_per_tissue}
                ),
            )
            study = select_sweeps(study, args.only)
            done = {k: s.run(args.store, **kw) for k, s in study.items()}
            results = list(done.values())
            _print_p0_report(done, args.n_boot)
        elif args.study == "sizes":
            n_e = args.edges_per_tissue
            edges = {} if n_e is None else {64: n_e, 256: n_e, 1024: n_e}
            edges.update(_sizes(args.edges, "--edges", "EDGES") or {})
            study = p0_sizes_study(
                tissues=_sizes(args.tissues, "--tissues"),
                edges=edges or None,
                p0_values=None if args.p0 is None else parse_values(args.p0),
            )
            study = select_sweeps(study, args.only)
            if args.verify is not None:
                return _verify(study, args)
            done = {}
            for k, s in study.items():
                done[k] = s.run(args.store, **kw)
                print(s.describe(), flush=True)
                print(done[k].text(), flush=True)
            every = {
                k: _paired_rows(k, s, args, kw)
                for k, s in study.items()
                if s.selects_edges and s.edges_per_tissue != 0
            }
            return _sizes_outputs(done, args, every)
        elif args.study == "protocol":
            t = _sizes(args.tissues, "--tissues") or {}
            study = p0_protocol_study(
                tissues=t.get(64, 20),
                edges=2 if args.edges_per_tissue is None else args.edges_per_tissue,
                p0_values=None if args.p0 is None else parse_values(args.p0),
            )
            study = select_sweeps(study, args.only)
            if args.verify is not None:
                return _verify(study, args)
            for s in study.values():
                r = s.run(args.store, **kw)
                print(s.describe(), flush=True)
                print(r.text(), flush=True)
            return 0
        elif args.study == "robustness":
            results = []
            study = robustness_study(
                **(
                    {}
                    if args.edges_per_tissue is None
                    else {"edges_per_tissue": args.edges_per_tissue}
                )
            )
            study = select_sweeps(study, args.only)
            for name, s in study.items():
                r = s.run(args.store, **kw)
                results.append(r)
                _print_tail_report(name, r, args.n_boot)
        else:
            axes = _kv(args.param)
            if not axes:
                raise SystemExit("give --param NAME=VALUES or --study (see --help)")
            params = {k: v[0] for k, v in _kv(args.set).items()}
            settings = {k: v[0] for k, v in _kv(args.setting).items()}
            s = Sweep(
                axes,
                n_cells=args.cells,
                seeds=args.seeds,
                method=args.method,
                params=params,
                settings=settings or None,
                edges_per_tissue=args.edges_per_tissue,
            )
            results = [s.run(args.store, **kw)]
            print(s.describe())
            print(results[0].text())
            if "p0" in axes and len(axes) == 1 and len(axes["p0"]) >= 4:
                try:
                    for e in estimate_p0_star(results[0], n_boot=args.n_boot).values():
                        if e is not None:
                            print(e)
                except ValueError as exc:
                    print(f"no p0* estimate: {exc}")
    except KeyboardInterrupt:
        print(
            "interrupted: finished rows are stored; run the same command to resume", file=sys.stderr
        )
        return 130
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(
                [json.loads(json.dumps(r.records(), default=_jsonable)) for r in results],
                fh,
                indent=1,
            )
    return 0


def _jsonable(v):
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def main(argv: Sequence[str] | None = None) -> int:
    """``intercalate sweep ...``: run a sweep or a study; returns the exit code."""
    parser = argparse.ArgumentParser(
        prog="intercalate sweep",
        description="Parameter sweeps of T1 barriers (resumable: re-run the same command).",
    )
    add_arguments(parser)
    return run_from_args(parser.parse_args(argv))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
