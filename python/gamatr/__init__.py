"""gamatr: the UAV-BS environment of GA-MATR (C++, batched) from Python.

    import gamatr
    env = gamatr.make("paper-2x8", num_envs=64, seed=1, T_max=200)
    env.reset()
    for k in range(env.num_agents):          # one step: agents in turn
        agents = env.order()[:, k]           # the agent due at k, per env
        mask = env.mask(agents)              # allowed [K, N], min/max [K]
        obs = env.observe(agents)            # [K, obs_dim] float32
        env.submit(agents, **gamatr.policies.nearest.act(env, agents))
    rewards, dones = env.advance()           # [K, M] float64, [K] bool

Every EnvParams field (docs: lib/env/params.h) is a keyword of make(); a
bad keyword or value raises ValueError naming the field.

Views and their lifetime: observe(), mask(), advance() and order() return
numpy views of buffers the Env allocated once, not copies. The view that
observe() or mask() returned at order position k holds until position k is
observed (or masked) again, at the next step; the rewards and dones of
advance() until the next advance(); order() until the next order(). Copy
(numpy.copy) what must outlive that. A view keeps its Env alive.

gamatr.aec.AECEnv is a PettingZoo-style AEC wrapper of one env;
gamatr.policies holds the built-in policies; gamatr.eval() evaluates one
reward case as `gamatr-env eval` does.
"""

import json as _json

from . import _gamatr
from . import spaces as _spaces

__all__ = ["make", "Env", "eval", "presets", "param_keys", "policies", "aec"]


class Env:
    """K independent worlds stepped together (lib/env/env.h, BatchEnv).

    One Env must not be used from two threads at once; observe() and
    advance() release the GIL while they step the envs, so distinct Envs may
    step in parallel threads. See the module docstring for the turn
    structure and the lifetime of the arrays it returns.
    """

    def __init__(self, scenario="paper-2x8", num_envs=1, seed=1, **params):
        self._env = _gamatr.Env(scenario, int(num_envs), int(seed), params)
        self.scenario = scenario
        self.observation_space = _spaces.observation_space(self.obs_dim)
        self.action_space = _spaces.action_space(self.num_gus)

    num_envs = property(lambda self: self._env.num_envs)
    num_agents = property(lambda self: self._env.num_agents)
    num_gus = property(lambda self: self._env.num_gus)
    obs_dim = property(lambda self: self._env.obs_dim)
    seed = property(lambda self: self._env.seed)

    def params(self):
        """Every parameter as {key: text}, as the C++ side resolved it."""
        out = {}
        for line in self._env.describe().splitlines():
            k, _, v = line.partition("=")
            out[k] = v
        return out

    def reset(self, envs=None, seed=None):
        """Starts the next episode (0 at the first call) in `envs` (all).

        With `seed`, every env starts again as if the Env were built with
        that seed: episode 0 in each, env e's draws from (seed, e, episode),
        so the same seed gives the same episodes bit for bit and another
        seed other ones. A seed reseeds the whole batch, so it takes no
        `envs`. Without one, the episodes continue the current stream.
        """
        if seed is not None:
            if envs is not None:
                raise ValueError("reset: seed reseeds every env; give no envs")
            self._env.reseed(int(seed))
            return
        self._env.reset([] if envs is None else [int(e) for e in envs])

    def order(self):
        """[K, M] int32: the agent at each order position of this step."""
        return self._env.order()

    def mask(self, agents):
        """The pairing masks of `agents` (an int, or K ints: the agent due
        in each env): {"allowed": [K, N] uint8, "min_count": [K],
        "max_count": [K]} (int32)."""
        return self._env.mask(agents)

    def observe(self, agents):
        """[K, obs_dim] float32: the observations of `agents` now."""
        return self._env.observe(agents)

    def submit(self, agents, pairing, velocity, power_option, bandwidth_option):
        """Records the actions of `agents`: pairing [K, N] of 0/1, velocity
        [K, 3] in [-1, 1] (clipped), power_option and bandwidth_option [K]
        in 1..4. Everything is checked before any env changes."""
        self._env.submit(agents, pairing, velocity, power_option,
                         bandwidth_option)

    def advance(self):
        """Ends the step in every env once every agent submitted: returns
        (rewards [K, M] float64, dones [K] bool)."""
        return self._env.advance()

    def episodes(self):
        return self._env.episodes()

    def steps(self):
        return self._env.steps()

    def uav_positions(self):
        """[K, M, 3] float64 (a copy)."""
        return self._env.uav_positions()

    def gu_positions(self):
        """[K, N, 2] float64 (a copy)."""
        return self._env.gu_positions()

    def last_rates(self):
        """[K, N] float64: every GU's rate (Mbit/s) at the last advance."""
        return self._env.last_rates()


def make(scenario="paper-2x8", num_envs=1, seed=1, **params):
    """An Env of `num_envs` worlds of the preset `scenario` with the
    EnvParams fields in `params` overridden (ValueError naming a bad one)."""
    return Env(scenario, num_envs=num_envs, seed=seed, **params)


def eval(case):
    """One reward case (a dict, the JSON of `gamatr-env eval`) -> its result
    dict {"rates_mbps": [[...] per UAV], "reward": [...]}."""
    return _json.loads(_gamatr.eval_json(_json.dumps(case)))


def presets():
    return list(_gamatr.preset_names())


def param_keys():
    return list(_gamatr.param_keys())


from . import policies  # noqa: E402
from . import aec  # noqa: E402
