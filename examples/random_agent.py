#!/usr/bin/env python3
"""A numpy random policy playing one episode through the AEC wrapper.

    PYTHONPATH=build/python python3 examples/random_agent.py
"""
import numpy as np

from gamatr.aec import AECEnv

env = AECEnv("paper-2x8", seed=1, T_max=200)
env.reset()
rng = np.random.default_rng(0)
totals = {agent: 0.0 for agent in env.possible_agents}
for agent in env.agent_iter():
    obs, reward, termination, truncation, info = env.last()
    totals[agent] += reward
    if termination or truncation:
        env.step(None)
        continue
    allowed = np.flatnonzero(obs["action_mask"])  # the GUs it may take
    count = rng.integers(info["min_count"], info["max_count"] + 1)
    pairing = np.zeros(len(obs["action_mask"]), dtype=np.uint8)
    pairing[rng.choice(allowed, size=count, replace=False)] = 1
    env.step({"pairing": pairing, "velocity": rng.uniform(-1, 1, 3),
              "power_option": int(rng.integers(1, 5)),
              "bandwidth_option": int(rng.integers(1, 5))})
print({agent: round(total, 1) for agent, total in totals.items()})
