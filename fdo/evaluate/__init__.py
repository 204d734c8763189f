"""Zero-shot evaluation of a trained agent on unseen tasks and fresh layouts."""

from fdo.evaluate.during_training import evaluate_trainer
from fdo.evaluate.zero_shot import EpisodeRecord, Summary, evaluate, summarize, task_sampler

__all__ = ["EpisodeRecord", "Summary", "evaluate", "evaluate_trainer", "summarize", "task_sampler"]
