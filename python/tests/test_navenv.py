"""NavEnv: Gymnasium's checker, replay against `photonav sim`, rendering, registration."""

import json
import subprocess
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import photonav
from photonav import NavEnv


def test_check_env_passes_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning fails the test
        # Made directly, the env has no spec to make other render modes from.
        check_env(NavEnv(), skip_render_check=True)
        # Through the registry: the checker also makes each render mode from the spec.
        check_env(gym.make("photonav/Nav-v0", scenario="dynamic").unwrapped)


def test_spaces_have_the_real_bounds():
    env = NavEnv(episode={"max_steps": 100})
    o, a = env.observation_space, env.action_space
    assert o.shape == (24,) and o.dtype == np.float64
    assert np.all(o.low[:20] == 0.1) and np.all(o.high[:20] == 10.0)  # range_min, range_max
    # Goal distance: the 10 m × 10 m diagonal plus 100 steps × 0.1 s at most 1 m/s.
    assert o.low[20] == 0.0 and o.high[20] == pytest.approx(np.hypot(10, 10) + 10.0)
    assert (o.low[21], o.high[21]) == (-np.pi, np.pi)
    assert (o.low[22], o.high[22], o.low[23], o.high[23]) == (0.0, 1.0, -1.0, 1.0)
    assert a.shape == (2,) and np.all(a.low == -1) and np.all(a.high == 1)


def test_obs_history_carries_the_scan_before():
    env = NavEnv(obs_history=1)
    o = env.observation_space
    assert o.shape == (44,)
    assert np.all(o.low[24:] == 0.1) and np.all(o.high[24:] == 10.0)
    obs, _ = env.reset(seed=3)
    np.testing.assert_array_equal(obs[24:], obs[:20])  # at a reset: the first scan
    for _ in range(5):
        before = obs[:20].copy()
        obs, *_ = env.step([0.2, 0.7])
        np.testing.assert_array_equal(obs[24:], before)
    # A seeded reset re-creates the world and keeps the history.
    obs, _ = env.reset(seed=4)
    assert obs.shape == (44,)
    with pytest.raises(ValueError, match="obs_history"):
        NavEnv(obs_history=-1)


def _write_actions(path, actions):
    path.write_text("a0,a1\n" + "".join(f"{a0!r},{a1!r}\n" for a0, a1 in actions))


def _sim(photonav_bin, root, scenario, start, goal, actions_path, seed):
    args = [str(photonav_bin), "sim", "--scenario", str(root / scenario), "--start", ",".join(map(repr, start)),
            "--goal", ",".join(map(repr, goal)), "--actions", str(actions_path), "--json"]
    if seed is not None:
        args += ["--seed", str(seed)]
    out = subprocess.run(args, check=True, capture_output=True, text=True).stdout
    return [json.loads(line) for line in out.splitlines()]


def _steer(obs, rng):
    """A noisy goal seeker that turns in place when something is close ahead, so episodes
    are long and varied (not a policy under test)."""
    if min(obs[7:13]) < 1.0:
        a0, a1 = -1.0, (1.0 if np.mean(obs[10:20]) > np.mean(obs[0:10]) else -1.0)
    else:
        a0, a1 = 0.2, float(np.clip(1.5 * obs[21], -1, 1))
    return [float(np.clip(a0 + rng.normal(0, 0.2), -1, 1)), float(np.clip(a1 + rng.normal(0, 0.2), -1, 1))]


@pytest.mark.parametrize(
    "scenario,start,goal,seed",
    [
        ("scenarios/arena.toml", [-3.0, -2.0, 0.3], [3.0, 2.0], 7),   # random boxes from seed 7
        ("scenarios/arena.toml", [-4.0, 4.0, -0.5], [4.0, -4.2], None),  # no seed: no boxes
        ("scenarios/dynamic.toml", [-3.5, -3.5, 0.8], [3.5, 3.0], 3),  # moving discs
        ("scenarios/empty.toml", [-2.0, -2.0, 2.5], [2.0, 1.5], 4),  # reaches the goal
    ],
)
def test_replayed_actions_give_the_observations_of_photonav_sim(tmp_path, root, photonav_bin, scenario, start, goal, seed):
    env = NavEnv(str(root / scenario))
    options = {"start": start, "goal": goal}
    if seed is None:  # `photonav sim` without --seed: seed 0, no random boxes
        options["random_boxes"] = False
    obs, info = env.reset(seed=0 if seed is None else seed, options=options)
    assert list(info["pose"]) == pytest.approx(start) and list(info["goal"]) == goal
    rng = np.random.default_rng(1)
    actions, mine = [], []
    for _ in range(env.max_steps):
        a = _steer(obs, rng)
        obs, r, term, trunc, info = env.step(np.array(a))
        actions.append(a)
        mine.append((obs, r, term, trunc, info))
        if term or trunc:
            break
    assert len(actions) > 20, "the episode should be long enough to mean something"
    assert info["reached"] or info["collided"]
    path = tmp_path / "actions.csv"
    _write_actions(path, actions)
    cli = _sim(photonav_bin, root, scenario, start, goal, path, seed)
    assert len(cli) == len(mine)
    for k, (line, (obs, r, term, trunc, info)) in enumerate(zip(cli, mine)):
        assert line["step"] == k + 1 == info["steps"]
        # Exact: the same f64 arithmetic; JSON prints the shortest round-tripping decimal.
        assert np.array_equal(np.array(line["obs"]), obs), f"step {k + 1}"
        assert line["reward"] == r
        assert (line["terminated"], line["truncated"]) == (term, trunc)
        assert (line["reached"], line["collided"]) == (info["reached"], info["collided"])
        assert np.array_equal(np.array(line["pose"]), info["pose"])


def test_seeded_resets_are_reproducible_and_continue_the_generator():
    env = NavEnv()
    a, _ = env.reset(seed=5)
    b, _ = env.reset()
    c, _ = env.reset(seed=5)
    d, _ = env.reset()
    assert np.array_equal(a, c) and np.array_equal(b, d) and not np.array_equal(a, b)
    # The task option runs the scenario's fixed [task] episode.
    task = NavEnv("task1")
    _, info = task.reset(options={"task": True})
    _, again = task.reset(seed=99, options={"task": True})
    assert np.array_equal(info["pose"], again["pose"]) and np.array_equal(info["goal"], again["goal"])


def test_rgb_array_draws_the_world():
    env = gym.make("photonav/Nav-v0", render_mode="rgb_array", render_size=200)
    env.reset(seed=0, options={"start": [-3.2, -3.0, 0.0], "goal": [3.0, 3.0]})
    frame = env.render()
    assert frame.shape == (200, 200, 3) and frame.dtype == np.uint8
    px = 200 / 10.0  # pixels per metre; row 0 is the top (y = 5)

    def at(x, y):
        return tuple(frame[int((5 - y) * px), int((x + 5) * px)])

    assert at(-3.2, -3.05) == (20, 50, 160)  # the robot body
    assert at(3.0, 2.95) == (40, 170, 70)    # the goal disc
    assert at(-3.2, 0.4) == (100, 100, 100)  # the pillar at (-3.2, 0.4)
    assert at(-4.8, 4.8) == (255, 255, 255)  # empty floor in the top-left corner
    assert at(-4.99, 0.0) == (100, 100, 100)  # the frame that marks the boundary wall
    with pytest.warns(UserWarning, match="render_mode"):
        assert NavEnv().render() is None  # no render mode: Gymnasium's convention


def test_registered_and_vector_entry_point():
    env = gym.make("photonav/Nav-v0", scenario="empty", episode={"max_steps": 7})
    assert env.unwrapped.max_steps == 7
    venv = gym.make_vec("photonav/Nav-v0", num_envs=3, vectorization_mode="vector_entry_point", scenario="empty")
    assert isinstance(venv.unwrapped, photonav.VectorNavEnv) and venv.num_envs == 3
    assert set(photonav.BUNDLED_SCENARIOS) >= {"arena", "dynamic", "empty", "task1", "task2"}
