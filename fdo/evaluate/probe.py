"""Does a continuous agent's option aim at its subgoal? The goal-sensitivity probe.

A goal-blind option can still reach its zone (a tour of every zone ends in the right one), so
success alone cannot tell. The probe measures three things on one-subgoal episodes of the
option alone (no planner, no shield), ``worlds`` fixed layouts per colour (layout seed
``seed + colour``), sampled actions (``stochastic``, as in training and the shipped planner) or
the actor's mean:

* **reach**: the share of episodes that reach their colour, the median of their steps over the
  yardstick's lower bound (the world's `step_lower_bound`), and the share that **enter another
  colour's zone first** (a goal-blind tour of k colours: (k - 1) / k);
* **actor shift**: on states of those rollouts, the actor's mean action under each positive
  subgoal (no future) against the average over subgoals, |mu_g(s) - mean_g' mu_g'(s)|, averaged
  over g, its median over states divided by the median std, per action dimension (a goal-
  directed actor moves by about one std in turning; one that ignores its subgoal by ~0);
* **critic spread**: on the same states, the spread (std over g) of the option critic V_g(s)
  and of V(s; xi) over sequences that differ only in which of two zones comes first,
  |V(s; a b) - V(s; b a)|: what the planner's and the adversarial scheme's choices rest on.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, field

import numpy as np
import torch

from fdo.envs import make_batch


@dataclass
class ProbeResult:
    env: str
    worlds: int
    seed: int
    colours: tuple[str, ...]
    success: dict[str, float]
    other_first: float
    """Share of all episodes whose first zone entered is not their subgoal's colour."""
    steps_over_bound: float
    """Median of steps / lower bound over the successful episodes (NaN if none)."""
    actor_shift: tuple[float, ...]
    """Per action dimension: median |mu_g - mean mu| over states and g, / median std."""
    critic_spread: float
    """Median over states of the std over subgoals of V_g(s)."""
    value_order_spread: float
    """Median over states of the mean over zone pairs of |V(s; a b) - V(s; b a)| (NaN: no V)."""
    episodes: list[dict] = field(default_factory=list)
    """One record per episode: colour, layout index, success, steps, first colour, bound."""

    def to_dict(self) -> dict:
        return asdict(self)

    def table(self) -> str:
        dims = " / ".join(f"{s:.3f}" for s in self.actor_shift)
        succ = ", ".join(f"{c} {v:.2f}" for c, v in self.success.items())
        return "\n".join(
            [
                "| success per colour | another colour first | steps / bound (median) "
                "| actor shift / std | V_g spread | V order spread |",
                "| --- | --- | --- | --- | --- | --- |",
                f"| {succ} | {self.other_first:.1%} | {self.steps_over_bound:.2f} | {dims} "
                f"| {self.critic_spread:.3f} | {self.value_order_spread:.3f} |",
            ]
        )


def goal_probe(
    agent,
    env_id: str,
    worlds: int = 64,
    seed: int = 1000,
    max_steps: int | None = None,
    states_every: int = 10,
    max_states: int = 2048,
    stochastic: bool = True,
) -> ProbeResult:
    """The probe of the module docstring for a PPO option agent in the continuous world
    ``env_id`` (its propositions must be the world's colours)."""
    space, k = agent.space, agent.space.k
    width = agent.config.max_level + 1
    layouts, colour_of = [], []
    for c in range(k):
        w = colour_world(env_id, worlds, seed, c)
        layouts += [w.get_layout(b) for b in range(worlds)]
        colour_of += [c] * worlds
    colour_of = np.array(colour_of)
    n = len(layouts)
    world = make_batch(env_id, n)
    obs = world.reset(layouts=layouts)
    props = tuple(world.propositions)
    if props != tuple(space.propositions):
        raise ValueError(f"the agent's propositions {space.propositions} are not {env_id}'s")
    bound = np.array(
        [world.step_lower_bound([[props[colour_of[i]]]], b=i) or 0 for i in range(n)],
        dtype=np.float64,
    )
    seq = np.full((n, width), space.pad, dtype=np.int64)
    seq[:, 0] = colour_of
    rng = np.random.default_rng(seed)
    limit = max_steps or world.max_episode_steps
    done = np.zeros(n, bool)
    success = np.zeros(n, bool)
    steps = np.zeros(n, np.int64)
    first = np.full(n, -1, np.int64)
    states: list[np.ndarray] = []
    failed = getattr(world, "failed", None)
    for t in range(limit):
        if t % states_every == 0 and sum(len(s) for s in states) < max_states:
            states.append(obs[~done])
        noise = rng.standard_normal((n, agent.n_actions))
        u, _, _ = agent.act(obs, seq, noise if stochastic else np.zeros_like(noise))
        obs, labels = world.step(agent.to_world(u))
        labels = labels.astype(np.int64)  # label masks (fdo.envs.labels)
        entered = (labels != 0) & (first < 0) & ~done
        first[entered] = np.log2(labels[entered] & -labels[entered]).astype(np.int64)  # lowest
        hit = ((labels >> colour_of) & 1).astype(bool) & ~done
        success |= hit
        steps[hit] = t + 1
        out = failed() & ~done if failed is not None else np.zeros(n, bool)
        done |= hit | out
        if done.all():
            break
    s = np.concatenate(states)[:max_states] if states else obs[:0]
    shift, spread, order = _sensitivity(agent, s, width)
    ok = success & (bound > 0)
    names = props
    return ProbeResult(
        env=env_id,
        worlds=worlds,
        seed=seed,
        colours=tuple(names),
        success={names[c]: float(success[colour_of == c].mean()) for c in range(k)},
        other_first=float(((first >= 0) & (first != colour_of)).mean()),
        steps_over_bound=float(np.median(steps[ok] / bound[ok])) if ok.any() else float("nan"),
        actor_shift=shift,
        critic_spread=spread,
        value_order_spread=order,
        episodes=[
            dict(
                colour=names[colour_of[i]],
                layout=int(i % worlds),
                success=bool(success[i]),
                steps=int(steps[i]) if success[i] else None,
                first=names[first[i]] if first[i] >= 0 else None,
                bound=int(bound[i]),
            )
            for i in range(n)
        ],
    )


def colour_world(env_id: str, worlds: int, seed: int, colour: int):
    """The probe's ``worlds`` layouts for subgoal ``colour`` (layout seed ``seed + colour``), as a
    reset batch (for a controller to run on the same episodes)."""
    world = make_batch(env_id, worlds)
    world.reset(seed=seed + colour)
    return world


@torch.no_grad()
def _sensitivity(agent, states: np.ndarray, width: int):
    """(actor shift per dim, V_g spread, V order spread) on ``states``."""
    space, k, m = agent.space, agent.space.k, len(states)
    if m == 0:
        return (float("nan"),) * agent.n_actions, float("nan"), float("nan")
    x = agent.features(states)
    means, stds, values = [], [], []
    for g in range(k):
        seq = torch.full((m, width), space.pad, dtype=torch.long, device=x.device)
        seq[:, 0] = g
        mean, std = agent.distribution(x, seq)
        means.append(mean)
        stds.append(std)
        values.append(agent.option_value(states, seq))
    mu = torch.stack(means)  # (k, m, dims)
    dev = (mu - mu.mean(0)).abs().mean(0)  # (m, dims)
    std = torch.stack(stds).median(0).values.median(0).values  # per dim, over g and states
    shift = tuple(float(v) for v in dev.median(0).values / std)
    spread = float(torch.stack(values).std(0).median())
    order = float("nan")
    if getattr(agent, "v", None) is not None and k >= 2:
        gaps = []
        for a, b in itertools.combinations(range(k), 2):
            ab = torch.full((m, width), space.pad, dtype=torch.long, device=x.device)
            ab[:, 0], ab[:, 1] = a, b
            ba = ab.clone()
            ba[:, 0], ba[:, 1] = b, a
            gaps.append((agent.sequence_value(states, ab) - agent.sequence_value(states, ba)).abs())
        order = float(torch.stack(gaps).mean(0).median())
    return shift, spread, order


__all__ = ["ProbeResult", "colour_world", "goal_probe"]
