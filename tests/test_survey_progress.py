"""survey/progress.py: the progress line of a survey in a log (a line per interval, none in
between) and on a terminal (one line redrawn, messages above it), its rate and time left,
and durations as H:MM:SS. (The survey's own use of it: test_survey_runner.py.)"""

from __future__ import annotations

import io

import pytest

from intercalate.survey.progress import Progress, format_duration


def test_progress_lines_when_not_a_terminal():
    buf = io.StringIO()
    p = Progress(10, stream=buf, interval=0.0, tty=False)
    p.update(3, failed=1)
    p.open_total = True
    p.add_total(5)
    p.update(2)
    p.close()
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("survey  3/10") and "failed 1" in lines[0]
    assert "/15+" in lines[-2] and "? left" in lines[-2]
    assert "\r" not in buf.getvalue()
    # with the default interval, a log gets no more than the first and the last line
    buf = io.StringIO()
    p = Progress(100, stream=buf, tty=False)
    for _ in range(100):
        p.update()
    p.close()
    assert len(buf.getvalue().splitlines()) == 2
    assert "100/100" in buf.getvalue().splitlines()[-1]


def test_progress_on_a_terminal():
    buf = io.StringIO()
    p = Progress(4, stream=buf, tty=True)
    p.update(2)
    p.message("hello")
    p.update(2)
    p.close()
    text = buf.getvalue()
    assert text.startswith("\r") and text.endswith("\n") and "hello\n" in text
    assert "[" in text and "4/4" in text and "elapsed" in text


def test_progress_rate_and_eta():
    p = Progress(10, enabled=False)
    p.start -= 10.0  # as if started 10 s ago
    p.update(5)
    assert p.rate == pytest.approx(0.5, rel=0.05)
    assert p.remaining_seconds == pytest.approx(10.0, rel=0.05)
    assert "/min" in p.line()
    assert format_duration(3725) == "1:02:05" and format_duration(None) == "?"


def test_durations():
    assert format_duration(0) == "0:00:00" and format_duration(59.6) == "0:01:00"
    assert format_duration(float("nan")) == "?" and format_duration(float("inf")) == "?"
