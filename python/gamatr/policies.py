"""The built-in policies of lib/env/policies.h (`random`, `nearest`,
`greedy`, `greedy-search`): act(env, agents) returns the actions of the
agents due, as Env.submit takes them (new arrays)."""

from . import _gamatr


class BuiltinPolicy:
    def __init__(self, name):
        self._p = _gamatr.BuiltinPolicy(name)
        self.name = name

    def act(self, env, agents):
        return self._p.act(env._env, agents)

    def __repr__(self):
        return "gamatr.policies.%s" % self.name.replace("-", "_")


def make(name):
    """A built-in policy by name (ValueError for an unknown one)."""
    return BuiltinPolicy(name)


random = BuiltinPolicy("random")
nearest = BuiltinPolicy("nearest")
greedy = BuiltinPolicy("greedy")
greedy_search = BuiltinPolicy("greedy-search")
