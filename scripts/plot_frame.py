#!/usr/bin/env python3
"""Plot one frame of a swarf snapshot store (frames.swarfsnap) to PNG, for looking at runs.

usage: plot_frame.py STORE FRAME FIELD OUT.png [xmin xmax ymin ymax] (FRAME may be -1 for the last)
"""
import struct, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

path, k, field, out = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
with open(path, "rb") as f:
    data = f.read()
assert data[:8] == b"SWARFSNP", "not a snapshot store"
n, nf = struct.unpack_from("<II", data, 12)
off, names = 20, []
for _ in range(nf):
    (l,) = struct.unpack_from("<H", data, off)
    names.append(data[off + 2: off + 2 + l].decode())
    off += 2 + l
size = 16 + 12 * n + 4 * n * nf
frames = (len(data) - off) // size
k = k if k >= 0 else frames + k
base = off + k * size
t, step = struct.unpack_from("<dQ", data, base)
pos = np.frombuffer(data, dtype="<f4", count=3 * n, offset=base + 16).reshape(n, 3)
fi = names.index(field)
val = np.frombuffer(data, dtype="<f4", count=n, offset=base + 16 + 12 * n + 4 * n * fi)
fig, ax = plt.subplots(figsize=(10, 5), dpi=110)
sc = ax.scatter(pos[:, 0] * 1e6, pos[:, 1] * 1e6, c=val, s=6, cmap="turbo")
fig.colorbar(sc, ax=ax, label=field)
ax.set_aspect("equal")
ax.set_xlabel("x (um)")
ax.set_ylabel("y (um)")
if len(sys.argv) > 5:
    x0, x1, y0, y1 = map(float, sys.argv[5:9])
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
ax.set_title(f"{path} frame {k}/{frames} t = {t:.3e} s step {step}")
fig.savefig(out, bbox_inches="tight")
print(f"frame {k} of {frames}, t = {t:.3e} s, {field} range {val.min():.3e} .. {val.max():.3e}")
