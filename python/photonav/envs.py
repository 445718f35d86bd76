"""NavEnv: one navsim world as a ``gymnasium.Env``."""

import numpy as np
import gymnasium as gym

from . import _photonav
from ._common import (
    RESET_OPTIONS,
    action_space,
    check_seed,
    history as _history,
    observation_space,
    overrides_json,
)


class NavEnv(gym.Env):
    """The photonav navigation task: reach the goal among obstacles with a 180° LiDAR.

    ``NavEnv(scenario="arena", render_mode=None, render_size=400, obs_history=0, **overrides)``

    - ``scenario``: a scenario TOML path (``"scenarios/office.toml"``) or a bundled name
      (``photonav.BUNDLED_SCENARIOS``; ``"arena"`` is ``scenarios/arena.toml``).
    - ``overrides``: tables merged into the scenario before it is validated, as in the
      file: ``episode={"max_steps": 200}``, ``lidar={"noise_std": 0.01}``,
      ``random_boxes={"count": 0}``. Unknown keys and out-of-range values raise
      ``ValueError`` with navsim's message naming the key.

    Observation (float64, 24 values with the default LiDAR): 20 sector minima (m), goal
    distance (m), heading error to the goal (rad), previous v (m/s) and ω (rad/s); with
    ``obs_history=k`` the 20 sector minima of each of the ``k`` steps before follow, the
    latest first (at a reset every slot holds the first scan), as ``photonav train`` with
    ``obs_history = k`` sees them.
    Action (float64): ``[a0, a1]`` in [-1, 1]², ``v = (a0 + 1)/2``, ``ω = a1``; values
    outside are clipped by navsim, NaN raises. Reward, ``terminated`` (goal or collision)
    and ``truncated`` (``episode.max_steps``) are exactly those of ``photonav sim``.

    ``reset(seed=s)`` re-creates the world's generator as ``photonav sim --seed s`` does.
    ``options``: ``{"start": [x, y, yaw], "goal": [x, y]}`` fixes the episode (random boxes
    placed unless ``"random_boxes": False``); ``{"task": True}`` runs the scenario's
    ``[task]``. ``info``: ``pose [x, y, yaw]``, ``goal [x, y]``, ``min_reading`` (m, the
    smallest ray), ``reached``, ``collided``, ``steps``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scenario="arena", render_mode=None, render_size=400, obs_history=0, **overrides):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode = {render_mode!r}: must be None or 'rgb_array'")
        self._core = _photonav.Env(str(scenario), overrides_json(overrides), _history(obs_history))
        self.scenario = str(scenario)
        self.observation_space = observation_space(self._core)
        self.action_space = action_space()
        self.render_mode = render_mode
        self.render_size = int(render_size)
        self.metadata = {"render_modes": ["rgb_array"], "render_fps": round(1.0 / self._core.dt)}
        self._started = False

    @property
    def max_steps(self):
        """Steps after which an episode is truncated."""
        return self._core.max_steps

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        seed = check_seed(seed)
        opts = dict(options or {})
        unknown = sorted(set(opts) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(f"reset options {unknown}: allowed keys are {list(RESET_OPTIONS)}")
        if seed is None and not self._started:
            # First reset without a seed: draw one from the (entropy-seeded) np_random.
            seed = int(self.np_random.integers(2**63))
        start, goal = opts.get("start"), opts.get("goal")
        obs, info = self._core.reset(
            seed=seed,
            start=None if start is None else _floats(start, 3, "options['start']"),
            goal=None if goal is None else _floats(goal, 2, "options['goal']"),
            random_boxes=bool(opts.get("random_boxes", True)),
            task=bool(opts.get("task", False)),
        )
        self._started = True
        return obs, info

    def step(self, action):
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before step()")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"action: shape {a.shape}, expected (2,)")
        return self._core.step(float(a[0]), float(a[1]))

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("NavEnv.render() without render_mode: make it with render_mode='rgb_array'")
            return None
        return self._core.render(self.render_size)


def _floats(v, n, what):
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{what}: shape {a.shape}, expected ({n},)")
    return [float(x) for x in a]
