"""VectorNavEnv against Gymnasium's own SyncVectorEnv over NavEnv: the same numbers and the
same autoreset semantics and info layout, in every autoreset mode."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from photonav import NavEnv, VectorNavEnv

# Short episodes so every world ends and restarts several times.
SHORT = {"episode": {"max_steps": 25}}


def _pair(n, mode, scenario="arena"):
    ours = VectorNavEnv(n, scenario=scenario, autoreset_mode=mode, **SHORT)
    ref = SyncVectorEnv([lambda: NavEnv(scenario, **SHORT) for _ in range(n)], autoreset_mode=mode)
    return ours, ref


def _same(a, b, what):
    assert data_equivalence(a, b, exact=True), f"{what}:\n{a}\n!=\n{b}"


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("scenario", ["arena", "dynamic"])
def test_equals_sync_vector_env_of_single_envs(mode, scenario):
    n = 6
    ours, ref = _pair(n, mode, scenario)
    assert ours.single_observation_space == ref.single_observation_space
    assert ours.observation_space == ref.observation_space and ours.action_space == ref.action_space
    _same(ours.reset(seed=11), ref.reset(seed=11), "reset")
    rng = np.random.default_rng(0)
    ends = 0
    for t in range(120):
        a = rng.uniform(-1, 1, size=(n, 2))
        a[:, 0] = np.abs(a[:, 0])  # mostly forward: collisions and timeouts both happen
        mine, theirs = ours.step(a), ref.step(a)
        _same(mine, theirs, f"step {t}")
        ends += int(np.sum(mine[2] | mine[3]))
    assert ends >= 2 * n, f"only {ends} episode ends in 120 steps"
    # A list of seeds and a partial reset (reset_mask) too.
    mask = np.array([True, False] * (n // 2))
    _same(ours.reset(seed=[3] * n, options={"reset_mask": mask.copy()}),
          ref.reset(seed=[3] * n, options={"reset_mask": mask.copy()}), "masked reset")
    a = rng.uniform(-1, 1, size=(n, 2))
    _same(ours.step(a), ref.step(a), "step after masked reset")


def test_disabled_mode_needs_explicit_resets():
    ours, ref = _pair(2, AutoresetMode.DISABLED, "empty")
    _same(ours.reset(seed=0), ref.reset(seed=0), "reset")
    a = np.array([[1.0, 0.0], [0.5, 0.2]])
    done = np.zeros(2, bool)
    for _ in range(25):
        mine, theirs = ours.step(a), ref.step(a)
        _same(mine, theirs, "step")
        done = mine[2] | mine[3]
        if done.any():
            break
    assert done.any()
    with pytest.raises(ValueError, match="reset it first"):
        ours.step(a)
    _same(ours.reset(options={"reset_mask": done.copy()}), ref.reset(options={"reset_mask": done.copy()}), "reset done")
    _same(ours.step(a), ref.step(a), "step after reset")


def test_fixed_starts_and_a_world_equals_navenv():
    n = 3
    starts = np.array([[-3.0, -2.0, 0.3], [-4.0, 4.0, -0.5], [1.0, -4.0, 1.2]])
    goals = np.array([[3.0, 2.0], [4.0, -4.2], [-3.0, 3.0]])
    ours = VectorNavEnv(n)
    obs, info = ours.reset(seed=7, options={"start": starts, "goal": goals})
    assert np.array_equal(info["goal"], goals)
    for i in range(n):
        single = NavEnv()
        o, _ = single.reset(seed=7 + i, options={"start": starts[i], "goal": goals[i]})
        assert np.array_equal(o, obs[i])
    with pytest.raises(ValueError, match=r"options\['start'\]"):
        ours.reset(options={"start": starts[:2], "goal": goals[:2]})


def test_rgb_frames():
    env = VectorNavEnv(2, render_mode="rgb_array", render_size=64)
    env.reset(seed=0)
    frames = env.render()
    assert len(frames) == 2 and frames[0].shape == (64, 64, 3) and frames[0].dtype == np.uint8
    assert not np.array_equal(frames[0], frames[1])  # different worlds (boxes, robot)


def test_vector_counterpart_of_check_env():
    """Gymnasium's check_env takes only a gymnasium.Env; these are its checks that apply to a
    vector env: valid spaces, seeded resets reproducible, observations inside the space and
    of its dtype, fresh arrays on every call, and the declared autoreset mode."""
    from gymnasium.utils.passive_env_checker import check_action_space, check_observation_space

    env = VectorNavEnv(4, scenario="dynamic", **SHORT)
    check_observation_space(env.single_observation_space)
    check_action_space(env.single_action_space)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    o1, _ = env.reset(seed=123)
    o2, _ = env.reset()
    o3, _ = env.reset(seed=123)
    o4, _ = env.reset()
    assert np.array_equal(o1, o3) and np.array_equal(o2, o4) and not np.array_equal(o1, o2)
    env.action_space.seed(0)
    previous = o4
    for _ in range(100):
        obs, rew, term, trunc, info = env.step(env.action_space.sample())
        assert obs in env.observation_space and obs.dtype == np.float64
        assert rew.dtype == np.float64 and term.dtype == trunc.dtype == np.bool_
        assert rew.shape == term.shape == trunc.shape == (4,)
        assert not np.shares_memory(obs, previous)
        previous = obs


def test_obs_history_matches_navenv():
    v = VectorNavEnv(2, obs_history=2)
    assert v.single_observation_space.shape == (64,)
    obs, _ = v.reset(seed=11)
    single = NavEnv(obs_history=2)
    o1, _ = single.reset(seed=12)
    np.testing.assert_array_equal(obs[1], o1)
    for _ in range(4):
        obs, *_ = v.step(np.array([[0.5, 0.3], [0.5, 0.3]]))
        o1, *_ = single.step([0.5, 0.3])
        np.testing.assert_array_equal(obs[1], o1)
