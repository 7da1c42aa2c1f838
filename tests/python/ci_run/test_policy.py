"""Policy.load on the ci run's train artifacts: acting on the observations
of every logged eval episode (re-driven in Env with its own actions) gives
the logged commands bit for bit, in the order the eval job ran them."""

import json
import os

import pernav
from test_redrive import common_settings, eval_jobs, planned


def input_dir(artifact, stage):
    with open(os.path.join(artifact, "meta.json")) as f:
        inputs = json.load(f)["inputs"]
    [(name, key)] = [(n, k) for n, k in inputs.items() if n.split("/")[0] == stage]
    return os.path.join(os.path.dirname(os.path.dirname(artifact)), stage, key[:16])


def test_policy_act_reproduces_every_logged_eval_command():
    acted, configurations = 0, set()
    for job, p in eval_jobs():
        if p.get("ablation"):
            continue
        # One controller for the job's episodes in order, as the eval stage has it.
        policy = pernav.Policy.load(input_dir(job["artifact"], "train"), human_detection=p["human_detection"])
        log = pernav.read_log(os.path.join(job["artifact"], "episodes.mcap"), depth=False)
        for logged in log["episodes"]:
            settings, index = planned(p, logged["index"])
            env = pernav.Env(**settings, **common_settings(p))
            obs, info = env.reset(seed=p["seed"], options={"episode": index})
            for t in range(len(logged["reward"])):
                a = policy.act(obs, episode_start=t == 0)
                assert a.dtype.name == "float32" and a.shape == (2,)
                where = f"{job['name']} episode {logged['index']} step {t}"
                assert pernav.to_command(*a) == tuple(logged["action"][t, 2:4]), where
                assert info["observation_hash"] == int(logged["observation_hash"][t]), where
                obs, *_, info = env.step(a)
                acted += 1
            configurations.add(p["controller"])
    assert {"VAE-HA", "LSTM-HP", "VAE-NG", "VAE-FOV-120"} <= configurations, configurations
    assert acted > 10000, acted
