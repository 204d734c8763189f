"""The MPC option planner (Algorithm 2) with stub critics whose values are known."""

import numpy as np
import pytest
import torch

from fdo.agents import preset
from fdo.agents.options.dqn.agent import DQNAgent
from fdo.logic import FALSE, TRUE, Literal, parse
from fdo.planner import OptionPlanner, PlannerConfig, default_kappa
from fdo.planner.safety import safe_actions

PROPS = ("a", "b", "c", "d", "e")
OBS = (5, 7, 7)


class StubAgent(DQNAgent):
    """V(s; xi) from a table keyed by the sequence; Q from a fixed function of the goal."""

    def __init__(self, values=None, q_fn=None):
        super().__init__(preset("letter", buffer_size=1000), OBS, 4, PROPS)
        self.values = values or {}
        self.q_fn = q_fn or (lambda goal: np.array([0.1, 0.5, 0.2, 0.3]))

    def sequence_value(self, obs, sequences, target=False):
        out = []
        for row in np.asarray(sequences):
            key = tuple(str(self.space.literal(int(g))) for g in row if g != self.space.pad)
            out.append(self.values.get(key, 0.0))
        return torch.tensor(out, dtype=torch.float32)

    def q_values(self, obs, sequences, target=False):
        return torch.tensor(
            np.stack([self.q_fn(int(row[0])) for row in np.asarray(sequences)]), dtype=torch.float32
        )


def obs(n=1):
    return np.zeros((n, *OBS), dtype=np.uint8)


def test_planner_picks_the_sequence_with_the_highest_value():
    agent = StubAgent(
        values={
            ("a", "b", "d"): 0.2,
            ("a", "b", "e"): 0.9,
            ("a", "c", "d"): 0.5,
            ("a", "c", "e"): 0.1,
        }
    )
    planner = OptionPlanner(agent)
    planner.reset([parse("a ; (b | c) ; (d | e)")])
    planner.act(obs())
    assert [str(x) for x in planner.plans[0]] == ["a", "b", "e"]
    assert planner.history[0][0].value == pytest.approx(0.9)


def test_planner_replans_after_progress_and_finishes():
    agent = StubAgent(values={("b",): 0.1, ("c",): 0.7, ("a", "b"): 0.3, ("a", "c"): 0.2})
    planner = OptionPlanner(agent)
    planner.reset([parse("a ; (b | c)")])
    planner.act(obs())
    assert [str(x) for x in planner.plans[0]] == ["a", "b"]
    planner.observe(np.array([0]))  # an empty step (no bit of the label mask) changes nothing
    assert not planner.needs_plan[0]
    planner.observe(np.array([1 << 0]))  # entered a
    assert planner.needs_plan[0] and str(planner.formulas[0]) == "b | c"
    planner.act(obs())
    assert [str(x) for x in planner.plans[0]] == ["c"]
    planner.observe(np.array([1 << 2]))
    assert planner.formulas[0] == TRUE and planner.done[0]


def test_unsafe_actions_are_masked_with_a_fallback():
    # Q_d(s, .; empty): action 1 steps right onto d. The task asks for e while avoiding d.
    def q_fn(goal):
        if goal == PROPS.index("d"):
            return np.array([0.5, 0.99, 0.6, 0.7])
        return np.array([0.1, 0.9, 0.2, 0.3])  # the option for e would like action 1

    planner = OptionPlanner(StubAgent(values={("e",): 1.0}, q_fn=q_fn))
    planner.reset([parse("!d U e")])
    assert planner.act(obs())[0] == 3  # best allowed action
    planner = OptionPlanner(
        StubAgent(values={("e",): 1.0}, q_fn=q_fn), PlannerConfig(avoid_unsafe=False)
    )
    planner.reset([parse("!d U e")])
    assert planner.act(obs())[0] == 1
    planner.observe(np.array([1 << 3]))  # entering d falsifies the task
    assert planner.formulas[0] == FALSE and planner.done[0]

    allowed, danger = safe_actions(np.array([[0.99, 0.985, 0.995, 0.981]]), 0.98)
    assert not allowed.any() and int(np.argmin(danger)) == 3  # fallback: the least dangerous


def test_kappa_separates_one_step_from_two():
    k = default_kappa(0.99, 0.01, 1.0)
    assert 0.99 - 0.01 * 0 > k > -0.01 + 0.99 * 0.99
    assert k == pytest.approx(0.5 * (0.99 + (-0.01 + 0.99 * 0.99)))


def test_batched_planning_is_per_episode():
    agent = StubAgent(values={("a",): 0.2, ("b",): 0.8})
    planner = OptionPlanner(agent)
    planner.reset([parse("a | b"), parse("a"), TRUE])
    planner.act(obs(3))
    assert [str(x) for x in planner.plans[0]] == ["b"]  # disjunctive literals are split
    assert [str(x) for x in planner.plans[1]] == ["a"]
    assert planner.plans[2] is None and planner.done[2]


def test_redo_branches_are_dropped():
    from fdo.logic import Literal
    from fdo.planner.mpc import undominated

    a, b, c, e = Literal("a"), Literal("b"), Literal("c"), Literal("e")
    assert undominated([(b, a), (e, b, a), (c,)]) == [(b, a), (c,)]
    assert undominated([(b, a), (a,)]) == [(a,)]
    f = progress_formula("(!c U (d | e)) ; (!e U b) ; a", ["d"])
    planner = OptionPlanner(StubAgent(values={("e", "b", "a"): 0.9, ("b", "a"): 0.1}))
    planner.reset([f])
    planner.act(obs())
    assert [str(x) for x in planner.plans[0]] == ["b", "a"], "never re-do a reached subgoal"


def progress_formula(text, steps):
    from fdo.logic import progress

    f = parse(text)
    for s in steps:
        f = progress(f, frozenset([s]))
    return f


def test_setback_symbols_are_avoided():
    from fdo.planner.safety import avoided_symbols

    f = progress_formula("(!c U (a | b)) ; d ; (!e U (a | c))", ["a", "d"])
    assert "e" not in avoided_symbols(f, PROPS, setbacks=False), "the paper's set misses it"
    assert "e" in avoided_symbols(f, PROPS), "entering e would send the task back to d"
    assert avoided_symbols(parse("!d U e"), PROPS) == {"d"}


def test_cycles_are_broken_only_on_a_repeat():
    planner = OptionPlanner(StubAgent(values={("a",): 1.0}), PlannerConfig(seed=0))
    planner.reset([parse("a")])
    o = obs()
    first = planner.act(o)[0]
    assert first == 1  # the greedy action of the stub critic
    seen = {int(planner.act(o)[0]) for _ in range(40)}  # the same observation again and again
    assert len(seen) > 1, "a repeated (observation, task) pair must not repeat the same action"
    planner = OptionPlanner(StubAgent(values={("a",): 1.0}), PlannerConfig(break_loops=False))
    planner.reset([parse("a")])
    assert {int(planner.act(o)[0]) for _ in range(10)} == {1}


def test_the_benchmarks_horizon_planner_cuts_what_the_option_is_conditioned_on():
    """The future-horizon probe lives in benchmarks/diagnostics/bench_planner.py, on the
    planner's ``option_sequence`` hook; the planner itself always conditions on the whole
    future."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "benchmarks" / "diagnostics" / "bench_planner.py"
    spec = importlib.util.spec_from_file_location("bench_planner", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    seen = []

    class Recording(StubAgent):
        def q_values(self, obs, sequences, target=False):
            seen.append(np.asarray(sequences).copy())
            return super().q_values(obs, sequences, target)

    agent = Recording(values={("a", "b", "c"): 0.9})
    plain = PlannerConfig(avoid_unsafe=False)
    for planner, width in (
        (OptionPlanner(agent, plain), 3),
        (bench.HorizonPlanner(agent, plain, future_horizon=1), 2),
        (bench.HorizonPlanner(agent, plain, future_horizon=0), 1),
    ):
        seen.clear()
        planner.reset([parse("a ; b ; c")])
        planner.act(obs())
        assert len(planner.plans[0]) == 3  # V still ranks the whole sequence
        assert seen[-1].shape[1] == width and seen[-1][0, 0] == agent.space.index(Literal("a"))
    with pytest.raises(ValueError, match="future_horizon"):
        bench.HorizonPlanner(agent, future_horizon=-1)


@pytest.mark.parametrize("score, best", [("v", "b"), ("q", "c"), ("mean", "c")])
def test_score_chooses_what_ranks_the_sequences(score, best):
    # V prefers b a little; the first option's own critic prefers c by more.
    q = {1: np.array([0.0, 0.3, 0.0, 0.0]), 2: np.array([0.0, 0.9, 0.0, 0.0])}
    agent = StubAgent(values={("b",): 0.5, ("c",): 0.4}, q_fn=lambda goal: q[goal])
    planner = OptionPlanner(agent, PlannerConfig(score=score))
    planner.reset([parse("b | c")])
    planner.act(obs())
    assert [str(x) for x in planner.plans[0]] == [best]
    with pytest.raises(ValueError, match="score"):
        PlannerConfig(score="max")
