"""Bad input is refused at once: ``error: ...``, exit status 2, no traceback, nothing written."""

import os
import subprocess
import sys

import pytest

from .helpers import LETTER, ROOM, invoke, refused

# A training run small enough to finish at once if a conflicting flag pair slipped through.
TINY = ["--total-steps", "16", "--num-envs", "2", "--learning-starts", "8", "--quiet"]
TINY += ["--buffer-size", "300", "--batch-size", "8", "--v-batch-size", "4"]
TINY += ["--eval-every", "16", "--eval-episodes", "1", "--gcn-steps", "1"]


# ------------------------------------------------------------------ a checkpoint in another world
@pytest.mark.parametrize(
    "args",
    [
        ["eval", "--episodes", "2"],
        ["solve", "--task", "a"],
        ["demo", "--episodes", "1"],
    ],
)
def test_a_checkpoint_is_refused_in_another_world(args, tmp_path):
    out = tmp_path / "out"
    extra = ["--json", out] if args[0] == "eval" else ["--gif", out] if args[0] == "solve" else []
    extra += ["--out", out] if args[0] == "demo" else []
    res = invoke(*args, "--checkpoint", ROOM, "--env", "letter", *extra)
    refused(res, "room.pt", "fdo/RoomEgo-v0", "fdo/Letter-v0", "13x17x17", "5x7x7")
    assert not out.exists()


# ------------------------------------------------------------------ unknown propositions
@pytest.mark.parametrize(
    "args",
    [
        ["eval", "--tasks", "a ; zz", "--episodes", "2"],
        ["solve", "--task", "a ; zz"],
        ["demo", "--tasks", "a ; zz", "--episodes", "1"],
    ],
)
def test_a_task_naming_a_symbol_the_world_lacks_is_refused(args, tmp_path):
    out = ["--out", tmp_path / "demo"] if args[0] == "demo" else []
    res = invoke(*args, "--checkpoint", LETTER, *out)
    refused(res, "'zz'", "fdo/Letter-v0", "a, b, c, d, e")
    assert not (tmp_path / "demo").exists()


@pytest.mark.parametrize(
    "task, why",
    [
        ("true", "holds before any step"),
        ("false", "can never be satisfied"),
        (" ; ".join("abcde" * 16), "be done within 75 steps"),  # 80 letters, 75 steps
    ],
)
def test_a_task_that_no_episode_can_run_is_refused(task, why):
    refused(invoke("eval", "--checkpoint", LETTER, "--tasks", task, "--episodes", "1"), why)


# ------------------------------------------------------------------ negative seeds
OUT = "{out}"  # replaced by a path under tmp_path, which must stay unwritten


@pytest.mark.parametrize(
    "args",
    [
        ["show", "--seed", "-1", "--out", OUT],
        ["task", "--sample", "dnf", "--seed", "-1"],
        ["demo", "--seed", "-1", "--episodes", "1", "--out", OUT],
        ["eval", "--checkpoint", LETTER, "--seed", "-1", "--episodes", "1", "--json", OUT],
        ["solve", "--checkpoint", LETTER, "--task", "a", "--seed", "-1", "--gif", OUT],
        ["experiment", "fig10", "--checkpoint", LETTER, "--seed", "-1", "--out", OUT],
        ["train", "--seed", "-1", *TINY, "--out", OUT],
    ],
)
def test_a_negative_seed_is_refused(args, tmp_path):
    out = tmp_path / "out"
    refused(invoke(*[str(out) if a == OUT else a for a in args]), "--seed", usage=True)
    assert not out.exists()


def test_a_negative_planner_seed_is_refused():
    res = invoke("solve", "--checkpoint", LETTER, "--task", "a", "--planner-seed", "-1")
    refused(res, "seed must be >= 0")


# ------------------------------------------------------------------ conflicting flags
@pytest.mark.parametrize(
    "args, why",
    [
        (["--no-value", "--use-value"], "--no-value and --use-value contradict each other"),
        (["--no-her", "--use-her"], "--no-her and --use-her contradict each other"),
        (["--method", "gcn-ltl", "--encoder", "gru"], "gcn-ltl is the GCN baseline"),
        (["--method", "gru-ltl", "--encoder", "gcn"], "encoder='gcn' contradicts it"),
        (["--method", "option", "--use-value"], "only fdo learns a multi-step value V"),
        (["--method", "gru-ltl", "--use-her"], "no subgoals to relabel"),
        (["--method", "gcn-ltl", "--goal-planes", "1"], "--goal-planes"),
        (["--method", "gcn-ltl", "--q-return-bound"], "--q-return-bound"),
        (["--no-value", "--v-q-floor"], "--v-q-floor raises the targets of V"),
        (["--method", "option", "--v-q-floor"], "this run has no V"),
        (["--no-her", "--her-ratio", "0.3"], "--her-ratio sets how many failed episodes"),
        (["--method", "bogus"], "unknown method 'bogus'"),
    ],
)
def test_conflicting_training_flags_are_refused(args, why, tmp_path):
    res = invoke("train", *args, *TINY, "--out", tmp_path / "run")
    refused(res, why)
    assert not (tmp_path / "run").exists()


def test_flags_that_agree_still_train(tmp_path):
    from fdo.agents import load_agent

    res = invoke("train", "--method", "gru-ltl", "--encoder", "gru", *TINY, "--out", tmp_path)
    assert res.exit_code == 0, res.output
    assert load_agent(tmp_path / "agent.pt").config.encoder == "gru"


# ------------------------------------------------------------------ outputs checked first
def unwritable(tmp_path):
    """Paths no command can write: a pseudo file system, an existing directory, under a file."""
    (tmp_path / "folder").mkdir()
    (tmp_path / "file").write_text("x")
    return {
        "/proc": "/proc/fdo-x",
        "directory": tmp_path / "folder",
        "under a file": tmp_path / "file" / "x",
    }


@pytest.mark.parametrize("kind", ["/proc", "directory", "under a file"])
@pytest.mark.parametrize(
    "args",
    [
        ["eval", "--checkpoint", LETTER, "--episodes", "200", "--json"],
        ["solve", "--checkpoint", LETTER, "--task", "a ; b", "--gif"],
        ["show", "--out"],
    ],
)
def test_a_file_output_that_cannot_be_written_is_refused_first(args, kind, tmp_path):
    path = unwritable(tmp_path)[kind]
    res = invoke(*args, f"{path}.json" if kind == "/proc" else path)
    refused(res, "cannot write")
    assert "optimality" not in res.output and "(optimum" not in res.output, "no work was done"


@pytest.mark.parametrize("kind", ["/proc", "file", "under a file"])
@pytest.mark.parametrize(
    "args",
    [
        ["demo", "--episodes", "1", "--out"],
        ["experiment", "fig5", "--steps", "16", "--seeds", "1", "--methods", "fdo", "--out"],
        ["experiment", "fig10", "--checkpoint", LETTER, "--out"],
        ["train", *TINY, "--out"],
        ["plot", ".", "--out"],
    ],
)
def test_a_folder_output_that_cannot_be_written_is_refused_first(args, kind, tmp_path):
    paths = unwritable(tmp_path)
    path = paths["/proc"] if kind == "/proc" else paths["under a file"]
    if kind == "file":
        path = tmp_path / "file"
    res = invoke(*args, path)
    refused(res, "cannot write", str(path))
    assert (tmp_path / "file").read_text() == "x"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_refused(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        refused(invoke("show", "--out", locked / "x.png"), "cannot write")
    finally:
        locked.chmod(0o700)


def test_a_writable_output_is_left_as_it_was_by_the_check(tmp_path):
    from fdo.cli.common import check_writable

    keep = tmp_path / "keep.json"
    keep.write_text("old")
    check_writable(keep)
    check_writable(tmp_path / "new" / "deeper" / "x.json")
    check_writable(tmp_path / "run", directory=True)
    check_writable(None)
    assert keep.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["keep.json"]


# ------------------------------------------------------------------ sizes past their bound
@pytest.mark.parametrize(
    "args, why",
    [
        (["--eval-episodes", "1000000000"], "eval_episodes=1000000000 must be in 1..100,000"),
        (["--max-level", "100000"], "max_level=100000 must be >= 1 and <= 75"),
        (["--hidden", "100000,100000"], "hidden=(100000, 100000) must be 1 to 16 widths"),
        (["--buffer-size", "1000000000000"], "buffer_size=1000000000000 must be in 1.."),
        (["--batch-size", "1000000000"], "batch_size=1000000000 must be >= 1 and must not exceed"),
        (["--env", "nav1-point", "--ppo-steps", "1073741824"], "ppo_steps=1073741824 must be in"),
        (["--eval-episodes", "0"], "eval_episodes=0 must be in 1..100,000"),
        (["--num-envs", "0"], "num_envs=0 must be in 1..65,536"),
    ],
)
def test_a_size_past_its_bound_is_refused_before_anything_is_built(args, why, tmp_path):
    out = tmp_path / "run"
    refused(invoke("train", *args, "--out", out), why)
    assert not out.exists()


@pytest.mark.parametrize(
    "flag, value, why",
    [
        ("--shield-horizon", "1000000000", "shield_horizon must be <= 1000"),
        ("--shield-samples", "1000000000", "shield_samples must be <= 10000"),
        ("--shield-margin", "-100", "shield_margin must be >= 0"),
    ],
)
def test_a_shield_setting_past_its_bound_is_refused(flag, value, why):
    nav = LETTER.replace("letter.pt", "nav1-point.pt")
    refused(invoke("solve", "--checkpoint", nav, "--task", "green", flag, value), why)


# ------------------------------------------------------------------ Gymnasium ids
def test_import_fdo_alone_registers_the_worlds_with_gymnasium():
    code = "import fdo, gymnasium; env = gymnasium.make('fdo/Letter-v0'); env.reset(seed=0)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    light = "import sys, fdo; assert 'torch' not in sys.modules, 'import fdo pulled in torch'"
    done = subprocess.run([sys.executable, "-c", light], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
