"""The report of a scene run: Markdown and HTML with every figure and our numbers beside
the paper's.

:func:`build_report` is the ``report`` stage's work: it reads the results of the other
output stages (nothing else), so a report is cached and rebuilt exactly when one of them
changes. :func:`comparison_rows` makes the table "ours beside the paper's": for each claim of
Bi, Lopez, Schwarz & Manning (Soft Matter 10, 1885, 2014) that a stage measured, the claim,
our number and whether they agree (with the criterion used).
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = [
    "build_report",
    "comparison_rows",
    "local_lines",
    "aboav_a_error",
    "walks_shift",
    "data_uri",
    "scene_summary",
    "PAPER",
    "FIGURES",
]

#: The paper's numbers (``c`` from :data:`intercalate.analysis.paper.PAPER` when available).
PAPER = {
    "c": 1.18,
    "reference": "D. Bi, J. H. Lopez, J. M. Schwarz and M. L. Manning, Energy barriers and "
    "cell migration in densely packed tissues, Soft Matter 10, 1885 (2014)",
}
try:  # one place for the paper's numbers
    from ..analysis.paper import PAPER as _STAT_PAPER

    PAPER["c"] = float(_STAT_PAPER.get("c", PAPER["c"]))
except ImportError:  # pragma: no cover - the statistics module is optional here
    pass

#: Figures in the paper's order: (file name, label, caption).
FIGURES: list[tuple[str, str, str]] = [
    (
        "figures/fig1_tissue.png",
        "Fig. 1(a)",
        "the relaxed tissue, with the four cells of the "
        "T1 (E1, E2 share the edge; S1, S2 hold its ends)",
    ),
    (
        "figures/fig1_trace.png",
        "Fig. 1(b)",
        "energy along the T1 path against the signed edge length (negative before the flip)",
    ),
    ("figures/fig1_barrier_frame.png", "Fig. 1(c)", "the path at its barrier, with the trace"),
    ("figures/fig1_t1_path.gif", "Fig. 1(d)", "the T1 path (movie)"),
    ("figures/fig1_t1_path.mp4", "Fig. 1(d)", "the T1 path (movie)"),
    (
        "figures/fig2a_meanfield.png",
        "Fig. 2(a)",
        "T1 traces rescaled by their own barriers "
        "over the four-cell mean field (left); the mean barrier per Q_S against the mean field, "
        "even split and per edge (right)",
    ),
    (
        "figures/fig2b_barrier_density.png",
        "Fig. 2(b)",
        "density of du/<du> with the fitted exponential tail exp(-c du/<du>)",
    ),
    (
        "figures/fig2c_qs_barriers.png",
        "Fig. 2(c)",
        "p(Q_S, du/<du>), the mean barrier per "
        "Q_S = (6 - Z_S1) + (6 - Z_S2) and the mean field (red dotted)",
    ),
    (
        "figures/edge_lengths.png",
        "Edge lengths (the paper's text)",
        "edge lengths (the paper: Gaussian) and du against L (quadratic)",
    ),
    ("figures/figS1_aboav_weaire.png", "Fig. S1", "the Aboav-Weaire law"),
    ("figures/fig4a_trap_correlation.png", "Fig. 4(a)", "trap-model correlation C(t)"),
    ("figures/fig4b_caging_time.png", "Fig. 4(b)", "caging time tau(x), trap and SGR-like models"),
    (
        "figures/fig4cd_walks.png",
        "Fig. 4(c), 4(d)",
        "MSD and non-Gaussian parameter of caged walks",
    ),
    ("figures/figS3_tau_contour.png", "Fig. S3", "log10 tau(x, b) of the SGR-like model"),
    ("figures/sweep.png", "sweep", "the swept parameter against <du> and c"),
]


def _taus(rows: Mapping | None) -> dict[float, float]:
    return {float(x): float(d["tau"]) for x, d in (rows or {}).items() if d.get("tau")}


def _spread_text(spread: float) -> str:
    """``a factor 4.8`` for a spread of 2 or more, else the percentage (``3.1%``)."""
    if not math.isfinite(spread):
        return "an infinite factor"
    return f"a factor {spread:.2g}" if spread >= 2 else f"{_f(100 * (spread - 1), '.2g')}%"


def walks_shift(walks: Mapping, caging: Mapping | None = None) -> list[tuple[str, str, str, str]]:
    """Rows (claim, paper, ours, verdict) for the shift of the caged walks with x.

    The walks' curves move with their caging times, so the spread ``max tau / min tau`` over
    a set's x says whether they can be told apart (a factor 2 or more). One row for the
    walks at the scene's x (with the caging times at those x for each scanned ``b``: how small
    ``b`` must be for them to shift) and one for the second set (``shift_x``, same ``b``).
    Without a second set, the caging-time stage's ``tau_sgr`` at the same ``b`` says where in
    x the curves would shift.
    """
    rows: list[tuple[str, str, str, str]] = []
    taus = _taus(walks.get("walks"))
    if len(taus) < 2:
        return rows
    b = walks.get("b")
    paper = "slower (shifted right) as x -> 1"

    def listing(t: Mapping[float, float]) -> str:
        return ", ".join(f"{_f(v, '.4g')} (x = {x:g})" for x, v in sorted(t.items()))

    spread = max(taus.values()) / min(taus.values())
    ours = f"at b = {_f(b)}: tau = {listing(taus)}; the caging times differ by " + _spread_text(
        spread
    )
    scan = walks.get("scan") or {}
    factor2 = None
    if scan.get("b"):
        parts = []
        for bb, (t_lo, t_hi) in zip(scan["b"], scan["tau"], strict=True):
            sp = max(t_lo, t_hi) / min(t_lo, t_hi)
            parts.append(f"{_spread_text(sp)} at b = {_f(bb)}")
            if sp >= 2 and (factor2 is None or bb > factor2):
                factor2 = bb
        xa, xb = scan["x"]
        ours += f"; between x = {xa:g} and {xb:g}: " + ", ".join(parts)
    if spread >= 2:
        verdict = "consistent (the curves shift with x)"
    else:
        verdict = (
            f"differs: the caging times differ by {_spread_text(spread)}, so the curves "
            "coincide (the ramp b, not x, sets tau this close to x = 1)"
        )
        if scan.get("b"):
            verdict += (
                f"; of the ramps scanned, the largest that gives a factor 2 is b = {_f(factor2)}"
                if factor2 is not None
                else f"; not by a factor 2 for any scanned b (down to {_f(min(scan['b']))})"
            )
    rows.append(("caged walks against x (the scene's x)", paper, ours, verdict))
    shift = _taus(walks.get("shift"))
    if len(shift) >= 2:
        sp = max(shift.values()) / min(shift.values())
        order = [shift[x] for x in sorted(shift)]
        falls = all(a > c for a, c in zip(order, order[1:], strict=False))
        rows.append(
            (
                "caged walks against x (x further apart, same b)",
                paper,
                f"at b = {_f(b)}: tau = {listing(shift)}; a spread of {_spread_text(sp)}",
                "consistent (the curves shift right as x falls: the lower panels of "
                "Fig. 4(c), 4(d))"
                if sp >= 2 and falls
                else f"differs (a spread of {_spread_text(sp)})",
            )
        )
        return rows
    tab = (caging or {}).get("tau_sgr") or {}
    key = next((kk for kk in tab if b is not None and math.isclose(float(kk), float(b))), None)
    if spread < 2 and key is not None and caging.get("x_sgr") is not None:
        xs = [float(x) for x in caging["x_sgr"]]
        ts = [float(t) for t in tab[key]]

        def at(x0):
            i = min(range(len(xs)), key=lambda j: abs(xs[j] - x0))
            return xs[i], ts[i]

        pts = [at(x0) for x0 in (1.1, 1.5, 2.0) if xs[0] <= x0 <= xs[-1]]
        if len(pts) >= 2:
            claim, paper_, ours_, verdict_ = rows[-1]
            rows[-1] = (
                claim,
                paper_,
                ours_,
                verdict_
                + "; at this b the shift appears for x further apart: tau = "
                + ", ".join(f"{_f(t, '.3g')} (x = {x:.2f})" for x, t in pts)
                + " (Fig. 4(b)); run them with --set 'outputs.walks.shift_x=[1.1, 1.5, 2.0]'",
            )
    return rows


def aboav_a_error(aw: Mapping) -> tuple[float | None, str]:
    """The error of the Aboav-Weaire ``a`` the report quotes, and what it is.

    The standard error over the tissues when there are at least 3 (the honest error, as in
    the detailed statistics table), else the pooled fit's standard error.
    """
    per = [float(x) for x in aw.get("a_per_tissue") or [] if x is not None and math.isfinite(x)]
    if len(per) >= 3:
        m = sum(per) / len(per)
        sd = math.sqrt(sum((x - m) ** 2 for x in per) / (len(per) - 1))
        return sd / math.sqrt(len(per)), f"s.e. over {len(per)} tissues"
    return aw.get("a_se"), "fit s.e."


def _f(x: Any, fmt: str = ".3g") -> str:
    if x is None:
        return "-"
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if not math.isfinite(v):
        return "inf" if v > 0 else "-"
    return format(v, fmt)


def _by_kind(inputs: Sequence) -> dict[str, list]:
    out: dict[str, list] = {}
    for r in inputs:
        out.setdefault(r.kind, []).append(r)
    return out


def comparison_rows(inputs: Sequence) -> list[dict]:
    """Rows ``{quantity, paper, ours, verdict, point}`` for every claim a stage measured."""
    k = _by_kind(inputs)
    rows: list[dict] = []

    def add(point, quantity, paper, ours, verdict):
        rows.append(
            {"point": point, "quantity": quantity, "paper": paper, "ours": ours, "verdict": verdict}
        )

    for r in k.get("statistics", []):
        s = r.value and r.value.get("summary")
        if not s:
            continue
        pt = r.point
        lo, hi = s["c_ci"]
        ok = lo is not None and hi is not None and lo <= PAPER["c"] <= hi
        add(
            pt,
            "barrier density, tail exp(-c du/<du>)",
            f"exponential, c = {PAPER['c']}",
            f"c = {_f(s['c'], '.3f')}, 95% interval [{_f(lo, '.3f')}, {_f(hi, '.3f')}] "
            f"({s['n_valid']} barriers, {s['n_tail']} in the tail above "
            f"{_f(s['u_min'] / s['mean_du'] if s['mean_du'] else None, '.2f')} <du>)",
            "consistent (1.18 inside the interval)"
            if ok
            else "differs (1.18 outside the interval)",
        )
        pref = s["preferred"]
        add(
            pt,
            "exponential, not a power law (unlike sheared foams)",
            "exponential",
            f"{pref.replace('_', ' ')} preferred (likelihood-ratio p = {_f(s['lr_pvalue'])}); "
            f"KS goodness of fit p = {_f(s['ks_pvalue'])}",
            "consistent" if pref == "exponential" else "differs",
        )
        rho, p = s["spearman"], s["spearman_pvalue"]
        falls = rho is not None and p is not None and rho < 0 and p < 0.05
        add(
            pt,
            "barriers against Q_S = (6 - Z_S1) + (6 - Z_S2)",
            "decrease with Q_S",
            f"Spearman rho = {_f(rho, '.2f')} (p = {_f(p, '.2g')}); group means "
            f"{'fall' if s['decreasing'] else 'do not fall strictly'}",
            "consistent (rho < 0, p < 0.05)" if falls else "not shown at this size",
        )
        q = s["qs"]
        if 2 in q["q"]:
            i = q["q"].index(2)
            ratio = q["mean_scaled"][i]
            add(
                pt,
                "barrier at Q_S = 2",
                "nearly vanishes",
                f"<du>(Q_S = 2) = {_f(q['mean'][i])} = {_f(ratio, '.2f')} <du> "
                f"({q['count'][i]} edges)",
                "consistent (< 0.25 <du>)"
                if ratio is not None and ratio < 0.25
                else "differs (>= 0.25 <du>)",
            )
        else:
            add(pt, "barrier at Q_S = 2", "nearly vanishes", "no edge with Q_S = 2", "-")
        if s.get("c_clean") is not None:
            c1, c2 = s["c_ci"], s["c_clean_ci"]
            overlap = None not in (*c1, *c2) and c1[0] <= c2[1] and c2[0] <= c1[1]
            add(
                pt,
                "passive T1s of other edges along the path",
                "do not change the results",
                f"c = {_f(s['c'], '.3f')} over all paths, {_f(s['c_clean'], '.3f')} over the "
                f"{s['n_clean']} clean single-T1 paths; "
                f"{_f(100 * (s['flagged_fraction'] or 0), '.0f')}% of paths have one",
                "consistent (intervals overlap)" if overlap else "differs",
            )
        e, se = s["length_exponent"], s["length_exponent_se"]
        if e is not None:
            near = se is not None and abs(e - 2) <= 3 * se
            add(
                pt,
                "du against the edge length L",
                "quadratic in L",
                f"log-log exponent {_f(e, '.2f')} +- {_f(se, '.2f')}",
                "consistent (within 3 s.e. of 2)" if near else "differs",
            )
        add(
            pt,
            "edge lengths",
            "Gaussian",
            f"mean {_f(s['L_mean'])}, s.d. {_f(s['L_std'])}, skewness "
            f"{_f(s['L_skewness'], '.2f')}; Anderson-Darling p = {_f(s['L_ad_pvalue'])}",
            "consistent" if (s["L_ad_pvalue"] or 0) > 0.01 else "not Gaussian at p < 0.01",
        )
    for r in k.get("aboav_weaire", []):
        v = r.value
        if not v:
            continue
        se, how = aboav_a_error(v)
        add(
            r.point,
            "Aboav-Weaire law n m(n) = (6 - a) n + 6a + mu2",
            "holds",
            f"a = {_f(v['a'], '.2f')} +- {_f(se, '.2f')} ({how}), mu2 = "
            f"{_f(v['mu2_fit'], '.2f')} (measured {_f(v['mu2'], '.2f')}), {v['cells']} cells",
            "consistent (fitted mu2 within 20% of measured)"
            if v["mu2"] and v["mu2_fit"] and abs(v["mu2_fit"] - v["mu2"]) <= 0.2 * v["mu2"]
            else "see Fig. S1",
        )
    for r in k.get("trap_correlation", []):
        v = r.value
        if not v:
            continue
        xs = sorted(v["tau"], key=float, reverse=True)
        taus = [v["tau"][x] for x in xs]
        grows = all(b > a for a, b in zip(taus, taus[1:], strict=False))
        add(
            r.point,
            "trap model: caging time as x = eps/eps0 -> 1+",
            "diverges (glass transition at x = 1)",
            "; ".join(f"x = {float(x):g}: tau = {_f(t)}" for x, t in zip(xs, taus, strict=True)),
            "consistent (tau grows as x falls)" if grows else "differs",
        )
    for r in k.get("caging_time", []):
        v = r.value
        if not v or not v.get("tau_sgr"):
            continue
        finite = all(all(math.isfinite(t) for t in tau) for tau in v["tau_sgr"].values())
        x0 = float(v["x_sgr"][0])
        add(
            r.point,
            "SGR-like model: directed motion b > 0",
            "keeps tau finite for every x",
            "; ".join(f"b = {b}: tau(x = {x0:g}) = {_f(t[0])}" for b, t in v["tau_sgr"].items())
            + (
                f"; at x = 1.1, tau ~ b^{_f(v['inset_slope'], '.2f')}" if "inset_slope" in v else ""
            ),
            "consistent" if finite else "differs",
        )
    caging = {r.point: r.value for r in k.get("caging_time", []) if r.value}
    for r in k.get("walks", []):
        v = r.value
        if not v:
            continue
        parts, ok = [], True
        for x, w in v["walks"].items():
            ratio = w["alpha2_peak_time"] / w["tau"] if w["tau"] else None
            ok &= ratio is not None and 0.25 <= ratio <= 4
            parts.append(f"x = {x}: alpha2 peak at {_f(ratio, '.2f')} tau")
        add(
            r.point,
            "caged walks: MSD plateau, then diffusion",
            "alpha2 peaks at the caging time",
            "; ".join(parts),
            "consistent (peak within a factor 4 of tau)" if ok else "differs",
        )
        for row in walks_shift(v, caging.get(r.point) or caging.get("")):
            add(r.point, *row)
    for r in k.get("meanfield", []):
        v = r.value
        if not v or "table" not in v:
            continue
        t = v["table"]
        pts = [
            f"{q}: {_f(m, '.2f')} vs {_f(d, '.2f')}"
            for q, m, d, c in zip(t["q_s"], t["du_mf"], t["du_mean"], t["count"], strict=True)
            if c
        ]
        add(
            r.point,
            "four-cell mean field against simulation, by Q_S",
            "the red dotted line of Fig. 2(c)",
            "Q_S: du_mf vs simulated mean: " + "; ".join(pts[:7]),
            "see Fig. 2(a), 2(c)",
        )
    return rows


def statistics_table(inputs: Sequence) -> str | None:
    """The detailed side-by-side table of :func:`intercalate.analysis.paper.numbers_markdown`
    (one column per sweep point), with the Aboav-Weaire numbers of the same point."""
    try:
        from ..analysis.paper import numbers_markdown
    except ImportError:  # pragma: no cover
        return None
    k = _by_kind(inputs)
    aw = {r.point: r.value for r in k.get("aboav_weaire", []) if r.value}
    numbers = {}
    for r in k.get("statistics", []):
        if not r.value or "numbers" not in r.value:
            continue
        d = dict(r.value["numbers"])
        a = aw.get(r.point) or aw.get("")
        if a is not None:
            d["aw"], d["aw_tissues"] = a["aw"], a["aw_tissues"]
        numbers[r.point or "intercalate"] = d
    if not numbers:
        return None
    return numbers_markdown(numbers)


def _md_table_html(md: str) -> str:
    rows = [
        line.strip().strip("|").split("|")
        for line in md.splitlines()
        if line.strip().startswith("|")
    ]
    if len(rows) < 2:
        return f"<pre>{html.escape(md)}</pre>"
    out = [
        "<table>",
        "<tr>" + "".join(f"<th>{html.escape(c.strip())}</th>" for c in rows[0]) + "</tr>",
    ]
    for r in rows[2:]:
        out.append("<tr>" + "".join(f"<td>{html.escape(c.strip())}</td>" for c in r) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _figures(inputs: Sequence) -> list[tuple[str, str, str, str]]:
    """(path in the output folder, label, caption, point) of every figure, paper order."""
    have: dict[str, str] = {}
    for r in inputs:
        for rel in r.files:
            path = f"{r.point}/{rel}" if r.point else rel
            have[path] = r.point
    return _in_paper_order(have)


def _file_bytes(inputs: Sequence) -> dict[str, bytes]:
    out = {}
    for r in inputs:
        for rel, data in r.files.items():
            out[f"{r.point}/{rel}" if r.point else rel] = data
    return out


#: Media types of the figures the HTML report embeds (movies other than GIF stay links).
EMBED_TYPES = {".png": "image/png", ".gif": "image/gif", ".svg": "image/svg+xml"}


def data_uri(path: str, data: bytes) -> str | None:
    """A ``data:`` URI of an image (None for a file type that is not embedded)."""
    kind = EMBED_TYPES.get(path[path.rfind(".") :].lower())
    if kind is None:
        return None
    return f"data:{kind};base64,{base64.b64encode(data).decode()}"


def scene_summary(sc: Mapping) -> list[str]:
    """The scene as short lines, one per section (``section: {json}``), for the report."""
    return [f"{k}: {json.dumps(v, default=str, sort_keys=True)}" for k, v in sc.items()]


def _in_paper_order(have: Mapping[str, str]) -> list[tuple[str, str, str, str]]:
    out = []
    points = sorted({p for p in have.values()}, key=lambda p: (p != "", p))
    for point in points:
        for rel, label, caption in FIGURES:
            path = f"{point}/{rel}" if point else rel
            if path in have:
                out.append((path, label, caption, point))
    return out


def _notes(inputs: Sequence) -> list[str]:
    out = []
    for r in inputs:
        for n in r.notes:
            where = r.stage_id or r.kind
            out.append(f"{where}: {n}")
    return out


def local_lines(inputs: Sequence) -> list[str]:
    """How the surveyed barriers were computed, when on local patches: the
    :func:`intercalate.task.local_summary` line of each statistics or sweep input (a sweep
    point's prefixed with it), in input order, each once."""
    out: list[str] = []
    for r in inputs:
        v = r.value if isinstance(r.value, dict) else {}
        lines = v.get("local") or (v.get("summary") or {}).get("local") or []
        for line in [lines] if isinstance(lines, str) else lines:
            text = f"{r.point}: {line}" if r.point and r.kind != "sweep" else line
            if text not in out:
                out.append(text)
    return out


def _scene_lines(sc: dict, local: Sequence[str] = ()) -> list[str]:
    t = sc.get("tissue", {})
    acc = sc["scene"]["accuracy"]
    if t.get("mesh"):
        tissue = f"read from {t['mesh']}"
    else:
        tissue = (
            f"{len(t.get('seeds', []))} x {t.get('cells')} cells ({t.get('method')}, "
            f"seeds {', '.join(map(str, t.get('seeds', [])))}), relaxed "
            f"({t.get('relax')} topology)"
        )
    eff = sc.get("effects", {})
    eff_txt = (
        "; ".join(
            f"{k} ({', '.join(f'{kk} = {vv}' for kk, vv in v.items()) or 'on'})"
            for k, v in eff.items()
        )
        or "none"
    )
    lines = [f"effects: {eff_txt}"]
    if sc.get("needs_tissue", True):
        tr = sc.get("transitions", {})
        lines = [
            f"tissue: {tissue}",
            *lines,
            f"accuracy: {sc.get('accuracy_name')} (K = {acc['K']}, tolerance = "
            f"{acc['tolerance']:g}); minimiser {sc['scene'].get('minimizer')}",
            *_barrier_lines(sc, local),
            f"transitions: edges {tr.get('edges')}, single path {tr.get('path')} of seed "
            f"{tr.get('path_seed')}",
        ]
    else:
        lines.insert(0, "tissue: none (no output needs one)")
    if sc.get("sweep"):
        lines.append(f"sweep: {sc['sweep']['parameter']} over {sc['sweep']['values']}")
    return lines


def _barrier_lines(sc: dict, local: Sequence[str]) -> list[str]:
    """The scene's ``local_rtol``, if any, with how many barriers went to the whole tissue."""
    rtol = sc["scene"].get("local_rtol")
    if rtol is None:
        return []
    head = (
        f"barriers: surveyed barriers from local patches at rtol {rtol:g} "
        "(intercalate.patch.local_barrier; the single T1 path on the whole tissue)"
    )
    if not local:
        return [head + "; no barrier statistics in this report to count them"]
    return [head, *local]


def build_report(params: dict, inputs: Sequence) -> tuple[str, str]:
    """The Markdown and HTML text of a report (see the module docstring)."""
    title = params["title"]
    sc = params["scene"]
    rows = comparison_rows(inputs)
    figs = _figures(inputs)
    blobs = _file_bytes(inputs)  # the HTML embeds its images: one self-contained file
    notes = _notes(inputs)
    sweep = [r for r in inputs if r.kind == "sweep" and r.value]
    desc = sc["scene"].get("description") or ""
    version = params.get("version", "?")
    has_points = any(r["point"] for r in rows)

    # ---------------------------------------------------------------- Markdown
    md = [f"# {title}", ""]
    if desc:
        md += [desc, ""]
    md += [f"intercalate {version}. Reproducing {PAPER['reference']}.", ""]
    local = local_lines(inputs)
    md += [f"* {line}" for line in _scene_lines(sc, local)] + [""]
    if rows:
        md += ["## Our numbers beside the paper's", ""]
        head = ["point"] if has_points else []
        md.append("| " + " | ".join(head + ["quantity", "paper", "ours", "agreement"]) + " |")
        md.append("|" + "---|" * (len(head) + 4))
        for r in rows:
            cells = ([r["point"] or "all"] if has_points else []) + [
                r["quantity"],
                r["paper"],
                r["ours"],
                r["verdict"],
            ]
            md.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
        md.append("")
    if sweep:
        v = sweep[0].value
        md += [
            f"## Sweep of {v['parameter']}",
            "",
            "| value | <du> | c | 95% interval | barriers | zero barriers |",
            "|---:|---:|---:|---|---:|---:|",
        ]
        for r in v["rows"]:
            md.append(
                f"| {r['value']} | {_f(r['mean_du'])} | {_f(r['c'], '.3f')} | "
                f"[{_f(r['c_lo'], '.3f')}, {_f(r['c_hi'], '.3f')}] | {r['n_valid']} | "
                f"{_f(r['zero_fraction'], '.2f')} |"
            )
        md.append("")
    if figs:
        md += ["## Figures", ""]
        last = None
        for path, label, caption, point in figs:
            if point != last and point:
                md += [f"### {point}", ""]
            last = point
            if path.endswith(".mp4"):
                md += [f"**{label}**: {caption}: [{path}]({path})", ""]
            else:
                md += [f"**{label}**: {caption}.", "", f"![{label}]({path})", ""]
    detail = statistics_table(inputs)
    if detail:
        md += ["## Barrier statistics in detail", "", detail, ""]
    mf = [r for r in inputs if r.kind == "meanfield" and r.value and "markdown" in r.value]
    for r in mf:
        md += [
            f"## Mean field against simulation{(' (' + r.point + ')') if r.point else ''}",
            "",
            r.value["markdown"],
            "",
        ]
    stats = [r for r in inputs if r.kind == "statistics" and r.value]
    if stats:  # the full text repeats the tables above: point to it instead
        where = ", ".join((f"{r.point}/" if r.point else "") + "data/statistics.txt" for r in stats)
        md += [f"The statistics as text (fits, bootstrap, tail tests): {where}.", ""]
    if notes:
        md += ["## Notes", ""] + [f"* {n}" for n in notes] + [""]
    md += ["## Scene", "", "```", *scene_summary(sc), "```", ""]
    markdown = "\n".join(md)

    # ---------------------------------------------------------------- HTML
    e = html.escape
    h = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{e(title)}</title>",
        "<style>",
        "body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;"
        "padding:0 1em;color:#222}",
        "table{border-collapse:collapse;margin:1em 0;font-size:.92em}",
        "td,th{border:1px solid #ccc;padding:.35em .6em;vertical-align:top;text-align:left}",
        "th{background:#f2f2f2}figure{margin:1.5em 0}img,video{max-width:100%;"
        "border:1px solid #ddd}figcaption{font-size:.9em;color:#444}"
        "pre{background:#f7f7f7;padding:.8em;overflow-x:auto;font-size:.85em}"
        ".ok{color:#1a7f37}.bad{color:#b42318}",
        "</style></head><body>",
        f"<h1>{e(title)}</h1>",
    ]
    if desc:
        h.append(f"<p>{e(desc)}</p>")
    h.append(f"<p>intercalate {e(version)}. Reproducing {e(PAPER['reference'])}.</p><ul>")
    h += [f"<li>{e(line)}</li>" for line in _scene_lines(sc, local)] + ["</ul>"]
    if rows:
        h.append(
            "<h2>Our numbers beside the paper's</h2><table><tr>"
            + ("<th>point</th>" if has_points else "")
            + "<th>quantity</th><th>paper</th><th>ours</th><th>agreement</th></tr>"
        )
        for r in rows:
            cls = (
                "ok"
                if r["verdict"].startswith("consistent")
                else ("bad" if r["verdict"].startswith("differs") else "")
            )
            h.append(
                "<tr>"
                + (f"<td>{e(r['point'] or 'all')}</td>" if has_points else "")
                + f"<td>{e(r['quantity'])}</td><td>{e(r['paper'])}</td>"
                f'<td>{e(r["ours"])}</td><td class="{cls}">{e(r["verdict"])}</td></tr>'
            )
        h.append("</table>")
    if sweep:
        v = sweep[0].value
        h.append(
            f"<h2>Sweep of {e(v['parameter'])}</h2><table><tr><th>value</th>"
            "<th>&lt;du&gt;</th><th>c</th><th>95% interval</th><th>barriers</th>"
            "<th>zero barriers</th></tr>"
        )
        for r in v["rows"]:
            h.append(
                f"<tr><td>{e(str(r['value']))}</td><td>{_f(r['mean_du'])}</td>"
                f"<td>{_f(r['c'], '.3f')}</td><td>[{_f(r['c_lo'], '.3f')}, "
                f"{_f(r['c_hi'], '.3f')}]</td><td>{r['n_valid']}</td>"
                f"<td>{_f(r['zero_fraction'], '.2f')}</td></tr>"
            )
        h.append("</table>")
    if figs:
        h.append("<h2>Figures</h2>")
        last = None
        for path, label, caption, point in figs:
            if point != last and point:
                h.append(f"<h3>{e(point)}</h3>")
            last = point
            uri = data_uri(path, blobs[path]) if path in blobs else None
            media = (
                f'<img src="{uri}" alt="{e(label)}">'
                if uri
                else (
                    f'<video src="{e(path)}" controls loop></video>'
                    if path.endswith(".mp4")
                    else f'<img src="{e(path)}" alt="{e(label)}">'
                )
            )
            h.append(
                f"<figure>{media}<figcaption><b>{e(label)}</b>: {e(caption)}.</figcaption></figure>"
            )
    if detail:
        h.append("<h2>Barrier statistics in detail</h2>" + _md_table_html(detail))
    for r in mf:
        h.append(
            f"<h2>Mean field against simulation{e(' (' + r.point + ')') if r.point else ''}"
            f"</h2>" + _md_table_html(r.value["markdown"])
        )
    if stats:
        h.append(f"<p>The statistics as text (fits, bootstrap, tail tests): {e(where)}.</p>")
    if notes:
        h.append("<h2>Notes</h2><ul>" + "".join(f"<li>{e(n)}</li>" for n in notes) + "</ul>")
    h.append(f"<h2>Scene</h2><pre>{e(chr(10).join(scene_summary(sc)))}</pre>")
    h.append("</body></html>")
    return markdown, "\n".join(h) + "\n"
