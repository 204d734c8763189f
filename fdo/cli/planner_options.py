"""The MPC planner's options, shared by ``fdo eval`` and ``fdo solve`` so that a replayed episode
runs the planner the evaluation ran."""

from __future__ import annotations

import typer


def kappa_option():
    return typer.Option(None, help="unsafe-action threshold (default: calibrated)")


def score_option():
    return typer.Option(
        "v", help="what ranks subgoal sequences: v (Algorithm 2), q (max_a Q) or mean (both)"
    )


def symmetric_option():
    return typer.Option(False, help="average the critics over the 8 symmetries of the grid view")


def planner_settings(score: str, symmetric: bool) -> dict:
    """``OptionPlanner`` keywords; empty for the defaults, which the formula baselines accept."""
    settings: dict = {} if score == "v" else {"score": score}
    if symmetric:
        settings["symmetric"] = True
    return settings
