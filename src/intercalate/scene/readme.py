"""The README's numbers, generated from one run of the paper scene (never typed by hand).

One command makes them::

    intercalate run -o out                              # the paper scene (= make run)
    python -m intercalate.scene.readme out --write      # numbers -> JSON -> the page's block

:func:`collect` reads the run's data files (``data/statistics.json``,
``data/figS1_aboav_weaire.json``, ``data/fig1_path.json``), the same values the report prints,
and keeps them in ``docs/guide/paper_results.json``. :func:`render` turns that JSON into the
Markdown table between the markers ``<!-- generated: paper-results ... -->`` and
``<!-- end: paper-results -->`` of ``docs/guide/paper.md`` (the README's side-by-side
page); :func:`update_readme` replaces the block. The test suite checks that the block is
exactly ``render`` of the committed JSON, and that the report quotes the same numbers, so the
page cannot drift from the results it cites. Numbers are rounded as the report rounds
them (:func:`fmt`), so the two agree digit for digit.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .report import aboav_a_error

__all__ = [
    "BEGIN",
    "DYNAMICS_BEGIN",
    "DYNAMICS_END",
    "END",
    "RIGIDITY_BEGIN",
    "RIGIDITY_END",
    "collect",
    "dynamics_numbers",
    "fmt",
    "main",
    "render",
    "render_dynamics",
    "render_rigidity",
    "render_rigidity_summary",
    "update_readme",
    "update_rigidity_page",
]

BEGIN = "<!-- generated: paper-results (python -m intercalate.scene.readme OUT --write) -->"
END = "<!-- end: paper-results -->"
DYNAMICS_BEGIN = (
    "<!-- generated: dynamics-results (python -m intercalate.scene.readme --dynamics "
    "docs/guide/dynamics_data --write) -->"
)
DYNAMICS_END = "<!-- end: dynamics-results -->"

#: The paper's values that the table quotes (Bi, Lopez, Schwarz, Manning, Soft Matter 2014).
PAPER_C = 1.18


def fmt(x: Any, spec: str = ".3g") -> str:
    """A number as the report prints it (``-`` for a missing or non-finite value).

    Examples
    --------
    >>> fmt(1.55512, ".3f"), fmt(None), fmt(0.10254)
    ('1.555', '-', '0.103')
    """
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "-"
    return format(v, spec) if math.isfinite(v) else "-"


def _load(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(
            f"{path}: missing; run the paper scene first (intercalate run -o {path.parent.parent})"
        ) from None


def collect(out: str | Path) -> dict:
    """The README's numbers from the output folder of a paper-scene run.

    Parameters
    ----------
    out : path
        The folder ``intercalate run -o OUT`` wrote.

    Returns
    -------
    dict
        Plain JSON data: ``statistics`` (the statistics stage's summary, as the report
        reads it), ``aboav_weaire`` (Fig. S1's numbers) and ``path`` (Fig. 1's path).
    """
    out = Path(out)
    stats = _load(out / "data" / "statistics.json")
    aw = _load(out / "data" / "figS1_aboav_weaire.json")
    path = _load(out / "data" / "fig1_path.json")
    keep_path = {k: path[k] for k in ("seed", "edge", "barrier", "protocol_barrier") if k in path}
    return {
        "source": "intercalate run (the paper scene); python -m intercalate.scene.readme",
        "statistics": stats,
        "aboav_weaire": {
            k: aw[k] for k in ("a", "a_se", "a_per_tissue", "mu2", "mu2_fit", "cells") if k in aw
        },
        "path": keep_path,
    }


def _qs_means(qs: Mapping) -> str:
    parts = [
        f"{q:d}: {fmt(m)}"
        for q, m, n in zip(qs["q"], qs["mean"], qs["count"], strict=True)
        if n and -3 <= q <= 2
    ]
    return ", ".join(parts)


def render(numbers: Mapping) -> str:
    """The Markdown table of the README (without the markers) from :func:`collect` output."""
    s = numbers["statistics"]
    aw = numbers["aboav_weaire"]
    lo, hi = s["c_ci"]
    n_paths = s.get("n_paths") or 0
    flagged = s.get("n_flagged")
    frac = f" ({fmt(100 * flagged / n_paths, '.0f')}%)" if flagged is not None and n_paths else ""
    tail = s["u_min"] / s["mean_du"] if s.get("mean_du") else None
    a_se, a_how = aboav_a_error(aw)
    rows = [
        "| | paper | ours (the paper scene: 6 tissues of 64 cells) |",
        "|---|---|---|",
        f"| fit `rho ~ exp(-c du/<du>)`: c | {PAPER_C} | {fmt(s['c'], '.3f')} "
        f"[{fmt(lo, '.3f')}, {fmt(hi, '.3f')}] ({s['n_valid']} barriers, {s['n_tail']} in "
        f"the tail above {fmt(tail, '.2f')} <du>) |",
        f"| mean saddle barrier `<du>` (kappa = 1, p0 = 3.722) | | {fmt(s['mean_du'], '.4f')} |",
        "| `<du>` by Q_S | falls, ~0 at Q_S = 2 | "
        f"{_qs_means(s['qs'])} (Spearman rho = {fmt(s['spearman'], '.2f')}) |",
        f"| Aboav-Weaire `a`, `mu2` | holds | a = {fmt(aw['a'], '.2f')} +- "
        f"{fmt(a_se, '.2f')} ({a_how}), mu2 = {fmt(aw['mu2_fit'], '.2f')} (measured "
        f"{fmt(aw['mu2'], '.2f')}), {aw['cells']} cells |",
        f"| edge lengths | Gaussian | mean {fmt(s['L_mean'])}, s.d. {fmt(s['L_std'])}, "
        f"skewness {fmt(s['L_skewness'], '.2f')}; Anderson-Darling p = "
        f"{fmt(s['L_ad_pvalue'])} |",
        f"| du against L | quadratic | log-log exponent {fmt(s['length_exponent'], '.2f')} "
        f"+- {fmt(s['length_exponent_se'], '.2f')} |",
        f"| paths on which another edge closed (`flagged`) | | {flagged} of {n_paths}{frac} |",
    ]
    if s.get("c_clean") is not None:
        c1, c2 = s["c_clean_ci"]
        rows.append(
            f"| c over the clean (unflagged) paths | | {fmt(s['c_clean'], '.3f')} "
            f"[{fmt(c1, '.3f')}, {fmt(c2, '.3f')}] ({s['n_clean']} paths, `<du>` "
            f"{fmt(s.get('mean_du_clean'), '.4f')}) |"
        )
    return "\n".join(rows) + "\n"


def dynamics_numbers(kramers: Mapping, trap: Mapping) -> dict:
    """The README's dynamics numbers from ``benchmarks/check_dynamics.py``'s JSON files.

    Parameters
    ----------
    kramers : mapping
        ``kramers.json``: the T1Path barriers (``barriers``) and, per edge (``per_edge``), the
        Arrhenius barrier, its standard error, the Kramers prefactor and the number of
        temperatures it was fitted from.
    trap : mapping
        ``trap.json``: per temperature (``thermal``) the measured caging time ``tau_cage``
        (and whether the run reached it) against the edge-trap and cell-trap predictions.

    Returns
    -------
    dict
        ``n_cells``; ``n_measurable`` (edges with an Arrhenius barrier from at least two
        temperatures) and ``n_within`` (of those, within 2 standard errors of the T1Path
        barrier); ``prefactor_ratio`` (largest over smallest fitted prefactor);
        ``edge_trap_orders`` (the smallest and largest ``log10(trap / tau_cage)`` of the edge
        traps over every temperature); ``cell_trap_factor`` (the largest factor between the
        cell-trap prediction and a reached ``tau_cage``) and ``cell_trap_T`` (the
        temperatures of those rows).

    Examples
    --------
    >>> k = {"n_cells": 4, "barriers": [0.1, 0.2], "per_edge": {"barrier": [0.11, 0.5],
    ...      "barrier_se": [0.01, 0.1], "prefactor": [0.1, 0.4], "n_temperatures": [2, 3]}}
    >>> t = {"thermal": [{"T": 0.02, "tau_cage": 10.0, "tau_cage_reached": True,
    ...      "trap_edge": 1e4, "trap_cell": 30.0}]}
    >>> d = dynamics_numbers(k, t)
    >>> d["n_within"], d["n_measurable"], d["prefactor_ratio"], d["edge_trap_orders"]
    (1, 2, 4.0, [3.0, 3.0])
    """
    per = kramers["per_edge"]
    du = np.asarray(kramers["barriers"], dtype=float)
    arr = np.asarray(per["barrier"], dtype=float)
    se = np.asarray(per["barrier_se"], dtype=float)
    nt = np.asarray(per["n_temperatures"])
    ok = (nt >= 2) & np.isfinite(arr) & np.isfinite(se)
    within = ok & (np.abs(arr - du) <= 2 * se)
    pref = np.asarray(per["prefactor"], dtype=float)
    pref = pref[ok & np.isfinite(pref) & (pref > 0)]
    rows = trap["thermal"]
    orders = [math.log10(r["trap_edge"] / r["tau_cage"]) for r in rows]
    reached = [r for r in rows if r.get("tau_cage_reached")]
    factors = [max(r["trap_cell"] / r["tau_cage"], r["tau_cage"] / r["trap_cell"]) for r in reached]
    return {
        "n_cells": kramers.get("n_cells"),
        "n_measurable": int(ok.sum()),
        "n_within": int(within.sum()),
        "prefactor_ratio": float(pref.max() / pref.min()) if pref.size else None,
        "edge_trap_orders": [min(orders), max(orders)] if orders else None,
        "cell_trap_factor": max(factors) if factors else None,
        "cell_trap_T": [min(r["T"] for r in reached), max(r["T"] for r in reached)]
        if reached
        else None,
    }


def render_dynamics(d: Mapping) -> str:
    """The README's dynamics sentence (without the markers) from :func:`dynamics_numbers`."""
    lo, hi = d["edge_trap_orders"]
    t_lo, t_hi = d["cell_trap_T"]
    return (
        "each edge's spontaneous T1 rate follows its own T1Path barrier\n"
        f"({d['n_within']} of {d['n_measurable']} measurable edges of a {d['n_cells']}-cell "
        "tissue within 2 standard errors),\n"
        f"but the Kramers prefactors differ {fmt(d['prefactor_ratio'], '.0f')}-fold between "
        "edges, and the paper's trap model\n"
        f"built from the tissue's barriers overestimates the caging time by {fmt(lo, '.0f')} "
        f"to {fmt(hi, '.0f')} orders of magnitude;\n"
        f"a cell-level trap model is within a factor of {math.ceil(d['cell_trap_factor'])} "
        f"at T = {fmt(t_lo)}-{fmt(t_hi)}\n"
    )


def update_readme(readme: str | Path, numbers: Mapping) -> bool:
    """Replace the generated block of ``readme`` with :func:`render` of ``numbers``.

    Returns
    -------
    bool
        Whether the file changed.

    Raises
    ------
    ValueError
        When the README has no (or a broken) generated block.
    """
    readme = Path(readme)
    text = readme.read_text()
    new = replace_block(text, render(numbers))
    if new != text:
        readme.write_text(new)
        return True
    return False


def generated_block(text: str, begin: str = BEGIN, end: str = END) -> str:
    """The text between the markers of ``text`` (a ValueError if they are missing)."""
    i, j = text.find(begin), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"no generated block ({begin} ... {end})")
    return text[i + len(begin) : j].strip("\n") + "\n"


def replace_block(text: str, block: str, begin: str = BEGIN, end: str = END) -> str:
    """``text`` with its generated block replaced by ``block``."""
    generated_block(text, begin, end)  # checks the markers
    i, j = text.find(begin), text.find(end)
    return text[: i + len(begin)] + "\n" + block + text[j:]


# --------------------------------------------------------------------------------------------
# the rigidity study's numbers (docs/guide/rigidity.md)
# --------------------------------------------------------------------------------------------

#: The command that writes the rigidity study's numbers and their block.
RIGIDITY_COMMAND = (
    "intercalate sweep --study sizes --no-compute --store STORE "
    "--json docs/guide/rigidity_sizes.json --page docs/guide/rigidity.md"
)
RIGIDITY_BEGIN = f"<!-- generated: rigidity-sizes ({RIGIDITY_COMMAND}) -->"
RIGIDITY_END = "<!-- end: rigidity-sizes -->"


def _ci(e: Mapping | None, spec: str = ".3f") -> tuple[str, str]:
    if not e or e.get("value") is None:
        return "-", ""
    lo, hi = e.get("ci") or (None, None)
    return fmt(e["value"], spec), f"{fmt(lo, spec)} .. {fmt(hi, spec)}"


def _paired_table(paired: Mapping) -> list[str]:
    """Markdown rows: per neighbouring pair, each size's paired difference of ``<du>``."""
    sizes = list(paired)

    def key(q):
        return (round(q["p0"][0], 6), round(q["p0"][1], 6))

    by = {n: {key(q): q for q in sep["pairs"]} for n, sep in paired.items()}
    keys = sorted({k for d in by.values() for k in d})
    head = " | ".join(f"N = {n}" for n in sizes)
    out = [
        "",
        "Per pair `a - b`: the mean of `du_b - du_a` over the paired contacts (its s.e. over "
        "tissues), its distance from zero in s.e., and the contacts paired of those wanted "
        "(the study's edges at either point; a contact is left out where the two cells share no "
        "edge at the other point, or a row there failed or was refused).",
        "",
        f"| pair | {head} |",
        "|---|" + "---:|" * len(sizes),
    ]
    for k in keys:
        cells = []
        for n in sizes:
            q = by[n].get(k)
            if q is None:
                cells.append("")
                continue
            z = "-" if q["z"] is None else f"{q['z']:.1f}"
            cells.append(
                f"{fmt(q['mean'], '.4f')} ({fmt(q['se'], '.4f')}), {z} s.e., "
                f"{q['n_matched']}/{q['n_wanted']}"
            )
        out.append(f"| {k[0]:.2f} - {k[1]:.2f} | " + " | ".join(cells) + " |")
    return out


def _sci(x: float) -> str:
    return f"{float(x):.0e}".replace("e-0", "e-").replace("e+0", "e")


def _left_out(r: Mapping) -> str:
    keys = ("n_uncertified", "n_relax_failed", "n_not_computed")
    if not any(k in r for k in keys):
        return ""
    return "/".join(str(int(r.get(k) or 0)) for k in keys)


def render_rigidity(report: Mapping) -> str:
    """The Markdown tables of the rigidity study from its report (``sizes_report`` JSON)."""
    pts = report["points"]
    sizes = list(pts)
    grid = sorted({r["p0"] for rows in pts.values() for r in rows})
    by = {n: {r["p0"]: r for r in rows} for n, rows in pts.items()}
    out = [
        "Shear modulus: rigid tissues / tissues with a certified `G`, `<G>` (s.e.), and the "
        "tissues left out: `G` not certified / relaxation failed / not yet computed.",
        "",
    ]
    out.append("| p0 | " + " | ".join(f"rigid N={n} | <G> N={n} | left out" for n in sizes) + " |")
    out.append("|---|" + "---|---|---|" * len(sizes))
    for p in grid:
        cells = []
        for n in sizes:
            r = by[n].get(p)
            left = "" if r is None else _left_out(r)
            if r is None or not r.get("n_G"):
                cells += ["", "", left]
                continue
            cells += [
                f"{r['n_rigid']}/{r['n_G']}",
                f"{fmt(r['mean_G'])} ({fmt(r['se_G'], '.1g')})",
                left,
            ]
        out.append(f"| {p:.2f} | " + " | ".join(cells) + " |")
    gaps = report.get("G_gap") or {}
    if gaps:
        tol = _sci(report.get("rigid_G_tol", 1e-8))
        parts = [
            f"N = {n}: {g['n_below']} of {g['n']} at or below {tol} (largest "
            f"{fmt(g['max_below'], '.2g')}), smallest above {fmt(g['min_above'], '.2g')}, "
            f"{g['n_decade_above']} within a decade above"
            for n, g in gaps.items()
        ]
        out += [
            "",
            f"Rigid means `G > {tol}`. The certified `G` of non-floppy tissues around it: "
            + "; ".join(parts)
            + ".",
        ]
    bsizes = [n for n in sizes if any(r.get("n_barriers") for r in pts[n])]
    if bsizes:
        out += [
            "",
            "Barriers: `<du>` (s.e. over tissues), the fraction of vanishing barriers `f0`, and "
            "the paths that failed / T1s refused (a four-fold end) / rows not yet computed.",
            "",
            "| p0 | "
            + " | ".join(f"<du> N={n} | f0 | failed/refused/missing" for n in bsizes)
            + " |",
            "|---|" + "---|---|---|" * len(bsizes),
        ]
        for p in grid:
            cells = []
            for n in bsizes:
                r = by[n].get(p)
                if r is None or not r.get("n_barriers"):
                    miss = "" if r is None else str(r.get("missing", ""))
                    cells += ["", "", f"-/-/{miss}" if miss else ""]
                    continue
                cells += [
                    f"{fmt(r['mean_du'], '.3g')} ({fmt(r['se_du'], '.1g')}, n={r['n_barriers']})",
                    fmt(r["frac_zero"], ".2f"),
                    f"{r['failed']}/{r['refused']}/{r['missing']}",
                ]
            out.append(f"| {p:.2f} | " + " | ".join(cells) + " |")
        seps = report.get("du_separation") or {}
        if seps:
            parts = []
            for n, sep in seps.items():
                weak = [f"{a:.2f}-{b:.2f}" for a, b, zz in sep["pairs"] if not zz > sep["z"]]
                parts.append(
                    f"N = {n}: {sep['n_separated']} of {sep['n_pairs']}"
                    + (f" (not: {', '.join(weak)})" if weak else "")
                )
            first = next(iter(seps.values()))
            lo, hi = first["window"]
            out += [
                "",
                f"Neighbouring points of `<du>` in [{lo:.2f}, {hi:.2f}] that differ by more than "
                f"{fmt(first['z'], 'g')} combined standard errors: " + "; ".join(parts) + ".",
            ]
        paired = report.get("du_paired") or {}
        if paired:
            parts = []
            for n, sep in paired.items():
                weak = [
                    f"{q['p0'][0]:.2f}-{q['p0'][1]:.2f}"
                    for q in sep["pairs"]
                    if q["z"] is None or not q["z"] > sep["z"]
                ]
                matched = sum(q["n_matched"] for q in sep["pairs"])
                wanted = sum(q["n_wanted"] for q in sep["pairs"])
                zs = [q["z"] for q in sep["pairs"] if q["z"] is not None]
                parts.append(
                    f"N = {n}: {sep['n_separated']} of {sep['n_pairs']}"
                    + (f", smallest {min(zs):.1f} s.e." if zs else "")
                    + f", {matched} of {wanted} contacts paired"
                    + (f" (not: {', '.join(weak)})" if weak else "")
                )
            first = next(iter(paired.values()))
            out += [
                "",
                "Paired: the same pairs told apart by the difference of the same cells' "
                "barriers at both points (mean difference beyond "
                f"{fmt(first['z'], 'g')} standard errors over tissues): " + "; ".join(parts) + ".",
            ]
            out += _paired_table(paired)
    out += ["", "| estimate of p0* | N | p0* | 95% interval |", "|---|---|---|---|"]
    out.append(f"| Bi, Lopez, Schwarz & Manning, Nat. Phys. 2015 | | {report['published']} | |")
    names = {
        "G_half": f"fraction rigid (G > {_sci(report.get('rigid_G_tol', 1e-8))}) = 1/2",
        "G_median": "median over tissues of where G -> 0",
        "du_fit": "fit `<du> = A (p0* - p0)^beta`, p0 in [3.70, 3.84]",
        "zero_half": "fraction of vanishing barriers = 1/2",
    }
    for key, label in names.items():
        for n in sizes:
            e = report["p0_star"].get(n, {}).get(key)
            if not e:
                continue
            v, ci = _ci(e)
            extra = f" (beta = {fmt(e['beta'], '.2f')})" if key == "du_fit" else ""
            out.append(f"| {label}{extra} | {n} | {v} | {ci} |")
    for c in report.get("crossings", []):
        v, ci = _ci(c)
        n1, n2 = c["sizes"]
        share = f"{fmt(100 * c['fraction'], '.0f')}% of replicates cross"
        out.append(f"| crossing of {c['observable']}(p0) | {n1} and {n2} | {v} | {ci} ({share}) |")
    for c in report.get("collapses", []):
        lo, hi = c["p0_star_ci"]
        alo, ahi = c["exponent_ci"]
        v = fmt(c["p0_star"], ".3f")
        if c.get("flat"):
            v = f"not located: a size's curve is constant where measured (best {v})"
        elif c.get("at_bound"):
            v = f"not located: best {v}, at the end of the search range"
        out.append(
            f"| collapse of {c['observable']} in (p0 - p0*) N^a, a = {fmt(c['exponent'], '.2f')} "
            f"[{fmt(alo, '.2f')}, {fmt(ahi, '.2f')}], misfit {fmt(c['quality'], '.2f')} "
            f"| {', '.join(map(str, c['sizes']))} | {v} "
            f"| {fmt(lo, '.3f')} .. {fmt(hi, '.3f')} |"
        )
    proto = report.get("protocol")
    if proto and proto.get("variants"):
        out += _protocol_rows(proto)
    return "\n".join(out) + "\n"


def _protocol_rows(proto: Mapping) -> list[str]:
    out = [
        "",
        "Protocol choices at N = 64 (the same seeds and edge ids in every variant).",
        "",
        "| variant | p0 | <du> (s.e., n) | f0 | failed/refused/missing | fraction rigid |",
        "|---|---|---|---|---|---|",
    ]
    for name, v in proto.get("variants", {}).items():
        for r in v["points"]:
            if not r.get("n_barriers"):
                continue
            out.append(
                f"| {name} | {r['p0']:.2f} | {fmt(r['mean_du'], '.3g')} "
                f"({fmt(r['se_du'], '.1g')}, n={r['n_barriers']}) | {fmt(r['frac_zero'], '.2f')} "
                f"| {r['failed']}/{r['refused']}/{r['missing']} | {fmt(r['frac_rigid'], '.2f')} |"
            )
    out += ["", "| variant | estimate of p0* | p0* | 95% interval |", "|---|---|---|---|"]
    for name, v in proto.get("variants", {}).items():
        for key, label in (("zero_half", "f0 = 1/2"), ("rigid_half", "fraction rigid = 1/2")):
            val, ci = _ci(v.get(key))
            out.append(f"| {name} | {label} | {val} | {ci} |")
    for key, label in (("mean_du", "saddle"), ("mean_du_protocol", "whole forced path")):
        e = proto.get("saddle_vs_path", {}).get(key)
        if e:
            val, ci = _ci(e)
            out.append(f"| barrier = {label} | {e['method']} | {val} | {ci} |")
    return out


RIGIDITY_SUMMARY_BEGIN = (
    f"<!-- generated: rigidity-summary ({RIGIDITY_COMMAND} --readme README.md) -->"
)
RIGIDITY_SUMMARY_END = "<!-- end: rigidity-summary -->"


def render_rigidity_summary(report: Mapping) -> str:
    """The README's lines on the rigidity study: ``p0*`` per size by both routes, and the
    rigid tissues of every size at the largest ``p0`` that two sizes share."""
    parts = []
    for key, label in (
        ("G_half", "shear modulus (half the tissues rigid)"),
        ("zero_half", "barriers (half of them vanish)"),
    ):
        got = []
        for n, est in report["p0_star"].items():
            e = est.get(key)
            if e and e.get("value") is not None:
                v, ci = _ci(e)
                got.append(f"{v} [{ci.replace(' .. ', ', ')}] at N = {n}")
        if got:
            parts.append(f"from the {label}: " + "; ".join(got))
    # the sizes side by side at the largest p0 that more than one size has reached
    have: dict[float, list[str]] = {}
    for n, rows in report["points"].items():
        for r in rows:
            if r.get("n_G"):
                have.setdefault(r["p0"], []).append(f"{r['n_rigid']}/{r['n_G']} at N = {n}")
    shared = [p for p, v in have.items() if len(v) > 1]
    text = "; ".join(parts) if parts else "no estimate yet"
    if shared:
        p = max(shared)
        text += f"; rigid tissues at p0 = {p:.2f}: " + ", ".join(have[p])
    pub = report["published"]
    return f"p0* {text} (95% bootstrap intervals over tissues; Bi et al. 2015: {pub}).\n"


def update_rigidity_page(page: str | Path, report: Mapping) -> bool:
    """Replace the rigidity block of ``page``; whether it changed.

    The tables (:func:`render_rigidity`) where the page has their markers, else the summary
    line (:func:`render_rigidity_summary`, the README's).
    """
    page = Path(page)
    text = page.read_text()
    if RIGIDITY_BEGIN in text:
        new = replace_block(text, render_rigidity(report), RIGIDITY_BEGIN, RIGIDITY_END)
    else:
        new = replace_block(
            text, render_rigidity_summary(report), RIGIDITY_SUMMARY_BEGIN, RIGIDITY_SUMMARY_END
        )
    if new != text:
        page.write_text(new)
        return True
    return False


def load_dynamics(folder: str | Path) -> dict:
    """:func:`dynamics_numbers` of the ``kramers.json`` and ``trap.json`` in ``folder``."""
    folder = Path(folder)
    k, t = (_load(folder / f"{name}.json") for name in ("kramers", "trap"))
    return dynamics_numbers(k, t)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m intercalate.scene.readme OUT [--write]``; the exit code."""
    p = argparse.ArgumentParser(
        prog="python -m intercalate.scene.readme",
        description="Print (or write into README.md) the README's table of paper-scene "
        "numbers, from the output folder of `intercalate run`, and keep them as JSON.",
    )
    p.add_argument("out", nargs="?", help="output folder of `intercalate run` (omit: use --json)")
    p.add_argument("--json", default="docs/guide/paper_results.json", help="the numbers (JSON)")
    p.add_argument(
        "--readme", default="docs/guide/paper.md", help="the page with the generated block"
    )
    p.add_argument("--write", action="store_true", help="write the JSON and the README block")
    p.add_argument(
        "--dynamics",
        metavar="DIR",
        help="instead: the dynamics sentence of README.md from DIR/kramers.json and "
        "DIR/trap.json (benchmarks/check_dynamics.py's output)",
    )
    p.add_argument(
        "--presets",
        metavar="PAGE",
        help="instead: rewrite the accuracy presets table of PAGE (docs/guide/scenes.md) "
        "from intercalate.presets.PRESETS",
    )
    args = p.parse_args(argv)
    try:
        if args.presets:
            from .schema import PRESETS_BEGIN, PRESETS_END, presets_markdown

            page = Path(args.presets)
            text = page.read_text()
            new = replace_block(text, presets_markdown(), PRESETS_BEGIN, PRESETS_END)
            page.write_text(new)
            print(f"{page}: {'updated' if new != text else 'unchanged'}")
            return 0
        if args.dynamics:
            block = render_dynamics(load_dynamics(args.dynamics))
            if args.write:
                readme = Path("README.md")
                text = readme.read_text()
                new = replace_block(text, block, DYNAMICS_BEGIN, DYNAMICS_END)
                readme.write_text(new)
                print(f"README.md: {'updated' if new != text else 'unchanged'}")
            else:
                print(block, end="")
            return 0
        if args.out:
            numbers = collect(args.out)
        else:
            numbers = json.loads(Path(args.json).read_text())
        if args.write:
            if args.out:
                Path(args.json).write_text(json.dumps(numbers, indent=1, sort_keys=True) + "\n")
            changed = update_readme(args.readme, numbers)
            print(f"{args.readme}: {'updated' if changed else 'unchanged'}; numbers in {args.json}")
        else:
            print(render(numbers), end="")
    except (OSError, ValueError, KeyError) as exc:
        print(f"intercalate: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
