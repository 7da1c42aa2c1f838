"""Policy.load on the ci run's train artifacts: acting on the observations
of every logged eval episode (re-driven in Env with its own actions) gives
the logged commands bit for bit, in the order the eval job ran them."""

import json
import os

import pytest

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


def train_artifact(name):
    [job] = [j for j in pernav.open_run(os.environ["PERNAV_CI_RUN_DIR"]) if j["name"] == name]
    return job["artifact"]


def test_a_checkpoint_of_another_state_space_is_a_value_error(tmp_path):
    ha, ng = train_artifact("train/VAE-HA/seed0"), train_artifact("train/VAE-NG/seed0")
    # VAE-HA's artifact with VAE-NG's checkpoint (no d_G), its VAE linked in beside it as in a run folder.
    bad = tmp_path / "artifacts" / "train" / "bad"
    bad.mkdir(parents=True)
    for f in ("meta.json",):
        (bad / f).write_bytes(open(os.path.join(ha, f), "rb").read())
    (bad / "agent.ckpt").write_bytes(open(os.path.join(ng, "agent.ckpt"), "rb").read())
    vae = input_dir(ha, "vae")
    (tmp_path / "artifacts" / "vae").mkdir()
    os.symlink(vae, tmp_path / "artifacts" / "vae" / os.path.basename(vae))
    with pytest.raises(ValueError, match=r"Policy.load: .*bad.*agent.ckpt.*sizes differ"):
        pernav.Policy.load(str(bad))


def test_what_is_not_a_train_artifact_is_refused_naming_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="no file .*absent/meta.json"):
        pernav.Policy.load(str(tmp_path / "absent"))
    vae = input_dir(train_artifact("train/VAE-HA/seed0"), "vae")
    with pytest.raises(ValueError, match="is a vae artifact, not a train one"):
        pernav.Policy.load(vae)


def test_an_observation_that_is_not_envs_is_a_value_error():
    policy = pernav.Policy.load(train_artifact("train/VAE-HA/seed0"))
    obs, _ = pernav.Env(scene="living_room").reset(seed=1)
    with pytest.raises(ValueError, match="obs: no 'goal'"):
        policy.act({k: v for k, v in obs.items() if k != "goal"}, episode_start=True)
    with pytest.raises(ValueError, match=r"obs\['depth'\]: expected an array of float32"):
        policy.act(dict(obs, depth=obs["depth"].astype("float64")), episode_start=True)
    with pytest.raises(ValueError, match=r"obs\['depth'\]: shape \(80, 127\)"):
        policy.act(dict(obs, depth=obs["depth"][:, :127]), episode_start=True)
    assert policy.act(obs, episode_start=True).shape == (2,)
