"""The grid worlds need no MuJoCo (the ``nav`` extra): without it the grid agents run, and a
Navigation world, agent or training run is one clear error naming the extra."""

import json
import subprocess
import sys

from .helpers import LETTER, ROOT

BLOCKED = """
import json, sys
sys.modules["mujoco"] = None  # `import mujoco` raises ImportError from here on
from typer.testing import CliRunner
from fdo.cli.main import app
out = []
for args in json.loads(sys.argv[1]):
    res = CliRunner().invoke(app, args)
    out.append([res.exit_code, res.output, repr(res.exception)])
print(json.dumps(out))
"""


def test_grids_run_without_mujoco_and_navigation_names_the_extra(tmp_path):
    nav = str(ROOT / "checkpoints" / "nav1-point.pt")
    commands = [
        ["eval", "--checkpoint", LETTER, "--tasks", "dnf", "--episodes", "3"],
        ["eval", "--checkpoint", nav, "--episodes", "1"],
        ["train", "--env", "nav1-point", "--total-steps", "100", "--out", str(tmp_path / "r")],
        ["show", "--env", "fdo/PointLtl2-v0"],
    ]
    res = subprocess.run([sys.executable, "-c", BLOCKED, json.dumps(commands)], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert res.returncode == 0, res.stderr
    (grid, *navigation) = json.loads(res.stdout.splitlines()[-1])
    assert grid[0] == 0 and "success" in grid[1], grid
    for code, output, exception in navigation:
        assert code == 2 and "Traceback" not in output, (output, exception)
        assert "pip install 'fdo[nav]'" in output, output
