"""Sphinx configuration of the intercalate documentation site.

``make docs`` builds it into ``docs/_build/html``. The API reference is generated from the
package itself (autosummary, recursive over ``intercalate`` and every subpackage), so a new or
moved module appears without editing any list. The gallery is ``gallery/*.py`` run by
sphinx-gallery; ``-D plot_gallery=0`` builds the pages without running the scripts (what
``tests/test_docs.py`` does).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

# The repository (gallery/ and src/ beside docs/); a copy of docs/ elsewhere (the test build)
# names it by INTERCALATE_DOCS_ROOT.
ROOT = Path(os.environ.get("INTERCALATE_DOCS_ROOT") or Path(__file__).resolve().parent.parent)
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parent / "sphinxext"))

import intercalate  # noqa: E402

os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
os.environ.setdefault("MPLBACKEND", "Agg")
# sphinx-gallery runs each script from its own folder; point the scripts at the repository's
# out/ (where `make run` leaves its files) with absolute paths.
for var, rel in (
    ("INTERCALATE_OUT", "out/gallery"),
    ("INTERCALATE_GALLERY_OUT", "out/gallery"),
    ("INTERCALATE_SURVEYS", "out/surveys"),
    ("INTERCALATE_P0_STORE", "out/sweeps/p0.sqlite"),
    ("INTERCALATE_ROBUSTNESS_STORE", "out/sweeps/robustness.sqlite"),
):
    os.environ.setdefault(var, str(ROOT / rel))

project = "intercalate"
author = "the intercalate authors"
copyright = "2026, the intercalate authors"
release = version = intercalate.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

# "[source]" links beside every object (tests/test_docs.py leaves them out: it checks references).
if os.environ.get("INTERCALATE_DOCS_VIEWCODE", "1") != "0":
    extensions.append("sphinx.ext.viewcode")
# Every name is documented in the module that defines it (autosummary_ignore_module_all), so
# "[docs]" links need not follow imports; following them sent recipe.py's source page to
# anchors named after the importing module (intercalate.survey.sweep.X), which do not exist.
viewcode_follow_imported_members = False

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "**.ipynb_checkpoints", "gallery/*.ipynb", "gallery/*.py"]
templates_path = ["_templates"]
html_static_path = ["_static"]
html_css_files = ["intercalate.css"]

# --- API reference -------------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = False
autosummary_ignore_module_all = True  # every public name, in the module that defines it
autodoc_default_options = {"members": True}  # no "Bases: object" lines
autodoc_typehints = "none"  # numpydoc prints the types from the docstrings
autodoc_member_order = "bysource"
autoclass_content = "class"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# --- Markdown guide ------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "deflist", "colon_fence"]
myst_heading_anchors = 3

# --- gallery -------------------------------------------------------------------------------
# The two sweep figures only read their stores (hours of computing, `intercalate sweep`);
# without a store their page shows the code and not a figure.
_NEEDS_STORE = {
    "plot_p0_sweep": os.environ["INTERCALATE_P0_STORE"],
    "plot_robustness": os.environ["INTERCALATE_ROBUSTNESS_STORE"],
}
_SKIP = [name for name, store in _NEEDS_STORE.items() if not os.path.exists(store)]
RUN_PATTERN = r"/plot_" if not _SKIP else r"/(?!({})\.py)plot_".format("|".join(_SKIP))
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "gallery"),
    "gallery_dirs": "gallery",
    "filename_pattern": RUN_PATTERN,
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "image_scrapers": ("gallery_files",),  # the images each block saved (docs/sphinxext)
    "matplotlib_animations": False,
    "reset_modules": ("matplotlib",),
    "capture_repr": (),
    "show_memory": False,
    "min_reported_time": 1,
    "write_computation_times": False,  # no "Computation times" pages in the navigation bar
    "abort_on_example_error": True,
    # Scripts run from the repository root, so ``out/`` and the scene cache are the ones
    # ``make run`` filled.
    "example_extensions": {".py"},
}

intersphinx_mapping = {
    "python": ("https://docs.python.org/3", None),
    "numpy": ("https://numpy.org/doc/stable", None),
    "scipy": ("https://docs.scipy.org/doc/scipy", None),
    "pyvista": ("https://docs.pyvista.org", None),
    "matplotlib": ("https://matplotlib.org/stable", None),
}
# The build must work offline (and in CI): intersphinx inventories are only fetched when asked.
if os.environ.get("INTERCALATE_DOCS_INTERSPHINX") != "1":
    intersphinx_mapping = {}

# --- references ----------------------------------------------------------------------------
# Every cross-reference must resolve (``-n -W`` in tests/test_docs.py). Docstrings name the
# package's own classes the short way (``:class:`Tissue```) where the module imports them;
# ``resolve_short_names`` finds the one documented object of that name. Names of other
# projects are not checked (the build must work offline, without their inventories).
nitpicky = True
nitpick_ignore_regex = [
    (r"py:mod", r"intercalate\._\w+"),  # private modules (compiled kernels) have no page
    (
        r"py:.*",
        r"(matplotlib|mpl_toolkits|distributed|dask|numpy|np|scipy|pyvista|pv|vtk|"
        r"meshio|numba|pyarrow|imageio|collections|pathlib|os|typing|concurrent|sqlite3|"
        r"argparse|io|enum|abc|dataclasses|datetime|random|multiprocessing)(\..*)?",
    ),
]


def defining_name(dotted: str) -> str | None:
    """``intercalate.survey.survey`` -> ``intercalate.survey.runner.survey``: where it is defined
    (names re-exported by a package are documented once, in their own module)."""
    import importlib

    parts = dotted.split(".")
    for i in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        mod, qual = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
        return f"{mod}.{qual}" if mod and qual else None
    return None


def resolve_short_names(app, env, node, contnode):
    """Resolve ``Tissue`` or ``Tissue.check`` to the single documented object so named."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "").lstrip(".~")
    if not target:
        return None
    domain = env.get_domain("py")
    if target.startswith("intercalate."):
        hits = [n for n in [defining_name(target)] if n in domain.objects]
    else:
        hits = [name for name in domain.objects if name.endswith("." + target)]
        if not hits and "." in target:
            # ``barriers.bootstrap_tail``: a name a module re-exports, documented where defined
            head, rest = target.split(".", 1)
            mods = [m for m in domain.modules if m.endswith("." + head)]
            hits = sorted(
                {n for m in mods for n in [defining_name(f"{m}.{rest}")] if n in domain.objects}
            )
    if len(hits) != 1:
        return None
    doc = node.get("refdoc")
    found = domain.resolve_xref(env, doc, app.builder, node["reftype"], hits[0], node, contnode)
    if found is None:
        anyref = domain.resolve_any_xref(env, doc, app.builder, hits[0], node, contnode)
        found = anyref[0][1] if anyref else None
    return found


def setup(app):
    app.connect("missing-reference", resolve_short_names)


# --- HTML ----------------------------------------------------------------------------------
# INTERCALATE_DOCS_THEME=basic: Sphinx's plain theme, the same pages, anchors and references
# in about a quarter of the time (tests/test_docs.py checks those; the site is pydata's).
html_theme = os.environ.get("INTERCALATE_DOCS_THEME", "pydata_sphinx_theme")
html_title = f"intercalate {release}"
PYDATA_OPTIONS = {
    "navigation_depth": 3,
    "show_toc_level": 2,
    "header_links_before_dropdown": 6,
    "navbar_align": "left",
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_theme_options = PYDATA_OPTIONS if html_theme == "pydata_sphinx_theme" else {}
# Gallery pages: code at 100 columns and wide figures need the room of the left sidebar.
html_sidebars = {"index": [], "gallery/*": []}
html_show_sourcelink = False
