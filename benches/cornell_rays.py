#!/usr/bin/env python3
"""Ray traversal on cornell-256's own triangles: Embree against glint (benchmarking only).

Usage (with the peers' virtual environment of ../shared/tools/README.md, which has embreex
and numpy; never part of glint's build or tests):

    ~/peers/bin/python benches/cornell_rays.py [--out /tmp/cornell-rays] [--rays 1000000]

Extracts the triangles of ../shared/data/bench/cornell-256/scene.pbrt (its inline
`trianglemesh` shapes, world space as written) to a `.mesh` file, writes a `.rays` file of
origins uniform inside the box and directions uniform on the sphere, times Embree's
single-ray `rtcIntersect1` (through embreex) on them, one thread, best of 5, and prints the
`glint bench rays` command that traces the very same rays.
"""
import argparse
import os
import re
import struct
import time

import numpy as np


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    scene = os.path.join(os.path.dirname(root), "shared/data/bench/cornell-256/scene.pbrt")
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="/tmp/cornell-rays")
    ap.add_argument("--rays", type=int, default=1_000_000)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)

    text = open(scene).read()
    verts, tris = [], []
    for m in re.finditer(r'"point3 P" \[([^\]]*)\]\s*"integer indices" \[([^\]]*)\]', text):
        p = [float(x) for x in m.group(1).split()]
        base = len(verts)
        verts += [p[i:i + 3] for i in range(0, len(p), 3)]
        idx = [int(x) for x in m.group(2).split()]
        tris += [[base + idx[i], base + idx[i + 1], base + idx[i + 2]]
                 for i in range(0, len(idx), 3)]
    v = np.array(verts, dtype="<f4")
    t = np.array(tris, dtype="<u4")
    mesh = os.path.join(a.out, "cornell.mesh")
    with open(mesh, "wb") as f:
        f.write(struct.pack("<II", len(v), len(t)))
        f.write(v.tobytes())
        f.write(t.tobytes())

    rng = np.random.default_rng(1)
    o = rng.uniform([-0.99, 0.01, -0.99], [0.99, 1.99, 0.99], size=(a.rays, 3)).astype("<f4")
    d = rng.normal(size=(a.rays, 3))
    d = (d / np.linalg.norm(d, axis=1)[:, None]).astype("<f4")
    rays = os.path.join(a.out, "inside.rays")
    with open(rays, "wb") as f:
        f.write(struct.pack("<I", a.rays))
        f.write(o.tobytes())
        f.write(d.tobytes())

    from embreex import rtcore_scene as rtcs
    from embreex.mesh_construction import TriangleMesh

    sc = rtcs.EmbreeScene()
    TriangleMesh(sc, v[t.astype(np.int64)])
    sc.run(o[:1], d[:1])  # builds the BVH
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        hit = sc.run(o, d)
        best = min(best, time.perf_counter() - start)
    print(f"{len(t)} triangles, {a.rays} rays; Embree rtcIntersect1, 1 thread: "
          f"hits={int((hit >= 0).sum())} max_mrays_s={a.rays / best / 1e6:.3f}")
    print(f"glint: target/release/glint bench rays --mesh {mesh} --rays {rays} "
          f"--threads 1 --repeat 5")


if __name__ == "__main__":
    main()
