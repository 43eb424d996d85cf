"""``intercalate run`` and ``intercalate plan`` (``intercalate.cli.scene``): the default scene,
the plan's run / cached / skipped lines, an invalid scene's exit code 2, ``--list``. (The
scenes themselves: test_scene.py.)"""

from intercalate.cli import main

TRAP_SMALL = [
    "--set",
    "outputs.caging_time.points=3",
    "--set",
    "outputs.caging_time.inset=false",
    "--set",
    "outputs.trap_correlation.points=20",
    "--set",
    "effects.directed_motion.b=[0.01]",
]


def test_run_without_a_scene_runs_the_paper_scene(monkeypatch, tmp_path, capsys):
    from pathlib import Path

    import intercalate.scene as scene_pkg

    seen = {}

    class Fake:
        exit_code = 0
        stats = "nothing"
        report = None
        files = []
        failures = {}
        out = Path(tmp_path)

    def fake_run(scene, **kw):
        seen["scene"], seen["kw"] = scene, kw
        return Fake()

    monkeypatch.setattr(scene_pkg, "run_scene", fake_run)
    assert main(["run", "-o", str(tmp_path), "--no-cache", "-j", "2"]) == 0
    assert seen["scene"].name == "paper" and seen["scene"].source == "builtin:paper"
    assert seen["kw"]["cache"] is False and seen["kw"]["jobs"] == 2
    assert "default job" in capsys.readouterr().out
    assert main([]) == 0 and seen["scene"].name == "paper"  # no subcommand: run


def test_plan_prints_run_cached_and_skipped(tmp_path, capsys):
    rc = main(["plan", "trap_only", "--cache", str(tmp_path / "c"), *TRAP_SMALL])
    out = capsys.readouterr().out
    assert rc == 0
    assert "run      trap_correlation" in out and "skipped (no output needs them): tissue" in out
    assert (
        main(
            [
                "run",
                "trap_only",
                "-o",
                str(tmp_path / "o"),
                "--cache",
                str(tmp_path / "c"),
                "-q",
                *TRAP_SMALL,
            ]
        )
        == 0
    )
    assert "report: " in capsys.readouterr().out
    assert main(["plan", "trap_only", "--cache", str(tmp_path / "c"), *TRAP_SMALL]) == 0
    out = capsys.readouterr().out
    assert "cached   trap_correlation" in out and "0 to run" in out
    assert (
        main(
            [
                "run",
                "trap_only",
                "-o",
                str(tmp_path / "o"),
                "--cache",
                str(tmp_path / "c"),
                "-q",
                *TRAP_SMALL,
            ]
        )
        == 0
    )
    assert "0 computed, 3 from the cache" in capsys.readouterr().out
    # with progress, the run says what it does once (not again at the end), and adds up
    assert (
        main(
            [
                "run",
                "trap_only",
                "-o",
                str(tmp_path / "o"),
                "--cache",
                str(tmp_path / "c"),
                *TRAP_SMALL,
            ]
        )
        == 0
    )
    out, err = capsys.readouterr()
    assert (out + err).count("from the cache in") == 1
    assert "4 stages, 0 to run, 3 from the cache, 1 unneeded" in err


def test_an_invalid_scene_exits_2_with_key_and_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[tissue]\ncels = 16\n")
    assert main(["run", str(bad), "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml:2: tissue.cels: unknown key 'cels'" in err
    assert main(["plan", "--set", "tissue.cells=2"]) == 2
    assert "override: tissue.cells: must be >= 4" in capsys.readouterr().err
    assert main(["run", "no_such_scene"]) == 2


def test_list_scenes(capsys):
    assert main(["plan", "--list"]) == 0
    out = capsys.readouterr().out
    assert "paper" in out and "trap_only" in out


def test_a_bad_local_rtol_exits_2_with_one_line_and_no_traceback(tmp_path, capsys):
    for value in ("0", "1", "true", '"fast"'):
        assert main(["plan", "--no-cache", "--set", f"scene.local_rtol={value}"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "Traceback" not in err[0]
        assert err[0].startswith("intercalate: invalid scene ")
        assert ": override: scene.local_rtol: must" in err[0]
    assert main(["plan", "--no-cache", "--set", "scene.local_rtol=0.01"]) == 0
    assert "surveyed barriers on local patches at rtol 0.01" in capsys.readouterr().out
