"""The training bar: it says when it is evaluating (the final evaluation can outlast the
training), its time left counts the evaluations, and it tells the training success from the
zero-shot score."""

from fdo.agents.run import _Bar


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_the_bar_shows_the_evaluation_then_goes_back():
    bar = _Bar(100, 0)
    try:
        bar.update(50, dict(steps_per_s=10, level=1, train_success=0.5))
        before = bar.lines()
        with bar.evaluating(("dnf", "recursive"), 50, steps=60):
            assert "evaluating dnf, recursive, 50 episodes each" in bar.lines()[0]
            assert bar.progress.tasks[0].completed == 60, "the steps it evaluates at"
        assert bar.lines() == before
    finally:
        bar.close()


def test_the_time_left_counts_the_evaluations_and_the_scores_are_told_apart():
    clock = Clock()
    bar = _Bar(1000, 0, eval_every=500, clock=clock)
    try:
        assert bar.evals_left() == 2  # at 500 and at the end
        assert bar.time_left_text().startswith("-:--:--")
        clock.now = 10
        bar.update(250, dict(steps_per_s=25, level=3, train_success=0.52))
        assert bar.lines() == ["25 steps/s   train success (level 3) 0.52"]
        assert bar.time_left_text() == "0:00:30 + 2 untimed evals", "says it leaves them out"
        clock.now = 20
        bar.update(500, dict(steps_per_s=25, level=3, train_success=0.6))
        with bar.evaluating(("dnf",), 4):
            clock.now = 50  # the evaluation takes 30 s; the training 20 s for 500 steps
        bar.evaluated(500, {"dnf": 0.93, "recursive": 0.8})
        assert bar.evals_left() == 1
        # 500 steps at 25 steps/s, and one more evaluation of 30 s
        assert bar.time_left() == (50.0, True)
        assert bar.time_left_text() == "0:00:50 left incl. evals"
        clock.now = 60
        assert bar.time_left() == (40.0, True), "it counts down between estimates"
        assert bar.lines() == [
            "25 steps/s   train success (level 3) 0.60",
            "eval success at 500 steps: dnf 0.93 recursive 0.80",
        ], "the zero-shot score, apart from the training success"
        bar.evaluated(1000, {"dnf": 1.0})
        assert bar.evals_left() == 0 and bar.time_left() == (0.0, True)
    finally:
        bar.close()


def test_without_evaluations_the_time_left_is_the_training_alone():
    clock = Clock()
    bar = _Bar(1000, 200, clock=clock)  # resumed at 200 steps: its speed is from this process
    try:
        clock.now = 4
        bar.update(400, dict(steps_per_s=50, level=1, train_success=0.1))
        assert bar.time_left_text() == "0:00:12 left"
    finally:
        bar.close()
    bar = _Bar(1000, 0, eval_every=600)
    bar.close()
    assert bar.evals_left() == 2  # at 600 and at the end (1000)
    resumed = _Bar(1000, 700, eval_every=600, last_eval=600)
    resumed.close()
    assert resumed.evals_left() == 1, "the one at 600 is done"


def test_the_bar_draws_its_lines_whole_in_80_columns():
    from rich.console import Console

    console = Console(record=True, width=80, force_terminal=True)
    clock = Clock()
    bar = _Bar(1_000_000, 0, eval_every=100_000, clock=clock, console=console)
    try:
        clock.now = 10
        bar.update(200_000, dict(steps_per_s=20_000, level=3, train_success=0.52))
        bar.evaluated(200_000, {"dnf": 0.93, "recursive": 0.8})
        bar.progress.refresh()
    finally:
        bar.close()
    last = console.export_text().split("train ━")[-1]  # the last frame drawn, after its bar
    lines = last.splitlines()
    assert lines[0].endswith(" 200,000/1,000,000 steps 0:00:40 + 8 untimed evals")
    assert lines[1].strip() == "20,000 steps/s   train success (level 3) 0.52"
    assert lines[2].strip() == "eval success at 200,000 steps: dnf 0.93 recursive 0.80"
    assert "…" not in last, last
