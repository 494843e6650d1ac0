"""PettingZoo's parallel API over the batched env, without depending on
PettingZoo (its ParallelEnv is the base class when pettingzoo is
importable):

    env = gamatr.parallel.ParallelEnv("paper-2x8", seed=1, T_max=200)
    observations, infos = env.reset(seed=1)
    while env.agents:
        actions = {a: policy(observations[a], infos[a]) for a in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

Every agent's observation and mask are those at the start of the step,
before anyone acts (the parallel API has no turns). Inside step() the
agents act in the step's pairing order, each one's pairing repaired against
its mask at its turn, where the GUs earlier agents took are gone (Env.repair:
the rule; infos[agent]["repaired"] says whether it changed; repair=False
raises ValueError instead). An action may also be a callable f(env,
agents), called at the agent's turn with the batched Env and the agents
due, returning what Env.submit takes (e.g. a trained policy's or a built-in
policy's act): turn-based policies then act on the state at their turn, as
the trainer plays them. Observations, masks and infos have the form of
gamatr.aec.AECEnv's. Episodes end by the time limit (T_max): every agent is
truncated at once and `agents` empties.

BatchParallelEnv is the same over K envs stepped together: every value per
agent carries a leading K dimension (observations [K, obs_dim], masks and
pairings [K, N], velocities [K, 3], options, rewards and flags [K]).
"""

import numpy as np

from . import Env
from . import spaces as _spaces

try:  # optional: PettingZoo's base class when it is there
    from pettingzoo import ParallelEnv as _Base
except ImportError:  # pragma: no cover - depends on the machine
    _Base = object


class BatchParallelEnv(_spaces.AgentsAndSpaces, _Base):
    metadata = {"name": "gamatr_parallel_v0"}

    def __init__(self, scenario="paper-2x8", num_envs=1, seed=1, repair=True,
                 **params):
        self._env = Env(scenario, num_envs=num_envs, seed=seed, **params)
        self._repair = bool(repair)
        self.possible_agents = ["uav_%d" % i
                                for i in range(self._env.num_agents)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents = []

    num_envs = property(lambda self: self._env.num_envs)

    def reset(self, seed=None, options=None):
        """Starts the next episode in every env (with `seed`, reseeded as
        Env.reset(seed=...) does) -> (observations, infos)."""
        self._env.reset(seed=seed)
        self.agents = list(self.possible_agents)
        self._repaired = {a: np.zeros(self.num_envs, dtype=bool)
                          for a in self.agents}
        return self._observe_all()

    def _observe_all(self):
        """Every agent's observation, mask and counts at the start of the
        step, as if no agent had acted yet (copies)."""
        o = self._env._env.observe_all()
        m = self._env._env.masks_at_start()
        obs, infos = {}, {}
        for a in self.agents:
            i = self._index[a]
            allowed = m["allowed"][:, i].astype(np.int8)
            obs[a] = {"observation": o[:, i],
                      "action_mask": _spaces.action_mask(allowed)}
            infos[a] = {"allowed": allowed,
                        "min_count": m["min_count"][:, i].copy(),
                        "max_count": m["max_count"][:, i].copy(),
                        "repaired": self._repaired[a].copy()}
        return obs, infos

    def step(self, actions):
        """Every agent's action -> (observations, rewards, terminations,
        truncations, infos), each a dict by agent."""
        if not self.agents:
            raise RuntimeError("step: the episode is over; reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError("step: no action for %s" % ", ".join(missing))
        K = self.num_envs
        order = np.array(self._env.order())
        stacked = None  # the array actions as [M, K, ...], when first needed
        for k in range(self._env.num_agents):
            agents = order[:, k]
            # The masks at this turn (the GUs taken before it excluded): the
            # repair and the check use these, not those of the step's start.
            self._env.mask(agents)
            names = {self.possible_agents[int(a)] for a in agents}
            fns = {id(actions[n]): actions[n] for n in names
                   if callable(actions[n])}
            if fns:
                if len(fns) != 1 or any(not callable(actions[n])
                                        for n in names):
                    raise ValueError(
                        "step: at one order position the envs hold agents "
                        "%s; a callable action there must be the same "
                        "callable for all of them" % sorted(names))
                act = next(iter(fns.values()))(self._env, agents)
                pairing = np.asarray(act["pairing"], dtype=np.uint8)
                velocity = np.asarray(act["velocity"], dtype=np.float64)
                power = np.asarray(act["power_option"], dtype=np.int64)
                band = np.asarray(act["bandwidth_option"], dtype=np.int64)
            elif K == 1:  # one env: its agent's action as it is
                act = actions[self.possible_agents[int(agents[0])]]
                pairing = np.asarray(act["pairing"], dtype=np.uint8)
                velocity = np.asarray(act["velocity"], dtype=np.float64)
                power = np.asarray(act["power_option"], dtype=np.int64)
                band = np.asarray(act["bandwidth_option"], dtype=np.int64)
            else:
                if stacked is None:
                    stacked = self._stack(actions)
                rows = np.arange(K)
                pairing = stacked["pairing"][agents, rows]
                velocity = stacked["velocity"][agents, rows]
                power = stacked["power_option"][agents, rows]
                band = stacked["bandwidth_option"][agents, rows]
            flags = self._env.submit(agents, pairing, velocity, power, band,
                                     repair=self._repair)
            if flags is not None:
                for e in range(K):
                    self._repaired[self.possible_agents[int(agents[e])]][e] = \
                        flags[e]
        rewards, dones = self._env.advance()
        rew = {a: np.array(rewards[:, self._index[a]]) for a in self.agents}
        done = np.array(dones, dtype=bool)
        term = {a: np.zeros(K, dtype=bool) for a in self.agents}
        trunc = {a: done.copy() for a in self.agents}
        if done.all():
            obs = {a: None for a in self.agents}
            infos = {a: {"repaired": self._repaired[a].copy()}
                     for a in self.agents}
            self.agents = []
            return obs, rew, term, trunc, infos
        obs, infos = self._observe_all()
        return obs, rew, term, trunc, infos

    def _stack(self, actions):
        """Every agent's array actions as [M, K, ...] per field (an agent
        with a callable action gets zeros: it is never read)."""
        K, N = self.num_envs, self._env.num_gus
        fields = {"pairing": ((N,), np.uint8), "velocity": ((3,), np.float64),
                  "power_option": ((), np.int64),
                  "bandwidth_option": ((), np.int64)}
        out = {}
        for f, (shape, dtype) in fields.items():
            rows = []
            for a in self.possible_agents:
                act = actions.get(a)
                if act is None or callable(act):
                    rows.append(np.zeros((K,) + shape, dtype=dtype))
                    continue
                v = np.asarray(act[f], dtype=dtype)
                if v.shape != (K,) + shape:
                    raise ValueError("step: %s's %s has shape %s, want %s" %
                                     (a, f, v.shape, (K,) + shape))
                rows.append(v)
            out[f] = np.stack(rows)
        return out

    def close(self):
        pass

    def render(self):
        return None

    def state(self):
        """The whole world of every env: UAV positions [K, M, 3] and GU
        positions [K, N, 2], concatenated per env into [K, 3M + 2N]."""
        K = self.num_envs
        return np.concatenate([self._env.uav_positions().reshape(K, -1),
                               self._env.gu_positions().reshape(K, -1)],
                              axis=1)


class ParallelEnv(BatchParallelEnv):
    """One env (K = 1): values per agent without the leading K dimension;
    rewards are floats and the flags bools."""

    def __init__(self, scenario="paper-2x8", seed=1, repair=True, **params):
        super().__init__(scenario, num_envs=1, seed=seed, repair=repair,
                         **params)

    def reset(self, seed=None, options=None):
        obs, infos = super().reset(seed=seed, options=options)
        return self._one(obs), self._one_info(infos)

    def step(self, actions):
        batched = {a: (act if callable(act) else
                       {k: [v] for k, v in act.items()})
                   for a, act in actions.items()}
        obs, rew, term, trunc, infos = super().step(batched)
        return (self._one(obs), {a: float(r[0]) for a, r in rew.items()},
                {a: bool(t[0]) for a, t in term.items()},
                {a: bool(t[0]) for a, t in trunc.items()},
                self._one_info(infos))

    def _one(self, obs):
        out = {}
        for a, o in obs.items():
            if o is None:
                out[a] = None
                continue
            out[a] = {"observation": o["observation"][0],
                      "action_mask": {k: None if v is None else v[0]
                                      for k, v in o["action_mask"].items()}}
        return out

    def _one_info(self, infos):
        one = {"allowed": lambda v: v[0], "min_count": lambda v: int(v[0]),
               "max_count": lambda v: int(v[0]),
               "repaired": lambda v: bool(v[0])}
        return {a: {k: one[k](v) for k, v in info.items()}
                for a, info in infos.items()}

    def state(self):
        return super().state()[0]
