"""PPO's update, once for both PPO learners (the options', `fdo.agents.options.ppo`, and the
formula baselines', `fdo.agents.formula.ppo`), top-down as Stable-Baselines3's ``PPO.train``:
epochs, minibatches, the clipped surrogate, the value and entropy terms, the step. A learner
gives its rows and how its nets read a minibatch; the options add V's regression.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from fdo.nets.continuous import action_entropy, gaussian_log_prob


def ppo_update(trainer, rows: dict, evaluate: Callable, extra=None) -> None:
    """``ppo_epochs`` passes over ``rows`` in shuffled minibatches of ``ppo_minibatch``; on each,
    one Adam step on the clipped surrogate of the normalised advantages (each row weighted: 1
    on-policy, the hindsight weight on relabelled rows) + ``vf_coef`` x the critic's regression
    to the GAE return - ``ent_coef`` x the entropy of the action (``entropy_std_cap``: each std
    counted up to the cap) + ``vf_coef`` x ``extra``'s loss.

    ``rows``: tensors on the trainer's device, one row each: ``actions`` (the Gaussian samples),
    ``logp`` (at collection), ``adv``, ``ret``, ``weight``. ``evaluate(idx)``: the learner's
    Gaussian and critic on minibatch ``idx``, ``(mean, std, value)``. ``extra``: None, or the
    multi-step V's regression, with ``epoch()`` (after each shuffle) and ``loss(i)`` (of
    minibatch ``i``, or None)."""
    c = trainer.config.ppo
    n = len(rows["adv"])
    for _ in range(c.ppo_epochs):
        order = trainer.rng.permutation(n)
        if extra is not None:
            extra.epoch()
        for i, start in enumerate(range(0, n, c.ppo_minibatch)):
            idx = trainer.tensor(order[start : start + c.ppo_minibatch])
            noise = entropy_noise(trainer.rng, len(idx), trainer.n_actions, c.action_squash,
                                  idx.device)  # fmt: skip
            mean, std, value = evaluate(idx)
            logp = gaussian_log_prob(mean, std, rows["actions"][idx])
            entropy = action_entropy(mean, std, c.action_squash, noise, c.entropy_std_cap)
            advantages = normalise(rows["adv"][idx])
            policy_loss, kl, clipped = clipped_surrogate(
                logp, rows["logp"][idx], advantages, rows["weight"][idx], c.clip_eps
            )
            critic_loss = 0.5 * (value - rows["ret"][idx]).pow(2).mean()
            loss = policy_loss + c.vf_coef * critic_loss - c.ent_coef * entropy.mean()
            extra_loss = None if extra is None else extra.loss(i)
            if extra_loss is not None:
                loss = loss + c.vf_coef * extra_loss
            trainer.optimizer_step(loss)
            trainer.stats.critic_loss = float(critic_loss.detach())
            trainer.last_update.update(update_stats(policy_loss, entropy, kl, clipped))


def update_stats(policy_loss, entropy, kl, clipped) -> dict:
    """What a PPO minibatch step reports (``progress.csv``'s PPO columns)."""
    return dict(
        policy_loss=float(policy_loss.detach()),
        entropy=float(entropy.mean().detach()),
        approx_kl=float(kl),
        clip_fraction=float(clipped),
    )


LOG_RATIO_CAP = 20.0
"""|log pi / pi_old| above which a row's ratio is held at exp(+-20) (`clipped_surrogate`)."""


def clipped_surrogate(
    logp: torch.Tensor,
    logp_old: torch.Tensor,
    advantages: torch.Tensor,
    weights: torch.Tensor,
    eps: float,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """PPO's clipped objective as a loss, each row weighted (1 on-policy, the hindsight weight
    on relabelled rows); also the approximate KL and the fraction of clipped ratios."""
    # A row whose action the policy has made e^20 times likelier (or rarer) over the epochs is
    # clipped either way; capping the log-ratio keeps exp finite, whose inf would turn the
    # backward pass into NaN (docs/methods/options-ppo.md, "Files and resume").
    log_ratio = (logp - logp_old).clamp(-LOG_RATIO_CAP, LOG_RATIO_CAP)
    ratio = log_ratio.exp()
    surrogate = torch.minimum(ratio * advantages, ratio.clamp(1 - eps, 1 + eps) * advantages)
    loss = -(weights * surrogate).mean()
    with torch.no_grad():
        kl = ((ratio - 1) - log_ratio).mean()
        clipped = ((ratio - 1).abs() > eps).float().mean()
    return loss, kl, clipped


def normalise(x: torch.Tensor) -> torch.Tensor:
    """Per-minibatch advantage normalisation (the usual PPO recipe)."""
    if len(x) < 2:
        return x
    return (x - x.mean()) / (x.std() + 1e-8)


def entropy_noise(rng: np.random.Generator, rows: int, dim: int, squash: str, device=None):
    """Standard normal noise for the squashed action's entropy estimate of ``rows`` minibatch
    rows (`fdo.nets.continuous.action_entropy`), drawn on the CPU and put on ``device``; None
    where the entropy is exact (``clip``)."""
    if squash != "tanh":
        return None
    noise = torch.from_numpy(rng.standard_normal((rows, dim)).astype(np.float32))
    return noise if device is None else noise.to(device)
