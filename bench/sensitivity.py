#!/usr/bin/env python3
"""What a policy's reward is sensitive to: the built-in `nearest` policy
with one part of its action replaced at a time, through the Python binding.

    PYTHONPATH=build/python python3 bench/sensitivity.py \
        [--scenario paper-2x8] [--reward system] [--envs 4] [--episodes 2]

Variants (each over the same seed, envs and episodes):
  nearest        the policy as it is (pairs each GU with the nearest UAV
                 that may still take it, flies to its GUs' centroid at the
                 lowest altitude, even power and bandwidth);
  altZ           the same, but each UAV holds altitude Z m;
  optPB          power option P and bandwidth option B (1-4) for every UAV;
  shuffled       the first agent in the order takes as many GUs as
                 `nearest` would, but drawn at random from those allowed;
  stay           no horizontal flight (each UAV keeps its start x, y);
  noiseS         Gaussian noise of std S added to each velocity component
                 (in units of v_uav_max, before the env's clip to [-1, 1]),
                 as a Gaussian policy with that std samples.
Prints the mean episode reward of agent 1 per variant.
"""
import argparse

import numpy as np

import gamatr
from gamatr import policies


def run(args, variant):
    env = gamatr.make(args.scenario, num_envs=args.envs, seed=args.seed,
                      reward=args.reward, T_max=str(args.steps))
    K = args.envs
    everyone = list(range(K))
    env.reset(everyone)
    rng = np.random.default_rng(args.seed)
    total = np.zeros(K)
    reach = float(env.params()["v_uav_max"]) * float(
        env.params()["decision_interval_s"])
    for _ in range(args.episodes):
        for _ in range(args.steps):
            for k in range(env.order().shape[1]):
                agents = env.order()[:, k].copy()
                a = policies.nearest.act(env, agents)
                if variant.startswith("alt"):
                    z = float(variant[3:])
                    cur = env.uav_positions()[np.arange(K), agents, 2]
                    a["velocity"][:, 2] = np.clip((z - cur) / reach, -1, 1)
                elif variant.startswith("opt"):
                    a["power_option"][:] = int(variant[3])
                    a["bandwidth_option"][:] = int(variant[4])
                elif variant == "stay":
                    a["velocity"][:, :2] = 0
                elif variant.startswith("noise"):
                    a["velocity"] = a["velocity"] + rng.normal(
                        0, float(variant[5:]), a["velocity"].shape)
                elif variant == "shuffled" and k == 0:
                    allowed = env.mask(agents)["allowed"]
                    for e in range(K):
                        count = int(a["pairing"][e].sum())
                        pick = rng.choice(np.flatnonzero(allowed[e]), count,
                                          replace=False)
                        a["pairing"][e] = 0
                        a["pairing"][e][pick] = 1
                env.submit(agents, **a)
            rewards, _ = env.advance()
            total += rewards[:, 0]
        env.reset(everyone)
    return total.mean() / args.episodes


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="paper-2x8")
    p.add_argument("--reward", default="system")
    p.add_argument("--envs", type=int, default=4)
    p.add_argument("--episodes", type=int, default=2)
    p.add_argument("--steps", type=int, default=1000, help="T_max")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("variants", nargs="*",
                   default=["nearest", "alt20", "alt35", "opt11", "opt33",
                            "opt44", "shuffled"])
    args = p.parse_args()
    print("| variant | mean episode reward, agent 1 |")
    print("|---|---|")
    for v in args.variants:
        if not (v in ("nearest", "shuffled") or
                (v.startswith("alt") and v[3:].replace(".", "").isdigit()) or
                (v.startswith("opt") and len(v) == 5 and
                 all(c in "1234" for c in v[3:]))):
            if not (v == "stay" or (v.startswith("noise") and
                                    v[5:].replace(".", "").isdigit())):
                p.error("unknown variant %r" % v)
        print("| %s | %.1f |" % (v, run(args, v)), flush=True)


if __name__ == "__main__":
    main()
