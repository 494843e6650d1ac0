#!/usr/bin/env python3
"""Python binding benchmark (not a test): UAV-steps/s through the batched
API (gamatr.make, observe / mask / submit per order position, advance) with
a numpy random policy (random_actions), beside `gamatr-env bench` (C++, pre-drawn random
actions) at the same K in the same run, both pinned to one core, alternated,
median of --reps runs of --seconds each, per wall-clock and per CPU second
(the second is steadier on a shared machine). --api parallel measures
PettingZoo's parallel API instead (gamatr.parallel: ParallelEnv at K = 1,
BatchParallelEnv above), with a random agent that takes each allowed GU
with probability 1/2 and leaves the count to the repair.

    PYTHONPATH=build/python python3 bench/python_env.py [--scenario paper-4x16]
        [--envs 64,1024] [--reps 3] [--seconds 3] [--cpu N] [--bin build/bin]
        [--api batched|parallel]
"""
import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import gamatr


def random_actions(rng, mask, K, N):
    """A random feasible action per env, vectorised: each allowed GU with
    probability 1/2; a row whose count falls outside [min_count, max_count]
    takes its first min_count allowed GUs instead (so the last agent, which
    must take every free GU, always does)."""
    allowed = mask["allowed"].astype(bool)
    lo, hi = mask["min_count"], mask["max_count"]
    pick = allowed & (rng.random((K, N)) < 0.5)
    count = pick.sum(axis=1)
    bad = (count < lo) | (count > hi)
    if bad.any():
        first = allowed & (np.cumsum(allowed, axis=1) <= lo[:, None])
        pick[bad] = first[bad]
    return {"pairing": pick.view(np.uint8),
            "velocity": rng.uniform(-1.0, 1.0, (K, 3)),
            "power_option": rng.integers(1, 5, K),
            "bandwidth_option": rng.integers(1, 5, K)}


def python_rate(scenario, K, seconds, seed=1):
    env = gamatr.make(scenario, num_envs=K, seed=seed)
    M, N = env.num_agents, env.num_gus
    rng = np.random.default_rng(seed)
    env.reset()
    sink = 0.0
    steps = 0
    t0, c0 = time.perf_counter(), time.process_time()
    while True:
        for k in range(M):
            agents = env.order()[:, k]
            mask = env.mask(agents)
            obs = env.observe(agents)
            sink += float(obs[0, 0])
            env.submit(agents, **random_actions(rng, mask, K, N))
        rewards, dones = env.advance()
        steps += 1
        if dones[0]:
            env.reset()
        elapsed = time.perf_counter() - t0
        if elapsed >= seconds:
            n = steps * K * M
            return n / elapsed, n / (time.process_time() - c0)


def parallel_rate(scenario, K, seconds, seed=1):
    from gamatr.parallel import BatchParallelEnv, ParallelEnv
    one = K == 1
    env = (ParallelEnv(scenario, seed=seed) if one else
           BatchParallelEnv(scenario, num_envs=K, seed=seed))
    M, N = env.max_num_agents, env.unwrapped_env().num_gus
    rng = np.random.default_rng(seed)
    obs, infos = env.reset()
    steps = 0
    t0, c0 = time.perf_counter(), time.process_time()
    while True:
        acts = {}
        for a in env.agents:
            allowed = infos[a]["allowed"].astype(bool)
            shape = (N,) if one else (K, N)
            pick = (allowed & (rng.random(shape) < 0.5)).view(np.uint8)
            if one:
                acts[a] = {"pairing": pick, "velocity": rng.uniform(-1, 1, 3),
                           "power_option": int(rng.integers(1, 5)),
                           "bandwidth_option": int(rng.integers(1, 5))}
            else:
                acts[a] = {"pairing": pick,
                           "velocity": rng.uniform(-1, 1, (K, 3)),
                           "power_option": rng.integers(1, 5, K),
                           "bandwidth_option": rng.integers(1, 5, K)}
        obs, rew, term, trunc, infos = env.step(acts)
        steps += 1
        if not env.agents:
            obs, infos = env.reset()
        elapsed = time.perf_counter() - t0
        if elapsed >= seconds:
            n = steps * K * M
            return n / elapsed, n / (time.process_time() - c0)


def cpp_rate(binary, scenario, K, seconds, cpu):
    out = subprocess.run(
        ["taskset", "-c", str(cpu), binary, "bench", "--scenario", scenario,
         "--envs", str(K), "--seconds", str(seconds)],
        check=True, capture_output=True, text=True).stdout
    got = {}
    for line in out.splitlines():
        key, _, value = line.partition(": ")
        got[key] = value
    try:
        return float(got["uav_steps_per_s"]), float(got["uav_steps_per_cpu_s"])
    except KeyError as missing:
        raise RuntimeError("gamatr-env bench printed no %s" % missing)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-4x16")
    ap.add_argument("--envs", default="64,1024")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--cpu", type=int, default=os.cpu_count() - 1)
    ap.add_argument("--bin", default=os.environ.get("GAMATR_BIN", "build/bin"))
    ap.add_argument("--api", choices=["batched", "parallel"], default="batched")
    a = ap.parse_args()
    rate = python_rate if a.api == "batched" else parallel_rate
    binary = os.path.join(a.bin, "gamatr-env")
    if not os.access(binary, os.X_OK):
        sys.exit("python_env.py: --bin: %s is not built" % binary)
    os.sched_setaffinity(0, {a.cpu})
    print("| K | Python UAV-steps/s | C++ UAV-steps/s | Python / C++ "
          "| per CPU s: Python | C++ | Python / C++ | Python runs | C++ runs |")
    print("|---|---|---|---|---|---|---|---|---|")
    for K in [int(x) for x in a.envs.split(",")]:
        py, cc = [], []
        for r in range(a.reps):
            # Odd repetitions run C++ first.
            order = ["py", "cc"] if r % 2 == 0 else ["cc", "py"]
            for which in order:
                if which == "py":
                    py.append(rate(a.scenario, K, a.seconds))
                else:
                    cc.append(cpp_rate(binary, a.scenario, K, a.seconds, a.cpu))
        wp = statistics.median(x[0] for x in py)
        wc = statistics.median(x[0] for x in cc)
        cp = statistics.median(x[1] for x in py)
        ccpu = statistics.median(x[1] for x in cc)
        print("| %d | %.0f | %.0f | %.2f | %.0f | %.0f | %.2f | %s | %s |" % (
            K, wp, wc, wp / wc, cp, ccpu, cp / ccpu,
            " ".join("%.0f" % x[0] for x in py),
            " ".join("%.0f" % x[0] for x in cc)), flush=True)

if __name__ == "__main__":
    main()
