"""Runs the PyTorch loader shown in crates/snn/src/lib.rs against `photonav act`.

    cargo build --release -p photonav
    cargo run --release -p snn --example export_sample -- /tmp/a.safetensors 2 split-signed 2.0
    python scripts/check-pytorch-snippet.py /tmp/a.safetensors

Needs torch, safetensors and numpy. Prints the largest action difference over 50 random
observations and exits non-zero above 1e-5.
"""

import json
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
import torch

root = pathlib.Path(__file__).resolve().parent.parent
model = sys.argv[1] if len(sys.argv) > 1 else str(root / "models/spiking-td3-default.safetensors")

rng = np.random.default_rng(0)
obs = np.concatenate(
    [
        rng.uniform(0.2, 10.0, (50, 20)),  # LiDAR sectors (m)
        rng.uniform(0.0, 14.0, (50, 1)),  # distance to goal (m)
        rng.uniform(-3.1, 3.1, (50, 1)),  # heading error (rad)
        rng.uniform(0.0, 1.0, (50, 1)),  # previous v
        rng.uniform(-1.0, 1.0, (50, 1)),  # previous ω
    ],
    axis=1,
).astype(np.float32)
with tempfile.TemporaryDirectory() as tmp:
    csv = pathlib.Path(tmp) / "obs.csv"
    np.savetxt(csv, obs, delimiter=",", fmt="%.6f")
    obs = np.loadtxt(csv, delimiter=",", dtype=np.float32)  # exactly what photonav reads
    out = subprocess.run(
        [str(root / "target/release/photonav"), "act", "--model", model, "--obs", str(csv), "--json"],
        capture_output=True, text=True, check=True,
    ).stdout
ours = np.array([json.loads(line)["action"] for line in out.splitlines() if line.strip()])

# The snippet, as the docs print it, with the model path put in.
doc = (root / "crates/snn/src/lib.rs").read_text()
block = doc.split("```python")[1].split("```")[0]
code = "\n".join(l.removeprefix("//!").removeprefix(" ") for l in block.splitlines())
scope = {}
exec(code.replace('"actor.safetensors"', repr(model)), scope)
theirs, _ = scope["actor"](torch.from_numpy(obs))
diff = float(np.abs(ours - theirs.numpy()).max())
print(f"{model}: max |action difference| = {diff:.3g} over {len(obs)} observations")
sys.exit(0 if diff < 1e-5 else 1)
