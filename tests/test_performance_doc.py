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
    text = section(PAGE.read_text(), "## Cost against N")
    first, again = text.split("### Re-measured on a quiet machine")
    for block, output, n_rows in (
        (first, OUTPUT, 10),  # header and the rows of four sizes
        (again, ROOT / "docs" / "guide" / "scaling_output_64_1024.txt", 7),
    ):
        rows = [line for line in block.splitlines() if line.startswith("| ")]
        saved = set(output.read_text().splitlines())
        assert len(rows) >= n_rows
        missing = [r for r in rows if r not in saved]
        assert not missing, missing


def test_flat_landscape_table_is_the_saved_output_and_has_no_failure():
    page = (ROOT / "docs" / "guide" / "accuracy.md").read_text()
    saved = (ROOT / "docs" / "guide" / "flat_output.txt").read_text().splitlines()
    block = section(page, "* **Flat landscapes.**").split("```")[1]
    rows = [line[2:] for line in block.splitlines() if line.strip()]
    assert rows and rows[0].split()[:2] == ["p0", "config"]
    missing = [r for r in rows if r not in saved]
    assert not missing, missing
    points = [r.split() for r in rows[1:]]
    # the five p0 of the issue, every path and relaxation converged
    assert [p[0] for p in points] == ["3.80", "3.84", "3.86", "3.90", "3.95"]
    assert all(p[3] == "0" and p[4] == "0" for p in points)
    # every path the output lists converged ("ok"), none "FAILED"
    assert not any("FAILED" in line for line in saved)


def test_limit_table_rows_are_lines_of_the_saved_output():
    saved_text = (ROOT / "docs" / "guide" / "limit_output.txt").read_text()
    saved = set(saved_text.splitlines())
    rows = [
        line
        for line in section(PAGE.read_text(), "**Towards the limit**").splitlines()
        if line.startswith("| ")
    ]
    # header and the reference protocol and three presets, with the Hessian work counted
    assert len(rows) >= 5
    assert "limit with Hessian work" in rows[0]
    assert [r.split(" | ")[0] for r in rows[1:]] == [
        "| reference protocol (plain, K=20, ftol=1e-9)",
        "| preset fast",
        "| preset default",
        "| preset precise",
    ]
    missing = [r for r in rows if r not in saved]
    assert not missing, missing
    # the saved output is of the benchmark that counts the second-order work
    assert "### Cost of the second-order pieces" in saved_text
    assert "| sparse factorisations with inertia (SuperLU) |" in saved_text


def test_relax_table_rows_are_lines_of_the_saved_output():
    saved = (ROOT / "docs" / "guide" / "relax_output.txt").read_text().splitlines()
    rows = [
        line
        for line in section(PAGE.read_text(), "## Relaxing a large tissue").splitlines()
        if line.startswith("| ")
    ]
    assert len(rows) >= 4 and "recipe.relax" in rows[0]
    missing = [r for r in rows if r not in saved]
    assert not missing, missing
    # above the threshold the recipe relaxed in two stages; at it, by L-BFGS alone
    cells = {int(r.split("|")[1]): r for r in rows[1:]}
    assert "the recipe: lbfgs" in cells[1024] and "the recipe" not in cells[4096]


def test_local_patch_numbers_are_those_of_the_saved_outputs():
    """Every decimal number of the local-patch section is in one of its saved outputs (the
    two benchmark runs and the 4096-cell survey's summary), or is a setting it names."""
    import re

    text = section(PAGE.read_text(), "## Barriers on local patches")
    saved = "\n".join(
        (ROOT / "docs" / "guide" / name).read_text()
        for name in (
            "patch_output.txt",
            "patch_output_64_1024.txt",
            "patch_output_64_1024_before.txt",
            "patch_survey_4096.txt",
            "patch_survey_4096_before.txt",
            "patch_recheck_4096.txt",
            "patch_against_whole_4096.txt",
            "patch_soft.txt",
        )
    )
    settings = {"0.01", "0.001", "1.5"}  # rtol values and the decay law's offset
    numbers = set(re.findall(r"(?<![\w.])\d+\.\d+(?![\w.])", text)) - settings
    assert len(numbers) >= 15
    missing = sorted(n for n in numbers if not re.search(rf"(?<![\d.]){re.escape(n)}(?!\d)", saved))
    assert not missing, missing


def test_readme_large_survey_numbers_are_those_of_the_saved_survey():
    """The README's sentence on the 4096-cell survey quotes only numbers of its saved output."""
    import re

    text = (ROOT / "README.md").read_text()
    start = text.index("<!-- numbers of: docs/guide/patch_survey_4096.txt -->")
    block = text[start : text.index("<!-- end: numbers -->", start)].split("-->", 1)[1]
    saved = (ROOT / "docs" / "guide" / "patch_survey_4096.txt").read_text()
    numbers = re.findall(r"(?<![\w.:])\d[\d:.]*\d|(?<![\w.:])\d(?![\w.:])", block)
    assert len(numbers) >= 5
    missing = [n for n in numbers if n not in saved]
    assert not missing, missing


def _starts(text: str, phrase: str) -> list[int]:
    """Where each sentence holding ``phrase`` starts (after the previous ``". "`` or line)."""
    out, i = [], text.find(phrase)
    while i >= 0:
        out.append(max(text.rfind(". ", 0, i) + 2, text.rfind("\n\n", 0, i) + 2))
        i = text.find(phrase, i + 1)
    return out


def test_six_tissue_survey_times_are_those_of_the_saved_output():
    """The survey times at the top of the page, in the presets' docstring and in the
    accuracy page's notes on them are printed by ``bench_limit.py --survey`` (its saved
    output)."""
    import re

    from intercalate import presets

    text = PAGE.read_text()
    start = text.index("With the accuracy presets")
    para = text[start : text.index("## Cost against N")]
    saved = (ROOT / "docs" / "guide" / "survey_times_output.txt").read_text()
    doc = presets.__doc__[presets.__doc__.index("On the AMD EPYC") :].split("\n\n")[0]
    acc = (ROOT / "docs" / "guide" / "accuracy.md").read_text()
    notes = [acc[i : acc.index("\n\n", i)] for i in _starts(acc, "on the AMD EPYC")]
    assert len(notes) == 2
    for block in (para, doc, *notes):
        times = re.findall(r"(?<![\d.])\d+\.\d(?![\d.])", block)
        assert len(times) >= 3
        missing = [t for t in times if f"| {t} |" not in saved]
        assert not missing, missing


def test_soft_path_numbers_are_those_of_the_saved_output():
    """Every number of the section on whole-tissue barriers near the rigidity transition is
    printed by ``bench_soft_paths.py`` (its saved output)."""
    import re

    text = section(PAGE.read_text(), "## Near the rigidity transition")
    saved = "\n".join(
        (ROOT / "docs" / "guide" / name).read_text()
        for name in ("soft_paths_output.txt", "soft_paths_mid_output.txt")
    )
    numbers = set(re.findall(r"(?<![\w.,-])\d[\d,.]*\d(?![\w])", text))
    # the commands' arguments, the quoted reason
    numbers -= {"1024", "3.722,3.84", "3.78,3.80,3.82", "20000", "3.80"}
    assert len(numbers) >= 15
    missing = sorted(n for n in numbers if n not in saved)
    assert not missing, missing
