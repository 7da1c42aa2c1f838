"""pernav.Env and VecEnv against Gymnasium 1.0's checker's points, written
out (gymnasium is not in Debian 12), and the bad inputs."""

import importlib.util
import os

import numpy as np
import pytest

import pernav

SCENE = "living_room"


def make(**kw):
    return pernav.Env(**dict(dict(scene=SCENE, human_mode=1), **kw))


def in_space(space, obs):
    return space.contains(obs)


def drive(env, seed, actions):
    """(observations, rewards, flags, infos) of a reset with `seed` and then `actions`."""
    obs, info = env.reset(seed=seed)
    out = [(obs, None, None, info)]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, (term, trunc), info))
        if term or trunc:
            break
    return out


def actions(n, seed=7):
    return np.random.default_rng(seed).uniform(-1, 1, (n, 2)).astype(np.float32)


def assert_obs_equal(a, b):
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_reset_returns_obs_and_info_with_obs_in_space():
    env = make()
    result = env.reset(seed=3)
    assert isinstance(result, tuple) and len(result) == 2
    obs, info = result
    assert isinstance(info, dict)
    assert in_space(env.observation_space, obs), obs
    assert obs["depth"].shape == (80, 128)
    assert info["outcome"] == "none" and info["step"] == 0


def test_same_seed_same_observation_other_seed_other_episode():
    env = make()
    a, ia = env.reset(seed=123)
    b, ib = env.reset(seed=123)
    assert_obs_equal(a, b)
    assert ia["observation_hash"] == ib["observation_hash"]
    c, ic = env.reset(seed=456)
    assert ic["rng_key"] != ia["rng_key"]
    assert not np.array_equal(a["goal"], c["goal"]) and ic["observation_hash"] != ia["observation_hash"]
    # reset() without a seed continues the stream: the next episode, not the first again.
    env.reset(seed=123)
    d, idd = env.reset()
    assert idd["episode"] == 1 and idd["observation_hash"] != ia["observation_hash"]


def test_step_returns_the_five_tuple_with_bool_flags():
    env = make()
    env.reset(seed=1)
    result = env.step(env.action_space.sample(np.random.default_rng(0)))
    assert isinstance(result, tuple) and len(result) == 5
    obs, reward, terminated, truncated, info = result
    assert in_space(env.observation_space, obs)
    assert type(reward) is float
    assert type(terminated) is bool and type(truncated) is bool
    assert isinstance(info, dict) and info["step"] == 1


def test_dtypes_and_shapes_match_the_spaces():
    env = make()
    obs, _ = env.reset(seed=2)
    for key, space in env.observation_space.spaces.items():
        assert obs[key].dtype == space.dtype, key
        assert obs[key].shape == space.shape, key
    assert env.action_space.dtype == np.float32 and env.action_space.shape == (2,)
    np.testing.assert_array_equal(env.action_space.low, [-1, -1])
    np.testing.assert_array_equal(env.action_space.high, [1, 1])
    assert env.action_space.contains(env.action_space.sample())


def test_same_seed_and_actions_give_the_same_rewards_and_observations():
    acts = actions(150)
    a = drive(make(), 5, acts)
    b = drive(make(), 5, acts)
    assert len(a) == len(b) > 1
    for (oa, ra, fa, ia), (ob, rb, fb, ib) in zip(a, b):
        assert_obs_equal(oa, ob)
        assert ra == rb and fa == fb and ia == ib


def test_depth_is_handed_over_not_shared_between_steps():
    env = make()
    first, _ = env.reset(seed=4)
    kept = first["depth"].copy()
    second, *_ = env.step(np.array([0.5, 0.5], np.float32))
    assert not first["depth"].flags.owndata  # the C++ frame itself, no copy
    assert not np.shares_memory(first["depth"], second["depth"])
    np.testing.assert_array_equal(first["depth"], kept)


def test_standing_still_is_truncated_at_the_step_budget_with_the_timeout_reward():
    env = make(max_steps=5, reward_timeout=-7.0, human_mode=4)
    env.reset(seed=1)
    stand = np.array([-1.0, 0.0], np.float32)  # v = 0, omega = 0
    for i in range(5):
        obs, reward, terminated, truncated, info = env.step(stand)
        assert not terminated
        assert truncated == (i == 4)
    assert info["outcome"] == "timeout" and reward == -7.0


def test_driving_ahead_ends_in_a_collision_or_the_goal_with_their_rewards():
    outcomes = set()
    for seed in range(6):
        env = make(human_mode=4, reward_collision=-3.0, reward_goal=4.0)
        env.reset(seed=seed)
        while True:
            obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
            if terminated or truncated:
                break
            assert reward == 0.0
        outcomes.add(info["outcome"])
        expected = {"collision": (-3.0, True), "success": (4.0, True), "timeout": (-2.5, False)}[info["outcome"]]
        assert (reward, terminated) == expected
    assert "collision" in outcomes


def test_a_scenario_episode_takes_the_demonstrations_scene_and_randomizes_its_start_after_episode_0():
    demo = os.path.join(pernav.SOURCE_DIR, "experiments", "demonstrations", "couch_static_1.toml")
    env = pernav.Env(demonstration=demo)
    assert env.scene == "living_room"
    o0, i0 = env.reset(seed=11, options={"episode": 0})
    again, _ = env.reset(seed=99, options={"episode": 0})  # episode 0 is the demonstrated start whatever the seed
    np.testing.assert_array_equal(o0["pose"], again["pose"])
    o1, _ = env.reset(seed=11, options={"episode": 1})
    assert not np.array_equal(o0["pose"], o1["pose"])


def test_vecenv_equals_n_single_environments_stepped_one_after_another():
    n, steps = 3, 160  # long enough for an episode to end and autoreset
    acts = np.random.default_rng(3).uniform(-1, 1, (steps, n, 2)).astype(np.float32)
    acts[:, :, 0] = 1.0  # full speed ahead: episodes end early
    vec = pernav.VecEnv(n, scene=SCENE, human_mode=1)
    vobs, vinfo = vec.reset(seed=20)
    singles = [make() for _ in range(n)]
    sobs = [e.reset(seed=20 + i) for i, e in enumerate(singles)]
    ended = [False] * n
    resets = 0
    for i in range(n):
        assert_obs_equal({k: v[i] for k, v in vobs.items()}, sobs[i][0])
    for t in range(steps):
        vobs, vrew, vterm, vtrunc, vinfo = vec.step(acts[t])
        for i, e in enumerate(singles):
            if ended[i]:
                o, info = e.reset()
                r, term, trunc = 0.0, False, False
                resets += 1
            else:
                o, r, term, trunc, info = e.step(acts[t, i])
            ended[i] = term or trunc
            assert_obs_equal({k: v[i] for k, v in vobs.items()}, o)
            assert (vrew[i], vterm[i], vtrunc[i]) == (r, term, trunc)
            assert vinfo["observation_hash"][i] == info["observation_hash"]
            assert vinfo["episode"][i] == info["episode"]
    assert resets > 0
    assert vobs["depth"].shape == (n, 80, 128) and vobs["depth"].dtype == np.float32
    assert vec.observation_space.contains(vobs)


def test_gymnasium_env_is_a_gymnasium_env_where_gymnasium_is_installed():
    env = pernav.gymnasium_env(scene=SCENE)
    if importlib.util.find_spec("gymnasium") is None:
        assert type(env) is pernav.Env
    else:
        import gymnasium
        assert isinstance(env, gymnasium.Env)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)


# ---- Bad input ---------------------------------------------------------------

@pytest.mark.parametrize("action, message", [
    (np.zeros(3, np.float32), r"action: shape \(3,\), expected \(2,\)"),
    (np.zeros((1, 2), np.float32), r"action: shape \(1, 2\), expected \(2,\)"),
    (np.zeros(2, np.int64), r"action: dtype int64, expected float32"),
    (np.zeros(2, np.float16), r"action: dtype float16, expected float32"),
    (np.array([np.nan, 0.0], np.float32), r"action: .*nan.* is not finite"),
    (np.array([0.0, np.inf]), r"action: .*inf.* is not finite"),
    ("ahead", r"action: dtype <U5"),
])
def test_a_bad_action_is_a_value_error_naming_it(action, message):
    env = make()
    env.reset(seed=1)
    with pytest.raises(ValueError, match=message):
        env.step(action)
    env.step(np.zeros(2, np.float32))  # the environment is still usable


def test_a_bad_action_batch_is_a_value_error():
    vec = pernav.VecEnv(2, scene=SCENE)
    vec.reset(seed=1)
    with pytest.raises(ValueError, match=r"shape \(2,\), expected \(2, 2\)"):
        vec.step(np.zeros(2, np.float32))
    with pytest.raises(ValueError, match="not finite"):
        vec.step(np.array([[0, 0], [np.nan, 0]], np.float32))


def test_an_unknown_scene_is_a_value_error_listing_the_known_ones():
    with pytest.raises(ValueError, match=r"no scene named 'kitchen_of_doom'.*known: .*living_room"):
        pernav.Env(scene="kitchen_of_doom")


def test_missing_files_are_file_not_found_errors_naming_them():
    with pytest.raises(FileNotFoundError, match="no file /nonexistent/demo.toml"):
        pernav.Env(demonstration="/nonexistent/demo.toml")
    with pytest.raises(FileNotFoundError, match="no folder /nonexistent/scenes"):
        pernav.Env(scene=SCENE, scenes_dir="/nonexistent/scenes")


def test_bad_settings_are_value_errors_naming_them():
    with pytest.raises(ValueError, match="human_mode: 7"):
        make(human_mode=7)
    with pytest.raises(ValueError, match="max_steps: 0"):
        make(max_steps=0)
    with pytest.raises(ValueError, match="camera_hfov_deg: 200"):
        make(camera_hfov_deg=200.0)
    with pytest.raises(ValueError, match="scene: give a scene"):
        pernav.Env()
    with pytest.raises(ValueError, match="options: unknown key 'level'"):
        make().reset(seed=1, options={"level": 2})
    with pytest.raises(ValueError, match="step before reset"):
        make().step(np.zeros(2, np.float32))


def test_stepping_an_ended_episode_is_an_error_not_a_crash():
    env = make(max_steps=1)
    env.reset(seed=1)
    env.step(np.zeros(2, np.float32))
    with pytest.raises(RuntimeError, match="reset first"):
        env.step(np.zeros(2, np.float32))


def test_gymnasium_env_subclasses_gymnasium_env_and_converts_the_spaces(monkeypatch):
    """With a stand-in for gymnasium (not in Debian 12): the class derives from
    its Env, its spaces are gymnasium's with the same bounds, reset seeds both."""
    import sys
    import types

    gym = types.ModuleType("gymnasium")
    seeds = []

    class GymEnv:
        def reset(self, *, seed=None, options=None):
            seeds.append(seed)

    class Box:
        def __init__(self, low, high, shape, dtype):
            self.low, self.high, self.shape, self.dtype = low, high, shape, dtype

    class Dict:
        def __init__(self, spaces):
            self.spaces = spaces

    gym.Env = GymEnv
    gym.spaces = types.SimpleNamespace(Box=Box, Dict=Dict)
    monkeypatch.setitem(sys.modules, "gymnasium", gym)
    env = pernav.gymnasium_env(scene=SCENE)
    assert isinstance(env, GymEnv) and isinstance(env, pernav.Env)
    assert isinstance(env.action_space, Box) and env.action_space.shape == (2,)
    np.testing.assert_array_equal(env.action_space.low, [-1, -1])
    depth = env.observation_space.spaces["depth"]
    assert isinstance(depth, Box) and depth.shape == (80, 128) and depth.dtype == np.float32
    obs, info = env.reset(seed=9)
    assert seeds == [9] and info["seed"] == 9 and obs["depth"].shape == (80, 128)
