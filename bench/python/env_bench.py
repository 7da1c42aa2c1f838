"""C++ environment steps per second (navenv_bench), pernav.Env.step from
Python and pernav.VecEnv(2) (environment steps, both environments counted),
side by side over the same actions; medians of the repeats. Beside each:
the CPU microseconds per environment step (the process's, all threads) and
the cores it kept busy (CPU time over wall time), and navenv_bench's two C++
threads without Python: on a loaded machine VecEnv(2) gains only as much as
the scheduler gives it a second core, and the CPU per step tells that apart
from threads that contend (which would cost more CPU per step, not less
wall). The load average is printed with the figures.
  PYTHONPATH=build/python /usr/bin/python3 bench/python/env_bench.py build/bench/python/navenv_bench [--steps N]"""

import argparse
import os
import statistics
import subprocess
import time

import numpy as np

import pernav


def actions(steps):
    t = np.arange(steps)
    return np.stack([np.cos(0.1 * t), np.sin(0.37 * t)], axis=1).astype(np.float32)


def timed(run, steps):
    """(env steps per second, CPU us per env step, cores busy) of run()."""
    c0, t0 = time.process_time(), time.perf_counter()
    run()
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    return steps / wall, 1e6 * cpu / steps, cpu / wall


def env_rate(env, acts):
    env.reset(seed=1, options={"episode": 0})

    def run():
        for a in acts:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
    return timed(run, len(acts))


def vec_rate(vec, acts):
    vec.reset(seed=1)
    batch = np.repeat(acts[:, None, :], vec.num_envs, axis=1)

    def run():
        for a in batch:
            vec.step(a)  # an ended environment is reset by the next step
    return timed(run, len(acts) * vec.num_envs)


def median_of(runs):
    """The median run by rate, with its CPU figures."""
    return sorted(runs)[len(runs) // 2]


def cpp(bench, a, threads):
    out = subprocess.run([bench, "--steps", str(a.steps), "--repeats", str(a.repeats), "--scene", a.scene,
                          "--threads", str(threads)], check=True, capture_output=True, text=True).stdout.split()
    return float(out[-1]), float(out[3])  # steps/s, CPU us per step of one thread


def main():
    p = argparse.ArgumentParser()
    p.add_argument("navenv_bench")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--scene", default="living_room")
    a = p.parse_args()
    load = os.getloadavg()
    cpp1, cpp1_cpu = cpp(a.navenv_bench, a, 1)
    cpp2, cpp2_cpu = cpp(a.navenv_bench, a, 2)
    acts = actions(a.steps)
    env = pernav.Env(scene=a.scene)
    vec = pernav.VecEnv(2, scene=a.scene)
    # Interleaved, so that a change of the machine's load meets both alike;
    # the ratio is the median of each repeat's own.
    singles, vecs = [], []
    for _ in range(a.repeats):
        singles.append(env_rate(env, acts))
        vecs.append(vec_rate(vec, acts))
    ratio = statistics.median(v[0] / s[0] for s, v in zip(singles, vecs))
    py, py_cpu, py_cores = median_of(singles)
    v2, v2_cpu, v2_cores = median_of(vecs)
    print(f"{'C++ NavEnv':>14} {'Env.step':>10} {'VecEnv(2)':>10}   env steps/s, median of {a.repeats} x {a.steps}")
    print(f"{cpp1:14.0f} {py:10.0f} {v2:10.0f}")
    print(f"Env.step / C++ = {py / cpp1:.2f}   VecEnv(2) / Env.step = {v2 / py:.2f} "
          f"(median of the repeats' own ratios {ratio:.2f})")
    print(f"CPU us per env step: C++ {cpp1_cpu:.0f}, Env.step {py_cpu:.0f} ({py_cores:.2f} cores busy), "
          f"VecEnv(2) {v2_cpu:.0f} ({v2_cores:.2f} cores busy)")
    print(f"C++ NavEnv in 2 threads: {cpp2:.0f} env steps/s ({cpp2 / cpp1:.2f}x one), {cpp2_cpu:.0f} CPU us per step "
          f"a thread")
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the start, "
          f"{' '.join(f'{v:.2f}' for v in os.getloadavg())} at the end, on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
