"""VectorNavEnv: n navsim worlds stepped together in Rust, a ``gymnasium.vector.VectorEnv``."""

import numpy as np
import gymnasium as gym
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _photonav
from ._common import (
    RESET_OPTIONS,
    action_space,
    check_seed,
    history as _history,
    observation_space,
    overrides_json,
)

_INFO_KEYS = ("pose", "goal", "min_reading", "reached", "collided", "steps")


class VectorNavEnv(VectorEnv):
    """``num_envs`` worlds of one scenario, stepped across threads in one Rust call.

    ``VectorNavEnv(num_envs, scenario="arena", autoreset_mode=AutoresetMode.NEXT_STEP,
    render_mode=None, render_size=400, obs_history=0, **overrides)``

    Everything per world is :class:`photonav.NavEnv`'s (spaces, reward, flags, info keys,
    scenario overrides); world i is exactly a ``NavEnv`` reset with seed ``seed + i``.
    Autoreset follows ``gymnasium.vector.SyncVectorEnv`` in every mode — ``NEXT_STEP``
    (default: the step after an episode ends returns the new episode's first observation,
    reward 0, and ignores its action), ``SAME_STEP`` (``infos["final_obs"]`` and
    ``infos["final_info"]`` hold the ended episode's last step) and ``DISABLED`` — and
    ``infos`` has SyncVectorEnv's layout (an array per key plus a ``_key`` mask).

    ``reset(seed=…, options=…)``: ``seed`` an int (world i gets ``seed + i``) or a list;
    options ``reset_mask`` (bool array), ``start`` ``[n, 3]`` and ``goal`` ``[n, 2]`` (or one
    row for all), ``random_boxes``, ``task``, as for ``NavEnv``.
    """

    def __init__(
        self,
        num_envs=1,
        scenario="arena",
        autoreset_mode=AutoresetMode.NEXT_STEP,
        render_mode=None,
        render_size=400,
        obs_history=0,
        **overrides,
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode = {render_mode!r}: must be None or 'rgb_array'")
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r}: must be an integer ≥ 1")
        mode = autoreset_mode if isinstance(autoreset_mode, AutoresetMode) else AutoresetMode(autoreset_mode)
        self._core = _photonav.VecEnv(
            int(num_envs), str(scenario), overrides_json(overrides), mode.value, _history(obs_history)
        )
        self.num_envs = int(num_envs)
        self.autoreset_mode = mode
        self.scenario = str(scenario)
        self.single_observation_space = observation_space(self._core)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = render_mode
        self.render_size = int(render_size)
        self.metadata = {"autoreset_mode": mode, "render_modes": ["rgb_array"], "render_fps": 10}
        self._seeded = np.zeros(self.num_envs, dtype=np.bool_)
        self._started = False

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: a list of {len(seeds)} seeds for num_envs={n}")
        seeds = [check_seed(s, f"seed[{i}]") for i, s in enumerate(seeds)]

        opts = dict(options or {})
        unknown = sorted(set(opts) - set(RESET_OPTIONS) - {"reset_mask"})
        if unknown:
            raise ValueError(f"reset options {unknown}: allowed keys are {list(RESET_OPTIONS) + ['reset_mask']}")
        mask = opts.get("reset_mask")
        if mask is not None:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(
                    f"options['reset_mask'] must be a bool array of shape ({n},) with a True value, "
                    f"got {mask!r}"
                )
        active = np.ones(n, dtype=np.bool_) if mask is None else mask.copy()
        # A world reset for the first time without a seed draws one from np_random.
        for i in range(n):
            if active[i] and seeds[i] is None and not self._seeded[i]:
                seeds[i] = int(self.np_random.integers(2**63))
        self._seeded |= active

        obs, info = self._core.reset(
            seeds,
            mask=None if mask is None else [bool(m) for m in mask],
            starts=_rows(opts.get("start"), n, 3, "options['start']"),
            goals=_rows(opts.get("goal"), n, 2, "options['goal']"),
            random_boxes=bool(opts.get("random_boxes", True)),
            task=bool(opts.get("task", False)),
        )
        self._started = True
        return obs, _vector_info(info, active)

    def step(self, actions):
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before step()")
        a = np.ascontiguousarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions: shape {a.shape}, expected ({self.num_envs}, 2)")
        obs, rew, term, trunc, info, _autoreset, final_obs, final_mask, final_info = self._core.step(a)
        infos = {}
        if final_mask.any():
            fo = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(final_mask):
                fo[i] = final_obs[i].copy()
            infos["final_obs"], infos["_final_obs"] = fo, final_mask.copy()
            infos["final_info"], infos["_final_info"] = _vector_info(final_info, final_mask), final_mask.copy()
        infos.update(_vector_info(info, np.ones(self.num_envs, dtype=np.bool_)))
        return obs, rew, term, trunc, infos

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("VectorNavEnv.render() without render_mode: make it with render_mode='rgb_array'")
            return None
        return tuple(self._core.render(i, self.render_size) for i in range(self.num_envs))


def _vector_info(info, mask):
    """Gymnasium's vector info layout: each key's array (zero where ``mask`` is false) and
    a ``_key`` mask, as ``VectorEnv._add_info`` builds it."""
    out = {}
    for key in _INFO_KEYS:
        v = info[key]
        if not mask.all():
            v = v.copy()
            v[~mask] = 0
        out[key], out[f"_{key}"] = v, mask.copy()
    return out


def _rows(v, n, width, what):
    if v is None:
        return None
    a = np.asarray(v, dtype=np.float64)
    if a.shape == (width,):
        a = np.tile(a, (n, 1))
    if a.shape != (n, width):
        raise ValueError(f"{what}: shape {a.shape}, expected ({n}, {width}) or ({width},)")
    return np.ascontiguousarray(a)
