"""Tiny training runs: learning beats random, determinism, save/load round trips, bad input."""

import dataclasses
import json

import numpy as np
import pytest
import torch

from fdo.agents import TRAIN_PRESETS, DQNAgent, TrainConfig, load_agent, load_trainer, preset
from fdo.agents.checkpoint import save_trainer
from fdo.agents.options.dqn.trainer import DQNTrainer
from fdo.agents.options.targets import return_bound


def tiny(**kw) -> TrainConfig:
    base = dict(
        total_steps=4000,
        num_envs=8,
        learning_starts=500,
        buffer_size=5000,
        batch_size=32,
        v_batch_size=16,
        q_update_every=8,
        v_update_every=8,
        target_update_every=200,
        eps_fraction=0.5,
        n_candidates=2,
        gcn_steps=2,
        max_level=2,
    )
    base.update(kw)
    return preset("letter", **base)


def run(trainer: DQNTrainer, steps: int) -> None:
    while trainer.stats.env_steps < steps:
        trainer.step()


def test_config_errors_name_the_field():
    with pytest.raises(ValueError, match="gamma"):
        TrainConfig(gamma=1.5)
    with pytest.raises(ValueError, match="unknown method"):
        TrainConfig(method="nope")
    with pytest.raises(ValueError, match="unknown preset"):
        preset("mars")
    long = preset("letter15")  # A.6's maps: the paper's budget and its task family
    assert long.total_steps == 10_000_000 and long.eval_tasks == ("long:4", "long:6", "long:8")


def test_option_baseline_has_no_value_function():
    cfg = TrainConfig(method="option")
    assert cfg.use_value is False


SMALL = dict(n=7, m=2, k=2)  # a 7x7 torus with two letters: learnable in seconds


def reach_rate(world, policy, goals: np.ndarray, horizon: int) -> float:
    obs = world.observe()
    done = np.zeros(len(goals), dtype=bool)
    for _ in range(horizon):
        obs, labels = world.step(policy(obs))
        done |= ((labels >> goals) & 1).astype(bool)  # label masks
    return float(done.mean())


def test_tiny_training_beats_a_random_policy(monkeypatch):
    from fdo.agents import base as train_module
    from fdo.envs import make_batch

    torch.set_num_threads(1)
    monkeypatch.setattr(
        train_module, "make_world", lambda c, n: make_batch("fdo/Letter-v0", n, **SMALL)
    )
    trainer = DQNTrainer(
        tiny(
            max_level=1,
            gcn_steps=1,
            q_update_every=2,
            v_update_every=2,
            lr=1e-3,
            eps_fraction=0.25,
            target_update_every=100,
            total_steps=4000,
        )
    )
    run(trainer, 4000)
    episodes, horizon = 200, 6  # the farthest cell of a 7x7 torus is 6 moves away
    goals = np.random.default_rng(0).integers(0, 2, size=episodes)
    seq = np.stack([goals, np.full(episodes, trainer.space.pad)], axis=1)

    world = make_batch("fdo/Letter-v0", episodes, **SMALL)
    world.reset(seed=123)
    with torch.no_grad():
        learned = reach_rate(
            world, lambda o: trainer.agent.q_values(o, seq).argmax(1).numpy(), goals, horizon
        )
    world.reset(seed=123)
    rng = np.random.default_rng(1)
    rand = reach_rate(world, lambda o: rng.integers(0, 4, size=len(o)), goals, horizon)
    assert learned > rand + 0.15, (learned, rand)


def test_seeded_runs_are_identical():
    a, b = DQNTrainer(tiny(seed=3)), DQNTrainer(tiny(seed=3))
    run(a, 1500)
    run(b, 1500)
    assert a.stats.updates > 0
    for pa, pb in zip(a.agent.parameters(), b.agent.parameters()):
        assert torch.equal(pa, pb)
    c = DQNTrainer(tiny(seed=4))
    run(c, 1500)
    assert any(
        not torch.equal(pa, pc) for pa, pc in zip(a.agent.parameters(), c.agent.parameters())
    )


def test_resume_gives_the_same_result_as_an_uninterrupted_run(tmp_path):
    straight = DQNTrainer(tiny(seed=5))
    run(straight, 2000)
    first = DQNTrainer(tiny(seed=5))
    run(first, 1000)
    save_trainer(first, tmp_path / "ckpt.pt")
    resumed = load_trainer(tmp_path / "ckpt.pt", tiny(seed=5))
    run(resumed, 2000)
    assert resumed.stats.updates == straight.stats.updates > 0
    for pa, pb in zip(straight.agent.parameters(), resumed.agent.parameters()):
        assert torch.equal(pa, pb)


def test_checkpoint_from_another_config_is_refused(tmp_path):
    t = DQNTrainer(tiny())
    save_trainer(t, tmp_path / "c.pt")
    with pytest.raises(ValueError, match="lr"):
        load_trainer(tmp_path / "c.pt", tiny(lr=1e-2))


def test_a_resume_may_extend_the_budget_but_not_below_the_steps_taken(tmp_path):
    t = DQNTrainer(tiny(seed=6, total_steps=3000))
    run(t, 3000)  # finished: epsilon at eps_final
    eps_done = t.epsilon()
    save_trainer(t, tmp_path / "c.pt")
    longer = load_trainer(tmp_path / "c.pt", tiny(seed=6, total_steps=9000))
    assert longer.config.total_steps == 9000
    assert longer.epsilon() > eps_done  # the schedule is re-timed to the new budget
    run(longer, 3200)
    assert longer.stats.env_steps >= 3200
    with pytest.raises(ValueError, match="already taken"):
        load_trainer(tmp_path / "c.pt", tiny(seed=6, total_steps=1000))


def test_agent_export_predicts_identically_and_keeps_training(tmp_path):
    t = DQNTrainer(tiny())
    run(t, 1000)
    torch.save(t.agent.export(), tmp_path / "agent.pt")
    loaded = load_agent(tmp_path / "agent.pt")
    obs = t.obs
    with torch.no_grad():
        assert torch.equal(t.agent.q_values(obs, t.seq), loaded.q_values(obs, t.seq))
        assert torch.equal(t.agent.sequence_value(obs, t.seq), loaded.sequence_value(obs, t.seq))
    # a resumable checkpoint loads as an agent too, and training goes on from it
    save_trainer(t, tmp_path / "ckpt.pt")
    again = load_trainer(tmp_path / "ckpt.pt")
    before = [p.clone() for p in again.agent.q.parameters()]
    run(again, 1600)
    assert any(not torch.equal(p, q) for p, q in zip(before, again.agent.q.parameters()))
    assert isinstance(load_agent(tmp_path / "ckpt.pt"), DQNAgent)


def test_corrupt_checkpoints_fail_clearly(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint at all")
    with pytest.raises(ValueError, match="not a readable fdo checkpoint"):
        load_agent(bad)
    torch.save({"hello": 1}, tmp_path / "foreign.pt")
    with pytest.raises(ValueError, match="not an fdo"):
        load_agent(tmp_path / "foreign.pt")
    t = DQNTrainer(tiny())
    data = t.agent.export()
    data["state_dict"] = {k: v[..., :1] for k, v in data["state_dict"].items()}
    torch.save(data, tmp_path / "mismatch.pt")
    with pytest.raises(ValueError, match="do not match"):
        load_agent(tmp_path / "mismatch.pt")
    with pytest.raises(FileNotFoundError):
        load_agent(tmp_path / "missing.pt")


@pytest.mark.parametrize(
    "kw", [dict(method="option"), dict(use_value=False), dict(use_her=False), dict(encoder="gru")]
)
def test_baseline_and_ablations_train(kw):
    t = DQNTrainer(tiny(**kw))
    run(t, 1200)
    assert t.stats.updates > 0 and np.isfinite(t.stats.critic_loss)
    if kw.get("use_her") is False:
        assert t.stats.relabelled == 0


def test_targets_are_clipped_to_the_returns_an_option_can_have():
    t = torch.tensor([-5.0, 0.5, 2.0])
    clipped = DQNTrainer(tiny())._clip(t)  # gamma 0.99, step cost 0.01, R_F 1
    assert torch.allclose(clipped, torch.tensor([-1.0, 0.5, 0.99]))
    assert torch.equal(DQNTrainer(tiny(clip_targets=False))._clip(t), t)


def test_q_and_v_can_update_on_their_own():
    trainer = DQNTrainer(tiny(q_update_every=4, v_update_every=12))
    run(trainer, 800)
    assert trainer.stats.updates > 0
    before = [p.clone() for p in trainer.agent.v.parameters()]
    trainer.update(with_q=True, with_v=False)  # Q alone leaves V where it was
    assert all(torch.equal(a, b) for a, b in zip(before, trainer.agent.v.parameters()))
    q_before = [p.clone() for p in trainer.agent.q.parameters()]
    trainer.update(with_q=False, with_v=True)
    assert all(torch.equal(a, b) for a, b in zip(q_before, trainer.agent.q.parameters()))
    assert any(not torch.equal(a, b) for a, b in zip(before, trainer.agent.v.parameters()))


@pytest.mark.parametrize("method", ["fdo", "option"])
def test_return_bound_is_what_the_stored_trajectory_got(method):
    t = DQNTrainer(tiny(method=method, q_return_bound=True))
    run(t, 1200)  # trains with the bound on
    assert t.stats.updates > 0 and np.isfinite(t.stats.critic_loss)
    batch = t.buffer.sample(64, t.rng)
    future = torch.from_numpy(batch["sequences"])[:, 1:]
    c, pad = t.config, t.space.pad
    reached = torch.from_numpy(batch["has_boot"])
    if method != "option":
        reached = reached & (future[:, 0] == pad)
    bound = return_bound(
        reached,
        torch.from_numpy(batch["boot_offset"]),
        torch.from_numpy(batch["mc_sub"]),
        method == "option",
        c.gamma,
        c.reward_final,
        c.step_cost,
    ).numpy()
    floor = -c.step_cost / (1 - c.gamma)
    for i in range(64):
        k = int(batch["boot_offset"][i])
        if not batch["has_boot"][i]:
            assert bound[i] == pytest.approx(floor)
        elif method == "option":  # -c per step, R_F on the step that reaches the subgoal
            ret = sum(-c.step_cost * c.gamma**j for j in range(k)) + c.gamma ** (k - 1)
            assert bound[i] == pytest.approx(ret, abs=1e-5)
        elif future[i, 0] == pad:  # last subgoal: exactly the Monte-Carlo return
            assert bound[i] == pytest.approx(batch["mc_sub"][i], abs=1e-6)
        else:  # would need V^-(s_t'; xi[1:]), an estimate: no bound
            assert bound[i] == pytest.approx(floor)


def test_v_q_floor_raises_v_targets_to_the_greedy_option_value():
    t = DQNTrainer(tiny(v_q_floor=True))
    run(t, 1200)  # trains with the floor on
    assert t.stats.updates > 0 and np.isfinite(t.stats.v_loss)
    m = t.config.v_batch_size
    batch = t.buffer.sample(t.config.dqn.batch_size, t.rng)
    obs = torch.from_numpy(batch["obs"])[:m]
    seq = torch.from_numpy(batch["sequences"])[:m]
    future = seq[:, 1:]
    beta = torch.from_numpy(batch["beta"])
    with torch.no_grad():
        v_sub, v_unreached, _ = t._lagged_values(batch, obs, seq, future, beta[:m], False, True)
        floored = t._v_target(batch, obs, seq, v_sub, v_unreached)
        t.config.dqn.v_q_floor = False
        plain = t._v_target(batch, obs, seq, v_sub, v_unreached)
        greedy = t._clip(t.agent.q_values(obs, seq, target=True).max(1).values)
    assert torch.allclose(floored, torch.maximum(plain, greedy))
    # a critic that values every state at 0.95 lifts every lower target to it
    t.config.dqn.v_q_floor = True
    t.agent.q_target.forward = lambda o, g, f: torch.full((len(o), t.world.n_actions), 0.95)
    with torch.no_grad():
        lifted = t._v_target(batch, obs, seq, v_sub, v_unreached)
    assert torch.allclose(lifted, plain.clamp(min=0.95))
    assert (plain < 0.95).any()


def test_checkpoints_keep_only_the_replay_rows_in_use(tmp_path):
    t = DQNTrainer(tiny(buffer_size=100_000))
    run(t, 800)
    buf = t.buffer
    torch.save(buf.state_dict(), tmp_path / "ring.pt")
    assert (tmp_path / "ring.pt").stat().st_size < buf.frames.nbytes / 10  # a few hundred rows
    save_trainer(t, tmp_path / "c.pt")
    back = load_trainer(tmp_path / "c.pt").buffer
    assert back.frames.shape == buf.frames.shape and back.size == buf.size
    for name in ("frames", "valid", "actions", "sequences", "mc_sub", "boot_offset"):
        np.testing.assert_array_equal(getattr(back, name), getattr(buf, name))
    a, b = np.random.default_rng(0), np.random.default_rng(0)
    sa, sb = buf.sample(16, a), back.sample(16, b)
    assert all(np.array_equal(sa[k], sb[k]) for k in sa)


@pytest.mark.parametrize("double_q", [False, True])
def test_next_option_value_only_where_eq4_needs_it(double_q):
    """max_a' Q^-(s', a'; xi) is computed on the rows whose subgoal is not reached at s' (eq. 4
    weighs it by 1 - beta) and equals the full-batch value there."""
    t = DQNTrainer(tiny(double_q=double_q))
    run(t, 600)
    batch = t.buffer.sample(128, t.rng)
    seq = torch.from_numpy(batch["sequences"])
    goal, future = seq[:, 0], seq[:, 1:]
    got = t._next_option_value(batch, goal, future)
    nxt = torch.from_numpy(batch["next_obs"])
    with torch.no_grad():
        q = t.agent.q_target(nxt, goal, future)
        best = t.agent.q(nxt, goal, future).argmax(1) if double_q else q.argmax(1)
        want = q.gather(1, best[:, None]).squeeze(1)
    open_rows = torch.from_numpy(batch["beta"] == 0)
    assert 0 < int(open_rows.sum()) < 128
    torch.testing.assert_close(got[open_rows], want[open_rows], atol=1e-5, rtol=1e-5)
    assert torch.all(got[~open_rows] == 0)


def test_a_config_holds_the_section_of_its_learner_only():
    from fdo.agents.config import DQNConfig, PPOConfig

    grid, nav = preset("room"), preset("nav1-point", ppo_epochs=10)
    assert isinstance(grid.dqn, DQNConfig) and grid.ppo is None
    assert grid.dqn.q_update_every == 5 and grid.dqn.target_update_every == 1500  # Table 2, Room
    assert isinstance(nav.ppo, PPOConfig) and nav.dqn is None and nav.ppo.ppo_epochs == 10
    with pytest.raises(ValueError, match="eps_init belongs to the DQN section"):
        preset("nav1-point", eps_init=0.5)
    with pytest.raises(ValueError, match="ppo_steps belongs to the PPO section"):
        preset("letter", ppo_steps=512)
    for config in (grid, nav):  # to plain data and back, nested
        assert TrainConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config


def test_an_older_flat_config_file_still_loads():
    """Configs written before the sections: one flat dict holding both learners' settings,
    the other learner's at their defaults (dropped); a changed one is refused."""
    from fdo.agents.config import DQN_FIELDS, PPO_FIELDS, DQNConfig, PPOConfig

    nav = preset("nav1-point")
    flat = {**nav.flat(), **dataclasses.asdict(DQNConfig())}
    assert set(DQN_FIELDS) | set(PPO_FIELDS) <= set(flat)
    assert TrainConfig.from_dict(flat) == nav
    grid = preset("letter")
    flat = {**grid.flat(), **dataclasses.asdict(PPOConfig())}
    assert TrainConfig.from_dict(flat) == grid
    with pytest.raises(ValueError, match="ppo_epochs belongs"):
        TrainConfig.from_dict({**flat, "ppo_epochs": 10})


@pytest.mark.parametrize("name", sorted(TRAIN_PRESETS))
def test_every_training_preset_builds_its_learner(name):
    """Each preset is a valid config for every method, and its row of `fdo.agents.LEARNERS`
    builds a trainer of its agent, reading its section."""
    from fdo.agents import learner_for

    small = dict(num_envs=2, ppo_steps=64, ppo_minibatch=64) if preset(name).on_policy else {}
    for method in ("fdo", "option", "gcn-ltl"):
        config = preset(name, method=method, **small)
        row = learner_for(config)
        assert getattr(config, row.section) is not None
        assert row.actions == ("box" if config.on_policy else "discrete")
        assert isinstance(row.trainer(config).agent, row.agent)
