"""The learning-curve figures lay out whole: a grid of panels with points on the edges of the
fixed success axis, and a variant that lacks some panels' families."""

import csv
import warnings

from fdo.viz.curves import plot_grid


def test_many_panels_with_points_at_zero_and_one_keep_their_layout(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    for world in ("letter10", "letter20"):
        path = tmp_path / world / "fdo" / "seed0" / "evals.csv"
        path.parent.mkdir(parents=True)
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["env_steps", "family", "episodes", "success", "return", "optimality"])
            for i, family in enumerate(("dnf", "long:4", "long:8", "long:10")):
                w.writerow([100, family, 50, i % 2, 0.0, 0.5])  # success 0 or 1: on the axis' edge
    path = tmp_path / "letter20" / "option" / "seed0" / "evals.csv"  # one family, one world
    path.parent.mkdir(parents=True)
    path.write_text("env_steps,family,success,return,optimality\n100,dnf,0.5,0,0.5\n")
    figures = []
    real = Figure.savefig
    monkeypatch.setattr(
        Figure, "savefig", lambda fig, *a, **k: figures.append(fig) or real(fig, *a, **k)
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plot_grid(tmp_path, tmp_path / "out")
    assert not [w for w in caught if "constrained_layout" in str(w.message)], "panels collapsed"
    success = figures[0]
    assert len(success.axes) == 8 and all(ax.get_ylim() == (0.0, 1.0) for ax in success.axes)
    assert all(not line.get_clip_on() for ax in success.axes for line in ax.lines)
    assert "each point: 50 episodes per task family" in success.get_suptitle()
    optimality = figures[-1]
    assert [ax.get_ylabel() for ax in optimality.axes] == ["optimality"] * 8


def test_a_one_episode_evaluation_s_nan_interval_is_dropped_without_a_warning(tmp_path):
    from fdo.viz.evals import read_evals

    path = tmp_path / "evals.csv"
    path.write_text(
        "env_steps,family,success,return,optimality,episodes,success_ci,return_ci,optimality_ci\n"
        "100,dnf,1.0,9.5,0.8,1,nan,nan,nan\n"
    )
    warned = []
    rows = read_evals(path, warned.append)
    assert warned == [] and rows[("dnf", 100)]["success"] == 1.0
    assert "success_ci" not in rows[("dnf", 100)]
