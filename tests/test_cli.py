"""The command line as a whole (``intercalate.cli``): every subcommand has ``--help``, nothing
below it imports it, and bad input is one clear line with nothing stored. The subcommands have
their own files (test_cli_<name>.py)."""

import sqlite3

import pytest

from intercalate.cli import main


@pytest.mark.parametrize(
    "sub",
    ["run", "plan", "barrier", "survey", "sweep", "info", "render", "export", "paper", "rosette"],
)
def test_every_subcommand_has_help(sub, capsys):
    with pytest.raises(SystemExit) as e:
        main([sub, "--help"])
    assert e.value.code == 0
    assert "usage: intercalate" in capsys.readouterr().out


def test_nothing_below_the_command_line_imports_it():
    """Only the ``__main__`` entry points may import ``intercalate.cli``; every other module of
    the package is below it (no cycle cli -> scene -> cli)."""
    import ast
    from pathlib import Path

    import intercalate

    root = Path(intercalate.__file__).parent
    offenders = []
    for p in sorted(root.rglob("*.py")):
        rel = p.relative_to(root).as_posix()
        if rel.startswith("cli/") or rel.endswith("__main__.py"):
            continue
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom):
                depth = rel.count("/") + 1
                mod = node.module or ""
                target = (
                    mod
                    if node.level == 0
                    else ".".join(
                        ["intercalate", *rel.split("/")[: depth - node.level], mod]
                    ).rstrip(".")
                )
                names = [target] + [f"{target}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            if any(n == "intercalate.cli" or n.startswith("intercalate.cli.") for n in names):
                offenders.append(rel)
    assert offenders == []


# -- bad input: one line naming the problem, non-zero exit, nothing stored ------------------

SURVEY = ["survey", "--cells", "16", "-q"]
BAD_INPUTS = [
    (SURVEY + ["--param", "p0=nan"], "p0 must be finite"),
    (SURVEY + ["--param", "kappa=-1"], "kappa must be non-negative"),
    (SURVEY + ["--param", "bogus=1"], "unknown model parameter key 'bogus'"),
    (SURVEY + ["--setting", "K=0"], "K must be a positive integer, got 0"),
    (SURVEY + ["--setting", "K=2.5"], "K must be a positive integer, got 2.5"),
    (SURVEY + ["--setting", "minimizer=bogus"], "got 'bogus'"),
    (SURVEY + ["--setting", "tolerence=1e-3"], "did you mean 'tolerance'"),
    (SURVEY + ["--packing-fraction", "0.9"], "jams at 0.547"),
    (["survey", "--cells", "15", "--method", "honeycomb", "-q"], "no periodic honeycomb"),
    (SURVEY + ["--seeds", "5-1"], "--seeds: the range '5-1' is empty"),
    (["survey", "--cells", "100000000", "-q"], "100000000 cells is more than"),
    (["sweep", "--param", "p0=nan", "--cells", "16", "-q"], "p0 must be finite"),
    (["sweep", "--study", "p0", "--only", "nosuch", "-q"], "no sweep nosuch"),
    (["sweep", "--study", "sizes", "--tissues", "64=x", "-q"], "--tissues: '64=x' is not N="),
    (["sweep", "--study", "sizes", "--tissues", "64=0", "-q"], "with TISSUES >= 1"),
    (["sweep", "--study", "sizes", "--only", "N64-X", "-q"], "no sweep N64-X"),
    (["barrier", "--mesh", "missing.vtu"], "missing.vtu: no such file"),
    (["barrier", "--cells", "16", "--edge", "foo"], "unknown edge 'foo'"),
    (["barrier", "--cells", "16", "--edge", "1,2,3"], "edge '1,2,3': give one index"),
    (["barrier", "--cells", "100000000"], "100000000 cells is more than"),
    (["export", "t.vtu", "--method", "honeycomb", "--cells", "63"], "no periodic honeycomb"),
]


@pytest.mark.parametrize(("argv", "expected"), BAD_INPUTS, ids=[" ".join(a) for a, _ in BAD_INPUTS])
def test_bad_input_is_one_clear_line_and_stores_nothing(
    argv, expected, tmp_path, capsys, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    store = ["--store", str(tmp_path / "s.sqlite")] if argv[0] in ("survey", "sweep") else []
    rc = main(argv + store)
    out, err = capsys.readouterr()
    assert rc != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert expected in lines[0]
    assert "Traceback" not in err + out
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no store, no output files


def _store_file(tmp_path, kind):
    p = tmp_path / f"{kind}.sqlite"
    if kind == "garbage":
        p.write_bytes(b"not a database at all" * 10)
    elif kind == "foreign":
        con = sqlite3.connect(p)
        con.execute("CREATE TABLE transitions (who TEXT, what TEXT)")
        con.commit()
        con.close()
    elif kind == "truncated":
        from intercalate.survey.store import SurveySettings, SurveyStore, TissueSpec

        with SurveyStore(tmp_path / "good.sqlite") as st:
            rows = [{"edge_id": i, "barrier": 0.1, "extra": {"x": "y" * 500}} for i in range(200)]
            st.put_rows("demo", TissueSpec(16, seed=1), SurveySettings(), rows)
        data = (tmp_path / "good.sqlite").read_bytes()
        for f in tmp_path.iterdir():
            f.unlink()
        p.write_bytes(data[: len(data) // 3])
    return p


@pytest.mark.parametrize("kind", ["garbage", "foreign", "truncated"])
def test_damaged_or_foreign_store_is_refused_before_writing(kind, tmp_path, capsys):
    p = _store_file(tmp_path, kind)
    before = p.read_bytes()
    rc = main(SURVEY + ["--store", str(p)])
    err = capsys.readouterr().err
    assert rc != 0
    assert len(err.strip().splitlines()) == 1 and p.name in err and "Traceback" not in err
    assert p.read_bytes() == before  # nothing written into it
    assert sorted(f.name for f in tmp_path.iterdir()) == [p.name]


def test_store_in_a_missing_folder_is_refused(tmp_path, capsys):
    rc = main(SURVEY + ["--store", str(tmp_path / "nowhere" / "s.sqlite")])
    err = capsys.readouterr().err
    assert rc != 0 and "does not exist" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "nowhere").exists()


def test_unreadable_vtu_names_a_reason(tmp_path, capsys):
    bad = tmp_path / "bad.vtu"
    bad.write_text("<VTKFile> truncated")
    rc = main(["barrier", "--mesh", str(bad), "-o", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc != 0 and len(err.splitlines()) == 1
    assert "not a readable VTU file (" in err and "()" not in err


def test_the_parser_imports_no_physics():
    """``intercalate --help``, a usage error and a bad value answer before any physics is
    imported: each subcommand imports what it runs when it runs (a fresh interpreter, so the
    modules this test session has already imported do not count)."""
    import subprocess
    import sys

    code = (
        "import sys; from intercalate.cli import build_parser; build_parser()\n"
        "heavy = ('intercalate.recipe', 'intercalate.energy', 'intercalate.survey', 'scipy',"
        " 'numba', 'pyvista', 'matplotlib')\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in heavy or"
        " any(m.startswith(h) for h in heavy)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
