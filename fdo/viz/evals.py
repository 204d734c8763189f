"""The learning-curve files of runs: ``evals.csv`` read leniently (rows cut short, unparsable
or non-finite skipped with a warning), the runs of an experiment grid or of ``fdo train``
directories, and their configs (`fdo.viz.curves` draws them)."""

from __future__ import annotations

import csv
import json
import math
import sys
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

METRICS = ("success", "return", "optimality")
"""The metrics an evaluation row holds."""

REQUIRED = ("env_steps", "family", *METRICS)
"""The columns of an ``evals.csv`` that the curves need."""
EXTRA = ("episodes", "success_ci", "return_ci", "optimality_ci")
"""Further columns kept where a file has them (the episodes per point, the 95% half-widths)."""


def _stderr(text: str) -> None:
    print(text, file=sys.stderr)


def _lines(numbers: list[int]) -> str:
    shown = ", ".join(str(n) for n in numbers[:5])
    return f"line{'s' * (len(numbers) > 1)} {shown}" + (", ..." if len(numbers) > 5 else "")


def read_evals(
    path: Path, warn: Callable[[str], None] | None = None
) -> dict[tuple[str, int], dict[str, float]]:
    """(family, env_steps) -> metrics: success, return and optimality, and those of `EXTRA` the
    file has. A resumed run may have evaluated a step twice (after its last checkpoint, then
    again after the resume); the later row wins. A row cut short or unreadable (a run stopped
    while writing it) is skipped, and so is a value that is not finite (that value alone); each
    is told through ``warn`` (default: a ``warning: ...`` line on stderr). A file that cannot
    be read or lacks a needed column raises ValueError naming the file (and the columns)."""
    warn = warn or _stderr
    path = Path(path)
    rows: dict[tuple[str, int], dict[str, float]] = {}
    malformed, non_finite = [], []
    try:
        with path.open(newline="") as fh:
            reader = csv.DictReader(fh)
            header = reader.fieldnames or []
            missing = [c for c in REQUIRED if c not in header]
            if missing:
                has = f"its columns: {', '.join(header)}" if header else "it is empty"
                raise ValueError(
                    f"{path} has no column{'s' * (len(missing) > 1)} {', '.join(missing)} "
                    f"({has}); an evals.csv as fdo train writes it has {', '.join(REQUIRED)}"
                )
            wanted = [c for c in (*METRICS, *EXTRA) if c in header]
            for row in reader:
                try:
                    if None in row or not row["family"]:  # more fields than the header
                        raise ValueError
                    key = (row["family"], int(row["env_steps"]))
                    values = {c: float(row[c]) for c in wanted}
                except (TypeError, ValueError):
                    malformed.append(reader.line_num)
                    continue
                bad = [c for c, v in values.items() if not math.isfinite(v)]
                if any(not c.endswith("_ci") for c in bad):  # a 1-episode CI is NaN: no news
                    non_finite.append(reader.line_num)
                rows[key] = {c: v for c, v in values.items() if c not in bad}
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ValueError(f"cannot read {path}: {getattr(err, 'strerror', None) or err}") from None
    if malformed:
        warn(f"warning: {path}: skipped {len(malformed)} malformed row(s) ({_lines(malformed)})")
    if non_finite:
        warn(
            f"warning: {path}: skipped the values that are not finite (NaN, inf) in "
            f"{len(non_finite)} row(s) ({_lines(non_finite)})"
        )
    return rows


def exact_optimum(world: str) -> bool:
    """Whether ``world`` has an exact optimum to score the steps against (the grids' BFS). A
    Navigation world (continuous, ``ROBOT_SPECS``) has only the yardstick's lower bound: its
    "optimality" is bound / steps. A name that is no known world counts as a grid."""
    from fdo.envs.registry import ROBOT_SPECS, resolve_env_id

    try:
        return resolve_env_id(world) not in ROBOT_SPECS
    except ValueError:
        return True


Runs = dict[tuple[str, str], dict[int, dict]]
"""(world, variant) -> seed -> that run's evaluations (`read_evals`)."""
Configs = dict[tuple[str, str], list[dict]]
"""(world, variant) -> the config.json of each of its runs that has one."""


def _config(run: Path, name: str = "config.json") -> dict:
    """A run's config.json, or {} where it has none (or one that cannot be read)."""
    try:
        data = json.loads((Path(run) / name).read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def load_grid(run_dir: Path, configs: Configs | None = None, warn=None) -> Runs:
    """(world, variant) -> seed -> that run's evaluations, of an experiment folder
    (``RUN_DIR/<world>/<variant>/seed<k>/evals.csv``); ``configs``, if given, gets each run's
    config.json."""
    runs: Runs = defaultdict(dict)
    for path in sorted(Path(run_dir).glob("*/*/seed*/evals.csv")):
        seed_dir = path.parent
        seed = seed_dir.name.removeprefix("seed")
        if not seed.isdigit():
            continue
        key = (seed_dir.parent.parent.name, seed_dir.parent.name)
        runs[key][int(seed)] = read_evals(path, warn)
        if configs is not None and (config := _config(seed_dir)):
            configs.setdefault(key, []).append(config)
    if not runs:
        raise FileNotFoundError(f"no <world>/<variant>/seed<k>/evals.csv under {run_dir}")
    return dict(runs)


def is_run(folder: Path) -> bool:
    """Whether ``folder`` is one ``fdo train`` run (it holds an evals.csv)."""
    return (Path(folder) / "evals.csv").is_file()


def load_dirs(folders: list[Path], configs: Configs | None = None, warn=None) -> Runs:
    """The runs of ``fdo train`` run folders, ``fdo experiment`` grids and folders of kept
    ``<world>-evals.csv`` files (each one run of fdo on that world), together. A train
    run is a curve of its own, on the world of its config.json, labelled by its method; where
    two runs on one world share a method, by the method and the folder's name (or path)."""
    runs: Runs = {}
    singles: list[tuple[Path, dict]] = []
    for folder in dict.fromkeys(Path(f) for f in folders):  # each folder once, in order
        if is_run(folder):
            singles.append((folder, _config(folder)))
        elif folder.is_dir() and any(folder.glob("*/*/seed*/evals.csv")):
            found: Configs = {}
            for key, per_seed in load_grid(folder, found, warn).items():
                runs.setdefault(key, {}).update(per_seed)
                if configs is not None:
                    configs.setdefault(key, []).extend(found.get(key, []))
        elif folder.is_dir() and any(folder.glob("*-evals.csv")):
            for path in sorted(folder.glob("*-evals.csv")):  # kept runs' evals, one per world
                world = path.name.removesuffix("-evals.csv")
                runs.setdefault((world, "fdo"), {})[0] = read_evals(path, warn)
                kept = _config(folder, f"{world}-config.json")
                if configs is not None and kept:
                    configs.setdefault((world, "fdo"), []).append(kept)
        elif not folder.exists():
            raise FileNotFoundError(f"{folder}: no such folder")
        else:
            raise FileNotFoundError(
                f"{folder} holds neither an evals.csv (a fdo train run), "
                "<world>/<variant>/seed<k>/evals.csv (a fdo experiment grid) nor "
                "<world>-evals.csv files (runs' evaluations kept beside each other)"
            )
    for (folder, config), label in zip(singles, _labels(singles, set(runs))):
        key = (_world(config), label)
        runs[key] = {int(config.get("seed", 0)): read_evals(folder / "evals.csv", warn)}
        if configs is not None and config:
            configs[key] = [config]
    return runs


def _world(config: dict) -> str:
    return str(config.get("env", "unknown world"))


def _labels(singles: list[tuple[Path, dict]], taken: set) -> list[str]:
    """The legend names of train runs: the method, else the method and the folder's name,
    else the method and its path: the first that tells every run (of a world) apart."""
    for name in (
        lambda f, c: c.get("method", f.name),
        lambda f, c: f"{c.get('method', '?')} ({f.name})",
        lambda f, c: f"{c.get('method', '?')} ({f})",
    ):
        labels = [name(f, c) for f, c in singles]
        keys = [(_world(c), label) for (_, c), label in zip(singles, labels)]
        if len(set(keys)) == len(keys) and not set(keys) & taken:
            return labels
    return labels
