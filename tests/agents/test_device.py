"""The device the nets run on (`fdo.nets.device`, ``--device``): ``auto`` is the CPU where torch
sees no GPU, a GPU that is not here is a clear error, ``cpu`` changes nothing, files are written
on the CPU and load on any device, and (with a GPU) a run trains there and its agent acts on the
CPU as it did on the GPU."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from fdo.agents import DQNAgent, load_agent, load_trainer, preset
from fdo.agents.checkpoint import read_safely, save_trainer
from fdo.agents.run import make_trainer, train
from fdo.envs import make_batch, resolve_env_id
from fdo.evaluate import evaluate
from fdo.nets.device import DeviceError, resolve_device, to_cpu
from fdo.planner import PlannerConfig

CUDA = torch.cuda.is_available()
SHIPPED = str(Path(__file__).resolve().parents[2] / "checkpoints" / "letter.pt")
LETTER = resolve_env_id("letter")
NAV = resolve_env_id("nav1-point")


def letter(**kw):
    base = dict(
        total_steps=1200, num_envs=8, learning_starts=400, buffer_size=3000, batch_size=32,
        v_batch_size=16, q_update_every=8, v_update_every=8, target_update_every=200,
        eps_fraction=0.5, n_candidates=2, gcn_steps=2, max_level=2, eval_episodes=2,
    )  # fmt: skip
    base.update(kw)
    return preset("letter", **base)


def nav(**kw):
    base = dict(
        total_steps=512, num_envs=4, ppo_steps=128, ppo_minibatch=64, ppo_epochs=2,
        v_batch_size=16, perception_hidden=(32,), hidden=(16,), gcn_steps=1, max_level=2,
        n_candidates=2, eval_episodes=1,
    )  # fmt: skip
    base.update(kw)
    return preset("nav1-point", **base)


@pytest.fixture(autouse=True)
def one_thread():
    torch.set_num_threads(1)


@pytest.fixture
def short_episodes(monkeypatch):
    """Navigation episodes of 40 steps, so that they end within a tiny run and evaluate fast."""
    from fdo.envs.nav import BatchedNavWorld

    init = BatchedNavWorld.__init__

    def short(self, *args, **kwargs):
        init(self, *args, **kwargs)
        self.max_episode_steps = 40

    monkeypatch.setattr(BatchedNavWorld, "__init__", short)


def run(trainer, steps=None):
    while trainer.stats.env_steps < (steps or trainer.config.total_steps):
        trainer.step()
    return trainer


def invoke(*args):
    from fdo.cli.main import app

    return CliRunner().invoke(app, [str(a) for a in args])


def tensors(obj):
    """Every tensor in nested containers."""
    if isinstance(obj, torch.Tensor):
        yield obj
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from tensors(v)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            yield from tensors(v)


def same_weights(a, b) -> bool:
    sa, sb = a.state_dict(), b.state_dict()
    return sa.keys() == sb.keys() and all(torch.equal(sa[k].cpu(), sb[k].cpu()) for k in sa)


def records(agent, env_id, episodes, planner=None):
    return [
        (r.task, r.seed, r.success, r.steps, r.episode_return)
        for r in evaluate(agent, env_id, "dnf", episodes, 5, planner=planner)
    ]


# ---------------------------------------------------------------------- names
def test_auto_is_cuda_where_torch_sees_a_gpu_and_else_the_cpu():
    assert resolve_device("auto") == torch.device("cuda" if CUDA else "cpu")
    assert resolve_device(None) == resolve_device("cpu") == resolve_device(" CPU ")
    assert resolve_device(torch.device("cpu")) == torch.device("cpu")
    for bad in ("gpu", "mps", "", "cuda:x"):
        with pytest.raises(DeviceError, match="auto, cpu, cuda or cuda:N"):
            resolve_device(bad)


@pytest.mark.skipif(CUDA, reason="torch sees a CUDA device here")
def test_cuda_where_there_is_none_is_a_clear_error(tmp_path):
    for name in ("cuda", "cuda:0", "CUDA:1"):
        with pytest.raises(ValueError, match=r"no CUDA device here \(torch .+\)"):
            resolve_device(name)
    with pytest.raises(ValueError, match="no CUDA device here"):
        make_trainer(letter(), device="cuda")
    world = make_batch(LETTER, 1)
    with pytest.raises(ValueError, match="no CUDA device here"):
        DQNAgent(letter(), world.observation_shape, 4, world.propositions, device="cuda")
    with pytest.raises(ValueError, match="no CUDA device here"):
        load_agent(SHIPPED, device="cuda")
    with pytest.raises(ValueError, match="no CUDA device here"):
        train(letter(), tmp_path / "run", progress=False, device="cuda")
    assert not (tmp_path / "run").exists()  # refused before anything is written


@pytest.mark.skipif(CUDA, reason="torch sees a CUDA device here")
@pytest.mark.parametrize(
    "command",
    [
        ("train", "--env", "letter", "--total-steps", "100", "--quiet", "--out", "{tmp}/run"),
        ("eval", "--checkpoint", SHIPPED, "--episodes", "1"),
        ("solve", "--checkpoint", SHIPPED, "--task", "a"),
        ("demo", "--checkpoint", SHIPPED, "--episodes", "1", "--out", "{tmp}/d"),
        ("experiment", "fig5", "--out", "{tmp}/grid", "--seeds", "1"),
    ],
)
def test_every_command_refuses_a_gpu_that_is_not_here(tmp_path, command):
    args = [a.format(tmp=tmp_path) for a in command]
    res = invoke(*args, "--device", "cuda")
    assert res.exit_code == 2, res.output
    assert "error: --device cuda: no CUDA device here (torch " in res.output, res.output
    assert "Traceback" not in res.output
    assert list(tmp_path.iterdir()) == []  # nothing written
    res = invoke(*args, "--device", "gpu")
    assert res.exit_code == 2 and "--device gpu: not a device name" in res.output, res.output


# ---------------------------------------------------------------------- cpu changes nothing
def test_cpu_trains_and_evaluates_a_letter_run_as_the_default():
    world = make_batch(LETTER, 1)
    built = []
    for device in (None, "cpu"):
        torch.manual_seed(0)
        built.append(
            DQNAgent(letter(), world.observation_shape, 4, world.propositions, device=device)
        )
    assert built[1].device.type == "cpu" and same_weights(*built)
    default, cpu = run(make_trainer(letter())), run(make_trainer(letter(), device="cpu"))
    assert default.device == cpu.device == torch.device("cpu") == cpu.agent.device
    assert cpu.stats.updates > 0 and same_weights(default.agent, cpu.agent)
    a, b = default.state_dict(), cpu.state_dict()
    for x, y in zip(tensors(a["optimizer"]), tensors(b["optimizer"]), strict=True):
        assert torch.equal(x, y)
    assert records(default.agent, LETTER, 6) == records(cpu.agent, LETTER, 6)


def test_cpu_trains_and_evaluates_a_nav1_point_run_as_the_default(short_episodes):
    default = run(make_trainer(nav()))
    cpu = run(make_trainer(nav(), device="cpu"))
    assert cpu.stats.updates > 0 and cpu.stats.episodes > 0
    assert same_weights(default.agent, cpu.agent)  # the normaliser's statistics too
    assert records(default.agent, NAV, 2) == records(cpu.agent, NAV, 2)


def test_fdo_train_and_eval_with_device_cpu_give_the_results_of_no_device(tmp_path):
    flags = (
        "--env", "letter", "--total-steps", "800", "--num-envs", "8", "--learning-starts",
        "400", "--batch-size", "32", "--v-batch-size", "16", "--buffer-size", "3000",
        "--gcn-steps", "1", "--eval-episodes", "2", "--quiet",
    )  # fmt: skip
    for name, extra in (("plain", ()), ("cpu", ("--device", "cpu"))):
        res = invoke("train", *flags, "--out", tmp_path / name, *extra)
        assert res.exit_code == 0, res.output
    assert same_weights(load_agent(tmp_path / "plain" / "agent.pt"),
                        load_agent(tmp_path / "cpu" / "agent.pt"))  # fmt: skip
    assert "device" not in json.loads((tmp_path / "cpu" / "config.json").read_text())
    for name, extra in (("plain", ()), ("cpu", ("--device", "cpu"))):
        out = tmp_path / f"{name}.json"
        res = invoke("eval", "--checkpoint", SHIPPED, "--episodes", "4", "--json", out, *extra)
        assert res.exit_code == 0, res.output
    plain, cpu = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("plain", "cpu"))
    assert plain["episodes"] == cpu["episodes"]


def test_a_grid_hands_its_device_to_every_job(tmp_path, monkeypatch):
    from fdo.evaluate import experiments

    jobs = []
    monkeypatch.setattr(experiments, "run_jobs", lambda todo, *args: jobs.extend(todo) or [])
    experiments.run_grid("fig5", tmp_path, seeds=1, steps=100, device="auto")
    assert jobs and {j.device for j in jobs} == {str(resolve_device("auto"))}
    assert all("device" not in j.config for j in jobs)  # a run option, not in the config


# ---------------------------------------------------------------------- files
def test_to_cpu_keeps_the_containers_and_the_cpu_tensors():
    t = torch.arange(3)
    state = {"state": {0: {"step": t}}, "param_groups": [{"betas": (0.9, 0.99), "params": [0]}]}
    out = to_cpu(state)
    assert out == {**state, "state": {0: {"step": t}}} and out["state"][0]["step"] is t
    assert isinstance(out["param_groups"][0]["betas"], tuple)


def test_a_checkpoint_round_trips_with_a_device_given(tmp_path):
    straight = run(make_trainer(letter(), device="cpu"), 1600)
    first = run(make_trainer(letter(), device="cpu"), 800)
    save_trainer(first, tmp_path / "ckpt.pt")
    torch.save(first.agent.export(), tmp_path / "agent.pt")
    data = read_safely(tmp_path / "ckpt.pt")
    assert all(t.device.type == "cpu" for t in tensors(data))  # whatever device wrote it
    resumed = run(load_trainer(tmp_path / "ckpt.pt", letter(), device="cpu"), 1600)
    assert resumed.stats.updates == straight.stats.updates and resumed.device.type == "cpu"
    assert same_weights(resumed.agent, straight.agent)  # bit-identical, as without a device
    agent = load_agent(tmp_path / "agent.pt", device="auto")
    assert agent.device == resolve_device("auto")
    with torch.no_grad():
        np.testing.assert_allclose(
            agent.q_values(first.obs, first.seq).cpu().numpy(),
            first.agent.q_values(first.obs, first.seq).numpy(),
            atol=1e-5 if CUDA else 0,
        )
    # the device is a run option: a resume on another one is no other config
    train(letter(total_steps=800), tmp_path / "run", progress=False, device="cpu")
    again = train(
        letter(total_steps=1000), tmp_path / "run", resume=True, progress=False, device="auto"
    )
    assert again.stats.env_steps == 1000 and again.device == resolve_device("auto")


# ---------------------------------------------------------------------- on a GPU
def close(a, b, tol=1e-4):
    a = a.detach().cpu().numpy() if isinstance(a, torch.Tensor) else np.asarray(a)
    b = b.detach().cpu().numpy() if isinstance(b, torch.Tensor) else np.asarray(b)
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol)


def on(device, module) -> bool:
    return all(t.device.type == device for t in (*module.parameters(), *module.buffers()))


@pytest.mark.skipif(not CUDA, reason="no CUDA device here")
def test_a_run_trains_on_cuda_and_its_files_act_alike_on_the_cpu(tmp_path, short_episodes):
    # the grid options (DQN), with goal planes and the V floor: trained on the GPU
    trainer = run(make_trainer(letter(goal_planes=2, v_q_floor=True), device="cuda"))
    assert trainer.stats.updates > 0 and on("cuda", trainer.agent)
    assert trainer.agent.device.type == "cuda"
    assert all(t.device.type == "cuda" for t in tensors(trainer.optimizer.state_dict()["state"]))
    save_trainer(trainer, tmp_path / "ckpt.pt")
    torch.save(trainer.agent.export(), tmp_path / "agent.pt")
    assert all(t.device.type == "cpu" for t in tensors(read_safely(tmp_path / "ckpt.pt")))
    cpu = load_agent(tmp_path / "agent.pt")
    assert on("cpu", cpu)
    obs, seq = trainer.obs, trainer.seq
    conv = 1e-2 if torch.backends.cudnn.allow_tf32 else 1e-4  # cuDNN's TF32 convolutions
    with torch.no_grad():
        close(trainer.agent.q_values(obs, seq), cpu.q_values(obs, seq), conv)
        close(trainer.agent.sequence_value(obs, seq), cpu.sequence_value(obs, seq), conv)
    symmetric = PlannerConfig(symmetric=True, score="mean")
    assert len(records(trainer.agent, LETTER, 4, symmetric)) == 4  # the planner on the GPU
    resumed = load_trainer(tmp_path / "ckpt.pt", device="cpu")  # the GPU's run, on the CPU
    run(resumed, 1400)
    assert on("cpu", resumed.agent) and resumed.stats.env_steps >= 1400
    back = load_trainer(tmp_path / "ckpt.pt", device="cuda")
    assert all(t.device.type == "cuda" for t in tensors(back.optimizer.state_dict()["state"]))
    run(back, 1400)

    # PPO options on Navigation, with the goal rings and the TD(lambda) V, squashed actions
    ppo = run(make_trainer(nav(goal_planes=2, v_target="lambda", action_squash="tanh"), "cuda"))
    assert ppo.stats.updates > 0 and on("cuda", ppo.agent)
    assert ppo.agent.norm._shift.device.type == "cuda"  # the normaliser's cached map moved
    torch.save(ppo.agent.export(), tmp_path / "nav.pt")
    nav_cpu = load_agent(tmp_path / "nav.pt")
    obs, seq = ppo.obs, ppo.seq
    for a, b in zip(ppo.agent.act(obs, seq), nav_cpu.act(obs, seq)):  # the Gaussian's mean
        close(a, b)
    close(ppo.agent.sequence_value(obs, seq), nav_cpu.sequence_value(obs, seq))
    close(ppo.agent.option_value(obs, seq), nav_cpu.option_value(obs, seq))
    assert len(records(ppo.agent, NAV, 2)) == 2  # the shielded planner, rows apart (padded)

    # the formula baselines: DQN on a grid (R-GCN), PPO on Navigation (GRU)
    gcn = run(make_trainer(letter(method="gcn-ltl", total_steps=800), device="cuda"))
    gru = run(make_trainer(nav(method="gru-ltl", total_steps=256), device="cuda"))
    for t, name, env in ((gcn, "gcn.pt", LETTER), (gru, "gru.pt", NAV)):
        assert t.stats.updates > 0 and on("cuda", t.agent)
        torch.save(t.agent.export(), tmp_path / name)
        assert on("cpu", load_agent(tmp_path / name))
        assert len(records(load_agent(tmp_path / name, device="cuda"), env, 1)) == 1

    # the command line: a run on the GPU, evaluated there
    flags = ("--total-steps", "400", "--learning-starts", "200", "--eval-episodes", "2")
    out = tmp_path / "cli"
    res = invoke("train", "--env", "letter", *flags, "--quiet", "--out", out, "--device", "cuda")
    assert res.exit_code == 0 and "on cuda" in res.output, res.output
    res = invoke("eval", "--checkpoint", out / "agent.pt", "--episodes", "2", "--device", "cuda")
    assert res.exit_code == 0, res.output
