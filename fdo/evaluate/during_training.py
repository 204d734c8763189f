"""The zero-shot learning curve of a training run: the ``evaluator`` of ``fdo.agents.run.train``.

Training sits below the planner and the evaluation, so the run driver takes this in from its
caller (``fdo train``, the experiment grids) instead of importing it.
"""

from __future__ import annotations

from fdo.envs import ExactWorld, resolve_env_id
from fdo.evaluate.zero_shot import evaluate, summarize
from fdo.planner.safety import calibrate_kappa


def evaluate_trainer(trainer, episodes: int) -> dict:
    """One summary per family of ``config.eval_tasks``, in that order, on the fixed
    ``eval_seed``; grid option agents first get their unsafe-action threshold fitted to the
    current critic (a continuous agent's planner shields with its motion model instead)."""
    config = trainer.config
    env_id = resolve_env_id(config.env)
    if not config.is_formula and hasattr(trainer.agent, "kappa"):  # grid option agents
        if isinstance(trainer.world, ExactWorld) or hasattr(trainer.world, "one_step"):
            # fitted on its transition tables, or on the one-step labels it samples (FlatWorld);
            # a world with neither (your own Gymnasium env) keeps the analytic `default_kappa`
            trainer.agent.kappa = calibrate_kappa(trainer.agent, env_id)[0]
    return {
        family: summarize(evaluate(trainer.agent, env_id, family, episodes, config.eval_seed))
        for family in config.eval_tasks
    }
