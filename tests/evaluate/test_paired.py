import numpy as np
import pytest

from fdo.evaluate.paired import describe, paired_differences


def _records(values):
    return [
        dict(seed=1001 + i // 2, task=f"t{i % 2}", success=s, optimality=o, **{"return": r})
        for i, (s, o, r) in enumerate(values)
    ]


def test_paired_differences_are_episode_by_episode_and_refuse_other_episodes():
    a = _records([(1, 0.5, 2.0), (1, 0.2, 1.0), (0, 0.0, -1.0)])
    b = _records([(1, 0.25, 1.0), (0, 0.0, 0.0), (0, 0.0, -1.0)])
    d = paired_differences(a, b)
    np.testing.assert_allclose(d["success"], [0, 1, 0])
    np.testing.assert_allclose(d["optimality"], [0.25, 0.2, 0.0])
    np.testing.assert_allclose(d["return"], [1.0, 1.0, 0.0])
    assert describe({"success": d["success"]}).startswith("success +0.333 ± ")
    with pytest.raises(ValueError, match="not the same episodes"):
        paired_differences(a, b[::-1])
    with pytest.raises(ValueError, match="not the same episodes"):
        paired_differences(a, b[:2])
