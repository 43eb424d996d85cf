"""The documentation site builds with warnings as errors, and its internal links resolve.

The gallery scripts are not run here (``plot_gallery=0``: their pages are built from the code
alone); ``make docs`` runs them. The pages are written with Sphinx's plain theme
(``INTERCALATE_DOCS_THEME=basic``): the same pages, anchors and cross-references as the
site's pydata theme, whose per-page navigation made this build 3-4 times longer (240 s against
65 s on 2 shared cores); what is checked here is ours, not the theme's navigation.

Every cross-reference must resolve (nitpicky), so a renamed function that a docstring or a
guide page still names fails this test, and so does a link to a page or an anchor that does
not exist.
"""

from __future__ import annotations

import os
import pkgutil
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

import intercalate

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"

pytestmark = pytest.mark.docs


class LinkParser(HTMLParser):
    """The ``id`` of every element and the ``href`` / ``src`` of every link of one page."""

    def __init__(self):
        super().__init__()
        self.ids: set[str] = set()
        self.links: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(a["id"])
        if tag == "a" and a.get("name"):
            self.ids.add(a["name"])
        for key in ("href", "src"):
            if a.get(key) and tag in ("a", "img", "link", "script", "source", "video"):
                self.links.append(a[key])


def parse(page: Path) -> LinkParser:
    p = LinkParser()
    p.feed(page.read_text(encoding="utf-8"))
    return p


def broken_internal_links(html_root: Path) -> list[str]:
    """Every relative link of every page whose file, or whose ``#anchor``, does not exist."""
    pages = {
        p.resolve(): parse(p)
        for p in html_root.rglob("*.html")
        if p.relative_to(html_root).parts[0] not in ("_static", "_sources")  # theme templates
    }
    broken = []
    for page, parsed in pages.items():
        for link in parsed.links:
            u = urlsplit(link)
            if u.scheme or u.netloc or link.startswith(("mailto:", "javascript:", "data:")):
                continue  # external: not checked here
            target = (page.parent / unquote(u.path)).resolve() if u.path else page
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                broken.append(f"{page.relative_to(html_root)}: {link} (no such file)")
                continue
            if u.fragment and target.suffix == ".html":
                ids = pages[target].ids if target in pages else parse(target).ids
                if unquote(u.fragment) not in ids:
                    broken.append(f"{page.relative_to(html_root)}: {link} (no such anchor)")
    return broken


def test_link_checker_finds_broken_links(tmp_path):
    (tmp_path / "a.html").write_text(
        '<p id="here"><a href="b.html#there">x</a><a href="#here">y</a>'
        '<a href="missing.html">z</a><a href="b.html#nowhere">w</a>'
        '<a href="https://example.org/none">ext</a><img src="img/p.png"></p>'
    )
    (tmp_path / "b.html").write_text('<h1 id="there">b</h1>')
    found = broken_internal_links(tmp_path)
    assert sorted(found) == [
        "a.html: b.html#nowhere (no such anchor)",
        "a.html: img/p.png (no such file)",
        "a.html: missing.html (no such file)",
    ]


def build_site(out: Path) -> Path:
    """The site, built without running the gallery, warnings as errors; returns its html folder.

    From a copy of ``docs/``, so that the pages autosummary and sphinx-gallery generate into
    the source folder never meet those of a ``make docs`` running at the same time.
    """
    src = out / "docs"
    generated = shutil.ignore_patterns("_build", "api", "gallery", "sg_execution_times.rst")
    shutil.copytree(DOCS, src, ignore=generated)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "MPLBACKEND": "Agg"}
    env["INTERCALATE_DOCS_ROOT"] = str(ROOT)
    env["INTERCALATE_DOCS_VIEWCODE"] = "0"  # source pages: not needed to check references
    env["INTERCALATE_DOCS_THEME"] = "basic"  # the same pages and anchors, 3-4 times sooner
    cmd = [sys.executable, "-m", "sphinx", "-b", "html", "-n", "-W", "--keep-going", "-q"]
    cmd += ["-j", "2", "-D", "plot_gallery=0", "-d", str(out / "doctrees")]
    cmd += [str(src), str(out / "html")]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env)
    assert proc.returncode == 0, f"sphinx failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}"
    return out / "html"


def missing_api_pages(site: Path) -> list[str]:
    """Modules of the package without a page (autosummary is recursive: none should be)."""
    modules = [
        m.name
        for m in pkgutil.walk_packages(intercalate.__path__, "intercalate.")
        if not any(part.startswith("_") for part in m.name.split("."))
    ]
    assert len(modules) > 20
    return [m for m in modules if not (site / "api" / f"{m}.html").exists()]


def t1path_page_problems(site: Path) -> list[str]:
    page = site / "api" / "intercalate.transition.T1Path.html"
    text = page.read_text(encoding="utf-8")
    problems = []
    if "intercalate.transition.T1Path" not in parse(page).ids:
        problems.append("T1Path has no anchor")
    if "intercalate.transition.T1Path.run" not in text:
        problems.append("T1Path.run is not documented")
    if "Parameters" not in text:
        problems.append("T1Path's parameters are not shown")
    return problems


def gallery_problems(site: Path) -> list[str]:
    scripts = sorted(p.stem for p in (ROOT / "gallery").glob("plot_*.py"))
    assert len(scripts) >= 15
    index = (site / "gallery" / "index.html").read_text(encoding="utf-8")
    return [f"{s}: no page" for s in scripts if not (site / "gallery" / f"{s}.html").exists()] + [
        f"{s}: no thumbnail on the gallery index" for s in scripts if f"{s}.html" not in index
    ]


def guide_problems(site: Path) -> list[str]:
    pages = sorted(p.stem for p in (DOCS / "guide").glob("*.md"))
    index = (site / "guide" / "index.html").read_text(encoding="utf-8")
    return [f"{p}: no page" for p in pages if not (site / "guide" / f"{p}.html").exists()] + [
        f"{p}: not in the guide's contents"
        for p in pages
        if p != "index" and f"{p}.html" not in index
    ]


def test_site_builds_and_every_page_and_link_is_there(tmp_path):
    # One test, so that the site is built once per run even when the suite runs on several
    # workers (about a minute of two cores on a quiet machine).
    site = build_site(tmp_path)
    problems = {
        "broken internal links": broken_internal_links(site),
        "modules without an API page": missing_api_pages(site),
        "T1Path page": t1path_page_problems(site),
        "gallery": gallery_problems(site),
        "guide": guide_problems(site),
    }
    problems = {k: v for k, v in problems.items() if v}
    assert not problems, "\n".join(f"{k}: {v[:30]}" for k, v in problems.items())
