"""Actor.act against `photonav act`, and LaserArray against the software layer 2."""

import json
import subprocess

import numpy as np
import pytest

from photonav import Actor, LaserArray, NavEnv


def _observations(n, seed=0):
    """Raw observations from a random-policy rollout of the arena, as float32."""
    env = NavEnv()
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    rows = []
    while len(rows) < n:
        rows.append(obs)
        obs, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 2))
        if term or trunc:
            obs, _ = env.reset()
    return np.array(rows, dtype=np.float32)


def test_act_equals_photonav_act(tmp_path, photonav_bin, model):
    obs = _observations(60)
    csv = tmp_path / "obs.csv"
    # str of a float32 is its shortest round-tripping decimal: the CLI parses the same f32.
    csv.write_text("\n".join(",".join(str(np.float32(v)) for v in row) for row in obs) + "\n")
    out = subprocess.run([str(photonav_bin), "act", "--model", str(model), "--obs", str(csv), "--json"],
                         check=True, capture_output=True, text=True).stdout.splitlines()
    assert len(out) == len(obs)
    actor = Actor.load(model)
    actions, currents, spikes = actor.act(obs)
    t, h2 = actor.steps, actor.h2
    assert actions.shape == (60, 2) and currents.shape == spikes.shape == (60, t, h2)
    assert actions.dtype == np.float32 and spikes.dtype == np.bool_
    for k, line in enumerate(out):
        cli = json.loads(line)
        assert np.array_equal(np.array(cli["action"], dtype=np.float32), actions[k]), f"row {k}"
        assert np.array_equal(np.array(cli["layer2_current"], dtype=np.float32), currents[k].reshape(-1))
        assert np.array_equal(np.array(cli["layer2_spikes"]) == 1, spikes[k].reshape(-1))
    # One observation at a time gives the same, unbatched.
    a, c, s = actor.act(obs[5].astype(np.float64))
    assert a.shape == (2,) and np.array_equal(a, actions[5]) and np.array_equal(c, currents[5])
    assert np.array_equal(s, spikes[5])
    assert actor.metadata["format"].startswith("photonav-spiking-actor")


def test_ideal_laser_array_reproduces_the_software_spikes(model):
    actor = Actor.load(model)
    _, currents, spikes = actor.act(_observations(8, seed=3))
    u = currents[:, 0, :].astype(np.float64)  # T = 1: the first (only) step's currents
    lasers = LaserArray(channels=actor.h2)
    assert lasers.channels == 256 and lasers.noise == "none"  # the bundled 256 x 256 Actor
    assert np.allclose(lasers.thresholds(), 1.0, atol=1e-6)
    fired = lasers.drive(u)
    assert fired.shape == u.shape and fired.dtype == np.bool_
    # Away from threshold the laser fires exactly where the software LIF does (u > V_th = 1).
    clear = np.abs(u - 1.0) > 0.01
    assert np.array_equal(fired[clear], spikes[:, 0, :][clear])
    assert fired.any() and not fired.all()
    # [batch, T, channels] in, same shape out.
    assert lasers.drive(currents).shape == currents.shape


def test_gil_is_released_while_rust_works(model):
    """While one thread is inside a long Actor.act, another Python thread keeps running: with
    the GIL held it could not take a single timestamp in the middle of the call."""
    import threading
    import time

    actor = Actor.load(model)
    obs = np.tile(np.linspace(0.5, 3.0, 24, dtype=np.float32), (1500, 1))
    span = {}

    def work():
        span["t0"] = time.perf_counter()
        actor.act(obs)
        span["t1"] = time.perf_counter()

    worker = threading.Thread(target=work)
    stamps = []
    worker.start()
    while worker.is_alive():
        stamps.append(time.perf_counter())
    worker.join()
    t0, t1 = span["t0"], span["t1"]
    middle = [s for s in stamps if t0 + 0.25 * (t1 - t0) < s < t1 - 0.25 * (t1 - t0)]
    assert len(middle) > 100, f"{len(middle)} timestamps in the middle of a {t1 - t0:.3f} s call"
