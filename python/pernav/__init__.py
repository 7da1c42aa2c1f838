"""pernav from Python: the runner's navigation episodes as a Gymnasium-style
environment (python/README.md). Everything is computed by the C++ module
_pernav; this file only describes the spaces and wraps Gymnasium's base class
where Gymnasium is installed."""

import json
import os

import numpy as np

from . import _pernav
from ._pernav import SOURCE_DIR, Policy, StateEncoder, read_demonstrations, read_log, to_command

__all__ = ["Box", "Dict", "Env", "Policy", "StateEncoder", "VecEnv", "gymnasium_env", "open_run", "read_demonstrations",
           "read_log", "run_tables", "to_command",
           "SOURCE_DIR"]


class Box:
    """A box of numbers as gymnasium.spaces.Box describes one: low, high, shape, dtype."""

    def __init__(self, low, high, shape, dtype):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and x.dtype == self.dtype and bool(np.all(x >= self.low))
                and bool(np.all(x <= self.high)))

    def sample(self, rng=None):
        rng = rng if rng is not None else np.random.default_rng()
        low = np.maximum(self.low, -1e3)
        high = np.minimum(self.high, 1e3)
        return rng.uniform(low, high).astype(self.dtype)

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class Dict:
    """Named boxes, as gymnasium.spaces.Dict: .spaces maps a key to its Box."""

    def __init__(self, spaces):
        self.spaces = dict(spaces)

    def __getitem__(self, key):
        return self.spaces[key]

    def contains(self, x):
        return isinstance(x, dict) and x.keys() == self.spaces.keys() and all(
            s.contains(x[k]) for k, s in self.spaces.items())

    def sample(self, rng=None):
        return {k: s.sample(rng) for k, s in self.spaces.items()}


def _spaces(env, batch=()):
    """The observation and action spaces of one environment (batch=(n,): stacked)."""
    inf, pi = np.inf, np.pi
    rows, cols = env.camera_rows, env.camera_cols
    obs = Dict({
        "depth": Box(0.0, env.max_range_m, batch + (rows, cols), np.float32),
        "goal": Box([0.0, -pi], [inf, pi], batch + (2,), np.float64),  # d_G, delta-alpha_G
        "human": Box([0.0, -1.0, -pi], [1.0, inf, pi], batch + (3,), np.float64),  # k_H, d_H, delta-alpha_H
        "pose": Box([-inf, -inf, -pi], [inf, inf, pi], batch + (3,), np.float64),  # x, y, yaw
    })
    action = Box(-1.0, 1.0, batch + (2,), np.float32)  # linear, angular, normalised
    return obs, action


class Env(_pernav._Env):
    """One environment: Env(scene=..., human_mode=1, camera_hfov_deg=87,
    max_steps=150, scenes_dir=None, demonstration=None, reward_*=...).

    reset(seed=S, options={"episode": i}) starts the runner's eval episode i
    of an eval job seeded S for this scene and human mode (or scenario);
    reset() the next episode. step(action) takes the normalised action
    (float32, shape (2,), in [-1, 1]; clipped like the runner's) and returns
    (obs, reward, terminated, truncated, info)."""

    metadata = {"render_modes": []}
    render_mode = None
    spec = None

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.observation_space, self.action_space = _spaces(self)

    @property
    def unwrapped(self):
        return self

    def close(self):
        pass


class VecEnv(_pernav._VecEnv):
    """n environments stepped in C++ threads (the GIL released), their arrays
    stacked; VecEnv(n, **Env's keywords). reset(seed=S) seeds environment i
    with S + i; an environment that ended is reset by the next step()
    (Gymnasium 1.0's "next step" autoreset)."""

    metadata = {"render_modes": [], "autoreset_mode": "NextStep"}
    render_mode = None

    def __init__(self, n, **kwargs):
        super().__init__(n, **kwargs)
        self.single_observation_space, self.single_action_space = _spaces(self)
        self.observation_space, self.action_space = _spaces(self, (n,))

    def close(self):
        pass


def gymnasium_env(**kwargs):
    """A gymnasium.Env subclass of Env with Gymnasium's spaces where Gymnasium
    is importable; else Env itself."""
    try:
        import gymnasium
    except ImportError:
        return Env(**kwargs)

    class GymnasiumEnv(Env, gymnasium.Env):
        def __init__(self, **kw):
            Env.__init__(self, **kw)
            self.observation_space = gymnasium.spaces.Dict({
                k: gymnasium.spaces.Box(s.low, s.high, s.shape, s.dtype)
                for k, s in self.observation_space.spaces.items()})
            b = self.action_space
            self.action_space = gymnasium.spaces.Box(b.low, b.high, b.shape, b.dtype)

        def reset(self, *, seed=None, options=None):
            gymnasium.Env.reset(self, seed=seed)
            return Env.reset(self, seed=seed, options=options)

    return GymnasiumEnv(**kwargs)


def open_run(run_dir):
    """A run folder's jobs, as its index.json lists them: a list of dicts with
    name, stage, key, state, wall_s and artifact (the folder, absolute)."""
    index = os.path.join(run_dir, "index.json")
    if not os.path.isdir(run_dir):
        raise FileNotFoundError(f"open_run: no folder {run_dir}")
    if not os.path.isfile(index):
        raise ValueError(f"open_run: {run_dir} is not a run folder (no index.json)")
    with open(index) as f:
        try:
            jobs = json.load(f)["jobs"]
        except (ValueError, KeyError, TypeError) as e:
            raise ValueError(f"open_run: {index} is not a runner index ({e})") from None
    return [dict(job, name=name, artifact=os.path.join(os.path.abspath(run_dir), job["artifact"])
                 if job.get("artifact") else None)
            for name, job in jobs.items()]


# The index states of a job whose artifact is complete: made by the last run,
# or made earlier and taken as it was (runner/README.md, "The run folder").
FINISHED_STATES = ("done", "reused")


def run_tables(run_dir, frames=False):
    """The analysis tables of a run: {"rates", "frechet", "claims",
    "aggregates"}, each a list of dicts (rows as the analysis job wrote them;
    experiments/report/README.md describes them); frames=True: pandas
    DataFrames (python3-pandas)."""
    [analysis] = [j for j in open_run(run_dir) if j["stage"] == "analysis"] or [None]
    if analysis is None or analysis["state"] not in FINISHED_STATES:
        raise ValueError(f"run_tables: {run_dir} has no finished analysis job")
    tables = {}
    rows_of = {"claims": "claims", "aggregates": "rows"}
    for name in ("rates", "frechet", "claims", "aggregates"):
        with open(os.path.join(analysis["artifact"], name + ".json")) as f:
            data = json.load(f)
        tables[name] = data[rows_of[name]] if name in rows_of else data
    if frames:
        import pandas
        tables = {k: pandas.DataFrame(v) for k, v in tables.items()}
    return tables
