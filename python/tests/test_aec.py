"""The AEC wrapper: PettingZoo's turn protocol over one env."""
import numpy as np

import gamatr
from gamatr.aec import AECEnv


def random_action(rng, obs, info, num_gus):
    """A uniformly random feasible action from the mask and the counts."""
    allowed = np.flatnonzero(info["allowed"])
    count = rng.integers(info["min_count"], info["max_count"] + 1)
    pairing = np.zeros(num_gus, dtype=np.uint8)
    pairing[rng.choice(allowed, size=count, replace=False)] = 1
    return {"pairing": pairing, "velocity": rng.uniform(-1, 1, 3),
            "power_option": int(rng.integers(1, 5)),
            "bandwidth_option": int(rng.integers(1, 5))}


def test_a_random_episode_keeps_every_mask():
    T = 50
    env = AECEnv("paper-3x9", seed=4, T_max=T, random_order=True)
    env.reset()
    rng = np.random.default_rng(0)
    turns, dead, total = 0, 0, {a: 0.0 for a in env.possible_agents}
    taken_in_step = []
    for agent in env.agent_iter():
        obs, reward, termination, truncation, info = env.last()
        total[agent] += reward
        if termination or truncation:
            dead += 1
            env.step(None)
            continue
        mask = info["allowed"]
        assert np.array_equal(obs["action_mask"]["pairing"],
                              np.where(mask != 0, 2, 0))
        # Earlier agents' GUs of this step are masked out.
        for prev in taken_in_step:
            assert not (mask & prev).any()
        action = random_action(rng, obs, info, 9)
        assert (action["pairing"] <= mask).all()
        assert info["min_count"] <= action["pairing"].sum() <= info["max_count"]
        env.step(action)
        taken_in_step.append(action["pairing"])
        if len(taken_in_step) == 3:
            # Every GU is served by exactly one UAV.
            assert (np.sum(taken_in_step, axis=0) == 1).all()
            taken_in_step = []
        turns += 1
    assert turns == 3 * T and dead == 3 and env.agents == []
    assert all(np.isfinite(v) and v > 0 for v in total.values())


def test_step_all_equals_the_turns_and_the_batched_env():
    T = 20
    a = AECEnv("paper-2x8", seed=7, T_max=T)
    b = AECEnv("paper-2x8", seed=7, T_max=T)
    batched = gamatr.make("paper-2x8", num_envs=1, seed=7, T_max=T)
    a.reset()
    b.reset()
    batched.reset()
    pol = gamatr.policies.nearest
    for t in range(T):
        acts = {}
        for k in range(2):
            agent = int(batched.order()[0, k])
            act = pol.act(batched, agent)
            batched.submit(agent, **act)
            acts["uav_%d" % agent] = {
                "pairing": act["pairing"][0], "velocity": act["velocity"][0],
                "power_option": int(act["power_option"][0]),
                "bandwidth_option": int(act["bandwidth_option"][0])}
        want, dones = batched.advance()
        got, done = a.step_all(acts)
        for agent in b.agent_iter(2):
            b.step(acts[agent])
        assert got == {"uav_0": want[0, 0], "uav_1": want[0, 1]}
        assert b.rewards == got
        assert done == bool(dones[0]) == (t == T - 1)


def test_reset_seed_gives_the_same_episode():
    def first_steps(env, seed):
        env.reset(seed=seed)
        rng = np.random.default_rng(0)
        obs_seen = []
        for _ in range(6):
            agent = env.agent_selection
            obs, _, _, _, info = env.last()
            obs_seen.append(obs["observation"].copy())
            env.step(random_action(rng, obs, info, 8))
        return np.concatenate(obs_seen)

    env = AECEnv("paper-2x8", seed=1, T_max=10)
    a = first_steps(env, 1)
    b = first_steps(env, 2)
    assert np.array_equal(first_steps(env, 1), a)
    assert not np.array_equal(a, b)


def test_the_example_runs():
    import ast
    import os
    import subprocess
    import sys
    from conftest import SOURCE_DIR
    out = subprocess.run(
        [sys.executable, str(SOURCE_DIR / "examples" / "random_agent.py")],
        check=True, capture_output=True, text=True, env=dict(os.environ))
    totals = ast.literal_eval(out.stdout.strip())
    assert set(totals) == {"uav_0", "uav_1"}
    assert all(v > 0 for v in totals.values())


def test_a_masked_random_sample_never_raises_and_repairs_are_flagged():
    """A generic agent: sample the action space under the mask, every turn
    of whole episodes of every scenario; the wrapper repairs the count."""
    for scenario, M, N in (("paper-2x8", 2, 8), ("paper-3x9", 3, 9),
                           ("paper-4x16", 4, 16)):
        env = AECEnv(scenario, seed=3, T_max=30, random_order=True)
        env.reset(seed=3)
        rng = np.random.default_rng(1)
        repaired = turns = 0
        taken = []
        for agent in env.agent_iter():
            obs, _, termination, truncation, info = env.last()
            if termination or truncation:
                env.step(None)
                continue
            space = env.action_space(agent)
            action = gamatr.spaces.sample(space, obs["action_mask"], rng)
            assert (action["pairing"] <= info["allowed"]).all()
            env.step(action)
            repaired += env.infos[agent]["repaired"]
            turns += 1
            taken.append(env.infos[agent])
        assert turns == M * 30
        # Half the GUs at random is often out of the bounds: repairs happen.
        assert 0 < repaired < turns, (scenario, repaired, turns)
    with_raise = AECEnv("paper-2x8", seed=3, T_max=5, repair=False)
    with_raise.reset()
    obs, _, _, _, info = with_raise.last()
    bad = {"pairing": np.ones(8, dtype=np.uint8), "velocity": np.zeros(3),
           "power_option": 1, "bandwidth_option": 1}
    try:
        with_raise.step(bad)
        raise AssertionError("an out-of-bounds pairing did not raise")
    except ValueError as e:
        assert "pairing" in str(e)
