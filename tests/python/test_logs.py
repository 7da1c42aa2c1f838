"""pernav.read_log and pernav.open_run on what is not a log or a run; the
ci run's logs are read in ci_run/test_redrive.py."""

import json

import pytest

import pernav


def test_read_log_of_a_missing_file_is_file_not_found():
    with pytest.raises(FileNotFoundError, match="read_log: no file /nonexistent/episodes.mcap"):
        pernav.read_log("/nonexistent/episodes.mcap")


def test_read_log_of_a_file_that_is_not_a_log_is_a_value_error_naming_it(tmp_path):
    f = tmp_path / "notes.mcap"
    f.write_bytes(b"\x89MCAP0\r\n" + b"not really" * 20)
    with pytest.raises(ValueError, match=f"read_log: {f} is not a pernav episode log"):
        pernav.read_log(str(f))


def test_open_run_lists_an_index_and_refuses_what_is_not_a_run(tmp_path):
    with pytest.raises(FileNotFoundError, match="no folder"):
        pernav.open_run(str(tmp_path / "absent"))
    with pytest.raises(ValueError, match="not a run folder"):
        pernav.open_run(str(tmp_path))
    (tmp_path / "index.json").write_text(json.dumps({"runner_pid": 0, "jobs": {
        "sim/a": {"key": "k1", "stage": "sim", "state": "done", "wall_s": 1.0, "artifact": "artifacts/sim/k1"}}}))
    [job] = pernav.open_run(str(tmp_path))
    assert job["name"] == "sim/a" and job["stage"] == "sim" and job["key"] == "k1" and job["state"] == "done"
    assert job["artifact"] == str(tmp_path / "artifacts" / "sim" / "k1")
    (tmp_path / "index.json").write_text("[]")
    with pytest.raises(ValueError, match="not a runner index"):
        pernav.open_run(str(tmp_path))
