"""The scripts under benchmarks/ start (the figure and table procedures, speed/ and
diagnostics/): every one answers ``--help``, and bad input to them is refused as the ``fdo``
command refuses it (``error: ...``, one line on stderr, exit status 2, no traceback).

Each command runs in its own process as ``python benchmarks/[DIR/]X.py ARGS`` runs it: the script
is ``__main__``, ``sys.argv`` and ``sys.path[0]`` are the script's, and its exit status and
output are its own. Starting Python and importing torch costs about 2 s of CPU, and there are
dozens of commands, so one process imports what the scripts share once and forks a child per
command (`RUNNER`): the module then takes seconds, not minutes, on a two-core machine.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"
SCRIPTS = sorted(  # paths under benchmarks/, every folder; _cli.py and the like are helpers
    p.relative_to(BENCH).as_posix() for p in BENCH.rglob("*.py") if not p.name.startswith("_")
)
NAV_PROBES = "diagnostics/nav_probes.py"
PPO = "speed/bench_ppo.py"
SUBCOMMANDS = {NAV_PROBES: ["motion", "reach", "probe", "actor"]}
HELPS = [[s] for s in SCRIPTS] + [[s, c] for s, cs in SUBCOMMANDS.items() for c in cs]
GRID_CKPT = "checkpoints/letter.pt"


BAD_INPUTS = {  # name -> (script and arguments, what its one-line error says); {tmp}: a folder
    "ppo-on-a-grid-world": ([PPO, "--env", "letter"], "grid world"),
    "ppo-zero-epochs": ([PPO, "--epochs", "0", "--envs", "16"], "ppo_epochs=0"),
    "probe-nothing-to-probe": ([NAV_PROBES, "probe"], "give checkpoints to probe"),
    "probe-grid-checkpoint": ([NAV_PROBES, "probe", GRID_CKPT], "grid world"),
    "actor-grid-checkpoint": ([NAV_PROBES, "actor", GRID_CKPT], "grid world"),
    "probe-zero-worlds": (
        [NAV_PROBES, "probe", "--controller", "nav1-point", "--worlds", "0"],
        "--worlds must be at least 1",
    ),
    "motion-grid-world": ([NAV_PROBES, "motion", "--envs", "letter"], "grid world"),
    "automata-no-draws": (["speed/bench_automata.py", "--n", "0"], "--n must be at least 1"),
}


RUNNER = r"""
import json, os, runpy, signal, sys, traceback
import torch, fdo.agents, fdo.envs, fdo.evaluate.zero_shot, fdo.planner  # what the scripts share

def child(script, args, out, err):
    signal.alarm(240)  # a script that hangs ends, and its test fails, instead of the run
    for fd, path in ((1, out), (2, err)):
        os.dup2(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC), fd)
    sys.argv, sys.path[0] = [script, *args], os.path.dirname(script)
    try:
        runpy.run_path(script, run_name="__main__")
        code = 0
    except SystemExit as exc:  # as the interpreter exits with it
        code = 0 if exc.code is None else exc.code
        if not isinstance(code, int):
            print(code, file=sys.stderr)
            code = 1
    except BaseException:
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)

jobs, pids = json.loads(sys.argv[1]), {}
for i, (script, args, out, err) in enumerate(jobs):
    sys.stdout.flush()
    pid = os.fork()
    if pid == 0:
        child(script, args, out, err)
    pids[pid] = i
codes = [None] * len(jobs)
while pids:
    pid, status = os.wait()
    codes[pids.pop(pid)] = os.waitstatus_to_exitcode(status)
print(json.dumps(codes))
"""


def _run_all(jobs: dict, tmp: Path) -> dict:
    """(kind, name) -> [script, args...]: each run by `RUNNER`; -> (exit status, out, err)."""
    keys, specs = list(jobs), []
    for i, key in enumerate(keys):
        script, *args = jobs[key]
        specs.append([str(BENCH / script), args, str(tmp / f"{i}.out"), str(tmp / f"{i}.err")])
    # one thread per process, as the benchmarks run: forking a process with threads can hang
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    done = subprocess.run([sys.executable, "-c", RUNNER, json.dumps(specs)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    codes = json.loads(done.stdout.splitlines()[-1])
    return {
        key: (code, Path(spec[2]).read_text(), Path(spec[3]).read_text())
        for key, code, spec in zip(keys, codes, specs)
    }


@pytest.fixture(scope="module")
def ran(tmp_path_factory) -> dict:
    """Every command of this module, run together; (kind, name) -> (exit status, out, err)."""
    tmp = tmp_path_factory.mktemp("benchmarks")
    (tmp / "output").mkdir()
    jobs = {("help", " ".join(h)): [*h, "--help"] for h in HELPS}
    for name, (argv, _) in BAD_INPUTS.items():
        jobs["bad", name] = [a.format(tmp=tmp) for a in argv]
    done = _run_all(jobs, tmp / "output")
    done["tmp"] = tmp
    return done


@pytest.mark.parametrize("command", [" ".join(h) for h in HELPS])
def test_every_script_answers_help(ran, command):
    code, out, err = ran["help", command]
    assert code == 0, err
    assert out.startswith("usage: "), out
    assert err == ""


@pytest.mark.parametrize("name", sorted(BAD_INPUTS))
def test_bad_input_is_refused_in_one_line(ran, name):
    (code, out, err), says = ran["bad", name], BAD_INPUTS[name][1]
    assert code == 2, out + err
    assert "Traceback" not in err, err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert says in err
