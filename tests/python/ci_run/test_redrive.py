"""Bit-exact across languages: every random and scenario episode that the ci
run's eval jobs logged, re-driven from Python with the logged commands,
reproduces every step's observation hash, reward and the outcome. The
expected values are the runner's (its logs, read by the C++ reader); the run
folder is CTest's fixture ci_run (PERNAV_CI_RUN_DIR)."""

import json
import os

import pernav

RUN = os.environ.get("PERNAV_CI_RUN_DIR", "")
EXPERIMENTS = os.path.join(pernav.SOURCE_DIR, "experiments")


def eval_jobs():
    assert os.path.isfile(os.path.join(RUN, "index.json")), f"PERNAV_CI_RUN_DIR={RUN!r}: not a finished ci run"
    for job in pernav.open_run(RUN):
        if job["stage"] != "eval":
            continue
        with open(os.path.join(job["artifact"], "meta.json")) as f:
            params = json.load(f)["params"]
        yield job, params


def common_settings(p):
    r = p["reward"]
    return dict(camera_hfov_deg=p["camera_hfov_deg"], max_steps=p["max_steps"], reward_collision=r["collision"],
                reward_goal=r["goal"], reward_timeout=r["timeout"],
                reward_demonstration_state_bonus=r["demonstration_state_bonus"])


def planned(p, k):
    """(Env keywords, episode index) of eval episode k, as the eval job plans it (runner/pipeline/src/nav.cpp)."""
    if p.get("scenario_demos"):
        per = p["episodes_per_demo"]
        demo = p["scenario_demos"][k // per]
        return dict(demonstration=os.path.join(EXPERIMENTS, demo["file"])), k % per
    modes, n = p["human_modes"], p["episodes"]
    scene = p["scenes"][k // (len(modes) * n)]
    scenes_dir = os.path.dirname(os.path.join(EXPERIMENTS, scene["file"]))
    return dict(scene=scene["name"], scenes_dir=scenes_dir, human_mode=modes[(k % (len(modes) * n)) // n]), k % n


def redrive(env, seed, index, logged):
    obs, info = env.reset(seed=seed, options={"episode": index})
    assert info["rng_key"] == logged["seed"]
    n = len(logged["reward"])
    for t in range(n):
        where = f"step {t} of episode {logged['index']}"
        assert info["observation_hash"] == int(logged["observation_hash"][t]), where
        assert (obs["pose"][0], obs["pose"][1]) == tuple(logged["robot"][t, :2]), where
        v, omega = logged["action"][t, 2:4]
        obs, reward, terminated, truncated, info = env.step_command(float(v), float(omega))
        assert reward == logged["reward"][t], where
        assert (terminated or truncated) == (t == n - 1), where
    assert info["outcome"] == logged["outcome"]


def test_every_logged_eval_episode_is_redriven_bit_for_bit():
    redriven, kinds = 0, set()
    for job, p in eval_jobs():
        if p.get("ablation"):  # Fig. 8's ablations change the episode: not an Env setting
            continue
        log = pernav.read_log(os.path.join(job["artifact"], "episodes.mcap"), depth=False)
        for logged in log["episodes"]:
            settings, index = planned(p, logged["index"])
            env = pernav.Env(**settings, **common_settings(p))
            redrive(env, p["seed"], index, logged)
            redriven += 1
            kinds.add("scenario" if "demonstration" in settings else "random")
    assert kinds == {"scenario", "random"}
    assert redriven >= 20, redriven


def test_open_run_lists_the_ci_runs_jobs():
    jobs = pernav.open_run(RUN)
    with open(os.path.join(RUN, "index.json")) as f:
        index = json.load(f)["jobs"]
    assert sorted(j["name"] for j in jobs) == sorted(index)
    for j in jobs:
        # "reused" after ci_manifest_rerun_reuses_everything has run the folder again.
        assert j["state"] in ("done", "reused") and os.path.isdir(j["artifact"]), j
        assert j["key"] == index[j["name"]]["key"] and j["stage"] == index[j["name"]]["stage"]


def test_run_tables_give_the_analysis_rows_and_each_rate_row_adds_up():
    t = pernav.run_tables(RUN)
    assert {"VAE-HA", "VAE-HU", "VAE-NG", "LSTM-HP", "VAE-FOV-120", "VAE-ND"} <= {r["config"] for r in t["rates"]}
    for r in t["rates"]:
        assert abs(r["success"] + r["collision"] + r["timeout"] - 1.0) < 1e-12, r
        assert r["success_ci"][0] <= r["success"] <= r["success_ci"][1], r
    assert {r["scenario"] for r in t["frechet"]} >= {"couch_static"}
    assert all({"id", "claim", "verdict"} <= c.keys() for c in t["claims"]) and t["claims"]
    [analysis] = [j for j in pernav.open_run(RUN) if j["stage"] == "analysis"]
    with open(os.path.join(analysis["artifact"], "aggregates.json")) as f:
        assert t["aggregates"] == json.load(f)["rows"]
    success = {(r["config"], r["population"]) for r in t["aggregates"] if r["metric"] == "success"}
    assert success == {(r["config"], "random" if r["scenario"] is None else "scenario") for r in t["rates"]}
