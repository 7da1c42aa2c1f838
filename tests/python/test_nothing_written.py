"""The issue's bad inputs (a wrong action shape, dtype or a NaN, an unknown
scene, a log or buffer that is not pernav's, what is not there) are a
Python exception naming them, and nothing is written: the tree under the
test's folder (the working directory, the bad inputs themselves) and the
source's experiments folder (scenes, demonstrations) have the same files,
sizes and modification times after each as before. The ci run's folder is
checked alike in ci_run/test_nothing_written_run.py."""

import os

import numpy as np
import pytest

import pernav

EXPERIMENTS = os.path.join(pernav.SOURCE_DIR, "experiments")


def tree(root):
    """Every entry under root: its kind, size and modification time (a folder's
    changes when an entry is made or removed in it)."""
    out = {}
    for d, dirs, files in os.walk(root):
        for name in dirs + files:
            st = os.lstat(os.path.join(d, name))
            out[os.path.relpath(os.path.join(d, name), root)] = (st.st_mode, st.st_size, st.st_mtime_ns)
    st = os.lstat(root)
    out["."] = (st.st_mode, st.st_size, st.st_mtime_ns)
    return out


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """A fresh working directory holding the bad inputs."""
    (tmp_path / "notes.mcap").write_bytes(b"\x89MCAP0\r\n" + b"not really" * 20)
    (tmp_path / "demos.bin").write_bytes(b"PNDEMO01\x25\x00\x00\x00" + b"\xff" * 8)
    (tmp_path / "not_a_demo.toml").write_text('scene = "living_room"\n')
    (tmp_path / "run").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


def env():
    e = pernav.Env(scene="living_room")
    e.reset(seed=1)
    return e


def vec():
    v = pernav.VecEnv(2, scene="living_room")
    v.reset(seed=1)
    return v


# (what, call, exception, message): each call is made on a fresh object
# where it needs one, inside the working directory.
BAD = [
    ("action of shape (3,)", lambda d: env().step(np.zeros(3, np.float32)), ValueError, r"action: shape \(3,\)"),
    ("action of dtype int64", lambda d: env().step(np.zeros(2, np.int64)), ValueError, "action: dtype int64"),
    ("NaN action", lambda d: env().step(np.array([np.nan, 0], np.float32)), ValueError, "is not finite"),
    ("NaN in a batch", lambda d: vec().step(np.array([[0, 0], [0, np.nan]], np.float32)), ValueError,
     "is not finite"),
    ("batch of shape (2,)", lambda d: vec().step(np.zeros(2, np.float32)), ValueError, r"expected \(2, 2\)"),
    ("unknown scene", lambda d: pernav.Env(scene="kitchen_of_doom"), ValueError, r"known: .*living_room"),
    ("missing scenes folder", lambda d: pernav.Env(scene="living_room", scenes_dir=str(d / "scenes")),
     FileNotFoundError, "no folder"),
    ("missing demonstration", lambda d: pernav.Env(demonstration=str(d / "absent.toml")), FileNotFoundError,
     "no file"),
    ("not a demonstration", lambda d: pernav.Env(demonstration=str(d / "not_a_demo.toml")), ValueError,
     "not_a_demo.toml"),
    ("log that is not pernav's", lambda d: pernav.read_log(str(d / "notes.mcap")), ValueError,
     "is not a pernav episode log"),
    ("missing log", lambda d: pernav.read_log(str(d / "absent.mcap")), FileNotFoundError, "no file"),
    ("buffer that is not a buffer", lambda d: pernav.read_demonstrations(str(d / "demos.bin")), ValueError,
     "is not a demonstration buffer"),
    ("folder that is not a run", lambda d: pernav.open_run(str(d / "run")), ValueError, "not a run folder"),
    ("missing train artifact", lambda d: pernav.Policy.load(str(d / "absent")), FileNotFoundError, "no file"),
    ("missing demos artifact", lambda d: pernav.StateEncoder(str(d / "absent")), FileNotFoundError, "no file"),
]


@pytest.mark.parametrize("what, call, error, message", BAD, ids=[b[0] for b in BAD])
def test_a_bad_input_is_an_exception_naming_it_and_writes_nothing(workdir, what, call, error, message):
    before = tree(workdir), tree(EXPERIMENTS)
    with pytest.raises(error, match=message):
        call(workdir)
    assert (tree(workdir), tree(EXPERIMENTS)) == before, what
