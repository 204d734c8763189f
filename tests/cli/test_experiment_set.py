"""``fdo experiment --set KEY=VALUE``: a tuple field takes the spellings the command line
offers (``64,64``, ``[64,64]``, ``(64, 64)``), each as a tuple of the field's type."""

import pytest

from fdo.cli.experiment_cmd import _parse_set
from fdo.evaluate.experiments import GRIDS, grid_jobs

from .helpers import invoke, refused


@pytest.mark.parametrize("spelling", ["64,64", "[64,64]", "(64, 64)", " 64 , 64 "])
def test_a_tuple_field_is_read_as_a_tuple_whatever_the_spelling(spelling, tmp_path):
    overrides = _parse_set([f"hidden={spelling}", "adam_betas=[0.9, 0.99]"])
    assert overrides == {"hidden": (64, 64), "adam_betas": (0.9, 0.99)}
    jobs = grid_jobs(GRIDS["fig5"], tmp_path, 1, 16, overrides, envs=["letter"])
    assert jobs and all(tuple(job.config["hidden"]) == (64, 64) for job in jobs)


def test_other_values_are_left_as_they_were():
    assert _parse_set(["lr=0.001", "eval_tasks=dnf,long:4", "hidden=32", "future=x"]) == {
        "lr": 0.001,
        "eval_tasks": ("dnf", "long:4"),
        "hidden": (32,),
        "future": "x",  # for the config to refuse, naming it
    }


def test_a_tuple_that_does_not_parse_is_refused(tmp_path):
    res = invoke("experiment", "fig5", "--out", tmp_path / "grid", "--set", "hidden=64,wide")
    refused(res, "--set hidden='64,wide': expected comma-separated int values", usage=True)
    assert not (tmp_path / "grid").exists()
