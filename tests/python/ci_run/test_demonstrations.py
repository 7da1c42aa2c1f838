"""read_demonstrations and StateEncoder on the ci run's demos jobs: the
buffer holds one transition per step of each demonstration (demos.csv, the
runner's), and the encoder's states of the demonstrations re-driven in Env
with their logged commands are the buffer's, bit for bit."""

import json
import os

import numpy as np
import pytest

import pernav
from test_redrive import EXPERIMENTS, RUN


def demos_jobs():
    jobs = [j for j in pernav.open_run(RUN) if j["stage"] == "demos"]
    assert jobs
    return jobs


def csv_rows(job):
    with open(os.path.join(job["artifact"], "demos.csv")) as f:
        return [dict(zip(["demonstration", "scenario", "scene", "steps", "outcome", "return"], line.split(",")))
                for line in f.read().splitlines()[1:]]


def test_the_buffer_holds_each_demonstrations_steps_with_its_return():
    for job in demos_jobs():
        b = pernav.read_demonstrations(os.path.join(job["artifact"], "demos.bin"))
        rows = csv_rows(job)
        n = sum(int(r["steps"]) for r in rows)
        assert b["states"].shape[0] == b["next_states"].shape[0] == n and b["actions"].shape == (n, 2), job["name"]
        assert b["states"].dtype == np.float32 and b["dones"].dtype == bool
        ends = np.cumsum([int(r["steps"]) for r in rows]) - 1
        np.testing.assert_array_equal(np.flatnonzero(b["dones"]), ends)
        returns = np.add.reduceat(b["rewards"].astype(np.float64), np.concatenate([[0], ends[:-1] + 1]))
        np.testing.assert_allclose(returns, [float(r["return"]) for r in rows], atol=1e-4)
        assert np.all(np.abs(b["actions"]) <= 1.0)


def test_the_encoders_states_of_the_redriven_demonstrations_are_the_buffers():
    checked = set()
    for job in demos_jobs():
        encoder = pernav.StateEncoder(job["artifact"])
        b = pernav.read_demonstrations(os.path.join(job["artifact"], "demos.bin"))
        assert encoder.state_dim == b["states"].shape[1]
        log = pernav.read_log(os.path.join(job["artifact"], "episodes.mcap"), depth=False)
        params = job_params(job)
        row = 0
        for logged, entry in zip(log["episodes"], params["files"]):
            env = pernav.Env(demonstration=os.path.join(EXPERIMENTS, entry["file"]),
                             camera_hfov_deg=params["camera_hfov_deg"], max_steps=params["max_steps"])
            obs, info = env.reset(seed=0, options={"episode": 0})
            last = None
            for t in range(len(logged["reward"])):
                where = f"{job['name']} {entry['file']} step {t}"
                assert info["observation_hash"] == int(logged["observation_hash"][t]), where
                s = encoder.encode(obs, last_command=last, episode_start=t == 0)
                np.testing.assert_array_equal(s, b["states"][row + t], err_msg=where)
                v, omega = logged["action"][t, 2:4]
                obs, *_, info = env.step_command(float(v), float(omega))
                last = logged["action"][t, 2:4]
            row += len(logged["reward"])
        assert row == len(b["states"])
        checked.add(job["name"])
    assert "demos/with_goal_distance/predicted_pose" in checked  # the state that reads the last action


def job_params(job):
    with open(os.path.join(job["artifact"], "meta.json")) as f:
        return json.load(f)["params"]


def test_a_file_that_is_not_a_buffer_or_an_artifact_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match="read_demonstrations: no file .*absent.bin"):
        pernav.read_demonstrations(str(tmp_path / "absent.bin"))
    bad = tmp_path / "demos.bin"
    bad.write_bytes(b"PNDEMO01" + b"\x25\x00\x00\x00" + b"\xff" * 8)  # 2^64 - 1 transitions of 37 floats
    with pytest.raises(ValueError, match="read_demonstrations: .*demos.bin is not a demonstration buffer"):
        pernav.read_demonstrations(str(bad))
    with pytest.raises(FileNotFoundError, match="no file .*absent/meta.json"):
        pernav.StateEncoder(str(tmp_path / "absent"))
    vae = next(j for j in pernav.open_run(RUN) if j["stage"] == "vae")
    with pytest.raises(ValueError, match="is a vae artifact, not a demos or train one"):
        pernav.StateEncoder(vae["artifact"])
