"""The spiking Actor of a model file, and the laser array of co-inference."""

import numpy as np

from . import _photonav


class Actor:
    """A trained spiking Actor: ``Actor.load("models/spiking-td3-default.safetensors")``.

    :meth:`act` runs it exactly as ``photonav act`` does (float32, row by row).
    """

    def __init__(self, core):
        self._core = core

    @classmethod
    def load(cls, path):
        """Loads a model file (safetensors, as ``photonav train`` writes it)."""
        return cls(_photonav.Actor.load(str(path)))

    @property
    def steps(self):
        """Time steps T per control step."""
        return self._core.steps

    @property
    def h2(self):
        """Layer-2 width: the number of lasers."""
        return self._core.h2

    @property
    def obs_dim(self):
        """Raw observation values the Actor reads (24, plus 20 per earlier scan)."""
        return self._core.obs_dim

    @property
    def metadata(self):
        """Every setting of the Actor, from the model file."""
        return self._core.metadata()

    def act(self, obs):
        """Raw observations ``[B, obs_dim]`` (or one ``[obs_dim]``; 24 without an
        observation history) → ``(actions, currents, spikes)``.

        ``actions`` is ``[B, 2]`` float32; the layer-2 input currents and spikes are
        ``[B, T, h2]`` (float32 and bool), time-major as in ``photonav act``. A single
        observation gives ``[2]`` and ``[T, h2]``.
        """
        o = np.asarray(obs, dtype=np.float32)
        single = o.ndim == 1
        if single:
            o = o[None, :]
        if o.ndim != 2:
            d = self._core.obs_dim
            raise ValueError(f"obs: shape {np.shape(obs)}, expected ({d},) or (batch, {d})")
        actions, currents, spikes = self._core.act(np.ascontiguousarray(o))
        if single:
            return actions[0], currents[0], spikes[0]
        return actions, currents, spikes


class LaserArray:
    """``channels`` calibrated DFB-SA lasers, one per layer-2 neuron, as ``photonav coinfer``
    drives them: each channel's samples are pulses in successive ``period_ns`` slots.

    ``noise``: ``"none"`` (ideal), ``"lab"`` (the documented bench preset) or a noise TOML
    file; ``seed`` drives every random stream. Calibration takes about a millisecond per
    laser.
    """

    def __init__(self, channels=128, noise="none", seed=0, period_ns=10.0):
        self._core = _photonav.LaserArray(int(channels), str(noise), int(seed), float(period_ns))

    @property
    def channels(self):
        return self._core.channels

    @property
    def noise(self):
        return self._core.noise

    def thresholds(self):
        """The input at which each laser fires from rest (noiseless; V_th = 1 when ideal)."""
        return self._core.thresholds()

    def drive(self, currents):
        """Layer-2 currents ``[samples, channels]`` (or ``[samples, T, channels]`` from
        :meth:`Actor.act`, flattened in time order) → spikes of the same shape (bool)."""
        u = np.asarray(currents, dtype=np.float64)
        shape = u.shape
        if u.ndim == 3:
            u = u.reshape(-1, shape[-1])
        if u.ndim != 2:
            raise ValueError(f"currents: shape {shape}, expected (samples, channels) or (batch, T, channels)")
        return self._core.drive(np.ascontiguousarray(u)).reshape(shape)
