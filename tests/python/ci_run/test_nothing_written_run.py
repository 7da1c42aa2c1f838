"""The bad inputs that need the ci run's artifacts (a checkpoint of another
state space, an artifact of another stage, an observation that is not Env's,
a log cut short) are exceptions naming them, and nothing is written: neither
the run folder nor the test's folder (working directory and bad inputs)
changes in any file's or folder's size or modification time."""

import json
import os
import shutil

import pytest

import pernav
from test_redrive import RUN


def tree(root):
    out = {}
    for d, dirs, files in os.walk(root):
        for name in dirs + files:
            st = os.lstat(os.path.join(d, name))
            out[os.path.relpath(os.path.join(d, name), root)] = (st.st_mode, st.st_size, st.st_mtime_ns)
    st = os.lstat(root)
    out["."] = (st.st_mode, st.st_size, st.st_mtime_ns)
    return out


def artifact(name):
    [job] = [j for j in pernav.open_run(RUN) if j["name"] == name]
    return job["artifact"]


def input_dir(art, stage):
    with open(os.path.join(art, "meta.json")) as f:
        inputs = json.load(f)["inputs"]
    [key] = [k for n, k in inputs.items() if n.split("/")[0] == stage]
    return os.path.join(os.path.dirname(os.path.dirname(art)), stage, key[:16])


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    ha, ng = artifact("train/VAE-HA/seed0"), artifact("train/VAE-NG/seed0")
    bad = tmp_path / "artifacts" / "train" / "bad"
    bad.mkdir(parents=True)
    shutil.copyfile(os.path.join(ha, "meta.json"), bad / "meta.json")
    shutil.copyfile(os.path.join(ng, "agent.ckpt"), bad / "agent.ckpt")  # VAE-NG's: no d_G in its state
    (tmp_path / "artifacts" / "vae").mkdir()
    vae = input_dir(ha, "vae")
    os.symlink(vae, tmp_path / "artifacts" / "vae" / os.path.basename(vae))
    log = os.path.join(artifact("eval/VAE-HA/seed0"), "episodes.mcap")
    data = open(log, "rb").read()
    (tmp_path / "cut.mcap").write_bytes(data[: len(data) // 2])
    monkeypatch.chdir(tmp_path)
    return tmp_path


def obs():
    o, _ = pernav.Env(scene="living_room").reset(seed=1)
    return o


BAD = [
    ("checkpoint of another state space", lambda d: pernav.Policy.load(str(d / "artifacts" / "train" / "bad")),
     ValueError, "sizes differ"),
    ("vae artifact as a train one", lambda d: pernav.Policy.load(input_dir(artifact("train/VAE-HA/seed0"), "vae")),
     ValueError, "not a train one"),
    ("vae artifact as a demos one",
     lambda d: pernav.StateEncoder(input_dir(artifact("train/VAE-HA/seed0"), "vae")), ValueError,
     "not a demos or train one"),
    ("observation without a goal",
     lambda d: pernav.Policy.load(artifact("train/VAE-HA/seed0")).act(
         {k: v for k, v in obs().items() if k != "goal"}, episode_start=True), ValueError, "obs: no 'goal'"),
    ("observation of float64 depth",
     lambda d: pernav.StateEncoder(artifact("demos/with_goal_distance")).encode(
         dict(obs(), depth=obs()["depth"].astype("float64")), episode_start=True), ValueError,
     "expected an array of float32"),
    ("log cut short", lambda d: pernav.read_log(str(d / "cut.mcap")), ValueError, "is not a pernav episode log"),
]


@pytest.mark.parametrize("what, call, error, message", BAD, ids=[b[0] for b in BAD])
def test_a_bad_input_of_the_run_is_an_exception_and_writes_nothing(workdir, what, call, error, message):
    before = tree(workdir), tree(RUN)
    with pytest.raises(error, match=message):
        call(workdir)
    assert (tree(workdir), tree(RUN)) == before, what
