"""From one recorded episode to replay rows: options, rewards and the targets' ingredients.

An episode is the observations ``s_0 .. s_n``, the actions ``a_0 .. a_{n-1}``, the world labels
``l_0 .. l_{n-1}`` (``l_t``: the label mask of the state entered by ``a_t``, 0 for none) and a
subgoal sequence ``xi``. Walking the labels through ``xi`` tells which option acted at every step
(Algorithm 1, lines 11-19: the option switches as soon as its subgoal is reached). The same walk
labels original and hindsight-relabelled episodes, so both share one code path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fdo.agents.options.subgoals import SubgoalSpace


@dataclass
class Rows:
    """Per-transition fields of one episode (length n), ready for the replay buffer."""

    actions: np.ndarray  # (n,)
    rewards: np.ndarray  # (n,) -c per step, + R_F on the step that reaches the last subgoal
    sequences: np.ndarray  # (n, K) remaining sequence xi_t = [g_t] + future_t, padded
    beta: np.ndarray  # (n,) 1 if g_t is reached at s_{t+1} (beta_g(s_{t+1}), eq. 4)
    boot_offset: np.ndarray  # (n,) e + 1 - t: steps from s_t to the state that reaches g_t
    has_boot: np.ndarray  # (n,) g_t is reached somewhere in this episode
    mc_sub: np.ndarray  # (n,) V_MC(t, t'): discounted reward until g_t is reached (eq. 2)
    mc_end: np.ndarray  # (n,) V_MC(t, T): discounted reward until the episode's end (eq. 2)
    success: bool


def walk(
    space: SubgoalSpace, labels: np.ndarray, seq: np.ndarray
) -> tuple[np.ndarray, np.ndarray, int]:
    """Index j_t of the active subgoal at each step, beta_t, and the number of steps used.

    Stops right after the step that reaches the last subgoal (the episode ends there).
    """
    length = int((seq != space.pad).sum())
    j = np.zeros(len(labels), dtype=np.int64)
    beta = np.zeros(len(labels), dtype=bool)
    cur = 0
    for t, label in enumerate(labels):
        j[t] = cur
        if space.reached(np.array([seq[cur]]), np.array([label]))[0]:
            beta[t] = True
            cur += 1
            if cur == length:
                return j[: t + 1], beta[: t + 1], t + 1
    return j, beta, len(labels)


def episode_rows(
    space: SubgoalSpace,
    labels: np.ndarray,
    actions: np.ndarray,
    seq: np.ndarray,
    gamma: float,
    step_cost: float,
    reward_final: float,
    fail_reward: float | None = None,
) -> Rows:
    """Replay rows for one episode following subgoal sequence ``seq`` (padded, length K).
    ``fail_reward``: the episode ended where its world failed (left a bounded world), and its
    last step, if the sequence is not done by then, pays this too."""
    j, beta, n = walk(space, labels, seq)
    length = int((seq != space.pad).sum())
    success = bool(beta[-1] and j[-1] == length - 1) if n else False
    rewards = np.full(n, -step_cost, dtype=np.float32)
    if success:
        rewards[-1] += reward_final
    elif fail_reward is not None and n == len(labels) and n:
        rewards[-1] += fail_reward
    k = len(seq)
    sequences = np.full((n, k), space.pad, dtype=np.int64)
    for t in range(n):
        rest = seq[j[t] :]
        sequences[t, : len(rest)] = rest

    # Discounted sums backwards: mc_end to the end, mc_sub to the end of the current segment.
    mc_end = np.zeros(n, dtype=np.float32)
    mc_sub = np.zeros(n, dtype=np.float32)
    boot_offset = np.zeros(n, dtype=np.int64)
    has_boot = np.zeros(n, dtype=bool)
    run_end, run_sub, end_t = 0.0, 0.0, -1
    for t in range(n - 1, -1, -1):
        run_end = rewards[t] + gamma * run_end
        if beta[t]:  # a segment ends here: its subgoal is reached at s_{t+1}
            run_sub, end_t = 0.0, t
        run_sub = rewards[t] + gamma * run_sub
        mc_end[t] = run_end
        mc_sub[t] = run_sub
        has_boot[t] = end_t >= 0
        boot_offset[t] = end_t + 1 - t if end_t >= 0 else 0
    return Rows(
        actions[:n].astype(np.int64),
        rewards,
        sequences,
        beta.astype(np.float32),
        boot_offset,
        has_boot,
        mc_sub,
        mc_end,
        success,
    )


def hindsight_sequence(
    space: SubgoalSpace,
    labels: np.ndarray,
    max_length: int,
    width: int,
    p_negated: float,
    rng: np.random.Generator,
) -> np.ndarray | None:
    """A subgoal sequence of 1..max_length subgoals (padded to ``width``) that the labels do
    satisfy (A.10 HER), or None if the episode reached no letter at all.

    Built left to right: each next subgoal is drawn among the literals (and, in a world with
    assignments, the assignments) reached after the previous one, and is placed at its *first*
    reach, so that the option switches of the relabelled episode are exactly the ones an agent
    following it would have made.
    """
    labels = np.asarray(labels, dtype=np.int64)  # label masks (fdo.envs.labels)
    events = np.flatnonzero(labels != 0)
    if len(events) == 0:
        return None
    bits = np.left_shift(1, np.arange(space.k, dtype=np.int64))
    target = int(rng.integers(1, max_length + 1))
    seq: list[int] = []
    prev = -1
    while len(seq) < target:
        later = events[events > prev]
        if len(later) == 0:
            break
        letters = np.flatnonzero(np.bitwise_or.reduce(labels[later]) & bits)  # the ones seen
        if rng.random() < p_negated:
            # "!x" is reached at the first later event holding a letter other than x
            x = int(rng.integers(space.k))
            hits = later[(labels[later] & ~bits[x]) != 0]
            if len(hits) == 0:
                continue
            goal, prev = space.k + x, int(hits[0])
        elif space.m:  # a letter or an assignment whose propositions all held together
            need = space.assignment_masks
            seen = np.flatnonzero(
                ((labels[later][:, None] & need[None, :]) == need[None, :]).any(0)
            )
            goal = int(rng.choice(np.concatenate([letters, 2 * space.k + seen])))
            want = bits[goal] if goal < space.k else need[goal - 2 * space.k]
            prev = int(later[(labels[later] & want) == want][0])
        else:
            letter = int(rng.choice(letters))
            goal, prev = letter, int(later[(labels[later] & bits[letter]) != 0][0])
        seq.append(goal)
    out = np.full(width, space.pad, dtype=np.int64)
    out[: len(seq)] = seq
    return out
