"""Render lumiere's Cornell box with Mitsuba 3 and print the render time as JSON.

    python3 mitsuba_render.py SCENE.toml --variant llvm_ad_rgb --integrator direct|path \
        --spp 64 --size 512 --threads 2 --max-depth 6 --out out.exr

Timed: `mi.render` and the evaluation of its result (Dr.Jit is lazy), after the scene is
loaded. The llvm variants compile kernels on first use and cache them on disk; pass --warmup
to render once untimed first so the timed render measures tracing, not compilation.
"""

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mitsuba_scene import scene_dict  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--integrator", choices=["direct", "path"], default="direct")
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--max-depth", type=int, default=6, help="Mitsuba's max_depth (path only)")
    ap.add_argument("--rr-depth", type=int, default=3, help="Mitsuba's rr_depth (path only)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--warmup", action="store_true")
    ap.add_argument("--out")
    a = ap.parse_args()

    import drjit as dr
    import mitsuba as mi

    mi.set_variant(a.variant)
    dr.set_thread_count(a.threads)
    if a.integrator == "direct":
        integ = {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0}
    else:
        integ = {"type": "path", "max_depth": a.max_depth, "rr_depth": a.rr_depth}
    t0 = time.perf_counter()
    scene = mi.load_dict(scene_dict(mi, a.scene, integ, a.size, a.size, a.spp))
    load = time.perf_counter() - t0
    if a.warmup:
        img = mi.render(scene, spp=a.spp, seed=a.seed + 1)
        dr.eval(img)
        dr.sync_thread()
    t0 = time.perf_counter()
    img = mi.render(scene, spp=a.spp, seed=a.seed)
    dr.eval(img)
    dr.sync_thread()
    render = time.perf_counter() - t0
    if a.out:
        mi.util.write_bitmap(a.out, img, write_async=False)
    print(json.dumps({"variant": a.variant, "integrator": a.integrator, "load": load, "render": render}))


if __name__ == "__main__":
    main()
