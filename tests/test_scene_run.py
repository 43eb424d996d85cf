"""intercalate.scene.run: the heartbeat of a long stage, and the run's statistics."""

from __future__ import annotations


def test_heartbeat_reports_a_long_stage():
    import time as _time

    from intercalate.scene.run import heartbeat

    lines = []
    with heartbeat(lines.append, "statistics", every=0.02):
        for _ in range(500):  # until the first beat (a loaded machine may be slow)
            if lines:
                break
            _time.sleep(0.01)
    assert lines and all(x.startswith("  statistics: still running, ") for x in lines)
    n = len(lines)
    _time.sleep(0.06)
    assert len(lines) == n  # stopped with the block
    with heartbeat(None, "quiet"):
        pass


def test_run_stats_count_ran_and_hits_by_kind_and_in_all():
    from collections import Counter

    from intercalate.scene.run import RunStats

    s = RunStats(
        computed=Counter({"tissue": 2, "path": 3}),
        cached=Counter({"trace": 4}),
        recomputed=Counter({"path": 1}),
        seconds={"path": 1.23456},
        total_seconds=2.04999,
    )
    assert s.ran() == 6 and s.ran("path") == 4 and s.ran("trace") == 0
    assert s.hits() == 4 and s.hits("trace") == 4 and s.hits("path") == 0
    d = s.to_dict()
    assert d["computed"] == {"tissue": 2, "path": 3} and d["recomputed"] == {"path": 1}
    assert d["seconds"] == {"path": 1.235} and d["total_seconds"] == 2.05
    assert str(s) == "6 computed, 4 from the cache, 1 damaged entries recomputed in 2.0 s"
    s.failed["render"] += 2
    assert str(s).endswith(", 2 failed in 2.0 s")
    assert str(RunStats()) == "0 computed, 0 from the cache in 0.0 s"


def test_scene_run_exit_code_and_report_follow_failures_and_files(tmp_path):
    from intercalate.scene.run import RunStats, SceneRun

    def made(failures):
        return SceneRun(None, None, RunStats(), tmp_path, [], {}, failures)

    ok, bad = made({}), made({"render": "RuntimeError: no renderer"})
    assert (ok.exit_code, int(ok)) == (0, 0)
    assert (bad.exit_code, int(bad)) == (1, 1)
    assert ok.report is None  # no report.html written
    (tmp_path / "report.html").write_text("<html></html>")
    assert ok.report == tmp_path / "report.html"
