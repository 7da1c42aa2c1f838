"""examples/python/ at a tiny scale on the ci run (CTest fixture ci_run,
PERNAV_CI_RUN_DIR). The expected values are the runner's, read here without
the module: the demos job's demos.csv (its demonstrations and their steps,
one transition each), the analysis job's aggregates.json, the eval jobs'
episode outcomes (their logs), and the PNG's own header. A missing PyTorch
or matplotlib fails these tests naming the Debian package."""

import importlib
import json
import os
import re
import struct
import subprocess
import sys

import pytest

import pernav

RUN = os.environ.get("PERNAV_CI_RUN_DIR", "")
EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "examples", "python")
DEMOS_JOB = "demos/with_goal_distance"


def need(module, package):
    try:
        importlib.import_module(module)
    except ImportError as e:
        pytest.fail(f"{module} is not importable ({e}): install Debian's {package} (scripts/install-deps.sh)")


def index_jobs():
    path = os.path.join(RUN, "index.json")
    assert os.path.isfile(path), f"PERNAV_CI_RUN_DIR={RUN!r}: not a finished ci run"
    with open(path) as f:
        return json.load(f)["jobs"]


def example(name, *args, cwd):
    p = subprocess.run([sys.executable, os.path.join(EXAMPLES, name), *args], capture_output=True, text=True,
                       cwd=cwd, timeout=500)
    assert p.returncode == 0, f"{name} exited {p.returncode}:\n{p.stdout}\n{p.stderr}"
    return p.stdout


@pytest.mark.parametrize("module, package", [("torch", "python3-torch"), ("matplotlib", "python3-matplotlib")])
def test_the_examples_python_packages_are_installed(module, package):
    need(module, package)


# ---- bc_torch.py ---------------------------------------------------------------

@pytest.fixture(scope="module")
def bc_runs(tmp_path_factory):
    need("torch", "python3-torch")
    args = (RUN, "--demos", DEMOS_JOB, "--epochs", "4", "--episodes", "5", "--seed", "3")
    return [example("bc_torch.py", *args, cwd=tmp_path_factory.mktemp("bc")) for _ in range(2)]


def test_bc_torch_clones_the_whole_demonstration_buffer(bc_runs):
    job = index_jobs()[DEMOS_JOB]
    with open(os.path.join(RUN, job["artifact"], "demos.csv")) as f:
        rows = [line.split(",") for line in f.read().splitlines()[1:]]
    m = re.search(r"(\d+) transitions of state size (\d+), (\d+) demonstrations", bc_runs[0])
    assert m, bc_runs[0]
    assert int(m[1]) == sum(int(r[3]) for r in rows)  # one transition per step of each demonstration
    assert int(m[3]) == len(rows)
    with open(os.path.join(RUN, job["artifact"], "meta.json")) as f:
        p = json.load(f)["params"]
    assert int(m[2]) == p["latent"] + (5 if p["goal_distance"] else 4)  # S-VAE: l_t, d_G, angle, k_H, d_H, angle
    loss = re.search(r"mean squared action error ([\d.]+) -> ([\d.]+)", bc_runs[0])
    assert loss and float(loss[2]) < float(loss[1]), bc_runs[0]


def test_bc_torch_counts_every_episode_it_drove_once(bc_runs):
    out = bc_runs[0]
    episodes = re.findall(r"^  episode (\d+) .*: (success|collision|timeout) after (\d+) steps$", out, re.M)
    assert [int(e[0]) for e in episodes] == list(range(5)), out
    m = re.search(r"^bc_torch: (\d+) episodes: success (\d+) collision (\d+) timeout (\d+)$", out, re.M)
    assert m, out
    assert int(m[1]) == 5 and int(m[2]) + int(m[3]) + int(m[4]) == 5
    tally = {k: sum(e[1] == k for e in episodes) for k in ("success", "collision", "timeout")}
    assert (int(m[2]), int(m[3]), int(m[4])) == (tally["success"], tally["collision"], tally["timeout"])
    assert all(0 < int(e[2]) <= 150 for e in episodes)  # the demos job's max_steps


def test_bc_torch_is_deterministic(bc_runs):
    assert bc_runs[0] == bc_runs[1]


# ---- analyse_run.py ------------------------------------------------------------

SIZE = (1100, 760)


@pytest.fixture(scope="module")
def analysis(tmp_path_factory):
    need("matplotlib", "python3-matplotlib")
    out = tmp_path_factory.mktemp("analyse")
    png = out / "success.png"
    text = example("analyse_run.py", RUN, "--out", str(png), "--size", f"{SIZE[0]}x{SIZE[1]}", cwd=out)
    return text, png


def table_rows(text):
    rows = {}
    for line in text.splitlines()[1:]:
        if line.startswith("analyse_run:"):
            continue
        f = line.split()
        rows[(f[0], f[1])] = dict(unit=f[2], seeds=int(f[3]), episodes=int(f[4]), success=float(f[5]),
                                  lo=float(f[6]), hi=float(f[7]),
                                  per_seed={int(s.split(":")[0]): float(s.split(":")[1]) for s in f[8:]})
    return rows


def test_analyse_run_writes_a_png_of_the_stated_size(analysis):
    text, png = analysis
    assert f"wrote {png} ({SIZE[0]} x {SIZE[1]} px)" in text
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    length, kind, width, height = struct.unpack(">I4sII", data[8:24])
    assert kind == b"IHDR" and length == 13 and (width, height) == SIZE
    assert data[-12:-4] == b"\x00\x00\x00\x00IEND"
    assert sorted(os.listdir(png.parent)) == ["success.png"]  # nothing else written


def test_analyse_run_prints_the_analysis_jobs_success_aggregates(analysis):
    jobs = index_jobs()
    with open(os.path.join(RUN, jobs["analysis"]["artifact"], "aggregates.json")) as f:
        expected = {(r["config"], r["population"]): r for r in json.load(f)["rows"] if r["metric"] == "success"}
    rows = table_rows(analysis[0])
    assert rows.keys() == expected.keys()
    for key, e in expected.items():
        r = rows[key]
        assert (r["unit"], r["seeds"], r["episodes"]) == (e["unit"], e["seeds"], e["episodes"]), key
        assert (r["success"], r["lo"], r["hi"]) == tuple(round(v, 4) for v in (e["mean"]["point"], *e["mean"]["ci"])), key


def eval_config(name):
    """(config, population, training seed) of an eval job, as the analysis names them:
    eval/NAME/seedI, .../held_out, .../scenarios, .../scenarios/ABLATION."""
    parts = name.split("/")
    seed = int(parts[2].removeprefix("seed"))
    rest = parts[3:]
    if rest[:1] == ["scenarios"]:
        return "/".join([parts[1]] + rest[1:]), "scenario", seed
    return "/".join([parts[1]] + rest), "random", seed


def test_analyse_run_gives_each_training_seeds_success_share_of_its_eval_logs(analysis):
    rows = table_rows(analysis[0])
    checked = 0
    for name, job in index_jobs().items():
        if job["stage"] != "eval":
            continue
        config, population, seed = eval_config(name)
        log = pernav.read_log(os.path.join(RUN, job["artifact"], "episodes.mcap"), depth=False)
        outcomes = [e["outcome"] for e in log["episodes"]]
        share = sum(o == "success" for o in outcomes) / len(outcomes)
        assert rows[(config, population)]["per_seed"][seed] == round(share, 4), name
        checked += 1
    assert checked == sum(len(r["per_seed"]) for r in rows.values())
