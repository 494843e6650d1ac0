"""PettingZoo's parallel API (gamatr.parallel), the action mask and the
repair of pairings, and the spaces with and without gymnasium."""
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import gamatr
from gamatr.parallel import BatchParallelEnv, ParallelEnv


def expected_repair(pick, allowed, lo, hi, uav_xy, gu_xy):
    """The documented rule, written again in numpy."""
    out = (pick & allowed).astype(np.uint8)
    d = ((gu_xy - uav_xy) ** 2).sum(axis=1)
    order = sorted(range(len(d)), key=lambda n: (d[n], n))
    for n in order:
        if out.sum() >= lo:
            break
        if allowed[n] and not out[n]:
            out[n] = 1
    for n in reversed(order):
        if out.sum() <= hi:
            break
        if out[n]:
            out[n] = 0
    return out


@pytest.mark.parametrize("scenario", ["paper-2x8", "paper-3x9", "paper-4x16"])
def test_repair_follows_the_rule_and_the_cpp_mask_accepts_it(scenario):
    K = 16
    env = gamatr.make(scenario, num_envs=K, seed=2, T_max=12,
                      random_order=True)
    env.reset()
    rng = np.random.default_rng(5)
    checked = changed = 0
    for _ in range(12):
        for k in range(env.num_agents):
            agents = np.array(env.order()[:, k])
            m = env.mask(agents)
            allowed = np.array(m["allowed"])
            lo, hi = np.array(m["min_count"]), np.array(m["max_count"])
            pick = rng.integers(0, 2, size=allowed.shape).astype(np.uint8)
            fixed, flags = env.repair(agents, pick)
            uav = env.uav_positions()
            gus = env.gu_positions()
            for e in range(K):
                want = expected_repair(pick[e], allowed[e], lo[e], hi[e],
                                       uav[e, agents[e], :2], gus[e])
                assert np.array_equal(fixed[e], want), (e, pick[e], want)
                assert lo[e] <= fixed[e].sum() <= hi[e]
                assert not (fixed[e] & (1 - allowed[e])).any()
                assert flags[e] == (not np.array_equal(fixed[e], pick[e]))
                checked += 1
                changed += bool(flags[e])
            # The C++ check takes it as it is (no repair asked).
            env.submit(agents, fixed, rng.uniform(-1, 1, (K, 3)),
                       rng.integers(1, 5, K), rng.integers(1, 5, K))
        env.advance()
    assert 0 < changed < checked
    # A pairing that fits comes back unchanged and unflagged.
    env.reset()
    agents = np.array(env.order()[:, 0])
    act = gamatr.policies.nearest.act(env, agents)
    fixed, flags = env.repair(agents, act["pairing"])
    assert np.array_equal(fixed, act["pairing"]) and not flags.any()


def shadow_actions(shadow, names):
    """Valid actions of every agent, each from the nearest policy at its
    turn in a batched twin of the env."""
    acts = {}
    for k in range(shadow.num_agents):
        agent = int(shadow.order()[0, k])
        a = gamatr.policies.nearest.act(shadow, agent)
        shadow.submit(agent, **a)
        acts[names[agent]] = {"pairing": a["pairing"][0],
                              "velocity": a["velocity"][0],
                              "power_option": int(a["power_option"][0]),
                              "bandwidth_option": int(a["bandwidth_option"][0])}
    return acts


def test_parallel_steps_equal_the_batched_env_and_end_in_truncation():
    T = 15
    env = ParallelEnv("paper-3x9", seed=4, T_max=T, random_order=True)
    shadow = gamatr.make("paper-3x9", num_envs=1, seed=4, T_max=T,
                         random_order=True)
    obs, infos = env.reset(seed=4)
    shadow.reset(seed=4)
    assert set(obs) == set(env.possible_agents) == {"uav_0", "uav_1", "uav_2"}
    for t in range(T):
        assert env.agents == env.possible_agents
        for a, o in obs.items():
            assert o["observation"].shape == (env.unwrapped_env().obs_dim,)
            assert o["action_mask"]["pairing"].shape == (9,)
            assert infos[a]["min_count"] <= infos[a]["max_count"]
        acts = shadow_actions(shadow, env.possible_agents)
        want, dones = shadow.advance()
        obs, rew, term, trunc, infos = env.step(acts)
        assert rew == {"uav_%d" % i: want[0, i] for i in range(3)}
        assert not any(term.values())
        assert all(v == (t == T - 1) for v in trunc.values())
        assert not any(i["repaired"] for i in infos.values())
    assert env.agents == []
    with pytest.raises(RuntimeError):
        env.step(acts)


def test_masked_samples_in_the_parallel_api_never_raise():
    for scenario in ("paper-2x8", "paper-4x16"):
        env = ParallelEnv(scenario, seed=9, T_max=25)
        obs, infos = env.reset(seed=9)
        rng = np.random.default_rng(2)
        steps = repaired = 0
        while env.agents:
            acts = {a: gamatr.spaces.sample(env.action_space(a),
                                            obs[a]["action_mask"], rng)
                    for a in env.agents}
            obs, rew, term, trunc, infos = env.step(acts)
            assert all(np.isfinite(r) for r in rew.values())
            repaired += sum(i["repaired"] for i in infos.values())
            steps += 1
        assert steps == 25 and repaired > 0
    strict = ParallelEnv("paper-2x8", seed=9, T_max=5, repair=False)
    strict.reset()
    bad = {"pairing": np.ones(8, dtype=np.uint8), "velocity": np.zeros(3),
           "power_option": 1, "bandwidth_option": 1}
    with pytest.raises(ValueError, match="pairing"):
        strict.step({a: bad for a in strict.agents})
    with pytest.raises(ValueError, match="no action for uav_1"):
        strict.step({"uav_0": bad})


def test_the_batched_parallel_env_and_its_seeds():
    K = 5
    env = BatchParallelEnv("paper-2x8", num_envs=K, seed=3, T_max=8)
    obs, infos = env.reset(seed=3)
    assert obs["uav_0"]["observation"].shape[0] == K
    assert obs["uav_1"]["action_mask"]["pairing"].shape == (K, 8)
    assert obs["uav_1"]["action_mask"]["power_option"].shape == (K, 4)
    assert env.state().shape == (K, 3 * 2 + 2 * 8)
    first = {a: o["observation"].copy() for a, o in obs.items()}
    rng = np.random.default_rng(0)
    while env.agents:
        acts = {a: {"pairing": rng.integers(0, 2, (K, 8)),
                    "velocity": rng.uniform(-1, 1, (K, 3)),
                    "power_option": rng.integers(1, 5, K),
                    "bandwidth_option": rng.integers(1, 5, K)}
                for a in env.agents}
        obs, rew, term, trunc, infos = env.step(acts)
        assert rew["uav_0"].shape == (K,) and infos["uav_0"]["repaired"].shape == (K,)
    again, _ = env.reset(seed=3)
    other, _ = env.reset(seed=4)
    for a in first:
        assert np.array_equal(again[a]["observation"], first[a])
        assert not np.array_equal(other[a]["observation"], first[a])


def test_spaces_are_the_same_object_on_every_call():
    env = ParallelEnv("paper-2x8", seed=1)
    assert env.action_space("uav_0") is env.action_space("uav_1")
    assert env.observation_space("uav_0") is env.observation_space("uav_0")
    if not gamatr.spaces.have_gymnasium():
        space = env.action_space("uav_0")
        assert space["type"] == "Dict"
        assert space["spaces"]["power_option"]["start"] == 1


FAKE_GYMNASIUM = {
    "gymnasium/__init__.py": "from . import spaces\n",
    # Gymnasium's constructors, as documented, recording their arguments.
    "gymnasium/spaces.py": textwrap.dedent('''
        class Space:
            def __init__(self, **kw):
                self.kw = kw
        class Box(Space):
            def __init__(self, low, high, shape=None, dtype=None):
                super().__init__(low=low, high=high, shape=shape, dtype=dtype)
        class MultiBinary(Space):
            def __init__(self, n):
                super().__init__(n=n)
        class Discrete(Space):
            def __init__(self, n, start=0):
                super().__init__(n=n, start=start)
        class Dict(Space):
            def __init__(self, spaces):
                super().__init__(spaces=spaces)
    '''),
}


def test_with_gymnasium_importable_the_spaces_are_its_objects(tmp_path):
    """Gymnasium is not in Debian 12: a stand-in package with its
    constructors' signatures checks that gamatr builds real space objects
    when the import succeeds."""
    for rel, text in FAKE_GYMNASIUM.items():
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    code = textwrap.dedent('''
        import gamatr, gymnasium, numpy as np
        env = gamatr.make("paper-3x9", num_envs=2)
        a, o = env.action_space, env.observation_space
        assert gamatr.spaces.have_gymnasium()
        assert isinstance(a, gymnasium.spaces.Dict)
        sp = a.kw["spaces"]
        assert sp["pairing"].kw == {"n": 9}
        assert sp["power_option"].kw == {"n": 4, "start": 1}
        assert sp["velocity"].kw["shape"] == (3,)
        assert isinstance(o, gymnasium.spaces.Box)
        assert o.kw["shape"] == (env.obs_dim,) and o.kw["dtype"] == np.float32
        assert env.action_space is a
        print("ok")
    ''')
    path = os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True,
                         text=True, env=dict(os.environ, PYTHONPATH=path))
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
