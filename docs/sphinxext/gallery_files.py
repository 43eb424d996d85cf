"""The sphinx-gallery image scraper of the intercalate gallery.

The gallery scripts draw with matplotlib figures that have no pyplot state, and with VTK
off-screen, and save every image into their output folder (``$INTERCALATE_OUT``, by default
``out/gallery``). This scraper shows, after each code block, the images (PNG, GIF) that the
block wrote or rewrote there: the page shows exactly the files the script produced.

``conf.py`` names it by module (``"gallery_files"``), so the configuration stays picklable;
sphinx-gallery calls :func:`_get_sg_image_scraper` for the scraper.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

IMAGE_SUFFIXES = (".png", ".gif")


class FileScraper:
    """Images in a folder that are new or changed since the previous block."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.seen: dict[Path, int] = self.snapshot()

    def snapshot(self) -> dict[Path, int]:
        if not self.folder.is_dir():
            return {}
        return {
            p: p.stat().st_mtime_ns
            for p in sorted(self.folder.rglob("*"))
            if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()
        }

    def __call__(self, block, block_vars, gallery_conf):
        from sphinx_gallery.scrapers import figure_rst

        now = self.snapshot()
        new = [p for p, t in now.items() if self.seen.get(p) != t]
        self.seen = now
        # in the order they were written
        new.sort(key=lambda p: now[p])
        paths = []
        for src in new:
            dest = Path(next(block_vars["image_path_iterator"])).with_suffix(src.suffix.lower())
            shutil.copyfile(src, dest)
            paths.append(str(dest))
        return figure_rst(paths, gallery_conf["src_dir"])

    def __repr__(self) -> str:  # sphinx-gallery hashes the configuration by repr
        return f"FileScraper({str(self.folder)!r})"


#: One scraper per folder for the whole build: sphinx-gallery asks for the scraper again before
#: every block, and the scraper must remember what the folder held after the previous one.
SCRAPERS: dict[Path, FileScraper] = {}


def _get_sg_image_scraper():
    folder = Path(os.environ.get("INTERCALATE_OUT", "out/gallery")).resolve()
    if folder not in SCRAPERS:
        SCRAPERS[folder] = FileScraper(folder)
    return SCRAPERS[folder]
