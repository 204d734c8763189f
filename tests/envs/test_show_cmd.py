"""``fdo show`` writes a PNG of the layout and prints it."""

import imageio.v3 as iio
from typer.testing import CliRunner

from fdo.cli.main import app


def test_show_writes_png(tmp_path):
    out = tmp_path / "room.png"
    result = CliRunner().invoke(app, ["show", "--env", "room", "--seed", "3", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert iio.imread(out).shape == (9 * 24, 9 * 24, 3)
    assert "#########" in result.output and "@" in result.output


def test_show_scenario_and_bad_env(tmp_path):
    out = tmp_path / "fig2.png"
    result = CliRunner().invoke(app, ["show", "--scenario", "figure2", "--out", str(out)])
    assert result.exit_code == 0 and "optimal 6" in result.output and out.exists()
    result = CliRunner().invoke(app, ["show", "--env", "nope", "--out", str(out)])
    assert result.exit_code != 0 and "known" in result.output
