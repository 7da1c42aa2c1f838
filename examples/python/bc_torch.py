"""Behaviour cloning with PyTorch on a run's demonstration buffer, then the
cloned policy driven in pernav.Env on the demonstrations' scenarios.

  PYTHONPATH=build/python /usr/bin/python3 examples/python/bc_torch.py RUN_DIR \
      [--demos demos/with_goal_distance] [--epochs 30] [--episodes 12] [--seed 0]

The buffer is the demos job's demos.bin, read by the runner's reader
(pernav.read_demonstrations); its states are the controller's (the VAE's
latent, goal and human), so the policy acts on pernav.StateEncoder's state
of Env's observations, built as the demos job built them. Writes nothing.
Deterministic: torch seeded, one thread, deterministic kernels; the episodes
are Env's seeded ones."""

import argparse
import json
import os
import sys

import numpy as np

try:
    import torch
except ImportError:
    sys.exit("bc_torch.py: PyTorch is not importable: install Debian's python3-torch (scripts/install-deps.sh)")

import pernav


def demos_job(run_dir, name):
    jobs = {j["name"]: j for j in pernav.open_run(run_dir)
            if j["stage"] == "demos" and j["state"] in pernav.FINISHED_STATES}
    if name not in jobs:
        raise ValueError(f"bc_torch: {run_dir} has no finished demos job {name!r} (it has: {', '.join(sorted(jobs))})")
    return jobs[name]


class Mlp(torch.nn.Module):
    def __init__(self, state_dim, hidden=64):
        super().__init__()
        self.net = torch.nn.Sequential(
            torch.nn.Linear(state_dim, hidden), torch.nn.ReLU(),
            torch.nn.Linear(hidden, hidden), torch.nn.ReLU(),
            torch.nn.Linear(hidden, 2), torch.nn.Tanh())  # the action space is [-1, 1]^2

    def forward(self, s):
        return self.net(s)


def train(buffer, epochs, batch, lr, seed):
    states = torch.from_numpy(buffer["states"])
    actions = torch.from_numpy(buffer["actions"])
    model = Mlp(states.shape[1])
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    order = torch.Generator().manual_seed(seed)
    losses = []
    for _ in range(epochs):
        perm = torch.randperm(len(states), generator=order)
        total = 0.0
        for i in range(0, len(states), batch):
            idx = perm[i:i + batch]
            loss = torch.nn.functional.mse_loss(model(states[idx]), actions[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        losses.append(total / len(states))
    return model, losses


def drive(model, encoder, params, episodes, seed):
    """Outcome counts of `episodes` scenario episodes, cycling over the
    demonstrations (episode 0 of each is its demonstrated start, later ones
    randomized around it)."""
    experiments = os.path.join(pernav.SOURCE_DIR, "experiments")
    r = params["reward"]
    envs = [pernav.Env(demonstration=os.path.join(experiments, f["file"]), camera_hfov_deg=params["camera_hfov_deg"],
                       max_steps=params["max_steps"], reward_collision=r["collision"], reward_goal=r["goal"],
                       reward_timeout=r["timeout"]) for f in params["files"]]
    counts = {"success": 0, "collision": 0, "timeout": 0}
    for k in range(episodes):
        env = envs[k % len(envs)]
        index = k // len(envs)
        obs, info = env.reset(seed=seed, options={"episode": index})
        last = None
        while True:
            s = encoder.encode(obs, last_action=last, episode_start=last is None)
            with torch.no_grad():
                a = model(torch.from_numpy(s)[None])[0].numpy().astype(np.float32)
            obs, reward, terminated, truncated, info = env.step(a)
            last = a
            if terminated or truncated:
                break
        counts[info["outcome"]] += 1
        demo = os.path.basename(params["files"][k % len(envs)]["file"])
        print(f"  episode {k} {demo} #{index}: {info['outcome']} after {info['step']} steps")
    return counts


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir")
    p.add_argument("--demos", default="demos/with_goal_distance", help="the demos job whose buffer is cloned")
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--episodes", type=int, default=12, help="scenario episodes driven by the cloned policy")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()

    torch.manual_seed(a.seed)
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)

    job = demos_job(a.run_dir, a.demos)
    buffer = pernav.read_demonstrations(os.path.join(job["artifact"], "demos.bin"))
    encoder = pernav.StateEncoder(job["artifact"])
    n, dim = buffer["states"].shape
    print(f"bc_torch: {job['name']}: {n} transitions of state size {dim}, {int(buffer['dones'].sum())} demonstrations")
    if dim != encoder.state_dim:
        raise ValueError(f"bc_torch: the buffer's state size {dim} is not the encoder's {encoder.state_dim}")
    model, losses = train(buffer, a.epochs, a.batch, a.lr, a.seed)
    print(f"bc_torch: {a.epochs} epochs, mean squared action error {losses[0]:.4f} -> {losses[-1]:.4f}")
    model.eval()
    with open(os.path.join(job["artifact"], "meta.json")) as f:
        params = json.load(f)["params"]
    counts = drive(model, encoder, params, a.episodes, a.seed)
    print(f"bc_torch: {a.episodes} episodes: success {counts['success']} collision {counts['collision']} "
          f"timeout {counts['timeout']}")


if __name__ == "__main__":
    main()
