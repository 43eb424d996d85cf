"""How much of the package's public API has type hints and docstrings, and which source modules
have no test file of their own (``tests/test_<name>.py``).

    python benchmarks/check_api.py            # the counts
    python benchmarks/check_api.py -v         # and the names

Public: a module-level function or a method of a module-level class whose names do not start
with ``_``, in a module whose path has no part starting with ``_`` (``__init__`` and
``__main__`` count). Full hints: every parameter but ``self``/``cls`` annotated (``*args`` and
``**kwargs`` too) and a return annotation. A module's test file is ``test_<all parts>.py``
or ``test_<package>_<module>.py`` (leading ``_`` dropped), or ``test_<module>.py`` for the
shallowest module of that name if it is the only one that deep (``test_tissue.py`` is
``tissue.py``'s; ``render/tissue.py`` needs ``test_render_tissue.py``); a package is its
``__init__``.
"""

from __future__ import annotations

import argparse
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def public_functions(src: Path) -> list[tuple[str, bool, bool]]:
    """``(name, fully hinted, has a docstring)`` of every public function under ``src``."""
    out = []
    for f in sorted(src.rglob("*.py")):
        rel = f.relative_to(src)
        if any(p.startswith("_") and p not in ("__init__.py", "__main__.py") for p in rel.parts):
            continue

        def visit(body, cls=None, rel=rel):
            for n in body:
                if isinstance(n, ast.ClassDef) and cls is None and not n.name.startswith("_"):
                    visit(n.body, n.name)
                elif isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef):
                    if n.name.startswith("_"):
                        continue
                    a = n.args
                    params = a.posonlyargs + a.args + a.kwonlyargs
                    static = any(
                        isinstance(d, ast.Name) and d.id == "staticmethod" for d in n.decorator_list
                    )
                    if cls and params and not static and params[0].arg in ("self", "cls"):
                        params = params[1:]
                    hinted = (
                        all(p.annotation is not None for p in params)
                        and (a.vararg is None or a.vararg.annotation is not None)
                        and (a.kwarg is None or a.kwarg.annotation is not None)
                        and n.returns is not None
                    )
                    name = f"{rel}:{cls + '.' if cls else ''}{n.name}"
                    out.append((name, hinted, ast.get_docstring(n) is not None))

        visit(ast.parse(f.read_text()).body)
    return out


def untested_modules(src: Path, tests: Path) -> list[str]:
    """Source modules without a test file of their own."""
    have = {p.stem for p in tests.glob("test_*.py")}
    modules = []
    for f in sorted(src.rglob("*.py")):
        parts = list(f.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__main__":
            continue
        if parts[-1] == "__init__":
            parts = parts[:-1]
            if not parts:
                continue
        modules.append(parts)
    # a bare ``test_<name>.py`` belongs to the shallowest module of that name only (so
    # ``test_tissue.py`` is ``tissue.py``'s, and ``render/tissue.py`` needs its own)
    depth: dict[str, list[int]] = {}
    for parts in modules:
        depth.setdefault(parts[-1].lstrip("_"), []).append(len(parts))
    missing = []
    for parts in modules:
        clean = [p.lstrip("_") for p in parts]
        names = {"test_" + "_".join(clean), "test_" + "_".join(clean[-2:])}
        ds = depth[clean[-1]]
        if len(parts) == min(ds) and ds.count(len(parts)) == 1:
            names.add("test_" + clean[-1])
        if not names & have:
            missing.append("/".join(parts))
    return missing


def main() -> int:
    """Print the counts (and with ``-v`` the names); the exit code."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("-v", "--verbose", action="store_true")
    p.add_argument("--root", type=Path, default=ROOT, help="the checkout (default: this one)")
    args = p.parse_args()
    fns = public_functions(args.root / "src" / "intercalate")
    n = len(fns)
    hinted = sum(h for _, h, _ in fns)
    doc = sum(d for _, _, d in fns)
    missing = untested_modules(args.root / "src" / "intercalate", args.root / "tests")
    print(f"public functions: {n}")
    print(f"  with full type hints: {hinted} ({100 * hinted / n:.1f}%)")
    print(f"  with a docstring:     {doc} ({100 * doc / n:.1f}%)")
    print(f"source modules without a test file of their own: {len(missing)}")
    if args.verbose:
        print("no full hints:", *[f for f, h, _ in fns if not h], sep="\n  ")
        print("no docstring:", *[f for f, _, d in fns if not d], sep="\n  ")
        print("no test file:", *missing, sep="\n  ")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
