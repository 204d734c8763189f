"""The replay ring: bit-packed frames give back exactly what was stored, at an eighth of the
memory, and refuse observations that are not 0/1."""

import pickle

import numpy as np
import pytest

from fdo.agents.off_policy.replay import EpisodeReplay, FormulaReplay
from fdo.agents.options.rows import Rows


def _episode(rng, n, shape, width=3, pad=4):
    frames = (rng.random((n + 1, *shape)) < 0.3).astype(np.uint8)
    rows = Rows(
        actions=rng.integers(0, 4, n),
        rewards=rng.random(n).astype(np.float32),
        sequences=np.full((n, width), pad),
        beta=np.zeros(n, np.float32),
        boot_offset=np.ones(n, np.int64),
        has_boot=np.zeros(n, bool),
        mc_sub=np.zeros(n, np.float32),
        mc_end=np.zeros(n, np.float32),
        success=False,
    )
    return frames, rows


@pytest.mark.parametrize("shape", [(5, 7, 7), (13, 17, 17), (3, 3, 3)])
def test_packed_frames_round_trip_and_sample_like_plain_ones(shape):
    rng = np.random.default_rng(0)
    plain, packed = (EpisodeReplay(500, shape, 3, 4, packed=p) for p in (False, True))
    for _ in range(40):  # wraps around the ring several times
        frames, rows = _episode(rng, int(rng.integers(1, 30)), shape)
        plain.add(frames, rows)
        packed.add(frames, rows)
    cells = int(np.prod(shape))
    assert packed.frames.shape == (500, (cells + 7) // 8)
    assert packed.frames.nbytes <= plain.frames.nbytes / 8 + 500  # a byte per 8 cells, rounded up
    idx = np.arange(500)
    np.testing.assert_array_equal(packed.frame(idx), plain.frames)
    a, b = plain.sample(64, np.random.default_rng(1)), packed.sample(64, np.random.default_rng(1))
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    back = pickle.loads(pickle.dumps(packed))
    np.testing.assert_array_equal(back.frame(idx), plain.frames)


def test_packed_ring_rejects_non_binary_observations():
    ring = FormulaReplay(100, (2, 3, 3), packed=True)
    frames = np.full((3, 2, 3, 3), 2, np.uint8)
    with pytest.raises(ValueError, match="0/1 observations"):
        ring.add(frames, [None] * 3, np.zeros(2, int), np.zeros(2), np.zeros(2, bool))
    assert ring.size == 0  # nothing was half-written
