"""GCN-LTL and GRU-LTL in a continuous world (Navigation), trained with PPO: config, a tiny run
through the run driver and its files, the GAE of the task MDP, resume, evaluation, refusals."""

import csv

import numpy as np
import pytest
import torch

from fdo.agents import FormulaPPOAgent, load_agent, load_trainer, preset
from fdo.agents.checkpoint import read_safely, save_trainer
from fdo.agents.formula.ppo import FormulaPPOTrainer
from fdo.agents.formula.ppo_agent import FormulaGaussianPolicy
from fdo.agents.run import make_trainer, train
from fdo.envs import make_batch
from fdo.envs.labels import masks_of_indices
from fdo.evaluate import evaluate
from fdo.evaluate.zero_shot import make_policy, propositions_of, resolve_world
from fdo.logic import FALSE, TRUE, parse
from fdo.planner import PlannerConfig

NAV = "fdo/Nav1-Point-v0"


def tiny(method: str = "gcn-ltl", **kw):
    base = dict(
        method=method,
        total_steps=2048,
        num_envs=4,
        ppo_steps=256,
        ppo_minibatch=128,
        ppo_epochs=2,
        perception_hidden=(64,),
        hidden=(32,),
        gcn_steps=2,
        checkpoint_every=1024,
    )
    base.update(kw)
    return preset("nav1-point", **base)


def run(trainer, steps: int) -> None:
    while trainer.stats.env_steps < steps:
        trainer.step()


@pytest.fixture(autouse=True)
def one_thread():
    torch.set_num_threads(1)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A tiny GCN-LTL run of 2,048 env steps through the run driver."""
    out = tmp_path_factory.mktemp("gcn-ltl")
    torch.set_num_threads(1)
    return train(tiny(), out, progress=False, log_every=512), out


# ---------------------------------------------------------------------- config
def test_the_formula_baselines_are_accepted_on_navigation_and_dqn_switches_are_not():
    gcn, gru = tiny("gcn-ltl"), tiny("gru-ltl")
    assert gcn.on_policy and gcn.is_formula and (gcn.encoder, gcn.progresses_task) == ("gcn", True)
    assert (gru.encoder, gru.progresses_task, gru.use_her, gru.use_value) == (
        "gru",
        False,
        False,
        False,
    )
    for switch in (dict(double_q=True), dict(q_return_bound=True)):
        with pytest.raises(ValueError, match="to the DQN section"):
            tiny(**switch)
    with pytest.raises(ValueError, match="no subgoal rings"):
        tiny(goal_planes=1)
    with pytest.raises(ValueError, match="not a multiple of num_envs"):
        tiny(ppo_steps=250)


# ---------------------------------------------------------------------- training and files
def test_a_tiny_run_finishes_and_its_agent_loads_back_predicting_the_same(trained):
    trainer, out = trained
    assert isinstance(trainer, FormulaPPOTrainer) and trainer.stats.env_steps == 2048
    assert trainer.stats.updates == (2048 // 256) * 2 * 2  # rollouts x epochs x minibatches
    assert read_safely(out / "checkpoint.pt")["learner"] == "FormulaPPOTrainer"
    rows = list(csv.DictReader((out / "progress.csv").open()))
    assert rows and {"approx_kl", "entropy", "policy_loss"} <= set(rows[0])
    torch.load(out / "agent.pt", weights_only=True)  # no pickled objects in it
    loaded = load_agent(out / "agent.pt")
    assert isinstance(loaded, FormulaPPOAgent) and loaded.config.method == "gcn-ltl"
    assert loaded.norm.count > 1  # the normaliser's statistics travel with the weights
    obs = make_batch(NAV, 3).reset(seed=2)
    tasks = [parse(t) for t in ("green ; blue", "!yellow U green", "(blue | green) ; yellow")]
    for a, b in zip(trainer.agent.act(obs, tasks), loaded.act(obs, tasks)):
        np.testing.assert_array_equal(a, b)
    noise = np.random.default_rng(0).standard_normal((3, 2))
    for a, b in zip(trainer.agent.act(obs, tasks, noise), loaded.act(obs, tasks, noise)):
        np.testing.assert_array_equal(a, b)


def test_the_task_mdp_pays_and_ends_as_the_grid_baselines():
    trainer = make_trainer(tiny(seed=3))
    c = trainer.config
    trainer.tasks = trainer.live = [parse("green ; blue"), parse("!yellow U green")] * 2
    green, yellow = trainer.world.propositions.index("green"), 1
    assert trainer.world.propositions[yellow] == "yellow"
    t = np.zeros(4, dtype=np.int64)
    success, terminal = trainer.record_step(masks_of_indices([green, yellow, -1, -1]), t)
    assert trainer.live[0] == parse("blue") and trainer.live[1] == FALSE
    assert list(terminal) == [False, True, False, False] and not success.any()
    np.testing.assert_allclose(trainer.buffer.reward[0], -c.step_cost)
    assert list(trainer.buffer.last[0]) == [False, True, False, False]
    # GCN-LTL sees the progressed task at the next step
    assert trainer.buffer.next_formulas[0][0] == parse("blue")
    trainer.live[2] = parse("green")
    success, _ = trainer.record_step(masks_of_indices([-1, -1, green, -1]), t + 1)
    assert success[2] and trainer.live[2] == TRUE
    np.testing.assert_allclose(trainer.buffer.reward[1, 2], c.reward_final - c.step_cost)


def test_gae_stops_at_a_finished_task_and_bootstraps_at_the_rollout_end():
    trainer = make_trainer(tiny(ppo_steps=8, ppo_minibatch=8))  # 2 steps of 4 worlds
    r = trainer.buffer
    task = parse("green ; blue")
    r.t = 2
    r.value[:] = [[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]]
    r.reward[:] = -0.01
    r.last[:] = False
    r.truncated[:] = False
    r.last[0, 0] = True  # world 0's task is done after step 0
    r.truncated[0, 1] = True  # world 1 hits the step limit after step 0
    r.formulas = [[task] * 4, [task] * 4]
    r.next_formulas = [[task] * 4, [task] * 4]
    boot = trainer.agent.value(r.next_obs.reshape(8, -1), [task] * 8).numpy().reshape(2, 4)
    rows = trainer._rollout_rows()
    gamma, lam = trainer.config.gamma, trainer.config.ppo.gae_lambda
    adv = rows["adv"].numpy().reshape(2, 4)
    np.testing.assert_allclose(adv[0, 0], -0.01 - 1.0, rtol=1e-5)  # no bootstrap after the end
    np.testing.assert_allclose(adv[0, 1], -0.01 + gamma * boot[0, 1] - 2.0, rtol=1e-5)
    last = -0.01 + gamma * boot[1, 2] - 7.0  # the rollout's end bootstraps from V(s'; phi')
    np.testing.assert_allclose(adv[1, 2], last, rtol=1e-5)
    np.testing.assert_allclose(adv[0, 2], -0.01 + gamma * 7.0 - 3.0 + gamma * lam * last, rtol=1e-5)
    ret = rows["adv"].numpy() + r.value.reshape(-1)
    np.testing.assert_allclose(rows["ret"].numpy(), ret, rtol=1e-6)


def test_resume_in_the_middle_of_a_rollout_is_bit_identical(tmp_path):
    straight = make_trainer(tiny(seed=5))
    run(straight, 768)
    first = make_trainer(tiny(seed=5))
    run(first, 384)  # 96 steps of each world into a rollout of 64: mid-rollout
    assert first.buffer.t not in (0, first.buffer.steps)
    save_trainer(first, tmp_path / "ckpt.pt")
    resumed = load_trainer(tmp_path / "ckpt.pt", tiny(seed=5))
    run(resumed, 768)
    assert resumed.stats.updates == straight.stats.updates > 0
    for pa, pb in zip(straight.agent.state_dict().values(), resumed.agent.state_dict().values()):
        assert torch.equal(pa, pb)
    np.testing.assert_array_equal(straight.obs, resumed.obs)
    assert straight.live == resumed.live


def test_gru_ltl_trains_on_the_task_as_given():
    trainer = make_trainer(tiny("gru-ltl", ppo_steps=64, ppo_minibatch=64, ppo_epochs=1))
    task = trainer.tasks[0]
    run(trainer, 128)
    assert trainer.stats.updates == 2
    assert all(f == task for f in trainer.ep_phi[0])  # GRU-LTL never sees the progression


# ---------------------------------------------------------------------- execution
def test_the_agent_is_evaluated_zero_shot(trained):
    agent = load_agent(trained[1] / "agent.pt")
    assert resolve_world(agent) == NAV and propositions_of(agent) == ("green", "yellow", "blue")
    records = evaluate(agent, NAV, "dnf", episodes=2)
    assert len(records) == 2
    assert all(r.outcome in ("success", "falsified", "timeout") for r in records)
    again = evaluate(agent, NAV, "dnf", episodes=2)  # seeded per episode: repeatable
    assert [r.steps for r in again] == [r.steps for r in records]


def test_the_policy_samples_per_episode_and_fails_out_of_bounds(trained):
    agent = trained[0].agent
    obs = make_batch(NAV, 2).reset(seed=1)
    tasks = [parse("green ; blue")] * 2
    policy = make_policy(agent, env_id=NAV)
    assert isinstance(policy, FormulaGaussianPolicy)
    policy.reset(tasks, seeds=[7, 7])
    a = policy.act(obs[[0, 0]])
    np.testing.assert_array_equal(a[0], a[1])  # the same seed, the same draw
    assert np.abs(a).max() <= 1.0
    mean = make_policy(agent, PlannerConfig(stochastic=False), NAV)
    mean.reset(tasks, seeds=[7, 8])
    expected = agent.act(obs, tasks)[0].clip(-1, 1)
    np.testing.assert_allclose(mean.act(obs), expected, rtol=1e-6)
    mean.observe(np.array([1 << agent.propositions.index("green"), 0]))  # label masks
    assert mean.formulas == [parse("blue"), tasks[1]]
    mean.fail(np.array([False, True]))
    assert list(mean.done) == [False, True] and mean.formulas[1] == FALSE
    np.testing.assert_array_equal(mean.act(obs)[1], [0.0, 0.0])  # a finished episode rests


def test_ltl_tasks_and_option_planner_settings_are_refused(trained):
    agent = trained[0].agent
    with pytest.raises(ValueError, match="reads TTL formulas; LTL tasks need an option agent"):
        evaluate(agent, NAV, "ltl:F green", episodes=1)
    with pytest.raises(ValueError, match="avoid_unsafe.*need an option agent"):
        make_policy(agent, PlannerConfig(avoid_unsafe=False), NAV)


def test_a_tanh_formula_actor_hands_the_world_the_tanh_of_its_samples(monkeypatch):
    trainer = FormulaPPOTrainer(tiny(action_squash="tanh"))
    sent = []
    step = trainer.world.step
    monkeypatch.setattr(trainer.world, "step", lambda a: sent.append(a.copy()) or step(a))
    run(trainer, 3 * trainer.config.num_envs)
    np.testing.assert_allclose(np.stack(sent), np.tanh(trainer.buffer.actions[:3]), rtol=1e-6)
    run(trainer, 2 * trainer.config.ppo.ppo_steps)  # two updates on the squashed entropy
    assert np.isfinite(trainer.last_update["entropy"])
