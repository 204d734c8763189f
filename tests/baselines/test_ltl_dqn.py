"""GCN-LTL and GRU-LTL (A.4): config, the task MDP, training, evaluation, checkpoints, CLI."""

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from fdo.agents import FormulaAgent, TrainConfig, load_agent, load_trainer, preset
from fdo.agents.checkpoint import save_trainer
from fdo.agents.formula.dqn import FormulaTrainer
from fdo.cli.main import app
from fdo.evaluate import evaluate, summarize
from fdo.evaluate.zero_shot import draw_episode, episode_seed, run_episodes, task_sampler
from fdo.logic import FALSE, TRUE, depth


def tiny(method: str, **kw) -> TrainConfig:
    base = dict(
        method=method,
        total_steps=800,
        num_envs=8,
        learning_starts=200,
        buffer_size=4000,
        batch_size=32,
        v_batch_size=16,
        q_update_every=8,
        target_update_every=200,
        gcn_steps=2,
    )
    base.update(kw)
    return preset("letter", **base)


def run(trainer, steps: int) -> None:
    while trainer.stats.env_steps < steps:
        trainer.step()


@pytest.fixture(autouse=True)
def one_thread():
    torch.set_num_threads(1)


def test_config_makes_the_baselines_flags_say_what_they_do():
    gcn, gru = TrainConfig(method="gcn-ltl"), TrainConfig(method="gru-ltl")
    assert (gcn.use_her, gcn.use_value, gcn.encoder) == (False, False, "gcn")
    assert (gru.use_her, gru.use_value, gru.encoder) == (False, False, "gru")
    # a flag set against the method is refused, not silently overridden
    for bad in (
        dict(method="gru-ltl", encoder="gcn"),
        dict(method="gcn-ltl", encoder="gru"),
        dict(method="gcn-ltl", use_her=True),
        dict(method="option", use_value=True),
    ):
        with pytest.raises(ValueError, match="A.4"):
            TrainConfig(**bad)
    assert TrainConfig.from_dict(gru.to_dict()) == gru  # its saved config loads back
    with pytest.raises(ValueError, match="gcn-ltl"):
        TrainConfig(method="ltl")


@pytest.mark.parametrize("method", ["gcn-ltl", "gru-ltl"])
def test_each_baseline_trains_and_evaluates(method):
    trainer = FormulaTrainer(tiny(method))
    before = [p.clone() for p in trainer.agent.q.parameters()]
    run(trainer, 800)
    assert trainer.stats.updates > 0 and np.isfinite(trainer.stats.critic_loss)
    assert trainer.stats.episodes > 0
    assert any(not torch.equal(a, b) for a, b in zip(before, trainer.agent.q.parameters()))
    records = evaluate(trainer.agent, "fdo/Letter-v0", "recursive", episodes=4, seed=3)
    assert len(records) == 4
    for r in records:
        assert r.optimal_steps >= 1 and 1 <= r.steps <= 75
        assert r.steps >= r.optimal_steps or not r.success
        # each episode ends one way: the task reached, falsified, or out of time at the limit
        if r.success:
            assert r.outcome == "success"
        else:
            assert r.outcome in ("falsified", "timeout")
            assert r.outcome == "falsified" or r.steps == 75
        assert r.episode_return == pytest.approx(-0.01 * r.steps + r.success)
    assert summarize(records).success[0] == pytest.approx(np.mean([r.success for r in records]))


@pytest.mark.parametrize("method", ["gcn-ltl", "gru-ltl"])
def test_q_sees_the_progressed_task_only_in_gcn_ltl(method):
    trainer = FormulaTrainer(tiny(method, learning_starts=10_000))
    progressed = 0
    for _ in range(30):
        trainer.step()
        for b in range(trainer.config.num_envs):
            seen = trainer.ep_phi[b][-1]
            progressed += trainer.live[b] != trainer.tasks[b]
            assert seen == (trainer.live[b] if method == "gcn-ltl" else trainer.tasks[b])
    assert progressed > 0, "tasks do progress during training episodes"


def test_rewards_and_episode_ends_follow_the_task_mdp():
    trainer = FormulaTrainer(tiny("gcn-ltl", learning_starts=10_000))
    run(trainer, 1600)
    buf, c = trainer.buffer, trainer.config
    rows = np.flatnonzero(buf.valid[: buf.size])
    assert len(rows) > 0
    for i in rows:
        now, nxt = buf.formulas[i], buf.formulas[(i + 1) % buf.capacity]
        reached = nxt == TRUE
        assert buf.rewards[i] == pytest.approx(-c.step_cost + c.reward_final * reached)
        assert buf.terminal[i] == (nxt in (TRUE, FALSE)), "a time-out is no terminal"
        assert now not in (TRUE, FALSE), "an episode ends as soon as its task is decided"
    assert buf.terminal[rows].any(), "some tiny-run episode ends on true or false"


def test_training_tasks_are_not_the_evaluation_tasks():
    """The training-task stream and the evaluation episodes' draws are independent even when the
    training seed equals the evaluation seed: over thousands of draws they share no more tasks
    than two unrelated streams do by chance (short formulas recur), far from the hundreds a
    shared or shifted stream would give."""
    trainer = FormulaTrainer(tiny("gcn-ltl", seed=12345, learning_starts=10_000))
    other = FormulaTrainer(tiny("gcn-ltl", seed=777, learning_starts=10_000))
    train_tasks = [str(trainer.draw_task()) for _ in range(2000)]
    control = {str(other.draw_task()) for _ in range(2000)}
    eval_tasks = []
    for family in trainer.config.eval_tasks:  # the families training draws from
        sample = task_sampler(family, trainer.world.propositions)
        eval_tasks += [
            str(draw_episode("fdo/Letter-v0", episode_seed(12345, i), sample)[1])
            for i in range(300)
        ]
    assert len(set(train_tasks)) > 1950 and len(set(eval_tasks)) > 580, "the draws vary"
    shared = set(train_tasks) & set(eval_tasks)
    by_chance = control & set(eval_tasks)
    assert len(shared) <= 2 * len(by_chance) + 6, (shared, by_chance)


def test_training_tasks_come_from_the_evaluation_families():
    """Fig9's baselines train on A.6's long:D tasks, not on DNF / Recursive (A.4: the strongest
    fair setting is the evaluation samplers)."""
    trainer = FormulaTrainer(tiny("gcn-ltl", eval_tasks=("long:3", "long:5")))
    depths = {depth(trainer.draw_task()) for _ in range(40)}
    assert depths == {3, 5}
    default = FormulaTrainer(tiny("gcn-ltl"))
    assert {depth(default.draw_task()) for _ in range(40)} != depths


def test_export_load_and_resume(tmp_path):
    straight = FormulaTrainer(tiny("gcn-ltl", seed=2))
    run(straight, 600)
    first = FormulaTrainer(tiny("gcn-ltl", seed=2))
    run(first, 300)
    save_trainer(first, tmp_path / "checkpoint.pt")
    resumed = load_trainer(tmp_path / "checkpoint.pt", tiny("gcn-ltl", seed=2))
    run(resumed, 600)
    assert resumed.stats.updates == straight.stats.updates > 0
    for a, b in zip(straight.agent.parameters(), resumed.agent.parameters()):
        assert torch.equal(a, b)
    torch.save(straight.agent.export(), tmp_path / "agent.pt")
    loaded = load_agent(tmp_path / "agent.pt")
    assert isinstance(loaded, FormulaAgent) and loaded.config.method == "gcn-ltl"
    phi = [trainer_phi[-1] for trainer_phi in straight.ep_phi]
    with torch.no_grad():
        assert torch.equal(
            straight.agent.q_values(straight.obs, phi), loaded.q_values(straight.obs, phi)
        )
    assert isinstance(load_agent(tmp_path / "checkpoint.pt"), FormulaAgent)


def test_train_and_eval_commands_run_a_baseline(tmp_path):
    runner = CliRunner()
    out = tmp_path / "run"
    args = ["train", "--env", "letter", "--method", "gru-ltl", "--out", str(out), "--quiet"]
    args += ["--total-steps", "400", "--num-envs", "8", "--learning-starts", "200"]
    args += ["--buffer-size", "3000", "--batch-size", "32", "--v-batch-size", "16"]
    args += ["--eval-every", "400", "--eval-episodes", "2", "--gcn-steps", "1"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert "training gru-ltl" in res.output
    assert len((out / "evals.csv").read_text().splitlines()) == 1 + 2
    res = runner.invoke(
        app, ["eval", "--checkpoint", str(out / "agent.pt"), "--episodes", "3", "--seed", "4"]
    )
    assert res.exit_code == 0, res.output
    assert "gru-ltl on fdo/Letter-v0" in res.output and "optimality" in res.output
    res = runner.invoke(
        app, ["solve", "--checkpoint", str(out / "agent.pt"), "--task", "a ; b", "--seed", "3"]
    )
    assert res.exit_code == 0, res.output
    # the verdict of this very episode, run here through the library
    agent = load_agent(out / "agent.pt")
    layout, formula, optimum = draw_episode(
        "fdo/Letter-v0", 3, task_sampler("a ; b", agent.propositions)
    )
    steps, success, _ = run_episodes(agent, "fdo/Letter-v0", [layout], [formula], seeds=[3])
    verdict = "solved" if success[0] else "FAILED"
    assert f"{verdict} in {steps[0]} steps (optimum {optimum})" in res.output
