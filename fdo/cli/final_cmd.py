"""``fdo experiment final`` (a grid's final agents on fresh episodes, `fdo.evaluate.final`) and
``fdo experiment paired`` (two methods on the same episodes, `fdo.evaluate.paired`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from fdo.cli.common import check_writable, fail, fail_write

EVAL_SEEDS = [1001, 1002, 1003]
"""The evaluation seeds no tuning used: the headline tables' default."""


def final(grid: Path | None, tasks_spec: str, episodes: int, seeds, reference: str, device):
    """Evaluate every run of ``grid`` (resumably) and write ``grid/final.md``."""
    from fdo.agents import load_agent
    from fdo.evaluate import evaluate
    from fdo.evaluate.final import evaluate_grid, final_markdown, grid_runs
    from fdo.evaluate.tables import table_tasks
    from fdo.evaluate.zero_shot import UnsolvableTask, eval_settings, resolve_world
    from fdo.logic import FormulaError
    from fdo.planner import PlannerConfig

    if grid is None:
        fail("final: give --out GRID, the folder of a fdo experiment grid")
    chosen = EVAL_SEEDS if seeds is None else seeds
    tasks = table_tasks(tasks_spec)

    def evaluator(run: Path):
        agent = load_agent(run / "agent.pt", device)
        world = resolve_world(agent, None, str(run))
        planner = PlannerConfig.for_agent(agent)
        return (
            lambda text, s: evaluate(agent, world, text, episodes, s, planner=planner),
            lambda text, s: eval_settings(
                agent, run / "agent.pt", world, text, episodes, s, planner
            ),
        )

    try:
        runs = grid_runs(grid)
        methods = sorted({m for _, m in runs})
        if reference not in methods:
            fail(f"--reference {reference}: {grid} has no such method; it has {', '.join(methods)}")
        check_writable(grid / "final.md")
        results = evaluate_grid(
            runs, tasks, chosen, evaluator, report=lambda x: typer.echo(x, err=True)
        )
        seed_text = ",".join(map(str, chosen))
        command = (
            f"fdo experiment final --out {grid} --tasks {tasks_spec} --episodes {episodes} "
            f"--seeds {seed_text} --reference {reference}; each agent's stored planner"
        )
        text = final_markdown(results, reference, command)
        (grid / "final.md").write_text(text)
    except FormulaError as err:
        fail(f"bad task formula: {err}")
    except (FileNotFoundError, ValueError, UnsolvableTask) as err:
        fail(str(err))
    except OSError as err:
        fail_write(err, grid / "final.md")
    typer.echo(text)


def paired(pairs: list[str]) -> None:
    """Per metric, the mean of A - B over every episode of every pair of ``fdo eval --json``
    files (A.json:B.json, the same episodes), ± 95% half-width, and the same per pair."""
    from fdo.evaluate.paired import METRICS, describe, paired_differences

    if not pairs:
        fail(
            "paired: give --pairs A.json:B.json (repeatable), two evaluations of the same episodes"
        )
    loaded = []  # every pair read and checked before anything is printed
    for pair in pairs:
        paths = pair.split(":")
        if len(paths) != 2 or not all(paths):
            fail(f"--pairs {pair!r}: give a pair of files as A.json:B.json")
        try:
            a, b = (_records(p, METRICS) for p in paths)
            loaded.append((pair, paired_differences(a, b)))
        except ValueError as err:
            fail(f"--pairs {pair}: {err}")
        except OSError as err:
            fail(f"--pairs {pair}: {err.strerror or err}")
    pooled = {m: np.concatenate([d[m] for _, d in loaded]) for m in METRICS}
    episodes = len(pooled[METRICS[0]])
    typer.echo(f"A - B over {episodes} paired episodes: {describe(pooled)}")
    for pair, d in loaded:
        typer.echo(f"  {pair}: {describe(d)}")


def _records(path: str, metrics) -> list[dict]:
    """The episode records of an ``fdo eval --json`` file, each with what the pairing reads."""
    from fdo.evaluate.records import load_records

    episodes = load_records(path)[1]
    keys = ("seed", "task", *metrics)
    if not episodes:
        raise ValueError(f"{path}: no episode records")
    if not all(isinstance(r, dict) and all(k in r for k in keys) for r in episodes):
        raise ValueError(f"{path}: an episode record lacks one of {', '.join(keys)}")
    return episodes
