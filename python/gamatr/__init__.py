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

gamatr.aec.AECEnv is PettingZoo's AEC API over one env and
gamatr.parallel.ParallelEnv its parallel API (BatchParallelEnv for K envs);
gamatr.spaces describes the spaces and the action mask (gymnasium's spaces
when gymnasium is importable); gamatr.policies holds the built-in policies;
gamatr.eval() evaluates one reward case as `gamatr-env eval` does;
gamatr.load_policy(checkpoint) runs a trained policy and
gamatr.eval_policy() evaluates it as `gamatr-train --evaluate` does.
"""

import json as _json

from . import _gamatr
from . import spaces as _spaces

__all__ = ["make", "Env", "eval", "presets", "param_keys", "policies", "aec",
           "parallel", "spaces", "Policy", "load_policy", "eval_policy"]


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

    def repair(self, agents, pairing):
        """`pairing` [K, N] of 0/1 made to fit the masks of `agents` at this
        turn, by a fixed rule: the GUs the mask does not allow are dropped;
        then, if fewer than min_count are left, the allowed GUs not taken
        are added, nearest to the agent's UAV first; if more than max_count,
        the GUs taken are dropped, farthest first (distances in the
        horizontal plane, ties to the lower GU index). Returns (pairing
        [K, N] uint8, a new array; repaired [K] bool, whether each env's
        pairing changed). A pairing that fits is returned as it is."""
        return self._env.repair(agents, pairing)

    def submit(self, agents, pairing, velocity, power_option, bandwidth_option,
               repair=False):
        """Records the actions of `agents`: pairing [K, N] of 0/1, velocity
        [K, 3] in [-1, 1] (clipped), power_option and bandwidth_option [K]
        in 1..4. Everything is checked before any env changes: a pairing the
        mask does not allow raises ValueError, unless `repair`, which first
        repairs it (see repair()) and returns the repaired [K] flags."""
        flags = None
        if repair:
            pairing, flags = self._env.repair(agents, pairing)
        self._env.submit(agents, pairing, velocity, power_option,
                         bandwidth_option)
        return flags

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

    def last_pairing(self):
        """[K, N] int32: the UAV (0-based) each GU was paired with at the
        last advance, -1 if none (a copy)."""
        return self._env.last_pairing()

    def last_rates(self):
        """[K, N] float64: every GU's rate (Mbit/s) at the last advance."""
        return self._env.last_rates()


def make(scenario="paper-2x8", num_envs=1, seed=1, **params):
    """An Env of `num_envs` worlds of the preset `scenario` with the
    EnvParams fields in `params` overridden (ValueError naming a bad one)."""
    return Env(scenario, num_envs=num_envs, seed=seed, **params)


class Policy:
    """A trained policy: every agent's actor of a checkpoint, run as the
    sims run it (rl::PolicyNet, no LibTorch), from the checkpoint's policy
    file (<checkpoint>.policy, written with every checkpoint)."""

    def __init__(self, path):
        self._p = _gamatr.TrainedPolicy(path)
        self.path = path

    num_agents = property(lambda self: self._p.num_agents)
    algo = property(lambda self: self._p.algo)
    iteration = property(lambda self: self._p.iteration)
    version = property(lambda self: self._p.version)

    def act(self, env, agents, deterministic=False):
        """The actions of `agents` at this turn of `env` (an Env), as
        Env.submit takes them: drawn from the actor with the env's seed and
        counters, as the trainer draws them (the same env, seed and state
        give the same actions), or the distributions' modes."""
        return self._p.act(env._env, agents, bool(deterministic))


def load_policy(path):
    """A Policy from a checkpoint (its policy file, path + ".policy") or
    from a policy file itself. A checkpoint without one (written before
    policy files existed) gets one with `gamatr-train --resume CKPT
    --write-policy`."""
    import os
    p = path if path.endswith(".policy") else path + ".policy"
    if not os.path.exists(p):
        raise FileNotFoundError(
            "%s: no policy file; write one with gamatr-train --resume %s "
            "--write-policy" % (p, path))
    return Policy(p)


def eval_policy(policy, scenario="paper-2x8", seed=1000003, episodes=8,
                deterministic=False, **params):
    """Mean episode reward per agent of `policy` (a Policy or a path) over
    `episodes` whole episodes of `scenario` (EnvParams overrides in
    `params`) with `seed`: the rollout of `gamatr-train --evaluate` (whose
    --eval-seed and --eval-episodes default to 1000003 and 8), so the same
    figures for the same checkpoint, seed and episodes."""
    if not isinstance(policy, Policy):
        policy = load_policy(policy)
    return list(policy._p.evaluate(scenario, params, int(seed),
                                   int(episodes), bool(deterministic)))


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
from . import parallel  # noqa: E402
spaces = _spaces
