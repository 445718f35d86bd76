"""What NavEnv and VectorNavEnv share: scenario overrides and the spaces."""

import json

import numpy as np
from gymnasium import spaces


def overrides_json(overrides):
    """Keyword overrides (``lidar={"noise_std": 0.01}``) as JSON for the Rust side, which
    merges them into the scenario's tables and validates the result like a file."""

    def plain(o):
        if isinstance(o, np.generic):
            return o.item()
        if isinstance(o, np.ndarray):
            return o.tolist()
        raise TypeError(f"scenario override value {o!r} is not a number, string, bool, list or dict")

    try:
        return json.dumps(overrides, default=plain, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise ValueError(f"scenario overrides {overrides!r}: {e}") from None


def observation_space(core):
    """The Box of one observation, with the bounds navsim guarantees (see the Rust
    ``obs_bounds``): sectors in [range_min, range_max], goal distance, heading, v, ω."""
    low, high = core.obs_bounds()
    return spaces.Box(low=low, high=high, dtype=np.float64)


def action_space():
    """``[a0, a1]`` in [-1, 1]²: ``v = (a0 + 1)/2`` m/s, ``ω = a1`` rad/s."""
    return spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float64)


def history(k):
    """``obs_history``: earlier scans per observation, an integer ≥ 0."""
    if isinstance(k, (bool, np.bool_)) or not isinstance(k, (int, np.integer)) or k < 0:
        raise ValueError(f"obs_history = {k!r}: must be an integer ≥ 0")
    return int(k)


def check_seed(seed, what="seed"):
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"{what} = {seed!r}: must be a non-negative integer or None")
    if seed >= 2**64:
        raise ValueError(f"{what} = {seed!r}: must be < 2**64")
    return int(seed)


RESET_OPTIONS = ("start", "goal", "random_boxes", "task")
