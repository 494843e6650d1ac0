#!/usr/bin/env python3
"""Evaluate a trained checkpoint from Python: play evaluation episodes
through the parallel API with the checkpoint's policy and with the built-in
policies, print the mean reward per UAV of each, and draw the last steps'
trajectories and pairings of the first episode (matplotlib, Debian's
python3-matplotlib; without it the same data goes to a CSV).

    PYTHONPATH=build/python python3 examples/evaluate_checkpoint.py CKPT \\
        [--scenario paper-2x8] [--episodes 8] [--seed 1000003] \\
        [--deterministic] [--last 25] [--out evaluation] [--set KEY=VALUE ...]

The checkpoint's policy file (CKPT.policy) is what is loaded; --set gives
the env overrides the run was trained with (e.g. T_max=200). Every policy
acts at its turn inside the parallel API's step (an action may be a
callable, gamatr.parallel). Episode i is env 0 of seed + i (a fresh
ParallelEnv each), so these figures are the script's own: those of
gamatr.eval_policy and `gamatr-train --evaluate` are envs 0 .. of one seed.
"""
import argparse
import csv
import os

import numpy as np

import gamatr
from gamatr.parallel import ParallelEnv


def parse_sets(items):
    out = {}
    for item in items:
        key, _, value = item.partition("=")
        if not key or not value:
            raise SystemExit("--set: want KEY=VALUE, got %r" % item)
        for cast in (int, float):
            try:
                value = cast(value)
                break
            except ValueError:
                pass
        if value in ("true", "false"):
            value = value == "true"
        out[key] = value
    return out


def play(act, scenario, seed, episodes, params, last):
    """Mean reward per UAV over the episodes; the first one's trace."""
    totals, trace = None, []
    for i in range(episodes):
        env = ParallelEnv(scenario, seed=seed + i, **params)
        env.reset(seed=seed + i)
        total = {a: 0.0 for a in env.possible_agents}
        T = int(env.unwrapped_env().params()["T_max"])
        t = 0
        while env.agents:
            actions = {a: act for a in env.agents}
            _, rew, _, _, _ = env.step(actions)
            for a, r in rew.items():
                total[a] += r
            t += 1
            if i == 0 and t > T - last:
                raw = env.unwrapped_env()
                trace.append((t, raw.uav_positions()[0].copy(),
                              raw.gu_positions()[0].copy(),
                              raw.last_pairing()[0].copy()))
        vals = np.array([total[a] for a in env.possible_agents])
        totals = vals if totals is None else totals + vals
    return totals / episodes, trace


def draw(traces, path_base):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        path = path_base + ".csv"
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["policy", "step", "kind", "index", "x", "y", "z",
                        "paired_uav"])
            for name, trace in traces.items():
                for t, uav, gus, pair in trace:
                    for m, p in enumerate(uav):
                        w.writerow([name, t, "uav", m, *p, ""])
                    for n, p in enumerate(gus):
                        w.writerow([name, t, "gu", n, p[0], p[1], "",
                                    int(pair[n])])
        return path
    fig, axes = plt.subplots(1, len(traces), figsize=(5 * len(traces), 5))
    axes = np.atleast_1d(axes)
    for ax, (name, trace) in zip(axes, traces.items()):
        uav = np.array([u for _, u, _, _ in trace])
        gus = np.array([g for _, _, g, _ in trace])
        pair = trace[-1][3]
        for n in range(gus.shape[1]):
            ax.plot(gus[:, n, 0], gus[:, n, 1], color="0.7", lw=1)
        ax.scatter(gus[-1, :, 0], gus[-1, :, 1], color="0.4", s=12,
                   label="GUs")
        for m in range(uav.shape[1]):
            line, = ax.plot(uav[:, m, 0], uav[:, m, 1], lw=2,
                            label="UAV %d" % (m + 1))
            # Its pairing at the last step.
            for n in np.flatnonzero(pair == m):
                ax.plot([uav[-1, m, 0], gus[-1, n, 0]],
                        [uav[-1, m, 1], gus[-1, n, 1]], ls="--", lw=0.8,
                        color=line.get_color())
        ax.set_title(name)
        ax.set_aspect("equal")
        ax.legend(fontsize=7)
    path = path_base + ".png"
    fig.savefig(path, dpi=100, bbox_inches="tight")
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--scenario", default="paper-2x8")
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1000003)
    ap.add_argument("--deterministic", action="store_true")
    ap.add_argument("--last", type=int, default=25)
    ap.add_argument("--out", default="evaluation")
    ap.add_argument("--set", action="append", default=[], dest="sets")
    a = ap.parse_args()
    params = parse_sets(a.sets)
    policy = gamatr.load_policy(a.checkpoint)

    def trained(env, agents):
        return policy.act(env, agents, deterministic=a.deterministic)

    rows = {"%s (iteration %d)" % (policy.algo, policy.iteration): trained}
    for name in ("random", "nearest", "greedy", "greedy_search"):
        rows[name] = getattr(gamatr.policies, name).act
    traces = {}
    print("%-28s %s" % ("policy", "  ".join("UAV %d" % (m + 1)
                                           for m in range(policy.num_agents))))
    for name, act in rows.items():
        mean, trace = play(act, a.scenario, a.seed, a.episodes, params, a.last)
        traces[name] = trace
        print("%-28s %s" % (name, "  ".join("%9.1f" % v for v in mean)))
    print("trajectories:", draw(traces, a.out))


if __name__ == "__main__":
    main()
