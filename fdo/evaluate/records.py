"""Evaluation records: one episode (`EpisodeRecord`), their summary with 95% intervals
(`summarize`), and the ``fdo eval --json`` file they are written to and read from."""

from __future__ import annotations

import json
import math
import os
from dataclasses import MISSING, asdict, dataclass, fields
from pathlib import Path

import numpy as np


@dataclass
class EpisodeRecord:
    """One evaluated episode. A finite task: ``success`` (done within the limit), ``steps``,
    ``optimal_steps`` (the oracle's, or the yardstick's bound), outcome "success", "falsified"
    (an unsafe event) or "timeout". An infinite-horizon task runs to the world's horizon:
    ``visits`` (accepting visits), ``max_visits`` (the oracle's exact maximum on the grids, else
    None), ``success`` = no violation, outcome "horizon" or "violated"."""

    task: str
    seed: int
    success: bool
    steps: int
    optimal_steps: int | None
    # 'return' is a keyword; records are written with the key "return" (to_json)
    episode_return: float
    outcome: str = ""
    visits: int = 0
    max_visits: int | None = None
    infinite: bool = False

    @property
    def optimality(self) -> float:
        """Finite: optimal steps / steps of a success (0 otherwise). Infinite: visits / the
        exact maximum (NaN without one)."""
        if self.infinite:
            return self.visits / self.max_visits if self.max_visits else float("nan")
        if self.optimal_steps is None:  # a world with no optimum (your own Gymnasium env)
            return float("nan")
        return self.optimal_steps / self.steps if self.success else 0.0

    def to_json(self) -> dict:
        d = asdict(self)
        d["return"] = d.pop("episode_return")
        d["optimality"] = self.optimality
        return d

    @classmethod
    def from_json(cls, d: dict) -> EpisodeRecord:
        """The record `to_json` wrote (``optimality`` is computed again, not read);
        ``ValueError`` naming the first key it lacks."""
        names = [f.name for f in fields(cls)]
        given = {("episode_return" if k == "return" else k): v for k, v in d.items()}
        missing = [f.name for f in fields(cls) if f.default is MISSING and f.name not in given]
        if missing:
            shown = ["return" if n == "episode_return" else n for n in missing]
            raise ValueError(f"an episode record lacks {', '.join(shown)}")
        return cls(**{n: given[n] for n in names if n in given})


@dataclass
class Summary:
    episodes: int
    success: tuple[float, float]  # (mean, 95% CI half-width)
    episode_return: tuple[float, float]
    steps: tuple[float, float]
    optimality: tuple[float, float]
    visits: tuple[float, float] = (float("nan"), float("nan"))  # infinite tasks
    violation: tuple[float, float] = (float("nan"), float("nan"))  # infinite tasks
    infinite: bool = False


def mean_ci(x: np.ndarray) -> tuple[float, float]:
    if len(x) == 0:
        return float("nan"), float("nan")
    half = 1.96 * x.std(ddof=1) / math.sqrt(len(x)) if len(x) > 1 else float("nan")
    return float(x.mean()), float(half)


# Student t quantiles t_{0.975, df} for df = 1..30; beyond, a first-order expansion around z.
_T975 = (
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
    2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
)  # fmt: skip


def t975(df: int) -> float:
    if df <= len(_T975):
        return _T975[df - 1]
    z = 1.959964
    return z + (z**3 + z) / (4 * df)


def mean_ci_over_seeds(x: np.ndarray) -> str:
    """A table cell: the mean of one value per seed ± the 95% Student-t half-width."""
    if len(x) == 0:
        return "–"
    if len(x) == 1:
        return f"{x[0]:.3f}"
    half = t975(len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return f"{x.mean():.3f} ± {half:.3f}"


def summarize(records: list[EpisodeRecord]) -> Summary:
    infinite = bool(records) and all(r.infinite for r in records)
    opt = np.array([r.optimality for r in records])
    return Summary(
        episodes=len(records),
        success=mean_ci(np.array([r.success for r in records], dtype=float)),
        episode_return=mean_ci(np.array([r.episode_return for r in records])),
        steps=mean_ci(np.array([r.steps for r in records], dtype=float)),
        optimality=mean_ci(opt[~np.isnan(opt)]),
        visits=mean_ci(np.array([r.visits for r in records], dtype=float)),
        violation=mean_ci(np.array([not r.success for r in records], dtype=float))
        if infinite
        else (float("nan"), float("nan")),
        infinite=infinite,
    )


def write_records(path: str | Path, settings: dict, records: list[EpisodeRecord]) -> None:
    """``{"settings": {...}, "episodes": [record, ...]}`` as JSON (``fdo eval --json``)."""
    data = {"settings": settings, "episodes": [r.to_json() for r in records]}
    write_atomically(Path(path), json.dumps(data, indent=1) + "\n")


def write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all: a regular file through a temporary file
    beside it and a rename, so a full disk leaves the old file (or none) rather than half of
    one; a device or pipe directly. OSError names the path."""
    try:
        if path.exists() and not path.is_file():
            path.write_text(text)
            return
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        try:
            tmp.write_text(text)
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
    except OSError as err:
        raise OSError(err.errno, f"cannot write {path}: {err.strerror}") from None


def load_records(path: str | Path) -> tuple[dict | None, list[dict]]:
    """(settings, episode records) of an ``fdo eval --json`` file; settings are None in files
    written before they were recorded (a bare list of records). ``ValueError`` if the file holds
    neither shape."""
    try:
        data = json.loads(Path(path).read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not a JSON file of evaluation records ({err})") from None
    if isinstance(data, list):
        return None, data
    if isinstance(data, dict) and isinstance(data.get("episodes"), list):
        settings = data.get("settings")
        if settings is not None and not isinstance(settings, dict):
            raise ValueError(f"{path}: 'settings' is no JSON object")
        return settings, data["episodes"]
    raise ValueError(f"{path}: neither a list of episode records nor {{settings, episodes}}")
