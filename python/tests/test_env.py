"""The batched binding against the C++ tool: rollouts, eval, errors, views."""
import json
import subprocess

import numpy as np
import pytest

import gamatr
from conftest import SOURCE_DIR


def python_rollout(scenario, policy, seed, episodes, num_envs, **params):
    """RunRollout (lib/env/policies.cc) through the batched API: episode i
    runs in env i % K as episode number i / K, rewards summed in the same
    order (steps, then envs)."""
    env = gamatr.make(scenario, num_envs=num_envs, seed=seed, **params)
    M, T = env.num_agents, int(env.params()["T_max"])
    pol = gamatr.policies.make(policy)
    sums = [0.0] * M
    done = 0
    while done < episodes:
        active = min(num_envs, episodes - done)
        env.reset()
        for _ in range(T):
            for k in range(M):
                agents = env.order()[:, k]
                env.mask(agents)
                env.observe(agents)
                env.submit(agents, **pol.act(env, agents))
            rewards, dones = env.advance()
            for e in range(active):
                for m in range(M):
                    sums[m] += float(rewards[e, m])
        assert dones.all()
        done += active
    return [s / episodes for s in sums]


def cli_rollout(binary, scenario, policy, seed, episodes, num_envs, sets):
    cmd = [binary, "rollout", "--scenario", scenario, "--policy", policy,
           "--seed", str(seed), "--episodes", str(episodes),
           "--envs", str(num_envs)]
    for k, v in sets.items():
        cmd += ["--set", "%s=%s" % (k, v)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    line = [l for l in out.splitlines()
            if l.startswith("mean_episode_reward_hex:")][0]
    return [float.fromhex(x) for x in line.split()[1:]]


@pytest.mark.parametrize("scenario,policy,sets", [
    ("paper-2x8", "random", {"T_max": 60}),
    ("paper-2x8", "nearest", {"T_max": 60}),
    ("paper-2x8", "greedy", {"T_max": 60}),
    ("paper-3x9", "nearest", {"T_max": 40, "random_order": "true"}),
    ("paper-3x9", "greedy-search", {"T_max": 10}),
    ("paper-4x16", "random", {"T_max": 30, "reward": "system"}),
])
def test_rollout_equals_the_cli_bit_for_bit(gamatr_env_bin, scenario, policy,
                                             sets):
    # 6 episodes over 4 envs: a full round, then a partial one.
    params = {k: (True if v == "true" else v) for k, v in sets.items()}
    got = python_rollout(scenario, policy, 3, 6, 4, **params)
    want = cli_rollout(gamatr_env_bin, scenario, policy, 3, 6, 4, sets)
    assert [x.hex() for x in got] == [x.hex() for x in want]


def eval_cases():
    path = SOURCE_DIR / "tests" / "data" / "eval_cases.jsonl"
    return [json.loads(l) for l in path.read_text().splitlines() if l]


@pytest.mark.parametrize("item", eval_cases(), ids=lambda c: c["name"])
def test_eval_equals_the_cli(gamatr_env_bin, item):
    text = json.dumps(item["case"])
    p = subprocess.run([gamatr_env_bin, "eval"], input=text,
                       capture_output=True, text=True)
    if p.returncode == 0:
        assert gamatr.eval(item["case"]) == json.loads(p.stdout)
    else:
        assert p.returncode == 2
        with pytest.raises(ValueError) as err:
            gamatr.eval(item["case"])
        assert str(err.value) in p.stderr


def test_bad_keywords_raise_value_error_naming_the_field():
    cases = [
        ({"bogus": 1}, "bogus: unknown key"),
        ({"T_max": 0}, "T_max"),
        ({"T_max": 1.5}, "T_max"),
        ({"lambda": "x"}, "lambda"),
        ({"reward": "team"}, "reward: must be paper or system"),
        ({"N": 1}, "N: must be >= M"),
        ({"random_order": [1]}, "random_order: must be a number, bool or string"),
    ]
    for kw, msg in cases:
        with pytest.raises(ValueError) as err:
            gamatr.make("paper-2x8", **kw)
        assert msg in str(err.value), (kw, str(err.value))
    with pytest.raises(ValueError, match="num_envs"):
        gamatr.make("paper-2x8", num_envs=0)
    with pytest.raises(ValueError, match="preset"):
        gamatr.make("paper-9x9")
    with pytest.raises(ValueError, match="policy: unknown 'best'"):
        gamatr.policies.make("best")


def test_bad_actions_name_the_field_and_change_nothing():
    env = gamatr.make("paper-2x8", num_envs=2, seed=1, T_max=5)
    with pytest.raises(RuntimeError, match="reset"):
        env.observe(0)
    env.reset()
    good = gamatr.policies.nearest.act(env, 0)

    def submit(**change):
        a = dict(good)
        a.update(change)
        env.submit(0, **a)

    bad_pairing = good["pairing"].copy()
    bad_pairing[1] = 0  # takes nothing in env 1
    for change, msg in [
        ({"pairing": bad_pairing}, "pairing: .*env 1"),
        ({"pairing": good["pairing"][:, :3]}, r"pairing: shape must be \(2, 8\)"),
        ({"pairing": good["pairing"] * 2}, "pairing: entries must be 0 or 1"),
        ({"pairing": -good["pairing"]}, "pairing: entries must be 0 or 1"),
        ({"velocity": np.full((2, 3), np.nan)}, "velocity: must be finite"),
        ({"velocity": np.zeros((2, 2))}, r"velocity: shape must be \(2, 3\)"),
        ({"power_option": np.array([1, 5])}, "power_option: must be 1-4"),
        ({"bandwidth_option": np.array([0, 1])}, "bandwidth_option: must be 1-4"),
        ({"power_option": np.array([1.5, 2.0])}, "power_option: must be integers"),
        ({"velocity": np.array([["a"] * 3] * 2)}, "velocity: must be numeric"),
    ]:
        with pytest.raises(ValueError, match=msg):
            submit(**change)
    with pytest.raises(ValueError, match="agents: 5 out of range"):
        env.mask(5)
    with pytest.raises(RuntimeError, match="agent 1 is not next in env 0"):
        env.observe(1)
    with pytest.raises(RuntimeError, match="waits for agent 0"):
        env.advance()
    # Nothing was applied: the good actions still go through.
    submit()
    env.submit(1, **gamatr.policies.nearest.act(env, 1))
    rewards, dones = env.advance()
    assert rewards.shape == (2, 2) and not dones.any()


def test_views_hold_until_the_next_advance_and_are_not_copies():
    env = gamatr.make("paper-2x8", num_envs=3, seed=2, T_max=4)
    env.reset()
    obs0 = env.observe(0)
    mask0 = env.mask(0)
    seen_obs, seen_allowed = obs0.copy(), mask0["allowed"].copy()
    env.submit(0, **gamatr.policies.random.act(env, 0))
    env.mask(1)
    env.observe(1)
    env.submit(1, **gamatr.policies.random.act(env, 1))
    rewards, dones = env.advance()
    # Agent 0's views from before the advance still hold its values.
    assert np.array_equal(obs0, seen_obs)
    assert np.array_equal(mask0["allowed"], seen_allowed)
    seen_rewards = rewards.copy()
    # The next step's observe at position 0 rewrites the same buffer.
    obs0_next = env.observe(0)
    assert np.shares_memory(obs0, obs0_next)
    assert not np.array_equal(obs0, seen_obs)
    assert np.array_equal(rewards, seen_rewards)  # until the next advance
    for k in range(2):
        env.mask(k)
        env.submit(k, **gamatr.policies.random.act(env, k))
    rewards2, _ = env.advance()
    assert np.shares_memory(rewards, rewards2)
    assert not np.array_equal(rewards, seen_rewards)
    assert obs0.dtype == np.float32 and obs0.shape == (3, env.obs_dim)
    # A view keeps its env alive.
    del env
    assert np.isfinite(rewards2).all()


def test_spaces_use_gymnasiums_field_names():
    env = gamatr.make("paper-3x9", num_envs=2)
    o = env.observation_space
    assert (o["type"], o["shape"], o["dtype"]) == ("Box", (env.obs_dim,),
                                                    "float32")
    a = env.action_space["spaces"]
    assert a["pairing"]["type"] == "MultiBinary" and a["pairing"]["n"] == 9
    assert (a["power_option"]["n"], a["power_option"]["start"]) == (4, 1)
    assert a["velocity"]["shape"] == (3,)
    assert env.obs_dim == 4 + 6 * 9 + 2 * (4 + 9) + 2


def test_reset_numbers_episodes_per_env():
    env = gamatr.make("paper-2x8", num_envs=3, seed=1, T_max=2)
    env.reset([1])  # envs 0 and 2 play episode 0 as created
    assert list(env.episodes()) == [0, 0, 0]
    env.reset()
    assert list(env.episodes()) == [1, 1, 1]
    env.reset([1])
    assert list(env.episodes()) == [1, 2, 1]
    with pytest.raises(ValueError, match="envs: 3 out of range"):
        env.reset([3])


def play(env, steps, rng_seed=0):
    """Observations of `steps` steps in which every agent pairs the first
    of its allowed GUs it must take (at least one), concatenated."""
    rng = np.random.default_rng(rng_seed)
    out = []
    K, N = env.num_envs, env.num_gus
    for _ in range(steps):
        order = env.order()
        for pos in range(env.num_agents):
            agents = order[:, pos]
            out.append(np.array(env.observe(agents)))
            mask = env.mask(agents)
            pairing = np.zeros((K, N), dtype=np.uint8)
            for e in range(K):
                take = max(1, int(mask["min_count"][e]))
                pairing[e, np.flatnonzero(mask["allowed"][e])[:take]] = 1
            env.submit(agents, pairing, rng.uniform(-1, 1, (K, 3)),
                       np.full(K, 1, dtype=np.int32), np.full(K, 1, dtype=np.int32))
        env.advance()
    return np.concatenate([o.ravel() for o in out])


def test_reset_with_a_seed_reseeds_every_env():
    env = gamatr.make("paper-2x8", num_envs=3, seed=1, T_max=5)
    env.reset(seed=7)
    a = play(env, 4)
    assert list(env.episodes()) == [0, 0, 0]
    env.reset()  # the stream goes on: episode 1, other worlds
    assert list(env.episodes()) == [1, 1, 1]
    b = play(env, 4)
    env.reset(seed=7)  # the same seed: the same episode, bit for bit
    assert list(env.episodes()) == [0, 0, 0]
    assert np.array_equal(play(env, 4), a)
    env.reset(seed=8)
    assert not np.array_equal(play(env, 4), a)
    assert not np.array_equal(a, b)
    # An Env built with seed 7 plays the same episode 0.
    fresh = gamatr.make("paper-2x8", num_envs=3, seed=7, T_max=5)
    fresh.reset()
    assert np.array_equal(play(fresh, 4), a)
    assert env.seed == 8
    with pytest.raises(ValueError, match="seed reseeds every env"):
        env.reset([0], seed=3)


def test_envs_in_parallel_threads_step_as_they_do_alone():
    import threading

    def play(env, out):
        env.reset()
        total = np.zeros(env.num_agents)
        for _ in range(30):
            for k in range(env.num_agents):
                agents = env.order()[:, k]
                env.observe(agents)
                env.submit(agents, **gamatr.policies.nearest.act(env, agents))
            rewards, _ = env.advance()
            total += rewards.sum(axis=0)
        out.append(total)

    alone = []
    play(gamatr.make("paper-3x9", num_envs=64, seed=5, T_max=30), alone)
    outs = [[], []]
    threads = [threading.Thread(target=play, args=(
        gamatr.make("paper-3x9", num_envs=64, seed=5, T_max=30), outs[i]))
        for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for o in outs:
        assert np.array_equal(o[0], alone[0])
