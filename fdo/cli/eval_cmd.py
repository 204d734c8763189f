"""``fdo eval``: zero-shot evaluation of a checkpoint on unseen tasks and fresh layouts."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from fdo.agents.config import MAX_EVAL_EPISODES
from fdo.cli.common import check_writable, device_option, fail, resolve_device_option, seed_list
from fdo.cli.planner_options import describe_planner, resolve_planner, with_planner_options


@with_planner_options
def eval(
    checkpoint: Path = typer.Option(..., help="agent.pt or checkpoint.pt"),
    tasks: str = typer.Option(
        "dnf",
        help="'dnf' or 'recursive' (A.3), 'long:D' (A.6: 3 terms of D distinct letters, "
        "e.g. long:6), 'ltl2action-eventually' / 'ltl2action-until' (LTL families), "
        "'deepltl-letter' (DeepLTL's five LetterWorld tasks, EPISODES each, one row per task), "
        'a TTL formula such as "a ; (b | c)" or LTL after ltl:, e.g. "ltl:F (a & F b)"',
    ),
    episodes: int = typer.Option(
        100,
        min=1,
        max=MAX_EVAL_EPISODES,
        help=f"episodes (each a fresh layout), at most {MAX_EVAL_EPISODES:,}",
    ),
    seed: int = typer.Option(0, min=0, help="evaluation seed: fixes every layout and task"),
    env: str | None = typer.Option(None, help="world to evaluate in (default: the one trained on)"),
    json_out: Path | None = typer.Option(
        None,
        "--json",
        help="write the settings and every episode as JSON ({settings, episodes}); "
        "fdo solve --replay runs any of its episodes again",
    ),
    seeds: str | None = typer.Option(
        None,
        help="several evaluation seeds, a range A-B or a list A,B,C (e.g. 1001-1003); with "
        "--out: a results table of every task on every seed (--tasks may then join sets and "
        "families with commas: dnf,recursive)",
    ),
    out: Path | None = typer.Option(
        None,
        help="a folder for a results table: every episode as <task>-<seed>.json (fdo eval --json "
        "files) and summary.md (mean ± 95% CI over all seeds, each seed, the peers' published "
        "numbers beside ours); a file there of the same settings is read, not run again",
    ),
    device: str = device_option(),
    planner: dict | None = None,
) -> None:
    """Evaluate with the MPC option planner; print success, return, steps and optimality."""
    if seeds is not None or out is not None:
        _table(checkpoint, tasks, episodes, _seed_list(seeds, seed), env, out, device, planner)
        return
    from fdo.agents import load_agent
    from fdo.evaluate import evaluate, summarize
    from fdo.evaluate.zero_shot import (
        EvaluationInterrupted,
        UnsolvableTask,
        eval_settings,
        resolve_world,
        write_records,
    )
    from fdo.logic import TASK_SETS, FormulaError

    check_writable(json_out)
    torch_device = resolve_device_option(device)
    members = TASK_SETS.get(tasks, (tasks,))
    per_task: list = []
    interrupted = False
    try:
        agent = load_agent(checkpoint, torch_device)
        env_id = resolve_world(agent, env, str(checkpoint))
        config = resolve_planner(agent, planner or {})
        with _progress(len(members) * episodes) as advance:
            for t in members:
                done = sum(len(rs) for rs in per_task)
                per_task.append(
                    evaluate(
                        agent,
                        env_id,
                        t,
                        episodes,
                        seed,
                        planner=config,
                        progress=lambda n, d=done: advance(d + n),
                    )  # fmt: skip
                )
    except EvaluationInterrupted as err:
        per_task.append(err.records)
        interrupted = True
    except FormulaError as err:
        fail(f"bad task formula: {err}")
    except (FileNotFoundError, ValueError, UnsolvableTask) as err:
        fail(str(err))
    records = [r for rs in per_task for r in rs]
    if interrupted:
        typer.echo(
            f"interrupted: {len(records)} of {len(members) * episodes} episodes done", err=True
        )
        if not records:
            raise typer.Exit(130)
        members = members[: len(per_task)]
    if len(members) > 1:
        _per_task_table(agent, env_id, tasks, episodes, seed, members, per_task)
    exact = _exact(env_id)
    s = summarize(records)
    table = Table(
        title=f"{agent.config.method} on {env_id}: {tasks} ({len(records)} episodes, seed {seed})"
    )
    for col in ("metric", "mean", "95% CI"):
        table.add_column(col)
    rows = [
        ("success", s.success),
        ("return", s.episode_return),
        ("steps", s.steps),
        ("optimality" if exact else "bound / steps (lower bound's)", s.optimality),
    ]
    finite = [r for r in records if not r.infinite]
    if finite and all(r.optimal_steps is None for r in finite):
        rows = rows[:3]  # a world with no optimum (your own Gymnasium env): none reported
    if s.infinite:  # tasks that never end: accepting visits within the horizon
        rows = [("accepting visits", s.visits), ("violation rate", s.violation)]
        rows += [("visits / exact maximum", s.optimality)] if exact else []
    elif any(r.infinite for r in records):
        rows.append(("accepting visits", s.visits))
    for name, (mean, ci) in rows:
        table.add_row(name, f"{mean:.3f}", f"±{ci:.3f}")
    Console().print(table)
    typer.echo(f"planner: {describe_planner(agent, config)}")
    if json_out:
        json_out.parent.mkdir(parents=True, exist_ok=True)
        settings = eval_settings(agent, checkpoint, env_id, tasks, episodes, seed, config)
        try:
            write_records(json_out, settings, records)
        except OSError as err:
            fail(err.strerror or str(err))
        typer.echo(f"wrote {len(records)} episodes and their settings to {json_out}")
    if interrupted:
        raise typer.Exit(130)


def _seed_list(text: str | None, seed: int) -> list[int]:
    """``--seeds`` (`fdo.cli.common.seed_list`); None: ``[seed]``."""
    if text is None:
        return [seed]
    chosen = seed_list(text)
    if chosen is None:
        fail(f"--seeds takes a range A-B or a list A,B of seeds >= 0; got {text!r}")
    return chosen


def _table(checkpoint, tasks, episodes, seeds, env, out, device, planner) -> None:
    """``--out``: the results table of `fdo.evaluate.tables` (every task of a set, or the one
    task, on every seed), its files in ``out``, its summary printed."""
    from fdo.agents import load_agent
    from fdo.evaluate import evaluate
    from fdo.evaluate.tables import run_table, summary_markdown, table_tasks
    from fdo.evaluate.zero_shot import UnsolvableTask, eval_settings, resolve_world
    from fdo.logic import FormulaError

    if out is None:
        fail("--seeds makes a results table: give --out FOLDER for its files")
    check_writable(out / "summary.md")
    members = table_tasks(tasks)
    try:
        agent = load_agent(checkpoint, resolve_device_option(device))
        env_id = resolve_world(agent, env, str(checkpoint))
        config = resolve_planner(agent, planner or {})
        rows = run_table(
            lambda text, s: evaluate(agent, env_id, text, episodes, s, planner=config),
            lambda text, s: eval_settings(agent, checkpoint, env_id, text, episodes, s, config),
            members,
            seeds,
            out,
            report=lambda line: typer.echo(line, err=True),
        )
    except FormulaError as err:
        fail(f"bad task formula: {err}")
    except (FileNotFoundError, ValueError, UnsolvableTask) as err:
        fail(str(err))
    except OSError as err:
        fail(err.strerror or str(err))
    seed_text = f"{seeds[0]}-{seeds[-1]}" if seeds == list(range(seeds[0], seeds[-1] + 1)) \
        else ",".join(map(str, seeds))  # fmt: skip
    command = (
        f"fdo eval --checkpoint {checkpoint} --tasks {tasks!r} --episodes {episodes} "
        f"--seeds {seed_text} --out {out}; planner {describe_planner(agent, config)}"
    )
    title = f"`{checkpoint}` on {env_id}: {tasks}, {episodes} episodes per task and seed"
    text = summary_markdown(title, command, rows, _exact(env_id))
    try:
        (out / "summary.md").write_text(text)
    except OSError as err:
        fail(err.strerror or str(err))
    typer.echo(text)


@contextmanager
def _progress(total: int):
    """A bar on stderr over the episodes of an evaluation (batches of 100 finish at once);
    yields the function that sets how many are done."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    bar = Progress(
        "evaluating", BarColumn(), MofNCompleteColumn(), "episodes", TimeElapsedColumn(),
        console=Console(stderr=True), transient=True,
    )  # fmt: skip
    task = bar.add_task("eval", total=total)
    with bar:
        yield lambda n: bar.update(task, completed=n)


def _per_task_table(agent, env_id, name, episodes, seed, members, per_task) -> None:
    """One row per task of a named set: success, mean steps of the successful episodes (the
    peers' "steps"), mean optimal steps of those episodes, optimality."""
    import numpy as np

    from fdo.evaluate import summarize

    table = Table(title=f"{agent.config.method} on {env_id}: {name}, {episodes} episodes per task")
    exact = _exact(env_id)
    if all(r.infinite for rs in per_task for r in rs):
        _infinite_table(table, exact, members, per_task)
        return
    cols = ("optimal steps", "optimality") if exact else ("lower bound", "bound / steps")
    for col in ("task", "success", "steps (successes)", *cols):
        table.add_column(col)
    for text, records in zip(members, per_task):
        s = summarize(records)
        won = [r for r in records if r.success]
        steps = np.mean([r.steps for r in won]) if won else float("nan")
        known = [r.optimal_steps for r in won if r.optimal_steps is not None]  # None: no optimum
        best = np.mean(known) if known else float("nan")
        table.add_row(
            text.removeprefix("ltl:"),
            f"{s.success[0]:.3f}",
            f"{steps:.1f}",
            f"{best:.1f}",
            f"{s.optimality[0]:.3f}",
        )
    Console().print(table)


def _infinite_table(table, exact: bool, members, per_task) -> None:
    """One row per infinite-horizon task: accepting visits (mean, 95% CI), violation rate and,
    on the grids, the exact maximum and visits / maximum."""
    import numpy as np

    from fdo.evaluate import summarize

    cols = ["task", "accepting visits", "95% CI", "violation rate"]
    cols += ["exact maximum", "visits / maximum"] if exact else []
    for col in cols:
        table.add_column(col)
    for text, records in zip(members, per_task):
        s = summarize(records)
        row = [text.removeprefix("ltl:"), f"{s.visits[0]:.2f}", f"±{s.visits[1]:.2f}"]
        row.append(f"{s.violation[0]:.3f}")
        if exact:
            row += [f"{np.mean([r.max_visits for r in records]):.2f}", f"{s.optimality[0]:.3f}"]
        table.add_row(*row)
    Console().print(table)


def _exact(env_id: str) -> bool:
    """Whether the world has an exact optimum (the grids' BFS); else the figure beside the steps
    is the yardstick's lower bound (Navigation), and "optimality" is bound / steps."""
    from fdo.envs import ExactWorld, make_batch

    return isinstance(make_batch(env_id, 1), ExactWorld)
