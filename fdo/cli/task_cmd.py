"""``fdo task``: inspect a temporal-logic task, or sample some."""

from __future__ import annotations

from enum import Enum
from typing import Annotated

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape

from fdo.logic import (
    FALSE,
    TRUE,
    AutomatonTask,
    FormulaError,
    Literal,
    candidates,
    decompose,
    depth,
    falsifying,
    family_sampler,
    is_infinite,
    parse_task,
    propositions,
    sample_dnf,
    sample_recursive,
    sample_sequence,
    to_ltlf,
    unsafe_symbols,
)

errors = Console(stderr=True, highlight=False, soft_wrap=True)
"""Where a command's errors go: stderr, so stdout carries only its answer."""


class SampleKind(str, Enum):
    dnf = "dnf"
    recursive = "recursive"
    sequence = "sequence"
    eventually = "ltl2action-eventually"
    until = "ltl2action-until"


def _path(sequence: list[Literal]) -> str:
    return " → ".join(map(str, sequence)) if sequence else "(nothing left to reach)"


def _show(console: Console, text: str, vocabulary: list[str], single: bool = True) -> None:
    try:
        formula = parse_task(text, vocabulary if not single else None, single_event=single)
    except FormulaError as error:
        errors.print(f"[red]error:[/red] {escape(str(error))}")
        if error.position is not None:
            errors.print(f"  {escape(text)}", markup=True)
            errors.print(f"  {' ' * error.position}[red]^[/red]")
        raise typer.Exit(code=2) from None
    if is_infinite(formula):
        _show_infinite(console, text, vocabulary, single)
        return
    if isinstance(formula, AutomatonTask) or formula == TRUE and text.lstrip().startswith("ltl:"):
        _show_ltl(console, text, formula, vocabulary, single)
        return
    props = propositions(formula)
    sequences = decompose(formula)
    console.print(f"[bold]task[/bold]     {escape(str(formula))}")
    console.print(f"[bold]depth[/bold]    {depth(formula) if formula != FALSE else '-'}")
    unsafe = ", ".join(sorted(unsafe_symbols(formula, props))) or "none"
    console.print(f"[bold]unsafe[/bold]   {unsafe}")
    console.print(f"[bold]LTLf[/bold]     {escape(to_ltlf(formula, props))}")
    console.print(f"[bold]subgoal sequences[/bold] ({len(sequences)})")
    for i, sequence in enumerate(sequences, 1):
        console.print(f"  {i}. {escape(_path(sequence))}")


def _show_ltl(console: Console, text: str, task, vocabulary: list[str], single: bool) -> None:
    if task == TRUE:
        console.print(f"[bold]task[/bold]     {escape(text)}   (holds before any step)")
        return
    vocab = sorted(set(vocabulary) | propositions(task))
    task = parse_task(text, vocab, single_event=single)
    aut = task.automaton
    per_step = "one proposition per step" if single else "any set of propositions per step"
    console.print(f"[bold]task[/bold]     {escape(str(task))}")
    console.print(
        f"[bold]automaton[/bold] {aut.n_states} states (minimal, deterministic, {per_step})"
    )
    console.print(f"[bold]depth[/bold]    {depth(task)}")
    unsafe = ", ".join(sorted(unsafe_symbols(task, vocab))) or "none"
    console.print(f"[bold]unsafe[/bold]   {unsafe}")
    paths = task.reach_avoid()
    console.print(f"[bold]reach-avoid sequences[/bold] ({len(paths)})")
    for i, path in enumerate(paths[:20], 1):
        console.print(f"  {i}. {escape(' → '.join(map(str, path)))}")
    if len(paths) > 20:
        console.print(f"  ... and {len(paths) - 20} more")
    sequences = decompose(task)
    console.print(f"[bold]subgoal sequences[/bold] the planner ranks ({len(sequences)})")
    for i, sequence in enumerate(sequences[:20], 1):
        console.print(f"  {i}. {escape(_path(sequence))}")
    if len(sequences) > 20:
        console.print(f"  ... and {len(sequences) - 20} more")


def _show_infinite(console: Console, text: str, vocabulary: list[str], single: bool) -> None:
    """An infinite-horizon task: its Büchi graph (nodes, the transitions of each proposition,
    accepting visits marked), the symbols that falsify it, its lassos and the plans ranked."""
    first = parse_task(text, vocabulary if not single else None, single_event=single)
    vocab = sorted(set(vocabulary) | first.mentioned)
    task = parse_task(text, vocab, single_event=single)
    aut = task.automaton
    kind = "deterministic" if aut.deterministic else "nondeterministic (runs tracked as a set)"
    console.print(f"[bold]task[/bold]     {escape(str(task))}   (never ends: infinite horizon)")
    console.print(
        f"[bold]automaton[/bold] Büchi (Spot), {aut.n_nodes} nodes, {aut.marks} acceptance "
        f"marks, {kind}"
    )
    for p, name in enumerate(aut.names):
        start = " (start)" if p == aut.initial else ""
        console.print(f"  {escape(name)}{start}")
        for e, outs in enumerate(aut.trans[p]):
            event = ",".join(sorted(aut.events[e])) or "∅"
            for t, visit in outs:
                mark = "  [green]accepting visit[/green]" if visit else ""
                console.print(f"    {escape(event)} → {escape(aut.names[t])}{mark}")
    falsify = ", ".join(sorted(falsifying(task, vocab))) or "none"
    console.print(f"[bold]falsifying[/bold] {falsify}")
    lassos = task.lassos()
    console.print(f"[bold]lassos[/bold] ({len(lassos)}): prefix ; (cycle)^ω")
    for i, (prefix, cycle) in enumerate(lassos[:12], 1):

        def steps(edges):
            return " → ".join(",".join(sorted(aut.events[e])) or "∅" for _, e, _, _ in edges)

        console.print(f"  {i}. {escape(steps(prefix) or '-')} ; ({escape(steps(cycle))})^ω")
    if len(lassos) > 12:
        console.print(f"  ... and {len(lassos) - 12} more")
    plans = candidates(task, 5)
    console.print(f"[bold]subgoal sequences[/bold] the planner ranks ({len(plans)})")
    for i, plan in enumerate(plans[:12], 1):
        hold = f", then hold {plan.hold}" if plan.hold is not None else ""
        console.print(f"  {i}. {escape(_path(list(plan.sequence)))}{escape(hold)}")
    if len(plans) > 12:
        console.print(f"  ... and {len(plans) - 12} more")


def task(
    formula: Annotated[
        str | None,
        typer.Argument(
            help="A task such as 'a ; (b | c) ; (!d U e)' (TTL) or 'ltl:F (a & (!b U c))' "
            "(LTL). Omit it with --sample."
        ),
    ] = None,
    sample: Annotated[
        SampleKind | None,
        typer.Option("--sample", help="Sample tasks of this kind (Appendix A.3) instead."),
    ] = None,
    n: Annotated[int, typer.Option("--n", min=1, help="How many tasks to sample.")] = 5,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the sampler.")] = 0,
    props: Annotated[
        str,
        typer.Option(
            "--props",
            help="Comma-separated propositions: of sampled tasks, and the vocabulary of an LTL "
            "task's reach-avoid sets.",
        ),
    ] = "a,b,c,d,e",
    length: Annotated[
        int, typer.Option("--length", min=1, help="Length of sampled sequences.")
    ] = 3,
    env: Annotated[
        str | None,
        typer.Option(
            "--env",
            help="A world (id or preset name): its propositions replace --props, and a world "
            "whose steps hold several at once (flatworld) reads every set as an event.",
        ),
    ] = None,
) -> None:
    """Show a task's subgoal sequences, depth, unsafe symbols and LTLf form (TTL) or its
    automaton and reach-avoid sequences (LTL), or sample tasks."""
    console = Console(highlight=False, soft_wrap=True)
    if (formula is None) == (sample is None):
        errors.print("[red]error:[/red] give either a FORMULA or --sample, not both or neither")
        raise typer.Exit(code=2)
    names = [p.strip() for p in props.split(",") if p.strip()]
    single = True
    if env is not None:
        from fdo.envs import make_batch, single_label

        try:
            names, single = list(make_batch(env, 1).propositions), single_label(env)
        except ValueError as error:
            errors.print(f"[red]error:[/red] {escape(str(error))}")
            raise typer.Exit(code=2) from None
    if formula is not None:
        _show(console, formula, names, single)
        return
    rng = np.random.default_rng(seed)
    for i in range(1, n + 1):
        if sample is SampleKind.sequence:
            console.print(f"{i}. {escape(_path(sample_sequence(rng, names, length)))}")
            continue
        if sample in (SampleKind.eventually, SampleKind.until):
            try:
                drawn = family_sampler(sample.value)(rng, names)
            except ValueError as error:
                errors.print(f"[red]error:[/red] {escape(str(error))}")
                raise typer.Exit(code=2) from None
            console.print(f"{i}. {escape(str(drawn))}   [dim](depth {depth(drawn)})[/dim]")
            continue
        drawn = sample_dnf(rng, names) if sample is SampleKind.dnf else sample_recursive(rng, names)
        console.print(f"{i}. {escape(str(drawn))}   [dim](depth {depth(drawn)})[/dim]")
