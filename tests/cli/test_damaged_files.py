"""Damaged, foreign and newer files, and outputs that cannot be written: each ends in one clear
error (exit 2, ``error: ...`` on stderr, no traceback) naming the problem, and no command leaves
a 0-byte or partial file behind."""

import errno
import os
import struct
import zipfile
from pathlib import Path

import pytest
import torch

from fdo.agents import CheckpointError, load_agent, load_trainer
from fdo.agents.checkpoint import convert_legacy_checkpoint

from .helpers import LETTER, ROOT, invoke, refused

LEGACY = ROOT / "tests" / "data" / "legacy-trainer-v1.pt"


def _copy(src, dst: Path, **changes) -> Path:
    """``src`` (an agent file) with ``changes`` to its top-level entries, at ``dst``."""
    data = torch.load(src, weights_only=True)
    config = dict(data["config"], **changes.pop("config", {}))
    torch.save({**data, "config": config, **changes}, dst)
    return dst


def test_an_agent_of_a_world_not_registered_here_names_the_world_not_corruption(
    tmp_path, monkeypatch
):
    from fdo.envs.registry import ENV_SPECS

    path = _copy(LETTER, tmp_path / "agent.pt", config={"env": "xyz/World-v0"})
    result = invoke("eval", "--checkpoint", path, "--episodes", 1)
    refused(result, "world 'xyz/World-v0'", "not registered in this process", "ENV_SPECS")
    assert "corrupt" not in result.output
    monkeypatch.setitem(ENV_SPECS, "xyz/World-v0", ENV_SPECS["fdo/Letter-v0"])
    assert load_agent(path).config.env == "xyz/World-v0"  # registered as it says: it loads


def test_a_resumable_checkpoint_of_an_unregistered_world_names_it(tmp_path):
    from fdo.agents.checkpoint import save_trainer
    from fdo.agents.options.dqn.trainer import DQNTrainer
    from tests.agents.test_training import tiny

    path = tmp_path / "checkpoint.pt"
    save_trainer(DQNTrainer(tiny()), path)
    data = torch.load(path, weights_only=True)
    data["config"]["env"] = "xyz/World-v0"
    torch.save(data, path)
    with pytest.raises(CheckpointError, match="world 'xyz/World-v0', which is not registered"):
        load_trainer(path)


def _member_data(raw: bytes, info: zipfile.ZipInfo) -> int:
    """Where a stored member's bytes start (its local header's own name and extra lengths)."""
    n, m = struct.unpack("<HH", raw[info.header_offset + 26 : info.header_offset + 30])
    return info.header_offset + 30 + n + m


def test_convert_checks_the_crcs_of_the_legacy_file(tmp_path):
    raw = bytearray(LEGACY.read_bytes())
    with zipfile.ZipFile(LEGACY) as z:
        info = max((i for i in z.infolist() if "/data/" in i.filename), key=lambda i: i.file_size)
    raw[_member_data(raw, info) + 8] ^= 0xFF  # one byte of a weight tensor
    bad = tmp_path / "old.pt"
    bad.write_bytes(bytes(raw))
    with pytest.raises(CheckpointError, match="CRC"):
        convert_legacy_checkpoint(bad, tmp_path / "new.pt")
    refused(invoke("convert", bad, tmp_path / "new.pt"), "damaged checkpoint", info.filename)
    assert list(tmp_path.iterdir()) == [bad]


# one bit or byte of the central directory's entry of the first member
HEADER_DAMAGE = {"encrypted": (8, 0x01, "or"), "method-99": (10, 99, "set"),
                 "deflate": (10, 8, "set"), "bzip2": (10, 12, "set"),
                 "lzma": (10, 14, "set")}  # fmt: skip


def _damaged(src, dst: Path, damage: str) -> Path:
    raw = bytearray(Path(src).read_bytes())
    at = raw.find(b"PK\x01\x02")
    offset, value, how = HEADER_DAMAGE[damage]
    raw[at + offset] = raw[at + offset] | value if how == "or" else value
    dst.write_bytes(bytes(raw))
    return dst


@pytest.mark.parametrize("damage", list(HEADER_DAMAGE))
def test_a_damaged_zip_header_is_a_damaged_checkpoint(tmp_path, damage):
    path = _damaged(LETTER, tmp_path / "agent.pt", damage)
    with pytest.raises(CheckpointError, match="damaged checkpoint"):
        load_agent(path)
    with pytest.raises(CheckpointError, match="damaged checkpoint"):
        load_trainer(path)
    with pytest.raises(CheckpointError, match="damaged checkpoint"):
        convert_legacy_checkpoint(_damaged(LEGACY, tmp_path / "old.pt", damage), tmp_path / "n")
    assert not (tmp_path / "n").exists()


def test_every_command_that_loads_a_checkpoint_calls_a_damaged_one_damaged(tmp_path):
    agent = _damaged(LETTER, tmp_path / "agent.pt", "encrypted")
    run = tmp_path / "run"
    run.mkdir()
    _damaged(LETTER, run / "checkpoint.pt", "method-99")
    commands = [
        ("eval", "--checkpoint", agent, "--episodes", 1),
        ("solve", "--checkpoint", agent, "--task", "a"),
        ("demo", "--checkpoint", agent, "--episodes", 1, "--out", tmp_path / "demo"),
        ("experiment", "fig10", "--checkpoint", agent, "--out", tmp_path / "fig10"),
        ("train", "--env", "letter", "--resume", "--quiet", "--out", run),
        ("convert", _damaged(LEGACY, tmp_path / "old.pt", "bzip2"), tmp_path / "new.pt"),
    ]
    for args in commands:
        refused(invoke(*args), "damaged checkpoint")
    assert not (tmp_path / "new.pt").exists()


def test_a_newer_format_is_called_newer_naming_both_versions(tmp_path):
    agent = _copy(LETTER, tmp_path / "agent.pt", format="fdo-agent-v3")
    with pytest.raises(CheckpointError, match=r"'fdo-agent-v3', newer than .*'fdo-agent-v2'"):
        load_agent(agent)
    run = tmp_path / "run"
    run.mkdir()
    torch.save({"format": "fdo-trainer-v3", "config": {}, "state": {}}, run / "checkpoint.pt")
    with pytest.raises(CheckpointError, match=r"'fdo-trainer-v3', newer than .*'fdo-trainer-v2'"):
        load_trainer(run / "checkpoint.pt")
    refused(invoke("train", "--env", "letter", "--resume", "--quiet", "--out", run),
            "'fdo-trainer-v3', newer than this fdo reads ('fdo-trainer-v2')")  # fmt: skip
    refused(invoke("eval", "--checkpoint", agent), "newer than this fdo reads")


def test_a_world_suggestion_is_a_registered_id_in_its_own_case():
    from fdo.envs import ENV_SPECS, ROBOT_SPECS, resolve_env_id

    for env_id in [*ENV_SPECS, *ROBOT_SPECS]:
        with pytest.raises(ValueError, match=f"did you mean '{env_id}'\\?"):
            resolve_env_id(env_id.lower())
    refused(invoke("show", "--env", "fdo/letter-v0", "--out", "x.png"), "'fdo/Letter-v0'",
            usage=True)  # fmt: skip


def test_a_huge_world_id_is_echoed_cut_short(tmp_path):
    from fdo.envs import resolve_env_id

    huge = "x" * 100_000
    with pytest.raises(ValueError) as caught:
        resolve_env_id(huge)
    assert "x" * 79 + "…'" in str(caught.value) and len(str(caught.value)) < 1000
    result = invoke("train", "--env", huge, "--out", tmp_path / "run")
    refused(result, "…")
    assert len(result.output) < 1000
    result = invoke("show", "--scenario", huge, "--out", tmp_path / "x.png")
    refused(result, "…", usage=True)
    assert len(result.output) < 1000
    path = _copy(LETTER, tmp_path / "agent.pt", config={"env": huge})
    with pytest.raises(CheckpointError) as caught:
        load_agent(path)
    assert len(str(caught.value)) < 1000


class _FullDisk:
    """A file whose writes fail as on a full disk."""

    def __init__(self, fh):
        self.fh = fh

    def write(self, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.fh.close()


def _full_disk(monkeypatch):
    from fdo.cli import common

    real = os.fdopen
    monkeypatch.setattr(common.os, "fdopen", lambda fd, mode: _FullDisk(real(fd, mode)))


def test_show_on_a_full_disk_leaves_no_file(tmp_path, monkeypatch):
    _full_disk(monkeypatch)
    out = tmp_path / "layout.png"
    refused(invoke("show", "--out", out), f"cannot write {out}", "no space left")
    assert list(tmp_path.iterdir()) == []


def test_solve_checks_its_gif_before_the_episode_and_leaves_none_on_a_full_disk(
    tmp_path, monkeypatch
):
    for bad in (tmp_path / "episode.png", tmp_path / "episode", Path("/dev/full")):
        result = invoke("solve", "--checkpoint", LETTER, "--task", "a", "--gif", bad)
        refused(result, f"cannot write {bad}", ".gif")
        assert "solved" not in result.output  # refused before the episode ran
    _full_disk(monkeypatch)
    gif = tmp_path / "episode.gif"
    refused(invoke("solve", "--checkpoint", LETTER, "--task", "a", "--gif", gif),
            f"cannot write {gif}", "no space left")  # fmt: skip
    assert list(tmp_path.iterdir()) == []


def test_convert_to_a_full_disk_or_a_device_is_one_clear_error(tmp_path, monkeypatch):
    def full(obj, fh):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(torch, "save", full)
    new = tmp_path / "new.pt"
    refused(invoke("convert", LEGACY, new), f"could not write {new}", "no space left")
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    if Path("/dev/full").is_char_device():
        real = os.replace

        def replace(src, dst):  # a device is written into, never replaced by a file
            assert Path(dst) != Path("/dev/full"), "would replace /dev/full"
            real(src, dst)

        monkeypatch.setattr(os, "replace", replace)
        refused(invoke("convert", LEGACY, "/dev/full"), "could not write /dev/full")
        assert Path("/dev/full").is_char_device()


def test_train_plot_and_fig10_name_the_file_a_full_disk_failed(tmp_path, monkeypatch):
    from contextlib import contextmanager

    from fdo.agents import run
    from fdo.evaluate import fig10
    from fdo.viz import curves

    def full(path):
        def fails(*args, **kwargs):
            raise OSError(errno.ENOSPC, "No space left on device", str(path))

        return fails

    out = tmp_path / "run"
    monkeypatch.setattr(run, "run_lock", contextmanager(full(out / ".lock")))
    refused(invoke("train", "--env", "letter", "--quiet", "--out", out),
            f"cannot write {out / '.lock'}", "no space left")  # fmt: skip
    monkeypatch.undo()
    monkeypatch.setattr(run, "_tensorboard", full(out / "tb"))
    refused(invoke("train", "--env", "letter", "--quiet", "--out", out),
            f"cannot write {out / 'tb'}")  # fmt: skip
    monkeypatch.setattr(curves, "plot_dirs", full(tmp_path / "curves.png"))
    refused(invoke("plot", tmp_path), f"cannot write {tmp_path / 'curves.png'}", "no space left")
    monkeypatch.setattr(fig10, "figure10", full(tmp_path / "f" / "fig10.png"))
    refused(invoke("experiment", "fig10", "--checkpoint", LETTER, "--out", tmp_path / "f"),
            f"cannot write {tmp_path / 'f' / 'fig10.png'}")  # fmt: skip


def test_a_symbolic_link_loop_as_an_output_is_named(tmp_path):
    loop = tmp_path / "loop"
    loop.symlink_to("loop")
    png, gif = tmp_path / "loop.png", tmp_path / "loop.gif"
    png.symlink_to("loop.png")
    gif.symlink_to("loop.gif")
    refused(invoke("convert", LEGACY, loop), f"cannot write {loop}", "symbolic link loop")
    refused(invoke("show", "--out", png), f"cannot write {png}", "symbolic link loop")
    refused(invoke("show", "--out", loop / "x.png"), "symbolic link loop")
    refused(invoke("solve", "--checkpoint", LETTER, "--task", "a", "--gif", gif), "link loop")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loop", "loop.gif", "loop.png"]


def test_a_dangling_symbolic_link_as_an_output_is_written_through(tmp_path):
    link = tmp_path / "layout.png"
    link.symlink_to(tmp_path / "pictures" / "layout.png")
    assert invoke("show", "--out", link).exit_code == 0
    assert link.is_symlink() and (tmp_path / "pictures" / "layout.png").stat().st_size > 0


def test_a_run_removes_the_temporary_files_of_a_save_killed_midway(tmp_path):
    from fdo.agents.run import train
    from tests.agents.test_training import tiny

    out = tmp_path / "run"
    (out / "snapshots").mkdir(parents=True)
    stale = [out / ".checkpoint.pt.k3j_9xq2.tmp", out / ".agent.pt.a1b2c3d4.tmp",
             out / "snapshots" / ".agent-400.pt.zz99yy88.tmp"]  # fmt: skip
    kept = [out / "notes.tmp", out / ".checkpoint.pt.tmp", out / "snapshots" / "agent-400.pt"]
    for path in stale + kept:
        path.write_bytes(b"half")
    train(tiny(total_steps=200), out, progress=False)
    assert not any(p.exists() for p in stale) and all(p.exists() for p in kept)
