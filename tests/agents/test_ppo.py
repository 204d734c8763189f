"""The PPO learner of options (continuous worlds): learning beats random, GAE cut at option
boundaries, HER's relabelled rows, save/load and resume, determinism, bad configs.

Most tests run on `PointMass`, a point in a square among one round zone per colour written in
NumPy with the world protocol: it learns in seconds, where the MuJoCo Navigation world would
take minutes; one test runs the real Nav1-Point world through the run driver's dispatch.
"""

import csv
import json

import gymnasium as gym
import numpy as np
import pytest
import torch

from fdo.agents import PPOAgent, TrainConfig, load_agent, load_trainer, preset
from fdo.agents import base as base_module
from fdo.agents.checkpoint import read_safely, save_trainer
from fdo.agents.on_policy.gae import bootstrap_values, hindsight_weight, option_gae
from fdo.agents.on_policy.ppo import clipped_surrogate
from fdo.agents.options.ppo.trainer import PPOTrainer
from fdo.agents.run import make_trainer, train
from fdo.envs.labels import masks_of_indices


class PointMass:
    """One point in [-1, 1]^2 per env, one zone of radius 0.3 per colour; the observation is
    the position and each zone's offset from it, an action moves by 0.15 * clip(a, -1, 1)."""

    propositions = ("a", "b")
    binary_observations = False

    def __init__(self, num_envs: int, max_episode_steps: int = 30):
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.observation_shape = (6,)
        self.rng = np.random.default_rng()
        self.pos = np.zeros((num_envs, 2))
        self.zones = np.zeros((num_envs, 2, 2))

    @property
    def observation_space(self):
        return gym.spaces.Box(-3.0, 3.0, (6,), np.float32)

    @property
    def action_space(self):
        return gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    def _place(self, b: int) -> None:
        while True:
            zones = self.rng.uniform(-0.7, 0.7, (2, 2))
            pos = self.rng.uniform(-1, 1, 2)
            apart = np.linalg.norm(zones[0] - zones[1]) > 0.7
            if apart and (np.linalg.norm(zones - pos, axis=1) > 0.35).all():
                self.zones[b], self.pos[b] = zones, pos
                return

    def reset(self, seed=None):
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        return self.reset_where(np.ones(self.num_envs, bool))

    def reset_where(self, mask):
        for b in np.flatnonzero(mask):
            self._place(int(b))
        return self.observe()

    def step(self, actions):
        self.pos = np.clip(self.pos + 0.15 * np.clip(actions, -1, 1), -1, 1)
        return self.observe(), self.labels()

    def observe(self):
        offsets = (self.zones - self.pos[:, None]).reshape(self.num_envs, 4)
        return np.concatenate([self.pos, offsets], 1).astype(np.float32)

    def subgoal_channels(self):
        return 2, 2, 2  # each zone's offset, in colour order

    def labels(self):
        inside = np.linalg.norm(self.zones - self.pos[:, None], axis=2) <= 0.3
        return masks_of_indices(np.where(inside.any(1), inside.argmax(1), -1))  # label masks

    def state_dict(self):
        return {
            "rng": self.rng.bit_generator.state,
            "pos": self.pos.tolist(),
            "zones": self.zones.tolist(),
        }

    def load_state_dict(self, state):
        self.rng.bit_generator.state = state["rng"]
        self.pos = np.array(state["pos"])
        self.zones = np.array(state["zones"])

    def render_rgb(self, b=0):
        return np.zeros((8, 8, 3), np.uint8)


def tiny(**kw) -> TrainConfig:
    base = dict(
        total_steps=20_000,
        num_envs=16,
        ppo_steps=256,
        ppo_minibatch=64,
        ppo_epochs=4,
        v_batch_size=32,
        perception_hidden=(64,),
        hidden=(32,),
        gcn_steps=1,
        max_level=1,
        n_candidates=2,
        p_negated=0.0,
        gamma=0.97,
        lr=1e-3,
        reward_final=1.0,
        grad_clip=1.0,
        checkpoint_every=10_000,
    )
    base.update(kw)
    return preset("nav1-point", **base)


@pytest.fixture(autouse=True)
def point_mass(monkeypatch):
    torch.set_num_threads(1)
    monkeypatch.setattr(base_module, "make_world", lambda c, n: PointMass(n))


def run(trainer, steps: int) -> None:
    while trainer.stats.env_steps < steps:
        trainer.step()


def reach_rate(trainer, policy, episodes: int = 300, horizon: int = 30) -> float:
    """Share of one-subgoal tasks (a random colour) whose zone ``policy`` enters in time and
    before the other colour's: a goal-blind tour of both zones counts half of its episodes."""
    world = PointMass(episodes)
    obs = world.reset(seed=123)
    goals = np.random.default_rng(0).integers(0, 2, episodes)
    seq = np.stack([goals, np.full(episodes, trainer.space.pad)], 1)
    first = np.full(episodes, -1)
    for _ in range(horizon):
        obs, labels = world.step(policy(obs, seq))
        index = np.where(labels > 0, np.log2(np.maximum(labels, 1)).astype(np.int64), -1)
        first = np.where((first < 0) & (index >= 0), index, first)
    return float((first == goals).mean())


def test_a_tiny_run_reaches_the_colour_it_is_told_first():
    trainer = PPOTrainer(tiny())
    run(trainer, 20_000)
    rng = np.random.default_rng(1)

    def learned(obs, seq):
        return trainer.agent.act(obs, seq)[0]  # the Gaussian's mean

    random = reach_rate(trainer, lambda obs, seq: rng.uniform(-1, 1, (len(obs), 2)))
    mean = reach_rate(trainer, learned)
    assert mean > random + 0.3, (mean, random)
    assert mean >= 0.8, mean  # it heads for the colour it is told, not the nearest zone
    assert trainer.stats.relabelled > 0  # HER relabelled failed episodes


# ---------------------------------------------------------------------- GAE at option ends
def test_gae_cuts_the_trace_and_bootstraps_at_an_option_boundary():
    gamma, lam = 0.9, 0.5
    values = np.array([[1.0], [2.0], [3.0], [4.0]])
    rewards = np.array([[-0.1], [-0.1], [-0.1], [9.9]])
    cont = np.array([[True], [False], [True], [False]])  # xi[0] reached at s_2, xi[1] at s_4
    boot = np.array([[0.0], [5.0], [0.0], [0.0]])  # V(s_2; xi[1:]) = 5; 0 after the last one
    nxt = bootstrap_values(values, cont, boot)
    assert nxt[:, 0].tolist() == [2.0, 5.0, 4.0, 0.0]
    adv, ret = option_gae(rewards, values, nxt, cont, gamma, lam)
    # delta = [0.7, 2.4, 0.5, 5.9]; A3 = 5.9, A2 = 0.5 + 0.45 * 5.9, A1 = 2.4 (cut),
    # A0 = 0.7 + 0.45 * 2.4
    np.testing.assert_allclose(adv[:, 0], [1.78, 2.4, 3.155, 5.9], rtol=1e-6)
    np.testing.assert_allclose(ret, adv + values, rtol=1e-6)


def test_the_trainer_bootstraps_from_the_continuation_the_limit_and_the_rollout_end(
    monkeypatch,
):
    trainer = PPOTrainer(tiny(num_envs=2, ppo_steps=8, ppo_minibatch=8, gamma=0.9, gae_lambda=0.5))
    r = trainer.buffer
    assert r.steps == 4
    r.t = 4
    r.value[:] = [[1, 1], [2, 1], [3, 1], [4, 1]]
    r.reward[:] = -0.1
    r.reward[3, 0] = 9.9
    r.beta[:] = False
    r.beta[[1, 3], 0] = True  # env 0: a subgoal at s_2, the last one at s_4
    r.last[3, 0] = True
    r.truncated[1, 1] = True  # env 1: its step limit at s_2, then the rollout ends at s_4
    r.seq[:] = [0, 1]  # xi = a ; b
    continuation = []

    def fake_continuation(x, rest):
        continuation.append(rest.copy())
        return torch.full((len(rest),), 5.0)

    monkeypatch.setattr(trainer, "_continuation", fake_continuation)
    monkeypatch.setattr(
        trainer.agent, "option_value", lambda obs, seq: torch.full((len(obs),), 2.0)
    )
    rows = trainer._rollout_rows()
    adv = rows["adv"].reshape(4, 2)
    np.testing.assert_allclose(adv[:, 0], [1.78, 2.4, 3.155, 5.9], rtol=1e-5)
    # env 1: delta = [-0.2, 0.7, -0.2, 0.7], cut at the limit and at the rollout's end
    np.testing.assert_allclose(adv[:, 1], [0.115, 0.7, 0.115, 0.7], rtol=1e-5, atol=1e-6)
    # the continuation was asked for xi[1:] of the one row whose (non-last) subgoal was reached
    assert len(continuation) == 1 and continuation[0].tolist() == [[1, trainer.space.pad]]


class StepValue(torch.nn.Module):
    """V(s_t; xi) = t + 1 (the step is the observation's first entry), 10 more under xi = b."""

    def forward(self, x, seq):
        return x[:, 0] + 1 + 10.0 * (seq[:, 0] == 1)


def test_v_lambda_targets_run_across_option_boundaries_and_stop_at_episode_ends(monkeypatch):
    trainer = PPOTrainer(
        tiny(
            num_envs=2,
            ppo_steps=8,
            ppo_minibatch=8,
            gamma=0.9,
            gae_lambda=0.5,
            v_target="lambda",
            clip_targets=False,
        )
    )
    r, pad = trainer.buffer, trainer.space.pad
    r.t = 4
    r.reward[:] = -0.1
    r.reward[3, 0] = 9.9
    r.beta[:] = False
    r.beta[[1, 3], 0] = True  # env 0: a at s_2 (the option switches), b, the last, at s_4
    r.last[3, 0] = True
    r.truncated[1, 1] = True  # env 1: its step limit at s_2, then the rollout ends at s_4
    r.seq[:] = [0, 1]
    r.seq[2:, 0] = [1, pad]  # env 0 follows b after s_2
    r.obs[:, :, 0] = np.arange(4)[:, None]  # V reads the step from the observation
    r.next_obs[:, :, 0] = np.arange(1, 5)[:, None]
    monkeypatch.setattr(trainer.agent, "features", lambda obs: torch.from_numpy(obs))
    monkeypatch.setattr(trainer.agent, "v", StepValue())
    rows = trainer._value_lambda_rows()
    target = rows["target"].reshape(4, 2).numpy()
    # env 0: V = [1, 2, 13, 14]; delta = [-0.1 + 1.8 - 1, -0.1 + 11.7 - 2, -0.1 + 12.6 - 13,
    # 9.9 - 14] (the trace crosses the switch at s_2 and ends with the episode at s_4)
    delta = np.array([0.7, 9.6, -0.5, -4.1])
    adv = np.zeros(4)
    for t in range(3, -1, -1):
        adv[t] = delta[t] + (0.45 * adv[t + 1] if t < 3 else 0.0)
    np.testing.assert_allclose(target[:, 0], adv + [1, 2, 13, 14], rtol=1e-5)
    # env 1: V = [1, 2, 3, 4], cut at its limit (s_2, V(s_2; xi) = 3) and at the rollout's end
    delta = np.array([-0.1 + 1.8 - 1, -0.1 + 2.7 - 2, -0.1 + 3.6 - 3, -0.1 + 4.5 - 4])
    want = [delta[0] + 0.45 * delta[1] + 1, delta[1] + 2, delta[2] + 0.45 * delta[3] + 3,
            delta[3] + 4]  # fmt: skip
    np.testing.assert_allclose(target[:, 1], want, rtol=1e-5)


@pytest.mark.parametrize("target", ["eq2", "lambda"])
def test_v_learns_from_its_target_rows(target):
    trainer = PPOTrainer(tiny(v_target=target, max_level=2))
    before = [p.clone() for p in trainer.agent.v.parameters()]
    name = "_value_rows" if target == "eq2" else "_value_lambda_rows"
    rows, real = [], getattr(trainer, name)
    setattr(trainer, name, lambda: rows.append(real()) or rows[-1])
    run(trainer, 512)
    assert len(rows) == 2  # one call per rollout of 256 rows
    if target == "lambda":  # one target per rollout row
        assert all(len(r["target"]) == 256 for r in rows)
    else:  # eq. 2's rows come from the episodes finished since the last update
        assert any(r is not None and len(r["target"]) > 0 for r in rows)
    assert np.isfinite(trainer.stats.v_loss)
    after = list(trainer.agent.v.parameters())
    assert any(not torch.equal(x, y) for x, y in zip(before, after))


@pytest.mark.parametrize("method", ["fdo", "no-value", "option"])
def test_what_each_method_pays_after_a_reached_subgoal(method):
    kw = dict(use_value=False) if method == "no-value" else {}
    trainer = PPOTrainer(tiny(method="option" if method == "option" else "fdo", **kw))
    obs = PointMass(4).reset(seed=0)
    rest = np.array([[1, 4], [0, 4], [4, 4], [1, 4]])  # pad = 4; row 2: nothing follows
    x = trainer.agent.features(obs)
    got = trainer._continuation(x, rest)
    if method == "fdo":  # eq. 4: V(s'; xi[1:])
        want = trainer.agent.v(x, torch.from_numpy(rest))
    elif method == "no-value":  # the next option's own critic
        want = trainer.agent.critic(x, torch.tensor([1, 0, 0, 1]), torch.from_numpy(rest[:, 1:]))
        want[2] = 0.0
    else:  # the myopic option ends at its own subgoal
        want = torch.zeros(4)
    torch.testing.assert_close(got, want.detach())
    assert got[2] == 0.0


# ---------------------------------------------------------------------- HER
def test_a_failed_episode_is_relabelled_with_what_it_reached():
    trainer = PPOTrainer(tiny(num_envs=2, ppo_steps=8, ppo_minibatch=8, her_is_clip=1.0))
    c = trainer.config
    n, pad = 6, trainer.space.pad
    labels = masks_of_indices([-1, -1, 0, 0, -1, -1])  # zone a entered by the 3rd action
    trainer.ep_labels[0, :n] = labels
    trainer.ep_seq[0] = [1, pad]  # the task was b: failed
    trainer.ep_obs[0, : n + 1] = np.arange(7)[:, None]
    trainer.ep_actions[0, :n] = 0.3
    trainer.ep_logp[0, :n] = [-1.0, -2.0, -3.0, -4.0, -5.0, -6.0]
    trainer.buffer.episodes = []
    trainer.store_episode(0, n, success=False, terminal=False)
    (ep,) = trainer.buffer.episodes
    assert ep["her"] and trainer.stats.relabelled == 1
    # xi' = [a], first reached at s_3: the episode is cut there and pays R_F on that step
    assert ep["sequences"][:, 0].tolist() == [0, 0, 0]
    np.testing.assert_allclose(ep["rewards"], [-c.step_cost] * 2 + [c.reward_final - c.step_cost])
    assert ep["beta"].tolist() == [0, 0, 1] and len(ep["obs"]) == 4
    rows = trainer._hindsight_rows()
    x = trainer.agent.features(ep["obs"][:3])
    logp, value = trainer.agent.evaluate(x, ep["sequences"], torch.from_numpy(ep["actions"]))
    # PPO's 'old' log-probabilities are recomputed under xi'; each row weighs
    # min(1, pi_old(a | s; xi') / mu(a | s; xi))
    np.testing.assert_allclose(rows["logp"], logp.detach().numpy(), rtol=1e-6)
    want = np.minimum(1.0, np.exp(logp.detach().numpy() - [-1.0, -2.0, -3.0]))
    np.testing.assert_allclose(rows["weight"], want, rtol=1e-5)
    # the relabelled episode ends at its last subgoal: its last advantage is R_F - c - V_g
    v = value.detach().numpy()
    assert rows["adv"][-1] == pytest.approx(c.reward_final - c.step_cost - v[-1], rel=1e-5)


def test_hindsight_weights_are_truncated():
    w = hindsight_weight(np.array([0.0, -1.0, 3.0]), np.array([0.0, 0.0, 0.0]), 1.0)
    np.testing.assert_allclose(w, [1.0, np.exp(-1.0), 1.0], rtol=1e-6)


# ---------------------------------------------------------------------- files and resume
def test_the_agent_file_is_weights_only_and_predicts_the_same(tmp_path):
    trainer = PPOTrainer(tiny())
    run(trainer, 1024)
    torch.save(trainer.agent.export(), tmp_path / "agent.pt")
    torch.load(tmp_path / "agent.pt", weights_only=True)  # no pickled objects in it
    loaded = load_agent(tmp_path / "agent.pt")
    assert isinstance(loaded, PPOAgent)
    obs = PointMass(5).reset(seed=2)
    seq = np.array([[0, 2], [1, 2], [0, 2], [1, 2], [0, 2]])
    for a, b in zip(trainer.agent.act(obs, seq), loaded.act(obs, seq)):
        np.testing.assert_array_equal(a, b)
    torch.testing.assert_close(
        trainer.agent.sequence_value(obs, seq), loaded.sequence_value(obs, seq), rtol=0, atol=0
    )


def test_resume_in_the_middle_of_a_rollout_is_bit_identical(tmp_path):
    straight = PPOTrainer(tiny(seed=5))
    run(straight, 2400)
    first = PPOTrainer(tiny(seed=5))
    run(first, 1200)  # 75 steps of each env into a rollout of 16: mid-rollout, episodes open
    assert first.buffer.t not in (0, first.buffer.steps)
    save_trainer(first, tmp_path / "ckpt.pt")
    resumed = load_trainer(tmp_path / "ckpt.pt", tiny(seed=5))
    run(resumed, 2400)
    assert resumed.stats.updates == straight.stats.updates > 0
    assert resumed.stats.episodes == straight.stats.episodes
    for pa, pb in zip(straight.agent.state_dict().values(), resumed.agent.state_dict().values()):
        assert torch.equal(pa, pb)
    np.testing.assert_array_equal(straight.obs, resumed.obs)


def test_seeded_runs_are_identical():
    a, b, c = PPOTrainer(tiny(seed=3)), PPOTrainer(tiny(seed=3)), PPOTrainer(tiny(seed=4))
    for t in (a, b, c):
        run(t, 1024)
    assert a.stats.updates > 0
    assert all(torch.equal(x, y) for x, y in zip(a.agent.parameters(), b.agent.parameters()))
    assert any(not torch.equal(x, y) for x, y in zip(a.agent.parameters(), c.agent.parameters()))


def test_the_run_driver_trains_ppo_with_its_files(tmp_path):
    config = tiny(total_steps=2048, checkpoint_every=1024)
    trainer = train(config, tmp_path / "run", progress=False, log_every=512)
    assert isinstance(trainer, PPOTrainer)
    out = tmp_path / "run"
    assert json.loads((out / "config.json").read_text())["ppo"]["ppo_steps"] == 256
    rows = list(csv.DictReader((out / "progress.csv").open()))
    assert rows and {"steps_per_s", "train_success", "approx_kl", "entropy"} <= set(rows[0])
    assert isinstance(load_agent(out / "agent.pt"), PPOAgent)
    assert read_safely(out / "checkpoint.pt")["learner"] == "PPOTrainer"
    more = train(
        config.__class__(**{**config.to_dict(), "total_steps": 3072}),
        out,
        resume=True,
        progress=False,
    )
    assert more.stats.env_steps == 3072


def test_make_trainer_picks_ppo_for_the_navigation_world(monkeypatch):
    monkeypatch.undo()  # the real MuJoCo world
    config = tiny(num_envs=4, ppo_steps=16, ppo_minibatch=16)
    trainer = make_trainer(config)
    assert isinstance(trainer, PPOTrainer) and trainer.world.observation_shape == (60,)
    run(trainer, 40)
    assert trainer.stats.updates > 0


# ---------------------------------------------------------------------- bad configs
@pytest.mark.parametrize(
    "field, value, message",
    [
        ("ppo_steps", 250, "not a multiple of num_envs"),
        ("clip_eps", 1.5, "clip_eps"),
        ("gae_lambda", -0.1, "gae_lambda"),
        ("ent_coef", "0.01", "ent_coef"),
        ("vf_coef", 0.0, "vf_coef"),
        ("ppo_epochs", 0, "ppo_epochs"),
        ("ppo_minibatch", 512, "ppo_steps"),
        ("her_is_clip", float("nan"), "her_is_clip"),
        ("perception_hidden", (), "perception_hidden"),
        ("obs_norm", 1, "obs_norm"),
        ("max_std", 0.0, "max_std"),
        ("actor_mean", "relu", "actor_mean"),
        ("entropy_std_cap", 0.0, "entropy_std_cap"),
        ("v_target", "mc", "v_target"),
        ("goal_planes", 7, "goal_planes"),
    ],
)
def test_bad_ppo_configs_are_refused(field, value, message):
    with pytest.raises(ValueError, match=message):
        tiny(**{field: value})


def test_the_nav_presets_hold_table_1():
    c = preset("nav2-car")
    assert (c.ppo.ppo_steps, c.ppo.ppo_minibatch, c.gamma, c.total_steps) == (
        2048,
        256,
        0.995,
        15e6,
    )
    assert (c.lr, c.ppo.gae_lambda, c.ppo.ent_coef, c.ppo.vf_coef, c.grad_clip, c.ppo.clip_eps) == (
        3e-4,
        0.95,
        0.01,
        0.5,
        0.5,
        0.2,
    )
    assert (c.reward_final, c.her_ratio, c.ppo.perception_hidden) == (10.0, 1.0, (256, 256))
    assert c.on_policy and not TrainConfig(env="letter").on_policy
    # V's TD(lambda) target where it was measured, the paper's eq. 2 elsewhere
    assert preset("nav1-point").ppo.v_target == "lambda"
    assert preset("nav2-point").ppo.v_target == preset("pointltl2").ppo.v_target == "eq2"


def test_a_bounded_actor_keeps_its_std_below_the_bound():
    trainer = PPOTrainer(tiny(max_std=1.0))
    with torch.no_grad():
        trainer.agent.actor.std.bias.fill_(50.0)
        obs = PointMass(8).reset(seed=0) * 100
        _, std = trainer.agent.distribution(trainer.agent.features(obs), np.zeros((8, 2), int))
    assert (std <= 1.0).all() and (std > 0.99).all()
    unbounded = PPOTrainer(tiny())  # softplus: 1 at the start
    _, std = unbounded.agent.distribution(unbounded.agent.features(obs), np.zeros((8, 2), int))
    torch.testing.assert_close(std, torch.ones_like(std), atol=0.02, rtol=0)


def test_a_tanh_mean_stays_in_the_action_box_and_the_linear_one_does_not():
    obs = PointMass(8).reset(seed=0) * 100
    seqs = np.zeros((8, 2), int)
    means = {}
    for form in ("linear", "tanh"):
        trainer = PPOTrainer(tiny(actor_mean=form))
        with torch.no_grad():
            trainer.agent.actor.mean.weight.mul_(1e4)
            mean, _ = trainer.agent.distribution(trainer.agent.features(obs), seqs)
        means[form] = mean
    assert means["tanh"].abs().max() <= 1.0
    assert means["linear"].abs().max() > 5.0
    # the same weights: the tanh mean is the linear one through tanh
    torch.testing.assert_close(means["tanh"], torch.tanh(means["linear"]))
    trainer = PPOTrainer(tiny(actor_mean="tanh", seed=2))
    run(trainer, 2_000)  # updates through the bounded mean stay finite
    assert np.isfinite(trainer.last_update["entropy"])


def test_clipped_surrogate_stays_finite_for_an_action_far_in_the_tail():
    """A log-ratio of 103 (float32's exp overflows at 89) once made the gradient NaN."""
    logp = torch.tensor([-341.6, -4.0], requires_grad=True)
    logp_old = torch.tensor([-444.2, -4.1])
    loss, kl, clipped = clipped_surrogate(
        logp, logp_old, torch.tensor([1.0, -1.0]), torch.ones(2), 0.2
    )
    loss.backward()
    assert torch.isfinite(loss) and torch.isfinite(logp.grad).all() and torch.isfinite(kl)
    assert clipped == 0.5


def test_a_tanh_actor_stores_its_samples_and_hands_the_world_their_tanh(monkeypatch):
    trainer = PPOTrainer(tiny(action_squash="tanh", seed=3))
    sent = []
    step = trainer.world.step
    monkeypatch.setattr(trainer.world, "step", lambda a: sent.append(a.copy()) or step(a))
    for _ in range(4):
        trainer.step()
    stored = trainer.buffer.actions[:4]
    np.testing.assert_allclose(np.stack(sent), np.tanh(stored), rtol=1e-6)
    assert np.abs(stored).max() > 1.0  # the samples themselves are not in the box
    run(trainer, 2_000)  # updates run on the squashed entropy, and stay finite
    assert np.isfinite(trainer.last_update["entropy"])
    # the squashed entropy (about 1.2 nats at std 1, at most 2 log 2 = 1.39 bar the estimate's
    # noise), not the Gaussian's (2.84 at std 1)
    assert trainer.last_update["entropy"] < 2.0


def test_an_entropy_cap_is_for_clipped_actions_only():
    assert tiny(entropy_std_cap=1.0).ppo.entropy_std_cap == 1.0
    with pytest.raises(ValueError, match="entropy_std_cap"):
        tiny(entropy_std_cap=1.0, action_squash="tanh")


def test_bad_action_squash_is_refused():
    with pytest.raises(ValueError, match="action_squash"):
        tiny(action_squash="sigmoid")


def test_the_one_ppo_update_is_ppo_s_loss_written_out():
    """`fdo.agents.on_policy.ppo.ppo_update` (one epoch, one minibatch) against the loss
    assembled by hand from the same pieces: the same weights after the step, bit for bit."""
    from fdo.agents.on_policy.ppo import entropy_noise, normalise, ppo_update
    from fdo.nets.continuous import action_entropy, gaussian_log_prob

    a, b = (PPOTrainer(tiny(seed=3, ppo_epochs=1, ppo_minibatch=32)) for _ in range(2))
    run(a, 256)
    run(b, 256)  # both collected one rollout and updated on it, identically
    x = torch.randn(32, 6)
    seq = torch.tensor([[0, a.space.pad]] * 16 + [[1, a.space.pad]] * 16)
    rows = dict(actions=torch.randn(32, 2), logp=torch.randn(32) - 2, adv=torch.randn(32),
                ret=torch.randn(32), weight=torch.rand(32))  # fmt: skip

    def nets(agent):
        def evaluate(idx):
            goal, future = agent.split(seq[idx])
            return (*agent.actor(x[idx], goal, future), agent.critic(x[idx], goal, future))

        return evaluate

    state = a.rng.bit_generator.state
    ppo_update(a, rows, nets(a.agent))
    b.rng.bit_generator.state = state
    c = b.config.ppo
    idx = torch.from_numpy(b.rng.permutation(32))
    noise = entropy_noise(b.rng, 32, b.n_actions, c.action_squash)
    mean, std, value = nets(b.agent)(idx)
    logp = gaussian_log_prob(mean, std, rows["actions"][idx])
    entropy = action_entropy(mean, std, c.action_squash, noise, c.entropy_std_cap)
    policy_loss, _, _ = clipped_surrogate(
        logp, rows["logp"][idx], normalise(rows["adv"][idx]), rows["weight"][idx], c.clip_eps
    )
    loss = policy_loss + c.vf_coef * 0.5 * (value - rows["ret"][idx]).pow(2).mean()
    b.optimizer_step(loss - c.ent_coef * entropy.mean())
    for p, q in zip(a.agent.parameters(), b.agent.parameters()):
        assert torch.equal(p, q)


def test_the_option_critics_returns_are_clipped_to_what_an_option_can_get():
    trainer = PPOTrainer(tiny(reward_final=10.0, step_cost=0.01, gamma=0.99))
    ret = np.array([12.7, 5.0, -3.0], dtype=np.float32)
    clipped = trainer._clip_returns(ret)
    assert clipped.dtype == np.float32
    np.testing.assert_allclose(clipped, [9.99, 5.0, -1.0], rtol=1e-6)  # R_F - c; -c / (1 - g)
    unclipped = PPOTrainer(tiny(clip_targets=False))._clip_returns(ret)
    np.testing.assert_array_equal(unclipped, ret)


# ---------------------------------------------------------------------- exact speed levers
def test_an_update_with_subnormals_flushed_learns_the_same_weights():
    """``flush_denormal``: Adam's second moments that decay into subnormals (slow arithmetic on
    x86) count as zero; the weights of an update agree with IEEE arithmetic to float
    tolerance, and the flush is in effect (a subnormal product reads as zero)."""
    trainers = [PPOTrainer(tiny(seed=2)) for _ in range(2)]
    for t in trainers:
        run(t, 256 - 16)  # one step short of the first update
        for state in t.optimizer.state.values():  # make most of Adam's state subnormal
            state["exp_avg_sq"].fill_(1e-40)
            state["exp_avg"].fill_(1e-41)
            state["step"].fill_(1000)
    tiny_float = torch.finfo(torch.float32).tiny
    try:
        for flush, t in zip((False, True), trainers):
            torch.set_flush_denormal(flush)
            assert bool(torch.tensor(tiny_float) * torch.tensor(0.5) == 0) == flush
            updates = t.stats.updates
            run(t, 256)
            assert t.stats.updates > updates
    finally:
        torch.set_flush_denormal(False)
    for (name, a), b in zip(
        trainers[0].agent.state_dict().items(), trainers[1].agent.state_dict().values()
    ):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6, msg=name)
