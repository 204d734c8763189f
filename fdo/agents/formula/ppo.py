"""Training of the GCN-LTL and GRU-LTL baselines (A.4) in continuous worlds (Navigation), with
PPO, as the paper trains them in this domain (A.10: "in the navigation domain, we use PPO").

The task MDP is the grid baselines' (``fdo.agents.formula.tasks``); only the learner
differs. Each env of the batch:

  reset        a fresh layout and a task drawn from the evaluation samplers (``eval_tasks``,
               uniformly), from the training-task stream of ``FormulaTasks``
  act          a ~ pi(. | s; phi), phi = the progressed task (GCN-LTL) or the task as given
               (GRU-LTL); see ``FormulaAgent.condition``
  step         progress the task on the step's label; reward -c, plus R_F when it becomes true
  episode end  true, false, or the world's step limit (a time-out bootstraps; true/false do not)
  update       every ``ppo_steps`` env steps: GAE over the rollout,
                 delta_t = r_t + gamma * next_t - V(s_t; phi_t)
                 next_t  = V(s_{t+1}; phi_{t+1})   if the episode goes on, at the step limit or
                                                    at the rollout's end
                         = 0                        once the task is true or false
                 A_t     = delta_t + gamma * lambda * cont_t * A_{t+1},  V's target A_t + V
               then ``ppo_epochs`` passes of minibatches of ``ppo_minibatch`` rows through
               PPO's clipped surrogate - ent_coef * entropy + vf_coef * V's squared error, one
               Adam step each, clipped to ``grad_clip``

No options, HER, V(s; xi) or curriculum (A.4). The PPO pieces are the option learner's
(``fdo.agents.on_policy.gae``, ``fdo.nets.continuous``); docs/methods/formula-baselines.md,
"GCN-LTL and GRU-LTL in a continuous world", and docs/methods/options-ppo.md, "How it works".
"""

from __future__ import annotations

import numpy as np
import torch

from fdo.agents.formula.ppo_agent import FormulaPPOAgent
from fdo.agents.formula.tasks import FormulaTasks
from fdo.agents.off_policy.replay import decode_formulas, encode_formulas
from fdo.agents.on_policy.gae import (
    bootstrap_values,
    option_gae,
)
from fdo.agents.on_policy.layer import OnPolicyTrainer
from fdo.agents.on_policy.ppo import ppo_update
from fdo.agents.on_policy.rollout import Rollout, as_tensor


class FormulaRollout(Rollout):
    """One rollout of ``T`` steps of ``B`` worlds (`Rollout`'s arrays), with the task each step
    was conditioned on (``formulas[t][b]``) and the one the next step is (``next_formulas``)
    in place of subgoal sequences; ``last`` marks a step after which the task is true or false."""

    def __init__(self, steps: int, num_envs: int, obs_dim: int, action_dim: int):
        super().__init__(steps, num_envs, obs_dim, action_dim, width=0)
        self.formulas: list[list] = [[None] * num_envs for _ in range(steps)]
        self.next_formulas: list[list] = [[None] * num_envs for _ in range(steps)]

    def flat(self, name: str) -> list:
        """Rows ``t * B + b`` of a formula field, as the arrays' ``reshape(T * B)``."""
        return [f for row in getattr(self, name) for f in row]

    def state_dict(self) -> dict:
        state = super().state_dict()
        for name in ("formulas", "next_formulas"):
            state[name] = encode_formulas([f for row in getattr(self, name)[: self.t] for f in row])
        return state

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        B = self.num_envs
        for name in ("formulas", "next_formulas"):
            flat = decode_formulas(state[name])
            for t in range(self.t):
                getattr(self, name)[t] = flat[t * B : (t + 1) * B]


class FormulaPPOTrainer(FormulaTasks, OnPolicyTrainer):
    """PPO on the task MDP of the formula baselines: pi(a | s; phi) and V(s; phi). The task
    MDP (progression, rewards) is `FormulaTasks`, as for the DQN baseline; the learner is the
    on-policy layer's."""

    def make_agent(self) -> FormulaPPOAgent:
        w = self.world
        return FormulaPPOAgent(self.config, w.observation_shape, self.n_actions, w.propositions)

    def make_buffer(self) -> FormulaRollout:
        c = self.config
        dim = self.world.observation_shape[0]
        return FormulaRollout(c.ppo.ppo_steps // c.num_envs, c.num_envs, dim, self.n_actions)

    def make_episode_arrays(self) -> None:
        super().make_episode_arrays()
        self.last_update: dict = {"hindsight_rows": 0}  # no HER (A.4)

    # ------------------------------------------------------------------ acting
    def act(self, obs: np.ndarray, conditions) -> np.ndarray:
        noise = self.rng.standard_normal((len(obs), self.n_actions))
        actions, logp, value = self.agent.act(obs, conditions, noise)  # a ~ pi(. | s; phi)
        r, t = self.buffer, self.buffer.t
        r.obs[t], r.actions[t], r.logp[t], r.value[t] = obs, actions, logp, value
        r.formulas[t] = list(conditions)
        return actions  # Gaussian samples u; the world gets world_action(u)

    def record_step(self, labels: np.ndarray, t: np.ndarray):
        success, terminal = super().record_step(labels, t)  # progress; -c, + R_F on true
        r, k, rows = self.buffer, self.buffer.t, np.arange(len(t))
        r.next_obs[k] = self.ep_obs[rows, t + 1]  # s_{t+1}, before any reset
        r.reward[k] = self.ep_rewards[rows, t]
        r.last[k] = terminal
        r.truncated[k] = ~terminal & (self.ep_len >= self.limit)
        r.next_formulas[k] = self.conditions()  # phi_{t+1}, before any reset
        r.t += 1
        return success, terminal

    def store_episode(self, b: int, n: int, success: bool, terminal: bool) -> None:
        """Its steps are in the rollout already; nothing else learns from an episode."""

    # ------------------------------------------------------------------ PPO
    def run_updates(self, before: int) -> None:
        r = self.buffer
        data = self._rollout_rows()
        x = self.agent.features(data.pop("obs"))  # normalised once for all epochs
        data["weight"] = torch.ones(len(data["adv"]), device=self.device)  # all on-policy
        agent = self.agent

        def evaluate(idx):  # pi(. | s; phi) and V(s; phi) of the minibatch (V -> GAE)
            formulas = [data["formulas"][i] for i in idx.tolist()]
            return (*agent.actor(x[idx], formulas), agent.critic(x[idx], formulas))

        ppo_update(self, data, evaluate)  # fdo.agents.on_policy.ppo
        # the normaliser moves only now, so the next rollout acts under one fixed map
        self.agent.norm.update(torch.from_numpy(r.obs.reshape(len(r), -1)))
        r.clear()

    @torch.no_grad()
    def _rollout_rows(self) -> dict:
        """GAE over the rollout: the trace is cut where an episode ends or the rollout does;
        a time-out and the rollout's end bootstrap from V(s_{t+1}; phi_{t+1})."""
        c, r = self.config, self.buffer
        T, B = r.steps, r.num_envs
        cont = ~r.last & ~r.truncated
        cont[-1] = False  # the rollout ends
        cut = np.flatnonzero(~cont.reshape(-1) & ~r.last.reshape(-1))
        boot = np.zeros(T * B, dtype=np.float32)  # 0 once the task is true or false
        if len(cut):
            following = r.flat("next_formulas")
            boot[cut] = (
                self.agent.value(r.next_obs.reshape(T * B, -1)[cut], [following[i] for i in cut])
                .cpu()
                .numpy()
            )
        next_values = bootstrap_values(r.value, cont, boot.reshape(T, B))
        adv, ret = option_gae(r.reward, r.value, next_values, cont, c.gamma, c.ppo.gae_lambda)
        flat = lambda a: as_tensor(a.reshape(T * B, *a.shape[2:]), self.device)  # noqa: E731
        return dict(
            obs=r.obs.reshape(T * B, -1),
            formulas=r.flat("formulas"),
            actions=flat(r.actions),
            logp=flat(r.logp),
            adv=flat(adv),
            ret=flat(ret),
        )

    # ------------------------------------------------------------------ checkpoint state
    def episode_state(self) -> dict:
        return {**super().episode_state(), "last_update": dict(self.last_update)}

    def load_episode_state(self, state: dict) -> None:
        super().load_episode_state(state)
        self.last_update = dict(state["last_update"])
