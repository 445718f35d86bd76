"""Writes the target Actor of a TD3 checkpoint as a model file.

Usage: python3 export_target.py RUN_DIR OUT.safetensors
Takes RUN_DIR/model.safetensors' header (shapes, metadata) and replaces each fc*.weight
with the checkpoint's actor_target.fc*.weight (same dtype and shape).
"""
import json
import struct
import sys


def read(path):
    with open(path, "rb") as f:
        n = struct.unpack("<Q", f.read(8))[0]
        header = json.loads(f.read(n))
        data = f.read()
    return header, data


run, out = sys.argv[1], sys.argv[2]
mh, md = read(f"{run}/model.safetensors")
ch, cd = read(f"{run}/checkpoint.safetensors")
body = bytearray(md)
for name, t in mh.items():
    if name == "__metadata__":
        continue
    src = ch[f"actor_target.{name}"]
    assert src["shape"] == t["shape"] and src["dtype"] == t["dtype"], name
    a, b = src["data_offsets"]
    s, e = t["data_offsets"]
    assert b - a == e - s
    body[s:e] = cd[a:b]
with open(out, "wb") as f:
    hb = json.dumps(mh, separators=(",", ":")).encode()
    hb += b" " * (-len(hb) % 8)
    f.write(struct.pack("<Q", len(hb)) + hb + bytes(body))
