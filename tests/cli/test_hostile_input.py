"""Bad input and faults end in one clear error (exit 2, stderr, no traceback) or a correct
result, and nothing is created or lost on the way."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fdo.envs import make_batch, resolve_env_id
from fdo.evaluate.zero_shot import write_atomically

from .helpers import LETTER, invoke, refused


@pytest.mark.parametrize(
    "flag, value", [("--hidden", "abc"), ("--adam-betas", "x"), ("--perception-hidden", "64,a")]
)
def test_train_refuses_unparsable_tuples_naming_the_flag(tmp_path, flag, value):
    out = tmp_path / "run"
    refused(invoke("train", "--env", "letter", flag, value, "--out", out), flag, "comma-separated")
    assert not out.exists()


def test_an_optional_number_is_a_number_or_none_which_unsets_the_presets(tmp_path):
    """The Point presets cap the entropy bonus's std at 1; ``none`` gives the paper's bonus."""
    import json

    out = tmp_path / "run"
    refused(invoke("train", "--env", "nav1-point", "--entropy-std-cap", "abc", "--out", out),
            "--entropy-std-cap 'abc'", "float or none")  # fmt: skip
    assert not out.exists()
    for value, want in (("none", None), ("2.5", 2.5)):
        run = tmp_path / value
        result = invoke("train", "--env", "nav1-point", "--entropy-std-cap", value, "--quiet",
                        "--total-steps", 2048, "--eval-every", 10**8, "--eval-episodes", 1,
                        "--eval-tasks", "dnf", "--out", run)  # fmt: skip
        assert result.exit_code == 0, result.output
        config = json.loads((run / "config.json").read_text())
        assert config["ppo"]["entropy_std_cap"] == want


def test_a_mistyped_world_suggests_the_nearest_and_creates_nothing(tmp_path):
    out = tmp_path / "run"
    refused(invoke("train", "--env", "nav1-pont", "--out", out), "did you mean 'nav1-point'")
    assert not out.exists()
    with pytest.raises(ValueError, match="did you mean 'letter'"):
        resolve_env_id("leter")


def test_resume_into_a_directory_without_a_checkpoint_is_refused(tmp_path):
    refused(invoke("train", "--env", "letter", "--resume", "--out", tmp_path), "nothing to resume")
    assert list(tmp_path.iterdir()) == []


def test_task_errors_go_to_stderr_only():
    fdo = [sys.executable, "-m", "fdo.cli.main"]
    out = subprocess.run([*fdo, "task", "a ; ("], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and out.stdout == ""
    assert "error:" in out.stderr and "Traceback" not in out.stderr


def test_eval_bounds_its_episodes_and_reports_an_unwritable_json(tmp_path):
    refused(invoke("eval", "--checkpoint", LETTER, "--episodes", "99999999999999999999"),
            usage=True)  # fmt: skip
    if Path("/dev/full").exists():
        result = invoke("eval", "--checkpoint", LETTER, "--episodes", 2, "--json", "/dev/full")
        refused(result, "cannot write /dev/full")


def test_an_atomic_write_leaves_the_old_file_when_it_fails(tmp_path, monkeypatch):
    path = tmp_path / "out.json"
    path.write_text("old")

    def full(self, text):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "write_text", full)
    with pytest.raises(OSError, match=f"cannot write {path}"):
        write_atomically(path, "new")
    monkeypatch.undo()
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["out.json"]


@pytest.mark.parametrize("n, message", [(2.5, "integer"), ("4", "integer"), (True, "integer"),
                                        (0, "at least 1"), (10**6, "18.0 GB")])  # fmt: skip
def test_make_batch_takes_a_sane_integer_batch(n, message):
    with pytest.raises(ValueError, match=message):
        make_batch("fdo/Nav1-Point-v0", n)


def test_navigation_refuses_bad_layouts_and_complex_actions():
    world = make_batch("fdo/Nav1-Point-v0", 1)
    world.reset(seed=0)
    layout = world.get_layout(0)
    nan = float("nan")
    for bad, message in [
        ("junk", "NavLayout"),
        (dataclasses.replace(layout, robot=(nan, 0.0)), "finite"),
        (dataclasses.replace(layout, radius=nan), "finite"),
    ]:
        with pytest.raises(ValueError, match=message):
            world.reset(layouts=[bad])
    with pytest.raises(ValueError, match="real numbers"):
        world.step(np.array([[1 + 1j, 0]]))
    import gymnasium as gym

    import fdo.envs  # noqa: F401  (registers the ids)

    env = gym.make("fdo/Nav1-Point-v0")
    with pytest.raises(ValueError, match="NavLayout"):
        env.reset(options={"layout": "junk"})


def _nav_agent(tmp_path, scale: float = 1.0):
    import torch

    from fdo.agents import PPOAgent, preset

    world = make_batch("fdo/Nav1-Point-v0", 1)
    agent = PPOAgent(preset("nav1-point", perception_hidden=(16,), hidden=(8,)),
                     world.observation_shape, 2, world.propositions)  # fmt: skip
    with torch.no_grad():
        for p in agent.actor.parameters():
            p.mul_(scale)
    path = tmp_path / "agent.pt"
    torch.save(agent.export(), path)
    return path, world


def test_a_checkpoint_changed_in_place_is_called_corrupt(tmp_path):
    import zipfile

    from fdo.agents import CheckpointError, load_agent

    path, _ = _nav_agent(tmp_path)
    with zipfile.ZipFile(path) as z:
        info = max(z.infolist(), key=lambda i: i.file_size)  # the largest weight tensor
        offset = info.header_offset + 30 + len(info.filename) + len(info.extra)
    raw = bytearray(path.read_bytes())
    raw[offset + 8] ^= 0xFF  # one byte of stored weights, the zip's CRC now disagrees
    path.write_bytes(bytes(raw))
    with pytest.raises(CheckpointError, match="CRC"):
        load_agent(path)


def test_an_agent_whose_output_overflows_is_named_not_the_actions(tmp_path):
    from fdo.agents import load_agent

    path, world = _nav_agent(tmp_path, scale=1e30)
    agent = load_agent(path)
    obs = world.reset(seed=0)
    with pytest.raises(ValueError, match=f"output is not finite \\({path}\\)"):
        agent.act(obs, np.array([[0, 6, 6, 6, 6, 6]]))


def test_a_full_disk_while_checkpointing_is_one_clear_error_and_the_old_file_stays(
    tmp_path, monkeypatch
):
    import torch

    from fdo.agents import checkpoint

    path = tmp_path / "checkpoint.pt"
    checkpoint.save_atomic({"a": 1}, path)

    def full(obj, fh):
        raise RuntimeError("[enforce fail at inline_container.cc:672] . PytorchStreamWriter "
                           "failed writing file data/0: file write failed")  # fmt: skip

    monkeypatch.setattr(torch, "save", full)
    monkeypatch.setattr(checkpoint, "_why_write_failed", lambda err, folder: "no space left")
    with pytest.raises(checkpoint.CheckpointWriteError, match="no space left.*intact"):
        checkpoint.save_atomic({"a": 2}, path)
    monkeypatch.undo()
    assert torch.load(path) == {"a": 1} and [p.name for p in tmp_path.iterdir()] == [path.name]
    monkeypatch.setattr(torch, "save", full)
    out = tmp_path / "run"
    result = invoke("train", "--env", "letter", "--total-steps", 300, "--learning-starts", 100,
                    "--quiet", "--out", out)  # fmt: skip
    refused(result, "could not write")


@pytest.mark.parametrize("trainer", [{"a": 1}, [1, 2], None])
def test_convert_refuses_a_legacy_file_whose_trainer_is_junk(tmp_path, trainer):
    import torch

    from fdo.agents.checkpoint import LEGACY_FORMAT

    src = tmp_path / "old.pt"
    data = {"format": LEGACY_FORMAT}
    if trainer is not None:
        data["trainer"] = trainer
    torch.save(data, src)
    refused(invoke("convert", src, tmp_path / "new.pt"), "corrupt older fdo checkpoint")
    assert not (tmp_path / "new.pt").exists()


def test_navigation_eval_names_the_lower_bound_not_an_optimum():
    from .helpers import ROOT

    result = invoke("eval", "--checkpoint", ROOT / "checkpoints" / "nav1-point.pt", "--tasks",
                    "ltl:F green", "--episodes", 2)  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "bound / steps" in result.output and "optimality" not in result.output
    letter = invoke("eval", "--checkpoint", LETTER, "--episodes", 2)
    assert "optimality" in letter.output


def test_help_shows_no_rest_markup():
    from fdo.cli.config_options import plain

    assert plain("the ``goal_planes`` of `fdo.nets.GoalRings`") == (
        "the 'goal_planes' of 'fdo.nets.GoalRings'"
    )
    for command in ("train", "experiment", "eval"):
        out = invoke(command, "--help").output
        assert "``" not in out, command


def test_ctrl_c_during_eval_keeps_the_episodes_done_so_far(tmp_path, monkeypatch):
    import json

    from fdo.evaluate import zero_shot

    real, calls = zero_shot._evaluate_batch, []

    def batch(*args):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        real(*args)

    monkeypatch.setattr(zero_shot, "_evaluate_batch", batch)
    out = tmp_path / "eval.json"
    result = invoke("eval", "--checkpoint", LETTER, "--episodes", 250, "--json", out)
    assert result.exit_code == 130, result.output
    assert "interrupted: 100 of 250 episodes done" in result.output
    assert len(json.loads(out.read_text())["episodes"]) == 100  # the finished batch is kept


def test_train_help_groups_the_flags_by_learner():
    import dataclasses

    from fdo.agents.config import DQN_FIELDS, EVAL_FIELDS, PPO_FIELDS, TrainConfig

    shared = {f.name for f in dataclasses.fields(TrainConfig)}
    assert set(EVAL_FIELDS) <= shared and {"dqn", "ppo"} <= shared
    assert not (set(DQN_FIELDS) & set(PPO_FIELDS)) and not (shared & set(DQN_FIELDS))
    out = invoke("train", "--help").output
    panels = ["Shared by every learner", "DQN (grid worlds)", "PPO (continuous worlds)"]
    assert all(p in out for p in panels)
    assert out.index("DQN (grid worlds)") < out.index("--eps-init") < out.index("PPO (continuous")
    assert out.index("PPO (continuous worlds)") < out.index("--ppo-steps")


def test_the_navigation_gym_face_refuses_a_complex_action():
    import gymnasium as gym

    import fdo.envs  # noqa: F401  (registers the ids)

    env = gym.make("fdo/Nav1-Point-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="real numbers"):
        env.step(np.array([1 + 1j, 0]))
