"""The ``fdo`` command. Each sub-command lives in its own module and is registered here."""

from __future__ import annotations

import typer

from fdo.cli import (
    convert_cmd,
    demo_cmd,
    eval_cmd,
    experiment_cmd,
    plot_cmd,
    show_cmd,
    solve_cmd,
    task_cmd,
    train_cmd,
)

app = typer.Typer(
    name="fdo",
    help="Future-dependent options: train agents that solve unseen temporal-logic tasks.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.command("task")(task_cmd.task)
app.command("show")(show_cmd.show)
app.command("train")(train_cmd.train)
app.command("eval")(eval_cmd.eval)
app.command("solve")(solve_cmd.solve)
app.command("demo")(demo_cmd.demo)
app.command("experiment")(experiment_cmd.experiment)
app.command("plot")(plot_cmd.plot)
app.command("convert")(convert_cmd.convert)

if __name__ == "__main__":
    app()
