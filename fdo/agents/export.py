"""Weights-only checkpoints (``agent.pt``): one format for every agent kind."""

from __future__ import annotations

from fdo.agents.config import TrainConfig


class Exportable:
    """Mixed into an agent ``nn.Module`` built as ``cls(config, obs_shape, n_actions, props)``.

    ``FORMAT`` tags the file; ``EXTRA`` names plain attributes saved beside the weights.
    """

    FORMAT: str
    EXTRA: tuple[str, ...] = ()

    def export(self) -> dict:
        return {
            "format": self.FORMAT,
            "config": self.config.to_dict(),
            "obs_shape": list(self.obs_shape),
            "n_actions": self.n_actions,
            "propositions": list(self.propositions),
            "state_dict": self.state_dict(),
            **{name: getattr(self, name) for name in self.EXTRA},
        }

    @classmethod
    def from_export(cls, data: dict):
        if not isinstance(data, dict) or data.get("format") != cls.FORMAT:
            raise ValueError(f"not an fdo agent checkpoint of format {cls.FORMAT!r}")
        agent = cls(
            TrainConfig.from_dict(data["config"]),
            tuple(data["obs_shape"]),
            int(data["n_actions"]),
            tuple(data["propositions"]),
        )
        try:
            agent.load_state_dict(data["state_dict"])
        except RuntimeError as err:
            raise ValueError(f"checkpoint weights do not match its config: {err}") from None
        for name in cls.EXTRA:
            setattr(agent, name, data.get(name))
        return agent
