#!/usr/bin/env python3
"""A random agent playing one episode through the AEC wrapper: it samples
its action space under the observation's action mask, as PettingZoo-based
code does (space.sample(mask=...) with gymnasium's spaces, gamatr.spaces.
sample without), and the wrapper repairs a pairing whose count is out of
bounds (info["repaired"]).

    PYTHONPATH=build/python python3 examples/random_agent.py
"""
import numpy as np

import gamatr
from gamatr.aec import AECEnv

env = AECEnv("paper-2x8", seed=1, T_max=200)
env.reset(seed=1)
rng = np.random.default_rng(0)
totals = {agent: 0.0 for agent in env.possible_agents}
for agent in env.agent_iter():
    obs, reward, termination, truncation, info = env.last()
    totals[agent] += reward
    if termination or truncation:
        env.step(None)
        continue
    space = env.action_space(agent)
    if gamatr.spaces.have_gymnasium():
        action = space.sample(mask=obs["action_mask"])
    else:
        action = gamatr.spaces.sample(space, obs["action_mask"], rng)
    env.step(action)
print({agent: round(total, 1) for agent, total in totals.items()})
