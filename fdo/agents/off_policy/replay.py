"""Replay buffers of whole episodes (Algorithm 1, line 30), stored once per frame.

Episodes are written contiguously into one ring: an episode of n transitions takes n + 1 rows,
row ``i`` holding frame ``s_i``; the last row holds only the final frame and is never sampled.
So ``s_{t+1}`` is row ``i + 1`` and the state that reaches the current subgoal is row
``i + boot_offset``: observations are kept once, not twice (half the memory of (s, s') pairs).
Rows of an episode are overwritten oldest first, so a live row only points at live rows.

`EpisodeReplay` holds the option agents' rows; `FormulaReplay` the formula-conditioned
baselines' (``fdo.agents.formula.dqn``). Both share the ring (`FrameRing`).
"""

from __future__ import annotations

import numpy as np
import torch

from fdo.agents.options.rows import Rows


class FrameRing:
    """The ring of frames: where an episode's rows go, and which rows may be sampled."""

    def __init__(
        self, capacity: int, obs_shape: tuple[int, ...], packed: bool = False, dtype=np.uint8
    ):
        """``packed``: the observations are 0/1 planes and are stored as bits, 8 cells a byte
        (Room's 13x17x17 egocentric view: 3,757 bytes a frame -> 470; a 1M-row ring 3.5 GiB ->
        0.44 GiB); a sampled batch is unpacked (docs/agent.md, "Option training"). ``dtype``:
        how unpacked frames are kept (uint8 for the grids' planes, float32 for vectors)."""
        self.capacity = capacity
        self.obs_shape = tuple(obs_shape)
        self.packed = packed
        cells = int(np.prod(obs_shape))
        shape = ((cells + 7) // 8,) if packed else tuple(obs_shape)
        self.frames = np.zeros((capacity, *shape), dtype=np.uint8 if packed else dtype)
        self.valid = np.zeros(capacity, dtype=bool)
        self.pos = 0
        self.size = 0
        self.transitions = 0  # transitions ever stored

    def _claim(self, frames: np.ndarray, n: int) -> np.ndarray:
        """Store the frames s_0 .. s_n of an episode of n transitions; its n transition rows."""
        if n + 1 > self.capacity:
            raise ValueError(f"episode of {n} steps does not fit a buffer of {self.capacity}")
        idx = (self.pos + np.arange(n + 1)) % self.capacity
        self.frames[idx] = self._encode(frames[: n + 1])
        self.valid[idx[:n]] = True
        self.valid[idx[n]] = False
        self.pos = int((self.pos + n + 1) % self.capacity)
        self.size = min(self.capacity, self.size + n + 1)
        self.transitions += n
        return idx

    def _encode(self, frames: np.ndarray) -> np.ndarray:
        if not self.packed:
            return frames
        if frames.size and frames.max() > 1:
            raise ValueError(
                f"a bit-packed replay stores 0/1 observations, got a value of {int(frames.max())}; "
                "the world should set binary_observations = False"
            )
        return np.packbits(frames.reshape(len(frames), -1), axis=1)

    def frame(self, idx: np.ndarray) -> np.ndarray:
        """The observations stored at rows ``idx``, as (len(idx), *obs_shape) of the ring's
        dtype."""
        rows = self.frames[idx]
        if not self.packed:
            return rows
        cells = int(np.prod(self.obs_shape))
        return np.unpackbits(rows, axis=1, count=cells).reshape(len(idx), *self.obs_shape)

    def _sample_rows(self, batch: int, rng: np.random.Generator) -> np.ndarray:
        idx = rng.integers(0, self.size, size=batch)
        bad = ~self.valid[idx]
        while bad.any():  # the end-of-episode rows are a small fraction: redraw them
            idx[bad] = rng.integers(0, self.size, size=int(bad.sum()))
            bad = ~self.valid[idx]
        return idx

    def __len__(self) -> int:
        return int(self.valid[: self.size].sum())

    # ----- checkpoints: plain data (tensors) a weights-only load can read, no pickled objects
    def _columns(self) -> dict[str, np.ndarray]:
        """The per-row arrays of the ring (frames, valid and a subclass's own fields)."""
        return {
            name: value
            for name, value in vars(self).items()
            if isinstance(value, np.ndarray) and value.shape[:1] == (self.capacity,)
        }

    def state_dict(self) -> dict:
        """Only the rows in use: before the ring is full that is a fraction of the capacity
        (Room's 1M-row ring of 17x17 views is 3.8 GB, of which a 100k-step run fills a tenth);
        rows past ``size`` were never written and still hold their initial value."""
        columns = {}
        for name, value in self._columns().items():
            rows = value[: self.size]
            columns[name] = self._column_out(name, rows)
        return {
            "capacity": self.capacity,
            "obs_shape": list(self.obs_shape),
            "packed": self.packed,
            "pos": self.pos,
            "size": self.size,
            "transitions": self.transitions,
            "columns": columns,
        }

    def load_state_dict(self, state: dict) -> None:
        mine = (self.capacity, list(self.obs_shape), self.packed)
        theirs = (state["capacity"], list(state["obs_shape"]), state["packed"])
        if mine != theirs:
            raise ValueError(f"replay of (capacity, obs_shape, packed) {theirs}, expected {mine}")
        self.pos, self.size = int(state["pos"]), int(state["size"])
        self.transitions = int(state["transitions"])
        columns = self._columns()
        if set(columns) != set(state["columns"]):
            raise ValueError(
                f"replay columns {sorted(state['columns'])}, expected {sorted(columns)}"
            )
        for name, value in columns.items():
            rows = self._column_in(name, state["columns"][name])
            if rows.shape != (self.size, *value.shape[1:]):
                raise ValueError(f"replay column {name} has shape {tuple(rows.shape)}")
            value[: self.size] = rows

    def __setstate__(self, state: dict) -> None:
        """Only for converting a pickled checkpoint of an older fdo, which kept the
        rows in use and each column's fill value (``fdo convert``)."""
        fills = state.pop("_fills", {})
        state.setdefault("packed", False)
        state.setdefault("obs_shape", state["frames"].shape[1:])
        self.__dict__.update(state)
        for name, fill in fills.items():
            if fill is not None:
                rows = state[name]
                full = np.empty((self.capacity, *rows.shape[1:]), dtype=rows.dtype)
                full[: self.size] = rows
                full[self.size :] = fill
                setattr(self, name, full)

    def _column_out(self, name: str, rows: np.ndarray):
        return torch.from_numpy(np.ascontiguousarray(rows).copy())

    def _column_in(self, name: str, saved) -> np.ndarray:
        return saved.numpy()


class EpisodeReplay(FrameRing):
    def __init__(
        self,
        capacity: int,
        obs_shape: tuple[int, ...],
        seq_len: int,
        pad: int,
        packed: bool = False,
        dtype=np.uint8,
        dead_ends: bool = False,
    ):
        """``dead_ends``: the world can fail (``failed``), and a row marks the last transition
        of an episode that ended so (``dead``: nothing to bootstrap from after it)."""
        super().__init__(capacity, obs_shape, packed, dtype)
        if dead_ends:  # a column only where a world can fail: other checkpoints keep theirs
            self.dead = np.zeros(capacity, dtype=bool)
        self.actions = np.zeros(capacity, dtype=np.int64)
        self.rewards = np.zeros(capacity, dtype=np.float32)
        self.sequences = np.full((capacity, seq_len), pad, dtype=np.int64)
        self.beta = np.zeros(capacity, dtype=np.float32)
        self.boot_offset = np.zeros(capacity, dtype=np.int64)
        self.has_boot = np.zeros(capacity, dtype=bool)
        self.mc_sub = np.zeros(capacity, dtype=np.float32)
        self.mc_end = np.zeros(capacity, dtype=np.float32)

    def add(self, frames: np.ndarray, rows: Rows, dead_end: bool = False) -> None:
        """Store an episode: ``frames`` are s_0 .. s_n, ``rows`` its n transitions;
        ``dead_end``: its last transition ended in a failure of the world."""
        n = len(rows.actions)
        if n == 0:
            return
        t = self._claim(frames, n)[:n]
        if hasattr(self, "dead"):
            self.dead[t] = False
            self.dead[t[-1]] = dead_end
        self.actions[t] = rows.actions
        self.rewards[t] = rows.rewards
        self.sequences[t] = rows.sequences
        self.beta[t] = rows.beta
        self.boot_offset[t] = rows.boot_offset
        self.has_boot[t] = rows.has_boot
        self.mc_sub[t] = rows.mc_sub
        self.mc_end[t] = rows.mc_end

    def sample(self, batch: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        idx = self._sample_rows(batch, rng)
        nxt = (idx + 1) % self.capacity
        boot = (idx + self.boot_offset[idx]) % self.capacity
        return dict(
            obs=self.frame(idx),
            next_obs=self.frame(nxt),
            boot_obs=self.frame(boot),
            actions=self.actions[idx],
            rewards=self.rewards[idx],
            sequences=self.sequences[idx],
            beta=self.beta[idx],
            boot_offset=self.boot_offset[idx],
            has_boot=self.has_boot[idx],
            mc_sub=self.mc_sub[idx],
            mc_end=self.mc_end[idx],
            **({"dead": self.dead[idx]} if hasattr(self, "dead") else {}),
        )


class FormulaReplay(FrameRing):
    """Episodes of the formula-conditioned baselines. Each row also holds the formula the
    Q-network was conditioned on at its frame, so the next state's formula is the next row's."""

    def __init__(
        self, capacity: int, obs_shape: tuple[int, ...], packed: bool = False, dtype=np.uint8
    ):
        super().__init__(capacity, obs_shape, packed, dtype)
        self.formulas = np.empty(capacity, dtype=object)
        self.actions = np.zeros(capacity, dtype=np.int64)
        self.rewards = np.zeros(capacity, dtype=np.float32)
        self.terminal = np.zeros(capacity, dtype=bool)

    def add(
        self,
        frames: np.ndarray,
        formulas: list,
        actions: np.ndarray,
        rewards: np.ndarray,
        terminal: np.ndarray,
    ) -> None:
        """An episode: frames and formulas of s_0 .. s_n, and its n actions, rewards, and whether
        each step ended the task (true or false; the time limit does not)."""
        n = len(actions)
        if n == 0:
            return
        idx = self._claim(frames, n)
        self.formulas[idx] = formulas[: n + 1]
        self.actions[idx[:n]] = actions
        self.rewards[idx[:n]] = rewards
        self.terminal[idx[:n]] = terminal

    def _column_out(self, name: str, rows: np.ndarray):
        if name != "formulas":
            return super()._column_out(name, rows)
        return encode_formulas(rows)

    def _column_in(self, name: str, saved) -> np.ndarray:
        if name != "formulas":
            return super()._column_in(name, saved)
        out = np.empty(len(saved["index"]), dtype=object)
        out[:] = decode_formulas(saved)
        return out

    def sample(self, batch: int, rng: np.random.Generator) -> dict:
        idx = self._sample_rows(batch, rng)
        nxt = (idx + 1) % self.capacity
        return dict(
            obs=self.frame(idx),
            next_obs=self.frame(nxt),
            formulas=list(self.formulas[idx]),
            next_formulas=list(self.formulas[nxt]),
            actions=self.actions[idx],
            rewards=self.rewards[idx],
            terminal=self.terminal[idx],
        )


def encode_formulas(formulas) -> dict:
    """Formulas as plain data: their distinct texts and an index per entry (None: never set)."""
    texts: dict = {}
    index = np.empty(len(formulas), dtype=np.int64)
    for i, f in enumerate(formulas):
        key = None if f is None else str(f)
        index[i] = texts.setdefault(key, len(texts))
    return {"texts": list(texts), "index": torch.from_numpy(index)}


def decode_formulas(saved: dict) -> list:
    from fdo.logic import parse

    distinct = [None if t is None else parse(t) for t in saved["texts"]]
    return [distinct[i] for i in saved["index"].tolist()]
