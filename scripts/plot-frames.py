#!/usr/bin/env python3
"""Plastic strain and von Mises stress of a plane-strain `swarf run` at chosen frames, zoomed on
the chip root: a look at the shear zone (docs/validation.md, "Resolution and the two-part band").

    scripts/plot-frames.py RUN_DIR 16,17,18,19 OUT.png [--strain-max 1.5] [--vm-max 700]
        [--window X0,X1,Y0,Y1]   (um; default: around the chip root, found from the strain)
        [--mid-slice W] [--marker S]   (3-D runs: the slice W um thick through the block's
                                        middle across the cut; marker size in points^2)

RUN_DIR is a `swarf run --out` folder (particles_NNNN.vtu, binary VTK XML as swarf writes it).
Needs numpy and matplotlib (not used by the build or the tests).
"""
import argparse
import base64
import re
import struct
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

TYPES = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "Int32": "<i4", "UInt8": "u1", "UInt64": "<u8"}


def read_vtu(path):
    """Point arrays of a swarf .vtu (base64 blocks with a UInt64 byte-count header)."""
    text = open(path).read()
    arrays = {}
    pattern = r'<DataArray type="(\w+)" Name="([^"]+)" format="binary"(?: NumberOfComponents="(\d+)")?[^>]*>([^<]*)<'
    for kind, name, comps, data in re.findall(pattern, text):
        raw = base64.b64decode(data.strip())
        size = struct.unpack("<Q", raw[:8])[0]
        a = np.frombuffer(raw[8 : 8 + size], dtype=TYPES[kind])
        arrays[name] = a.reshape(-1, int(comps)) if comps else a
    m = re.search(r'<Points><DataArray type="\w+"[^>]*format="binary"[^>]*>([^<]*)<', text)
    if not m:
        sys.exit(f"{path}: no <Points> block; is this a swarf .vtu?")
    raw = base64.b64decode(m.group(1).strip())
    size = struct.unpack("<Q", raw[:8])[0]
    arrays["points"] = np.frombuffer(raw[8 : 8 + size], dtype="<f8").reshape(-1, 3)
    return arrays


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("frames", help="comma-separated frame numbers")
    ap.add_argument("out")
    ap.add_argument("--strain-max", type=float, default=1.5)
    ap.add_argument("--vm-max", type=float, default=700.0, help="MPa")
    ap.add_argument("--window", help="x0,x1,y0,y1 in um: the region to plot")
    ap.add_argument("--mid-slice", type=float, help="3-D runs: slice thickness across the cut (um)")
    ap.add_argument("--marker", type=float, default=1.5, help="marker size (points^2)")
    args = ap.parse_args()
    frames = [int(k) for k in args.frames.split(",")]
    fig, axs = plt.subplots(2, len(frames), figsize=(3.4 * len(frames), 6.6), squeeze=False)
    for j, k in enumerate(frames):
        d = read_vtu(f"{args.run_dir}/particles_{k:04d}.vtu")
        x = d["points"] * 1e6
        if args.mid_slice and j == 0:
            zc = np.median(x[:, 2])  # the block is symmetric across the cut
        ep = d["plastic_strain"].ravel()
        vm = d["von_mises_Pa"].ravel() / 1e6
        # Fragments thrown out of the domain are frozen at its edge with zero velocity: frame
        # the moving material (the fixed layers at the bottom are far below the window).
        live = np.linalg.norm(d["velocity_m_s"], axis=1) > 0
        hot = x[(ep > 0.3) & live]
        cx = np.median(hot[:, 0]) if len(hot) else x[:, 0].mean()
        top = x[live, 1].max() if live.any() else x[:, 1].max()
        if args.window:
            x0, x1, y0, y1 = (float(v) for v in args.window.split(","))
        else:
            x0, x1, y0, y1 = cx - 4, cx + 3, top - 7, top
        window = (x[:, 0] > x0) & (x[:, 0] < x1) & (x[:, 1] > y0) & (x[:, 1] <= y1)
        if args.mid_slice:
            window &= np.abs(x[:, 2] - zc) < 0.5 * args.mid_slice
        for i, (field, label, vmax) in enumerate(
            [(ep, "plastic strain (-)", args.strain_max), (vm, "von Mises (MPa)", args.vm_max)]
        ):
            ax = axs[i, j]
            sc = ax.scatter(x[window, 0], x[window, 1], c=np.clip(field[window], 0, vmax), s=args.marker,
                            cmap="turbo", vmin=0, vmax=vmax)
            ax.set_aspect("equal")
            ax.set_title(f"frame {k}: {label}", fontsize=8)
            ax.set_xlabel("x (µm)", fontsize=7)
            ax.set_ylabel("y (µm)", fontsize=7)
            ax.tick_params(labelsize=6)
            if j == len(frames) - 1:
                fig.colorbar(sc, ax=ax, shrink=0.8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)


if __name__ == "__main__":
    main()
