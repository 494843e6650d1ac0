"""The observation and action spaces, and the action mask a space samples
from.

When `gymnasium` is importable the spaces are `gymnasium.spaces` objects
(Box, MultiBinary, Discrete, Dict); otherwise plain dicts with Gymnasium's
field names (type, shape, dtype, low, high, n, start, spaces). Neither
gymnasium nor pettingzoo is a dependency. Each env builds its spaces once,
so every call returns the same object.

The action mask has the form a Dict space's sample(mask=...) takes, one
entry per subspace: "pairing" an int8 [N] array with 2 where the GU may be
taken (the sampler draws it) and 0 where it may not (the sampler leaves it
0); "velocity" None (a Box takes no mask); "power_option" and
"bandwidth_option" int8 [4] arrays of ones. A pairing sampled this way
respects the mask but not the bounds on how many GUs to take (min_count,
max_count); the wrappers repair it (Env.repair: the rule) and say so in
the info ("repaired"). sample() here draws the same way without
gymnasium.
"""

import numpy as np

try:  # optional: real spaces when gymnasium is there
    import gymnasium as _gym
except ImportError:  # pragma: no cover - depends on the machine
    _gym = None

NUM_OPTIONS = 4  # power and bandwidth options 1..4 (lib/env/env.h)


def have_gymnasium():
    return _gym is not None


def box(shape, low, high, dtype):
    if _gym is not None:
        return _gym.spaces.Box(low=low, high=high, shape=tuple(shape),
                               dtype=np.dtype(dtype))
    return {"type": "Box", "shape": tuple(shape), "dtype": dtype,
            "low": low, "high": high}


def observation_space(obs_dim):
    # Every field is scaled to about [-1, 1] (lib/env/env.h, ObsLayout).
    return box((obs_dim,), -1.0, 1.0, "float32")


def action_space(num_gus):
    if _gym is not None:
        s = _gym.spaces
        return s.Dict({
            "pairing": s.MultiBinary(num_gus),
            "velocity": s.Box(low=-1.0, high=1.0, shape=(3,),
                              dtype=np.float64),
            "power_option": s.Discrete(NUM_OPTIONS, start=1),
            "bandwidth_option": s.Discrete(NUM_OPTIONS, start=1),
        })
    return {"type": "Dict", "spaces": {
        "pairing": {"type": "MultiBinary", "n": num_gus,
                    "shape": (num_gus,), "dtype": "int8"},
        "velocity": box((3,), -1.0, 1.0, "float64"),
        "power_option": {"type": "Discrete", "n": NUM_OPTIONS, "start": 1,
                         "shape": (), "dtype": "int64"},
        "bandwidth_option": {"type": "Discrete", "n": NUM_OPTIONS,
                             "start": 1, "shape": (), "dtype": "int64"},
    }}


def action_mask(allowed):
    """The mask of one agent's turn from its allowed GUs (0/1 [N], or
    [K, N] for K envs: every entry then has the leading K)."""
    allowed = np.asarray(allowed)
    ones = np.ones(allowed.shape[:-1] + (NUM_OPTIONS,), dtype=np.int8)
    return {"pairing": np.where(allowed != 0, 2, 0).astype(np.int8),
            "velocity": None, "power_option": ones,
            "bandwidth_option": ones.copy()}


def sample(space, mask, rng):
    """An action drawn from `space` under `mask` as gymnasium's Dict.sample
    draws it (pairing entries 2 at random, the rest as the mask says;
    velocity uniform in [-1, 1]; options uniform among the allowed), with a
    numpy Generator, for the plain-dict spaces. With gymnasium's spaces use
    space.sample(mask=mask)."""
    n = len(mask["pairing"])
    pm = np.asarray(mask["pairing"])
    pairing = np.where(pm == 2, rng.integers(0, 2, n), pm).astype(np.int8)

    def option(m):
        return int(1 + rng.choice(np.flatnonzero(np.asarray(m) != 0)))
    return {"pairing": pairing, "velocity": rng.uniform(-1.0, 1.0, 3),
            "power_option": option(mask["power_option"]),
            "bandwidth_option": option(mask["bandwidth_option"])}


class AgentsAndSpaces:
    """What both wrappers (gamatr.aec, gamatr.parallel) answer alike, from
    their batched Env (self._env) and agent lists."""

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    def observation_space(self, agent):
        return self._env.observation_space

    def action_space(self, agent):
        return self._env.action_space

    def unwrapped_env(self):
        """The batched Env underneath."""
        return self._env
