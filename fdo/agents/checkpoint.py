"""Files a run writes and reads, none of which can run code when opened.

``checkpoint.pt`` (resumable) holds a trainer's ``state_dict``: tensors and plain containers
only (nets, optimiser, replay rows, episodes in flight, world layouts, RNG states), read back
with ``torch.load(weights_only=True)`` into a trainer rebuilt from the saved config. Every
tensor is saved on the CPU and read onto it, so a file written on a GPU resumes on a CPU and the
other way round (the device is the caller's, not the config's). Older checkpoints pickled the
whole trainer; they are refused with a message, and
`convert_legacy_checkpoint` (``fdo convert``) rewrites one, reading only the classes such a
trainer is made of.
"""

from __future__ import annotations

import errno
import os
import pickle
import re
import tempfile
import zipfile
from pathlib import Path

import torch

from fdo.agents.config import TrainConfig
from fdo.envs.labels import masks_of_indices
from fdo.envs.registry import clip

CHECKPOINT_FORMAT = "fdo-trainer-v2"
LEGACY_FORMAT = "fdo-trainer-v1"  # a pickled DQNTrainer object

# how a run executes or is watched, not what it learns: a resume may change them
RUNTIME_FIELDS = {"threads", "checkpoint_every", "snapshot_every", "eval_every", "eval_episodes"}
EXTENDABLE_FIELDS = {"total_steps"}  # a resume may move the budget (not below the steps taken)


class CheckpointError(ValueError):
    """A file that is not a readable, trustworthy fdo checkpoint."""


def config_diff(a: TrainConfig, b: TrainConfig, ignore=frozenset()) -> list[str]:
    """The fields in which two configs differ, as ``"name: a != b"``; a learner's section
    that only one has (a grid run against a Navigation one) is named once as such."""
    if a.on_policy != b.on_policy:
        learners = {True: "PPO (Box actions)", False: "DQN (discrete actions)"}
        return [
            f"env: {a.env!r} != {b.env!r}, worlds of different learners "
            f"({learners[a.on_policy]} against {learners[b.on_policy]})"
        ]
    da, db = a.flat(), b.flat()
    skip = RUNTIME_FIELDS | set(ignore)
    return [f"{k}: {da[k]!r} != {db[k]!r}" for k in da if da[k] != db[k] and k not in skip]


def save_atomic(obj, path) -> None:
    """torch.save to a temporary file of a unique name beside ``path``, then a rename: an
    interrupted save never leaves half a file, a reader never sees one, and two writers never
    share a temporary file."""
    path = Path(path)
    if path.exists() and not path.is_file():  # a device or pipe (/dev/full): never replaced
        try:
            with open(path, "wb") as fh:
                torch.save(obj, fh)
        except (OSError, RuntimeError) as err:
            if not _write_failure(err):
                raise
            raise CheckpointWriteError(
                f"could not write {path}: {_why_write_failed(err, path.parent)}"
            ) from None
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            torch.save(obj, fh)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; a checkpoint is not
        os.replace(tmp, path)
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(err, (OSError, RuntimeError)) and _write_failure(err):
            kept = f"; the last {path.name} is intact" if path.exists() else ""
            raise CheckpointWriteError(
                f"could not write {path}: {_why_write_failed(err, path.parent)}{kept}"
            ) from None
        raise


_TEMPORARY = re.compile(r"\..+\.pt\.[a-z0-9_]{8}\.tmp")
"""The name `save_atomic` gives its temporary file: ``.checkpoint.pt.k3j_9xq2.tmp``."""


def remove_stale_temporaries(out_dir) -> list[Path]:
    """Remove the temporary files of saves that were killed midway (`save_atomic`'s, beside
    ``checkpoint.pt``, ``agent.pt`` and in ``snapshots/``) from a run directory; returns them.
    Call it under the run's lock (`fdo.agents.run.run_lock`): then no save of a live process is
    in flight there, so every such file is stale."""
    out_dir = Path(out_dir)
    removed = []
    for folder in (out_dir, out_dir / "snapshots"):
        if not folder.is_dir():
            continue
        for path in folder.iterdir():
            if _TEMPORARY.fullmatch(path.name) and path.is_file() and not path.is_symlink():
                path.unlink(missing_ok=True)
                removed.append(path)
    return removed


class CheckpointWriteError(OSError):
    """A checkpoint or agent file could not be written (a full disk, say); the file it would
    have replaced is untouched."""


def _write_failure(err: BaseException) -> bool:
    if isinstance(err, OSError):
        return True
    text = str(err)  # torch's zip writer reports a failed write as a RuntimeError
    return "PytorchStreamWriter" in text or "write failed" in text or "inline_container" in text


def _why_write_failed(err: BaseException, folder: Path) -> str:
    if isinstance(err, OSError) and err.errno == errno.ENOSPC:
        return f"no space left on the device of {folder}"
    try:
        free = os.statvfs(folder).f_bavail * os.statvfs(folder).f_frsize
    except OSError:
        free = None
    if free is not None and free < 64 << 20:
        return f"no space left on the device of {folder} ({free >> 20} MiB free)"
    return err.strerror if isinstance(err, OSError) and err.strerror else "the write failed"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def read_safely(path) -> object:
    """``torch.load(weights_only=True)``: tensors and plain data only, never code. A file
    holding pickled objects gets a `CheckpointError` that says what it is and what to do."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {path}")
    _check_archive(path)
    try:
        return torch.load(path, weights_only=True, map_location="cpu")
    except pickle.UnpicklingError as err:
        found = _refused_object(err)
        if not found:  # not a pickle of objects: junk, truncated or foreign
            raise CheckpointError(
                f"{path}: not a readable fdo checkpoint (not a torch file)"
            ) from None
        raise CheckpointError(
            f"{path}: holds pickled Python objects, which fdo does not load (opening them can "
            "run code). A resumable checkpoint of an older fdo is such a file; convert it "
            f"(safely: only an fdo trainer's classes are read): fdo convert {path} NEW.pt "
            f"({found})"
        ) from None
    except Exception as err:  # truncated or foreign file
        raise CheckpointError(
            f"{path}: not a readable fdo checkpoint ({type(err).__name__}: {err})"
        ) from None


def _check_archive(path: Path) -> None:
    """A torch file is a zip archive with a CRC per member, which ``torch.load`` does not check:
    bytes changed in place would load as other weights. Test every member's CRC first (a file
    that is no zip is left to ``torch.load`` to name)."""
    if not zipfile.is_zipfile(path):
        return
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
    except Exception as err:  # a damaged header: BadZipFile, a CRC, zlib's errors,
        # an encryption flag (RuntimeError), a compression method zipfile lacks (NotImplemented)
        raise CheckpointError(
            f"{path}: damaged checkpoint, corrupt file ({type(err).__name__}: {clip(err, 200)}); "
            "use another copy"
        ) from None
    if bad is not None:
        raise CheckpointError(
            f"{path}: damaged checkpoint, corrupt file (its member {bad} fails its CRC check: "
            "the bytes changed since it was written); use another copy"
        )


def newer_format(tag, known) -> str | None:
    """What to say of a file whose format tag ``tag`` is a later version (``...-vN``) of one of
    the ``known`` tags this fdo reads, else None."""
    version = re.fullmatch(r"(.+)-v(\d+)", tag) if isinstance(tag, str) else None
    if version is None:
        return None
    ours = [m for m in (re.fullmatch(r"(.+)-v(\d+)", k) for k in known) if m]
    ours = [m for m in ours if m[1] == version[1]]
    if not ours:
        return None
    newest = max(ours, key=lambda m: int(m[2]))
    if int(version[2]) <= int(newest[2]):
        return None
    return (
        f"written in format {clip(tag)!r}, newer than this fdo reads ({newest[0]!r}): open it "
        "with the fdo that wrote it, or upgrade this one"
    )


def check_world(env) -> None:
    """A `CheckpointError` when the world a file was trained on, ``env``, is not registered in
    this process (a world another program added): building its agent would fail on it, and the
    file itself is fine."""
    from fdo.envs.registry import NAV_MISSING, resolve_env_id

    if not isinstance(env, str) or not env:
        return  # the config's own checks name it
    try:
        resolve_env_id(env)
    except ValueError as err:
        if env.lower() in NAV_MISSING:  # a Navigation world in a process without MuJoCo
            raise CheckpointError(str(err)) from None
        if ":" in env:  # your own Gymnasium env, whose module is not importable here
            raise CheckpointError(
                f"the agent was trained on your own env {clip(env)!r}: {err}"
            ) from None
        raise CheckpointError(
            f"the agent was trained on world {clip(env)!r}, which is not registered in this "
            "process: fdo builds the worlds of fdo.envs.registry's ENV_SPECS (grid worlds) and "
            "ROBOT_SPECS (continuous worlds); register it with an EnvSpec entry there, in "
            "fdo/envs/registry.py or from Python before loading the file (docs/envs.md, 'Adding "
            "a world'), or with gymnasium.register as your own env (docs/envs.md, 'Your own "
            "world')"
        ) from None


def _refused_object(err: pickle.UnpicklingError) -> str | None:
    """The line of a weights-only refusal that names the object the file wanted built."""
    lines = [ln.strip() for ln in str(err).splitlines() if "GLOBAL" in ln or "got <" in ln]
    return lines[0][:200] if lines else None


def save_trainer(trainer, path) -> None:
    """Everything a resume needs, checked finite first: a diverged run keeps its last good
    checkpoint."""
    trainer.check_health()
    save_atomic(
        {
            "format": CHECKPOINT_FORMAT,
            "learner": type(trainer).__name__,
            "config": trainer.config.to_dict(),
            "state": trainer.state_dict(),
        },
        path,
    )


def read_trainer_file(path) -> dict:
    """The checked dict of a resumable checkpoint (format tag, config, state)."""
    data = read_safely(path)
    tag = data.get("format") if isinstance(data, dict) else None
    if tag != CHECKPOINT_FORMAT:
        newer = newer_format(tag, (CHECKPOINT_FORMAT, LEGACY_FORMAT))
        if newer:
            raise CheckpointError(f"{path}: {newer}")
        what = "format tag missing" if tag is None else f"its format is {clip(tag)!r}"
        raise CheckpointError(f"{path}: not an fdo training checkpoint ({what})")
    if not isinstance(data.get("config"), dict) or not isinstance(data.get("state"), dict):
        raise CheckpointError(f"{path}: corrupt fdo training checkpoint (no config or state)")
    return data


# The classes an older fdo's pickled trainer holds, and nothing else: a legacy file is read with
# the weights-only unpickler widened by exactly these, so converting one never runs other code.
# (name in the file, where it lives today); read by `convert_legacy_checkpoint`.
_LEGACY_CLASSES = (
    ("fdo.agents.train.Trainer", "fdo.agents.options.dqn.trainer.DQNTrainer"),
    ("fdo.agents.train.Stats", "fdo.agents.base.Stats"),
    ("fdo.agents.ltl_dqn.FormulaTrainer", "fdo.agents.formula.dqn.FormulaTrainer"),
    ("fdo.agents.agent.Agent", "fdo.agents.options.dqn.agent.DQNAgent"),
    ("fdo.agents.formula_agent.FormulaAgent", "fdo.agents.formula.agent.FormulaAgent"),
    ("fdo.agents.buffer.EpisodeReplay", "fdo.agents.off_policy.replay.EpisodeReplay"),
    ("fdo.agents.buffer.FormulaReplay", "fdo.agents.off_policy.replay.FormulaReplay"),
    ("fdo.agents.config.TrainConfig", "fdo.agents.config.TrainConfig"),
    ("fdo.agents.curriculum.Curriculum", "fdo.agents.options.curriculum.Curriculum"),
    ("fdo.agents.subgoals.SubgoalSpace", "fdo.agents.options.subgoals.SubgoalSpace"),
    ("fdo.envs.core.Layout", "fdo.envs.grid.layout.Layout"),
    ("fdo.envs.letter.BatchedLetterWorld", "fdo.envs.grid.letter.BatchedLetterWorld"),
    ("fdo.envs.room.BatchedRoomWorld", "fdo.envs.grid.room.BatchedRoomWorld"),
    *(
        (f"fdo.logic.formula.{n}", f"fdo.logic.ttl.formula.{n}")
        for n in ("AnyOf", "Choice", "Constant", "Literal", "Reach", "Sequence", "Until")
    ),
    *(
        (f"fdo.nets.{m}", f"fdo.nets.{m}")
        for m in (
            "critics.FormulaCritic",
            "critics.GoalPlanes",
            "critics.OptionCritic",
            "critics.SequenceValue",
            "formula.GRUFormulaEncoder",
            "formula.RGCNFormulaEncoder",
            "perception.CNN",
            "sequence.ChainGCN",
        )
    ),
    *(
        (f"torch.nn.modules.{m}", f"torch.nn.modules.{m}")
        for m in (
            "activation.ReLU",
            "container.Sequential",
            "conv.Conv2d",
            "flatten.Flatten",
            "linear.Linear",
            "rnn.GRU",
            "sparse.Embedding",
        )
    ),
    ("torch.optim.adam.Adam", "torch.optim.adam.Adam"),
    ("collections.deque", "fdo.agents.checkpoint._plain_list"),
    ("collections.defaultdict", "fdo.agents.checkpoint._plain_dict"),
    ("builtins.bytes", "builtins.bytes"),
    ("builtins.dict", "builtins.dict"),
    # numpy's own reconstructors of arrays, dtypes and random generators
    ("numpy._core.multiarray._reconstruct", "numpy._core.multiarray._reconstruct"),
    ("numpy.dtype", "numpy.dtype"),
    ("numpy.ndarray", "numpy.ndarray"),
    ("numpy.random._pcg64.PCG64", "numpy.random._pcg64.PCG64"),
    ("numpy.random._pickle.__bit_generator_ctor", "numpy.random._pickle.__bit_generator_ctor"),
    ("numpy.random._pickle.__generator_ctor", "numpy.random._pickle.__generator_ctor"),
    ("numpy.random.bit_generator.SeedSequence", "numpy.random.bit_generator.SeedSequence"),
    (
        "numpy.random.bit_generator.__pyx_unpickle_SeedSequence",
        "numpy.random.bit_generator.__pyx_unpickle_SeedSequence",
    ),
)


def _plain_dict(*factory) -> dict:
    """Stands in for ``collections.defaultdict`` (the optimiser's state) when a legacy file is
    read: the weights-only unpickler fills only plain dicts, and nothing here needs a default."""
    return {}


def _plain_list(items=(), maxlen=None) -> list:
    """Stands in for ``collections.deque`` (the curriculum's window) likewise: a list, which
    ``Curriculum.state_dict`` reads the same way."""
    return list(items)


def _resolve(path: str):
    import importlib

    module, _, name = path.rpartition(".")
    return getattr(importlib.import_module(module), name)


def convert_legacy_checkpoint(src, dst) -> str:
    """Rewrite a resumable checkpoint of an older fdo (a pickled trainer) in today's format.

    The file is read with the weights-only unpickler, widened by exactly the classes such a
    trainer is made of (`_LEGACY_CLASSES`); any other global in it (``os.system``, say) is
    refused before anything is built, so converting never runs code the file names. The
    unpickled trainer has today's attribute names, so its own ``state_dict`` writes it."""
    import numpy as np

    allowed = [(_resolve(today), name) for name, today in _LEGACY_CLASSES]
    allowed += [getattr(np.dtypes, n) for n in dir(np.dtypes) if n.endswith("DType")]
    _check_archive(Path(src))  # damaged bytes would convert into a file with valid CRCs
    try:
        with torch.serialization.safe_globals(allowed):
            data = torch.load(src, weights_only=True, map_location="cpu")
    except pickle.UnpicklingError as err:
        what = _refused_object(err) or "not a torch file"
        raise CheckpointError(
            f"{src}: not an fdo checkpoint of a known older format ({what})"
        ) from None
    except Exception as err:  # truncated or foreign
        raise CheckpointError(
            f"{src}: not a readable checkpoint ({type(err).__name__}: {err})"
        ) from None
    if isinstance(data, dict) and data.get("format") == LEGACY_FORMAT:
        trainer = data.get("trainer")
        if not hasattr(trainer, "state_dict") or not hasattr(trainer, "check_health"):
            what = "missing" if trainer is None else f"a {type(trainer).__name__}"
            raise CheckpointError(
                f"{src}: corrupt older fdo checkpoint (its trainer is {what}, not an fdo trainer)"
            )
        try:
            # an older config is one flat object (unpickled past its constructor): rebuilt
            # with today's sections, for the trainer and the agent alike
            trainer.config = trainer.agent.config = TrainConfig.from_dict(vars(trainer.config))
            if hasattr(trainer, "ep_labels"):  # its episodes' labels were indices (-1: none)
                trainer.ep_labels = masks_of_indices(trainer.ep_labels)
            save_trainer(trainer, dst)
        except (AttributeError, KeyError, TypeError, ValueError) as err:
            raise CheckpointError(
                f"{src}: corrupt older fdo checkpoint ({type(err).__name__}: {err})"
            ) from None
        return "resumable checkpoint"
    if isinstance(data, dict) and data.get("format") == CHECKPOINT_FORMAT:
        raise CheckpointError(f"{src} is already in today's format")
    newer = newer_format(data.get("format") if isinstance(data, dict) else None,
                         (CHECKPOINT_FORMAT, LEGACY_FORMAT))  # fmt: skip
    if newer:
        raise CheckpointError(f"{src}: {newer}")
    raise CheckpointError(f"{src}: not an fdo file of a known older format")
