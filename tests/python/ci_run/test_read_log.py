"""read_log's depth frames on the ci run's sim logs: every sim.depth_every-th
step of each episode, as the manifest's sim job asks, in millimetres within
the camera's range; depth=False reads none."""

import json
import os

import numpy as np

import pernav
from test_redrive import RUN


def test_sim_logs_give_the_depth_frames_of_every_depth_every_th_step():
    sims = [j for j in pernav.open_run(RUN) if j["stage"] == "sim"]
    assert sims
    for job in sims:
        with open(os.path.join(job["artifact"], "meta.json")) as f:
            every = json.load(f)["params"]["depth_every"]
        assert every > 0
        path = os.path.join(job["artifact"], "episodes.mcap")
        log = pernav.read_log(path)
        assert "job.json" in log["attachments"]
        assert json.loads(log["attachments"]["job.json"])["name"] == job["name"]
        for e in log["episodes"]:
            n = len(e["reward"])
            np.testing.assert_array_equal(e["depth_step"], np.arange(0, n, every))
            assert e["depth_mm"].dtype == np.uint16 and e["depth_mm"].shape == (len(e["depth_step"]), 80, 128)
            assert 0 < e["depth_mm"].max() <= 6000
        assert all("depth_mm" not in e for e in pernav.read_log(path, depth=False)["episodes"])
