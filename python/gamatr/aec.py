"""PettingZoo's AEC API over one env (agents act in turns), without
depending on PettingZoo (its AECEnv is the base class when pettingzoo is
importable):

    env = gamatr.aec.AECEnv("paper-2x8", seed=1, T_max=200)
    env.reset()
    for agent in env.agent_iter():
        obs, reward, termination, truncation, info = env.last()
        action = None if termination or truncation else policy(obs, info)
        env.step(action)

An action is a dict {"pairing": N of 0/1, "velocity": 3 floats,
"power_option": 1..4, "bandwidth_option": 1..4}. The observation is a dict
{"observation": float32 [obs_dim], "action_mask": the mask the action
space samples from (gamatr.spaces.action_mask: a dict of one mask per
subspace)}; the info holds "allowed" (int8 [N], the GUs the agent may take)
and "min_count" and "max_count", the bounds on how many it must take. A
pairing outside them is repaired (gamatr.Env.repair: the rule) and the
agent's next info says "repaired": True; with repair=False it raises
ValueError instead. So an agent that samples its action space with the
mask never raises. Episodes end by the time limit (T_max), so they end
in truncation; each agent then steps once with None and leaves `agents`.
Rewards are assigned after the last agent of a step acts; last() returns an
agent's reward accumulated since it last acted.
"""

import numpy as np

from . import Env
from . import spaces as _spaces

try:  # optional: PettingZoo's base class when it is there
    from pettingzoo import AECEnv as _Base
except ImportError:  # pragma: no cover - depends on the machine
    _Base = object


class AECEnv(_spaces.AgentsAndSpaces, _Base):
    metadata = {"name": "gamatr_v0", "is_parallelizable": False}

    def __init__(self, scenario="paper-2x8", seed=1, repair=True, **params):
        self._env = Env(scenario, num_envs=1, seed=seed, **params)
        self._repair = bool(repair)
        self._repaired = {}
        m = self._env.num_agents
        self.possible_agents = ["uav_%d" % i for i in range(m)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents = []
        self.rewards = {}
        self._cumulative_rewards = {}
        self.terminations = {}
        self.truncations = {}
        self.infos = {}
        self.agent_selection = None
        self._obs = {}
        self._pos = 0  # order position of agent_selection in this step

    def reset(self, seed=None, options=None):
        """Starts the next episode. With `seed`, the env is reseeded (as
        Gymnasium and PettingZoo ask): the same seed gives the same episode
        bit for bit, another seed another one. Without, the next episode of
        the current seed."""
        self._env.reset(seed=seed)
        self.agents = list(self.possible_agents)
        self.rewards = {a: 0.0 for a in self.agents}
        self._cumulative_rewards = {a: 0.0 for a in self.agents}
        self.terminations = {a: False for a in self.agents}
        self.truncations = {a: False for a in self.agents}
        self.infos = {a: {} for a in self.agents}
        self._repaired = {}
        self._obs = {}
        self._pos = 0
        self._select()

    def _select(self):
        """Moves agent_selection to the agent due at order position _pos and
        builds its observation, mask and counts."""
        agent = int(self._env.order()[0, self._pos])
        name = self.possible_agents[agent]
        mask = self._env.mask(agent)
        obs = self._env.observe(agent)
        allowed = mask["allowed"][0].astype(np.int8)
        self._obs[name] = {"observation": np.array(obs[0]),
                           "action_mask": _spaces.action_mask(allowed)}
        self.infos[name] = {"allowed": allowed,
                            "min_count": int(mask["min_count"][0]),
                            "max_count": int(mask["max_count"][0]),
                            "repaired": self._repaired.get(name, False)}
        self.agent_selection = name

    def observe(self, agent):
        """The agent's observation at its last turn (None before its first
        turn of the episode)."""
        return self._obs.get(agent)

    def last(self, observe=True):
        a = self.agent_selection
        obs = self.observe(a) if observe else None
        return (obs, self._cumulative_rewards[a], self.terminations[a],
                self.truncations[a], self.infos[a])

    def step(self, action):
        a = self.agent_selection
        if self.terminations[a] or self.truncations[a]:
            if action is not None:
                raise ValueError("step: %s is done; its action must be None" % a)
            self._remove(a)
            return
        if action is None:
            raise ValueError("step: %s's action is None but it is not done" % a)
        agent = self._index[a]
        flags = self._env.submit(
            agent,
            np.asarray(action["pairing"], dtype=np.uint8).reshape(1, -1),
            np.asarray(action["velocity"], dtype=np.float64).reshape(1, 3),
            np.asarray([action["power_option"]], dtype=np.int64),
            np.asarray([action["bandwidth_option"]], dtype=np.int64),
            repair=self._repair)
        self._cumulative_rewards[a] = 0.0
        self._repaired[a] = bool(flags[0]) if flags is not None else False
        self.infos[a] = dict(self.infos[a], repaired=self._repaired[a])
        self._pos += 1
        if self._pos < self._env.num_agents:
            self._select()
            return
        rewards, dones = self._env.advance()
        self.rewards = {n: float(rewards[0, i])
                        for i, n in enumerate(self.possible_agents)}
        for n in self.agents:
            self._cumulative_rewards[n] += self.rewards[n]
        self._pos = 0
        if bool(dones[0]):
            for n in self.agents:
                self.truncations[n] = True
            # The dead steps go in the order of the last step.
            self._dead = [self.possible_agents[int(i)]
                          for i in self._env.order()[0]]
            self.agent_selection = self._dead[0]
        else:
            self._select()

    def _remove(self, a):
        """A done agent's dead step: it leaves `agents` and every dict."""
        self.agents.remove(a)
        for d in (self.rewards, self._cumulative_rewards, self.terminations,
                  self.truncations, self.infos):
            d.pop(a, None)
        self._dead.remove(a)
        if self._dead:
            self.agent_selection = self._dead[0]

    def agent_iter(self, max_iter=2 ** 63):
        i = 0
        while self.agents and i < max_iter:
            yield self.agent_selection
            i += 1

    def step_all(self, actions):
        """One whole step: `actions` maps each agent to its action, or is a
        function (agent, observation, info) -> action; agents act in this
        step's order. Returns (rewards dict, done)."""
        for _ in range(self._env.num_agents):
            a = self.agent_selection
            if self.truncations[a] or self.terminations[a]:
                raise RuntimeError("step_all: the episode is over; reset()")
            act = (actions(a, self._obs[a], self.infos[a]) if callable(actions)
                   else actions[a])
            self.step(act)
        return dict(self.rewards), all(self.truncations.values())

    def close(self):
        pass

    def render(self):
        return None
