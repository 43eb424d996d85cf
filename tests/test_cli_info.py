"""``intercalate info`` (:mod:`intercalate.cli.info`)."""

from intercalate.cli import main


def test_info(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "energy kernel" in out and "cores" in out
