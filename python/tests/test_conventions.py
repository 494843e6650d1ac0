"""What PettingZoo's API test and Gymnasium's env checker check, checked
here without either installed: reset and seed determinism, the dict keys
equal to the live agents, last() reward equal to the accumulated reward,
agents leaving after truncation and never returning, observations inside
their space with its dtype, masked random actions accepted, the same space
object on every call. Over all three presets, in the AEC and the parallel
API, 10,000 steps of each with a random agent sampling its space under the
mask (10,000 agent turns in the AEC API, 10,000 calls of step() in the
parallel one)."""
import numpy as np
import pytest

import gamatr
from gamatr.aec import AECEnv
from gamatr.parallel import ParallelEnv

PRESETS = ["paper-2x8", "paper-3x9", "paper-4x16"]
T = 50


def space_bounds(space):
    if gamatr.spaces.have_gymnasium():
        return space.low, space.high, space.dtype, space.shape
    return space["low"], space["high"], np.dtype(space["dtype"]), space["shape"]


def check_obs(obs, space):
    low, high, dtype, shape = space_bounds(space)
    o = obs["observation"]
    assert o.dtype == dtype and o.shape == tuple(shape)
    assert np.all(o >= low) and np.all(o <= high), (o.min(), o.max())


def sample(env, agent, obs, rng):
    space = env.action_space(agent)
    if gamatr.spaces.have_gymnasium():
        return space.sample(mask=obs["action_mask"])
    return gamatr.spaces.sample(space, obs["action_mask"], rng)


@pytest.mark.parametrize("preset", PRESETS)
def test_aec_conventions_over_10000_steps(preset):
    env = AECEnv(preset, seed=11, T_max=T, random_order=True)
    rng = np.random.default_rng(3)
    assert env.observation_space("uav_0") is env.observation_space("uav_0")
    assert env.action_space("uav_0") is env.action_space("uav_1")
    steps, episodes = 0, 0
    while steps < 10000:
        env.reset(seed=11 + episodes)
        episodes += 1
        gone = set()
        turns = 0
        acc = {a: 0.0 for a in env.possible_agents}
        for agent in env.agent_iter():
            assert agent in env.agents and agent not in gone
            for d in (env.rewards, env.terminations, env.truncations,
                      env.infos):
                assert set(d) == set(env.agents)
            obs, reward, termination, truncation, info = env.last()
            # last() gives what the agent got since it last acted.
            assert reward == pytest.approx(acc[agent])
            if termination or truncation:
                env.step(None)
                gone.add(agent)
                assert agent not in env.agents
                continue
            check_obs(obs, env.observation_space(agent))
            env.step(sample(env, agent, obs, rng))
            steps += 1
            turns += 1
            acc[agent] = 0.0
            # Rewards land when the last agent of a step has acted.
            if turns % env.max_num_agents == 0:
                for a in acc:
                    acc[a] += env.rewards[a]
        assert env.agents == [] and gone == set(env.possible_agents)
    assert steps >= 10000


@pytest.mark.parametrize("preset", PRESETS)
def test_parallel_conventions_over_10000_steps(preset):
    env = ParallelEnv(preset, seed=13, T_max=T)
    rng = np.random.default_rng(4)
    steps, episode = 0, 0
    while steps < 10000:
        obs, infos = env.reset(seed=13 + episode)
        again, _ = env.reset(seed=13 + episode)
        for a in obs:  # the same seed, the same first observations
            assert np.array_equal(obs[a]["observation"],
                                  again[a]["observation"])
        episode += 1
        left = []
        while env.agents:
            live = list(env.agents)
            assert set(obs) == set(infos) == set(live)
            for a in live:
                check_obs(obs[a], env.observation_space(a))
            acts = {a: sample(env, a, obs[a], rng) for a in live}
            obs, rew, term, trunc, infos = env.step(acts)
            steps += 1  # one parallel step: every live agent acts
            for d in (rew, term, trunc, infos):
                assert set(d) == set(live)
            assert all(isinstance(r, float) and np.isfinite(r)
                       for r in rew.values())
            if any(trunc.values()):
                assert all(trunc.values()) and env.agents == []
                left = live
        assert set(left) == set(env.possible_agents)
        with pytest.raises(RuntimeError):
            env.step(acts)  # no one is left to act
    assert steps >= 10000
