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


def test_show_drives_a_navigation_world_into_a_gif(tmp_path):
    out = tmp_path / "nav.gif"
    result = CliRunner().invoke(
        app, ["show", "--env", "nav1-point", "--controller", "random", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    frames = iio.imread(out, index=None)
    # the first frame, one every 4 steps, the last (a GIF writes a repeated frame once)
    assert frames.shape[1:] == (256, 256, 3) and 300 // 4 <= len(frames) <= 300 // 4 + 2
    assert not (frames[0] == frames[-1]).all()  # the robot moved
    refused = CliRunner().invoke(
        app, ["show", "--env", "letter", "--controller", "random", "--out", str(out)]
    )
    assert refused.exit_code == 2 and "not one" in refused.output
