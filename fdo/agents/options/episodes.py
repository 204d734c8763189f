"""What both option learners (the grids' DQN, `fdo.agents.options.dqn.trainer`, and
Navigation's PPO, `fdo.agents.options.ppo.trainer`) keep of an episode: its subgoal sequence xi
and what remains of it, the labels it saw, and HER's relabelling when it fails. Algorithm 1's
lines, top-down:

  line 9-10   draw N_S sequences of the current level, keep the lowest-valued (A.10)
  line 14     the option of xi[0] acts, conditioned on xi[1:]
  line 17-18  xi[0] holds: the next option takes over; the episode succeeds when xi is done
  line 26-28  a failed episode is relabelled with a sequence it did satisfy (HER)
"""

from __future__ import annotations

import numpy as np
import torch

from fdo.agents.base import to_tensor
from fdo.agents.options.curriculum import choose_sequences
from fdo.agents.options.rows import hindsight_sequence
from fdo.agents.options.subgoals import remaining, world_assignments
from fdo.envs.labels import masks_of_indices


class OptionEpisodes:
    """A mixin before an option learner's layer (``class T(OptionEpisodes, OffPolicyTrainer)``);
    the learner's agent has a ``space`` (`fdo.agents.options.subgoals.SubgoalSpace`)."""

    def build_agent(self, agent_class, **extras):
        """The learner's agent of ``agent_class``, over the world's propositions and the
        assignments of its ``label_sets`` (a world of one proposition per step has none), with
        its subgoal set as ``self.space``."""
        w = self.world
        assignments = world_assignments(getattr(w, "label_sets", None))
        agent = agent_class(
            self.config, w.observation_shape, self.n_actions, w.propositions,
            assignments=assignments, **extras,
        )  # fmt: skip
        self.space = agent.space
        return agent

    def make_episode_arrays(self) -> None:
        B, pad = self.config.num_envs, self.space.pad
        self.ep_seq = np.full((B, self.width), pad, dtype=np.int64)  # xi of the episode
        self.seq = self.ep_seq.copy()  # what remains of it
        self.ep_labels = np.zeros((B, self.limit), dtype=np.int64)  # label masks

    @property
    def width(self) -> int:
        """Columns of a stored subgoal sequence: one more than the longest, so that xi[1:] is
        never empty."""
        return self.config.max_level + 1

    # ------------------------------------------------------------------ lines 9-10
    @torch.no_grad()
    def start_episodes(self, mask: np.ndarray) -> None:
        envs = np.flatnonzero(mask)
        if len(envs) == 0:
            return
        c, n_s = self.config, self.config.n_candidates
        cands = self.space.sample(
            self.rng, len(envs) * n_s, self.curriculum.level, self.width, c.p_negated
        )
        chosen = choose_sequences(self.agent, self.obs[envs], cands, n_s)
        self.ep_seq[envs] = chosen
        self.seq[envs] = chosen
        self.ep_len[envs] = 0
        self.ep_obs[envs, 0] = self.obs[envs]

    # ------------------------------------------------------------------ lines 14-18
    def conditions(self) -> np.ndarray:
        return self.seq  # the option of xi[0], conditioned on xi[1:]

    def advance(self, labels: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Keep step ``t``'s labels; where xi[0] holds, the next option takes over. Returns
        (reached, success): the envs whose option ended, and those whose sequence is done."""
        labels = labels.astype(np.int64)
        self.ep_labels[np.arange(len(t)), t] = labels
        reached = self.space.reached(self.seq[:, 0], labels)
        self.seq[reached] = remaining(self.seq[reached], self.space.pad)
        return reached, reached & (self.seq[:, 0] == self.space.pad)

    # ------------------------------------------------------------------ lines 26-28
    def relabel(self, b: int, n: int, success: bool) -> tuple[np.ndarray, bool]:
        """The sequence env ``b``'s episode of ``n`` steps is learnt under: its own, or for a
        failed one (with probability ``her_ratio``) a sequence its labels did satisfy; and
        whether it was relabelled."""
        c = self.config
        if not success and c.use_her and self.rng.random() < c.her_ratio:
            seq = hindsight_sequence(
                self.space, self.ep_labels[b, :n], self.curriculum.level, self.width,
                c.p_negated, self.rng,
            )  # fmt: skip
            if seq is not None:
                self.stats.relabelled += 1
                return seq, True
        return self.ep_seq[b], False

    # ------------------------------------------------------------------ checkpoint state
    def episode_state(self) -> dict:
        return {
            "label_masks": to_tensor(self.ep_labels),
            "sequence": to_tensor(self.ep_seq),
            "remaining": to_tensor(self.seq),
        }

    def load_episode_state(self, state: dict) -> None:
        if "label_masks" in state:
            self.ep_labels[:] = state["label_masks"].numpy()
        else:  # a run checkpointed when labels were indices (-1: none)
            self.ep_labels[:] = masks_of_indices(state["labels"].numpy())
        self.ep_seq[:] = state["sequence"].numpy()
        self.seq[:] = state["remaining"].numpy()


__all__ = ["OptionEpisodes"]
