"""The off-policy learners' settings: the ``dqn`` section of a `fdo.agents.config.TrainConfig`
(a world with discrete actions). Defaults are Table 2; where the paper leaves a choice open, the
field says what we chose, and docs/methods/options-dqn.md or docs/decisions.md why."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

MAX_BUFFER = 100_000_000
"""The largest replay (``buffer_size``), 100x Table 2's: its rows are allocated up front."""


@dataclass
class DQNConfig:
    """The settings of the grid worlds' DQN learners (the off-policy layer; Table 2): the
    ``dqn`` section of a `TrainConfig` whose world has discrete actions."""

    learning_starts: int = 10_000
    """Env steps collected before the first update (not in the paper; standard DQN warm-up)."""
    batch_size: int = 256
    """Batch size for training options (Q)."""
    eps_init: float = 0.75
    eps_final: float = 0.05
    eps_fraction: float = 0.5
    """Table 2's 'exploration epsilon factor 0.5', read as the fraction of total_steps over which
    epsilon decays linearly from eps_init to eps_final (the paper does not define it)."""
    q_update_every: int = 10
    """Env steps between updates of Q (Table 2: 10 Letter, 5 Room)."""
    v_update_every: int = 10
    """Env steps between updates of V (Table 2: 10 Letter, 5 Room)."""
    target_update_every: int = 2000
    """Env steps between copies of the online nets into the lagged ones (Table 2: 2000 / 1500)."""
    buffer_size: int = 1_000_000
    """Replay capacity in transitions (Table 2: 1e6)."""
    double_q: bool = False
    """Double-DQN targets. The paper cites Van Hasselt et al. 2016 only for its lagged networks;
    off: the worlds are deterministic with four actions (little over-estimation to correct), and
    the extra forward pass costs time (docs/decisions.md, "Where does a DQN update's time
    go?")."""
    q_return_bound: bool = False
    """Raise each Q target (eq. 4) to the return the stored trajectory got where that return is
    exact (a lower bound of Q in a deterministic world; He et al. 2017), so a long lucky path
    reaches its first step at once. Not in the paper (docs/methods/options-dqn.md,
    "Return bound on Q")."""
    v_q_floor: bool = False
    """Raise each V target (eq. 2) to the lagged critic's greedy value max_a Q^-_{xi[0]}(s, a;
    xi[1:]). Not in the paper: eq. 2 learns V from epsilon-greedy, relabelled returns, so V lags
    the options and eq. 4 pays them that low value (docs/methods/options-dqn.md, "V floor")."""
    cnn_bf16: bool = False
    """Run the CNN's convolutions in bfloat16 (autocast; weights, GCN and MLP stay float32).
    For large views (Room's agent-centred 17x17) on CPUs with AMX / AVX512-BF16; not in the
    paper (docs/decisions.md, "Where does a DQN update's time go?")."""

    def checks(self) -> dict[str, tuple[bool, str]]:
        """Each field's test and what it must be, for the message that refuses it."""
        c = self
        return {
            "learning_starts": (c.learning_starts >= 0, ">= 0"),
            "batch_size": (
                0 < c.batch_size <= c.buffer_size,
                f">= 1 and must not exceed buffer_size={c.buffer_size!r}",
            ),
            "eps_init": (
                0.0 <= c.eps_final <= c.eps_init <= 1.0,
                f"in [eps_final, 1] (eps_final={c.eps_final!r}, which must be >= 0)",
            ),
            "eps_fraction": (0.0 < c.eps_fraction <= 1.0, "in (0, 1]"),
            "q_update_every": (c.q_update_every > 0, ">= 1"),
            "v_update_every": (c.v_update_every > 0, ">= 1"),
            "target_update_every": (c.target_update_every > 0, ">= 1"),
            "buffer_size": (
                1 <= c.buffer_size <= MAX_BUFFER,
                f"in 1..{MAX_BUFFER:,} (a replay row takes 100 to 600 bytes)",
            ),
        }


DQN_FIELDS = tuple(f.name for f in dataclasses.fields(DQNConfig))
"""The settings of the ``dqn`` section."""
