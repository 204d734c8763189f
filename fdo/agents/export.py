"""Weights-only agent files (``agent.pt``): one format for every agent kind.

A file is a dict of tensors and plain data (no pickled objects), read with
``torch.load(weights_only=True)`` so that opening one can never run code. Besides the weights it
holds the training config, the shapes the nets were built for and plain extras such as the
calibrated unsafe-action threshold ``kappa`` and the planner settings the agent ships with.
The weights are saved on the CPU, whatever device the agent is on, and an agent is built on the
CPU from a file (``fdo.agents.load_agent`` then moves it to the device asked for).
"""

from __future__ import annotations

import math

import torch

from fdo.agents.checkpoint import check_world
from fdo.agents.config import TrainConfig
from fdo.nets.device import resolve_device


class Exportable:
    """Mixed into an agent ``nn.Module`` built as ``cls(config, obs_shape, n_actions, props)``.

    ``FORMAT`` tags the file; ``EXTRA`` names plain attributes saved beside the weights.
    """

    FORMAT: str
    EXTRA: tuple[str, ...] = ()

    def export(self) -> dict:
        weights = self.state_dict()
        for name, value in weights.items():  # on the CPU: a file loads on any device
            weights[name] = value.cpu()  # (the tensor itself if it is there already)
        return {
            "format": self.FORMAT,
            "config": self.config.to_dict(),
            "obs_shape": list(self.obs_shape),
            "n_actions": self.n_actions,
            "propositions": list(self.propositions),
            **({"assignments": [list(a) for a in self.assignments]} if self.assignments else {}),
            "state_dict": weights,
            **{name: getattr(self, name) for name in self.EXTRA},
            **self.build_extras(),
        }

    def build_extras(self) -> dict:
        """Plain data beyond the shapes that the constructor needs (``from_export`` passes it
        back through ``build_kwargs``)."""
        return {}

    @classmethod
    def build_kwargs(cls, data: dict) -> dict:
        """Constructor keywords from an exported dict's ``build_extras``."""
        return {}

    @classmethod
    def from_export(cls, data: dict):
        """The agent of an exported dict; ValueError naming the problem for anything else
        (another format, junk under the right tag, weights that do not fit, NaN weights)."""
        if not isinstance(data, dict) or data.get("format") not in cls.formats():
            raise ValueError(f"not an fdo agent checkpoint of format {cls.FORMAT!r}")
        if isinstance(data.get("config"), dict):
            check_world(data["config"].get("env"))
        try:
            config = data["config"]
            if not isinstance(config, dict):
                raise TypeError("config is not a dict of fields")
            agent = cls(
                TrainConfig.from_dict(config),
                tuple(int(x) for x in data["obs_shape"]),
                int(data["n_actions"]),
                tuple(str(p) for p in data["propositions"]),
                assignments=tuple(tuple(str(p) for p in a) for a in data.get("assignments") or ()),
                **cls.build_kwargs(data),
            )
        except (KeyError, TypeError, ValueError, AttributeError, RuntimeError) as err:
            raise ValueError(
                f"corrupt fdo agent checkpoint ({type(err).__name__}: {err})"
            ) from None
        agent.load_export(data)
        return agent

    @classmethod
    def formats(cls) -> tuple[str, ...]:
        """File formats this class reads: its own and the older ones it still understands."""
        return (cls.FORMAT,)

    def load_export(self, data: dict) -> None:
        """Weights and extras of an exported dict into this agent (same shapes)."""
        weights = data.get("state_dict")
        if not isinstance(weights, dict) or not all(
            isinstance(v, torch.Tensor) for v in weights.values()
        ):
            raise ValueError("corrupt fdo agent checkpoint: state_dict is not a dict of tensors")
        bad = [k for k, v in weights.items() if v.is_floating_point() and not v.isfinite().all()]
        if bad:
            raise ValueError(
                f"the agent's weights are not finite ({', '.join(bad[:3])}): the run that wrote "
                "it diverged; use an earlier checkpoint or snapshot"
            )
        try:
            self.load_state_dict(weights)
        except RuntimeError as err:
            raise ValueError(f"checkpoint weights do not match its config: {err}") from None
        for name in self.EXTRA:
            setattr(self, name, _check_extra(name, data.get(name)))


def _check_extra(name: str, value):
    """Extras are plain: kappa a finite number or None, planner a dict of settings or None."""
    if name == "kappa" and value is not None:
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"corrupt fdo agent checkpoint: kappa={value!r}")
        return float(value)
    if name == "planner" and value is not None and not isinstance(value, dict):
        raise ValueError(f"corrupt fdo agent checkpoint: planner={value!r}")
    return value


class AgentBase(Exportable, torch.nn.Module):
    """What every agent is built from: ``cls(config, obs_shape, n_actions, propositions,
    assignments=(), device=None, **extras)``; a kind of agent says what it is for
    (``OPTIONS``, ``VECTOR_OBS``)
    and builds its nets in `build` (``extras``: what its ``build_kwargs`` reads from a file),
    on the CPU, then moved to ``device`` if one is given (``auto``, ``cpu``, ``cuda``). Option
    agents also get the subgoal set G of the propositions (``space``,
    `fdo.agents.options.subgoals.SubgoalSpace`) and of ``assignments``, the world's sets of
    several propositions that hold at once (`world_assignments` of its ``label_sets``); the
    formula baselines read formulas."""

    OPTIONS = True
    """An agent of options (methods fdo / option); False: a formula baseline (gcn-ltl, gru-ltl)."""
    VECTOR_OBS = False
    """Its nets read vector observations (the continuous worlds)."""

    def __init__(
        self,
        config: TrainConfig,
        obs_shape,
        n_actions: int,
        propositions,
        *,
        assignments=(),
        device=None,
        **extras,
    ):
        from fdo.agents.config import FORMULA_METHODS
        from fdo.agents.options.subgoals import SubgoalSpace

        name = type(self).__name__
        if config.is_formula == self.OPTIONS:
            methods = ("fdo", "option") if self.OPTIONS else FORMULA_METHODS
            raise ValueError(f"{name} is for {methods}, not {config.method!r}")
        if self.VECTOR_OBS and len(obs_shape) != 1:
            raise ValueError(f"{name} reads vector observations, not shape {tuple(obs_shape)}")
        super().__init__()
        self.config = config
        self.obs_shape = tuple(obs_shape)
        self.n_actions = int(n_actions)  # Discrete actions, or the length of a Box's vector
        self._propositions = tuple(propositions)
        self._assignments = tuple(tuple(a) for a in assignments)
        if self.OPTIONS:
            self.space = SubgoalSpace(self._propositions, self._assignments)
        self.build(**extras)  # on the CPU (its initial weights are the same on every device)
        if device is not None:
            self.to(resolve_device(device))

    def build(self, **extras) -> None:
        """The agent's nets, from ``self.config`` and the shapes."""
        raise NotImplementedError

    @property
    def device(self) -> torch.device:
        """Where the agent's nets are: the CPU, unless moved (``agent.to(device)``,
        ``fdo.agents.load_agent(path, device=...)``, a trainer's ``device``). Its methods take
        NumPy arrays or tensors anywhere and move them here; what they return as tensors is
        here too (``.cpu().numpy()`` brings it back)."""
        device = self.__dict__.get("_device")
        if device is None:  # looked up once, not by next(parameters()) on every call
            params = next(self.parameters(), None)
            device = self._device = torch.device("cpu") if params is None else params.device
        return device

    def _apply(self, fn, recurse=True):
        self.__dict__.pop("_device", None)  # .to() and the like: look it up again
        return super()._apply(fn, recurse)

    @property
    def assignments(self) -> tuple[tuple[str, ...], ...]:
        """The subgoals of several propositions at once (`SubgoalSpace.assignments`): the
        world's label sets of two or more; none in a world of one proposition per step."""
        if self.OPTIONS:
            return getattr(self.space, "assignments", ())  # an older pickled space has none
        return self._assignments

    @property
    def propositions(self) -> tuple[str, ...]:
        # an option agent unpickled from an older fdo (fdo convert) has its space only
        return self.space.propositions if self.OPTIONS else self._propositions
