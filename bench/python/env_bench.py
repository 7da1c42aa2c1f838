"""C++ environment steps per second (navenv_bench), pernav.Env.step from
Python and pernav.VecEnv(2) (environment steps, both environments counted),
side by side over the same actions; medians of the repeats.
  PYTHONPATH=build/python /usr/bin/python3 bench/python/env_bench.py build/bench/python/navenv_bench [--steps N]"""

import argparse
import statistics
import subprocess
import time

import numpy as np

import pernav


def actions(steps):
    t = np.arange(steps)
    return np.stack([np.cos(0.1 * t), np.sin(0.37 * t)], axis=1).astype(np.float32)


def env_rate(env, acts):
    env.reset(seed=1, options={"episode": 0})
    t0 = time.perf_counter()
    for a in acts:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return len(acts) / (time.perf_counter() - t0)


def vec_rate(vec, acts):
    vec.reset(seed=1)
    batch = np.repeat(acts[:, None, :], vec.num_envs, axis=1)
    t0 = time.perf_counter()
    for a in batch:
        vec.step(a)  # an ended environment is reset by the next step
    return len(acts) * vec.num_envs / (time.perf_counter() - t0)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("navenv_bench")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--scene", default="living_room")
    a = p.parse_args()
    out = subprocess.run([a.navenv_bench, "--steps", str(a.steps), "--repeats", str(a.repeats), "--scene", a.scene],
                         check=True, capture_output=True, text=True).stdout
    cpp = float(out.split()[-1])
    acts = actions(a.steps)
    env = pernav.Env(scene=a.scene)
    py = statistics.median(env_rate(env, acts) for _ in range(a.repeats))
    vec = pernav.VecEnv(2, scene=a.scene)
    v2 = statistics.median(vec_rate(vec, acts) for _ in range(a.repeats))
    print(f"{'C++ NavEnv':>14} {'Env.step':>10} {'VecEnv(2)':>10}   env steps/s, median of {a.repeats} x {a.steps}")
    print(f"{cpp:14.0f} {py:10.0f} {v2:10.0f}")
    print(f"Env.step / C++ = {py / cpp:.2f}   VecEnv(2) / Env.step = {v2 / py:.2f}")


if __name__ == "__main__":
    main()
