#!/usr/bin/env python3
"""Per-sample noise of glint against Mitsuba 3 on cornell-256 (benchmarking only).

Usage (with the peers' virtual environment of ../shared/tools/README.md, which has
mitsuba and numpy; never part of glint's build or tests):

    ~/peers/bin/python benches/noise_vs_mitsuba.py [--k 4] [--glint target/release/glint]
                                                   [--out /tmp/noise]

Renders the scene K times with each renderer (64 spp, seeds 1..K, both cores), then
estimates each pixel's variance from the K independent images (unbiased, per channel,
averaged over channels). The ratio of the two renderers' variances is the ratio of their
per-sample noise, since both use 64 spp; together with samples per CPU-second it gives
the efficiency ratio (time to equal noise). It also prints both images' means, which must
agree within noise (the scenes are twins). Images already rendered in --out are reused.
"""
import argparse
import os
import subprocess
import sys

import numpy as np


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    shared = os.path.join(os.path.dirname(root), "shared")
    ap = argparse.ArgumentParser()
    ap.add_argument("--k", type=int, default=4)
    ap.add_argument("--glint", default=os.path.join(root, "target/release/glint"))
    ap.add_argument("--out", default="/tmp/noise")
    a = ap.parse_args()

    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    os.makedirs(a.out, exist_ok=True)
    scene = os.path.join(shared, "data/bench/cornell-256/scene")
    peer = os.path.join(shared, "tools/mitsuba_render.py")

    def load(path):
        bmp = mi.Bitmap(path).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32)
        return np.array(bmp, dtype=np.float64)

    images = {"glint": [], "mitsuba": []}
    for k in range(a.k):
        seed = str(k + 1)
        g = os.path.join(a.out, f"glint{k}.exr")
        m = os.path.join(a.out, f"mitsuba{k}.exr")
        if not os.path.exists(g):
            subprocess.run([a.glint, "render", scene + ".pbrt", "--seed", seed, "-o", g],
                           check=True, capture_output=True)
        if not os.path.exists(m):
            subprocess.run([sys.executable, peer, scene + ".xml", "--repeat", "1",
                            "--seed", seed, "-o", m], check=True, capture_output=True)
        images["glint"].append(load(g))
        images["mitsuba"].append(load(m))

    var = {}
    for name, imgs in images.items():
        stack = np.array(imgs)
        var[name] = stack.var(axis=0, ddof=1).mean(axis=-1)
        print(f"{name}: image mean {stack.mean(axis=(0, 1, 2))}, "
              f"pixel variance mean {var[name].mean():.4g} median {np.median(var[name]):.4g}")
    ratio = var["glint"] / np.maximum(var["mitsuba"], 1e-30)
    print(f"variance glint/mitsuba: of the means {var['glint'].mean() / var['mitsuba'].mean():.3f}, "
          f"median of per-pixel ratios {np.median(ratio):.3f}")


if __name__ == "__main__":
    main()
