"""Trained policies from Python: the checkpoint's policy file, acting as the
trainer acts, and eval_policy against `gamatr-train --evaluate`."""
import subprocess

import numpy as np
import pytest

import gamatr
from conftest import BIN_DIR

SETS = ["--set", "T_max=20", "--set", "train.actor_hidden=16",
        "--set", "train.critic_hidden=16", "--set", "train.embed=8",
        "--set", "train.rollout_steps=10"]


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    d = tmp_path_factory.mktemp("policy")
    ckpt = str(d / "run.pt")
    subprocess.run(
        [str(BIN_DIR / "gamatr-train"), "--scenario", "paper-2x8", "--algo",
         "hatrpo", "--seed", "3", "--envs", "4", "--iterations", "6",
         "--checkpoint", ckpt, "--csv", str(d / "run.csv")] + SETS,
        check=True, capture_output=True, text=True)
    return ckpt


def cli_eval(ckpt, seed, episodes, sets=SETS):
    out = subprocess.run(
        [str(BIN_DIR / "gamatr-train"), "--scenario", "paper-2x8", "--algo",
         "hatrpo", "--resume", ckpt, "--evaluate", "--eval-seed", str(seed),
         "--eval-episodes", str(episodes)] + sets,
        check=True, capture_output=True, text=True).stdout
    got = {}
    for line in out.splitlines():
        key, _, vals = line.partition(":")
        if key in ("eval_sampled", "eval_deterministic"):
            got[key] = [float(v) for v in vals.split()]
    return got


def test_eval_policy_equals_gamatr_train_evaluate(checkpoint):
    policy = gamatr.load_policy(checkpoint)
    assert policy.num_agents == 2 and policy.algo == "hatrpo"
    assert policy.iteration == 6
    for seed, episodes in ((1000003, 8), (17, 3)):
        cli = cli_eval(checkpoint, seed, episodes)
        for det, key in ((False, "eval_sampled"), (True, "eval_deterministic")):
            py = gamatr.eval_policy(policy, "paper-2x8", seed=seed,
                                    episodes=episodes, deterministic=det,
                                    T_max=20)
            assert len(py) == 2
            # The CLI prints 10 decimals.
            assert np.allclose(py, cli[key], rtol=0, atol=1e-9), (key, py, cli)
    # Another seed, other episodes.
    assert (gamatr.eval_policy(policy, seed=1, episodes=3, T_max=20) !=
            gamatr.eval_policy(policy, seed=2, episodes=3, T_max=20))


RESIDUAL_SETS = SETS + ["--set", "train.residual=greedy-search"]


def test_a_residual_policy_acts_as_the_trainer_does(tmp_path):
    # The actor adds to greedy-search's action (train.residual): the base
    # is part of the policy file, and Python's actions are the trainer's.
    ckpt = str(tmp_path / "res.pt")
    subprocess.run(
        [str(BIN_DIR / "gamatr-train"), "--scenario", "paper-2x8", "--algo",
         "hatrpo", "--seed", "3", "--envs", "4", "--iterations", "4",
         "--checkpoint", ckpt, "--csv", str(tmp_path / "res.csv")] +
        RESIDUAL_SETS, check=True, capture_output=True, text=True)
    policy = gamatr.load_policy(ckpt + ".policy")
    cli = cli_eval(ckpt, 1000003, 2, RESIDUAL_SETS)
    for det, key in ((False, "eval_sampled"), (True, "eval_deterministic")):
        py = gamatr.eval_policy(policy, "paper-2x8", seed=1000003, episodes=2,
                                deterministic=det, T_max=20)
        assert np.allclose(py, cli[key], rtol=0, atol=1e-9), (key, py, cli)


def test_act_drives_an_env_and_is_deterministic_for_a_seed(checkpoint):
    policy = gamatr.load_policy(checkpoint + ".policy")

    def episode(seed, deterministic):
        env = gamatr.make("paper-2x8", num_envs=3, seed=seed, T_max=20)
        env.reset()
        total = np.zeros((3, 2))
        actions = []
        for _ in range(20):
            for k in range(env.num_agents):
                agents = env.order()[:, k]
                act = policy.act(env, agents, deterministic=deterministic)
                actions.append(act["pairing"].copy())
                env.submit(agents, **act)
            rewards, dones = env.advance()
            total += rewards
        assert dones.all()
        return total, np.concatenate(actions)

    a, pa = episode(5, False)
    b, pb = episode(5, False)
    c, pc = episode(6, False)
    assert np.array_equal(a, b) and np.array_equal(pa, pb)
    assert not np.array_equal(a, c)
    d, _ = episode(5, True)
    assert np.isfinite(d).all()


def test_bad_policy_inputs_are_clear_errors(checkpoint, tmp_path):
    with pytest.raises(FileNotFoundError, match="--write-policy"):
        gamatr.load_policy(str(tmp_path / "none.pt"))
    junk = tmp_path / "junk.policy"
    junk.write_bytes(b"\xff\xfe not a policy")
    with pytest.raises(ValueError, match="junk.policy"):
        gamatr.load_policy(str(junk))
    policy = gamatr.load_policy(checkpoint)
    env = gamatr.make("paper-3x9", num_envs=1, seed=1, T_max=20)
    env.reset()
    with pytest.raises(ValueError, match="the env has 3"):
        policy.act(env, env.order()[:, 0])


def test_write_policy_makes_the_file_of_a_checkpoint(checkpoint, tmp_path):
    import os
    import shutil
    old = str(tmp_path / "old.pt")
    shutil.copy(checkpoint, old)  # a checkpoint without its policy file
    assert not os.path.exists(old + ".policy")
    out = subprocess.run(
        [str(BIN_DIR / "gamatr-train"), "--scenario", "paper-2x8", "--algo",
         "hatrpo", "--resume", old, "--write-policy"] + SETS,
        check=True, capture_output=True, text=True).stdout
    assert "policy: " + old + ".policy" in out
    with open(old + ".policy", "rb") as f, open(checkpoint + ".policy", "rb") as g:
        assert f.read() == g.read()


def run_example(checkpoint, tmp_path, extra_path=None):
    import os
    import sys
    from conftest import SOURCE_DIR
    env = dict(os.environ)
    if extra_path:
        env["PYTHONPATH"] = os.pathsep.join([extra_path,
                                             env.get("PYTHONPATH", "")])
    out = subprocess.run(
        [sys.executable, str(SOURCE_DIR / "examples" / "evaluate_checkpoint.py"),
         checkpoint, "--episodes", "2", "--last", "5", "--set", "T_max=20",
         "--out", str(tmp_path / "eval")],
        check=True, capture_output=True, text=True, env=env).stdout
    lines = out.strip().splitlines()
    assert lines[0].split()[1:] == ["UAV", "1", "UAV", "2"]
    names = [l.split()[0] for l in lines[1:-1]]
    assert names == ["hatrpo", "random", "nearest", "greedy", "greedy_search"]
    for l in lines[1:-1]:
        assert all(np.isfinite(float(v)) for v in l.split()[-2:])
    path = lines[-1].split(": ", 1)[1]
    assert os.path.getsize(path) > 0
    return path


def test_the_evaluation_example_runs_with_and_without_matplotlib(checkpoint,
                                                                 tmp_path):
    try:
        import matplotlib  # noqa: F401
        assert run_example(checkpoint, tmp_path).endswith(".png")
    except ImportError:
        pass
    # Without matplotlib (a package that fails to import): the CSV.
    fake = tmp_path / "nompl" / "matplotlib"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ImportError('no matplotlib')\n")
    path = run_example(checkpoint, tmp_path, str(tmp_path / "nompl"))
    assert path.endswith(".csv")
    with open(path) as f:
        header = f.readline().strip()
        rows = f.readlines()
    assert header == "policy,step,kind,index,x,y,z,paired_uav"
    # Every GU of a step is paired with a UAV.
    assert all(r.strip().split(",")[-1] in ("0", "1") for r in rows
               if ",gu," in r)
    # 5 policies x 5 steps x (2 UAVs + 8 GUs)
    assert len(rows) == 5 * 5 * 10
