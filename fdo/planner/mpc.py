"""The model-free MPC option planner: Algorithm 2 of the paper, batched over episodes.

For every episode of the batch:
  line 3    decompose the live formula into its accepting subgoal sequences (Algorithm 3)
  line 4    its unsafe symbols U_s = {q : prog({q}, phi) = false}
  line 5    xi* = argmax_xi V(s; xi)
  line 8    act with the option of xi*[0] conditioned on xi*[1:], masking actions that come too
            close to an unsafe symbol (Q_q(s, a; empty) >= kappa)
  line 11   progress the formula on every step's label, and
  line 12-14 re-plan (decompose, unsafe set, argmax V) whenever the formula changed.
Algorithm 2 progresses only when xi*[0] is reached and pops reached subgoals from every
sequence; progressing on every label and decomposing the progressed formula is the exact form
of the same idea (docs/logic.md, "Progression"): an event that is no subgoal can still change
what remains.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from fdo.agents.options.dqn.agent import DQNAgent
from fdo.envs.labels import symbols_of
from fdo.logic import FALSE, Literal, Task, advance, candidates, is_open
from fdo.planner.config import CONTINUOUS_ONLY, PlannerConfig
from fdo.planner.safety import avoided_subgoals, default_kappa, exempt, safe_actions
from fdo.planner.symmetry import SymmetricCritic


@dataclass
class Plan:
    """What the planner chose at one re-plan, for display (``fdo solve``)."""

    step: int
    formula: Task
    sequence: tuple[Literal, ...]
    value: float
    hold: Literal | None = None


def undominated(seqs: list[tuple[Literal, ...]]) -> list[tuple[Literal, ...]]:
    """Drop every sequence that has another candidate as a proper suffix.

    Exact progression keeps "do it again" branches: after ``e`` completes ``(!c U (d | e)) ; X``
    the formula is ``X | ((!c U (d | e)) ; X)``, whose sequences are ``X``'s and ``[e] + X``'s.
    Reaching ``[e] + xi`` in order also reaches ``xi`` in order, so the longer one is never the
    better plan; without this filter a value that prefers the nearby ``e`` (the myopic baseline,
    or any V with small errors) re-enters ``e`` forever. Algorithm 2 avoids the same trap by
    popping reached subgoals from a fixed set of sequences; the formula stays exact here.
    """
    present = set(seqs)
    return [s for s in seqs if not any(s[j:] in present for j in range(1, len(s)))]


class OptionPlanner:
    """Algorithm 2 for a batch of episodes: ``reset`` with one task per episode, then ``act`` on
    the observations and ``observe`` the labels of every step until ``done``."""

    def __init__(self, agent: DQNAgent, config: PlannerConfig | None = None):
        config = PlannerConfig() if config is None else config
        if not isinstance(config, PlannerConfig):
            raise TypeError(f"config must be a PlannerConfig, got {type(config).__name__}")
        executor = getattr(agent, "EXECUTOR", "options")
        if executor != "options":
            raise TypeError(
                f"OptionPlanner runs grid option agents; this agent executes tasks as "
                f"{executor!r}: use fdo.solve(agent, task) or "
                "fdo.evaluate.zero_shot.make_policy(agent, config, env_id), which pick its "
                "executor (a Navigation agent: ContinuousOptionPlanner(agent, env_id, config))"
            )
        unread = [k for k in CONTINUOUS_ONLY if k in config.changes()]
        if unread:
            raise ValueError(
                f"planner settings {', '.join(unread)} are for continuous worlds: a grid option "
                "agent has no Gaussian to sample and no shield (it masks unsafe actions: kappa)"
            )
        config.check_agent(agent)
        self.config = config
        self.agent = agent
        self.critic = SymmetricCritic(agent) if config.symmetric else agent
        self.space = agent.space
        c = agent.config
        kappa = config.kappa
        if kappa is None:  # fitted to this critic at the end of training, else the analytic one
            kappa = agent.kappa or default_kappa(c.gamma, c.step_cost, c.reward_final)
        self.kappa = kappa
        """The unsafe-action threshold in use (``config.kappa`` or the agent's own)."""

    def reset(self, formulas: list[Task], seeds: list[int] | None = None) -> None:
        """Start one episode per task (any kind of the task protocol, `fdo.logic.task`);
        ``seeds`` (one per episode) make the cycle-breaking draws of an episode independent of
        the batch it runs in."""
        self.formulas = list(formulas)
        seeds = range(len(formulas)) if seeds is None else seeds
        self.rngs = [np.random.default_rng([self.config.seed, int(s)]) for s in seeds]
        self.plans: list[tuple[Literal, ...] | None] = [None] * len(formulas)
        self.visits = np.zeros(len(formulas), dtype=np.int64)
        """Accepting visits of each episode so far (a finite task: 1 once it is done)."""
        self.unsafe: list[list[int]] = [[] for _ in formulas]
        self.avoid: list[list] = [[] for _ in formulas]
        """Each episode's avoided subgoals (`avoided_subgoals`); ``unsafe`` their indices."""
        self.history: list[list[Plan]] = [[] for _ in formulas]
        self.needs_plan = np.ones(len(formulas), dtype=bool)
        self.visited: list[set] = [set() for _ in formulas]
        self.t = 0

    @property
    def done(self) -> np.ndarray:
        return np.array([not is_open(f) for f in self.formulas])

    def fail(self, mask: np.ndarray) -> None:
        """End the episodes of ``mask`` as failures (their world failed: a user env ended on
        its own, a robot left a bounded world)."""
        for b in np.flatnonzero(mask):
            self.formulas[b] = FALSE

    @property
    def width(self) -> int:
        """How long a subgoal sequence the agent was trained to read (its curriculum's last
        level): an infinite task's cycle is unrolled to it, at least twice."""
        return int(getattr(self.agent.config, "max_level", 5))

    # ------------------------------------------------------------------ lines 3-5, 12-14
    def _encode(self, seqs: list[tuple[Literal, ...]]) -> np.ndarray:
        width = max(1, max(len(s) for s in seqs))
        return np.stack([self.space.encode(s, width) for s in seqs])

    def _values(self, obs: np.ndarray, seqs: np.ndarray) -> np.ndarray:
        """The planner's score of each sequence (``config.score``); sequences are non-empty."""
        score = self.config.score
        if score == "v" or self.agent.v is None:
            return self.critic.sequence_value(obs, seqs).cpu().numpy()
        q = self._first_option_values(obs, seqs)
        if score == "q":  # V would go unused: skip its forward pass
            return q.cpu().numpy()
        return (0.5 * (self.critic.sequence_value(obs, seqs) + q)).cpu().numpy()

    def _first_option_values(self, obs: np.ndarray, seqs: np.ndarray) -> torch.Tensor:
        """``score q``: the first option's own critic, max_a Q(s, a; xi[1:])."""
        return self.critic.q_values(obs, seqs).max(1).values

    @torch.no_grad()
    def _replan(self, obs: np.ndarray, envs: np.ndarray) -> None:
        owners, cands, holds = [], [], []
        for b in envs:
            plans = candidates(self.formulas[b], self.width)
            hold_of = {  # the plans of subgoals the agent has (not `red & yellow` in FlatWorld)
                c.sequence: c.hold
                for c in plans
                if c.sequence and all(self.space.knows(g) for g in c.sequence)
            }
            seqs = undominated(list(hold_of))
            if not seqs:  # nothing to reach: stay safe (an infinite task's safety loop)
                self.plans[b] = ()
                self.history[b].append(Plan(self.t, self.formulas[b], (), float("nan")))
            owners += [b] * len(seqs)
            cands += seqs
            holds += [hold_of[q] for q in seqs]
            self.avoid[b] = avoided_subgoals(
                self.formulas[b], self.space, self.config.avoid_setbacks
            )
            self.unsafe[b] = [self.space.index(g) for g in self.avoid[b]]
        self.needs_plan[envs] = False
        if not cands:
            return
        owners_arr = np.array(owners)
        values = self._values(obs[owners_arr], self._encode(cands))
        for b in envs:
            idx = np.flatnonzero(owners_arr == b)
            if len(idx) == 0:
                continue
            best = idx[np.argmax(values[idx])]  # line 5 / 14: xi* = argmax V(s; xi)
            self.plans[b] = cands[best]
            if self.space.m:  # a part of the plan's next conjunction is no unsafe symbol
                kept = exempt(self.avoid[b], cands[best][0])
                self.unsafe[b] = [self.space.index(g) for g in kept]
            self.history[b].append(
                Plan(self.t, self.formulas[b], cands[best], float(values[best]), holds[best])
            )

    def _acting(self, obs: np.ndarray) -> list[int]:
        """Re-plan the live episodes that need it; the live episodes that have a plan (an
        empty plan, nothing to reach, acts too: safely, at random)."""
        live = ~self.done
        replan = np.flatnonzero(live & self.needs_plan)
        if len(replan):
            self._replan(obs, replan)
        return [b for b in np.flatnonzero(live) if self.plans[b] is not None]

    # ------------------------------------------------------------------ line 8
    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        envs = self._acting(obs)
        actions = np.zeros(len(obs), dtype=np.int64)
        if not envs:
            return actions
        plans = [self.option_sequence(self.plans[b]) for b in envs]
        q = self.critic.q_values(obs[envs], self._encode(plans)).cpu().numpy()
        for i, b in enumerate(envs):
            if not self.plans[b]:  # nothing to reach: any safe action, drawn at random
                q[i] = self.rngs[b].random(q.shape[1])
        if self.config.avoid_unsafe:
            pairs = [(i, g) for i, b in enumerate(envs) for g in self.unsafe[b]]
            if pairs:
                rows = np.array([i for i, _ in pairs])
                goals = np.full((len(pairs), 1), self.space.pad)
                goals[:, 0] = [g for _, g in pairs]
                unsafe_q = self.critic.q_values(obs[np.array(envs)[rows]], goals).cpu().numpy()
                for i in range(len(envs)):
                    allowed, danger = safe_actions(unsafe_q[rows == i], self.kappa)
                    if allowed.any():
                        q[i] = np.where(allowed, q[i], -np.inf)
                    else:
                        q[i] = -danger
        if self.config.break_loops:
            self._break_loops(obs, envs, q)
        actions[envs] = q.argmax(1)
        return actions

    def option_sequence(self, plan: tuple[Literal, ...]) -> tuple[Literal, ...]:
        """What the running option is conditioned on: the plan's first subgoal xi*[0], then its
        future xi*[1:] (line 8); an empty plan (nothing to reach), the first proposition, whose
        actions are then drawn at random. A subclass may change it
        (benchmarks/diagnostics/bench_planner.py cuts the future to probe how much the options use
        it)."""
        return plan or (Literal(self.space.propositions[0]),)

    def _break_loops(self, obs: np.ndarray, envs: list[int], q: np.ndarray) -> None:
        """A greedy policy in a deterministic world that comes back to the same observation with
        the same task left is in a cycle it will never leave (an imprecise critic can make two
        cells point at each other). Then, and only then, act at random among the allowed
        actions, as the usual small evaluation epsilon of DQN would, but without ever stepping
        on an avoided symbol. Episodes that do not cycle are unaffected."""
        for i, b in enumerate(envs):
            key = (obs[b].tobytes(), self.formulas[b], int(self.visits[b]))  # a patrol's
            # cycle, which visits, is no loop to break
            if key in self.visited[b]:
                allowed = np.flatnonzero(np.isfinite(q[i]))
                if len(allowed) > 1:
                    q[i] = -np.inf
                    q[i, self.rngs[b].choice(allowed)] = 0.0
            else:
                self.visited[b].add(key)

    # ------------------------------------------------------------------ line 11
    def observe(self, labels: np.ndarray) -> None:
        """Line 11: advance every live task on its step's label (count its accepting visits);
        re-plan those whose task changed."""
        self.t += 1
        for b, label in enumerate(labels):
            f = self.formulas[b]
            if not is_open(f):
                continue
            g, visit = advance(f, symbols_of(label, self.space.propositions))
            self.visits[b] += visit
            if g != f:
                self.formulas[b] = g
                self.needs_plan[b] = True
