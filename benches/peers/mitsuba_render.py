"""Render lumiere's Cornell box with Mitsuba 3 and print the render time as JSON.

    python3 mitsuba_render.py SCENE.toml --variant llvm_ad_rgb --integrator direct|path \
        --spp 64 --size 512 --threads 2 --max-depth 6 --out out.exr \
        [--sampler independent|stratified|multijitter|orthogonal|ldsampler] [--bsdf-samples 0]

Timed: `mi.render` and the evaluation of its result (Dr.Jit is lazy), after the scene is
loaded. The llvm variants compile kernels on first use and cache them on disk; pass --warmup
to render once untimed first so the timed render measures tracing, not compilation.

The defaults are the side-by-side bench's settings: the `independent` sampler and, for
`direct`, one emitter sample and no BSDF sample. `--bsdf-samples 1` makes `direct` combine one
emitter and one BSDF sample by MIS (Mitsuba weighs them with the power heuristic). Mitsuba's
samplers round the sample count to what they can stratify (`ldsampler` and `stratified` to a
square, `orthogonal` to the square of a prime, `multijitter` to a w x h grid): the JSON line
reports the count actually rendered as "spp". `--samples-per-pass` splits a large render into
passes of that many samples per pixel (memory; Dr.Jit's wavefront holds every sample at once).
An output ending in .pfm is written as PFM, anything else as EXR.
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
    ap.add_argument("--sampler", default="independent",
                    choices=["independent", "stratified", "multijitter", "orthogonal",
                             "ldsampler"])
    ap.add_argument("--emitter-samples", type=int, default=1, help="direct only")
    ap.add_argument("--bsdf-samples", type=int, default=0, help="direct only")
    ap.add_argument("--samples-per-pass", type=int, help="default: all samples in one pass")
    ap.add_argument("--warmup", action="store_true")
    ap.add_argument("--out")
    a = ap.parse_args()

    import drjit as dr
    import mitsuba as mi

    mi.set_variant(a.variant)
    dr.set_thread_count(a.threads)
    if a.integrator == "direct":
        integ = {"type": "direct", "emitter_samples": a.emitter_samples,
                 "bsdf_samples": a.bsdf_samples}
    else:
        integ = {"type": "path", "max_depth": a.max_depth, "rr_depth": a.rr_depth}
    if a.samples_per_pass:
        integ["samples_per_pass"] = a.samples_per_pass
    t0 = time.perf_counter()
    scene = mi.load_dict(scene_dict(mi, a.scene, integ, a.size, a.size, a.spp, a.sampler))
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
    spp = scene.sensors()[0].sampler().sample_count()
    if a.out:
        mi.util.write_bitmap(a.out, img, write_async=False)
    print(json.dumps({"variant": a.variant, "integrator": a.integrator, "sampler": a.sampler,
                      "spp": spp, "seed": a.seed, "load": load, "render": render}))


if __name__ == "__main__":
    main()
