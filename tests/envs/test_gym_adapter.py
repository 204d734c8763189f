"""Your own Gymnasium env as an fdo world (`fdo.envs.gym_adapter.GymBatch`, examples/corridor.py):
the batch API, the errors that name what an env lacks, failures, and a short training that
`fdo.solve`, ``fdo solve`` and ``fdo eval`` then run."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from fdo.envs import ExactWorld, ReplayableWorld, make_batch, resolve_env_id
from fdo.envs.gym_adapter import GymBatch
from tests.cli.helpers import invoke

ROOT = Path(__file__).resolve().parents[2]
CORRIDOR = "corridor:Corridor-v0"
REACH = "reach:Reach-v0"


@pytest.fixture(autouse=True)
def examples_on_path(monkeypatch):
    """``corridor:Corridor-v0`` imports examples/corridor.py, ``reach:Reach-v0`` reach.py
    (PYTHONPATH=examples)."""
    monkeypatch.syspath_prepend(str(ROOT / "examples"))


class Toy(gym.Env):
    """Two cells, 0 and 1; ``a`` holds on cell 1. ``flaw`` breaks one thing fdo asks for."""

    propositions = ("a", "b")

    def __init__(self, flaw: str = "", end_after: int = 0):
        self.flaw, self.end_after = flaw, end_after
        self.observation_space = gym.spaces.Box(0.0, 1.0, (2,), dtype=np.float32)
        self.action_space = gym.spaces.Discrete(2)
        if flaw == "no propositions":
            self.propositions = None
        if flaw == "multi-discrete actions":
            self.action_space = gym.spaces.MultiDiscrete([2, 2])

    def _out(self):
        obs = np.eye(2, dtype=np.float32)[self.cell]
        if self.flaw == "obs outside" and self.t > 0:
            obs = obs + 5.0
        info = {"propositions": {"a"} if self.cell else set()}
        if self.flaw == "unknown name" and self.t > 0:
            info = {"propositions": ["z"]}
        if self.flaw == "no labels at step" and self.t > 0 or self.flaw == "no labels":
            info = {}
        return obs, info

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.cell, self.t = int(self.np_random.integers(2)), 0
        return self._out()

    def step(self, action):
        self.cell, self.t = int(action), self.t + 1
        obs, info = self._out()
        return obs, 0.0, bool(self.end_after and self.t >= self.end_after), False, info


def toy(flaw: str = "", **kwargs) -> str:
    tag = "-".join([flaw.replace(" ", "-") or "plain", *map(str, kwargs.values())])
    env_id = f"fdo-test/Toy-{tag}-v0"
    if env_id not in gym.registry:
        gym.register(env_id, entry_point=Toy, max_episode_steps=20, kwargs={"flaw": flaw, **kwargs})
    return env_id


def test_corridor_is_a_replayable_world():
    assert resolve_env_id(CORRIDOR) == CORRIDOR  # kept as given: a later process imports it
    world = make_batch(CORRIDOR, 3)
    assert isinstance(world, GymBatch) and isinstance(world, ReplayableWorld)
    assert not isinstance(world, ExactWorld)
    assert (world.action_kind, world.n_actions, world.observation_shape) == ("discrete", 4, (21,))
    assert world.propositions == ("a", "b", "c") and world.max_episode_steps == 50
    obs = world.reset(seed=1)
    assert obs.shape == (3, 21) and obs.dtype == np.float32 and (obs.sum(1) == 1).all()
    layouts = [world.get_layout(b) for b in range(3)]
    frames = [obs]
    for _ in range(8):  # left along the middle row reaches a from the row's free cells
        obs, labels = world.step(np.array([3, 3, 3]))
        frames.append(obs)
    assert labels.dtype == np.int64 and not world.failed().any()
    again = make_batch(CORRIDOR, 3)
    replayed = [again.reset(layouts=layouts)]
    for _ in range(8):
        replayed.append(again.step(np.array([3, 3, 3]))[0])
    assert np.array_equal(np.stack(frames), np.stack(replayed))  # a layout replays its episode
    assert world.render_rgb(0).shape == (72, 168, 3)  # the corridor's own rgb_array picture
    assert "corridor:Corridor-v0" in world.render_ansi(0)
    state = world.state_dict()
    again.load_state_dict(state)  # the episodes start again from their seeds
    assert [again.get_layout(b) for b in range(3)] == layouts


@pytest.mark.filterwarnings("ignore:.*not within the observation space")  # Gymnasium's checker
@pytest.mark.parametrize(
    "flaw, needle",
    [
        ("no labels", r"reset\(\) gave no info\['propositions'\]"),
        ("no labels at step", r"step\(\) gave no info\['propositions'\]"),
        ("unknown name", r"'z', not one of its declared propositions \(a, b\)"),
        ("obs outside", "an observation outside its observation space"),
        ("no propositions", "declares no propositions"),
        ("multi-discrete actions", "unsupported action space"),
    ],
)
def test_an_env_that_lacks_something_is_named(flaw, needle):
    env_id = toy(flaw)
    with pytest.raises(ValueError, match=needle) as err:
        world = make_batch(env_id, 2)
        world.reset(seed=0)
        world.step(np.array([1, 1]))
    assert env_id in str(err.value)


def test_propositions_keyword_and_missing_module():
    world = GymBatch(toy("no propositions"), 1, propositions=("a", "b"), max_episode_steps=5)
    assert world.propositions == ("a", "b") and world.max_episode_steps == 5
    world.reset(seed=0)
    assert world.symbols(0) <= {"a"}
    with pytest.raises(ValueError, match="cannot import 'no_such_module'.*PYTHONPATH"):
        resolve_env_id("no_such_module:Thing-v0")
    with pytest.raises(ValueError, match="registered no Gymnasium env 'Nope-v0'"):
        resolve_env_id("corridor:Nope-v0")


def test_an_env_that_ends_itself_has_failed_until_reset():
    world = make_batch(toy(end_after=2), 2)
    obs = world.reset(seed=0)
    world.step(np.array([1, 0]))
    assert not world.failed().any()
    obs, labels = world.step(np.array([1, 0]))
    assert world.failed().all() and labels[0] == 1  # the last step's label still counts
    still, labels = world.step(np.array([0, 1]))  # a dead env stands still, label 0
    assert np.array_equal(still, obs) and (labels == 0).all()
    world.reset_where(np.array([True, False]))
    assert world.failed().tolist() == [False, True]


def tiny(env: str, **kw):
    from fdo.agents import preset

    values = dict(
        total_steps=5000, num_envs=8, learning_starts=300, buffer_size=5000, batch_size=64,
        v_batch_size=32, q_update_every=2, v_update_every=2, target_update_every=100, lr=1e-3,
        gcn_steps=2, max_level=1, n_candidates=2, eval_every=5000, eval_episodes=4,
        checkpoint_every=2500, threads=1,
    )  # fmt: skip
    return preset(env, **{**values, **kw})


def test_a_failed_world_ends_the_episode_as_a_dead_end():
    from fdo.agents.options.dqn.trainer import DQNTrainer

    torch.manual_seed(0)
    trainer = DQNTrainer(tiny(toy(end_after=3), learning_starts=64, batch_size=16, v_batch_size=8))
    while trainer.stats.env_steps < 200:
        trainer.step()
    lengths = [n for _, n in trainer.stats.recent]
    assert lengths and max(lengths) <= 3  # ended where the env did, not at the limit of 20
    assert trainer.ep_obs.dtype == np.float32 and trainer.buffer.frames.dtype == np.float32
    dead = trainer.buffer.dead[: trainer.buffer.size]
    assert dead.any()  # no bootstrap after a failure
    # and the failing step pays the return of never succeeding, -c / (1 - gamma), besides -c
    c = trainer.config
    expect = -c.step_cost - c.step_cost / (1 - c.gamma)
    assert np.allclose(trainer.buffer.rewards[: trainer.buffer.size][dead], expect)


def test_user_env_configs_refuse_what_they_cannot_train():
    from fdo.agents import TrainConfig

    with pytest.raises(ValueError, match="goal_planes=1.*vectors"):
        TrainConfig(env=CORRIDOR, goal_planes=1)
    box = "fdo-test/BoxActions-v0"
    if box not in gym.registry:
        gym.register(box, entry_point=_box_env, max_episode_steps=10)
    with pytest.raises(ValueError, match="goal_planes=2.*vectors"):
        TrainConfig(env=box, goal_planes=2)
    assert TrainConfig(env=box).ppo is not None  # Box: PPO options
    assert TrainConfig(env=CORRIDOR).dqn is not None  # Discrete: DQN options


def test_box_actions_in_minus_one_one_land_on_the_boxs_bounds():
    world = make_batch(REACH, 1)
    world.reset(seed=0)
    env = world.envs[0].unwrapped
    env.pos = np.zeros(2)
    world.step(np.array([[1.0, -1.0]]))  # the Box is [-0.1, 0.1]²: the step (0.1, -0.1)
    assert np.allclose(env.pos, [0.1, -0.1], atol=1e-6)
    world.step(np.array([[0.0, 0.5]]))  # the middle of the box, and three quarters up
    assert np.allclose(env.pos, [0.1, -0.05], atol=1e-6)


def test_train_then_solve_a_world_of_box_actions(tmp_path):
    """examples/reach.py: Box actions train PPO options (no shield: the world has no senses)."""
    from fdo import solve
    from fdo.agents import load_agent

    out = tmp_path / "reach"
    result = invoke("train", "--env", REACH, "--out", out, "--quiet", "--total-steps", 4096,
                    "--num-envs", 8, "--ppo-steps", 512, "--ppo-minibatch", 128,
                    "--ppo-epochs", 2, "--gcn-steps", 2, "--max-level", 2, "--eval-every",
                    4096, "--eval-episodes", 4, "--threads", 1)  # fmt: skip
    assert result.exit_code == 0, result.output
    agent = load_agent(out / "agent.pt")
    assert agent.EXECUTOR != "options" and agent.n_actions == 2
    episode = solve(agent, "a ; b", env=REACH, seed=3)
    assert episode.env == REACH and len(episode.labels) == episode.steps
    assert episode.steps <= 100 and len(episode.positions) == episode.steps + 1


def _box_env():
    env = Toy()
    env.action_space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    return env


def test_train_then_solve_and_eval_the_corridor(tmp_path):
    from fdo import solve
    from fdo.agents import load_trainer
    from fdo.evaluate.solve import Episode

    out = tmp_path / "corridor"
    result = invoke("train", "--env", CORRIDOR, "--out", out, "--quiet",
                    *(f"--{k.replace('_', '-')}={v}" for k, v in tiny_cli().items()))  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "done:" in result.output
    episode = solve(str(out / "agent.pt"), "a", seed=3)
    assert isinstance(episode, Episode) and episode.env == CORRIDOR
    assert episode.optimum is None  # no exact optimum in your own world
    assert len(episode.positions) == episode.steps + 1 and len(episode.labels) == episode.steps
    assert episode.success  # 5,000 steps learn to reach one letter (measured: 5 seeds of 5)
    shown = invoke("solve", "--checkpoint", out / "agent.pt", "--task", "a ; b", "--seed", 1)
    assert shown.exit_code == 0, shown.output
    assert "steps" in shown.output and "optimum" not in shown.output
    table = invoke("eval", "--checkpoint", out / "agent.pt", "--tasks", "b", "--episodes", 3)
    assert table.exit_code == 0, table.output
    assert "success" in table.output and "optimality" not in table.output
    trainer = load_trainer(out / "checkpoint.pt")  # a resume starts the episodes again
    assert (trainer.ep_len == 0).all()
    trainer.step()


def tiny_cli() -> dict:
    cfg = tiny(CORRIDOR)
    flat = cfg.flat()
    keys = ("total_steps", "num_envs", "learning_starts", "buffer_size", "batch_size",
            "v_batch_size", "q_update_every", "v_update_every", "target_update_every", "lr",
            "gcn_steps", "max_level", "n_candidates", "eval_every", "eval_episodes",
            "checkpoint_every", "threads")  # fmt: skip
    return {k: flat[k] for k in keys}


class TwoAtOnce(Toy):
    """Cell 1 holds ``a`` and ``b`` together."""

    def _out(self):
        obs, _ = super()._out()
        return obs, {"propositions": {"a", "b"} if self.cell else set()}


def _register(name, **attrs):
    env_id = f"fdo-test/{name}-v0"
    if env_id not in gym.registry:
        cls = type(name, (TwoAtOnce,), attrs)
        gym.register(env_id, entry_point=cls, max_episode_steps=20)
    return env_id


def test_several_propositions_at_once_must_be_declared():
    world = make_batch(_register("Undeclared"), 1)  # single_label defaults to True
    world.reset(seed=0)
    with pytest.raises(ValueError, match="several at once.*single_label = False"):
        world.step(np.array([1]))
    sets = (frozenset({"a"}), frozenset({"a", "b"}))
    world = make_batch(_register("Declared", single_label=False, label_sets=sets), 1)
    world.reset(seed=0)
    world.step(np.array([1]))
    assert world.symbols(0) == {"a", "b"} and not world.single_label
    with pytest.raises(ValueError, match="label_sets names c"):
        make_batch(_register("Unknown", single_label=False, label_sets=[{"a", "c"}]), 1)
    with pytest.raises(ValueError, match="single_label is True"):
        make_batch(_register("Clash", label_sets=[{"a", "b"}]), 1)
