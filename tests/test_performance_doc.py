"""The scaling table of docs/guide/performance.md is the output of its command, verbatim."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "guide" / "performance.md"
OUTPUT = ROOT / "docs" / "guide" / "scaling_output.txt"


def section(text: str, title: str) -> str:
    start = text.index(title)
    rest = text[start + len(title) :]
    end = rest.find("\n## ")
    return rest if end < 0 else rest[:end]


def test_scaling_table_rows_are_lines_of_the_saved_output():
    rows = [
        line
        for line in section(PAGE.read_text(), "## Cost against N").splitlines()
        if line.startswith("| ")
    ]
    saved = set(OUTPUT.read_text().splitlines())
    assert len(rows) >= 10  # header and the rows of four sizes
    missing = [r for r in rows if r not in saved]
    assert not missing, missing
