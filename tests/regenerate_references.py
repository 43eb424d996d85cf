"""Regenerate the reference images of the render tests.

    .venv/bin/python tests/regenerate_references.py          # all scenes
    .venv/bin/python tests/regenerate_references.py --tissues  # also rewrite the input .vtu

Writes ``tests/reference_images/<scene>.png`` (200 x 200) from the stored input tissues
``tests/reference_images/*.vtu``; ``--tissues`` first writes those again from the generator
(do that only when the export layout changed). Look at the new PNGs before committing them.
"""

from __future__ import annotations

import argparse
import sys

from render_conftest_helpers import (
    REFERENCE_DIR,
    SCENES,
    make_reference_tissues,
    reference_path,
    render_scene,
)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tissues", action="store_true", help="rewrite the input .vtu files too")
    p.add_argument("scenes", nargs="*", help=f"scenes (default all: {', '.join(SCENES)})")
    args = p.parse_args(argv)
    if args.tissues or not all((REFERENCE_DIR / f"{s}.vtu").exists() for s, _ in SCENES.values()):
        for name, path in make_reference_tissues().items():
            print(f"wrote {path} ({name})")
    from intercalate.render.tissue import save_png

    for name in args.scenes or SCENES:
        img = render_scene(name)
        print(f"wrote {save_png(reference_path(name), img)} {img.shape[1]}x{img.shape[0]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
